//! The design's whole configuration, assembled from one struct per stage. Each stage's struct,
//! its documented defaults and its `validate` live beside the stage (`render::RenderConfig`,
//! `losses::ShapeLossConfig`, `stabilisers::PacConfig`, `mesh::MeshConfig`, ...); this file
//! holds what belongs to no single stage (the method, the grid, the targets' segmentation and
//! the iteration schedule), loads TOML and calls each stage's `validate`. The whole tree loads
//! from TOML (`--config FILE`), every field optional; the effective configuration is written
//! into `design.json`. Defaults follow the published code (DESIGN.md §8) unless a field says
//! why it differs.

use crate::adam::AdamConfig;
use crate::baselines::{SaConfig, SarConfig};
use crate::error::ConfigError;
use crate::field::FieldConfig;
use crate::io::OutputConfig;
use crate::losses::{ColourLossConfig, RegulariserConfig, ShapeLossConfig};
use crate::mesh::MeshConfig;
use crate::render::RenderConfig;
use crate::stabilisers::{IvpConfig, PacConfig, PwaConfig, ScdConfig};
use scenes::Projection;
use serde::{Deserialize, Serialize};

/// Which design method runs.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Method {
    /// The full method: one colour field, the four stabilisers.
    #[default]
    Automia,
    /// The released code's colour model: two colour fields chosen by view, averaged at export.
    AutomiaDual,
    /// Shadow art (Mitra & Pauly 2009), the paper's SA baseline (`baselines/sa.rs`; settings
    /// in [`SaConfig`]): the images deformed until consistent, then their visual hull.
    Sa,
    /// Shadow Art Revisited's voxel method, ported from its public code
    /// (`baselines/sar.rs`; settings in [`SarConfig`]): no colour, no stabilisers.
    Sar,
    /// The visual hull of the two silhouettes at the nominal view, largest component, colours
    /// by projection: the largest noise-free shape, a reference row rather than a baseline
    /// (`sa` named it before issue 12; it is now the paper's shadow-art baseline).
    Hull,
}

impl Method {
    pub fn name(self) -> &'static str {
        match self {
            Method::Automia => "automia",
            Method::AutomiaDual => "automia-dual",
            Method::Sa => "sa",
            Method::Sar => "sar",
            Method::Hull => "hull",
        }
    }

    /// Whether the method designs colour. `sa`, `sar` and `hull` colour their meshes by projecting
    /// the targets (`baselines::projection_colours`) only so that renders look like the
    /// targets; their CS is not a result of the method, and the tables show "–" for it.
    pub fn designs_colour(self) -> bool {
        matches!(self, Method::Automia | Method::AutomiaDual)
    }

    pub fn parse(s: &str) -> Option<Method> {
        match s {
            "automia" => Some(Method::Automia),
            "automia-dual" => Some(Method::AutomiaDual),
            "sa" => Some(Method::Sa),
            "sar" => Some(Method::Sar),
            "hull" => Some(Method::Hull),
            _ => None,
        }
    }
}

/// Smallest and largest grid resolution accepted.
pub const GRID_RANGE: (usize, usize) = (16, 512);

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct DesignConfig {
    /// Design method (default `automia`).
    pub method: Method,
    /// Voxels per side of the design cube (default 128, range 16–512).
    pub grid: usize,
    /// Optimisation iterations (default 800, as the released code).
    pub iters: usize,
    /// Seed of every random choice (viewer angles, ray batches, ray jitter).
    pub seed: u64,
    /// Projection of the design views; `None` uses the scene's `viewer.projection`.
    pub projection: Option<Projection>,
    pub targets: TargetConfig,
    pub field: FieldConfig,
    pub schedule: ScheduleConfig,
    pub render: RenderConfig,
    pub shape_loss: ShapeLossConfig,
    pub colour_loss: ColourLossConfig,
    pub regularisers: RegulariserConfig,
    pub adam: AdamConfig,
    pub pwa: PwaConfig,
    pub ivp: IvpConfig,
    pub pac: PacConfig,
    pub scd: ScdConfig,
    pub mesh: MeshConfig,
    pub output: OutputConfig,
    /// Shadow Art Revisited's settings (method `sar` only).
    pub sar: SarConfig,
    /// Shadow art's settings (method `sa` only).
    pub sa: SaConfig,
}

