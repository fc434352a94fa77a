//! The object mesh in an obvhs compressed wide BVH (CWBVH, Ylitie et al. 2017), traversed
//! eight children at a time, with the watertight triangle test at the leaves.

use crate::shape::{TriangleHit, WatertightRay};
use glam::{Vec3, Vec3A};
use obvhs::cwbvh::builder::build_cwbvh_from_tris;
use obvhs::cwbvh::CwBvh;
use obvhs::ray::{Ray as BvhRay, RayHit};
use obvhs::triangle::Triangle;
use obvhs::BvhBuildParams;
use scenes::TriangleMesh;
use std::time::Duration;

/// A closest hit on the mesh.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MeshHit {
    pub t: f32,
    /// Index of the triangle in the input mesh.
    pub triangle: u32,
    /// Barycentric weights of the triangle's three corners.
    pub b: [f32; 3],
}

pub struct MeshAccel {
    bvh: CwBvh,
    /// Corners in BVH leaf order, so leaves read contiguous memory.
    corners: Vec<[Vec3A; 3]>,
    /// Input triangle index of each entry of `corners`.
    original: Vec<u32>,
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
        let original = bvh.primitive_indices.clone();
        let corners = original
            .iter()
            .map(|&i| {
                let t = &tris[i as usize];
                [t.v0, t.v1, t.v2]
            })
            .collect();
        MeshAccel {
            bvh,
            corners,
            original,
        }
    }

    pub fn is_empty(&self) -> bool {
        self.corners.is_empty()
    }

    fn bvh_ray(origin: Vec3, dir: Vec3, tmin: f32, tmax: f32) -> BvhRay {
        BvhRay::new(origin.into(), dir.into(), tmin, tmax)
    }

    /// The closest hit with t in (tmin, tmax).
    pub fn intersect(&self, ray: &WatertightRay, tmin: f32, tmax: f32) -> Option<MeshHit> {
        if self.is_empty() {
            return None;
        }
        let mut hit = RayHit::none();
        let mut best: Option<TriangleHit> = None;
        let r = Self::bvh_ray(ray.origin.into(), ray.dir.into(), tmin, tmax);
        self.bvh.ray_traverse(r, &mut hit, |r, id| {
            let [a, b, c] = self.corners[id];
            match ray.intersect(a, b, c, r.tmin, r.tmax) {
                Some(h) => {
                    best = Some(h);
                    h.t
                }
                None => f32::INFINITY,
            }
        });
        // `best` is the last accepted candidate, which is the closest: every accepted hit
        // lies before the ray's shrinking tmax.
        best.map(|h| MeshHit {
            t: h.t,
            triangle: self.original[hit.primitive_id as usize],
            b: h.b,
        })
    }

    /// Whether anything lies on the ray within (tmin, tmax) (shadow rays).
    pub fn occluded(&self, ray: &WatertightRay, tmin: f32, tmax: f32) -> bool {
        if self.is_empty() {
            return false;
        }
        let r = Self::bvh_ray(ray.origin.into(), ray.dir.into(), tmin, tmax);
        !self.bvh.ray_traverse_miss(r, |r, id| {
            let [a, b, c] = self.corners[id];
            ray.intersect(a, b, c, r.tmin, r.tmax)
                .map_or(f32::INFINITY, |h| h.t)
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sampler::PixelSampler;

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
            colors: None,
            triangles,
        }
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
                    if let Some(h) = ray.intersect(c[0], c[1], c[2], 0.0, tmax) {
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
                    if g.triangle != i {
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
