//! `sar`: Shadow Art Revisited's voxel method (Sadekar, Tiwari, Raman, "Shadow Art Revisited:
//! A Differentiable Rendering Based Approach", WACV 2022), written from its public code
//! (repository kaustubh-sadekar/ShadowArt-Revisited, `voxel/val.py`, `models.py`,
//! `losses.py`, `utills.py`), not copied from it. What it does there:
//!
//! - One density per voxel, `ρ = sigmoid(θ)`, θ initialised to −4 everywhere (no design
//!   region, no schedule, no colour: the colour field is frozen at `sigmoid(1, 0, 0)` and the
//!   red channel of the emission–absorption render is the silhouette, so a fully opaque ray
//!   renders `sigmoid(1) ≈ 0.731`, never 1).
//! - PyTorch3D's emission–absorption raymarcher: per-sample opacity = the trilinear density,
//!   `silhouette = c · (1 − Π_i (1 − ρ_i))`, 150 samples per ray between depths 0.1 and
//!   1.5 × the volume's side from a camera 1.7 sides away: a step of 0.96% of the side
//!   ([`SarConfig::step_fraction`]), which we keep whatever the grid.
//! - Loss per view: `10 · mean((s − t)²) + 10 · mean(|s − t|)` against the binary target `t`
//!   (MS-SSIM weight 0 in the published command).
//! - Adam, lr 0.01, one optimiser step per view per iteration, 600 iterations; at 75% a *new*
//!   Adam with lr × 0.1 (the code re-creates the optimiser, so its moments restart).
//! - Mesh: `cubify` at density 0.05 (see [`SarConfig::threshold`]).
//!
//! Differences here, by necessity: the views are ours (the scene's direct and mirror design
//! views at the nominal angle, rendered at the design's image size: 2 × grid, where the code
//! used 512²), and the targets are the design's masks (the code's Otsu threshold and
//! re-centring `get_props` would move the picture off the view the illusion needs). The
//! renderer's backward pass is written by hand, as the optimizer's own renderer is: no
//! autodiff crate runs a voxel raymarcher on the CPU at this size.

use crate::adam::{Adam, AdamConfig};
use crate::error::ConfigError;
use crate::grid::GridGeometry;
use crate::render::DesignView;
use glam::Vec3;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

/// Shadow Art Revisited's settings (defaults: its voxel code's published command).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct SarConfig {
    /// Iterations (600); each takes one Adam step per view.
    pub iters: usize,
    /// Adam learning rate (0.01), and the factor (0.1) applied from `lr_drop_at` (0.75) of
    /// the iterations on, with fresh Adam moments.
    pub lr: f32,
    pub lr_drop: f32,
    pub lr_drop_at: f32,
    /// Initial logit of every voxel (−4: density 0.018).
    pub init_logit: f32,
    /// Ray-marching step as a share of the volume's side (0.9608%: 150 samples over depths
    /// 0.1 to 2.55 of the code's 1.7-unit volume).
    pub step_fraction: f32,
    /// Rendered value of an opaque ray: the frozen red colour `sigmoid(1)`.
    pub silhouette_colour: f32,
    /// Weights of the squared and the absolute silhouette error (10, 10).
    pub mse_weight: f32,
    pub l1_weight: f32,
    /// Density at which the mesh is extracted (0.05, as its `cubify`).
    pub threshold: f32,
}

impl Default for SarConfig {
    fn default() -> Self {
        SarConfig {
            iters: 600,
            lr: 0.01,
            lr_drop: 0.1,
            lr_drop_at: 0.75,
            init_logit: -4.0,
            step_fraction: (2.55 - 0.1) / 150.0 / 1.7,
            silhouette_colour: 1.0 / (1.0 + (-1.0f32).exp()),
            mse_weight: 10.0,
            l1_weight: 10.0,
            threshold: 0.05,
        }
    }
}

