//! Printability of a mesh (DESIGN.md §6), reported beside the four metrics and filled into
//! [`crate::Printability`]:
//!
//! - **components**: connected components of faces joined through shared vertices (after
//!   welding bit-identical positions, [`crate::topology`]). A print should have one.
//! - **watertight**: every edge is used by exactly two faces (no boundary, no non-manifold
//!   edge), so slicers can tell inside from outside.
//! - **volume** (cm³): the signed enclosed volume `Σ a·(b × c)/6` over triangles (divergence
//!   theorem). Positive for an outward-oriented closed mesh; negative means inverted faces.
//! - **area** (cm²), **bounding box** (metres), vertex and triangle counts.
//! - **thinnest wall** (mm): the low percentile of the local wall thickness. The surface is
//!   sampled at `samples` points spread over the triangles in proportion to their area
//!   (systematic sampling of the cumulative area, barycentric positions from the R2
//!   low-discrepancy sequence, so the estimate is deterministic without a seed). From each
//!   point a ray is cast inward along the negative face normal; the distance to the next
//!   surface hit is the wall thickness there. Rays that hit nothing (open or inverted parts)
//!   are dropped. The `percentile`-th percentile (default 5th) of the distances is reported:
//!   the minimum would be dominated by creases where a ray leaves close to a neighbouring
//!   face. 0 when no ray hits (nothing enclosed to measure).

use crate::error::MetricsError;
use crate::results::Printability;
use crate::topology::Topology;
use glam::Vec3A;
use obvhs::cwbvh::builder::build_cwbvh_from_tris;
use obvhs::ray::{Ray, RayHit};
use obvhs::triangle::Triangle;
use obvhs::BvhBuildParams;
use rayon::prelude::*;
use scenes::TriangleMesh;
use serde::{Deserialize, Serialize};
use std::time::Duration;

/// m³ → cm³ and m² → cm², m → mm.
const CM3_PER_M3: f64 = 1e6;
const CM2_PER_M2: f64 = 1e4;
const MM_PER_M: f64 = 1e3;

/// Parameters of the thinnest-wall estimate.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct PrintabilityConfig {
    /// Surface points sampled for the wall thickness (default 4096).
    pub wall_samples: usize,
    /// Reported percentile of the sampled thicknesses, in percent (default 5).
    pub wall_percentile: f64,
    /// Rays start this far along their direction, as a fraction of the bounding-box diagonal,
    /// so that they do not hit the face they leave from (default 1e-6).
    pub ray_offset: f32,
}

impl Default for PrintabilityConfig {
    fn default() -> Self {
        PrintabilityConfig {
            wall_samples: 4096,
            wall_percentile: 5.0,
            ray_offset: 1e-6,
        }
    }
}

/// [`printability_with`] with the default parameters.
pub fn printability(mesh: &TriangleMesh) -> Result<Printability, MetricsError> {
    printability_with(mesh, &PrintabilityConfig::default())
}

pub fn printability_with(
    mesh: &TriangleMesh,
    config: &PrintabilityConfig,
) -> Result<Printability, MetricsError> {
    mesh.validate()
        .map_err(|defect| MetricsError::InvalidMesh(defect.to_string()))?;
    Ok(printability_of(mesh, &Topology::new(mesh), config))
}

