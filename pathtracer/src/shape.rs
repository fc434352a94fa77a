//! Shapes (pbrt-v4 `Shape`): the watertight ray–triangle test used for meshes, rectangles for
//! the room, table and lights, and the mirror as an analytic disk with a frame ring.

use glam::{Vec3, Vec3A};

/// A ray prepared for the watertight triangle test of Woop, Benthin and Wald (JCGT 2013):
/// the axis permutation and shear that map the ray to +z, computed once per ray.
#[derive(Debug, Clone, Copy)]
pub struct WatertightRay {
    pub origin: Vec3A,
    pub dir: Vec3A,
    /// `1 / dir` per component, shared with the box tests.
    pub inv_dir: Vec3A,
    kx: usize,
    ky: usize,
    kz: usize,
    sx: f32,
    sy: f32,
    sz: f32,
    /// `[kx, ky, kz, 3]`: the lane order of the permuted vertex (`permute_avx`).
    #[cfg(target_arch = "x86_64")]
    perm: std::arch::x86_64::__m128i,
}

/// `[v[kx], v[ky], v[kz], _]` by indexing a plain array.
#[inline(always)]
fn permute_plain(v: Vec3A, kx: usize, ky: usize, kz: usize) -> [f32; 4] {
    let p = v.to_array();
    [p[kx], p[ky], p[kz], 0.0]
}

/// `[v[kx], v[ky], v[kz], v.w]` in one `vpermilps`: the same values as [`permute_plain`].
///
/// # Safety
/// The CPU must support AVX.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx")]
#[inline]
unsafe fn permute_avx(v: Vec3A, perm: std::arch::x86_64::__m128i) -> [f32; 4] {
    use std::arch::x86_64::*;
    let m: __m128 = v.into();
    let r = _mm_permutevar_ps(m, perm);
    std::mem::transmute::<__m128, [f32; 4]>(r)
}

/// `1 / v` per component in one packed division (the same IEEE results as three scalar ones).
#[inline(always)]
pub fn recip(v: Vec3) -> Vec3 {
    Vec3::from(Vec3A::ONE / Vec3A::from(v))
}

/// A triangle hit: distance and barycentric weights of the three corners.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TriangleHit {
    pub t: f32,
    pub b: [f32; 3],
}

impl WatertightRay {
    /// Used by the tests; the BVH passes its precomputed reciprocal.
    #[cfg(test)]
    pub fn new(origin: Vec3, dir: Vec3) -> Self {
        Self::with_inv_dir(origin, dir, recip(dir))
    }

    /// As [`WatertightRay::new`], with `inv_dir = 1 / dir` already computed by the caller.
    #[inline]
    pub fn with_inv_dir(origin: Vec3, dir: Vec3, inv_dir: Vec3) -> Self {
        let a = dir.abs();
        let kz = if a.x >= a.y && a.x >= a.z {
            0
        } else if a.y >= a.z {
            1
        } else {
            2
        };
        let mut kx = (kz + 1) % 3;
        let mut ky = (kx + 1) % 3;
        // Keep the winding: swapping x and y when the dominant component is negative.
        if dir[kz] < 0.0 {
            std::mem::swap(&mut kx, &mut ky);
        }
        // dir[kx] / dir[kz] and dir[ky] / dir[kz] in one packed division (same IEEE results).
        let shear = Vec3A::new(dir[kx], dir[ky], 1.0) / dir[kz];
        WatertightRay {
            origin: origin.into(),
            dir: dir.into(),
            inv_dir: inv_dir.into(),
            kx,
            ky,
            kz,
            sx: shear.x,
            sy: shear.y,
            // The same division `1.0 / dir[kz]`, already done.
            sz: inv_dir[kz],
            #[cfg(target_arch = "x86_64")]
            // SAFETY: SSE2 is baseline on x86-64.
            perm: unsafe { std::arch::x86_64::_mm_setr_epi32(kx as i32, ky as i32, kz as i32, 3) },
        }
    }

