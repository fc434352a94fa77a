//! The object mesh in an obvhs compressed wide BVH (CWBVH, Ylitie et al. 2017), traversed
//! eight children at a time, with the watertight triangle test at the leaves.
//!
//! obvhs builds the tree; for traversal its nodes are re-laid out once into [`WideNode`]s that
//! hold the eight child boxes decoded to f32 (structure of arrays) next to the node's links.
//! Decoding the 8-bit quantised planes on every visit was the single largest cost of a ray
//! (profiled with callgrind: a third fewer instructions per ray); the decoded node costs 224
//! instead of 80 bytes, a few MB for a mesh of 200k triangles. The traversal order
//! (octant-sorted child slots, stack of node groups) is obvhs's `traverse!` macro, unchanged.
//! Where the CPU has AVX the eight child boxes are tested in one 8-lane pass, else in two
//! 4-lane ones; both give the same hit masks (tested).

use crate::huge::HugeSlice;
use crate::shape::{TriangleHit, WatertightRay};
use glam::{Vec3A, Vec4};
use obvhs::cwbvh::builder::build_cwbvh_from_tris;
use obvhs::cwbvh::node::CwBvhNode;
use obvhs::ray::safe_inverse;
use obvhs::triangle::Triangle;
use obvhs::BvhBuildParams;
use scenes::TriangleMesh;
use std::time::Duration;

/// A closest hit on the mesh.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MeshHit {
    pub t: f32,
    /// Index of the triangle in the BVH's leaf order ([`MeshAccel::leaf_order`] maps it to
    /// the input mesh's index).
    pub triangle: u32,
    /// Barycentric weights of the triangle's three corners.
    pub b: [f32; 3],
    /// The hit point interpolated from the corners by `b` (so it lies on the triangle to
    /// within the corners' rounding, whatever the distance travelled). Computed here, from
    /// the corners the triangle test has just loaded, instead of from the mesh's vertex
    /// arrays: those reads were random-access cache misses on every hit.
    pub p: Vec3A,
}

/// Depth of the traversal stack of node groups; obvhs validates its trees to stay below it
/// and, like obvhs, a deeper tree overwrites the top entry instead of overflowing.
const STACK_SIZE: usize = 32;

/// Child boxes are entered no closer than this along the ray, as obvhs's own node test does
/// (its `EPSILON`): it keeps the result identical to the quantised traversal.
const BOX_TMIN: f32 = 1e-4;

/// One CWBVH node with decoded child boxes.
#[derive(Debug, Clone, Copy)]
#[repr(C, align(16))]
struct WideNode {
    /// Child box planes `[min x, max x, min y, max y, min z, max z][child slot]`, rounded
    /// outwards from the quantised boxes so they contain them; empty slots are inverted
    /// (+∞ … −∞) and never hit.
    planes: [[f32; 8]; 6],
    /// Meta byte of each child slot (obvhs `child_meta`).
    meta: u64,
    child_base: u32,
    primitive_base: u32,
    imask: u32,
    /// Bit `c` set where slot `c` holds an internal child (obvhs: meta bits 3 and 4 set).
    inner_slots: u32,
}

