//! How a render spends its samples ([`Sampling`]), recorded in render.json's settings.
//!
//! - [`Sampling::Fixed`] (the default): `spp` full path samples in every pixel, every AOV
//!   averaged over them. The Mitsuba cross-check and `mia render` use it.
//! - [`Sampling::Adaptive`]: two passes per view. The geometry AOVs the metrics read (the
//!   tags, albedo, depth, normal) come from camera rays alone (and the mirror's reflected
//!   ray), taken in stratified batches until every sample of a pixel agrees on what it sees
//!   or `geometry_max_spp` is reached: pixels inside one surface stop after the first batch,
//!   only silhouette pixels take more. Radiance (the picture people look at) is path traced
//!   adaptively: every pixel takes `radiance_min_spp` samples, then batches more until the
//!   standard error of its luminance is at most `noise_target` times its luminance (floored
//!   at `noise_floor` times the image's mean luminance, so that dark corners do not eat the
//!   budget) or it has the render's `spp`. Every decision is made per pixel from that
//!   pixel's own samples and the image mean after the first pass, so the images stay
//!   bit-identical for any thread count. The hero view can have a noise target of its own
//!   (`hero_noise_target`): `mia verify` gives the picture people look at more samples than
//!   the direct and mirror views, whose pictures are secondary (their metrics come from the
//!   geometry pass).

use serde::{Deserialize, Serialize};

/// Parameters of [`Sampling::Adaptive`]. Defaults: geometry in batches of 4 up to 64 spp;
/// radiance from 4 spp, noise target 0.25 with a floor of 0.25 of the image mean, in batches
/// of 4, up to the render's `spp`; the hero view like the others.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct AdaptiveSampling {
    /// Camera samples per batch of the geometry pass (a square number stratifies the pixel
    /// into that many cells: 4 = 2×2).
    pub geometry_batch: u32,
    /// Most camera samples of a pixel in the geometry pass.
    pub geometry_max_spp: u32,
    /// Path samples every pixel takes in the radiance pass; 0 skips radiance (rgb and
    /// variance stay zero: a metrics-only render).
    pub radiance_min_spp: u32,
    /// Path samples per further batch of the radiance pass.
    pub radiance_batch: u32,
    /// Relative standard error of a pixel's luminance at which it stops.
    pub noise_target: f32,
    /// The luminance the relative error is taken of is at least this share of the image's
    /// mean luminance (after the first pass).
    pub noise_floor: f32,
    /// Noise target of the hero view (object and mirror in one frame: the picture people
    /// look at); `None`: `noise_target`.
    pub hero_noise_target: Option<f32>,
}

impl Default for AdaptiveSampling {
    fn default() -> Self {
        AdaptiveSampling {
            geometry_batch: 4,
            geometry_max_spp: 64,
            radiance_min_spp: 4,
            radiance_batch: 4,
            noise_target: 0.25,
            noise_floor: 0.25,
            hero_noise_target: None,
        }
    }
}

/// How the samples of a view are spent (see the module documentation).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, Default)]
#[serde(tag = "mode", rename_all = "snake_case", deny_unknown_fields)]
pub enum Sampling {
    /// `spp` full path samples per pixel for every AOV.
    #[default]
    Fixed,
    /// Geometry AOVs until the samples agree, radiance to a noise target (at most `spp`).
    Adaptive(AdaptiveSampling),
}

impl AdaptiveSampling {
    /// Problems with the parameters, in words (empty when usable).
    pub fn validate(&self) -> Vec<String> {
        let mut p = Vec::new();
        if self.geometry_batch == 0 || self.geometry_max_spp < self.geometry_batch {
            p.push(format!(
                "sampling: geometry_batch {} must be at least 1 and at most geometry_max_spp {}",
                self.geometry_batch, self.geometry_max_spp
            ));
        }
        if self.radiance_batch == 0 {
            p.push("sampling: radiance_batch must be at least 1".to_string());
        }
        if !(self.noise_target.is_finite() && self.noise_target > 0.0) {
            p.push(format!(
                "sampling: noise_target {} must be a positive number",
                self.noise_target
            ));
        }
        if let Some(e) = self.hero_noise_target {
            if !(e.is_finite() && e > 0.0) {
                p.push(format!(
                    "sampling: hero_noise_target {e} must be a positive number"
                ));
            }
        }
        if !(self.noise_floor.is_finite() && self.noise_floor >= 0.0) {
            p.push(format!(
                "sampling: noise_floor {} must be a non-negative number",
                self.noise_floor
            ));
        }
        p
    }
}

/// Samples a render actually took (render.json's per-view `samples`).
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct SampleCounts {
    /// Full path samples (radiance).
    pub paths: u64,
    /// Camera samples of the geometry pass (0 with fixed sampling: the paths gave the AOVs).
    pub geometry: u64,
    /// Mean path samples per pixel.
    pub mean_spp: f64,
    /// Mean geometry samples per pixel.
    pub mean_geometry_spp: f64,
}
