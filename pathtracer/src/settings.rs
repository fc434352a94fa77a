//! The settings of a render ([`RenderSettings`]), with documented defaults and the scene's
//! `[render]` section applied.

use crate::integrator::PathParams;
use crate::material::MirrorCoating;
use crate::render::ViewParams;
use crate::sampling::Sampling;
use crate::world::{self, WorldOptions};
use scenes::{Camera, Scene, ViewKind, ViewerAngle};
use serde::{Deserialize, Serialize};

fn default_views() -> Vec<ViewKind> {
    ViewKind::ALL.to_vec()
}

/// Settings of a render. Defaults: 64 spp, `max_depth` 8, `rr_depth` 5 (Mitsuba 3's), seed 0,
/// the scene's image size, all three views, no fitting, 16-pixel tiles, a constant-reflectance
/// mirror, grey (linear 0.5) for meshes without colours, automatic exposure, fixed sampling.
/// [`RenderSettings::from_scene`] takes spp, depth, seed and exposure from the scene file.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct RenderSettings {
    /// Samples per pixel.
    pub spp: u32,
    /// Longest path in segments, the camera ray counting as the first (Mitsuba 3's meaning).
    pub max_depth: u32,
    /// Segments after which Russian roulette may end a path.
    pub rr_depth: u32,
    /// Upper bound of the Russian-roulette continuation probability (Mitsuba: 0.95).
    pub rr_max_probability: f32,
    /// Seed of every random choice; recorded in render.json.
    pub seed: u64,
    /// Image size [width, height] instead of the scene's `viewer.image_size`.
    pub size: Option<[u32; 2]>,
    /// Views rendered per angle (the command's `--views`).
    pub views: Vec<ViewKind>,
    /// Scale and centre the mesh into the design volume before rendering.
    pub fit: bool,
    /// Side of the square tiles that threads take, pixels.
    pub tile_size: u32,
    pub mirror_coating: MirrorCoating,
    /// sRGB colour of a mesh without vertex colours (0.7354 encodes linear 0.5).
    #[serde(rename = "default_object_color")]
    pub default_object_colour: [f32; 3],
    /// Offset of spawned rays, relative to 1 + the largest coordinate of the hit point.
    /// Default: Mitsuba 3's `RayEpsilon` ([`world::RAY_EPSILON`]); a different offset makes
    /// rays leaving concave creases of fine meshes see different geometry than Mitsuba's.
    pub ray_offset: f32,
    /// PNG exposure in stops; `None` chooses it from the first view rendered.
    pub exposure: Option<f32>,
    /// Automatic exposure maps the log-average luminance to this value.
    pub auto_exposure_key: f32,
    /// How the samples are spent: `spp` in every pixel (default), or adaptively
    /// ([`Sampling::Adaptive`], `spp` being the most a pixel takes).
    pub sampling: Sampling,
}

impl Default for RenderSettings {
    fn default() -> Self {
        RenderSettings {
            spp: 64,
            max_depth: 8,
            rr_depth: 5,
            rr_max_probability: 0.95,
            seed: 0,
            size: None,
            views: default_views(),
            fit: false,
            tile_size: 16,
            mirror_coating: MirrorCoating::Constant,
            default_object_colour: [0.7354; 3],
            ray_offset: world::RAY_EPSILON,
            exposure: None,
            auto_exposure_key: 0.18,
            sampling: Sampling::Fixed,
        }
    }
}

impl RenderSettings {
    /// The defaults, with spp, max_depth, seed and exposure from the scene's `[render]`.
    pub fn from_scene(scene: &Scene) -> Self {
        RenderSettings {
            spp: scene.render.spp,
            max_depth: scene.render.max_depth,
            seed: scene.render.seed,
            exposure: scene.render.exposure,
            ..Default::default()
        }
    }

