//! The light rectangles tested four at a time: their planes and edge vectors in structure of
//! arrays, so that one ray meets four rectangles in one pass of 4-lane SIMD instead of four
//! scalar [`Rect::intersect`] calls (the scene's lights were tested on every ray and every
//! shadow ray; callgrind put the analytic shapes near the mesh BVH's cost in the direct view).
//!
//! Every lane does exactly the operations of [`Rect::intersect`] in the same order (glam's
//! scalar `dot` is `(x·x' + y·y') + z·z'`), so the distances and the accepted hits are the same
//! values, bit for bit; the closest-hit order is kept by the caller applying lanes in order.

use crate::shape::Rect;
use glam::{Vec3, Vec4};

/// Up to four rectangles; unused lanes have a zero normal and never hit.
#[derive(Debug, Clone, Copy)]
struct Pack {
    corner: [Vec4; 3],
    normal: [Vec4; 3],
    e1_scaled: [Vec4; 3],
    e2_scaled: [Vec4; 3],
}

/// Rectangles in packets of four, in their original order.
#[derive(Debug, Clone, Default)]
pub struct RectPacks {
    packs: Vec<Pack>,
}

/// Per-lane components of a vector field of four rectangles.
fn lanes(rects: &[Rect], f: impl Fn(&Rect) -> Vec3) -> [Vec4; 3] {
    std::array::from_fn(|axis| {
        let mut v = [0.0f32; 4];
        for (lane, r) in rects.iter().enumerate() {
            v[lane] = f(r)[axis];
        }
        Vec4::from_array(v)
    })
}

impl RectPacks {
    pub fn new(rects: &[Rect]) -> Self {
        RectPacks {
            packs: rects
                .chunks(4)
                .map(|c| Pack {
                    corner: lanes(c, |r| r.corner),
                    normal: lanes(c, |r| r.normal),
                    e1_scaled: lanes(c, |r| r.e1_scaled()),
                    e2_scaled: lanes(c, |r| r.e2_scaled()),
                })
                .collect(),
        }
    }

    /// Calls `hit(index, t)` in rectangle order for every rectangle the ray meets at a
    /// distance `t` in (tmin, tmax) (the caller compares each with its closest hit so far, as
    /// sequential [`Rect::intersect`] calls with a shrinking `tmax` would).
    #[inline(always)]
    pub fn for_each_hit(
        &self,
        origin: Vec3,
        dir: Vec3,
        tmin: f32,
        tmax: f32,
        mut hit: impl FnMut(usize, f32),
    ) {
        let (ox, oy, oz) = (
            Vec4::splat(origin.x),
            Vec4::splat(origin.y),
            Vec4::splat(origin.z),
        );
        let (dx, dy, dz) = (Vec4::splat(dir.x), Vec4::splat(dir.y), Vec4::splat(dir.z));
        let (zero, one) = (Vec4::ZERO, Vec4::ONE);
        for (k, p) in self.packs.iter().enumerate() {
            let [nx, ny, nz] = p.normal;
            let [cx, cy, cz] = p.corner;
            // dir·normal, then (corner − origin)·normal / denom.
            let denom = dx * nx + dy * ny + dz * nz;
            let t = ((cx - ox) * nx + (cy - oy) * ny + (cz - oz) * nz) / denom;
            let mut mask =
                denom.cmpne(zero) & t.cmpgt(Vec4::splat(tmin)) & t.cmplt(Vec4::splat(tmax));
            if !mask.any() {
                continue;
            }
            // origin + t·dir − corner, then its coordinates along the two edges.
            let (rx, ry, rz) = (ox + t * dx - cx, oy + t * dy - cy, oz + t * dz - cz);
            let [ax, ay, az] = p.e1_scaled;
            let [bx, by, bz] = p.e2_scaled;
            let a = rx * ax + ry * ay + rz * az;
            let b = rx * bx + ry * by + rz * bz;
            mask &= a.cmpge(zero) & a.cmple(one) & b.cmpge(zero) & b.cmple(one);
            let mut bits = mask.bitmask();
            let ts = t.to_array();
            while bits != 0 {
                let lane = bits.trailing_zeros() as usize;
                bits &= bits - 1;
                hit(4 * k + lane, ts[lane]);
            }
        }
    }

    /// Whether any rectangle lies on the ray within (tmin, tmax).
    #[inline(always)]
    pub fn any_hit(&self, origin: Vec3, dir: Vec3, tmin: f32, tmax: f32) -> bool {
        let mut found = false;
        self.for_each_hit(origin, dir, tmin, tmax, |_, _| found = true);
        found
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sampler::PixelSampler;

    /// Same hits and the same distances, bit for bit, as the scalar test, for 1 to 6
    /// rectangles (one and two packets, padded lanes) and random rays, many of them hitting.
    #[test]
    fn packets_match_the_scalar_rectangle_test() {
        let mut rng = PixelSampler::new(5, 0, 0);
        let mut u3 = |s: f32| Vec3::new(rng.next_1d(), rng.next_1d(), rng.next_1d()) * 2.0 * s - s;
        let mut hits = 0;
        for n in 1..=6usize {
            let rects: Vec<Rect> = (0..n)
                .map(|_| {
                    let e1 = u3(1.0);
                    let e2 = e1.cross(u3(1.0)).normalize() * (0.3 + e1.length());
                    Rect::new(u3(0.5), e1, e2)
                })
                .collect();
            let packs = RectPacks::new(&rects);
            for _ in 0..4000 {
                let o = u3(2.0);
                let target = rects[hits % n].center() + u3(0.6);
                let d = (target - o).normalize();
                let tmax = if hits % 3 == 0 { 1.5 } else { f32::INFINITY };
                let mut scalar = Vec::new();
                for (i, r) in rects.iter().enumerate() {
                    if let Some(t) = r.intersect(o, d, 0.0, f32::INFINITY) {
                        scalar.push((i, t.to_bits()));
                    }
                }
                let mut packed = Vec::new();
                packs.for_each_hit(o, d, 0.0, f32::INFINITY, |i, t| {
                    packed.push((i, t.to_bits()))
                });
                assert_eq!(packed, scalar);
                let any = rects.iter().any(|r| r.intersect(o, d, 0.0, tmax).is_some());
                assert_eq!(packs.any_hit(o, d, 0.0, tmax), any);
                hits += scalar.len();
            }
        }
        assert!(hits > 2000, "too few hits to test anything: {hits}");
    }
}
