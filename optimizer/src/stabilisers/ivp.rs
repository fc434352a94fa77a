//! IVP: internal voxel preservation. A voxel is solid when its occupancy exceeds `occupied`
//! (the paper's γ) and internal when its whole k³ neighbourhood Ω is solid; internal voxels
//! are held at the density floor `floor` (the paper's ρ_min), so the carving losses (which
//! see the interior only through saturated rays) and the sparsity term cannot hollow the
//! object out. Two forms (`mode`):
//! - `floor` (the paper): after every density step the logits of internal voxels are raised
//!   to the value whose occupancy is `floor` at the current mapping — a hard floor, the
//!   projection `ρ(x) ← max(ρ(x), ρ_min)`.
//! - `loss` (default, the released code): the soft penalty
//!   `weight · mean_internal(relu(floor − o)²)`. Internal voxels already have
//!   `o > occupied` = 0.4, so with floor 0.6 the penalty is at most `0.1 · 0.04`.
//!
//! Measured at 64³ (docs/stabilisers.md): the hard floor raised the paper setup's CJK pair
//! 0.792 → 0.820 path-traced SS and left its other pairs alone, but cost every pair of the
//! default scene 0.002–0.008 nominal SS (it slows the carving of the layers under the
//! surface), so `loss` is the default and `floor` the paper's form by config.
//!
//! "Occupied" is taken after filling enclosed cavities (empty voxels the grid's border cannot
//! reach through empty voxels): otherwise a cavity that has begun to open un-marks the voxels
//! around it as interior, which releases the next layer, and the interior erodes away from
//! the inside out — the very hollowing IVP exists to stop.

use crate::error::{ConfigError, EVERY_AT_LEAST_ONE};
use crate::field::DensityParams;
use crate::grid::{fill_enclosed, GridGeometry};
use crate::live::LiveSet;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

/// How IVP holds internal voxels at the floor.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum IvpMode {
    /// A hard floor on the occupancy of internal voxels after every density step (the paper).
    Floor,
    /// The soft penalty `weight · mean(relu(floor − o)²)` (the released code; default).
    #[default]
    Loss,
}

/// IVP: internal voxel preservation.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct IvpConfig {
    pub enabled: bool,
    /// `loss` (default, the released code's penalty) or `floor` (the paper's hard floor).
    pub mode: IvpMode,
    /// A voxel is occupied when its occupancy `sigmoid(t1·logit − b)` exceeds this (0.4).
    pub occupied: f32,
    /// A voxel is interior when its `kernel`³ neighbourhood is all occupied (5).
    pub kernel: usize,
    /// Occupancy floor of internal voxels (0.6); in `loss` mode the penalty
    /// `weight · mean(relu(floor − o)²)` (weight 0.1).
    pub floor: f32,
    pub weight: f32,
    /// Recompute the interior every this many iterations (10).
    pub update_every: usize,
}

