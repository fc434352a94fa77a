//! Splitting triangles along the borders between filaments, so that each triangle is printed
//! in one filament and the border follows the colour field instead of the mesh's edges.
//!
//! An edge whose two vertices are on different filaments is split at its midpoint (one new
//! vertex per edge, shared by both triangles that use it, so the mesh stays watertight). A
//! triangle with two filaments becomes three triangles (the lone corner's, and a quad of the
//! other two split in two); one with three filaments becomes six, around its centroid, two
//! per corner. Each piece takes the filament of the corner it belongs to.

use glam::Vec3;
use scenes::{Painting, TriangleMesh};
use std::collections::HashMap;

/// A mesh painted with one filament per triangle.
#[derive(Debug, Clone, PartialEq)]
pub struct PaintedMesh {
    /// Positions and triangles, vertices shared across filament borders (watertight when the
    /// input is); colours are the filaments' colours at vertices of one filament and are
    /// left out (`None`): a border vertex has no single colour.
    pub mesh: TriangleMesh,
    pub painting: Painting,
    /// Triangles split because their corners were on different filaments.
    pub split_triangles: usize,
}

impl PaintedMesh {
    /// The mesh as it will be printed, for rendering: vertices duplicated along filament
    /// borders so that every triangle shows its filament's colour flat.
    pub fn printed_colours(&self) -> TriangleMesh {
        let mut out = TriangleMesh::default();
        let mut colours = Vec::new();
        let mut index: HashMap<(u32, u8), u32> = HashMap::new();
        for (t, &f) in self.mesh.triangles.iter().zip(&self.painting.filament) {
            let tri = t.map(|v| {
                *index.entry((v, f)).or_insert_with(|| {
                    out.positions.push(self.mesh.positions[v as usize]);
                    colours.push(self.painting.palette[f as usize]);
                    out.positions.len() as u32 - 1
                })
            });
            out.triangles.push(tri);
        }
        out.colours = Some(colours);
        out
    }
}

/// Paints `mesh` with the filament of each vertex (`labels`) and `palette`.
pub fn paint(mesh: &TriangleMesh, labels: &[u8], palette: &[[f32; 3]]) -> PaintedMesh {
    let mut positions: Vec<Vec3> = mesh.positions.clone();
    let mut midpoints: HashMap<(u32, u32), u32> = HashMap::new();
    let mut midpoint = |a: u32, b: u32, positions: &mut Vec<Vec3>| -> u32 {
        let key = (a.min(b), a.max(b));
        *midpoints.entry(key).or_insert_with(|| {
            positions.push(0.5 * (positions[a as usize] + positions[b as usize]));
            positions.len() as u32 - 1
        })
    };
    let mut triangles = Vec::with_capacity(mesh.triangles.len());
    let mut filament = Vec::with_capacity(mesh.triangles.len());
    let mut split = 0;
    for t in &mesh.triangles {
        let l = t.map(|v| labels[v as usize]);
        if l[0] == l[1] && l[1] == l[2] {
            triangles.push(*t);
            filament.push(l[0]);
            continue;
        }
        split += 1;
        if l[0] != l[1] && l[1] != l[2] && l[0] != l[2] {
            let m = [
                midpoint(t[0], t[1], &mut positions),
                midpoint(t[1], t[2], &mut positions),
                midpoint(t[2], t[0], &mut positions),
            ];
            let [a, b, c] = t.map(|v| positions[v as usize]);
            positions.push((a + b + c) / 3.0);
            let g = positions.len() as u32 - 1;
            // Corner k owns the kite (t[k], m[k], g, m[k−1]), as two triangles.
            for k in 0..3 {
                let prev = m[(k + 2) % 3];
                triangles.push([t[k], m[k], g]);
                triangles.push([t[k], g, prev]);
                filament.extend([l[k], l[k]]);
            }
            continue;
        }
        // Two filaments: rotate so that corner 0 is the lone one.
        let r = if l[1] == l[2] {
            0
        } else if l[0] == l[2] {
            1
        } else {
            2
        };
        let (a, b, c) = (t[r], t[(r + 1) % 3], t[(r + 2) % 3]);
        let (la, lb) = (labels[a as usize], labels[b as usize]);
        let mab = midpoint(a, b, &mut positions);
        let mca = midpoint(c, a, &mut positions);
        triangles.push([a, mab, mca]);
        triangles.push([mab, b, c]);
        triangles.push([mab, c, mca]);
        filament.extend([la, lb, lb]);
    }
    PaintedMesh {
        mesh: TriangleMesh {
            positions,
            colours: None,
            triangles,
        },
        painting: Painting {
            palette: palette.to_vec(),
            filament,
        },
        split_triangles: split,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn closed(m: &TriangleMesh) -> bool {
        let t = metrics::Topology::new(m);
        t.boundary_edges() == 0 && t.non_manifold_edges() == 0
    }

    #[test]
    fn borders_split_and_mesh_stays_closed() {
        let m = TriangleMesh::cuboid(Vec3::ZERO, Vec3::ONE, None);
        // Vertex i's filament: by x for a two-filament border, by (x, y) for three.
        for labels in [
            (0..8).map(|i| (i & 1) as u8).collect::<Vec<_>>(),
            (0..8).map(|i| ((i & 1) + (i >> 1 & 1)) as u8).collect(),
        ] {
            let palette = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]];
            let p = paint(&m, &labels, &palette);
            assert!(p.split_triangles > 0);
            assert!(closed(&p.mesh), "painting keeps the mesh watertight");
            assert!((p.mesh.signed_volume() - 1.0).abs() < 1e-6);
            assert!((p.mesh.surface_area() - 6.0).abs() < 1e-5);
            assert_eq!(p.painting.filament.len(), p.mesh.triangles.len());
            // Every piece lies on its own filament's side: each of its corners is an
            // original vertex of that filament or a split point.
            for (t, &f) in p.mesh.triangles.iter().zip(&p.painting.filament) {
                for &v in t {
                    assert!(v as usize >= 8 || labels[v as usize] == f);
                }
            }
            let r = p.printed_colours();
            r.validate().unwrap();
            assert_eq!(r.triangles.len(), p.mesh.triangles.len());
        }
        // One filament: nothing split.
        let p = paint(&m, &[0; 8], &[[0.5; 3]]);
        assert_eq!(p.split_triangles, 0);
        assert_eq!(p.mesh.triangles, m.triangles);
    }
}
