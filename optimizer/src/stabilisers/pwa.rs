//! PWA: position-weighted anisotropy, the distance-weighted shape loss's pixel weights, and
//! the per-view target arrays the losses read.
//!
//! The paper weights each pixel `u` of the projection plane by where it lies relative to the
//! target mask, from two distances: `d_min(u)` to the nearest mask pixel (0 on the mask) and
//! `d_max(u)` to the farthest one. Their ratio `r(u) = d_min(u) / d_max(u)` is 0 on the mask
//! and tends to 1 far away; for a pixel at a given distance it is larger off the mask's narrow
//! side than off its long side (the weight is anisotropic: a stray pixel beside a long stroke,
//! which the stroke's own blur and the other view's geometry readily produce, costs less than
//! one at the same distance where the picture has nothing). Far weight
//! `f = 1 + (w_max − 1)(r / r_max)^q`, `r_max` the largest ratio in the image, so the weights
//! span 1 … w_max as in the released code, which uses the isotropic `d_min / max d_min`
//! instead (`form = "distance"`). BCE weight = edge emphasis
//! `1 + edge_gain·exp(−d_edge / edge_scale)` × far weight, with `d_edge` the distance to the
//! mask's boundary (on either side).

use crate::distance::distance_to;
use crate::error::ConfigError;
use crate::losses::ShapeLossConfig;
use crate::targets::Target;
use serde::{Deserialize, Serialize};

/// How the far weight grows away from the mask.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum PwaForm {
    /// `d_min(u) / d_max(u)`, per pixel (the paper).
    #[default]
    Anisotropic,
    /// `d_min(u) / max_u d_min(u)` (the released code).
    Distance,
}

/// PWA: position-weighted anisotropy of the shape loss.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct PwaConfig {
    pub enabled: bool,
    /// Far weight `1 + (w_max − 1)(r / r_max)^q` (w_max 3, q 1.5), `r` per `form`. Off:
    /// weight 1.
    pub w_max: f32,
    pub q: f32,
    /// `anisotropic` (default, the paper) or `distance` (the released code).
    pub form: PwaForm,
}

impl Default for PwaConfig {
    fn default() -> Self {
        PwaConfig {
            enabled: true,
            w_max: 3.0,
            q: 1.5,
            form: PwaForm::Anisotropic,
        }
    }
}

impl PwaConfig {
    pub fn validate(&self) -> Result<(), ConfigError> {
        ConfigError::finite(&[("pwa.w_max", self.w_max), ("pwa.q", self.q)])
    }
}

/// Everything the pixel losses need about one view's target.
#[derive(Debug, Clone)]
pub struct ViewTargets {
    pub width: u32,
    pub height: u32,
    pub mask: Vec<f32>,
    pub colour: Vec<[f32; 3]>,
    /// Distance in pixels to the target mask (0 inside).
    pub distance: Vec<f32>,
    pub far_weight: Vec<f32>,
    pub bce_weight: Vec<f32>,
    /// The largest far weight (`w_max`, or 1 without PWA).
    pub far_max: f32,
    /// Mean foreground colour of the other view's target (for the cross term).
    pub other_mean: [f32; 3],
}

/// The position ratio `r(u)` of PWA per pixel: `d_min(u) / d_max(u)` (anisotropic) or
/// `d_min(u)` (distance; normalised by its maximum in [`far_weights`]). `inside` is the mask,
/// `distance` the distance to it (`d_min`), `width` the image's row length.
pub fn position_ratio(inside: &[bool], distance: &[f32], width: usize, form: PwaForm) -> Vec<f32> {
    match form {
        PwaForm::Distance => distance.to_vec(),
        PwaForm::Anisotropic => {
            // The farthest mask pixel from u is, in each mask row, its leftmost or rightmost
            // pixel (for a fixed row offset the distance grows with |dx|), so the row
            // extremes are the only candidates: exact, and O(pixels × rows) — no crate does
            // this farthest-point transform.
            let height = inside.len() / width.max(1);
            let extremes: Vec<(f32, f32)> = (0..height)
                .flat_map(|y| {
                    let row = &inside[y * width..(y + 1) * width];
                    let first = row.iter().position(|&b| b);
                    let last = row.iter().rposition(|&b| b);
                    match (first, last) {
                        (Some(a), Some(b)) => vec![(a as f32, y as f32), (b as f32, y as f32)],
                        _ => Vec::new(),
                    }
                })
                .collect();
            (0..inside.len())
                .map(|i| {
                    let (x, y) = ((i % width) as f32, (i / width) as f32);
                    let d_max = extremes
                        .iter()
                        .map(|&(ex, ey)| (ex - x).powi(2) + (ey - y).powi(2))
                        .fold(0.0f32, f32::max)
                        .sqrt();
                    if d_max > 0.0 {
                        distance[i] / d_max
                    } else {
                        0.0
                    }
                })
                .collect()
        }
    }
}

