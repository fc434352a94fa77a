//! The design grid's geometry: N³ voxels over the object cube, indexed `(z·N + y)·N + x`
//! (x fastest), values living at voxel centres. Grid coordinates `u` put voxel centre
//! `(x, y, z)` at `u = (x, y, z)`, so trilinear lookups are valid for `u ∈ [0, N−1]³`.

use glam::Vec3;
use rayon::prelude::*;
use scenes::Scene;

#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GridGeometry {
    pub n: usize,
    /// World position of the cube's minimum corner.
    pub min: Vec3,
    /// Voxel side in metres.
    pub voxel: f32,
}

/// The 8 corners of a trilinear lookup: base index, the three index strides and the weights.
#[derive(Debug, Clone, Copy)]
pub struct Trilinear {
    pub base: [usize; 3],
    pub frac: [f32; 3],
}

impl Trilinear {
    /// Corner `k` (bit 0: +x, bit 1: +y, bit 2: +z): its (x, y, z) and weight.
    #[inline]
    pub fn corner(&self, k: usize) -> ([usize; 3], f32) {
        let mut c = self.base;
        let mut w = 1.0;
        for a in 0..3 {
            if (k >> a) & 1 == 1 {
                c[a] += 1;
                w *= self.frac[a];
            } else {
                w *= 1.0 - self.frac[a];
            }
        }
        (c, w)
    }
}

impl GridGeometry {
    pub fn new(scene: &Scene, n: usize) -> GridGeometry {
        GridGeometry {
            n,
            min: scene.object.min(),
            voxel: scene.object.extent / n as f32,
        }
    }

    pub fn len(&self) -> usize {
        self.n * self.n * self.n
    }

    pub fn is_empty(&self) -> bool {
        self.n == 0
    }

    #[inline]
    pub fn index(&self, x: usize, y: usize, z: usize) -> usize {
        (z * self.n + y) * self.n + x
    }

    #[inline]
    pub fn coords(&self, i: usize) -> [usize; 3] {
        let n = self.n;
        [i % n, (i / n) % n, i / (n * n)]
    }

    pub fn world_to_grid(&self, p: Vec3) -> Vec3 {
        (p - self.min) / self.voxel - Vec3::splat(0.5)
    }

    pub fn grid_to_world(&self, u: Vec3) -> Vec3 {
        self.min + (u + Vec3::splat(0.5)) * self.voxel
    }

    /// Where the ray `origin + t·dir` (t ≥ 0) enters and leaves the grid's box, if it meets it.
    pub fn ray_span(&self, origin: Vec3, dir: Vec3) -> Option<(f32, f32)> {
        let max = self.min + Vec3::splat(self.voxel * self.n as f32);
        let inv = dir.recip();
        let a = (self.min - origin) * inv;
        let b = (max - origin) * inv;
        let near = a.min(b).max_element().max(0.0);
        let far = a.max(b).min_element();
        (far > near).then_some((near, far))
    }

    /// Trilinear stencil at grid position `u`, clamped to the valid range.
    #[inline]
    pub fn trilinear(&self, u: [f32; 3]) -> Trilinear {
        let hi = (self.n - 1) as f32;
        let mut base = [0usize; 3];
        let mut frac = [0.0f32; 3];
        for a in 0..3 {
            // Clamped to be non-negative, so truncation is floor (and avoids a libm call).
            // Through i32, not usize: x86-64 converts f32 to and from i32 in one instruction
            // each, to and from u64 in several; the values are the same (0 ≤ v < 2³¹).
            let v = u[a].clamp(0.0, hi);
            let b = (v as i32).min(self.n.saturating_sub(2) as i32);
            base[a] = b as usize;
            frac[a] = v - b as f32;
        }
        Trilinear { base, frac }
    }

    /// Trilinear interpolation of a scalar field.
    #[inline]
    pub fn sample(&self, field: &[f32], u: [f32; 3]) -> f32 {
        let t = self.trilinear(u);
        let n = self.n;
        let i0 = self.index(t.base[0], t.base[1], t.base[2]);
        let [fx, fy, fz] = t.frac;
        let v = |o: usize| field[i0 + o];
        let (sy, sz) = (n, n * n);
        let c00 = v(0) + (v(1) - v(0)) * fx;
        let c10 = v(sy) + (v(sy + 1) - v(sy)) * fx;
        let c01 = v(sz) + (v(sz + 1) - v(sz)) * fx;
        let c11 = v(sz + sy) + (v(sz + sy + 1) - v(sz + sy)) * fx;
        let c0 = c00 + (c10 - c00) * fy;
        let c1 = c01 + (c11 - c01) * fy;
        c0 + (c1 - c0) * fz
    }