/// [`printability_with`] of a mesh already validated (`TriangleMesh::validate`), with its
/// topology already built (SL needs one too: `mia eval` and `mia verify` build it once).
pub fn printability_of(
    mesh: &TriangleMesh,
    topo: &Topology,
    config: &PrintabilityConfig,
) -> Printability {
    let boundary = topo.boundary_edges();
    let non_manifold = topo.non_manifold_edges();
    let (lo, hi) = mesh.bounds().expect("validated mesh has vertices");
    let area: f64 = (0..mesh.triangles.len())
        .map(|i| 0.5 * mesh.face_normal(i).as_dvec3().length())
        .sum();
    Printability {
        components: topo.components(),
        watertight: boundary == 0 && non_manifold == 0,
        non_manifold_edges: non_manifold,
        boundary_edges: boundary,
        volume_cm3: mesh.signed_volume() * CM3_PER_M3,
        area_cm2: area * CM2_PER_M2,
        bbox_min: lo.as_dvec3().to_array(),
        bbox_max: hi.as_dvec3().to_array(),
        thinnest_wall_mm: thinnest_wall_m(mesh, config) * MM_PER_M,
        vertices: mesh.vertex_count(),
        triangles: mesh.triangle_count(),
    }
}

/// The wall-thickness samples (metres) of the method in the module docs, in sample order.
pub fn wall_thickness_samples(mesh: &TriangleMesh, config: &PrintabilityConfig) -> Vec<f32> {
    let tris: Vec<Triangle> = (0..mesh.triangles.len())
        .map(|i| {
            let [a, b, c] = mesh.triangle(i);
            Triangle {
                v0: a.into(),
                v1: b.into(),
                v2: c.into(),
            }
        })
        .collect();
    let mut cumulative = Vec::with_capacity(tris.len());
    let mut total = 0.0f64;
    for i in 0..tris.len() {
        total += 0.5 * mesh.face_normal(i).as_dvec3().length();
        cumulative.push(total);
    }
    if total <= 0.0 || config.wall_samples == 0 {
        return Vec::new();
    }
    // The fastest build: a sample is the nearest hit along its ray, whatever tree found it
    // (the same values from every build: checked bit for bit on a 128³ and a 64³ design),
    // and a better tree would cost more to build than its 4096 rays would save (0.32 →
    // 0.25 s on a 421k-triangle design).
    let bvh = build_cwbvh_from_tris(
        &tris,
        BvhBuildParams::very_fast_build(),
        &mut Duration::default(),
    );
    let diagonal = mesh
        .bounds()
        .map(|(lo, hi)| (hi - lo).length())
        .unwrap_or(0.0);
    let offset = config.ray_offset * diagonal.max(f32::MIN_POSITIVE);
    // R2 sequence constants (Roberts 2018): the plastic number's inverse powers.
    const R2_A1: f64 = 0.754_877_666_246_692_8;
    const R2_A2: f64 = 0.569_840_290_998_053_3;
    let n = config.wall_samples;
    (0..n)
        .into_par_iter()
        .filter_map(|k| {
            // Systematic sampling: the k-th of n evenly spaced positions on the area axis.
            let target = (k as f64 + 0.5) / n as f64 * total;
            let face = cumulative
                .partition_point(|&c| c < target)
                .min(tris.len() - 1);
            let t = &tris[face];
            let normal = t.compute_normal();
            if normal == Vec3A::ZERO {
                return None;
            }
            let (mut u, mut v) = (
                (0.5 + R2_A1 * k as f64).fract() as f32,
                (0.5 + R2_A2 * k as f64).fract() as f32,
            );
            if u + v > 1.0 {
                (u, v) = (1.0 - u, 1.0 - v);
            }
            let p = t.v0 + u * (t.v1 - t.v0) + v * (t.v2 - t.v0);
            // + 0.0 turns −0.0 components into 0.0: the intersector reads a −0.0 barycentric
            // as outside, so axis-aligned rays would miss every face.
            let ray = Ray::new(p, -normal + Vec3A::ZERO, offset, f32::INFINITY);
            let mut hit = RayHit::none();
            let hit_any = bvh.ray_traverse(ray, &mut hit, |ray, id| {
                let prim = bvh.primitive_indices[id] as usize;
                if prim == face {
                    f32::INFINITY
                } else {
                    tris[prim].intersect(ray)
                }
            });
            hit_any.then_some(hit.t)
        })
        .collect()
}