    /// The corners relative to the origin, permuted to `[kx, ky, kz, _]`.
    #[inline(always)]
    fn permuted(&self, a: Vec3A, b: Vec3A, c: Vec3A, avx: bool) -> ([f32; 4], [f32; 4], [f32; 4]) {
        let o = self.origin;
        #[cfg(target_arch = "x86_64")]
        if avx {
            // SAFETY: callers set `avx` only where the CPU has AVX.
            return unsafe {
                (
                    permute_avx(a - o, self.perm),
                    permute_avx(b - o, self.perm),
                    permute_avx(c - o, self.perm),
                )
            };
        }
        #[cfg(not(target_arch = "x86_64"))]
        let _ = avx;
        let (kx, ky, kz) = (self.kx, self.ky, self.kz);
        (
            permute_plain(a - o, kx, ky, kz),
            permute_plain(b - o, kx, ky, kz),
            permute_plain(c - o, kx, ky, kz),
        )
    }

    /// Intersects the triangle (a, b, c) in (tmin, tmax). Both sides are hit. Edges and
    /// vertices shared by two triangles are hit by exactly one or both of them, never by
    /// neither (the edge functions are exact in sign, with a double-precision fallback).
    /// Always inlined, so that it is compiled with the x86-64-v3 tile functions' features.
    /// `avx`: the CPU has AVX (the corners are permuted in one instruction each).
    #[inline(always)]
    pub fn intersect(
        &self,
        a: Vec3A,
        b: Vec3A,
        c: Vec3A,
        tmin: f32,
        tmax: f32,
        avx: bool,
    ) -> Option<TriangleHit> {
        // Each corner relative to the origin with its components in the ray's axis order
        // `[kx, ky, kz]`: one lane permute each with AVX, else plain-array indexing (the
        // AVX path was 1–3% faster on a whole direct view, measured in-process).
        let (pa, pb, pc) = self.permuted(a, b, c, avx);
        let ax = pa[0] - self.sx * pa[2];
        let ay = pa[1] - self.sy * pa[2];
        let bx = pb[0] - self.sx * pb[2];
        let by = pb[1] - self.sy * pb[2];
        let cx = pc[0] - self.sx * pc[2];
        let cy = pc[1] - self.sy * pc[2];
        let mut u = cx * by - cy * bx;
        let mut v = ax * cy - ay * cx;
        let mut w = bx * ay - by * ax;
        if u == 0.0 || v == 0.0 || w == 0.0 {
            // Exactly on an edge in single precision: decide the sign in double precision.
            let (ax, ay, bx, by, cx, cy) = (
                ax as f64, ay as f64, bx as f64, by as f64, cx as f64, cy as f64,
            );
            u = (cx * by - cy * bx) as f32;
            v = (ax * cy - ay * cx) as f32;
            w = (bx * ay - by * ax) as f32;
        }
        if (u < 0.0 || v < 0.0 || w < 0.0) && (u > 0.0 || v > 0.0 || w > 0.0) {
            return None;
        }
        let det = u + v + w;
        if det == 0.0 {
            return None;
        }
        let az = self.sz * pa[2];
        let bz = self.sz * pb[2];
        let cz = self.sz * pc[2];
        let t_scaled = u * az + v * bz + w * cz;
        let inv = 1.0 / det;
        let t = t_scaled * inv;
        if !(t > tmin && t < tmax) {
            return None;
        }
        Some(TriangleHit {
            t,
            b: [u * inv, v * inv, w * inv],
        })
    }
}

/// Reference intersection in double precision (Möller–Trumbore), for tests only.
#[cfg(test)]
pub fn intersect_triangle_f64(origin: Vec3, dir: Vec3, tri: [Vec3; 3]) -> Option<f64> {
    let (o, d) = (origin.as_dvec3(), dir.as_dvec3());
    let [a, b, c]: [glam::DVec3; 3] = tri.map(|p| p.as_dvec3());
    let e1 = b - a;
    let e2 = c - a;
    let p = d.cross(e2);
    let det = e1.dot(p);
    if det.abs() < 1e-300 {
        return None;
    }
    let s = o - a;
    let u = s.dot(p) / det;
    let q = s.cross(e1);
    let v = d.dot(q) / det;
    if u < 0.0 || v < 0.0 || u + v > 1.0 {
        return None;
    }
    let t = e2.dot(q) / det;
    (t > 0.0).then_some(t)
}

