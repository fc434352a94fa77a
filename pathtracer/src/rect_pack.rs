//! The light rectangles and the mirror disk tested four at a time: their planes, edge
//! vectors and the disk's radius in structure of arrays, so that one ray meets four of them
//! in one pass of 4-lane SIMD instead of separate scalar [`Rect::intersect`] and
//! `MirrorDisk::intersect` (kept for the tests) calls. Both are tested on every ray and
//! shadow ray: run a second time in a direct view (an in-process A/B), the scalar disk test
//! and the rectangles' pass each cost about 5% of the render, and the disk's moving into a
//! spare lane made the direct view 2–7% faster.
//!
//! Every lane does exactly the operations of the scalar tests in the same order (glam's
//! scalar `dot` is `(x·x' + y·y') + z·z'`, `length_squared` likewise), so the distances and
//! the accepted hits are the same values, bit for bit (tested).

use crate::shape::{MirrorDisk, Rect};
use glam::{Vec3, Vec4};

/// Up to four lanes: rectangles, or the disk (its centre in `corner`); unused lanes have a
/// zero normal and never hit.
#[derive(Debug, Clone, Copy)]
struct Pack {
    corner: [Vec4; 3],
    normal: [Vec4; 3],
    e1_scaled: [Vec4; 3],
    e2_scaled: [Vec4; 3],
    /// The disk lane's squared outer radius (0 in rectangle lanes).
    outer2: Vec4,
    /// Bit `lane` set where the lane holds the disk.
    disk_lanes: u32,
}

/// Where a ray crosses the disk's plane within its outer radius.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DiskCrossing {
    pub t: f32,
    /// Squared distance of the crossing from the centre.
    pub r2: f32,
    /// `dir · normal` (negative from the reflecting side).
    pub denom: f32,
}

/// What one pass found: the disk crossing, and the nearest rectangle (the first of equal
/// distances), each within (tmin, tmax).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PlaneHits {
    pub disk: Option<DiskCrossing>,
    pub rect: Option<(usize, f32)>,
}

/// The rectangles in their order, then the disk, in packets of four.
#[derive(Debug, Clone, Default)]
pub struct PlanePacks {
    packs: Vec<Pack>,
    /// Number of rectangles; the disk, if any, is entry `rects`.
    rects: usize,
}

/// One lane's data.
#[derive(Clone, Copy)]
struct Lane {
    corner: Vec3,
    normal: Vec3,
    e1_scaled: Vec3,
    e2_scaled: Vec3,
    outer2: f32,
    disk: bool,
}

/// Per-lane components of a vector field of up to four lanes.
fn lanes(c: &[Lane], f: impl Fn(&Lane) -> Vec3) -> [Vec4; 3] {
    std::array::from_fn(|axis| {
        let mut v = [0.0f32; 4];
        for (lane, l) in c.iter().enumerate() {
            v[lane] = f(l)[axis];
        }
        Vec4::from_array(v)
    })
}

impl PlanePacks {
    pub fn new(rects: &[Rect], disk: Option<&MirrorDisk>) -> Self {
        let mut all: Vec<Lane> = rects
            .iter()
            .map(|r| Lane {
                corner: r.corner,
                normal: r.normal,
                e1_scaled: r.e1_scaled(),
                e2_scaled: r.e2_scaled(),
                outer2: 0.0,
                disk: false,
            })
            .collect();
        if let Some(d) = disk {
            all.push(Lane {
                corner: d.center,
                normal: d.normal,
                e1_scaled: Vec3::ZERO,
                e2_scaled: Vec3::ZERO,
                outer2: d.outer_radius * d.outer_radius,
                disk: true,
            });
        }
        PlanePacks {
            packs: all
                .chunks(4)
                .map(|c| {
                    let mut outer2 = [0.0f32; 4];
                    let mut disk_lanes = 0u32;
                    for (lane, l) in c.iter().enumerate() {
                        outer2[lane] = l.outer2;
                        disk_lanes |= (l.disk as u32) << lane;
                    }
                    Pack {
                        corner: lanes(c, |l| l.corner),
                        normal: lanes(c, |l| l.normal),
                        e1_scaled: lanes(c, |l| l.e1_scaled),
                        e2_scaled: lanes(c, |l| l.e2_scaled),
                        outer2: Vec4::from_array(outer2),
                        disk_lanes,
                    }
                })
                .collect(),
            rects: rects.len(),
        }
    }

