//! Every parameter of every stage, one struct per stage, with documented defaults. The whole
//! tree loads from TOML (`--config FILE`), every field optional; the effective configuration is
//! written into `design.json`. Defaults follow the published code (DESIGN.md §8) unless a field
//! says why it differs.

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
    /// Plain differentiable silhouette optimisation (BCE + IoU), no stabilisers, no colour.
    Sar,
    /// Shadow-art visual hull of the two silhouettes, largest component, colours by projection.
    Sa,
}

impl Method {
    pub fn name(self) -> &'static str {
        match self {
            Method::Automia => "automia",
            Method::AutomiaDual => "automia-dual",
            Method::Sar => "sar",
            Method::Sa => "sa",
        }
    }

    pub fn parse(s: &str) -> Option<Method> {
        match s {
            "automia" => Some(Method::Automia),
            "automia-dual" => Some(Method::AutomiaDual),
            "sar" => Some(Method::Sar),
            "sa" => Some(Method::Sa),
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

/// The optimised grid: initialisation and the design region.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct FieldConfig {
    /// Initial logit inside the centred init cube (default 1.5).
    pub init_inside: f32,
    /// Initial logit elsewhere (default −1.0).
    pub init_outside: f32,
    /// Side of the centred init cube as a share of the grid (default 0.85).
    pub init_fraction: f32,
    /// Side of the centred design region as a share of the grid (default 0.95); voxels outside
    /// are masked to zero density, which also keeps the marching surface closed.
    pub design_fraction: f32,
    /// Initial colour of every voxel, sRGB (default mid grey).
    pub init_colour: [f32; 3],
}

impl Default for FieldConfig {
    fn default() -> Self {
        FieldConfig {
            init_inside: 1.5,
            init_outside: -1.0,
            init_fraction: 0.85,
            design_fraction: 0.95,
            init_colour: [0.5, 0.5, 0.5],
        }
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
        }
    }
}

/// The differentiable emission–absorption renderer.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct RenderConfig {
    /// Design render width in pixels; 0 means 2 × grid, as the released code. The height
    /// follows the scene's image aspect.
    pub width: u32,
    /// Points per ray across the cube's side; 0 means ⌈1.17 × grid⌉ (150 at 128³, as the
    /// released code). The spacing is `extent / points`, also along longer diagonal chords.
    pub points_per_side: usize,
    /// Camera rays per view and iteration (a stratified Monte-Carlo batch, as PyTorch3D's
    /// MonteCarloRaysampler), rounded up to a square number. A full 2N × 2N image every
    /// iteration is too slow on a CPU; default 4096.
    pub rays_per_view: usize,
    /// Early ray termination: stop marching once the transmittance falls below this (1e-3).
    pub termination_transmittance: f32,
    /// Empty-space skipping: blocks whose largest density is below this are skipped (1e-4).
    pub skip_density: f32,
    /// Side in voxels of the occupancy blocks used for skipping (default 4).
    pub block_size: usize,
    /// Share of the scene's viewer ranges the per-iteration angle is drawn from, centred on
    /// the nominal angle (0.3; 1: the whole range; 0: the nominal angle only, as the paper's
    /// fixed views). 0.3 rather than 1 because measured over the whole range a design trained
    /// on the whole range holds worse, not better, once strokes are thin: at 64³ and SS over
    /// 6 sampled angles, a CJK pair scores 0.686 with 0.3, 0.654 with 0, 0.357 with 1; Latin
    /// 0.817 / 0.801 (0.3 / 1), emoji 0.655 / 0.649, digits 0.911 / 0.915.
    pub angle_spread: f32,
    /// Jitter each training ray's first point within one step (stratified sampling along the
    /// ray, which removes banding); renders for previews and metrics never jitter.
    pub jitter: bool,
}

impl Default for RenderConfig {
    fn default() -> Self {
        RenderConfig {
            width: 0,
            points_per_side: 0,
            rays_per_view: 4096,
            termination_transmittance: 1e-3,
            skip_density: 1e-4,
            block_size: 4,
            angle_spread: 0.3,
            jitter: true,
        }
    }
}