/// A rectangle `corner + a·e1 + b·e2`, a, b ∈ [0, 1], with e1 ⟂ e2.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Rect {
    pub corner: Vec3,
    pub e1: Vec3,
    pub e2: Vec3,
    /// Unit normal `e1 × e2 / |e1 × e2|`.
    pub normal: Vec3,
    e1_scaled: Vec3,
    e2_scaled: Vec3,
}

impl Rect {
    pub fn new(corner: Vec3, e1: Vec3, e2: Vec3) -> Self {
        Rect {
            corner,
            e1,
            e2,
            normal: e1.cross(e2).normalize(),
            e1_scaled: e1 / e1.length_squared(),
            e2_scaled: e2 / e2.length_squared(),
        }
    }

    /// A rectangle from four corners listed counter-clockwise seen from the normal's side.
    pub fn from_corners(c: [Vec3; 4]) -> Self {
        Rect::new(c[0], c[1] - c[0], c[3] - c[0])
    }

    /// `e1 / |e1|²`: a point's coordinate along `e1` is its offset from `corner` dotted with
    /// this.
    pub fn e1_scaled(&self) -> Vec3 {
        self.e1_scaled
    }

    /// `e2 / |e2|²`, as [`Rect::e1_scaled`].
    pub fn e2_scaled(&self) -> Vec3 {
        self.e2_scaled
    }

    pub fn area(&self) -> f32 {
        self.e1.cross(self.e2).length()
    }

    pub fn center(&self) -> Vec3 {
        self.corner + 0.5 * (self.e1 + self.e2)
    }

    #[inline]
    pub fn intersect(&self, origin: Vec3, dir: Vec3, tmin: f32, tmax: f32) -> Option<f32> {
        let denom = dir.dot(self.normal);
        if denom == 0.0 {
            return None;
        }
        let t = (self.corner - origin).dot(self.normal) / denom;
        if !(t > tmin && t < tmax) {
            return None;
        }
        let rel = origin + t * dir - self.corner;
        let a = rel.dot(self.e1_scaled);
        let b = rel.dot(self.e2_scaled);
        ((0.0..=1.0).contains(&a) && (0.0..=1.0).contains(&b)).then_some(t)
    }

    /// The point at rectangle coordinates (a, b) in [0, 1]².
    pub fn point(&self, a: f32, b: f32) -> Vec3 {
        self.corner + a * self.e1 + b * self.e2
    }
}

/// An axis-aligned box (the room from inside, the table from outside), intersected with the
/// slab method: one test instead of six rectangles. Faces are numbered −x, +x, −y, +y, −z, +z.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AaBox {
    pub min: Vec3,
    pub max: Vec3,
}

impl AaBox {
    /// Entry and exit distances of the line `origin + t·dir` (`inv_dir` = 1/dir). In SIMD
    /// lanes (`Vec3A`): the same IEEE operations and min/max rule as the scalar `Vec3` ones,
    /// so the same values, in a third of the instructions.
    #[inline]
    fn slabs(&self, origin: impl Into<Vec3A>, inv_dir: impl Into<Vec3A>) -> (Vec3A, Vec3A) {
        let (o, inv) = (origin.into(), inv_dir.into());
        let t0 = (Vec3A::from(self.min) - o) * inv;
        let t1 = (Vec3A::from(self.max) - o) * inv;
        (t0.min(t1), t0.max(t1))
    }

    /// Whether the ray segment (tmin, tmax) touches the box (for culling).
    #[inline]
    pub fn overlaps(
        &self,
        origin: impl Into<Vec3A>,
        inv_dir: impl Into<Vec3A>,
        tmin: f32,
        tmax: f32,
    ) -> bool {
        let (near, far) = self.slabs(origin, inv_dir);
        near.max_element().max(tmin) <= far.min_element().min(tmax)
    }

