//! Deterministic accumulation of per-point gradients into the grid.
//!
//! Rays are processed in fixed chunks in parallel; each chunk files every point's gradient in
//! a bucket per z-slab of the grid (a point whose stencil straddles two slabs goes into both).
//! Then each slab, in parallel, adds the buckets of all chunks in chunk order to its own part
//! of the gradient arrays. Every voxel thus receives its contributions in the same order
//! whatever the number of threads, so results are bit-identical for any `--threads`.

use super::raymarcher::stencil;
use crate::grid::GridGeometry;
use rayon::prelude::*;

/// About this many z-slabs the scatter runs over. Each voxel receives its contributions in
/// (chunk, point) order whatever the slabs are (a point is filed in the bucket of every slab
/// its stencil touches, in the order the backward pass emits them), so the slab size affects
/// only the parallel split, never the sums.
const SLABS: usize = 16;

/// One point's gradients.
#[derive(Debug, Clone, Copy)]
pub struct PointGrad {
    pub pos: [f32; 3],
    pub density: f32,
    pub colour: [f32; 3],
    /// Which colour field the point's colour came from; [`NO_COLOUR`]: none (its colour
    /// gradient is 0, and the scatter skips it).
    pub field: u8,
}

/// [`PointGrad::field`] of a point whose colour gradient is 0.
pub const NO_COLOUR: u8 = u8::MAX;

/// What the density scatter reads of a point (16 bytes).
#[derive(Debug, Clone, Copy)]
struct DensityGrad {
    pos: [f32; 3],
    density: f32,
}

/// What the colour scatter reads of a point that has a colour gradient.
#[derive(Debug, Clone, Copy)]
struct ColourGrad {
    pos: [f32; 3],
    colour: [f32; 3],
    field: u8,
}

/// One chunk's points whose stencil touches each slab: every point's density gradient, and
/// apart, the colour gradients of the points that have one (most rays lie outside the
/// pictures, where the colour loss gives none). The density and colour sums are separate,
/// so each keeps its (chunk, point) order.
#[derive(Debug, Clone, Default)]
pub struct ChunkBuckets {
    density: Vec<Vec<DensityGrad>>,
    colour: Vec<Vec<ColourGrad>>,
}

#[derive(Debug, Default)]
pub struct GradBuckets {
    slab_z: usize,
    /// `slab_z = 1 << slab_shift`: every point is filed, so its slab is a shift, not two
    /// integer divisions.
    slab_shift: u32,
    slabs: usize,
    /// `chunks[c]`: points of chunk `c`, per slab their stencil touches.
    pub chunks: Vec<ChunkBuckets>,
}

impl GradBuckets {
    pub fn new(n: usize) -> GradBuckets {
        let slab_z = n.div_ceil(SLABS).max(1).next_power_of_two();
        GradBuckets {
            slab_z,
            slab_shift: slab_z.trailing_zeros(),
            slabs: n.div_ceil(slab_z),
            chunks: Vec::new(),
        }
    }

    /// Makes room for `chunks` chunks, emptying every bucket (capacity is kept).
    pub fn prepare(&mut self, chunks: usize) {
        let slabs = self.slabs;
        self.chunks
            .resize_with(chunks.max(self.chunks.len()), || ChunkBuckets {
                density: vec![Vec::new(); slabs],
                colour: vec![Vec::new(); slabs],
            });
        for c in &mut self.chunks {
            c.density.iter_mut().for_each(Vec::clear);
            c.colour.iter_mut().for_each(Vec::clear);
        }
    }

    /// Files a point in the bucket of every slab its stencil touches (`slab_shift` from
    /// [`GradBuckets::slab_shift`]).
    #[inline]
    pub fn file(slab_shift: u32, n: usize, bucket: &mut ChunkBuckets, g: PointGrad) {
        let z = g.pos[2].clamp(0.0, (n - 1) as f32);
        let z0 = (z as i32).min(n.saturating_sub(2) as i32) as usize;
        let s0 = z0 >> slab_shift;
        let s1 = (z0 + 1) >> slab_shift;
        let d = DensityGrad {
            pos: g.pos,
            density: g.density,
        };
        bucket.density[s0].push(d);
        if s1 != s0 {
            bucket.density[s1].push(d);
        }
        if g.field != NO_COLOUR {
            let c = ColourGrad {
                pos: g.pos,
                colour: g.colour,
                field: g.field,
            };
            bucket.colour[s0].push(c);
            if s1 != s0 {
                bucket.colour[s1].push(c);
            }
        }
    }

    pub fn slab_z(&self) -> usize {
        self.slab_z
    }