/// The shape loss `bce·BCE(weighted) + iou·softIoU + w_out·outside + fill·fill`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct ShapeLossConfig {
    pub bce: f32,
    pub iou: f32,
    /// Weight of the far-weighted outside term at the start (default 1) …
    pub outside_start: f32,
    /// … ramping linearly to this (default 4) over the last `outside_ramp` share (0.2).
    pub outside_end: f32,
    pub outside_ramp: f32,
    pub fill: f32,
    /// Pixel edge emphasis of the BCE: weight `1 + edge_gain·exp(−d_edge / edge_scale)`,
    /// `d_edge` the distance in pixels to the target's boundary (defaults 1 and 2 px).
    pub edge_gain: f32,
    pub edge_scale: f32,
    /// Alpha clamp of the BCE's logarithms (default 1e-4).
    pub eps: f32,
}

impl Default for ShapeLossConfig {
    fn default() -> Self {
        ShapeLossConfig {
            bce: 1.0,
            iou: 0.2,
            outside_start: 1.0,
            outside_end: 4.0,
            outside_ramp: 0.2,
            fill: 0.3,
            edge_gain: 1.0,
            edge_scale: 2.0,
            eps: 1e-4,
        }
    }
}

/// The colour losses.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct ColourLossConfig {
    /// L1 to the target colour on the target foreground (default 1).
    pub l1: f32,
    /// Weight of the cross term `mutual − wrong_factor·wrong` (default 0.1): `mutual` is the
    /// L1 to the view's own target, `wrong` the (hinged) L1 distance to the other view's mean
    /// foreground colour, which penalises the other picture's colours showing up.
    pub cross: f32,
    /// (default 0.5)
    pub wrong_factor: f32,
    /// The `wrong` distance counts at most this much (default 0.25), so the term only pushes
    /// a colour away from the other picture's until it is clearly different.
    pub wrong_margin: f32,
    /// Colour total variation over occupied neighbouring voxels (default 0.1).
    pub tv: f32,
}

impl Default for ColourLossConfig {
    fn default() -> Self {
        ColourLossConfig {
            l1: 1.0,
            cross: 0.1,
            wrong_factor: 0.5,
            wrong_margin: 0.25,
            tv: 0.1,
        }
    }
}

/// Grid regularisers on the density.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct RegulariserConfig {
    /// Laplacian smoothness weight at the start, decaying linearly to 0 at the end (0.05).
    pub laplacian: f32,
    /// Total-variation weight at the start, decaying linearly to 0 at the end (0.01).
    pub tv: f32,
    /// Sparsity (mean occupancy) outside the interior, ramped in from `ramp_from` (0.01).
    pub sparsity: f32,
    /// Binarisation `o(1 − o)` outside the interior, ramped in from `ramp_from` (0.02).
    pub binarisation: f32,
    /// Share of the iterations after which sparsity and binarisation ramp in (0.4) …
    pub ramp_from: f32,
    /// … reaching full weight this share later (0.2).
    pub ramp_length: f32,
    /// Smoothing of |x| in the TV terms, `sqrt(x² + eps²)` (1e-3).
    pub tv_eps: f32,
}

impl Default for RegulariserConfig {
    fn default() -> Self {
        RegulariserConfig {
            laplacian: 0.05,
            tv: 0.01,
            sparsity: 0.01,
            binarisation: 0.02,
            ramp_from: 0.4,
            ramp_length: 0.2,
            tv_eps: 1e-3,
        }
    }
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct AdamConfig {
    /// Learning rate of the logits (0.05).
    pub lr: f32,
    /// Learning rate of the colours relative to `lr` (1).
    pub colour_lr_factor: f32,
    pub beta1: f32,
    pub beta2: f32,
    pub eps: f32,
}

impl Default for AdamConfig {
    fn default() -> Self {
        AdamConfig {
            lr: 0.05,
            colour_lr_factor: 1.0,
            beta1: 0.9,
            beta2: 0.999,
            eps: 1e-8,
        }
    }
}

/// PWA: progressive (distance-)weighted shape loss.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct PwaConfig {
    pub enabled: bool,
    /// Far weight `1 + (w_max − 1)(d / d_max)^q` (w_max 3, q 1.5), `d` the distance in
    /// pixels to the target mask, `d_max` its largest value in the image. Off: weight 1.
    pub w_max: f32,
    pub q: f32,
}