impl WideNode {
    fn decode(n: &CwBvhNode) -> Self {
        let mut planes = [[0.0f32; 8]; 6];
        for axis in 0..3 {
            let scale = f32::from_bits((n.e[axis] as u32) << 23) as f64;
            let p = n.p[axis] as f64;
            let (lo, hi) = match axis {
                0 => (&n.child_min_x, &n.child_max_x),
                1 => (&n.child_min_y, &n.child_max_y),
                _ => (&n.child_min_z, &n.child_max_z),
            };
            for c in 0..8 {
                if n.child_meta[c] == 0 {
                    planes[2 * axis][c] = f32::INFINITY;
                    planes[2 * axis + 1][c] = f32::NEG_INFINITY;
                    continue;
                }
                let (a, b) = (p + scale * lo[c] as f64, p + scale * hi[c] as f64);
                let (fa, fb) = (a as f32, b as f32);
                planes[2 * axis][c] = if fa as f64 > a { fa.next_down() } else { fa };
                planes[2 * axis + 1][c] = if (fb as f64) < b { fb.next_up() } else { fb };
            }
        }
        let mut inner_slots = 0u32;
        for (c, &m) in n.child_meta.iter().enumerate() {
            if m & (m << 1) & 0x10 != 0 {
                // CWBVH's internal-child meta, which `hit_mask` relies on.
                assert_eq!(m, 0b0010_0000 | (24 + c as u8), "CWBVH meta of slot {c}");
                inner_slots |= 1 << c;
            }
        }
        WideNode {
            planes,
            meta: u64::from_le_bytes(n.child_meta),
            inner_slots,
            child_base: n.child_base_idx,
            primitive_base: n.primitive_base_idx,
            imask: n.imask as u32,
        }
    }

    /// The obvhs hit mask of the children whose boxes the ray enters within
    /// (BOX_TMIN, tmax): child-group bits in the top byte, leaf triangle bits below.
    #[inline(always)]
    fn intersect(&self, r: &BoxRay, tmax: f32, avx: bool) -> u32 {
        #[cfg(target_arch = "x86_64")]
        let slots = if avx {
            // SAFETY: `avx` is set only where the CPU has AVX (`MeshAccel::new`).
            unsafe { self.slots_avx(r, tmax) }
        } else {
            self.slots_sse(r, tmax)
        };
        #[cfg(not(target_arch = "x86_64"))]
        let slots = {
            let _ = avx;
            self.slots_sse(r, tmax)
        };
        if slots == 0 {
            return 0;
        }
        self.hit_mask(r, slots)
    }

    /// Bit `c` set where the ray enters child slot `c`'s box within (BOX_TMIN, tmax): the
    /// eight slab tests in two 4-lane passes.
    #[inline(always)]
    fn slots_sse(&self, r: &BoxRay, tmax: f32) -> u32 {
        let tmin4 = Vec4::splat(BOX_TMIN);
        let tmax4 = Vec4::splat(tmax);
        let mut slots = 0u32;
        for half in 0..2 {
            let k = 4 * half;
            let plane = |i: usize| Vec4::from_slice(&self.planes[i][k..k + 4]);
            let tx0 = (plane(r.near[0]) - r.origin[0]) * r.inv[0];
            let tx1 = (plane(r.near[0] ^ 1) - r.origin[0]) * r.inv[0];
            let ty0 = (plane(r.near[1]) - r.origin[1]) * r.inv[1];
            let ty1 = (plane(r.near[1] ^ 1) - r.origin[1]) * r.inv[1];
            let tz0 = (plane(r.near[2]) - r.origin[2]) * r.inv[2];
            let tz1 = (plane(r.near[2] ^ 1) - r.origin[2]) * r.inv[2];
            let t0 = tx0.max(ty0).max(tz0.max(tmin4));
            let t1 = tx1.min(ty1).min(tz1.min(tmax4));
            slots |= t0.cmple(t1).bitmask() << k;
        }
        slots
    }

