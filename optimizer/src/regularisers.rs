//! Grid regularisers and their gradients with respect to the occupancy `o` (or the colours),
//! computed by gathering from neighbours over the live set's rows, so the result does not
//! depend on thread count.
//!
//! - Laplacian: `mean_i (o_i − mean of its 6 neighbours)²` over voxels with all 6 neighbours.
//! - TV: `mean over axis-neighbour pairs of huber_ε(o_i − o_j)`, normalised by N³, with the
//!   Huber-smoothed |x| (`x²/2ε` below ε, `|x| − ε/2` above): smooth like `sqrt(x² + ε²)`
//!   but with neither a square root nor a division per pair, which matters at 128³.
//! - Sparsity `mean(o)` and binarisation `mean(o(1 − o))` over voxels outside the interior.
//! - Colour TV: like TV (Huber) on each channel, over pairs whose occupancies both exceed the iso
//!   level, normalised by the number of such pairs.
//!
//! Outside the live set the occupancy is below the renderer's skip threshold, so the terms
//! are (to that threshold) constant there and are neither evaluated nor differentiated.

use crate::grid::GridGeometry;
use crate::live::LiveSet;
use rayon::prelude::*;

/// Weights of one iteration's grid regularisers.
#[derive(Debug, Clone, Copy, Default)]
pub struct RegWeights {
    pub laplacian: f32,
    pub tv: f32,
    pub sparsity: f32,
    pub binarisation: f32,
    pub tv_eps: f32,
}

/// Values of the regularisers (weighted).
#[derive(Debug, Clone, Copy, Default)]
pub struct RegValues {
    pub laplacian: f32,
    pub tv: f32,
    pub sparsity: f32,
    pub binarisation: f32,
}

/// Huber-smoothed |d| and its derivative; `inv_eps` is 1/ε.
#[inline]
fn huber(d: f32, eps: f32, inv_eps: f32) -> (f32, f32) {
    let a = d.abs();
    if a <= eps {
        (0.5 * d * d * inv_eps, d * inv_eps)
    } else {
        (a - 0.5 * eps, d.signum())
    }
}

/// The 6 face neighbours of (x, y, z) at index `i`: −x, +x, −y, +y, −z, +z.
#[inline]
fn neighbours(n: usize, x: usize, y: usize, z: usize, i: usize) -> [Option<usize>; 6] {
    let p = n * n;
    [
        (x > 0).then(|| i - 1),
        (x + 1 < n).then(|| i + 1),
        (y > 0).then(|| i - n),
        (y + 1 < n).then(|| i + n),
        (z > 0).then(|| i - p),
        (z + 1 < n).then(|| i + p),
    ]
}

