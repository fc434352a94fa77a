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
}

impl Default for FieldConfig {
    fn default() -> Self {
        FieldConfig {
            init_inside: 1.5,
            init_outside: -1.0,
            init_fraction: 0.85,
            design_fraction: 0.95,
            init_colour: [0.5, 0.5, 0.5],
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

#[inline]
pub fn sigmoid(x: f32) -> f32 {
    1.0 / (1.0 + (-x).exp())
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

    /// Occupancy and density of every voxel (zero outside the design region).
    pub fn evaluate(&self, p: DensityParams, occupancy: &mut Vec<f32>, density: &mut Vec<f32>) {
        let len = self.geom.len();
        occupancy.resize(len, 0.0);
        density.resize(len, 0.0);
        occupancy
            .par_iter_mut()
            .zip(density.par_iter_mut())
            .zip(self.logits.par_iter().zip(self.region.par_iter()))
            .for_each(|((o, d), (&l, &r))| {
                if r {
                    *o = sigmoid(p.t1 * l - p.b);
                    *d = (*o * p.t2).clamp(0.0, 1.0);
                } else {
                    *o = 0.0;
                    *d = 0.0;
                }
            });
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

/// Largest density in blocks of `size`³ voxels (each block also covers the next voxel on
/// every axis, so a trilinear stencil whose base lies in the block reads only covered
/// voxels). The renderer skips samples in blocks below its threshold.
#[derive(Debug, Clone, Default)]
pub struct BlockGrid {
    pub size: usize,
    pub blocks: usize,
    pub max: Vec<f32>,
}

impl BlockGrid {
    pub fn build(&mut self, geom: &GridGeometry, density: &[f32], size: usize) {
        let n = geom.n;
        let nb = n.div_ceil(size);
        self.size = size;
        self.blocks = nb;
        self.max.resize(nb * nb * nb, 0.0);
        self.max.par_iter_mut().enumerate().for_each(|(bi, m)| {
            let bx = bi % nb;
            let by = (bi / nb) % nb;
            let bz = bi / (nb * nb);
            let range = |b: usize| (b * size)..((b * size + size + 1).min(n));
            let mut v = 0.0f32;
            for z in range(bz) {
                for y in range(by) {
                    let row = geom.index(0, y, z);
                    for x in range(bx) {
                        v = v.max(density[row + x]);
                    }
                }
            }
            *m = v;
        });
    }

    /// Largest density a trilinear stencil with this base can see.
    #[inline]
    pub fn max_at(&self, base: [usize; 3]) -> f32 {
        let s = self.size;
        let nb = self.blocks;
        self.max[((base[2] / s) * nb + base[1] / s) * nb + base[0] / s]
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use glam::Vec3;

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