    /// [`WideNode::slots_sse`] in one 8-lane AVX pass: the same operations in the same order
    /// (`vmaxps`/`vminps`/`vcmpleps` are the 8-lane `maxps`/`minps`/`cmpleps`), so the same
    /// mask. glam has no 8-lane vectors, and LLVM's SLP vectoriser made a poor job of the
    /// plain-loop version (partial 2- and 4-lane pieces, profiled), hence the intrinsics.
    /// Inlined into the x86-64-v3 tile functions, which have AVX.
    ///
    /// # Safety
    /// The CPU must support AVX.
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx")]
    #[inline]
    unsafe fn slots_avx(&self, r: &BoxRay, tmax: f32) -> u32 {
        use std::arch::x86_64::*;
        let p = &self.planes;
        let [nx, ny, nz] = r.near;
        let (ox, oy, oz) = (
            _mm256_set1_ps(r.origin[0].x),
            _mm256_set1_ps(r.origin[1].x),
            _mm256_set1_ps(r.origin[2].x),
        );
        let (ix, iy, iz) = (
            _mm256_set1_ps(r.inv[0].x),
            _mm256_set1_ps(r.inv[1].x),
            _mm256_set1_ps(r.inv[2].x),
        );
        // SAFETY (loads): each plane row is 8 contiguous f32.
        let tx0 = _mm256_mul_ps(_mm256_sub_ps(_mm256_loadu_ps(p[nx].as_ptr()), ox), ix);
        let tx1 = _mm256_mul_ps(_mm256_sub_ps(_mm256_loadu_ps(p[nx ^ 1].as_ptr()), ox), ix);
        let ty0 = _mm256_mul_ps(_mm256_sub_ps(_mm256_loadu_ps(p[ny].as_ptr()), oy), iy);
        let ty1 = _mm256_mul_ps(_mm256_sub_ps(_mm256_loadu_ps(p[ny ^ 1].as_ptr()), oy), iy);
        let tz0 = _mm256_mul_ps(_mm256_sub_ps(_mm256_loadu_ps(p[nz].as_ptr()), oz), iz);
        let tz1 = _mm256_mul_ps(_mm256_sub_ps(_mm256_loadu_ps(p[nz ^ 1].as_ptr()), oz), iz);
        let t0 = _mm256_max_ps(
            _mm256_max_ps(tx0, ty0),
            _mm256_max_ps(tz0, _mm256_set1_ps(BOX_TMIN)),
        );
        let t1 = _mm256_min_ps(
            _mm256_min_ps(tx1, ty1),
            _mm256_min_ps(tz1, _mm256_set1_ps(tmax)),
        );
        _mm256_movemask_ps(_mm256_cmp_ps::<_CMP_LE_OS>(t0, t1)) as u32
    }

    /// The obvhs hit mask from the slots the ray enters: the same bits as obvhs's
    /// `get_child_and_index_bits` ([`WideNode::hit_mask_obvhs`], tested), computed for the
    /// internal children all at once. An internal child in slot `c` has meta `0b001` and
    /// `24 + c` (checked in [`WideNode::decode`]), so obvhs sets bit `24 + (c ^ oct)` for it:
    /// the slot mask with its bits permuted by the XOR, three conditional swaps. Only the leaf
    /// slots (triangle bits `child_bits << index` from their meta byte) take a loop.
    #[inline(always)]
    fn hit_mask(&self, r: &BoxRay, slots: u32) -> u32 {
        let inner = slots & self.inner_slots;
        let oct = r.oct_inv4 & 7;
        let mut m = inner;
        if oct & 1 != 0 {
            m = ((m & 0x55) << 1) | ((m >> 1) & 0x55);
        }
        if oct & 2 != 0 {
            m = ((m & 0x33) << 2) | ((m >> 2) & 0x33);
        }
        if oct & 4 != 0 {
            m = ((m & 0x0f) << 4) | ((m >> 4) & 0x0f);
        }
        let mut hit_mask = m << 24;
        let mut leaves = slots & !self.inner_slots;
        while leaves != 0 {
            let shift = 8 * leaves.trailing_zeros();
            leaves &= leaves - 1;
            let meta = (self.meta >> shift) as u32;
            hit_mask |= ((meta >> 5) & 7) << (meta & 0x1f);
        }
        hit_mask
    }

