//! Grid regularisers and their gradients with respect to the occupancy `o` (or the colours),
//! computed by gathering from neighbours over the live set's rows, so the result does not
//! depend on thread count.
//!
//! - Laplacian: `mean_i (o_i − mean of its 6 neighbours)²` over voxels with all 6 neighbours.
//! - TV: `mean over axis-neighbour pairs of huber_ε(o_i − o_j)`, normalised by N³, with the
//!   Huber-smoothed |x| (`x²/2ε` below ε, `|x| − ε/2` above): smooth like `sqrt(x² + ε²)`
//!   but with neither a square root nor a division per pair, which matters at 128³.
//! - Sparsity `mean(o)` and binarisation `mean(o(1 − o))` over voxels outside the interior.
//! - Colour TV (`colour_tv.rs`): like TV (Huber) on each channel, over pairs whose
//!   occupancies both exceed the iso level, normalised by the number of such pairs.
//!
//! Outside the live set the occupancy is below the renderer's skip threshold, so the terms
//! are (to that threshold) constant there and are neither evaluated nor differentiated.

use crate::error::ConfigError;
use crate::grid::GridGeometry;
use crate::live::LiveSet;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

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

impl RegulariserConfig {
    pub fn validate(&self) -> Result<(), ConfigError> {
        ConfigError::finite(&[
            ("regularisers.laplacian", self.laplacian),
            ("regularisers.tv", self.tv),
            ("regularisers.sparsity", self.sparsity),
            ("regularisers.binarisation", self.binarisation),
            ("regularisers.ramp_from", self.ramp_from),
            ("regularisers.ramp_length", self.ramp_length),
            ("regularisers.tv_eps", self.tv_eps),
        ])
    }
}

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

impl RegValues {
    /// Not computed (iterations that are not logged).
    pub fn nan() -> RegValues {
        RegValues {
            laplacian: f32::NAN,
            tv: f32::NAN,
            sparsity: f32::NAN,
            binarisation: f32::NAN,
        }
    }
}

/// Huber-smoothed |d| and its derivative; `inv_eps` is 1/ε. Written without branches
/// (the derivative is `d/ε` clamped to ±1, which is `sign(d)` beyond ε) so loops over it
/// vectorise.
#[inline(always)]
pub(super) fn huber(d: f32, eps: f32, inv_eps: f32) -> (f32, f32) {
    let a = d.abs();
    let value = if a <= eps {
        0.5 * d * d * inv_eps
    } else {
        a - 0.5 * eps
    };
    (value, (d * inv_eps).clamp(-1.0, 1.0))
}

/// The rows around `row` of a per-voxel array: this, −y, +y, −z, +z. A missing neighbour
/// row is the row itself, so its differences (and, at the border, its residual, which is
/// zero there) contribute exactly nothing.
pub(super) fn rows<T>(a: &[T], n: usize, row: usize) -> [&[T]; 5] {
    let (y, z) = (row % n, row / n);
    let at = |r: usize| &a[r * n..(r + 1) * n];
    [
        at(row),
        at(if y > 0 { row - 1 } else { row }),
        at(if y + 1 < n { row + 1 } else { row }),
        at(if z > 0 { row - n } else { row }),
        at(if z + 1 < n { row + n } else { row }),
    ]
}

/// Per-voxel weights of the gradient terms (already divided by N³).
struct VoxelWeights {
    laplacian: f32,
    tv: f32,
    sparsity: f32,
    binarisation: f32,
    eps: f32,
    inv_eps: f32,
}

/// The gradient of every term at voxel `x` of a row, adding to `g[x]`; with `VALUES` also
/// the terms' sums. `o` and `r` are the occupancy and residual rows: this, −y, +y, −z, +z;
/// `xm` and `xp` index the x neighbours (the voxel itself where there is none).
/// Terms with zero weight add exactly zero, so the result equals evaluating only the
/// enabled terms, bit for bit, whichever path computes it.
#[inline(always)]
#[allow(clippy::too_many_arguments)]
fn voxel<const VALUES: bool>(
    x: usize,
    xm: usize,
    xp: usize,
    o: &[&[f32]; 5],
    r: &[&[f32]; 5],
    inside: &[bool],
    k: &VoxelWeights,
    g: &mut [f32],
    sums: &mut [f32; 4],
) {
    let c = o[0][x];
    let nb = [o[0][xm], o[0][xp], o[1][x], o[2][x], o[3][x], o[4][x]];
    let ri = r[0][x];
    let rn = [r[0][xm], r[0][xp], r[1][x], r[2][x], r[3][x], r[4][x]];
    let outside = inside.is_empty() || !inside[x];
    let (acc, s) = voxel_terms(c, nb, ri, rn, outside, k);
    if VALUES {
        for j in 0..4 {
            sums[j] += s[j];
        }
    }
    g[x] += acc;
}