    /// Problems with the settings, in words (empty when usable).
    pub fn validate(&self) -> Vec<String> {
        let mut p = Vec::new();
        if self.spp == 0 {
            p.push("spp must be at least 1".to_string());
        }
        if self.max_depth == 0 || self.max_depth > scenes::MAX_DEPTH {
            p.push(format!(
                "max_depth {} must lie in 1..={}",
                self.max_depth,
                scenes::MAX_DEPTH
            ));
        }
        if let Some([w, h]) = self.size {
            if w == 0 || h == 0 || w > 16384 || h > 16384 {
                p.push(format!("size {w}x{h}: width and height must be 1..=16384"));
            }
        }
        if self.tile_size == 0 {
            p.push("tile_size must be at least 1".to_string());
        }
        if !(self.rr_max_probability > 0.0 && self.rr_max_probability <= 1.0) {
            p.push(format!(
                "rr_max_probability {} must lie in (0, 1]",
                self.rr_max_probability
            ));
        }
        if !(self.ray_offset.is_finite() && self.ray_offset >= 0.0) {
            p.push(format!(
                "ray_offset {} must be a finite non-negative number",
                self.ray_offset
            ));
        }
        if self.exposure.is_some_and(|e| !e.is_finite()) {
            p.push("exposure must be finite".to_string());
        }
        if let Sampling::Adaptive(a) = &self.sampling {
            p.extend(a.validate());
        }
        p
    }

    pub(crate) fn world_options(&self) -> WorldOptions {
        WorldOptions {
            mirror_coating: self.mirror_coating,
            default_object_colour: self.default_object_colour,
            ray_offset: self.ray_offset,
        }
    }

    pub(crate) fn view_params(&self, stream: u64) -> ViewParams {
        ViewParams {
            spp: self.spp,
            seed: self.seed,
            stream,
            tile_size: self.tile_size,
            path: PathParams {
                max_depth: self.max_depth,
                rr_depth: self.rr_depth,
                rr_max_probability: self.rr_max_probability,
            },
            sampling: self.sampling,
        }
    }

    /// [`RenderSettings::view_params`] for a view of kind `kind`: the hero view takes the
    /// adaptive sampling's `hero_noise_target` where it is set.
    pub(crate) fn view_params_for(&self, kind: ViewKind, stream: u64) -> ViewParams {
        let mut p = self.view_params(stream);
        if let (ViewKind::Hero, Sampling::Adaptive(a)) = (kind, &mut p.sampling) {
            if let Some(e) = a.hero_noise_target {
                a.noise_target = e;
            }
        }
        p
    }

    /// The scene's camera for a view, resized to `size` when set (the horizontal field of
    /// view or orthographic width is kept).
    pub fn camera(&self, scene: &Scene, kind: ViewKind, angle: &ViewerAngle) -> Camera {
        let mut c = scene.camera(kind, angle);
        if let Some([w, h]) = self.size {
            c.width = w;
            c.height = h;
        }
        c
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::path::Path;

    #[test]
    fn settings_load_partially_with_documented_defaults() {
        let s: RenderSettings =
            serde_json::from_str(r#"{"spp": 16, "views": ["mirror"], "mirror_coating": "silver"}"#)
                .unwrap();
        assert_eq!(s.spp, 16);
        assert_eq!(s.views, vec![ViewKind::Mirror]);
        assert_eq!(s.mirror_coating, MirrorCoating::Silver);
        assert_eq!(s.max_depth, 8);
        assert_eq!(s.rr_depth, 5);
        assert!(serde_json::from_str::<RenderSettings>(r#"{"sp": 1}"#).is_err());
        assert!(RenderSettings::default().validate().is_empty());
        let bad = RenderSettings {
            size: Some([0, 10]),
            max_depth: 0,
            ..Default::default()
        };
        assert_eq!(bad.validate().len(), 2);
    }

    #[test]
    fn scene_defaults_carry_over() {
        let mut scene = Scene::parse(
            include_str!("../../scenes/desk_mirror.toml"),
            Path::new("desk.toml"),
        )
        .unwrap();
        scene.render.spp = 3;
        scene.render.exposure = Some(-1.0);
        let s = RenderSettings::from_scene(&scene);
        assert_eq!((s.spp, s.exposure), (3, Some(-1.0)));
        let angle = scenes::sample_angles(&scene.viewer, 1, 0)[0];
        let c = RenderSettings {
            size: Some([64, 32]),
            ..s
        }
        .camera(&scene, ViewKind::Direct, &angle);
        let base = scene.direct_camera(&angle);
        assert_eq!((c.width, c.height), (64, 32));
        assert_eq!(c.fov_x_deg, base.fov_x_deg);
    }
}