/// Adds the regularisers' gradients to `grad` (live voxels only) and returns their values.
/// `interior` marks voxels excluded from sparsity and binarisation (empty slice: none).
pub fn density_regularisers(
    geom: &GridGeometry,
    occ: &[f32],
    interior: &[bool],
    w: RegWeights,
    live: &LiveSet,
    residual: &mut Vec<f32>,
    grad: &mut [f32],
) -> RegValues {
    let len = geom.len();
    let inv = 1.0 / len as f32;
    let n = geom.n;
    let lap_on = w.laplacian > 0.0;
    residual.resize(len, 0.0);
    if lap_on {
        // Cleared first, so the gather may read any neighbour's residual (zero off the live
        // set) without a membership test.
        residual.par_iter_mut().for_each(|r| *r = 0.0);
        residual
            .par_chunks_mut(n)
            .enumerate()
            .for_each(|(row, res)| {
                let (y, z) = (row % n, row / n);
                let inner_row = y > 0 && y + 1 < n && z > 0 && z + 1 < n;
                for &(x0, x1) in live.runs(y, z) {
                    for x in x0 as usize..x1 as usize {
                        let i = row * n + x;
                        res[x] = if inner_row && x > 0 && x + 1 < n {
                            let s: f32 = neighbours(n, x, y, z, i)
                                .iter()
                                .map(|j| occ[j.unwrap()])
                                .sum();
                            occ[i] - s / 6.0
                        } else {
                            0.0
                        };
                    }
                }
            });
    }
    let (eps, inv_eps) = (w.tv_eps, 1.0 / w.tv_eps);
    let residual = &*residual;
    let partial: Vec<[f32; 4]> = grad
        .par_chunks_mut(n)
        .enumerate()
        .map(|(row, g)| {
            let (y, z) = (row % n, row / n);
            let mut sums = [0.0f32; 4];
            for &(x0, x1) in live.runs(y, z) {
                for x in x0 as usize..x1 as usize {
                    let i = row * n + x;
                    let nb = neighbours(n, x, y, z, i);
                    let o = occ[i];
                    let mut acc = 0.0f32;
                    if lap_on {
                        let r = residual[i];
                        sums[0] += r * r;
                        let mut s = r;
                        for j in nb.iter().flatten() {
                            s -= residual[*j] / 6.0;
                        }
                        acc += w.laplacian * 2.0 * inv * s;
                    }
                    if w.tv > 0.0 {
                        for (k, j) in nb.iter().enumerate() {
                            if let Some(j) = j {
                                let (s, ds) = huber(o - occ[*j], eps, inv_eps);
                                acc += w.tv * inv * ds;
                                // Each pair counted once in the value: the +axis neighbour.
                                if k % 2 == 1 {
                                    sums[1] += s;
                                }
                            }
                        }
                    }
                    if interior.is_empty() || !interior[i] {
                        if w.sparsity > 0.0 {
                            sums[2] += o;
                            acc += w.sparsity * inv;
                        }
                        if w.binarisation > 0.0 {
                            sums[3] += o * (1.0 - o);
                            acc += w.binarisation * inv * (1.0 - 2.0 * o);
                        }
                    }
                    g[x] += acc;
                }
            }
            sums
        })
        .collect();
    // Per-row partial sums added in row order: the same for any thread count.
    let [lap, tv, sp, bin] = partial.iter().fold([0.0f32; 4], |a, b| {
        [a[0] + b[0], a[1] + b[1], a[2] + b[2], a[3] + b[3]]
    });
    RegValues {
        laplacian: w.laplacian * lap * inv,
        tv: w.tv * tv * inv,
        sparsity: w.sparsity * sp * inv,
        binarisation: w.binarisation * bin * inv,
    }
}

/// Colour TV over occupied neighbour pairs (live voxels); adds to `grad`, returns the
/// (weighted) value.
#[allow(clippy::too_many_arguments)]
pub fn colour_tv(
    geom: &GridGeometry,
    occ: &[f32],
    iso: f32,
    colour: &[[f32; 3]],
    weight: f32,
    eps: f32,
    live: &LiveSet,
    grad: &mut [[f32; 3]],
) -> f32 {
    if weight <= 0.0 {
        return 0.0;
    }
    let n = geom.n;
    let pairs: usize = (0..n * n)
        .into_par_iter()
        .map(|row| {
            let (y, z) = (row % n, row / n);
            let mut count = 0;
            for &(x0, x1) in live.runs(y, z) {
                for x in x0 as usize..x1 as usize {
                    let i = row * n + x;
                    if occ[i] <= iso {
                        continue;
                    }
                    let nb = neighbours(n, x, y, z, i);
                    count += [nb[1], nb[3], nb[5]]
                        .iter()
                        .flatten()
                        .filter(|&&j| occ[j] > iso)
                        .count();
                }
            }
            count
        })
        .sum();
    if pairs == 0 {
        return 0.0;
    }
    let k = weight / pairs as f32;
    let inv_eps = 1.0 / eps;
    let partial: Vec<f32> = grad
        .par_chunks_mut(n)
        .enumerate()
        .map(|(row, g)| {
            let (y, z) = (row % n, row / n);
            let mut v = 0.0f32;
            for &(x0, x1) in live.runs(y, z) {
                for x in x0 as usize..x1 as usize {
                    let i = row * n + x;
                    if occ[i] <= iso {
                        continue;
                    }
                    for (kk, j) in neighbours(n, x, y, z, i).iter().enumerate() {
                        if let Some(j) = j {
                            if occ[*j] <= iso {
                                continue;
                            }
                            for ch in 0..3 {
                                let (s, ds) = huber(colour[i][ch] - colour[*j][ch], eps, inv_eps);
                                g[x][ch] += k * ds;
                                if kk % 2 == 1 {
                                    v += s;
                                }
                            }
                        }
                    }
                }
            }
            v
        })
        .collect();
    let value: f32 = partial.iter().sum();
    k * value
}