impl Default for DesignConfig {
    fn default() -> Self {
        DesignConfig {
            method: Method::Automia,
            grid: 128,
            iters: 800,
            seed: 0,
            projection: None,
            targets: TargetConfig::default(),
            field: FieldConfig::default(),
            schedule: ScheduleConfig::default(),
            render: RenderConfig::default(),
            shape_loss: ShapeLossConfig::default(),
            colour_loss: ColourLossConfig::default(),
            regularisers: RegulariserConfig::default(),
            adam: AdamConfig::default(),
            pwa: PwaConfig::default(),
            ivp: IvpConfig::default(),
            pac: PacConfig::default(),
            scd: ScdConfig::default(),
            mesh: MeshConfig::default(),
            output: OutputConfig::default(),
            sar: SarConfig::default(),
            sa: SaConfig::default(),
        }
    }
}

/// Turning images into target masks and colours.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct TargetConfig {
    /// RGBA images: alpha above this is foreground (default 0.5).
    pub alpha_threshold: f32,
    /// RGB images (or RGBA with no transparent pixel): a pixel is foreground when a channel
    /// differs from the border's median colour by more than this, in sRGB units (default 0.1).
    pub background_tolerance: f32,
    /// Refuse images whose foreground covers more than this share of the pixels (default
    /// 0.99): nothing would be left to carve.
    pub max_foreground: f32,
    /// Most sub-samples per output pixel and axis when reducing a large image (default 8).
    pub max_supersample: u32,
    /// Warn when the two foregrounds' widths differ by more than this factor (default 1.5,
    /// the method's known limit).
    pub width_ratio_warning: f32,
    /// Warn when the target, reduced to the grid's resolution and back, keeps an IoU below
    /// this with itself (default 0.9): the image has more detail than the grid can hold.
    pub detail_iou_warning: f32,
}

impl Default for TargetConfig {
    fn default() -> Self {
        TargetConfig {
            alpha_threshold: 0.5,
            background_tolerance: 0.1,
            max_foreground: 0.99,
            max_supersample: 8,
            width_ratio_warning: 1.5,
            detail_iou_warning: 0.9,
        }
    }
}

impl TargetConfig {
    pub fn validate(&self) -> Result<(), ConfigError> {
        ConfigError::finite(&[
            ("targets.alpha_threshold", self.alpha_threshold),
            ("targets.background_tolerance", self.background_tolerance),
            ("targets.max_foreground", self.max_foreground),
            ("targets.width_ratio_warning", self.width_ratio_warning),
            ("targets.detail_iou_warning", self.detail_iou_warning),
        ])?;
        ConfigError::unit("targets.max_foreground", self.max_foreground)?;
        if self.max_supersample == 0 {
            return Err(ConfigError::rule(
                "targets.max_supersample: must be at least 1",
            ));
        }
        Ok(())
    }
}