impl Default for PwaConfig {
    fn default() -> Self {
        PwaConfig {
            enabled: true,
            w_max: 3.0,
            q: 1.5,
        }
    }
}

/// IVP: interior volume preservation.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct IvpConfig {
    pub enabled: bool,
    /// A voxel is occupied when its occupancy `sigmoid(t1·logit − b)` exceeds this (0.4).
    pub occupied: f32,
    /// A voxel is interior when its `kernel`³ neighbourhood is all occupied (5).
    pub kernel: usize,
    /// Occupancy floor enforced in the interior: loss `weight · mean(relu(floor − o)²)`.
    pub floor: f32,
    pub weight: f32,
    /// Recompute the interior every this many iterations (10).
    pub update_every: usize,
}

impl Default for IvpConfig {
    fn default() -> Self {
        IvpConfig {
            enabled: true,
            occupied: 0.4,
            kernel: 5,
            floor: 0.6,
            weight: 0.1,
            update_every: 10,
        }
    }
}

/// PAC: pruning by component scores.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct PacConfig {
    pub enabled: bool,
    /// Run every this many iterations (100) …
    pub every: usize,
    /// … after this share of the iterations (0.6).
    pub start: f32,
    /// Components are 26-connected sets of voxels with density > max(min_threshold,
    /// t2_factor·T2) (0.15, 0.3).
    pub min_threshold: f32,
    pub t2_factor: f32,
    /// Components under this share of the grid's voxels are dropped unscored (0.001).
    pub min_size: f32,
    /// Score `iou·IoU − out·Out − fill·Fill + size·ln(size / largest)` (1, 1, 0.3, 0.05).
    pub w_iou: f32,
    pub w_out: f32,
    pub w_fill: f32,
    pub w_size: f32,
    /// Keep at most this many components (4) with a score of at least `min_score` (0.1);
    /// the best one is always kept.
    pub keep: usize,
    pub min_score: f32,
    /// Voxels with fewer occupied 26-neighbours than this are dropped (4).
    pub min_neighbours: usize,
    /// Final PAC before meshing at this occupancy (0.4).
    pub final_threshold: f32,
    /// Removed voxels get this logit (−8: occupancy about 0.0003 at t1 = 1).
    pub removed_logit: f32,
    /// Components are scored at the design resolution divided by this (2).
    pub score_downsample: u32,
}

impl Default for PacConfig {
    fn default() -> Self {
        PacConfig {
            enabled: true,
            every: 100,
            start: 0.6,
            min_threshold: 0.15,
            t2_factor: 0.3,
            min_size: 0.001,
            w_iou: 1.0,
            w_out: 1.0,
            w_fill: 0.3,
            w_size: 0.05,
            keep: 4,
            min_score: 0.1,
            min_neighbours: 4,
            final_threshold: 0.4,
            removed_logit: -8.0,
            score_downsample: 2,
        }
    }
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum ScdMode {
    /// Shape, joint (colour weighted by `joint_colour_weight`), colour: the paper.
    #[default]
    ThreeStage,
    /// Shape only, then colour only with density frozen: the released code.
    TwoStage,
}

/// SCD: staged shape/colour decoupling.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct ScdConfig {
    /// Off: one joint stage, every loss and every parameter from the first iteration.
    pub enabled: bool,
    pub mode: ScdMode,
    /// Share of the iterations at which the shape stage ends (three-stage 0.5; the two-stage
    /// form uses `two_stage_shape_end`, 0.6 as the released code).
    pub shape_end: f32,
    /// Share at which the joint stage ends (0.7).
    pub joint_end: f32,
    pub two_stage_shape_end: f32,
    /// Colour loss weight λ in the joint stage (0.5).
    pub joint_colour_weight: f32,
    /// Colour learning rate multiplier in the colour-only stage (2, as the released code).
    pub colour_stage_lr_factor: f32,
}