impl SarConfig {
    pub fn validate(&self) -> Result<(), ConfigError> {
        let positive = |name: &str, v: f32| {
            if v.is_finite() && v > 0.0 {
                Ok(())
            } else {
                Err(ConfigError::rule(format!(
                    "sar.{name}: {v} must be positive"
                )))
            }
        };
        if self.iters == 0 {
            return Err(ConfigError::rule("sar.iters: must be at least 1"));
        }
        positive("lr", self.lr)?;
        positive("lr_drop", self.lr_drop)?;
        positive("step_fraction", self.step_fraction)?;
        positive("silhouette_colour", self.silhouette_colour)?;
        for (name, v) in [
            ("lr_drop_at", self.lr_drop_at),
            ("threshold", self.threshold),
        ] {
            if !(v > 0.0 && v < 1.0) {
                return Err(ConfigError::rule(format!(
                    "sar.{name}: {v} must be in (0, 1)"
                )));
            }
        }
        for (name, v) in [
            ("init_logit", self.init_logit),
            ("mse_weight", self.mse_weight),
            ("l1_weight", self.l1_weight),
        ] {
            if !v.is_finite() {
                return Err(ConfigError::rule(format!("sar.{name}: {v} is not finite")));
            }
        }
        Ok(())
    }
}

/// What the optimisation did: the final loss of each view.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct SarReport {
    pub final_loss: [f32; 2],
}

/// Image rows are rendered in this many bands (in parallel, each with its own gradient).
const BANDS: usize = 8;

fn sigmoid(x: f32) -> f32 {
    1.0 / (1.0 + (-x).exp())
}

/// Renders one view's silhouette `s = c · (1 − Π(1 − ρ_i))` and, with `grad_out`, adds the
/// gradient of the view's loss with respect to the density of every voxel into it. Returns
/// the loss.
fn render_view(
    geom: &GridGeometry,
    density: &[f32],
    view: &DesignView,
    mask: &[f32],
    cfg: &SarConfig,
    grad_out: Option<&mut [f32]>,
) -> f32 {
    let (w, h) = (view.camera().width as usize, view.camera().height as usize);
    let pixels = (w * h) as f32;
    let step = cfg.step_fraction * geom.voxel * geom.n as f32;
    let c = cfg.silhouette_colour;
    let want_grad = grad_out.is_some();
    // Rows in a fixed number of bands, each with its own dense gradient, summed in band
    // order after: the same bits whatever the thread count.
    let per_band = h.div_ceil(BANDS);
    let bands: Vec<(f32, Vec<f32>)> = (0..BANDS)
        .into_par_iter()
        .map(|b| {
            let mut loss = 0.0f32;
            let mut grad = if want_grad {
                vec![0.0f32; geom.len()]
            } else {
                Vec::new()
            };
            let mut samples: Vec<(Vec3, f32)> = Vec::new();
            let mut suffix: Vec<f32> = Vec::new();
            for py in (b * per_band)..((b + 1) * per_band).min(h) {
                for px in 0..w {
                    let t = mask[py * w + px];
                    let ray = view.ray(px as f32 + 0.5, py as f32 + 0.5);
                    samples.clear();
                    let mut transmittance = 1.0f32;
                    if let Some((near, far)) = geom.ray_span(ray.origin, ray.dir) {
                        // Samples on the code's lattice of depths, from the first in the box.
                        let mut s = (near / step).ceil() * step;
                        while s < far {
                            let u = geom.world_to_grid(ray.at(s));
                            let rho = geom.sample(density, u.to_array()).clamp(0.0, 1.0);
                            samples.push((u, rho));
                            transmittance *= 1.0 - rho;
                            s += step;
                        }
                    }
                    let e = c * (1.0 - transmittance) - t;
                    loss += cfg.mse_weight * e * e + cfg.l1_weight * e.abs();
                    if !want_grad || samples.is_empty() {
                        continue;
                    }
                    let dl_ds = (cfg.mse_weight * 2.0 * e + cfg.l1_weight * e.signum()) / pixels;
                    // ∂s/∂ρ_i = c · Π_{j<i}(1 − ρ_j) · Π_{j>i}(1 − ρ_j): prefix and suffix
                    // products, so an opaque sample (ρ = 1) needs no division.
                    suffix.clear();
                    suffix.resize(samples.len(), 1.0);
                    let mut acc = 1.0f32;
                    for i in (0..samples.len()).rev() {
                        suffix[i] = acc;
                        acc *= 1.0 - samples[i].1;
                    }
                    let mut prefix = 1.0f32;
                    for (i, &(u, rho)) in samples.iter().enumerate() {
                        let g = dl_ds * c * prefix * suffix[i];
                        prefix *= 1.0 - rho;
                        if g == 0.0 {
                            continue;
                        }
                        let tri = geom.trilinear(u.to_array());
                        for k in 0..8 {
                            let (cc, wk) = tri.corner(k);
                            grad[geom.index(cc[0], cc[1], cc[2])] += g * wk;
                        }
                    }
                }
            }
            (loss / pixels, grad)
        })
        .collect();
    let mut loss = 0.0f32;
    let mut grad: Vec<f32> = Vec::new();
    for (l, g) in bands {
        loss += l;
        if grad.is_empty() {
            grad = g;
        } else {
            for (a, b) in grad.iter_mut().zip(&g) {
                *a += b;
            }
        }
    }
    if let Some(out) = grad_out {
        for (o, g) in out.iter_mut().zip(&grad) {
            *o += g;
        }
    }
    loss
}