/// One phase of the density schedule: `density = clip(sigmoid(t1·logit − b)·t2, 0, 1)`, each
/// parameter interpolated linearly from its start to its end value over the phase.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SchedulePhase {
    /// Share of all iterations at which the phase ends (the last phase should end at 1).
    pub until: f32,
    pub t1: [f32; 2],
    pub t2: [f32; 2],
    pub b: [f32; 2],
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct ScheduleConfig {
    /// Warm-up, shape, sparsify, final (DESIGN.md §8). The phase lengths are not published;
    /// the defaults give 10%, 40%, 30% and 20% of the iterations.
    pub phases: Vec<SchedulePhase>,
    /// Learning rate multiplied by `lr_decay` from this share of the iterations (default 0.75).
    pub lr_decay_at: f32,
    /// (default 0.1)
    pub lr_decay: f32,
    /// Coarse-to-fine: the first share of the iterations runs on a grid `coarse_divisor`
    /// times coarser (and at its design-view resolution), then the state is upsampled to
    /// the design grid for the rest (default 0.5, the end of SCD's shape stage; 0 is off).
    /// At 128³ it cut the CPU time by 38% and raised the path-traced SS (PERFORMANCE.md).
    pub coarse_until: f32,
    /// (default 2)
    pub coarse_divisor: usize,
    /// No coarse stage when the coarse grid would have fewer voxels a side than this
    /// (default 48: a 64³ design stays on one grid, as 32³ cost its demo 0.004 SS).
    pub coarse_min_grid: usize,
    /// End the run where SCD's colour-only stage would begin when nothing printed uses what
    /// that stage optimises: the field's colours, which the printed mesh replaces by the
    /// pictures' (`[mesh] colour_from_views` with `colour_fill_unseen`). The density is frozen
    /// in that stage, and the PAC passes scheduled in it (which depend on the density only)
    /// still run, so the printed shape is the same to the bit; the field's colours
    /// (`colour.npy`, the previews, the design-time colour error) are then the joint
    /// stage's. Default true: at 128³ the colour stage was about a third of the run's time
    /// (PERFORMANCE.md).
    pub skip_unused_colour_stage: bool,
}

impl Default for ScheduleConfig {
    fn default() -> Self {
        ScheduleConfig {
            phases: vec![
                SchedulePhase {
                    until: 0.1,
                    t1: [0.3, 0.5],
                    t2: [0.15, 0.5],
                    b: [0.0, 0.0],
                },
                SchedulePhase {
                    until: 0.5,
                    t1: [0.5, 1.5],
                    t2: [0.5, 1.0],
                    b: [0.0, 0.0],
                },
                SchedulePhase {
                    until: 0.8,
                    t1: [1.5, 3.0],
                    t2: [1.0, 0.6],
                    b: [0.0, 1.0],
                },
                SchedulePhase {
                    until: 1.0,
                    t1: [3.0, 5.0],
                    t2: [0.6, 0.3],
                    b: [1.0, 1.0],
                },
            ],
            lr_decay_at: 0.75,
            lr_decay: 0.1,
            coarse_until: 0.5,
            coarse_divisor: 2,
            coarse_min_grid: 48,
            skip_unused_colour_stage: true,
        }
    }
}

impl ScheduleConfig {
    pub fn validate(&self) -> Result<(), ConfigError> {
        for (i, p) in self.phases.iter().enumerate() {
            for v in [p.until, p.t1[0], p.t1[1], p.t2[0], p.t2[1], p.b[0], p.b[1]] {
                if !v.is_finite() {
                    return Err(ConfigError::NonFinite {
                        field: format!("schedule.phases[{i}]"),
                        value: v,
                    });
                }
            }
        }
        ConfigError::finite(&[
            ("schedule.lr_decay_at", self.lr_decay_at),
            ("schedule.lr_decay", self.lr_decay),
            ("schedule.coarse_until", self.coarse_until),
        ])?;
        if !(0.0..1.0).contains(&self.coarse_until) {
            return Err(ConfigError::rule(format!(
                "schedule.coarse_until: {} must lie in [0, 1)",
                self.coarse_until
            )));
        }
        if self.coarse_divisor < 2 {
            return Err(ConfigError::rule(
                "schedule.coarse_divisor: must be at least 2",
            ));
        }
        if self.phases.is_empty() {
            return Err(ConfigError::rule(
                "schedule.phases: at least one phase is needed",
            ));
        }
        let mut prev = 0.0;
        for (i, p) in self.phases.iter().enumerate() {
            if p.until <= prev || p.until > 1.0 + 1e-6 {
                return Err(ConfigError::rule(format!(
                    "schedule.phases[{i}].until: {} must increase and end at most at 1",
                    p.until
                )));
            }
            if p.t2[0] <= 0.0 || p.t2[1] <= 0.0 || p.t1[0] <= 0.0 || p.t1[1] <= 0.0 {
                return Err(ConfigError::rule(format!(
                    "schedule.phases[{i}]: t1 and t2 must be positive"
                )));
            }
            prev = p.until;
        }
        Ok(())
    }
}