/// One voxel's gradient and its contributions to the four sums (Laplacian residual², TV
/// over the +axis pairs, sparsity, binarisation).
#[inline(always)]
fn voxel_terms(
    o: f32,
    nb: [f32; 6],
    r: f32,
    rn: [f32; 6],
    outside: bool,
    k: &VoxelWeights,
) -> (f32, [f32; 4]) {
    let mut s = r;
    for v in rn {
        s -= v / 6.0;
    }
    let mut acc = k.laplacian * s;
    let mut tv = 0.0f32;
    for (j, v) in nb.iter().enumerate() {
        let (h, dh) = huber(o - v, k.eps, k.inv_eps);
        acc += k.tv * dh;
        if j % 2 == 1 {
            tv += h;
        }
    }
    let out = if outside { 1.0f32 } else { 0.0 };
    acc += out * k.sparsity;
    acc += out * k.binarisation * (1.0 - 2.0 * o);
    (acc, [r * r, tv, out * o, out * o * (1.0 - o)])
}

/// The gradient of voxels `a..b` of a row (every one with both x neighbours, `a ≥ 1`), added
/// to `g`: the arithmetic of [`voxel`] on slices of one length, so the loop runs without
/// bounds checks and vectorises (it was scalar, the density sweep's largest cost).
#[inline(always)]
fn run_inner(
    a: usize,
    b: usize,
    o: &[&[f32]; 5],
    r: &[&[f32]; 5],
    inside: &[bool],
    k: &VoxelWeights,
    g: &mut [f32],
) {
    if inside.is_empty() {
        run_rows::<false>(a, b, o, r, &[], k, g);
    } else {
        run_rows::<true>(a, b, o, r, &inside[a..b], k, g);
    }
}

/// [`run_inner`]'s loop; `INSIDE`: `inside` holds the run's interior flags (otherwise no
/// voxel is interior).
#[inline(always)]
fn run_rows<const INSIDE: bool>(
    a: usize,
    b: usize,
    o: &[&[f32]; 5],
    r: &[&[f32]; 5],
    inside: &[bool],
    k: &VoxelWeights,
    g: &mut [f32],
) {
    let len = b - a;
    // Every slice cut to `len` here, where the compiler sees it, so the loop needs no checks.
    #[inline(always)]
    fn cut_at(row: &[f32], from: usize, len: usize) -> &[f32] {
        &row[from..from + len]
    }
    let cut = |row, from| cut_at(row, from, len);
    let (c, xm, xp) = (cut(o[0], a), cut(o[0], a - 1), cut(o[0], a + 1));
    let (on0, on1, on2, on3) = (cut(o[1], a), cut(o[2], a), cut(o[3], a), cut(o[4], a));
    let (rc, rxm, rxp) = (cut(r[0], a), cut(r[0], a - 1), cut(r[0], a + 1));
    let (rn0, rn1, rn2, rn3) = (cut(r[1], a), cut(r[2], a), cut(r[3], a), cut(r[4], a));
    let g = &mut g[a..a + len];
    let inside = if INSIDE { &inside[..len] } else { inside };
    for j in 0..len {
        let nb = [xm[j], xp[j], on0[j], on1[j], on2[j], on3[j]];
        let rnb = [rxm[j], rxp[j], rn0[j], rn1[j], rn2[j], rn3[j]];
        let outside = if INSIDE { !inside[j] } else { true };
        g[j] += voxel_terms(c[j], nb, rc[j], rnb, outside, k).0;
    }
}

/// [`run_inner`] compiled for x86-64-v3 (`crate::cpu`): 8 lanes instead of 4, the same bits.
///
/// # Safety
/// The CPU must have AVX2 and FMA ([`crate::cpu::has_v3`]).
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
unsafe fn run_inner_v3(
    a: usize,
    b: usize,
    o: &[&[f32]; 5],
    r: &[&[f32]; 5],
    inside: &[bool],
    k: &VoxelWeights,
    g: &mut [f32],
) {
    run_inner(a, b, o, r, inside, k, g)
}