    /// Trilinear interpolation of a colour field.
    #[inline]
    pub fn sample_colour(&self, field: &[[f32; 3]], u: [f32; 3]) -> [f32; 3] {
        let t = self.trilinear(u);
        let mut out = [0.0f32; 3];
        for k in 0..8 {
            let (c, w) = t.corner(k);
            let v = field[self.index(c[0], c[1], c[2])];
            for ch in 0..3 {
                out[ch] += w * v[ch];
            }
        }
        out
    }
}

/// Marks as occupied (1) every empty (0) voxel of `solid` not 6-connected through empty
/// voxels to the grid's border (IVP's interior and the mesh step's sealed cavities).
///
/// A scanline flood from the border: each seed is widened to its whole x-run of empty
/// voxels, which is marked at once, and the neighbour rows (±y, ±z) over that run seed one
/// voxel per empty run they hold. Most outside voxels lie in long runs, so this visits a
/// row's run in one pass instead of pushing and popping every voxel (a per-voxel fill was
/// serial time in every IVP update). The voxels reached are a set, whatever order the fill
/// visits them in, so the result is that of any flood fill.
pub fn fill_enclosed(geom: &GridGeometry, solid: &mut [u8]) {
    const OUTSIDE: u8 = 2;
    let n = geom.n;
    if n == 0 {
        return;
    }
    // Seeds: (row index z·n + y, x), both below n² (grids are far smaller than 2¹⁶ a side).
    debug_assert!(n * n <= u32::MAX as usize);
    let mut stack: Vec<(u32, u32)> = Vec::new();
    let seed_runs =
        |solid: &[u8], row: usize, x0: usize, x1: usize, stack: &mut Vec<(u32, u32)>| {
            let r = &solid[row * n..(row + 1) * n];
            for x in x0..x1 {
                if r[x] == 0 && (x == x0 || r[x - 1] != 0) {
                    stack.push((row as u32, x as u32));
                }
            }
        };
    for z in 0..n {
        for y in 0..n {
            let row = z * n + y;
            if z == 0 || y == 0 || z + 1 == n || y + 1 == n {
                seed_runs(solid, row, 0, n, &mut stack);
            } else {
                for x in [0, n - 1] {
                    if solid[row * n + x] == 0 {
                        stack.push((row as u32, x as u32));
                    }
                }
            }
        }
    }
    while let Some((row, x)) = stack.pop() {
        let (row, x) = (row as usize, x as usize);
        let r = &mut solid[row * n..(row + 1) * n];
        if r[x] != 0 {
            continue;
        }
        let mut x0 = x;
        while x0 > 0 && r[x0 - 1] == 0 {
            x0 -= 1;
        }
        let mut x1 = x + 1;
        while x1 < n && r[x1] == 0 {
            x1 += 1;
        }
        r[x0..x1].fill(OUTSIDE);
        let (y, z) = (row % n, row / n);
        if y > 0 {
            seed_runs(solid, row - 1, x0, x1, &mut stack);
        }
        if y + 1 < n {
            seed_runs(solid, row + 1, x0, x1, &mut stack);
        }
        if z > 0 {
            seed_runs(solid, row - n, x0, x1, &mut stack);
        }
        if z + 1 < n {
            seed_runs(solid, row + n, x0, x1, &mut stack);
        }
    }
    solid
        .par_iter_mut()
        .for_each(|v| *v = (*v != OUTSIDE) as u8);
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn trilinear_reproduces_linear_fields_and_weights_sum_to_one() {
        let g = GridGeometry {
            n: 5,
            min: Vec3::ZERO,
            voxel: 1.0,
        };
        let f: Vec<f32> = (0..g.len())
            .map(|i| {
                let [x, y, z] = g.coords(i);
                1.0 + 2.0 * x as f32 - y as f32 + 0.5 * z as f32
            })
            .collect();
        for u in [[0.3, 1.7, 2.2], [3.99, 0.0, 4.0], [2.0, 2.0, 2.0]] {
            let expect = 1.0 + 2.0 * u[0] - u[1] + 0.5 * u[2];
            assert!((g.sample(&f, u) - expect).abs() < 1e-5);
            let t = g.trilinear(u);
            let s: f32 = (0..8).map(|k| t.corner(k).1).sum();
            assert!((s - 1.0).abs() < 1e-6);
        }
        let p = Vec3::new(1.3, 2.7, 0.2);
        assert!((g.grid_to_world(g.world_to_grid(p)) - p).length() < 1e-6);
    }
}