#[cfg(test)]
mod tests {
    use super::*;
    use glam::Vec3;

    #[test]
    fn regulariser_gradients_match_finite_differences() {
        let geom = GridGeometry {
            n: 6,
            min: Vec3::ZERO,
            voxel: 1.0,
        };
        let mut occ: Vec<f32> = (0..geom.len())
            .map(|i| ((i * 7919) % 101) as f32 / 101.0)
            .collect();
        let interior: Vec<bool> = (0..geom.len()).map(|i| i % 3 == 0).collect();
        let w = RegWeights {
            laplacian: 0.7,
            tv: 0.3,
            sparsity: 0.2,
            binarisation: 0.4,
            tv_eps: 0.05,
        };
        let mut res = Vec::new();
        let eval = |occ: &[f32], res: &mut Vec<f32>| {
            let mut g = vec![0.0; occ.len()];
            let v = density_regularisers(
                &geom,
                occ,
                &interior,
                w,
                &LiveSet::everything(6),
                res,
                &mut g,
            );
            ((v.laplacian + v.tv + v.sparsity + v.binarisation) as f64, g)
        };
        let (_, g) = eval(&occ, &mut res);
        let h = 1e-3;
        for i in [0usize, 43, 86, 129, 215] {
            occ[i] += h;
            let lp = eval(&occ, &mut res).0;
            occ[i] -= 2.0 * h;
            let lm = eval(&occ, &mut res).0;
            occ[i] += h;
            let fd = ((lp - lm) / (2.0 * h as f64)) as f32;
            assert!(
                (fd - g[i]).abs() < 2e-4 + 1e-2 * fd.abs(),
                "{i}: {fd} vs {}",
                g[i]
            );
        }
        let col: Vec<[f32; 3]> = (0..geom.len())
            .map(|i| [(i % 5) as f32 * 0.2, 0.3, 0.1])
            .collect();
        let occ2: Vec<f32> = (0..geom.len())
            .map(|i| if i % 7 == 0 { 0.0 } else { 1.0 })
            .collect();
        let mut gc = vec![[0.0; 3]; geom.len()];
        let v0 = colour_tv(
            &geom,
            &occ2,
            0.5,
            &col,
            0.5,
            0.05,
            &LiveSet::everything(6),
            &mut gc,
        );
        let i = 100;
        let mut c2 = col.clone();
        c2[i][0] += h;
        let vp = colour_tv(
            &geom,
            &occ2,
            0.5,
            &c2,
            0.5,
            0.05,
            &LiveSet::everything(6),
            &mut vec![[0.0; 3]; geom.len()],
        );
        c2[i][0] -= 2.0 * h;
        let vm = colour_tv(
            &geom,
            &occ2,
            0.5,
            &c2,
            0.5,
            0.05,
            &LiveSet::everything(6),
            &mut vec![[0.0; 3]; geom.len()],
        );
        assert!(v0 > 0.0);
        let fd = (vp - vm) / (2.0 * h);
        assert!(
            (fd - gc[i][0]).abs() < 1e-3 + 1e-2 * fd.abs(),
            "{fd} vs {}",
            gc[i][0]
        );
    }
}