/// The Laplacian's residual `o_i − mean of its 6 neighbours` of every live voxel with all 6
/// neighbours (0 for the other live voxels). Entries off the live set are not written: they
/// must already be zero, as the gradient gathers read them without a membership test.
pub fn laplacian_residuals(geom: &GridGeometry, occ: &[f32], live: &LiveSet, residual: &mut [f32]) {
    let n = geom.n;
    residual
        .par_chunks_mut(n)
        .enumerate()
        .for_each(|(row, res)| {
            let (y, z) = (row % n, row / n);
            let inner_row = y > 0 && y + 1 < n && z > 0 && z + 1 < n;
            for &(x0, x1) in live.runs(y, z) {
                let (x0, x1) = (x0 as usize, x1 as usize);
                if !inner_row {
                    res[x0..x1].fill(0.0);
                    continue;
                }
                // The run's voxels with both x neighbours; the grid's first and last x have
                // a zero residual.
                let (a, b) = (x0.max(1), x1.min(n - 1));
                res[x0..a.min(x1)].fill(0.0);
                res[b.max(x0)..x1].fill(0.0);
                if a >= b {
                    continue;
                }
                let o = rows(occ, n, row);
                // Straight-line code over the run, so it vectorises; the neighbours in the
                // order −x, +x, −y, +y, −z, +z, summed left to right (the same bits as a
                // summing iterator).
                let (c, xm, xp) = (&o[0][a..b], &o[0][a - 1..b - 1], &o[0][a + 1..b + 1]);
                let (ym, yp, zm, zp) = (&o[1][a..b], &o[2][a..b], &o[3][a..b], &o[4][a..b]);
                for (j, r) in res[a..b].iter_mut().enumerate() {
                    let s = xm[j] + xp[j] + ym[j] + yp[j] + zm[j] + zp[j];
                    *r = c[j] - s / 6.0;
                }
            }
        });
}

/// The density regularisers' gradient, one x-run of a grid row at a time, so a caller can
/// fuse it with the steps that follow on the same voxels (`crate::sweep`).
pub struct DensityRegulariser<'a> {
    n: usize,
    occ: &'a [f32],
    /// The Laplacian's residual (zero off the live set); unused when its weight is zero.
    residual: &'a [f32],
    interior: &'a [bool],
    lap_on: bool,
    k: VoxelWeights,
}

impl<'a> DensityRegulariser<'a> {
    /// `residual` holds [`laplacian_residuals`] when `w.laplacian > 0` (anything otherwise);
    /// `interior` marks voxels excluded from sparsity and binarisation (empty: none).
    pub fn new(
        geom: &GridGeometry,
        occ: &'a [f32],
        interior: &'a [bool],
        w: RegWeights,
        residual: &'a [f32],
    ) -> Self {
        let inv = 1.0 / geom.len() as f32;
        let lap_on = w.laplacian > 0.0;
        DensityRegulariser {
            n: geom.n,
            occ,
            residual,
            interior,
            lap_on,
            k: VoxelWeights {
                laplacian: if lap_on { w.laplacian * 2.0 * inv } else { 0.0 },
                tv: w.tv * inv,
                sparsity: w.sparsity * inv,
                binarisation: w.binarisation * inv,
                eps: w.tv_eps,
                inv_eps: 1.0 / w.tv_eps,
            },
        }
    }

    /// Adds the gradient of voxels `x0..x1` of grid row `row` to `g[x]` (`g` is indexed
    /// by x within the row); with `sums`, also adds the four terms' unweighted sums
    /// (Laplacian residual², TV, sparsity, binarisation) for [`DensityRegulariser::values`].
    #[inline]
    pub fn run(
        &self,
        row: usize,
        x0: usize,
        x1: usize,
        g: &mut [f32],
        sums: Option<&mut [f32; 4]>,
    ) {
        let n = self.n;
        let (occ, k) = (self.occ, &self.k);
        let o = rows(occ, n, row);
        // Without the Laplacian the residual is not computed; its weight is zero then.
        let r = if self.lap_on {
            rows(self.residual, n, row)
        } else {
            o
        };
        let inside: &[bool] = if self.interior.is_empty() {
            &[]
        } else {
            &self.interior[row * n..(row + 1) * n]
        };
        let clamped = |x: usize| (x, x.saturating_sub(1), (x + 1).min(n - 1));
        match sums {
            Some(sums) => {
                for (x, xm, xp) in (x0..x1).map(clamped) {
                    voxel::<true>(x, xm, xp, &o, &r, inside, k, g, sums);
                }
            }
            None => {
                let sums = &mut [0.0; 4];
                // The run's inner part has both x neighbours: straight-line code the
                // compiler vectorises; the ends clamp their x neighbour.
                let (a, b) = (x0.max(1), x1.min(n - 1));
                for (x, xm, xp) in (x0..a.min(x1)).map(clamped) {
                    voxel::<false>(x, xm, xp, &o, &r, inside, k, g, sums);
                }
                if a < b {
                    #[cfg(target_arch = "x86_64")]
                    if crate::cpu::has_v3() {
                        // SAFETY: the features run_inner_v3 is compiled for were detected.
                        unsafe { run_inner_v3(a, b, &o, &r, inside, k, g) };
                    } else {
                        run_inner(a, b, &o, &r, inside, k, g);
                    }
                    #[cfg(not(target_arch = "x86_64"))]
                    run_inner(a, b, &o, &r, inside, k, g);
                }
                for (x, xm, xp) in (b.max(a).max(x0)..x1).map(clamped) {
                    voxel::<false>(x, xm, xp, &o, &r, inside, k, g, sums);
                }
            }
        }
    }