    /// The first surface crossing in (tmin, tmax): entering from outside or leaving from
    /// inside, with the face crossed.
    #[inline]
    pub fn intersect(
        &self,
        origin: impl Into<Vec3A>,
        inv_dir: impl Into<Vec3A>,
        tmin: f32,
        tmax: f32,
    ) -> Option<(f32, u8)> {
        let inv_dir: Vec3A = inv_dir.into();
        let (near, far) = self.slabs(origin, inv_dir);
        let t_near = near.max_element();
        let t_far = far.min_element();
        if t_near > t_far {
            return None;
        }
        if t_near > tmin && t_near < tmax {
            let a = argmax(near);
            // Entering through the min face when moving towards +axis.
            Some((t_near, 2 * a as u8 + (inv_dir[a] < 0.0) as u8))
        } else if t_far > tmin && t_far < tmax {
            let a = argmin(far);
            Some((t_far, 2 * a as u8 + (inv_dir[a] >= 0.0) as u8))
        } else {
            None
        }
    }

    /// Whether `p` lies strictly inside the box.
    #[inline]
    pub fn contains_strictly(&self, p: Vec3A) -> bool {
        (p.cmpgt(Vec3A::from(self.min)) & p.cmplt(Vec3A::from(self.max))).all()
    }

    /// [`AaBox::intersect`] for a ray whose origin lies strictly inside the box
    /// ([`AaBox::contains_strictly`]) and `tmin ≥ 0`: only the exit can lie after the origin,
    /// so only the far plane of each slab is computed. The same distance and face as
    /// `intersect` (the far plane is the one `intersect`'s `max` picks, whatever the signs,
    /// infinite reciprocals included).
    #[inline]
    pub fn exit(&self, origin: Vec3A, inv_dir: Vec3A, tmin: f32, tmax: f32) -> Option<(f32, u8)> {
        let plane = Vec3A::select(
            inv_dir.cmpge(Vec3A::ZERO),
            Vec3A::from(self.max),
            Vec3A::from(self.min),
        );
        let far = (plane - origin) * inv_dir;
        let t_far = far.min_element();
        if t_far > tmin && t_far < tmax {
            let a = argmin(far);
            Some((t_far, 2 * a as u8 + (inv_dir[a] >= 0.0) as u8))
        } else {
            None
        }
    }

    /// Outward unit normal of face `f`.
    pub fn face_normal(f: u8) -> Vec3 {
        let mut n = Vec3::ZERO;
        n[(f / 2) as usize] = if f.is_multiple_of(2) { -1.0 } else { 1.0 };
        n
    }

    /// The coordinate of face `f`'s plane along its axis.
    pub fn face_coordinate(&self, f: u8) -> f32 {
        let a = (f / 2) as usize;
        if f.is_multiple_of(2) {
            self.min[a]
        } else {
            self.max[a]
        }
    }
}

/// The axis of the largest component (the first of equal ones).
#[inline]
fn argmax(v: Vec3A) -> usize {
    if v.x >= v.y && v.x >= v.z {
        0
    } else if v.y >= v.z {
        1
    } else {
        2
    }
}

/// The axis of the smallest component (the first of equal ones).
#[inline]
fn argmin(v: Vec3A) -> usize {
    if v.x <= v.y && v.x <= v.z {
        0
    } else if v.y <= v.z {
        1
    } else {
        2
    }
}

/// Which part of the mirror a ray hit.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum DiskPart {
    /// The reflecting side of the glass.
    Front,
    /// The back of the glass.
    Back,
    /// The frame ring around the glass (either side).
    Frame,
}

/// The mirror: a zero-thickness disk of radius `radius` with a ring out to `outer_radius`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MirrorDisk {
    pub center: Vec3,
    /// Unit normal of the reflecting side.
    pub normal: Vec3,
    pub radius: f32,
    /// `radius` plus the frame width (equal to `radius` without a frame).
    pub outer_radius: f32,
}

