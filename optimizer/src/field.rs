//! The optimised parameters: N³ density logits and one colour field (two for the
//! `automia-dual` baseline), the design region, and the mapping from logits to occupancy
//! `o = sigmoid(t1·logit − b)` and density `ρ = clip(o·t2, 0, 1)` (DESIGN.md §8).

use crate::error::ConfigError;
use crate::grid::GridGeometry;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

/// The optimised grid: initialisation and the design region.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct FieldConfig {
    /// Initial logit inside the centred init cube (default 1.5).
    pub init_inside: f32,
    /// Initial logit elsewhere (default −1.0).
    pub init_outside: f32,
    /// Side of the centred init cube as a share of the grid (default 0.85).
    pub init_fraction: f32,
    /// Side of the centred design region as a share of the grid (default 0.95); voxels outside
    /// are masked to zero density, which also keeps the marching surface closed.
    pub design_fraction: f32,
    /// Initial colour of every voxel, sRGB (default mid grey).
    pub init_colour: [f32; 3],
    /// When the design volume stands on the scene's table, the region reaches down to the
    /// grid's bottom layer, the table top (default true): the design can rest on the table
    /// where it is designed. With the region's lower margin (`design_fraction`), designs
    /// float a few voxels above the table (1.4 mm at 128³ on the default scene), and a print
    /// placed on the table sits that much lower than designed: both pictures move by the gap
    /// (path-traced SS 0.934 → 0.848 over five generated pairs at 128³, PERFORMANCE.md).
    pub region_to_floor: bool,
}

impl Default for FieldConfig {
    fn default() -> Self {
        FieldConfig {
            init_inside: 1.5,
            init_outside: -1.0,
            init_fraction: 0.85,
            design_fraction: 0.95,
            init_colour: [0.5, 0.5, 0.5],
            region_to_floor: true,
        }
    }
}

impl FieldConfig {
    pub fn validate(&self) -> Result<(), ConfigError> {
        ConfigError::finite(&[
            ("field.init_inside", self.init_inside),
            ("field.init_outside", self.init_outside),
            ("field.init_fraction", self.init_fraction),
            ("field.design_fraction", self.design_fraction),
        ])?;
        for c in self.init_colour {
            ConfigError::finite(&[("field.init_colour", c)])?;
        }
        ConfigError::unit("field.init_fraction", self.init_fraction)?;
        ConfigError::unit("field.design_fraction", self.design_fraction)?;
        if self.design_fraction <= 0.0 {
            return Err(ConfigError::rule("field.design_fraction: must be positive"));
        }
        Ok(())
    }
}

/// Parameters of the logit → density mapping at one iteration.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DensityParams {
    pub t1: f32,
    pub t2: f32,
    pub b: f32,
}

/// The logistic function, with [`exp_poly`] instead of libm's `expf`, so loops over it
/// vectorise (the full-grid evaluation runs it on every voxel, every iteration).
#[inline(always)]
pub fn sigmoid(x: f32) -> f32 {
    1.0 / (1.0 + exp_poly(-x))
}

/// `e^x` for `x` clamped to [−87, 88], within about 2 ulp of `expf` (Cephes' `expf`
/// reduction and polynomial): `x = k·ln 2 + r` with `|r| ≤ ln 2 / 2`, a degree-6 polynomial
/// for `e^r`, then `2^k` put in the exponent bits. Written by hand, branch-free and without
/// libm calls, because libm's `expf` is a call the compiler cannot vectorise, and the crates
/// that vectorise it (`wide`, `sleef`) would tie the grid code to their vector types.
#[inline(always)]
pub fn exp_poly(x: f32) -> f32 {
    const LOG2E: f32 = std::f32::consts::LOG2_E;
    const LN2_HI: f32 = 0.693_359_4;
    const LN2_LO: f32 = -2.121_944_4e-4;
    // Adding and subtracting 1.5·2^23 rounds to the nearest integer (|x·log2 e| < 2^22).
    const ROUND: f32 = 12_582_912.0;
    let x = x.clamp(-87.0, 88.0);
    let k = (x * LOG2E + ROUND) - ROUND;
    let r = (x - k * LN2_HI) - k * LN2_LO;
    let r2 = r * r;
    let p = ((((1.987_569_1e-4 * r + 1.398_199_9e-3) * r + 8.333_452e-3) * r + 4.166_579_6e-2) * r
        + 1.666_666_5e-1)
        * r
        + 0.5;
    let e = p * r2 + r + 1.0;
    let scale = f32::from_bits(((k as i32 + 127) as u32) << 23);
    e * scale
}

