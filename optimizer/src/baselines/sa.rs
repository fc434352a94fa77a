//! `sa`: shadow art (Mitra & Pauly, "Shadow Art", SIGGRAPH Asia 2009), adapted to a direct
//! view and a mirror view — the paper's "SA" baseline (docs/baselines.md says what is adapted
//! and why).
//!
//! Shadow art takes binary images and their projections. The images are generally
//! inconsistent: no object casts all of them, because a pixel of one image can lie on a ray
//! that meets no point the other images' cones keep. The method finds small, smooth 2D
//! deformations of the images that remove those conflicts, then carves the shadow hull (the
//! intersection of the cones) of the deformed images. Here:
//!
//! - **Projections**: the two design views at the nominal angle (`render::DesignView`): the
//!   direct camera, and the mirror camera reflected by the mirror plane. A silhouette seen
//!   from an eye is the shadow cast by a point light at that eye, so the perspective views
//!   are shadow art's point lights; the mirror view's light is the reflected eye.
//! - **Cones and inconsistency**: the cone of a view is the set of voxels (inside the design
//!   region) whose centre projects into its (deformed) mask — the visual hull of `hull.rs` is
//!   the intersection of the two cones. A foreground pixel of view A is *inconsistent* when
//!   its ray, marched through the grid, meets no voxel of B's cone (and the same with A and B
//!   swapped); it is counted when it lies more than [`SaConfig::tolerance_px`] from the
//!   nearest consistent pixel (voxel-centre projection leaves a pixel of slack at edges).
//! - **Deformation**: per image a coarse control grid of displacements (`warp.rs`),
//!   interpolated bilinearly, `φ(x) = x + u(x)`; the deformed mask is `M(φ⁻¹(y))`. The
//!   energy per image is `Σ_x D(φ(x))² / h²` over its foreground pixels (D the distance to
//!   the supported pixels, h the node spacing) plus
//!   `arap_weight` times the as-rigid-as-possible energy of the control cells plus
//!   `size_weight · Σ|d|²` (the warp stays small). Adam minimises it, the cones (and so D)
//!   recomputed after every step: each image moves its unsupported parts into the region the
//!   other image's cone covers. The iterate with the fewest inconsistent pixels is kept; the
//!   loop stops as soon as there are none. Nothing is random.
//! - **Result**: the visual hull of the deformed silhouettes, largest component.
//!
//! Not carried over: the paper's interactive sculpting tools (brush, ray, erosion) that edit
//! the hull afterwards, and its choice among several light setups; the colour of the mesh is
//! projected from the targets (`projection_colours`) only so that renders look like them.

use super::hull::cone;
use super::warp::ControlGrid;
use crate::adam::{Adam, AdamConfig};
use crate::distance::distance_to;
use crate::error::{ConfigError, DesignError};
use crate::grid::GridGeometry;
use crate::render::DesignView;
use crate::targets::Target;
use glam::Vec3;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

/// Shadow art's settings (method `sa` only). The paper publishes no numbers for its
/// deformation; the defaults are ours and say why.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct SaConfig {
    /// Most Adam steps of the deformation (default 80: on the five generated pairs at 64³ the
    /// kept step was 1–29; 40 or 25 steps kept 4–42% more inconsistent pixels, measured with
    /// the rate decaying to 0.1).
    pub iters: usize,
    /// Control-grid cells across the image width (default 16: 16 px cells at 256² renders,
    /// coarse enough that the warp stays smooth, fine enough to move a stroke).
    pub control_cells: usize,
    /// Adam learning rate, pixels per step (default 0.5), decaying geometrically to
    /// `lr · lr_final_factor` at the last step.
    pub lr: f32,
    /// (default 1: constant; a decay to 0.1 kept 7–23% more inconsistent pixels on three of
    /// the generated pairs at 64³, for 7–15% smaller mean warps)
    pub lr_final_factor: f32,
    /// Weight of the as-rigid-as-possible energy against the inconsistency term (default 0.3:
    /// a 0.5-wide bar against a 0.2-wide one at 64³ kept 47% of its inconsistent pixels at 1,
    /// 28% at 0.3, and the deformed bar's IoU with the original fell from 0.67 to 0.57;
    /// docs/baselines.md).
    pub arap_weight: f32,
    /// Weight of `Σ|d|²` over the control nodes, keeping the warp small (default 0.01).
    pub size_weight: f32,
    /// Largest displacement of a control node per axis, as a share of the image width
    /// (default 0.15: room to narrow a picture by 30%, the most the paper's width rule
    /// asks of a pair, `targets.width_ratio_warning`).
    pub max_displacement: f32,
    /// Pixels within this distance of a consistent pixel count as consistent (default 1).
    pub tolerance_px: f32,
}