impl DesignConfig {
    /// Parses a TOML override file: every field optional, unknown keys refused.
    pub fn from_toml(text: &str) -> Result<DesignConfig, ConfigError> {
        Ok(toml::from_str(text)?)
    }

    /// Applies the method's fixed settings: `sar` meshes its densities as its code does
    /// (`cubify` at its threshold: no smoothing, no search for the extraction level) and runs
    /// its own number of iterations; `sa` runs its deformation's steps.
    pub fn effective(&self) -> DesignConfig {
        let mut c = self.clone();
        if c.method == Method::Sa {
            c.iters = c.sa.iters.max(1);
        }
        if c.method == Method::Sar {
            c.iters = c.sar.iters;
            c.pac.enabled = false;
            c.pwa.enabled = false;
            c.ivp.enabled = false;
            c.scd.enabled = false;
            c.mesh.iso = c.sar.threshold;
            c.mesh.iso_search = false;
            c.mesh.taubin_iterations = 0;
        }
        c
    }

    /// Checks ranges and finiteness, stage by stage (each stage's rules are beside it); the
    /// message names the field.
    pub fn validate(&self) -> Result<(), ConfigError> {
        let (lo, hi) = GRID_RANGE;
        if self.grid < lo || self.grid > hi {
            return Err(ConfigError::rule(format!(
                "grid: {} is outside the supported range {lo}–{hi}",
                self.grid
            )));
        }
        if self.iters == 0 {
            return Err(ConfigError::rule("iters: must be at least 1"));
        }
        self.targets.validate()?;
        self.field.validate()?;
        self.schedule.validate()?;
        self.render.validate()?;
        self.shape_loss.validate()?;
        self.colour_loss.validate()?;
        self.regularisers.validate()?;
        self.adam.validate()?;
        self.pwa.validate()?;
        self.ivp.validate()?;
        self.pac.validate()?;
        self.scd.validate()?;
        self.mesh.validate()?;
        self.sar.validate()?;
        self.sa.validate()?;
        self.output.validate()
    }

    /// Design render size for a scene image size.
    pub fn render_size(&self, scene_size: [u32; 2]) -> (u32, u32) {
        let w = if self.render.width == 0 {
            2 * self.grid as u32
        } else {
            self.render.width
        };
        let h = ((w as f64) * scene_size[1] as f64 / scene_size[0].max(1) as f64).round() as u32;
        (w, h.max(1))
    }

    /// Points per cube side.
    pub fn points_per_side(&self) -> usize {
        if self.render.points_per_side == 0 {
            (1.17 * self.grid as f32).ceil() as usize
        } else {
            self.render.points_per_side
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn defaults_validate_and_round_trip_through_toml() {
        let c = DesignConfig::default();
        c.validate().unwrap();
        let text = toml::to_string(&c).unwrap();
        assert_eq!(DesignConfig::from_toml(&text).unwrap(), c);
        assert_eq!(c.points_per_side(), 150);
        assert_eq!(c.render_size([256, 256]), (256, 256));
    }

    #[test]
    fn bad_values_are_named() {
        let mut c = DesignConfig {
            grid: 8,
            ..Default::default()
        };
        assert!(c.validate().unwrap_err().to_string().contains("grid"));
        c.grid = 32;
        c.adam.lr = f32::NAN;
        assert!(c.validate().unwrap_err().to_string().contains("adam.lr"));
        let e = DesignConfig::from_toml("[adam]\nlrr = 1.0\n")
            .unwrap_err()
            .to_string();
        assert!(e.contains("lrr"), "{e}");
    }
}