    /// Calls `hit(entry, t, r2, denom)` in entry order for every rectangle or disk the ray
    /// meets at a distance `t` in (tmin, tmax); `r2` and `denom` are the disk's squared
    /// radius of the crossing and `dir · normal` (meaningful for the disk only).
    #[inline(always)]
    fn for_each_hit(
        &self,
        origin: Vec3,
        dir: Vec3,
        tmin: f32,
        tmax: f32,
        mut hit: impl FnMut(usize, f32, f32, f32),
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
            let plane = denom.cmpne(zero) & t.cmpgt(Vec4::splat(tmin)) & t.cmplt(Vec4::splat(tmax));
            let plane = plane.bitmask();
            if plane == 0 {
                continue;
            }
            // origin + t·dir − corner, then its coordinates along the two edges, or (the
            // disk) its squared length.
            let (rx, ry, rz) = (ox + t * dx - cx, oy + t * dy - cy, oz + t * dz - cz);
            let [ax, ay, az] = p.e1_scaled;
            let [bx, by, bz] = p.e2_scaled;
            let a = rx * ax + ry * ay + rz * az;
            let b = rx * bx + ry * by + rz * bz;
            let r2 = rx * rx + ry * ry + rz * rz;
            let in_rect = (a.cmpge(zero) & a.cmple(one) & b.cmpge(zero) & b.cmple(one)).bitmask();
            let in_disk = !r2.cmpgt(p.outer2).bitmask() & 0xf;
            let mut bits = plane & ((in_rect & !p.disk_lanes) | (in_disk & p.disk_lanes));
            if bits == 0 {
                continue;
            }
            let (ts, r2s, denoms) = (t.to_array(), r2.to_array(), denom.to_array());
            while bits != 0 {
                let lane = bits.trailing_zeros() as usize;
                bits &= bits - 1;
                hit(4 * k + lane, ts[lane], r2s[lane], denoms[lane]);
            }
        }
    }

    /// The disk crossing and the nearest rectangle within (tmin, tmax), in one pass.
    #[inline(always)]
    pub fn closest(&self, origin: Vec3, dir: Vec3, tmin: f32, tmax: f32) -> PlaneHits {
        let mut out = PlaneHits {
            disk: None,
            rect: None,
        };
        let rects = self.rects;
        self.for_each_hit(origin, dir, tmin, tmax, |i, t, r2, denom| {
            if i == rects {
                out.disk = Some(DiskCrossing { t, r2, denom });
            } else if out.rect.is_none_or(|(_, best)| t < best) {
                out.rect = Some((i, t));
            }
        });
        out
    }

    /// Whether any rectangle or the disk lies on the ray within (tmin, tmax).
    #[inline(always)]
    pub fn any_hit(&self, origin: Vec3, dir: Vec3, tmin: f32, tmax: f32) -> bool {
        let mut found = false;
        self.for_each_hit(origin, dir, tmin, tmax, |_, _, _, _| found = true);
        found
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sampler::PixelSampler;

    /// The same hits and the same values, bit for bit, as the scalar tests applied one after
    /// another (the rectangles in order with a shrinking tmax, the disk on its own), for 1 to
    /// 7 rectangles with and without the disk (one and two packets, the disk in a packet of
    /// its own or beside rectangles, padded lanes) and random rays, many of them hitting.
    #[test]
    fn packets_match_the_scalar_rectangle_and_disk_tests() {
        let mut rng = PixelSampler::new(5, 0, 0);
        let mut u3 = |s: f32| Vec3::new(rng.next_1d(), rng.next_1d(), rng.next_1d()) * 2.0 * s - s;
        let (mut rect_hits, mut disk_hits) = (0, 0);
        for n in 1..=7usize {
            for with_disk in [false, true] {
                let rects: Vec<Rect> = (0..n)
                    .map(|_| {
                        let e1 = u3(1.0);
                        let e2 = e1.cross(u3(1.0)).normalize() * (0.3 + e1.length());
                        Rect::new(u3(0.5), e1, e2)
                    })
                    .collect();
                let disk = MirrorDisk {
                    center: u3(0.5),
                    normal: u3(1.0).normalize(),
                    radius: 0.6,
                    outer_radius: 0.75,
                };
                let packs = PlanePacks::new(&rects, with_disk.then_some(&disk));
                for k in 0..3000 {
                    let o = u3(2.0);
                    let target = if with_disk && k % 2 == 0 {
                        disk.center + u3(0.8)
                    } else {
                        rects[k % n].center() + u3(0.6)
                    };
                    let d = (target - o).normalize();
                    let tmax = if k % 3 == 0 { 1.5 } else { f32::INFINITY };
                    let mut rect = None;
                    let mut best = tmax;
                    for (i, r) in rects.iter().enumerate() {
                        if let Some(t) = r.intersect(o, d, 0.0, best) {
                            best = t;
                            rect = Some((i, t.to_bits()));
                        }
                    }
                    let scalar_disk = if with_disk {
                        disk.intersect(o, d, 0.0, tmax)
                    } else {
                        None
                    };
                    let got = packs.closest(o, d, 0.0, tmax);
                    assert_eq!(got.rect.map(|(i, t)| (i, t.to_bits())), rect);
                    assert_eq!(
                        got.disk.map(|c| (c.t.to_bits(), disk.part(c.r2, c.denom))),
                        scalar_disk.map(|(t, part)| (t.to_bits(), part))
                    );
                    assert_eq!(
                        packs.any_hit(o, d, 0.0, tmax),
                        rect.is_some() || scalar_disk.is_some()
                    );
                    rect_hits += rect.is_some() as usize;
                    disk_hits += scalar_disk.is_some() as usize;
                }
            }
        }
        assert!(
            rect_hits > 5000 && disk_hits > 3000,
            "too few hits to test anything: {rect_hits} rectangle, {disk_hits} disk"
        );
    }
}