#[derive(Debug, Clone, PartialEq)]
pub struct DesignField {
    pub geom: GridGeometry,
    pub logits: Vec<f32>,
    /// One field per colour model entry, sRGB in [0, 1] at voxel centres.
    pub colours: Vec<Vec<[f32; 3]>>,
    /// Voxels that may hold material (the centred design region).
    pub region: Vec<bool>,
}

/// Whether voxel index `i` along an axis lies in the centred share `fraction` of `n`.
fn in_centre(i: usize, n: usize, fraction: f32) -> bool {
    let half = 0.5 * fraction * n as f32;
    let c = i as f32 + 0.5 - 0.5 * n as f32;
    c.abs() < half
}

impl DesignField {
    pub fn new(geom: GridGeometry, cfg: &FieldConfig, colour_fields: usize) -> DesignField {
        let n = geom.n;
        let mut logits = vec![cfg.init_outside; geom.len()];
        let mut region = vec![false; geom.len()];
        for i in 0..geom.len() {
            let c = geom.coords(i);
            region[i] = c.iter().all(|&v| in_centre(v, n, cfg.design_fraction));
            if c.iter().all(|&v| in_centre(v, n, cfg.init_fraction)) {
                logits[i] = cfg.init_inside;
            }
        }
        DesignField {
            geom,
            logits,
            colours: vec![vec![cfg.init_colour; geom.len()]; colour_fields.max(1)],
            region,
        }
    }

    /// Extends the design region down to the grid's bottom layer: every voxel below a region
    /// voxel of its column joins it (`FieldConfig::region_to_floor`).
    pub fn open_region_to_floor(&mut self) {
        let n = self.geom.n;
        for z in 0..n {
            for x in 0..n {
                let Some(top) = (0..n).find(|&y| self.region[self.geom.index(x, y, z)]) else {
                    continue;
                };
                for y in 0..top {
                    self.region[self.geom.index(x, y, z)] = true;
                }
            }
        }
    }

    /// Occupancy and density of every voxel (zero outside the design region).
    pub fn evaluate(&self, p: DensityParams, occupancy: &mut Vec<f32>, density: &mut Vec<f32>) {
        let len = self.geom.len();
        occupancy.resize(len, 0.0);
        density.resize(len, 0.0);
        let plane = self.geom.n * self.geom.n;
        occupancy
            .par_chunks_mut(plane)
            .zip(density.par_chunks_mut(plane))
            .zip(
                self.logits
                    .par_chunks(plane)
                    .zip(self.region.par_chunks(plane)),
            )
            .for_each(|((o, d), (l, r))| {
                #[cfg(target_arch = "x86_64")]
                if crate::cpu::has_v3() {
                    // SAFETY: the features evaluate_plane_v3 is compiled for were detected.
                    return unsafe { evaluate_plane_v3(p, l, r, o, d) };
                }
                evaluate_plane(p, l, r, o, d)
            });
    }

    /// [`DesignField::evaluate`] and [`BlockGrid::build`] of the density in one pass: each
    /// z-plane's row maxima are taken while the plane is still in cache (the same maxima).
    pub fn evaluate_with_blocks(
        &self,
        p: DensityParams,
        occupancy: &mut Vec<f32>,
        density: &mut Vec<f32>,
        blocks: &mut BlockGrid,
        size: usize,
    ) {
        let len = self.geom.len();
        let n = self.geom.n;
        occupancy.resize(len, 0.0);
        density.resize(len, 0.0);
        let nb = blocks.prepare(n, size);
        let plane = n * n;
        occupancy
            .par_chunks_mut(plane)
            .zip(density.par_chunks_mut(plane))
            .zip(
                self.logits
                    .par_chunks(plane)
                    .zip(self.region.par_chunks(plane)),
            )
            .zip(blocks.row_max.par_chunks_mut(n * nb))
            .for_each(|(((o, d), (l, r)), rm)| {
                #[cfg(target_arch = "x86_64")]
                if crate::cpu::has_v3() {
                    // SAFETY: the features evaluate_plane_v3 is compiled for were detected.
                    unsafe { evaluate_plane_v3(p, l, r, o, d) };
                    return plane_row_max(n, size, d, rm);
                }
                evaluate_plane(p, l, r, o, d);
                plane_row_max(n, size, d, rm);
            });
        blocks.finish(n);
    }