    /// The weighted values from the sums [`DensityRegulariser::run`] added up.
    pub fn values(geom: &GridGeometry, w: RegWeights, sums: [f32; 4]) -> RegValues {
        let inv = 1.0 / geom.len() as f32;
        RegValues {
            laplacian: w.laplacian * sums[0] * inv,
            tv: w.tv * sums[1] * inv,
            sparsity: w.sparsity * sums[2] * inv,
            binarisation: w.binarisation * sums[3] * inv,
        }
    }
}

/// Per-row partial sums added in row order: the same for any thread count.
pub fn add_sums(partial: &[[f32; 4]]) -> [f32; 4] {
    partial.iter().fold([0.0f32; 4], |a, b| {
        [a[0] + b[0], a[1] + b[1], a[2] + b[2], a[3] + b[3]]
    })
}

/// Adds the regularisers' gradients to `grad` (live voxels only) and returns their values
/// when `values` is set (NaN otherwise: they are needed only for the loss log, and leaving
/// the sums out lets the compiler vectorise the gradient loop). `interior` marks voxels
/// excluded from sparsity and binarisation (empty slice: none). The design loop runs the same
/// arithmetic fused with IVP, the chain rule and Adam (`crate::sweep`).
#[allow(clippy::too_many_arguments)]
pub fn density_regularisers(
    geom: &GridGeometry,
    occ: &[f32],
    interior: &[bool],
    w: RegWeights,
    live: &LiveSet,
    residual: &mut Vec<f32>,
    grad: &mut [f32],
    values: bool,
) -> RegValues {
    let n = geom.n;
    residual.resize(geom.len(), 0.0);
    if w.laplacian > 0.0 {
        residual.par_iter_mut().for_each(|r| *r = 0.0);
        laplacian_residuals(geom, occ, live, residual);
    }
    let reg = DensityRegulariser::new(geom, occ, interior, w, residual);
    let row_pass = |row: usize, g: &mut [f32], mut sums: Option<&mut [f32; 4]>| {
        for &(x0, x1) in live.runs(row % n, row / n) {
            reg.run(row, x0 as usize, x1 as usize, g, sums.as_deref_mut());
        }
    };
    if values {
        let partial: Vec<[f32; 4]> = grad
            .par_chunks_mut(n)
            .enumerate()
            .map(|(row, g)| {
                let mut sums = [0.0f32; 4];
                row_pass(row, g, Some(&mut sums));
                sums
            })
            .collect();
        DensityRegulariser::values(geom, w, add_sums(&partial))
    } else {
        grad.par_chunks_mut(n).enumerate().for_each(|(row, g)| {
            row_pass(row, g, None);
        });
        RegValues::nan()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::losses::colour_tv;
    use glam::Vec3;

    /// The 6 face neighbours of (x, y, z) at index `i`: −x, +x, −y, +y, −z, +z.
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

    #[test]
    fn laplacian_residuals_equal_the_direct_sum_bit_for_bit() {
        let n = 19;
        let geom = GridGeometry {
            n,
            min: Vec3::ZERO,
            voxel: 1.0,
        };
        let occ: Vec<f32> = (0..geom.len())
            .map(|i| ((i * 7919) % 101) as f32 / 101.0)
            .collect();
        let dens: Vec<f32> = (0..geom.len())
            .map(|i| geom.coords(i)[0].is_multiple_of(12) as u8 as f32)
            .collect();
        let mut blocks = crate::field::BlockGrid::default();
        blocks.build(&geom, &dens, 2);
        let mut partial = LiveSet::default();
        partial.build(n, &blocks, 0.5);
        assert!(partial.voxels() < geom.len() && partial.runs(5, 5).len() >= 2);
        for live in [LiveSet::everything(n), partial] {
            let mut res = vec![0.0f32; geom.len()];
            laplacian_residuals(&geom, &occ, &live, &mut res);
            for i in 0..geom.len() {
                let [x, y, z] = geom.coords(i);
                let want = if !live.contains(x, y, z) {
                    0.0
                } else if x > 0 && y > 0 && z > 0 && x + 1 < n && y + 1 < n && z + 1 < n {
                    let s: f32 = neighbours(n, x, y, z, i)
                        .iter()
                        .map(|j| occ[j.unwrap()])
                        .sum();
                    occ[i] - s / 6.0
                } else {
                    0.0
                };
                assert_eq!(res[i].to_bits(), want.to_bits(), "{x} {y} {z}");
            }
        }
    }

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
                true,
            );
            // The gradient-only path gives the same gradient, bit for bit.
            let mut g2 = vec![0.0; occ.len()];
            density_regularisers(
                &geom,
                occ,
                &interior,
                w,
                &LiveSet::everything(6),
                res,
                &mut g2,
                false,
            );
            assert_eq!(g, g2);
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
            true,
        );
        let value_at = |c: &[[f32; 3]]| {
            colour_tv(
                &geom,
                &occ2,
                0.5,
                c,
                0.5,
                0.05,
                &LiveSet::everything(6),
                &mut vec![[0.0; 3]; geom.len()],
                true,
            )
        };
        let i = 100;
        let mut c2 = col.clone();
        c2[i][0] += h;
        let vp = value_at(&c2);
        c2[i][0] -= 2.0 * h;
        let vm = value_at(&c2);
        assert!(v0 > 0.0);
        let fd = (vp - vm) / (2.0 * h);
        assert!(
            (fd - gc[i][0]).abs() < 1e-3 + 1e-2 * fd.abs(),
            "{fd} vs {}",
            gc[i][0]
        );
    }

    /// The vectorised inner loop (baseline and x86-64-v3) against the scalar per-voxel path
    /// the loss-logging iterations take, bit for bit, with and without an interior, on rows
    /// whose runs cover the borders and odd lengths.
    #[test]
    fn the_vectorised_run_gives_the_scalar_bits() {
        let n = 37;
        let geom = GridGeometry {
            n,
            min: Vec3::ZERO,
            voxel: 1.0,
        };
        let len = geom.len();
        let occ: Vec<f32> = (0..len)
            .map(|i| ((i * 7919) % 1009) as f32 / 1009.0)
            .collect();
        let mask: Vec<bool> = (0..len).map(|i| (i * 31) % 7 < 3).collect();
        let w = RegWeights {
            laplacian: 0.05,
            tv: 0.01,
            sparsity: 0.01,
            binarisation: 0.02,
            tv_eps: 1e-3,
        };
        let live = LiveSet::everything(n);
        let mut residual = vec![0.0; len];
        laplacian_residuals(&geom, &occ, &live, &mut residual);
        let bits = |v: &[f32]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
        for interior in [&[][..], &mask[..]] {
            let reg = DensityRegulariser::new(&geom, &occ, interior, w, &residual);
            for row in [0, 1, 5 * n + 3, n * n / 2, n * n - 1] {
                let o = rows(&occ, n, row);
                let r = rows(&residual, n, row);
                let inside = if interior.is_empty() {
                    &[][..]
                } else {
                    &interior[row * n..(row + 1) * n]
                };
                for (x0, x1) in [(1, n - 1), (2, 11), (3, 4), (9, 30)] {
                    let start: Vec<f32> = (0..n).map(|x| x as f32 * 1e-3).collect();
                    let mut scalar = start.clone();
                    let mut sums = [0.0; 4];
                    for x in x0..x1 {
                        voxel::<true>(
                            x,
                            x - 1,
                            x + 1,
                            &o,
                            &r,
                            inside,
                            &reg.k,
                            &mut scalar,
                            &mut sums,
                        );
                    }
                    let mut simd = start.clone();
                    run_inner(x0, x1, &o, &r, inside, &reg.k, &mut simd);
                    assert_eq!(bits(&scalar), bits(&simd), "row {row} {x0}..{x1}");
                    assert_ne!(bits(&scalar), bits(&start));
                    #[cfg(target_arch = "x86_64")]
                    if crate::cpu::has_v3() {
                        let mut v3 = start.clone();
                        // SAFETY: the features were detected.
                        unsafe { run_inner_v3(x0, x1, &o, &r, inside, &reg.k, &mut v3) };
                        assert_eq!(bits(&scalar), bits(&v3), "v3 row {row} {x0}..{x1}");
                    }
                }
            }
        }
    }
}