    pub fn slab_shift(&self) -> u32 {
        self.slab_shift
    }

    /// Adds every filed point to `density` (when `with_density`) and the colour fields (when
    /// `with_colour`).
    pub fn scatter(
        &self,
        geom: &GridGeometry,
        used_chunks: usize,
        density: &mut [f32],
        colours: &mut [Vec<[f32; 3]>],
        with_density: bool,
        with_colour: bool,
    ) {
        if !with_density && !with_colour {
            return;
        }
        let n = geom.n;
        let plane = n * n;
        let slab_len = self.slab_z * plane;
        let mut colour_parts: Vec<Vec<&mut [[f32; 3]]>> =
            (0..self.slabs).map(|_| Vec::new()).collect();
        if with_colour {
            for field in colours.iter_mut() {
                for (s, part) in field.chunks_mut(slab_len).enumerate() {
                    colour_parts[s].push(part);
                }
            }
        }
        density
            .par_chunks_mut(slab_len)
            .zip(colour_parts.par_iter_mut())
            .enumerate()
            .for_each(|(s, (dens, cols))| {
                let lo = s * slab_len;
                let (z_lo, z_hi) = (s * self.slab_z, s * self.slab_z + dens.len() / plane);
                // Corners 0–3 lie on plane base z, 4–7 on the next: which of the two planes
                // this slab holds (one test per plane, not per corner).
                let corners = |z0: usize| {
                    let first = if (z_lo..z_hi).contains(&z0) { 0 } else { 4 };
                    let last = if (z_lo..z_hi).contains(&(z0 + 1)) {
                        8
                    } else {
                        4
                    };
                    first..last
                };
                if with_density {
                    for chunk in &self.chunks[..used_chunks] {
                        for g in &chunk.density[s] {
                            let st = stencil(geom, g.pos);
                            for j in corners(st.base[2]) {
                                dens[st.index[j] - lo] += g.density * st.weight[j];
                            }
                        }
                    }
                }
                if with_colour {
                    for chunk in &self.chunks[..used_chunks] {
                        for g in &chunk.colour[s] {
                            let st = stencil(geom, g.pos);
                            for j in corners(st.base[2]) {
                                let w = st.weight[j];
                                let c = &mut cols[g.field as usize][st.index[j] - lo];
                                c[0] += g.colour[0] * w;
                                c[1] += g.colour[1] * w;
                                c[2] += g.colour[2] * w;
                            }
                        }
                    }
                }
            });
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use glam::Vec3;

    /// The slabs only split the work: every voxel's sum is the one a single thread adding
    /// every point in (chunk, point) order gets, bit for bit, whatever the grid size (and so
    /// the slab size and count).
    #[test]
    fn scatter_equals_direct_accumulation_bit_for_bit() {
        for n in [37, 64, 100] {
            let geom = GridGeometry {
                n,
                min: Vec3::ZERO,
                voxel: 1.0,
            };
            let hi = (n - 1) as f32;
            let mut b = GradBuckets::new(geom.n);
            b.prepare(3);
            let mut direct = vec![0.0f32; geom.len()];
            let mut direct_colour = vec![vec![[0.0f32; 3]; geom.len()]; 2];
            for c in 0..3 {
                for k in 0..2000 {
                    let f = (k * 31 + c * 7) as f32;
                    let pos = [(f * 0.37) % hi, (f * 0.73) % hi, (f * 0.113) % hi];
                    let g = PointGrad {
                        pos,
                        density: 1.0 + (k % 5) as f32 * 0.1,
                        colour: [0.3 + (k % 3) as f32 * 0.01, -0.2, 0.7],
                        field: (k % 2) as u8,
                    };
                    let st = stencil(&geom, pos);
                    for j in 0..8 {
                        let w = st.weight[j];
                        direct[st.index[j]] += g.density * w;
                        let d = &mut direct_colour[g.field as usize][st.index[j]];
                        for ch in 0..3 {
                            d[ch] += g.colour[ch] * w;
                        }
                    }
                    GradBuckets::file(b.slab_shift(), geom.n, &mut b.chunks[c], g);
                }
            }
            let mut dens = vec![0.0f32; geom.len()];
            let mut cols = vec![vec![[0.0f32; 3]; geom.len()]; 2];
            b.scatter(&geom, 3, &mut dens, &mut cols, true, true);
            assert!(dens == direct, "grid {n}: density");
            assert!(cols == direct_colour, "grid {n}: colours");
            assert!(direct.iter().filter(|&&v| v != 0.0).count() > 1000);
        }
    }
}