    /// The colour field seen by view `view` (0 direct, 1 mirror).
    pub fn colour_for_view(&self, view: usize) -> &[[f32; 3]] {
        &self.colours[view.min(self.colours.len() - 1)]
    }

    /// The colour that gets printed: the mean of the fields (one field: itself).
    pub fn export_colour(&self) -> Vec<[f32; 3]> {
        if self.colours.len() == 1 {
            return self.colours[0].clone();
        }
        let k = self.colours.len() as f32;
        (0..self.geom.len())
            .map(|i| {
                let mut c = [0.0; 3];
                for f in &self.colours {
                    for ch in 0..3 {
                        c[ch] += f[i][ch] / k;
                    }
                }
                c
            })
            .collect()
    }
}

/// Occupancy and density of one z-plane: a straight branch-free loop (the region selects)
/// that the compiler vectorises.
#[inline(always)]
fn evaluate_plane(p: DensityParams, l: &[f32], r: &[bool], o: &mut [f32], d: &mut [f32]) {
    for i in 0..o.len() {
        let occ = sigmoid(p.t1 * l[i] - p.b);
        let occ = if r[i] { occ } else { 0.0 };
        o[i] = occ;
        d[i] = (occ * p.t2).clamp(0.0, 1.0);
    }
}

/// [`evaluate_plane`] compiled for x86-64-v3 (`crate::cpu`).
///
/// # Safety
/// The CPU must have AVX2 and FMA ([`crate::cpu::has_v3`]).
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
unsafe fn evaluate_plane_v3(p: DensityParams, l: &[f32], r: &[bool], o: &mut [f32], d: &mut [f32]) {
    evaluate_plane(p, l, r, o, d)
}

/// The first stage of [`BlockGrid::build`] for one z-plane: every row's maximum over each
/// block's x range (the block's voxels and the next one).
#[inline]
fn plane_row_max(n: usize, size: usize, plane: &[f32], out: &mut [f32]) {
    let nb = n.div_ceil(size);
    for (row, d) in out.chunks_mut(nb).zip(plane.chunks(n)) {
        for (bx, m) in row.iter_mut().enumerate() {
            let r = (bx * size)..((bx * size + size + 1).min(n));
            *m = d[r].iter().fold(0.0f32, |v, &x| v.max(x));
        }
    }
}

/// Largest density in blocks of `size`³ voxels (each block also covers the next voxel on
/// every axis, so a trilinear stencil whose base lies in the block reads only covered
/// voxels). The renderer skips samples in blocks below its threshold.
#[derive(Debug, Clone, Default)]
pub struct BlockGrid {
    pub size: usize,
    pub blocks: usize,
    pub max: Vec<f32>,
    /// Scratch: each grid row's maximum over every block's x range (`build`'s first stage).
    pub row_max: Vec<f32>,
}

impl BlockGrid {
    pub fn build(&mut self, geom: &GridGeometry, density: &[f32], size: usize) {
        let n = geom.n;
        // Two stages, the same maxima: each grid row's maximum over every block's x range
        // (one sequential read of the density, independent chains per block), then each
        // block's maximum over its rows. One gather per block over its (size + 1)³ voxels
        // was a single dependent chain of scattered reads: 7% of a 128³ design's CPU time.
        let nb = self.prepare(n, size);
        self.row_max
            .par_chunks_mut(n * nb)
            .zip(density.par_chunks(n * n))
            .for_each(|(out, plane)| plane_row_max(n, size, plane, out));
        self.finish(n);
    }

    /// Sizes the arrays for an `n`³ grid in blocks of `size`; returns the blocks per axis.
    fn prepare(&mut self, n: usize, size: usize) -> usize {
        let nb = n.div_ceil(size);
        self.size = size;
        self.blocks = nb;
        self.max.resize(nb * nb * nb, 0.0);
        self.row_max.resize(n * n * nb, 0.0);
        nb
    }