impl Default for ScdConfig {
    fn default() -> Self {
        ScdConfig {
            enabled: true,
            mode: ScdMode::ThreeStage,
            shape_end: 0.5,
            joint_end: 0.7,
            two_stage_shape_end: 0.6,
            joint_colour_weight: 0.5,
            colour_stage_lr_factor: 2.0,
        }
    }
}

/// From the final grid to the printed mesh.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct MeshConfig {
    /// Iso level on the occupancy `sigmoid(t1·logit − b)` (0.5).
    pub iso: f32,
    /// Taubin smoothing passes (each a λ and a μ step; 15), λ 0.5, μ −0.53.
    pub taubin_iterations: usize,
    pub taubin_lambda: f32,
    pub taubin_mu: f32,
    /// Colours are sampled this many voxels inside along the normal (0.75), so thin-surface
    /// colours come from the outer solid voxels.
    pub colour_inset: f32,
    /// Share of the triangles to keep by decimation, in (0, 1] (1: no decimation).
    pub decimate: f32,
    /// Largest surface deviation decimation may cause, in voxels (0.5).
    pub decimate_max_error: f32,
    /// Weight of a full-scale sRGB colour change against one voxel of deviation (1), so
    /// colour edges survive decimation.
    pub decimate_colour_weight: f32,
}

impl Default for MeshConfig {
    fn default() -> Self {
        MeshConfig {
            iso: 0.5,
            taubin_iterations: 15,
            taubin_lambda: 0.5,
            taubin_mu: -0.53,
            colour_inset: 0.75,
            decimate: 1.0,
            decimate_max_error: 0.5,
            decimate_colour_weight: 1.0,
        }
    }
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct OutputConfig {
    /// Loss log entry every this many iterations (10).
    pub log_every: usize,
    /// Checkpoint every this many iterations (200; 0: only at the end). A 128³ checkpoint
    /// holds about 100 MB (logits, colours and Adam moments).
    pub checkpoint_every: usize,
    /// Stop after this many iterations in this session, leaving a checkpoint to resume from
    /// (0: run to the end). Splits long runs into slices.
    pub stop_after: usize,
}

impl Default for OutputConfig {
    fn default() -> Self {
        OutputConfig {
            log_every: 10,
            checkpoint_every: 200,
            stop_after: 0,
        }
    }
}

impl DesignConfig {
    /// Parses a TOML override file: every field optional, unknown keys refused.
    pub fn from_toml(text: &str) -> Result<DesignConfig, String> {
        toml::from_str(text).map_err(|e| e.to_string().trim_end().to_string())
    }

    /// Applies the method's fixed settings: `sar` turns off every stabiliser, the colour
    /// losses and the extra shape terms.
    pub fn effective(&self) -> DesignConfig {
        let mut c = self.clone();
        if c.method == Method::Sar {
            c.pac.enabled = false;
            c.pwa.enabled = false;
            c.ivp.enabled = false;
            c.scd.enabled = false;
            c.shape_loss.outside_start = 0.0;
            c.shape_loss.outside_end = 0.0;
            c.shape_loss.fill = 0.0;
            c.shape_loss.edge_gain = 0.0;
            c.colour_loss.l1 = 0.0;
            c.colour_loss.cross = 0.0;
            c.colour_loss.tv = 0.0;
            c.regularisers = RegulariserConfig {
                laplacian: 0.0,
                tv: 0.0,
                sparsity: 0.0,
                binarisation: 0.0,
                ..c.regularisers
            };
        }
        c
    }