impl Default for SaConfig {
    fn default() -> Self {
        SaConfig {
            iters: 80,
            control_cells: 16,
            lr: 0.5,
            lr_final_factor: 1.0,
            arap_weight: 0.3,
            size_weight: 0.01,
            max_displacement: 0.15,
            tolerance_px: 1.0,
        }
    }
}

impl SaConfig {
    pub fn validate(&self) -> Result<(), ConfigError> {
        ConfigError::finite(&[
            ("sa.lr", self.lr),
            ("sa.lr_final_factor", self.lr_final_factor),
            ("sa.arap_weight", self.arap_weight),
            ("sa.size_weight", self.size_weight),
            ("sa.max_displacement", self.max_displacement),
            ("sa.tolerance_px", self.tolerance_px),
        ])?;
        if self.control_cells < 2 {
            return Err(ConfigError::rule(format!(
                "sa.control_cells: {} must be at least 2",
                self.control_cells
            )));
        }
        if self.lr <= 0.0 {
            return Err(ConfigError::rule(format!(
                "sa.lr: {} must be positive",
                self.lr
            )));
        }
        if !(self.lr_final_factor > 0.0 && self.lr_final_factor <= 1.0) {
            return Err(ConfigError::rule(format!(
                "sa.lr_final_factor: {} must be in (0, 1]",
                self.lr_final_factor
            )));
        }
        for (name, v) in [
            ("arap_weight", self.arap_weight),
            ("size_weight", self.size_weight),
            ("tolerance_px", self.tolerance_px),
        ] {
            if v < 0.0 {
                return Err(ConfigError::rule(format!(
                    "sa.{name}: {v} must not be negative"
                )));
            }
        }
        if !(self.max_displacement > 0.0 && self.max_displacement <= 0.5) {
            return Err(ConfigError::rule(format!(
                "sa.max_displacement: {} must be in (0, 0.5] (a share of the image width)",
                self.max_displacement
            )));
        }
        Ok(())
    }
}

/// What the deformation did to one image.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct SaViewReport {
    /// Foreground pixels of the original image.
    pub foreground_pixels: usize,
    /// Inconsistent foreground pixels of the original and of the kept deformed image.
    pub inconsistent_before: usize,
    pub inconsistent_after: usize,
    /// The same as shares of the original foreground.
    pub inconsistent_fraction_before: f32,
    pub inconsistent_fraction_after: f32,
    /// Largest and mean displacement over the original foreground pixels, pixels.
    pub max_displacement_px: f32,
    pub mean_displacement_px: f32,
}

/// What the deformation did: per view (direct, mirror), the steps taken and the step kept.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SaReport {
    pub views: [SaViewReport; 2],
    /// Adam steps taken (fewer than `sa.iters` when the images became consistent).
    pub steps: usize,
    /// The step whose deformation was kept (0: the images unchanged).
    pub kept_step: usize,
}

/// Deformed targets and the record of the deformation.
pub struct ShadowArt {
    pub targets: [Target; 2],
    pub report: SaReport,
}

/// Pixels of `view` whose ray, marched half a voxel a step, meets a voxel of `cone`.
fn support(geom: &GridGeometry, cone: &[bool], view: &DesignView) -> Vec<bool> {
    let (w, h) = (view.camera().width as usize, view.camera().height as usize);
    let n = geom.n as f32;
    let step = 0.5 * geom.voxel;
    (0..w * h)
        .into_par_iter()
        .map(|k| {
            let ray = view.ray((k % w) as f32 + 0.5, (k / w) as f32 + 0.5);
            let Some((near, far)) = geom.ray_span(ray.origin, ray.dir) else {
                return false;
            };
            let mut t = near + 0.5 * step;
            while t < far {
                let u = geom.world_to_grid(ray.origin + ray.dir * t);
                let c = u.round().clamp(Vec3::ZERO, Vec3::splat(n - 1.0));
                if cone[geom.index(c.x as usize, c.y as usize, c.z as usize)] {
                    return true;
                }
                t += step;
            }
            false
        })
        .collect()
}