    /// The second stage: each block's maximum over the row maxima of its rows.
    fn finish(&mut self, n: usize) {
        let (size, nb) = (self.size, self.blocks);
        let range = |b: usize| (b * size)..((b * size + size + 1).min(n));
        let row_max = &self.row_max;
        self.max
            .par_chunks_mut(nb * nb)
            .enumerate()
            .for_each(|(bz, slab)| {
                for (by, out) in slab.chunks_mut(nb).enumerate() {
                    out.fill(0.0);
                    for z in range(bz) {
                        for y in range(by) {
                            let r = &row_max[(z * n + y) * nb..(z * n + y + 1) * nb];
                            for (m, &v) in out.iter_mut().zip(r) {
                                *m = m.max(v);
                            }
                        }
                    }
                }
            });
    }

    /// Sizes the arrays for an `n`³ grid in blocks of `size`, every maximum 0: the blocks of
    /// an empty volume, for [`BlockGrid::include`] to raise voxel by voxel.
    pub fn clear(&mut self, n: usize, size: usize) {
        self.prepare(n, size);
        self.max.fill(0.0);
    }

    /// Raises the maximum of every block covering voxel `v` to `value` (at least). Over a
    /// density that is zero but at some voxels, including each of them gives the maxima
    /// [`BlockGrid::build`] gives: the maximum over a block's covered voxels, 0 where they
    /// are all zero.
    pub fn include(&mut self, v: [usize; 3], value: f32) {
        self.for_blocks_covering(v, |m| *m = m.max(value));
    }

    /// Sets the maximum of every block covering voxel `v` back to 0: after the voxels of a
    /// volume that is otherwise empty are cleared, resetting each of them empties the grid.
    pub fn reset(&mut self, v: [usize; 3]) {
        self.for_blocks_covering(v, |m| *m = 0.0);
    }

    fn for_blocks_covering(&mut self, v: [usize; 3], mut f: impl FnMut(&mut f32)) {
        let (size, nb) = (self.size, self.blocks);
        // Block b covers voxels b·size ..= b·size + size, so a voxel on a block's first
        // layer is also covered by the block before it.
        let span = |c: usize| {
            let b = c / size;
            (if c.is_multiple_of(size) && b > 0 {
                b - 1
            } else {
                b
            })..=b
        };
        for bz in span(v[2]) {
            for by in span(v[1]) {
                for bx in span(v[0]) {
                    f(&mut self.max[(bz * nb + by) * nb + bx]);
                }
            }
        }
    }