impl MirrorDisk {
    /// The scalar disk test, the reference the world's SIMD pass (`crate::rect_pack`) is
    /// tested against.
    #[cfg(test)]
    pub fn intersect(
        &self,
        origin: Vec3,
        dir: Vec3,
        tmin: f32,
        tmax: f32,
    ) -> Option<(f32, DiskPart)> {
        let denom = dir.dot(self.normal);
        if denom == 0.0 {
            return None;
        }
        let t = (self.center - origin).dot(self.normal) / denom;
        if !(t > tmin && t < tmax) {
            return None;
        }
        let r2 = (origin + t * dir - self.center).length_squared();
        if r2 > self.outer_radius * self.outer_radius {
            return None;
        }
        Some((t, self.part(r2, denom)))
    }

    /// The part crossed at squared distance `r2` from the centre (within the outer radius),
    /// by a ray with `dir · normal = denom`.
    #[inline]
    pub fn part(&self, r2: f32, denom: f32) -> DiskPart {
        if r2 > self.radius * self.radius {
            DiskPart::Frame
        } else if denom < 0.0 {
            DiskPart::Front
        } else {
            DiskPart::Back
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn watertight_hits_shared_edges_and_matches_reference() {
        // Two triangles sharing the diagonal of the unit square; rays exactly through the
        // diagonal must hit at least one of them.
        let p = [
            Vec3::new(0.0, 0.0, 0.0),
            Vec3::new(1.0, 0.0, 0.0),
            Vec3::new(1.0, 1.0, 0.0),
            Vec3::new(0.0, 1.0, 0.0),
        ];
        let t1 = [p[0], p[1], p[2]].map(Vec3A::from);
        let t2 = [p[0], p[2], p[3]].map(Vec3A::from);
        for i in 0..=100 {
            let s = i as f32 / 100.0;
            let origin = Vec3::new(s, s, 1.0);
            let ray = WatertightRay::new(origin, Vec3::new(0.0, 0.0, -1.0));
            let h1 = ray.intersect(t1[0], t1[1], t1[2], 0.0, f32::INFINITY, false);
            let h2 = ray.intersect(t2[0], t2[1], t2[2], 0.0, f32::INFINITY, false);
            assert!(h1.is_some() || h2.is_some(), "gap at s = {s}");
            let h = h1.or(h2).unwrap();
            assert!((h.t - 1.0).abs() < 1e-6);
            assert!((h.b.iter().sum::<f32>() - 1.0).abs() < 1e-5);
        }
        let dir = Vec3::new(0.3, 0.2, -1.0).normalize();
        let ray = WatertightRay::new(Vec3::new(0.1, 0.2, 2.0), dir);
        let h = ray
            .intersect(t1[0], t1[1], t1[2], 0.0, f32::INFINITY, false)
            .unwrap();
        let r = intersect_triangle_f64(Vec3::new(0.1, 0.2, 2.0), dir, [p[0], p[1], p[2]]).unwrap();
        assert!((h.t as f64 - r).abs() < 1e-5);
        let hit = Vec3::new(0.1, 0.2, 2.0) + h.t * dir;
        let interp = h.b[0] * p[0] + h.b[1] * p[1] + h.b[2] * p[2];
        assert!((hit - interp).length() < 1e-5);
    }

    /// The AVX lane permute gives the same hits, bit for bit, as plain-array indexing, for
    /// rays along every dominant axis and sign (where the CPU has AVX).
    #[test]
    fn avx_and_plain_triangle_tests_agree() {
        #[cfg(target_arch = "x86_64")]
        if std::arch::is_x86_feature_detected!("avx") {
            let mut rng = crate::sampler::PixelSampler::new(3, 0, 0);
            let mut u3 = || Vec3::new(rng.next_1d(), rng.next_1d(), rng.next_1d()) - 0.5;
            let mut hits = 0;
            for _ in 0..20_000 {
                let tri = [u3(), u3(), u3()].map(Vec3A::from);
                let o = 3.0 * u3();
                let target = Vec3::from((tri[0] + tri[1] + tri[2]) / 3.0) + 0.3 * u3();
                let ray = WatertightRay::new(o, (target - o).normalize());
                let plain = ray.intersect(tri[0], tri[1], tri[2], 0.0, f32::INFINITY, false);
                let avx = ray.intersect(tri[0], tri[1], tri[2], 0.0, f32::INFINITY, true);
                assert_eq!(
                    plain.map(|h| (h.t.to_bits(), h.b.map(f32::to_bits))),
                    avx.map(|h| (h.t.to_bits(), h.b.map(f32::to_bits)))
                );
                hits += plain.is_some() as usize;
            }
            assert!(hits > 5000, "too few hits to test anything: {hits}");
        }
    }

    #[test]
    fn rect_and_disk() {
        let r = Rect::new(Vec3::ZERO, Vec3::X * 2.0, Vec3::Y);
        assert_eq!(r.normal, Vec3::Z);
        assert!((r.area() - 2.0).abs() < 1e-6);
        assert!(r
            .intersect(Vec3::new(1.9, 0.5, 1.0), -Vec3::Z, 0.0, 10.0)
            .is_some());
        assert!(r
            .intersect(Vec3::new(2.1, 0.5, 1.0), -Vec3::Z, 0.0, 10.0)
            .is_none());
        assert!(r
            .intersect(Vec3::new(1.0, 0.5, 1.0), -Vec3::Z, 0.0, 0.5)
            .is_none());
        let d = MirrorDisk {
            center: Vec3::ZERO,
            normal: Vec3::Z,
            radius: 1.0,
            outer_radius: 1.2,
        };
        let f = |x: f32, z: f32| {
            d.intersect(
                Vec3::new(x, 0.0, z),
                Vec3::new(0.0, 0.0, -z.signum()),
                0.0,
                10.0,
            )
        };
        assert_eq!(f(0.5, 1.0).unwrap().1, DiskPart::Front);
        assert_eq!(f(0.5, -1.0).unwrap().1, DiskPart::Back);
        assert_eq!(f(1.1, 1.0).unwrap().1, DiskPart::Frame);
        assert!(f(1.3, 1.0).is_none());
    }

    #[test]
    fn box_faces_from_inside_and_outside() {
        let b = AaBox {
            min: Vec3::new(-1.0, 0.0, -2.0),
            max: Vec3::new(1.0, 3.0, 2.0),
        };
        let inv = |d: Vec3| Vec3::ONE / d;
        let o = Vec3::new(0.0, 1.0, 0.0);
        for (d, face, t) in [
            (Vec3::X, 1u8, 1.0f32),
            (-Vec3::X, 0, 1.0),
            (-Vec3::Y, 2, 1.0),
            (Vec3::Y, 3, 2.0),
            (Vec3::Z, 5, 2.0),
        ] {
            let (ht, hf) = b.intersect(o, inv(d), 0.0, f32::INFINITY).unwrap();
            assert_eq!(hf, face);
            assert!((ht - t).abs() < 1e-6);
            assert!((AaBox::face_normal(hf) - d).length() < 1e-6);
        }
        // From outside: enters through the +x face.
        let (t, f) = b
            .intersect(Vec3::new(5.0, 1.0, 0.0), inv(-Vec3::X), 0.0, f32::INFINITY)
            .unwrap();
        assert_eq!((t, f), (4.0, 1));
        assert!(b
            .intersect(Vec3::new(5.0, 1.0, 0.0), inv(Vec3::X), 0.0, f32::INFINITY)
            .is_none());
        assert!(b.overlaps(Vec3::new(5.0, 1.0, 0.0), inv(-Vec3::X), 0.0, 4.5));
        assert!(!b.overlaps(Vec3::new(5.0, 1.0, 0.0), inv(-Vec3::X), 0.0, 3.5));
    }
}