    /// obvhs's `get_child_and_index_bits` as it is, the reference [`WideNode::hit_mask`] is
    /// tested against.
    #[cfg(test)]
    fn hit_mask_obvhs(&self, r: &BoxRay, mut slots: u32) -> u32 {
        let mut oct8 = r.oct_inv4 as u64;
        oct8 |= oct8 << 32;
        let meta8 = self.meta;
        let is_inner8 = (meta8 & (meta8 << 1)) & 0x1010_1010_1010_1010;
        let inner_mask8 = (is_inner8 >> 4) * 0xff;
        let bit_index8 = (meta8 ^ (oct8 & inner_mask8)) & 0x1f1f_1f1f_1f1f_1f1f;
        let child_bits8 = (meta8 >> 5) & 0x0707_0707_0707_0707;
        let mut hit_mask = 0u32;
        while slots != 0 {
            let shift = 8 * slots.trailing_zeros();
            slots &= slots - 1;
            let bits = ((child_bits8 >> shift) & 0xff) as u32;
            let index = ((bit_index8 >> shift) & 0xff) as u32;
            hit_mask |= bits << index;
        }
        hit_mask
    }
}

/// The per-ray constants of the box test.
struct BoxRay {
    origin: [Vec4; 3],
    inv: [Vec4; 3],
    /// Index in `WideNode::planes` of the near plane per axis (`^ 1` gives the far one).
    near: [usize; 3],
    /// obvhs's octant code, which orders the children front to back.
    oct_inv4: u32,
}

impl BoxRay {
    /// `inv_dir` is 1/dir; it is reused where obvhs's `safe_inverse` equals it (all but
    /// near-zero components), saving three divisions per ray.
    #[inline(always)]
    fn new(origin: Vec3A, dir: Vec3A, inv_dir: Vec3A) -> Self {
        let safe = |d: f32, inv: f32| {
            if d.abs() <= f32::EPSILON {
                safe_inverse(d)
            } else {
                inv
            }
        };
        let inv = [
            safe(dir.x, inv_dir.x),
            safe(dir.y, inv_dir.y),
            safe(dir.z, inv_dir.z),
        ];
        let oct_inv4 = (if dir.x < 0.0 { 0 } else { 0x0404_0404 })
            | (if dir.y < 0.0 { 0 } else { 0x0202_0202 })
            | (if dir.z < 0.0 { 0 } else { 0x0101_0101 });
        BoxRay {
            origin: [
                Vec4::splat(origin.x),
                Vec4::splat(origin.y),
                Vec4::splat(origin.z),
            ],
            inv: inv.map(Vec4::splat),
            near: [
                (inv[0] < 0.0) as usize,
                2 + (inv[1] < 0.0) as usize,
                4 + (inv[2] < 0.0) as usize,
            ],
            oct_inv4,
        }
    }
}

/// Asks for the cache line of `records[id]` (a hint: nothing when `id` is out of range, and
/// a prefetch never faults).
#[inline(always)]
fn prefetch_record<R>(records: &[R], id: u32) {
    #[cfg(target_arch = "x86_64")]
    if (id as usize) < records.len() {
        // SAFETY: in bounds (checked); `_mm_prefetch` only hints the cache (SSE, baseline
        // x86-64).
        unsafe {
            use std::arch::x86_64::{_mm_prefetch, _MM_HINT_T0};
            _mm_prefetch::<_MM_HINT_T0>(records.as_ptr().add(id as usize) as *const i8);
        }
    }
    #[cfg(not(target_arch = "x86_64"))]
    let _ = (records, id);
}

pub struct MeshAccel {
    /// On huge pages, as the corners ([`crate::huge`]: the traversal's random reads).
    nodes: HugeSlice<WideNode>,
    /// Corners in BVH leaf order, so leaves read contiguous memory.
    corners: HugeSlice<[Vec3A; 3]>,
    /// Input triangle index of each entry of `corners`.
    original: Vec<u32>,
    /// The CPU has AVX: node tests take the 8-lane path ([`WideNode::slots_avx`]).
    avx: bool,
}