    /// Largest density a trilinear stencil with this base can see.
    #[inline]
    pub fn max_at(&self, base: [usize; 3]) -> f32 {
        let s = self.size;
        let nb = self.blocks;
        // Every ray point asks this: shifts for power-of-two blocks (the default 4), not
        // three integer divisions.
        let sh = s.trailing_zeros();
        let b = if s == 1 << sh {
            [base[0] >> sh, base[1] >> sh, base[2] >> sh]
        } else {
            [base[0] / s, base[1] / s, base[2] / s]
        };
        self.max[(b[2] * nb + b[1]) * nb + b[0]]
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use glam::Vec3;

    #[test]
    fn polynomial_exp_matches_libm() {
        let mut worst = 0.0f32;
        for k in -8700..8800 {
            let x = k as f32 * 0.01 + 0.003;
            let (a, b) = (exp_poly(x), x.exp());
            worst = worst.max(((a - b) / b).abs());
        }
        assert!(worst < 4e-7, "relative error {worst}");
        assert_eq!(exp_poly(0.0), 1.0);
        assert!(sigmoid(-200.0) >= 0.0 && sigmoid(-200.0) < 1e-37);
        assert_eq!(sigmoid(200.0), 1.0);
    }

    #[test]
    fn the_x86_64_v3_evaluation_gives_the_same_bits() {
        if !crate::cpu::has_v3() {
            eprintln!("skipped: this CPU has no AVX2/FMA, so the v3 path never runs here");
            return;
        }
        let len = 1003;
        let l: Vec<f32> = (0..len)
            .map(|i| ((i * 7919) % 601) as f32 * 0.1 - 30.0)
            .collect();
        let r: Vec<bool> = (0..len).map(|i| i % 7 != 0).collect();
        let p = DensityParams {
            t1: 2.3,
            t2: 0.4,
            b: 0.7,
        };
        let (mut o1, mut d1) = (vec![0.0; len], vec![0.0; len]);
        let (mut o2, mut d2) = (vec![0.0; len], vec![0.0; len]);
        evaluate_plane(p, &l, &r, &mut o1, &mut d1);
        // SAFETY: the features were detected above.
        #[cfg(target_arch = "x86_64")]
        unsafe {
            evaluate_plane_v3(p, &l, &r, &mut o2, &mut d2)
        };
        let bits = |v: &[f32]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
        assert_eq!(bits(&o1), bits(&o2));
        assert_eq!(bits(&d1), bits(&d2));
    }

    #[test]
    fn block_maxima_equal_a_direct_gather() {
        for (n, size) in [(20usize, 4usize), (17, 3), (9, 2), (8, 8), (5, 7)] {
            let geom = GridGeometry {
                n,
                min: Vec3::ZERO,
                voxel: 0.1,
            };
            let d: Vec<f32> = (0..geom.len())
                .map(|i| ((i * 7919) % 1009) as f32 / 1009.0)
                .collect();
            let mut b = BlockGrid::default();
            b.build(&geom, &d, size);
            let nb = n.div_ceil(size);
            assert_eq!(b.max.len(), nb * nb * nb);
            let range = |k: usize| (k * size)..((k * size + size + 1).min(n));
            for bz in 0..nb {
                for by in 0..nb {
                    for bx in 0..nb {
                        let mut v = 0.0f32;
                        for z in range(bz) {
                            for y in range(by) {
                                for x in range(bx) {
                                    v = v.max(d[geom.index(x, y, z)]);
                                }
                            }
                        }
                        assert_eq!(b.max[(bz * nb + by) * nb + bx], v, "{n} {size}");
                    }
                }
            }
        }
    }

    #[test]
    fn the_region_opened_to_the_floor_gains_only_the_layers_below_it() {
        let geom = GridGeometry {
            n: 20,
            min: Vec3::ZERO,
            voxel: 0.1,
        };
        let closed = DesignField::new(geom, &FieldConfig::default(), 1);
        let mut open = closed.clone();
        open.open_region_to_floor();
        // 95% of 20 = 19 voxels centred: indices 1..=18 on each axis.
        for i in 0..geom.len() {
            let [x, y, z] = geom.coords(i);
            let lateral = (1..=18).contains(&x) && (1..=18).contains(&z);
            let expected = lateral && y <= 18;
            assert_eq!(open.region[i], expected, "{x} {y} {z}");
            if y >= 1 {
                assert_eq!(open.region[i], closed.region[i], "only layer 0 changes");
            }
        }
        assert!(!closed.region[geom.index(5, 0, 5)] && open.region[geom.index(5, 0, 5)]);
        assert_eq!(open.logits, closed.logits);
    }

    #[test]
    fn init_cube_region_and_block_maxima() {
        let geom = GridGeometry {
            n: 20,
            min: Vec3::ZERO,
            voxel: 0.1,
        };
        let f = DesignField::new(geom, &FieldConfig::default(), 1);
        // 85% of 20 = 17 voxels → the centred 16 (indices 2..18) start inside.
        assert_eq!(f.logits[geom.index(10, 10, 10)], 1.5);
        assert_eq!(f.logits[geom.index(0, 10, 10)], -1.0);
        assert!(!f.region[geom.index(0, 10, 10)]);
        assert!(f.region[geom.index(1, 10, 10)]);
        let (mut o, mut d) = (Vec::new(), Vec::new());
        let p = DensityParams {
            t1: 1.0,
            t2: 0.5,
            b: 0.0,
        };
        f.evaluate(p, &mut o, &mut d);
        assert_eq!(d[geom.index(0, 3, 3)], 0.0);
        assert!((d[geom.index(5, 5, 5)] - 0.5 * sigmoid(1.5)).abs() < 1e-6);
        let mut b = BlockGrid::default();
        b.build(&geom, &d, 4);
        let (mut o2, mut d2, mut b2) = (Vec::new(), Vec::new(), BlockGrid::default());
        f.evaluate_with_blocks(p, &mut o2, &mut d2, &mut b2, 4);
        assert_eq!((&o2, &d2, &b2.max), (&o, &d, &b.max));
        for i in 0..geom.len() {
            let c = geom.coords(i);
            let base = [c[0].min(18), c[1].min(18), c[2].min(18)];
            for k in 0..8 {
                let cc = [
                    base[0] + (k & 1),
                    base[1] + ((k >> 1) & 1),
                    base[2] + (k >> 2),
                ];
                assert!(d[geom.index(cc[0], cc[1], cc[2])] <= b.max_at(base));
            }
        }
    }
}