/// Optimises the densities as Shadow Art Revisited does for the two views (`masks`: the
/// targets' foreground, 0 or 1, at each view's image size); returns the densities and the
/// report.
pub fn optimise_sar(
    geom: &GridGeometry,
    views: &[DesignView; 2],
    masks: [&[f32]; 2],
    cfg: &SarConfig,
) -> (Vec<f32>, SarReport) {
    let len = geom.len();
    let mut logits = vec![cfg.init_logit; len];
    let adam_cfg = AdamConfig {
        lr: cfg.lr,
        beta1: 0.9,
        beta2: 0.999,
        eps: 1e-8,
        ..AdamConfig::default()
    };
    let mut adam = Adam::new(len);
    let drop_at = (cfg.iters as f32 * cfg.lr_drop_at).round() as usize;
    let mut density = vec![0.0f32; len];
    let mut grad = vec![0.0f32; len];
    let mut final_loss = [0.0f32; 2];
    for it in 0..cfg.iters {
        let lr = if it >= drop_at {
            cfg.lr * cfg.lr_drop
        } else {
            cfg.lr
        };
        if it == drop_at {
            adam = Adam::new(len);
        }
        for v in 0..2 {
            density
                .par_iter_mut()
                .zip(&logits)
                .for_each(|(d, &l)| *d = sigmoid(l));
            grad.par_iter_mut().for_each(|g| *g = 0.0);
            final_loss[v] = render_view(geom, &density, &views[v], masks[v], cfg, Some(&mut grad));
            // Through the sigmoid: ∂ρ/∂θ = ρ(1 − ρ).
            grad.par_iter_mut()
                .zip(&density)
                .for_each(|(g, &d)| *g *= d * (1.0 - d));
            adam.step(
                &adam_cfg,
                lr,
                &mut logits,
                &grad,
                None,
                (f32::MIN, f32::MAX),
            );
        }
    }
    density
        .par_iter_mut()
        .zip(&logits)
        .for_each(|(d, &l)| *d = sigmoid(l));
    (density, SarReport { final_loss })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A 16³ grid in a unit cube seen by an orthographic camera along −z.
    fn setup() -> (GridGeometry, DesignView) {
        let geom = GridGeometry {
            n: 16,
            min: Vec3::splat(-0.5),
            voxel: 1.0 / 16.0,
        };
        let camera = scenes::Camera {
            position: Vec3::new(0.0, 0.0, 3.0),
            look_at: Vec3::ZERO,
            up: Vec3::Y,
            projection: scenes::Projection::Orthographic,
            fov_x_deg: 0.0,
            ortho_width: 1.0,
            width: 16,
            height: 16,
        };
        (geom, DesignView::new(camera, None))
    }

    fn mask(w: usize, h: usize, f: impl Fn(usize, usize) -> bool) -> Vec<f32> {
        (0..w * h).map(|i| f(i % w, i / w) as u8 as f32).collect()
    }

    #[test]
    fn the_hand_written_gradient_matches_finite_differences() {
        let (geom, view) = setup();
        let t = mask(16, 16, |x, y| (4..12).contains(&x) && (5..11).contains(&y));
        let cfg = SarConfig::default();
        let mut density: Vec<f32> = (0..geom.len())
            .map(|i| 0.002 + 0.02 * ((i * 7919) % 97) as f32 / 97.0)
            .collect();
        let mut grad = vec![0.0f32; geom.len()];
        render_view(&geom, &density, &view, &t, &cfg, Some(&mut grad));
        let h = 1e-3f32;
        let mut checked = 0;
        for i in (0..geom.len()).step_by(37) {
            if grad[i].abs() < 1e-6 {
                continue;
            }
            let d0 = density[i];
            density[i] = d0 + h;
            let up = render_view(&geom, &density, &view, &t, &cfg, None);
            density[i] = d0 - h;
            let down = render_view(&geom, &density, &view, &t, &cfg, None);
            density[i] = d0;
            let fd = (up - down) / (2.0 * h);
            assert!(
                (fd - grad[i]).abs() < 2e-2 * grad[i].abs().max(1e-4),
                "voxel {i}: finite difference {fd}, gradient {}",
                grad[i]
            );
            checked += 1;
        }
        assert!(checked > 10, "{checked}");
    }

    #[test]
    fn optimisation_carves_the_target_silhouette() {
        let (geom, view) = setup();
        let t = mask(16, 16, |x, y| (4..12).contains(&x) && (5..11).contains(&y));
        let cfg = SarConfig::default();
        let (density, report) = optimise_sar(&geom, &[view, view], [&t[..], &t[..]], &cfg);
        // Voxel columns through the target turn dense, those beside it clear. (A ray takes
        // ~6.5 samples per voxel here, so a column product of 0.3 renders opaque.)
        let column = |x: usize, y: usize| {
            // Image row 0 is the top: grid y = 15 − image y.
            (0..16)
                .map(|z| density[geom.index(x, 15 - y, z)])
                .fold(1.0, |a, d| a * (1.0 - d))
        };
        assert!(column(8, 8) < 0.3, "inside: transmittance {}", column(8, 8));
        assert!(column(4, 5) < 0.3, "corner: transmittance {}", column(4, 5));
        assert!(
            column(1, 1) > 0.99,
            "outside: transmittance {}",
            column(1, 1)
        );
        assert!(
            column(12, 8) > 0.99,
            "beside: transmittance {}",
            column(12, 8)
        );
        // Opaque rays render sigmoid(1) = 0.731, not 1: the 3/16 of the pixels inside keep
        // 10·0.269² + 10·0.269 = 3.41 each, a loss of 0.64; the rest is the faint outside.
        assert!(
            report.final_loss[0] > 0.63 && report.final_loss[0] < 0.9,
            "{report:?}"
        );
    }

    #[test]
    fn defaults_are_the_published_command() {
        let c = SarConfig::default();
        assert_eq!((c.iters, c.lr, c.threshold), (600, 0.01, 0.05));
        assert!((c.step_fraction * 150.0 * 1.7 - 2.45).abs() < 1e-5);
        assert!((c.silhouette_colour - 0.731_058_6).abs() < 1e-6);
    }
}
