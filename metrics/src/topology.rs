//! Edge adjacency of a triangle mesh, shared by SL and printability.
//!
//! Vertices at bit-identical positions are welded first: some writers (per-face OBJ vertices,
//! STL-like exports) duplicate vertices, and a seam of duplicates would otherwise read as a
//! boundary although the surface is closed. Nothing is merged that is not exactly coincident.

use scenes::TriangleMesh;
use std::collections::HashMap;

/// One undirected edge `(a, b)`, `a < b` (welded vertex indices), and the faces using it.
#[derive(Debug, Clone)]
pub struct Edge {
    pub a: u32,
    pub b: u32,
    /// Faces that use the edge (one for a boundary edge, two for a manifold one).
    pub faces: Vec<u32>,
}

#[derive(Debug, Clone)]
pub struct Topology {
    /// Welded vertex index of every original vertex.
    pub weld: Vec<u32>,
    /// Number of distinct welded vertices.
    pub welded_vertices: usize,
    /// Triangles in welded indices.
    pub triangles: Vec<[u32; 3]>,
    pub edges: Vec<Edge>,
}

impl Topology {
    pub fn new(mesh: &TriangleMesh) -> Self {
        let mut index: HashMap<[u32; 3], u32> = HashMap::with_capacity(mesh.positions.len());
        let weld: Vec<u32> = mesh
            .positions
            .iter()
            .map(|p| {
                // + 0.0 turns −0.0 into 0.0 so both weld together.
                let key = [
                    (p.x + 0.0).to_bits(),
                    (p.y + 0.0).to_bits(),
                    (p.z + 0.0).to_bits(),
                ];
                let next = index.len() as u32;
                *index.entry(key).or_insert(next)
            })
            .collect();
        let triangles: Vec<[u32; 3]> = mesh
            .triangles
            .iter()
            .map(|t| t.map(|v| weld[v as usize]))
            .collect();
        // Sort the (edge, face) incidences so that each edge's faces are adjacent.
        let mut incidences: Vec<(u32, u32, u32)> = Vec::with_capacity(triangles.len() * 3);
        for (f, t) in triangles.iter().enumerate() {
            for k in 0..3 {
                let (a, b) = (t[k], t[(k + 1) % 3]);
                if a != b {
                    incidences.push((a.min(b), a.max(b), f as u32));
                }
            }
        }
        incidences.sort_unstable();
        let mut edges: Vec<Edge> = Vec::new();
        for (a, b, f) in incidences {
            match edges.last_mut() {
                Some(e) if e.a == a && e.b == b => e.faces.push(f),
                _ => edges.push(Edge {
                    a,
                    b,
                    faces: vec![f],
                }),
            }
        }
        Topology {
            weld,
            welded_vertices: index.len(),
            triangles,
            edges,
        }
    }

    pub fn boundary_edges(&self) -> usize {
        self.edges.iter().filter(|e| e.faces.len() == 1).count()
    }

    pub fn non_manifold_edges(&self) -> usize {
        self.edges.iter().filter(|e| e.faces.len() > 2).count()
    }

    /// Connected components of faces linked through shared (welded) vertices.
    pub fn components(&self) -> usize {
        let mut parent: Vec<u32> = (0..self.welded_vertices as u32).collect();
        fn find(parent: &mut [u32], mut x: u32) -> u32 {
            while parent[x as usize] != x {
                // Path halving keeps the trees flat.
                parent[x as usize] = parent[parent[x as usize] as usize];
                x = parent[x as usize];
            }
            x
        }
        for t in &self.triangles {
            for k in 1..3 {
                let (ra, rb) = (find(&mut parent, t[0]), find(&mut parent, t[k]));
                if ra != rb {
                    parent[ra.max(rb) as usize] = ra.min(rb);
                }
            }
        }
        let mut used = vec![false; self.welded_vertices];
        for t in &self.triangles {
            for &v in t {
                used[v as usize] = true;
            }
        }
        (0..self.welded_vertices as u32)
            .filter(|&v| used[v as usize] && find(&mut parent, v) == v)
            .count()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use glam::Vec3;

    #[test]
    fn duplicated_vertices_are_welded() {
        let cube = TriangleMesh::cuboid(Vec3::ZERO, Vec3::ONE, None);
        // Give every triangle its own three vertices.
        let mut split = TriangleMesh::default();
        for t in &cube.triangles {
            let base = split.positions.len() as u32;
            split
                .positions
                .extend(t.iter().map(|&v| cube.positions[v as usize]));
            split.triangles.push([base, base + 1, base + 2]);
        }
        let topo = Topology::new(&split);
        assert_eq!(topo.welded_vertices, 8);
        assert_eq!(topo.edges.len(), 18);
        assert_eq!(topo.boundary_edges(), 0);
        assert_eq!(topo.components(), 1);
    }
}