impl Default for IvpConfig {
    fn default() -> Self {
        IvpConfig {
            enabled: true,
            mode: IvpMode::Loss,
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
        if !(self.floor > 0.0 && self.floor < 1.0) {
            return Err(ConfigError::rule(format!(
                "ivp.floor: {} must lie strictly between 0 and 1",
                self.floor
            )));
        }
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
    fill_enclosed(geom, &mut a);
    let mut b = vec![0u8; a.len()];
    // Along one axis: a voxel stays when all 2r + 1 voxels of its window on that axis are
    // set (none is at the grid's edge). Row by row on 0/1 values, the window's minimum, so
    // the loops are branch-free over x and vectorise.
    let erode = |src: &[u8], dst: &mut [u8], axis: usize| {
        dst.par_chunks_mut(n).enumerate().for_each(|(row, out)| {
            let (y, z) = (row % n, row / n);
            if axis == 0 {
                let line = &src[row * n..(row + 1) * n];
                out.fill(0);
                if 2 * r < n {
                    for x in r..n - r {
                        out[x] = line[x - r..=x + r].iter().fold(1, |m, &v| m.min(v));
                    }
                }
                return;
            }
            let (c, stride) = if axis == 1 { (y, n) } else { (z, n * n) };
            if c < r || c + r >= n {
                out.fill(0);
                return;
            }
            out.copy_from_slice(&src[row * n..(row + 1) * n]);
            for k in 0..=2 * r {
                let start = row * n + k * stride - r * stride;
                for (o, &v) in out.iter_mut().zip(&src[start..start + n]) {
                    *o = (*o).min(v);
                }
            }
        });
    };
    erode(&a, &mut b, 0);
    erode(&b, &mut a, 1);
    erode(&a, &mut b, 2);
    out.clear();
    out.par_extend(b.par_iter().map(|&v| v == 1));
}

/// The hard floor (`floor` mode; otherwise nothing): raises the logit of every internal voxel
/// to the one whose occupancy `sigmoid(t1·l − b)` is `floor` under `p`. Returns how many
/// logits it raised.
pub fn ivp_floor(
    logits: &mut [f32],
    interior: &[bool],
    p: DensityParams,
    cfg: &IvpConfig,
) -> usize {
    if !cfg.enabled || cfg.mode != IvpMode::Floor || interior.len() != logits.len() {
        return 0;
    }
    let floor_logit = ((cfg.floor / (1.0 - cfg.floor)).ln() + p.b) / p.t1.max(1e-6);
    logits
        .par_iter_mut()
        .zip(interior.par_iter())
        .map(|(l, &inside)| {
            if inside && *l < floor_logit {
                *l = floor_logit;
                1
            } else {
                0
            }
        })
        .sum()
}

/// IVP's penalty gradient, one x-run of a grid row at a time (`crate::sweep` fuses it with
/// the regularisers, the chain rule and Adam).
#[derive(Debug, Clone, Copy)]
pub struct IvpPenalty<'a> {
    interior: &'a [bool],
    floor: f32,
    /// `weight / count`.
    k: f32,
}

impl<'a> IvpPenalty<'a> {
    /// The penalty over `interior` (`count` voxels), or `None` when there is nothing to add
    /// (no interior voxel, or `floor` mode, where [`ivp_floor`] holds the interior instead).
    pub fn new(interior: &'a [bool], count: usize, cfg: &IvpConfig) -> Option<Self> {
        (count > 0 && cfg.mode == IvpMode::Loss && cfg.enabled).then(|| IvpPenalty {
            interior,
            floor: cfg.floor,
            k: cfg.weight / count as f32,
        })
    }

    /// Adds the gradient of voxels `x0..x1` of grid row `row` to `g[x]` (`g` indexed by x
    /// within the row); adds the run's unweighted `Σ relu(floor − o)²` to `loss`.
    #[inline]
    #[allow(clippy::too_many_arguments)]
    pub fn run(
        &self,
        n: usize,
        occ: &[f32],
        row: usize,
        x0: usize,
        x1: usize,
        g: &mut [f32],
        loss: &mut f32,
    ) {
        for x in x0..x1 {
            let i = row * n + x;
            if self.interior[i] {
                let d = (self.floor - occ[i]).max(0.0);
                *loss += d * d;
                g[x] -= 2.0 * self.k * d;
            }
        }
    }

    /// The loss from the per-row sums of [`IvpPenalty::run`], added in row order.
    pub fn value(&self, per_row: impl Iterator<Item = f32>) -> f32 {
        per_row.sum::<f32>() * self.k
    }
}

/// Adds the IVP gradient (with respect to the occupancy) to `grad`; returns the loss (0 in
/// `floor` mode, where [`ivp_floor`] holds the interior instead).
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
    let Some(pen) = IvpPenalty::new(interior, count, cfg) else {
        return 0.0;
    };
    let partial: Vec<f32> = grad
        .par_chunks_mut(n)
        .enumerate()
        .map(|(row, g)| {
            let mut loss = 0.0f32;
            for &(x0, x1) in live.runs(row % n, row / n) {
                pen.run(n, occ, row, x0 as usize, x1 as usize, g, &mut loss);
            }
            loss
        })
        .collect();
    pen.value(partial.into_iter())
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
        let cfg = IvpConfig {
            mode: IvpMode::Loss,
            ..Default::default()
        };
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

