//! The differentiable renderer's parameters (resolution, rays, march cut-offs, angles).

use crate::error::ConfigError;
use serde::{Deserialize, Serialize};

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
    /// Share of the scene's viewer ranges the per-iteration angles are drawn from, centred
    /// on the nominal angle (0.3; 1: the whole range; 0: the nominal angle only, as the
    /// paper's fixed views). The trade-off, measured at 64³ on five generated pairs
    /// (PERFORMANCE.md, "Robust over the viewing range"): path-traced SS at the nominal view
    /// 0.890 with 0.3 and 0.852 with 1, over the range 0.795 and 0.814, NL 0.074 and 0.024.
    pub angle_spread: f32,
    /// Viewer angles per iteration (1): the batch's rays are shared among them, so an
    /// iteration costs the same. With more than one, `robust_share` can protect the worst.
    pub angles_per_iteration: usize,
    /// Robust objective over the iteration's angles (0). The angles are ranked by their
    /// soft IoU; each of the worst quarter (q = ⌈K/4⌉ angles) weighs (1 − r) + r·K/q and
    /// every other 1 − r (r = robust_share), so the weights average 1: 0 is the plain mean
    /// over the angles, 1 trains on the worst quarter only.
    pub robust_share: f32,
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
            angles_per_iteration: 1,
            robust_share: 0.0,
            jitter: true,
        }
    }
}

impl RenderConfig {
    pub fn validate(&self) -> Result<(), ConfigError> {
        ConfigError::finite(&[
            (
                "render.termination_transmittance",
                self.termination_transmittance,
            ),
            ("render.skip_density", self.skip_density),
            ("render.angle_spread", self.angle_spread),
            ("render.robust_share", self.robust_share),
        ])?;
        ConfigError::unit("render.angle_spread", self.angle_spread)?;
        ConfigError::unit("render.robust_share", self.robust_share)?;
        if !(1..=16).contains(&self.angles_per_iteration) {
            return Err(ConfigError::rule(format!(
                "render.angles_per_iteration: {} must lie in 1..=16",
                self.angles_per_iteration
            )));
        }
        if self.rays_per_view == 0 {
            return Err(ConfigError::rule(
                "render.rays_per_view: must be at least 1",
            ));
        }
        if self.block_size == 0 {
            return Err(ConfigError::rule("render.block_size: must be at least 1"));
        }
        if self.width != 0 && self.width < 8 {
            return Err(ConfigError::rule(format!(
                "render.width: {} is too small (at least 8)",
                self.width
            )));
        }
        Ok(())
    }
}
