//! **SL**, smooth level ↑ (DESIGN.md §6):
//!
//! `SL = Σ_e ℓ_e · (1 + n_a·n_b)/2  /  Σ_e ℓ_e`
//!
//! over the manifold edges `e` (edges shared by exactly two faces, after welding coincident
//! vertices, see [`crate::topology`]), where `ℓ_e` is the edge length and `n_a`, `n_b` are the
//! unit normals of the two faces. A flat edge scores 1, a right-angle crease 0.5, a folded-back
//! edge 0. Weighting by length makes SL independent of how finely a surface is tessellated.
//! Edges next to a degenerate (zero-area) face have no normal and are left out and counted.
//! Boundary and non-manifold edges are counted (they are printability defects) and left out.
//! SL is 0 for a mesh with no manifold edge.

use crate::topology::Topology;
use glam::DVec3;
use scenes::TriangleMesh;
use serde::{Deserialize, Serialize};

#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct SmoothLevel {
    pub sl: f64,
    /// Manifold edges that entered the mean.
    pub manifold_edges: usize,
    pub boundary_edges: usize,
    pub non_manifold_edges: usize,
    /// Manifold edges left out because a face beside them has zero area.
    pub degenerate_edges: usize,
}

/// SL of a mesh whose indices are in range (check user meshes with `TriangleMesh::validate`
/// first, as [`crate::printability()`] does).
pub fn smooth_level(mesh: &TriangleMesh) -> SmoothLevel {
    smooth_level_of(mesh, &Topology::new(mesh))
}

/// SL with a topology the caller already built (printability builds one too).
pub fn smooth_level_of(mesh: &TriangleMesh, topo: &Topology) -> SmoothLevel {
    let normals: Vec<Option<DVec3>> = mesh
        .triangles
        .iter()
        .map(|t| {
            let [a, b, c] = t.map(|v| mesh.positions[v as usize].as_dvec3());
            (b - a).cross(c - a).try_normalize()
        })
        .collect();
    // Welded index -> a position (any original vertex of that weld class).
    let mut welded_pos = vec![DVec3::ZERO; topo.welded_vertices];
    for (i, &w) in topo.weld.iter().enumerate() {
        welded_pos[w as usize] = mesh.positions[i].as_dvec3();
    }
    let (mut weighted, mut total) = (0.0f64, 0.0f64);
    let mut out = SmoothLevel {
        sl: 0.0,
        manifold_edges: 0,
        boundary_edges: 0,
        non_manifold_edges: 0,
        degenerate_edges: 0,
    };
    for e in &topo.edges {
        match e.faces.len() {
            1 => out.boundary_edges += 1,
            2 => match (normals[e.faces[0] as usize], normals[e.faces[1] as usize]) {
                (Some(na), Some(nb)) => {
                    let len = (welded_pos[e.a as usize] - welded_pos[e.b as usize]).length();
                    weighted += len * (1.0 + na.dot(nb).clamp(-1.0, 1.0)) / 2.0;
                    total += len;
                    out.manifold_edges += 1;
                }
                _ => out.degenerate_edges += 1,
            },
            _ => out.non_manifold_edges += 1,
        }
    }
    if total > 0.0 {
        out.sl = weighted / total;
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use glam::Vec3;

    #[test]
    fn cube_is_one_over_root_two() {
        // 12 cube edges of length s score 0.5, 6 face diagonals of length s√2 score 1:
        // SL = (6 + 6√2) / (12 + 6√2) = 1/√2, whatever the side.
        for side in [1.0f32, 0.07] {
            let cube = TriangleMesh::cuboid(Vec3::ZERO, Vec3::splat(side), None);
            let s = smooth_level(&cube);
            assert_eq!(s.manifold_edges, 18);
            assert_eq!((s.boundary_edges, s.non_manifold_edges), (0, 0));
            assert!(
                (s.sl - std::f64::consts::FRAC_1_SQRT_2).abs() < 1e-6,
                "{}",
                s.sl
            );
        }
    }

    #[test]
    fn fine_sphere_is_near_one_and_coarse_is_lower() {
        let coarse = smooth_level(&uv_sphere(8, 6)).sl;
        let fine = smooth_level(&uv_sphere(256, 128)).sl;
        assert!(fine > 0.9995, "fine sphere SL {fine}");
        assert!(
            coarse < fine && coarse < 0.99,
            "coarse {coarse} fine {fine}"
        );
    }

    #[test]
    fn open_and_non_manifold_edges_are_counted() {
        let mut m = TriangleMesh::cuboid(Vec3::ZERO, Vec3::ONE, None);
        m.triangles.truncate(10); // drop the +z face: 4 boundary edges
        let s = smooth_level(&m);
        assert_eq!(s.boundary_edges, 4);
        // A fin: a third face on an existing edge.
        let mut fin = TriangleMesh::cuboid(Vec3::ZERO, Vec3::ONE, None);
        fin.positions.push(Vec3::new(0.5, 2.0, 0.5));
        let [a, b, _] = fin.triangles[0];
        fin.triangles.push([a, b, 8]);
        let s = smooth_level(&fin);
        assert_eq!(s.non_manifold_edges, 1);
        assert_eq!(s.boundary_edges, 2);
    }

    /// A closed UV sphere of radius 1 with `slices × stacks` quads (poles as fans).
    pub fn uv_sphere(slices: u32, stacks: u32) -> TriangleMesh {
        let mut positions = vec![Vec3::Y];
        for i in 1..stacks {
            let theta = std::f32::consts::PI * i as f32 / stacks as f32;
            for j in 0..slices {
                let phi = std::f32::consts::TAU * j as f32 / slices as f32;
                positions.push(Vec3::new(
                    theta.sin() * phi.cos(),
                    theta.cos(),
                    -theta.sin() * phi.sin(),
                ));
            }
        }
        positions.push(-Vec3::Y);
        let ring = |i: u32, j: u32| 1 + (i - 1) * slices + j % slices;
        let south = positions.len() as u32 - 1;
        let mut triangles = Vec::new();
        for j in 0..slices {
            triangles.push([0, ring(1, j), ring(1, j + 1)]);
            triangles.push([south, ring(stacks - 1, j + 1), ring(stacks - 1, j)]);
        }
        for i in 1..stacks - 1 {
            for j in 0..slices {
                let (a, b) = (ring(i, j), ring(i, j + 1));
                let (c, d) = (ring(i + 1, j), ring(i + 1, j + 1));
                triangles.push([a, c, d]);
                triangles.push([a, d, b]);
            }
        }
        TriangleMesh {
            positions,
            colours: None,
            triangles,
        }
    }
}