impl MeshAccel {
    pub fn new(mesh: &TriangleMesh) -> Self {
        let tris: Vec<Triangle> = (0..mesh.triangle_count())
            .map(|i| {
                let [a, b, c] = mesh.triangle(i);
                Triangle {
                    v0: a.into(),
                    v1: b.into(),
                    v2: c.into(),
                }
            })
            .collect();
        let bvh = build_cwbvh_from_tris(
            &tris,
            BvhBuildParams::slow_build(),
            &mut Duration::default(),
        );
        let nodes: Vec<WideNode> = bvh.nodes.iter().map(WideNode::decode).collect();
        let original = bvh.primitive_indices.clone();
        let corners: Vec<[Vec3A; 3]> = original
            .iter()
            .map(|&i| {
                let t = &tris[i as usize];
                [t.v0, t.v1, t.v2]
            })
            .collect();
        #[cfg(target_arch = "x86_64")]
        let avx = std::arch::is_x86_feature_detected!("avx");
        #[cfg(not(target_arch = "x86_64"))]
        let avx = false;
        MeshAccel {
            nodes: nodes.into(),
            corners: corners.into(),
            original,
            avx,
        }
    }

    /// The input mesh's index of each triangle in leaf order (what [`MeshHit::triangle`]
    /// indexes).
    pub fn leaf_order(&self) -> &[u32] {
        &self.original
    }

    pub fn is_empty(&self) -> bool {
        self.corners.is_empty() || self.nodes.is_empty()
    }

    /// obvhs's `traverse!` loop over [`WideNode`]s. Triangles are tested in the same order
    /// as obvhs tests them; each accepted hit shrinks `tmax`, and with `ANY_HIT` the first
    /// one ends the traversal.
    #[inline(always)]
    fn traverse<const ANY_HIT: bool, R>(
        &self,
        records: &[R],
        ray: &WatertightRay,
        tmin: f32,
        mut tmax: f32,
    ) -> Option<(u32, TriangleHit)> {
        let r = BoxRay::new(ray.origin, ray.dir, ray.inv_dir);
        let mut stack = [(0u32, 0u32); STACK_SIZE];
        let mut sp = 0usize;
        let mut current = (0u32, 0x8000_0000u32);
        let mut prims = (0u32, 0u32);
        let mut best = None;
        loop {
            while prims.1 != 0 {
                let local = 31 - prims.1.leading_zeros();
                prims.1 &= !(1u32 << local);
                let id = prims.0 + local;
                let [a, b, c] = self.corners[id as usize];
                if let Some(h) = ray.intersect(a, b, c, tmin, tmax, self.avx) {
                    best = Some((id, h));
                    if ANY_HIT {
                        return best;
                    }
                    prefetch_record(records, id);
                    tmax = h.t;
                }
            }
            if current.1 & 0xff00_0000 != 0 {
                let hits = current.1;
                let offset = 31 - hits.leading_zeros();
                current.1 &= !(1u32 << offset);
                if current.1 & 0xff00_0000 != 0 {
                    stack[sp] = current;
                    sp = (sp + 1).min(STACK_SIZE - 1);
                }
                let slot = (offset - 24) ^ (r.oct_inv4 & 0xff);
                // Internal children in the slots below `slot` (the low byte is the imask).
                // `count_ones` is one `popcnt` in the x86-64-v3 tiles, on the chain from one
                // node's load to the next; a 256-entry table (an L1 load, used before for the
                // baseline tiles, which lack `popcnt`) made the direct view 2% slower there.
                let relative = (hits & !(0xffff_ffffu32 << slot) & 0xff).count_ones();
                let node = &self.nodes[(current.0 + relative) as usize];
                let hit_mask = node.intersect(&r, tmax, self.avx);
                current = (node.child_base, (hit_mask & 0xff00_0000) | node.imask);
                prims = (node.primitive_base, hit_mask & 0x00ff_ffff);
            } else {
                current = (0, 0);
            }
            if prims.1 == 0 && current.1 & 0xff00_0000 == 0 {
                if sp == 0 {
                    break;
                }
                sp -= 1;
                current = stack[sp];
            }
        }
        best
    }