    /// Checks ranges and finiteness; the message names the field.
    pub fn validate(&self) -> Result<(), String> {
        let (lo, hi) = GRID_RANGE;
        if self.grid < lo || self.grid > hi {
            return Err(format!(
                "grid: {} is outside the supported range {lo}–{hi}",
                self.grid
            ));
        }
        if self.iters == 0 {
            return Err("iters: must be at least 1".into());
        }
        let mut floats: Vec<(&str, f32)> = vec![
            ("targets.alpha_threshold", self.targets.alpha_threshold),
            (
                "targets.background_tolerance",
                self.targets.background_tolerance,
            ),
            ("targets.max_foreground", self.targets.max_foreground),
            (
                "targets.width_ratio_warning",
                self.targets.width_ratio_warning,
            ),
            (
                "targets.detail_iou_warning",
                self.targets.detail_iou_warning,
            ),
            ("field.init_inside", self.field.init_inside),
            ("field.init_outside", self.field.init_outside),
            ("field.init_fraction", self.field.init_fraction),
            ("field.design_fraction", self.field.design_fraction),
            ("schedule.lr_decay_at", self.schedule.lr_decay_at),
            ("schedule.lr_decay", self.schedule.lr_decay),
            (
                "render.termination_transmittance",
                self.render.termination_transmittance,
            ),
            ("render.skip_density", self.render.skip_density),
            ("render.angle_spread", self.render.angle_spread),
            ("shape_loss.bce", self.shape_loss.bce),
            ("shape_loss.iou", self.shape_loss.iou),
            ("shape_loss.outside_start", self.shape_loss.outside_start),
            ("shape_loss.outside_end", self.shape_loss.outside_end),
            ("shape_loss.outside_ramp", self.shape_loss.outside_ramp),
            ("shape_loss.fill", self.shape_loss.fill),
            ("shape_loss.edge_gain", self.shape_loss.edge_gain),
            ("shape_loss.edge_scale", self.shape_loss.edge_scale),
            ("shape_loss.eps", self.shape_loss.eps),
            ("colour_loss.l1", self.colour_loss.l1),
            ("colour_loss.cross", self.colour_loss.cross),
            ("colour_loss.wrong_factor", self.colour_loss.wrong_factor),
            ("colour_loss.wrong_margin", self.colour_loss.wrong_margin),
            ("colour_loss.tv", self.colour_loss.tv),
            ("regularisers.laplacian", self.regularisers.laplacian),
            ("regularisers.tv", self.regularisers.tv),
            ("regularisers.sparsity", self.regularisers.sparsity),
            ("regularisers.binarisation", self.regularisers.binarisation),
            ("regularisers.ramp_from", self.regularisers.ramp_from),
            ("regularisers.ramp_length", self.regularisers.ramp_length),
            ("regularisers.tv_eps", self.regularisers.tv_eps),
            ("adam.lr", self.adam.lr),
            ("adam.colour_lr_factor", self.adam.colour_lr_factor),
            ("adam.beta1", self.adam.beta1),
            ("adam.beta2", self.adam.beta2),
            ("adam.eps", self.adam.eps),
            ("pwa.w_max", self.pwa.w_max),
            ("pwa.q", self.pwa.q),
            ("ivp.occupied", self.ivp.occupied),
            ("ivp.floor", self.ivp.floor),
            ("ivp.weight", self.ivp.weight),
            ("pac.start", self.pac.start),
            ("pac.min_threshold", self.pac.min_threshold),
            ("pac.t2_factor", self.pac.t2_factor),
            ("pac.min_size", self.pac.min_size),
            ("pac.w_iou", self.pac.w_iou),
            ("pac.w_out", self.pac.w_out),
            ("pac.w_fill", self.pac.w_fill),
            ("pac.w_size", self.pac.w_size),
            ("pac.min_score", self.pac.min_score),
            ("pac.final_threshold", self.pac.final_threshold),
            ("pac.removed_logit", self.pac.removed_logit),
            ("scd.shape_end", self.scd.shape_end),
            ("scd.joint_end", self.scd.joint_end),
            ("scd.two_stage_shape_end", self.scd.two_stage_shape_end),
            ("scd.joint_colour_weight", self.scd.joint_colour_weight),
            (
                "scd.colour_stage_lr_factor",
                self.scd.colour_stage_lr_factor,
            ),
            ("mesh.iso", self.mesh.iso),
            ("mesh.taubin_lambda", self.mesh.taubin_lambda),
            ("mesh.taubin_mu", self.mesh.taubin_mu),
            ("mesh.colour_inset", self.mesh.colour_inset),
            ("mesh.decimate", self.mesh.decimate),
            ("mesh.decimate_max_error", self.mesh.decimate_max_error),
            (
                "mesh.decimate_colour_weight",
                self.mesh.decimate_colour_weight,
            ),
        ];
        for c in self.field.init_colour {
            floats.push(("field.init_colour", c));
        }
        for (i, p) in self.schedule.phases.iter().enumerate() {
            for v in [p.until, p.t1[0], p.t1[1], p.t2[0], p.t2[1], p.b[0], p.b[1]] {
                if !v.is_finite() {
                    return Err(format!("schedule.phases[{i}]: non-finite value {v}"));
                }
            }
        }
        for (name, v) in floats {
            if !v.is_finite() {
                return Err(format!("{name}: non-finite value {v}"));
            }
        }
        let unit = |name: &str, v: f32| -> Result<(), String> {
            if (0.0..=1.0).contains(&v) {
                Ok(())
            } else {
                Err(format!("{name}: {v} must lie in [0, 1]"))
            }
        };
        unit("field.init_fraction", self.field.init_fraction)?;
        unit("field.design_fraction", self.field.design_fraction)?;
        unit("targets.max_foreground", self.targets.max_foreground)?;
        unit("mesh.iso", self.mesh.iso)?;
        unit("render.angle_spread", self.render.angle_spread)?;
        if !(self.mesh.decimate > 0.0 && self.mesh.decimate <= 1.0) {
            return Err(format!(
                "mesh.decimate: {} must lie in (0, 1] (the share of triangles to keep)",
                self.mesh.decimate
            ));
        }
        if self.mesh.decimate_max_error < 0.0 || self.mesh.decimate_colour_weight < 0.0 {
            return Err(
                "mesh.decimate_max_error and mesh.decimate_colour_weight must not be negative"
                    .into(),
            );
        }
        unit("ivp.occupied", self.ivp.occupied)?;
        unit("pac.final_threshold", self.pac.final_threshold)?;
        if self.field.design_fraction <= 0.0 {
            return Err("field.design_fraction: must be positive".into());
        }
        if self.schedule.phases.is_empty() {
            return Err("schedule.phases: at least one phase is needed".into());
        }
        let mut prev = 0.0;
        for (i, p) in self.schedule.phases.iter().enumerate() {
            if p.until <= prev || p.until > 1.0 + 1e-6 {
                return Err(format!(
                    "schedule.phases[{i}].until: {} must increase and end at most at 1",
                    p.until
                ));
            }
            if p.t2[0] <= 0.0 || p.t2[1] <= 0.0 || p.t1[0] <= 0.0 || p.t1[1] <= 0.0 {
                return Err(format!("schedule.phases[{i}]: t1 and t2 must be positive"));
            }
            prev = p.until;
        }
        if self.render.rays_per_view == 0 {
            return Err("render.rays_per_view: must be at least 1".into());
        }
        if self.render.block_size == 0 {
            return Err("render.block_size: must be at least 1".into());
        }
        if self.render.width != 0 && self.render.width < 8 {
            return Err(format!(
                "render.width: {} is too small (at least 8)",
                self.render.width
            ));
        }
        if self.ivp.kernel.is_multiple_of(2) {
            return Err(format!("ivp.kernel: {} must be odd", self.ivp.kernel));
        }
        if self.ivp.update_every == 0 || self.pac.every == 0 || self.output.log_every == 0 {
            return Err(
                "ivp.update_every, pac.every and output.log_every must be at least 1".into(),
            );
        }
        if self.pac.score_downsample == 0 {
            return Err("pac.score_downsample: must be at least 1".into());
        }
        if self.scd.shape_end > self.scd.joint_end {
            return Err("scd.shape_end: must not exceed scd.joint_end".into());
        }
        if self.adam.lr <= 0.0 {
            return Err("adam.lr: must be positive".into());
        }
        if self.targets.max_supersample == 0 {
            return Err("targets.max_supersample: must be at least 1".into());
        }
        Ok(())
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
        assert!(c.validate().unwrap_err().contains("grid"));
        c.grid = 32;
        c.adam.lr = f32::NAN;
        assert!(c.validate().unwrap_err().contains("adam.lr"));
        let e = DesignConfig::from_toml("[adam]\nlrr = 1.0\n").unwrap_err();
        assert!(e.contains("lrr"), "{e}");
    }
}