/// The reported thinnest wall, metres (see the module docs).
pub fn thinnest_wall_m(mesh: &TriangleMesh, config: &PrintabilityConfig) -> f64 {
    let mut d = wall_thickness_samples(mesh, config);
    if d.is_empty() {
        return 0.0;
    }
    d.sort_unstable_by(f32::total_cmp);
    let p = config.wall_percentile.clamp(0.0, 100.0) / 100.0;
    // Nearest-rank percentile.
    let rank = ((p * d.len() as f64).ceil() as usize).clamp(1, d.len());
    f64::from(d[rank - 1])
}

#[cfg(test)]
mod tests {
    use super::*;
    use glam::Vec3;

    fn merge(a: &TriangleMesh, b: &TriangleMesh) -> TriangleMesh {
        let mut m = a.clone();
        let base = m.positions.len() as u32;
        m.positions.extend(&b.positions);
        m.triangles
            .extend(b.triangles.iter().map(|t| t.map(|v| v + base)));
        m.colours = None;
        m
    }

    #[test]
    fn cube_of_two_centimetres() {
        let cube = TriangleMesh::cuboid(Vec3::ZERO, Vec3::splat(0.02), None);
        let p = printability(&cube).unwrap();
        assert_eq!(p.components, 1);
        assert!(p.watertight);
        assert_eq!((p.boundary_edges, p.non_manifold_edges), (0, 0));
        assert!((p.volume_cm3 - 8.0).abs() < 1e-4, "{}", p.volume_cm3);
        assert!((p.area_cm2 - 24.0).abs() < 1e-3, "{}", p.area_cm2);
        assert!((p.bbox_max[0] - 0.02).abs() < 1e-7 && p.bbox_min[2] == 0.0);
        assert_eq!((p.vertices, p.triangles), (8, 12));
        // Every inward ray crosses the whole cube.
        assert!(
            (p.thinnest_wall_mm - 20.0).abs() < 1e-3,
            "{}",
            p.thinnest_wall_mm
        );
    }

    #[test]
    fn two_disjoint_cubes_and_a_thin_slab() {
        let a = TriangleMesh::cuboid(Vec3::ZERO, Vec3::splat(0.01), None);
        // A 50 × 50 × 2 mm slab beside it: the thin wall dominates the low percentile.
        let slab = TriangleMesh::cuboid(
            Vec3::new(0.03, 0.0, 0.0),
            Vec3::new(0.08, 0.05, 0.002),
            None,
        );
        let p = printability(&merge(&a, &slab)).unwrap();
        assert_eq!(p.components, 2);
        assert!(p.watertight);
        assert!(
            (p.volume_cm3 - (1.0 + 5.0)).abs() < 1e-3,
            "{}",
            p.volume_cm3
        );
        assert!(
            (p.thinnest_wall_mm - 2.0).abs() < 1e-3,
            "{}",
            p.thinnest_wall_mm
        );
    }

    #[test]
    fn open_box_is_not_watertight() {
        let mut open = TriangleMesh::cuboid(Vec3::ZERO, Vec3::splat(0.01), None);
        open.triangles.truncate(10); // no +z face
        let p = printability(&open).unwrap();
        assert!(!p.watertight);
        assert_eq!(p.boundary_edges, 4);
        assert_eq!(p.components, 1);
        assert!((p.area_cm2 - 5.0).abs() < 1e-4);
    }

    #[test]
    fn inverted_mesh_has_negative_volume_and_invalid_mesh_is_an_error() {
        let mut cube = TriangleMesh::cuboid(Vec3::ZERO, Vec3::splat(0.01), None);
        cube.triangles.iter_mut().for_each(|t| t.swap(1, 2));
        assert!((printability(&cube).unwrap().volume_cm3 + 1.0).abs() < 1e-4);
        cube.triangles.push([0, 1, 99]);
        let err = printability(&cube).unwrap_err().to_string();
        assert!(err.contains("vertex"), "{err}");
    }
}