/// Far weights of PWA from the position ratios (all 1 when disabled).
pub fn far_weights(ratio: &[f32], cfg: &PwaConfig) -> Vec<f32> {
    let r_max = ratio.iter().cloned().fold(0.0f32, f32::max);
    ratio
        .iter()
        .map(|&r| {
            if !cfg.enabled || r_max <= 0.0 {
                1.0
            } else {
                1.0 + (cfg.w_max - 1.0) * (r / r_max).powf(cfg.q)
            }
        })
        .collect()
}

impl ViewTargets {
    pub fn new(
        t: &Target,
        other: &Target,
        pwa: &PwaConfig,
        shape: &ShapeLossConfig,
    ) -> ViewTargets {
        let (w, h) = (t.width as usize, t.height as usize);
        let inside: Vec<bool> = t.mask.iter().map(|&m| m > 0.5).collect();
        let outside: Vec<bool> = inside.iter().map(|&b| !b).collect();
        let distance = distance_to(&inside, w, h);
        let to_background = distance_to(&outside, w, h);
        let far_weight = far_weights(&position_ratio(&inside, &distance, w, pwa.form), pwa);
        let bce_weight = (0..w * h)
            .map(|i| {
                let d_edge = if inside[i] {
                    to_background[i] - 0.5
                } else {
                    distance[i] - 0.5
                }
                .max(0.0);
                (1.0 + shape.edge_gain * (-d_edge / shape.edge_scale.max(1e-6)).exp())
                    * far_weight[i]
            })
            .collect();
        ViewTargets {
            width: t.width,
            height: t.height,
            mask: t.mask.clone(),
            colour: t.colour.clone(),
            distance,
            far_weight,
            bce_weight,
            far_max: if pwa.enabled { pwa.w_max.max(1.0) } else { 1.0 },
            other_mean: other.mean_foreground_colour(),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::path::PathBuf;

    fn disk_target(n: u32) -> Target {
        let mut mask = vec![0.0; (n * n) as usize];
        for y in 0..n {
            for x in 0..n {
                let dx = x as f32 + 0.5 - n as f32 * 0.5;
                let dy = y as f32 + 0.5 - n as f32 * 0.5;
                if dx * dx + dy * dy < (n as f32 * 0.2).powi(2) {
                    mask[(y * n + x) as usize] = 1.0;
                }
            }
        }
        Target {
            width: n,
            height: n,
            colour: vec![[1.0, 0.0, 0.0]; mask.len()],
            foreground_fraction: 0.1,
            mask,
            source_size: (n, n),
            foreground_from: "alpha",
            background: [1.0; 3],
            path: PathBuf::from("disk"),
        }
    }

    #[test]
    fn pwa_weights_grow_with_distance_to_the_mask() {
        let t = disk_target(48);
        let on = ViewTargets::new(&t, &t, &PwaConfig::default(), &ShapeLossConfig::default());
        let off_cfg = PwaConfig {
            enabled: false,
            ..Default::default()
        };
        let off = ViewTargets::new(&t, &t, &off_cfg, &ShapeLossConfig::default());
        // Along a row from the disk's edge outwards, the far weight strictly increases and
        // reaches w_max at the farthest pixel; inside it is 1.
        let row = 24usize;
        let mut prev = 0.0;
        for x in 34..48 {
            let i = row * 48 + x;
            assert!(on.distance[i] > 0.0);
            assert!(on.far_weight[i] > prev, "x={x}");
            prev = on.far_weight[i];
        }
        assert_eq!(on.far_weight[row * 48 + 24], 1.0);
        let max = on.far_weight.iter().cloned().fold(0.0, f32::max);
        assert!((max - 3.0).abs() < 1e-5);
        assert!(off.far_weight.iter().all(|&w| w == 1.0));
        // The BCE weight far away is the far weight alone (edge emphasis has decayed) …
        assert!((on.bce_weight[0] - on.far_weight[0]).abs() < 1e-3);
        // … and without PWA a far stray pixel costs no more than a near one.
        assert!(off.bce_weight[0] <= off.bce_weight[row * 48 + 36]);
        assert!(on.bce_weight[0] > 2.0 * off.bce_weight[0]);
    }
}