    /// The separable erosion against the cube it stands for: a voxel is interior when every
    /// voxel of the kernel's cube around it lies in the grid and in the filled solid, on
    /// random solids, for kernels 3 and 5 and a grid of odd size.
    #[test]
    fn interior_is_the_cube_erosion_of_the_filled_solid() {
        let n = 17;
        let geom = GridGeometry {
            n,
            min: Vec3::ZERO,
            voxel: 1.0,
        };
        let mut state = 0x2545_F491_4F6C_DD1Du64;
        let occ: Vec<f32> = (0..geom.len())
            .map(|_| {
                state ^= state << 13;
                state ^= state >> 7;
                state ^= state << 17;
                if (state >> 40) % 100 < 93 {
                    0.9
                } else {
                    0.1
                }
            })
            .collect();
        for kernel in [3usize, 5] {
            let cfg = IvpConfig {
                kernel,
                ..Default::default()
            };
            let mut got = Vec::new();
            interior_mask(&geom, &occ, &cfg, &mut got);
            let mut solid: Vec<u8> = occ.iter().map(|&o| (o > cfg.occupied) as u8).collect();
            fill_enclosed(&geom, &mut solid);
            let r = (kernel / 2) as i64;
            let mut kept = 0;
            for i in 0..geom.len() {
                let c = geom.coords(i).map(|v| v as i64);
                let mut all = true;
                for dz in -r..=r {
                    for dy in -r..=r {
                        for dx in -r..=r {
                            let p = [c[0] + dx, c[1] + dy, c[2] + dz];
                            let inside = p.iter().all(|&v| (0..n as i64).contains(&v));
                            all &= inside
                                && solid[geom.index(p[0] as usize, p[1] as usize, p[2] as usize)]
                                    == 1;
                        }
                    }
                }
                assert_eq!(got[i], all, "kernel {kernel} at {c:?}");
                kept += all as usize;
            }
            let set = solid.iter().filter(|&&v| v == 1).count();
            assert!(kept > 0 && kept < set, "kernel {kernel}: {kept} of {set}");
        }
    }

    /// The fill as it was: a stack of indices, coordinates by division.
    fn fill_reference(geom: &GridGeometry, solid: &mut [u8]) {
        let n = geom.n;
        let mut stack: Vec<usize> = Vec::new();
        for i in 0..geom.len() {
            let c = geom.coords(i);
            if solid[i] == 0 && c.iter().any(|&v| v == 0 || v + 1 == n) {
                solid[i] = 2;
                stack.push(i);
            }
        }
        while let Some(i) = stack.pop() {
            let c = geom.coords(i);
            let nb = [
                (c[0] > 0).then(|| i - 1),
                (c[0] + 1 < n).then(|| i + 1),
                (c[1] > 0).then(|| i - n),
                (c[1] + 1 < n).then(|| i + n),
                (c[2] > 0).then(|| i - n * n),
                (c[2] + 1 < n).then(|| i + n * n),
            ];
            for j in nb.into_iter().flatten() {
                if solid[j] == 0 {
                    solid[j] = 2;
                    stack.push(j);
                }
            }
        }
        for v in solid.iter_mut() {
            *v = (*v != 2) as u8;
        }
    }

    #[test]
    fn cavity_fill_matches_the_index_stack_fill() {
        use rand::{RngExt, SeedableRng};
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(14);
        let mut filled = 0;
        for n in [1, 2, 3, 17, 30] {
            let geom = GridGeometry {
                n,
                min: Vec3::ZERO,
                voxel: 1.0,
            };
            // Random solids near the percolation threshold (many enclosed pockets), and a
            // hollow shell (one large cavity).
            for share in [0.55f32, 0.7, 2.0] {
                let solid: Vec<u8> = (0..geom.len())
                    .map(|i| {
                        if share > 1.0 {
                            let c = geom.coords(i);
                            let m = c.iter().map(|&v| v.min(n - 1 - v)).min().unwrap();
                            (m == 2) as u8
                        } else {
                            (rng.random::<f32>() < share) as u8
                        }
                    })
                    .collect();
                let (mut a, mut b) = (solid.clone(), solid.clone());
                fill_enclosed(&geom, &mut a);
                fill_reference(&geom, &mut b);
                assert_eq!(a, b, "grid {n}, share {share}");
                filled += a.iter().zip(&solid).filter(|(x, y)| x != y).count();
            }
        }
        assert!(filled > 100, "{filled}");
    }
}