/// Bilinear sample of a pixel-centred field at pixel position (x, y), with its gradient.
fn sample_with_gradient(f: &[f32], w: usize, h: usize, x: f32, y: f32) -> (f32, [f32; 2]) {
    let gx = (x - 0.5).clamp(0.0, (w - 1) as f32);
    let gy = (y - 0.5).clamp(0.0, (h - 1) as f32);
    let i = (gx.floor() as usize).min(w.saturating_sub(2));
    let j = (gy.floor() as usize).min(h.saturating_sub(2));
    let (fx, fy) = (gx - i as f32, gy - j as f32);
    let at = |a: usize, b: usize| f[b.min(h - 1) * w + a.min(w - 1)];
    let (v00, v10, v01, v11) = (at(i, j), at(i + 1, j), at(i, j + 1), at(i + 1, j + 1));
    let v = (1.0 - fy) * ((1.0 - fx) * v00 + fx * v10) + fy * ((1.0 - fx) * v01 + fx * v11);
    let dx = (1.0 - fy) * (v10 - v00) + fy * (v11 - v01);
    let dy = (1.0 - fx) * (v01 - v00) + fx * (v11 - v10);
    (v, [dx, dy])
}

/// `target` deformed by `grid`: mask `M(φ⁻¹(y))` (bilinear), colour from the nearest
/// source pixel.
fn deformed(target: &Target, grid: &ControlGrid) -> Target {
    let (w, h) = (target.width as usize, target.height as usize);
    let mut out = target.clone();
    let samples: Vec<(f32, [f32; 3])> = (0..w * h)
        .into_par_iter()
        .map(|k| {
            let (x, y) = ((k % w) as f32 + 0.5, (k / w) as f32 + 0.5);
            let [sx, sy] = grid.inverse(x, y);
            let (m, _) = sample_with_gradient(&target.mask, w, h, sx, sy);
            let ci = (sx.floor().clamp(0.0, (w - 1) as f32)) as usize;
            let cj = (sy.floor().clamp(0.0, (h - 1) as f32)) as usize;
            (m, target.colour[cj * w + ci])
        })
        .collect();
    for (k, (m, c)) in samples.into_iter().enumerate() {
        out.mask[k] = m;
        out.colour[k] = c;
    }
    let count = out.mask.iter().filter(|&&m| m > 0.5).count();
    out.foreground_fraction = count as f32 / out.mask.len().max(1) as f32;
    out
}

/// Row bands of the data gradient, summed in a fixed order (results do not depend on the
/// thread count).
const BANDS: usize = 16;

/// Adds the inconsistency term's gradient for one image into `grad`: over the original
/// foreground pixels `x`, `Σ D(φ(x))² / h²`. Returns the term. The term pulls pixels fully
/// into the support, while the count allows `tolerance_px` of slack: pixels pulled only to
/// the tolerance were pushed back out by the rigidity term (on three generated pairs at 64³
/// that kept 1.4–1.5 times the inconsistent pixels).
fn add_data_gradient(
    foreground: &[[f32; 2]],
    grid: &ControlGrid,
    dist: &[f32],
    (w, h): (usize, usize),
    grad: &mut [f32],
) -> f32 {
    let scale = 1.0 / (grid.h * grid.h);
    let band = foreground.len().div_ceil(BANDS).max(1);
    let parts: Vec<(f32, Vec<f32>)> = foreground
        .par_chunks(band)
        .map(|chunk| {
            let mut g = vec![0.0f32; grid.d.len()];
            let mut e = 0.0f32;
            for p in chunk {
                let u = grid.at(p[0], p[1]);
                let (d, dd) = sample_with_gradient(dist, w, h, p[0] + u[0], p[1] + u[1]);
                let r = d;
                if r <= 0.0 {
                    continue;
                }
                e += scale * r * r;
                let gx = 2.0 * scale * r * dd[0];
                let gy = 2.0 * scale * r * dd[1];
                for (k, wk) in grid.stencil(p[0], p[1]) {
                    g[2 * k] += wk * gx;
                    g[2 * k + 1] += wk * gy;
                }
            }
            (e, g)
        })
        .collect();
    let mut energy = 0.0;
    for (e, g) in parts {
        energy += e;
        for (a, b) in grad.iter_mut().zip(&g) {
            *a += b;
        }
    }
    energy
}

/// Per view: the deformed mask, its distance to the consistent pixels, and its count of
/// inconsistent foreground pixels.
struct Consistency {
    dist: [Vec<f32>; 2],
    inconsistent: [usize; 2],
}

fn consistency(
    geom: &GridGeometry,
    region: &[bool],
    views: &[DesignView; 2],
    masks: [&[f32]; 2],
    tolerance: f32,
) -> Result<Consistency, DesignError> {
    let cones = [0, 1].map(|v| cone(geom, region, &views[v], masks[v]));
    let mut dist = [Vec::new(), Vec::new()];
    let mut inconsistent = [0; 2];
    for v in 0..2 {
        let view = &views[v];
        let (w, h) = (view.camera().width as usize, view.camera().height as usize);
        let supported = support(geom, &cones[1 - v], view);
        if !supported.iter().any(|&s| s) {
            return Err(DesignError::Mesh(format!(
                "sa: no ray of the {} view meets the {} view's cone: the silhouettes share no voxel",
                ["direct", "mirror"][v],
                ["direct", "mirror"][1 - v]
            )));
        }
        dist[v] = distance_to(&supported, w, h);
        inconsistent[v] = masks[v]
            .iter()
            .zip(&dist[v])
            .filter(|&(&m, &d)| m > 0.5 && d > tolerance)
            .count();
    }
    Ok(Consistency { dist, inconsistent })
}