    /// The closest hit with t in (tmin, tmax).
    #[cfg(test)]
    pub fn intersect(&self, ray: &WatertightRay, tmin: f32, tmax: f32) -> Option<MeshHit> {
        self.intersect_prefetching::<u8>(ray, tmin, tmax, &[])
    }

    /// The closest hit with t in (tmin, tmax). `records` is the caller's per-triangle data
    /// in leaf order (indexed by [`MeshHit::triangle`]): the record of each triangle the
    /// traversal accepts is prefetched then, so that its cache miss overlaps the rest of the
    /// traversal instead of following it (+2% on a 128³ design's direct view, measured
    /// in-process; the caller reads the hit's record next).
    #[inline(always)]
    pub fn intersect_prefetching<R>(
        &self,
        ray: &WatertightRay,
        tmin: f32,
        tmax: f32,
        records: &[R],
    ) -> Option<MeshHit> {
        if self.is_empty() {
            return None;
        }
        // The last accepted candidate is the closest: every accepted hit lies before the
        // ray's shrinking tmax.
        self.traverse::<false, R>(records, ray, tmin, tmax)
            .map(|(id, h)| {
                let [a, b, c] = self.corners[id as usize];
                MeshHit {
                    t: h.t,
                    triangle: id,
                    b: h.b,
                    p: h.b[0] * a + h.b[1] * b + h.b[2] * c,
                }
            })
    }

