//! IVP: interior volume preservation. A voxel is interior when its k³ neighbourhood is all
//! occupied (`o > occupied`); the loss `weight · mean_interior(relu(floor − o)²)` keeps such
//! voxels solid, so the carving losses (which see the interior only through saturated rays)
//! and the sparsity term cannot hollow the object out.
//!
//! "Occupied" is taken after filling enclosed cavities (empty voxels the grid's border cannot
//! reach through empty voxels): otherwise a cavity that has begun to open un-marks the voxels
//! around it as interior, which releases the next layer, and the interior erodes away from
//! the inside out — the very hollowing IVP exists to stop.

use crate::error::{ConfigError, EVERY_AT_LEAST_ONE};
use crate::grid::GridGeometry;
use crate::live::LiveSet;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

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

impl IvpConfig {
    pub fn validate(&self) -> Result<(), ConfigError> {
        ConfigError::finite(&[
            ("ivp.occupied", self.occupied),
            ("ivp.floor", self.floor),
            ("ivp.weight", self.weight),
        ])?;
        ConfigError::unit("ivp.occupied", self.occupied)?;
        if self.kernel.is_multiple_of(2) {
            return Err(ConfigError::rule(format!(
                "ivp.kernel: {} must be odd",
                self.kernel
            )));
        }
        if self.update_every == 0 {
            return Err(ConfigError::rule(EVERY_AT_LEAST_ONE));
        }
        Ok(())
    }
}

/// Erodes `occupied` by a cube of side `kernel` (separable running-window minimum).
pub fn interior_mask(geom: &GridGeometry, occ: &[f32], cfg: &IvpConfig, out: &mut Vec<bool>) {
    let n = geom.n;
    let r = cfg.kernel / 2;
    let mut a: Vec<u8> = occ.par_iter().map(|&o| (o > cfg.occupied) as u8).collect();
    fill_cavities(geom, &mut a);
    let mut b = vec![0u8; a.len()];
    // Along one axis with stride `stride`, over lines indexed by (line start) offsets.
    let erode = |src: &[u8], dst: &mut [u8], axis: usize| {
        let stride = [1, n, n * n][axis];
        dst.par_chunks_mut(n * n).enumerate().for_each(|(z, slab)| {
            for y in 0..n {
                for x in 0..n {
                    let i = (z * n + y) * n + x;
                    let c = [x, y, z][axis];
                    let mut all = c >= r && c + r < n;
                    if all {
                        let base = i - r * stride;
                        for k in 0..=2 * r {
                            if src[base + k * stride] == 0 {
                                all = false;
                                break;
                            }
                        }
                    }
                    slab[y * n + x] = all as u8;
                }
            }
        });
    };
    erode(&a, &mut b, 0);
    erode(&b, &mut a, 1);
    erode(&a, &mut b, 2);
    out.clear();
    out.extend(b.iter().map(|&v| v == 1));
}

/// Marks as occupied (1) every empty voxel not 6-connected through empty voxels to the
/// grid's border.
fn fill_cavities(geom: &GridGeometry, solid: &mut [u8]) {
    const OUTSIDE: u8 = 2;
    let n = geom.n;
    let mut stack: Vec<usize> = Vec::new();
    for i in 0..geom.len() {
        let c = geom.coords(i);
        if solid[i] == 0 && c.iter().any(|&v| v == 0 || v + 1 == n) {
            solid[i] = OUTSIDE;
            stack.push(i);
        }
    }
    let p = n * n;
    while let Some(i) = stack.pop() {
        let c = geom.coords(i);
        let nb = [
            (c[0] > 0).then(|| i - 1),
            (c[0] + 1 < n).then(|| i + 1),
            (c[1] > 0).then(|| i - n),
            (c[1] + 1 < n).then(|| i + n),
            (c[2] > 0).then(|| i - p),
            (c[2] + 1 < n).then(|| i + p),
        ];
        for j in nb.into_iter().flatten() {
            if solid[j] == 0 {
                solid[j] = OUTSIDE;
                stack.push(j);
            }
        }
    }
    for v in solid.iter_mut() {
        *v = (*v != OUTSIDE) as u8;
    }
}

/// Adds the IVP gradient (with respect to the occupancy) to `grad`; returns the loss.
/// `count` is the number of interior voxels; interior voxels are occupied, hence live, so
/// only the live runs of each row are visited.
pub fn ivp_loss(
    n: usize,
    occ: &[f32],
    interior: &[bool],
    count: usize,
    cfg: &IvpConfig,
    live: &LiveSet,
    grad: &mut [f32],
) -> f32 {
    if count == 0 {
        return 0.0;
    }
    let k = cfg.weight / count as f32;
    let partial: Vec<f32> = grad
        .par_chunks_mut(n)
        .enumerate()
        .map(|(row, g)| {
            let (y, z) = (row % n, row / n);
            let mut loss = 0.0f32;
            for &(x0, x1) in live.runs(y, z) {
                for x in x0 as usize..x1 as usize {
                    let i = row * n + x;
                    if interior[i] {
                        let d = (cfg.floor - occ[i]).max(0.0);
                        loss += d * d;
                        g[x] -= 2.0 * k * d;
                    }
                }
            }
            loss
        })
        .collect();
    partial.iter().sum::<f32>() * k
}

#[cfg(test)]
mod tests {
    use super::*;
    use glam::Vec3;

    #[test]
    fn interior_is_the_eroded_solid_and_the_floor_pushes_up() {
        let geom = GridGeometry {
            n: 12,
            min: Vec3::ZERO,
            voxel: 1.0,
        };
        // A solid 8³ cube at 2..10.
        let occ: Vec<f32> = (0..geom.len())
            .map(|i| {
                let c = geom.coords(i);
                if c.iter().all(|&v| (2..10).contains(&v)) {
                    0.5
                } else {
                    0.0
                }
            })
            .collect();
        let cfg = IvpConfig::default();
        let mut int = Vec::new();
        interior_mask(&geom, &occ, &cfg, &mut int);
        for i in 0..geom.len() {
            let c = geom.coords(i);
            assert_eq!(int[i], c.iter().all(|&v| (4..8).contains(&v)), "{c:?}");
        }
        // A hollow cube (a cavity inside a closed 2-voxel shell) is interior throughout.
        let hollow: Vec<f32> = (0..geom.len())
            .map(|i| {
                let c = geom.coords(i);
                let shell = c.iter().all(|&v| (2..10).contains(&v))
                    && !c.iter().all(|&v| (4..8).contains(&v));
                shell as u8 as f32 * 0.5
            })
            .collect();
        let mut int2 = Vec::new();
        interior_mask(&geom, &hollow, &cfg, &mut int2);
        assert_eq!(int, int2);
        let mut g = vec![0.0; geom.len()];
        let count = int.iter().filter(|&&b| b).count();
        let l = ivp_loss(
            12,
            &occ,
            &int,
            count,
            &cfg,
            &LiveSet::everything(12),
            &mut g,
        );
        assert!((l - 0.1 * 0.01).abs() < 1e-6);
        assert!(g[geom.index(5, 5, 5)] < 0.0 && g[geom.index(2, 2, 2)] == 0.0);
    }
}