/// Shadow art's deformation of the two targets (see the module's documentation): returns the
/// deformed targets, whose visual hull is the `sa` design, and what the deformation did.
pub fn shadow_art(
    geom: &GridGeometry,
    region: &[bool],
    views: &[DesignView; 2],
    targets: [&Target; 2],
    cfg: &SaConfig,
) -> Result<ShadowArt, DesignError> {
    let sizes = targets.map(|t| (t.width as usize, t.height as usize));
    let foreground: [Vec<[f32; 2]>; 2] = targets.map(|t| {
        let w = t.width as usize;
        t.mask
            .iter()
            .enumerate()
            .filter(|(_, &m)| m > 0.5)
            .map(|(k, _)| [(k % w) as f32 + 0.5, (k / w) as f32 + 0.5])
            .collect()
    });
    let mut grids = targets.map(|t| ControlGrid::new(t.width, t.height, cfg.control_cells));
    let n0 = grids[0].d.len();
    let mut params = vec![0.0f32; n0 + grids[1].d.len()];
    let mut adam = Adam::new(params.len());
    let adam_cfg = AdamConfig::default();
    let bound = [0, 1].map(|v| cfg.max_displacement * targets[v].width as f32);
    let mut grad = vec![0.0f32; params.len()];

    let mut before = [0usize; 2];
    let mut best: Option<([usize; 2], usize, [ControlGrid; 2])> = None;
    let mut steps = 0;
    for step in 0..=cfg.iters {
        let warped = [0, 1].map(|v| deformed(targets[v], &grids[v]));
        let masks = [warped[0].mask.as_slice(), warped[1].mask.as_slice()];
        let c = consistency(geom, region, views, masks, cfg.tolerance_px)?;
        if step == 0 {
            before = c.inconsistent;
        }
        let total = c.inconsistent[0] + c.inconsistent[1];
        if best.as_ref().is_none_or(|(b, _, _)| total < b[0] + b[1]) {
            best = Some((c.inconsistent, step, grids.clone()));
        }
        if total == 0 || step == cfg.iters {
            break;
        }
        grad.iter_mut().for_each(|g| *g = 0.0);
        let (g0, g1) = grad.split_at_mut(n0);
        for (v, g) in [g0, g1].into_iter().enumerate() {
            let grid = &grids[v];
            add_data_gradient(&foreground[v], grid, &c.dist[v], sizes[v], g);
            grid.add_arap(cfg.arap_weight, g);
            for (gk, dk) in g.iter_mut().zip(&grid.d) {
                *gk += 2.0 * cfg.size_weight * dk;
            }
        }
        params[..n0].copy_from_slice(&grids[0].d);
        params[n0..].copy_from_slice(&grids[1].d);
        // One Adam over both images; each image's nodes are then clamped to its own bound.
        let widest = bound[0].max(bound[1]);
        let t = if cfg.iters > 1 {
            step as f32 / (cfg.iters - 1) as f32
        } else {
            0.0
        };
        let lr = cfg.lr * cfg.lr_final_factor.powf(t);
        adam.step(&adam_cfg, lr, &mut params, &grad, None, (-widest, widest));
        for (v, range) in [(0, 0..n0), (1, n0..params.len())] {
            for (d, p) in grids[v].d.iter_mut().zip(&params[range]) {
                *d = p.clamp(-bound[v], bound[v]);
            }
        }
        steps = step + 1;
    }
    let (after, kept_step, kept) = best.expect("the loop evaluates step 0");
    let views_report = [0, 1].map(|v| {
        let fg = foreground[v].len();
        let (max, mean) = kept[v].stats(&foreground[v]);
        let frac = |n: usize| n as f32 / fg.max(1) as f32;
        SaViewReport {
            foreground_pixels: fg,
            inconsistent_before: before[v],
            inconsistent_after: after[v],
            inconsistent_fraction_before: frac(before[v]),
            inconsistent_fraction_after: frac(after[v]),
            max_displacement_px: max,
            mean_displacement_px: mean,
        }
    });
    Ok(ShadowArt {
        targets: [0, 1].map(|v| deformed(targets[v], &kept[v])),
        report: SaReport {
            views: views_report,
            steps,
            kept_step,
        },
    })
}