    /// Whether anything lies on the ray within (tmin, tmax) (shadow rays): stops at the first
    /// triangle hit.
    #[inline(always)]
    pub fn occluded(&self, ray: &WatertightRay, tmin: f32, tmax: f32) -> bool {
        !self.is_empty() && self.traverse::<true, u8>(&[], ray, tmin, tmax).is_some()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sampler::PixelSampler;
    use glam::Vec3;

    fn random_mesh(rng: &mut PixelSampler, n: usize) -> TriangleMesh {
        let mut positions = Vec::new();
        let mut triangles = Vec::new();
        for i in 0..n {
            let c = Vec3::new(rng.next_1d(), rng.next_1d(), rng.next_1d()) * 2.0 - 1.0;
            let size = 0.02 + 0.3 * rng.next_1d();
            for _ in 0..3 {
                let d = Vec3::new(rng.next_1d(), rng.next_1d(), rng.next_1d()) - 0.5;
                positions.push(c + size * d);
            }
            triangles.push([3 * i as u32, 3 * i as u32 + 1, 3 * i as u32 + 2]);
        }
        TriangleMesh {
            positions,
            colours: None,
            triangles,
        }
    }

    /// The 8-lane AVX node test gives the 4-lane one's slot masks on every node, for rays
    /// from everywhere (and short `tmax`), so the traversal does not depend on the CPU.
    #[cfg(target_arch = "x86_64")]
    #[test]
    fn avx_and_sse_node_tests_agree() {
        if !std::arch::is_x86_feature_detected!("avx") {
            eprintln!("skipped: this CPU has no AVX");
            return;
        }
        let mut rng = PixelSampler::new(3, 0, 0);
        let accel = MeshAccel::new(&random_mesh(&mut rng, 2000));
        let (mut checked, mut hits) = (0usize, 0usize);
        for _ in 0..300 {
            let o = Vec3::new(rng.next_1d(), rng.next_1d(), rng.next_1d()) * 4.0 - 2.0;
            let target = Vec3::new(rng.next_1d(), rng.next_1d(), rng.next_1d()) * 1.6 - 0.8;
            let d = (target - o).normalize();
            let r = BoxRay::new(o.into(), d.into(), Vec3A::ONE / Vec3A::from(d));
            let tmax = if rng.next_1d() < 0.3 {
                0.5
            } else {
                f32::INFINITY
            };
            for node in &accel.nodes {
                let sse = node.slots_sse(&r, tmax);
                // SAFETY: AVX was detected above.
                let avx = unsafe { node.slots_avx(&r, tmax) };
                assert_eq!(sse, avx);
                checked += 1;
                hits += (sse != 0) as usize;
            }
        }
        assert!(
            hits > 1000 && hits < checked,
            "{hits} of {checked} nodes hit"
        );
    }

    /// The hit mask with the internal children permuted at once equals obvhs's per-slot
    /// one on every node, for rays of all eight octants and every subset of hit slots.
    #[test]
    fn hit_mask_matches_obvhs() {
        let mut rng = PixelSampler::new(5, 0, 0);
        let accel = MeshAccel::new(&random_mesh(&mut rng, 3000));
        let (mut inner, mut leaves) = (0usize, 0usize);
        for octant in 0..8u32 {
            let s = |bit: u32| if octant & bit != 0 { -1.0 } else { 1.0 };
            let d = Vec3::new(s(1) * 0.3, s(2) * 0.5, s(4) * 0.8).normalize();
            let r = BoxRay::new(Vec3A::ZERO, d.into(), Vec3A::ONE / Vec3A::from(d));
            for node in &accel.nodes {
                inner += node.inner_slots.count_ones() as usize;
                leaves += (node.meta.to_le_bytes().iter().filter(|&&m| m != 0).count())
                    - node.inner_slots.count_ones() as usize;
                for slots in 0..256u32 {
                    assert_eq!(node.hit_mask(&r, slots), node.hit_mask_obvhs(&r, slots));
                }
            }
        }
        assert!(
            inner > 100 && leaves > 100,
            "{inner} internal, {leaves} leaf slots"
        );
    }

    #[test]
    fn bvh_matches_brute_force_on_random_rays() {
        let mut rng = PixelSampler::new(11, 0, 0);
        for &n in &[1usize, 7, 300, 3000] {
            let mesh = random_mesh(&mut rng, n);
            let accel = MeshAccel::new(&mesh);
            let corners: Vec<[Vec3A; 3]> =
                (0..n).map(|i| mesh.triangle(i).map(Vec3A::from)).collect();
            let mut hits = 0;
            for _ in 0..2000 {
                let o = Vec3::new(rng.next_1d(), rng.next_1d(), rng.next_1d()) * 4.0 - 2.0;
                let target = Vec3::new(rng.next_1d(), rng.next_1d(), rng.next_1d()) * 1.6 - 0.8;
                let dir = (target - o).normalize();
                let ray = WatertightRay::new(o, dir);
                let tmax = if rng.next_1d() < 0.2 {
                    1.0
                } else {
                    f32::INFINITY
                };
                let mut brute: Option<(f32, u32)> = None;
                for (i, c) in corners.iter().enumerate() {
                    if let Some(h) = ray.intersect(c[0], c[1], c[2], 0.0, tmax, false) {
                        if brute.is_none_or(|(t, _)| h.t < t) {
                            brute = Some((h.t, i as u32));
                        }
                    }
                }
                let got = accel.intersect(&ray, 0.0, tmax);
                assert_eq!(got.is_some(), brute.is_some(), "n = {n}");
                assert_eq!(accel.occluded(&ray, 0.0, tmax), brute.is_some());
                if let (Some(g), Some((t, i))) = (got, brute) {
                    hits += 1;
                    assert_eq!(g.t, t);
                    // Equal t on two triangles is possible only for coincident hits.
                    let on_ray = o + g.t * dir;
                    assert!(
                        (Vec3::from(g.p) - on_ray).length() < 1e-4,
                        "hit point off the ray"
                    );
                    if accel.leaf_order()[g.triangle as usize] != i {
                        assert_eq!(g.t, t);
                    }
                }
            }
            if n >= 300 {
                assert!(hits > 200, "too few hits to test anything: {hits}");
            }
        }
    }
}
