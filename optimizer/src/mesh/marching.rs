//! Iso-surface extraction: marching cubes in its tetrahedral form. Each cube between voxel
//! centres is split into the 6 tetrahedra of the Freudenthal (Kuhn) subdivision along its
//! main diagonal; neighbouring cubes split their shared faces along the same diagonal, and a
//! tetrahedron has no ambiguous case, so the surface is a closed 2-manifold with no cracks
//! once the grid is padded with one empty layer (every voxel outside the padding counts).
//! Edge vertices are shared through a map keyed by the edge; every triangle is oriented with
//! its normal from the inside (value > iso) to the outside, decided on the tetrahedron's
//! edge midpoints, which never degenerate.

use crate::grid::GridGeometry;
use glam::Vec3;
use scenes::TriangleMesh;
use std::collections::HashMap;

/// Keeps edge vertices off the corners, so no triangle collapses to a point.
const EDGE_T_MARGIN: f32 = 0.02;

/// The surface `value = iso` of a scalar field at voxel centres, in world coordinates.
pub fn extract_surface(geom: &GridGeometry, value: &[f32], iso: f32) -> TriangleMesh {
    let n = geom.n;
    let p = n + 2;
    // The values on the padded grid, its border layer empty: one load per corner, no tests.
    let mut padded = vec![f32::NEG_INFINITY; p * p * p];
    for z in 0..n {
        for y in 0..n {
            let row = ((z + 1) * p + y + 1) * p + 1;
            padded[row..row + n].copy_from_slice(&value[geom.index(0, y, z)..][..n]);
        }
    }
    let at = |x: usize, y: usize, z: usize| -> f32 { padded[(z * p + y) * p + x] };
    let id = |x: usize, y: usize, z: usize| ((z * p + y) * p + x) as u64;
    let total = (p * p * p) as u64;
    let mut map: HashMap<u64, u32> = HashMap::new();
    let mut positions: Vec<Vec3> = Vec::new();
    let mut triangles: Vec<[u32; 3]> = Vec::new();
    // The 6 tetrahedra as corner bitmasks (bit 0: +x, 1: +y, 2: +z).
    let mut tets = [[0usize; 4]; 6];
    let perms = [
        [0, 1, 2],
        [0, 2, 1],
        [1, 0, 2],
        [1, 2, 0],
        [2, 0, 1],
        [2, 1, 0],
    ];
    for (t, pm) in perms.iter().enumerate() {
        tets[t] = [0, 1 << pm[0], (1 << pm[0]) | (1 << pm[1]), 7];
    }
    let mut vertex = |a: (u64, Vec3, f32), b: (u64, Vec3, f32), positions: &mut Vec<Vec3>| -> u32 {
        let key = a.0.min(b.0) * total + a.0.max(b.0);
        *map.entry(key).or_insert_with(|| {
            let t = ((iso - a.2) / (b.2 - a.2)).clamp(EDGE_T_MARGIN, 1.0 - EDGE_T_MARGIN);
            let t = if t.is_finite() { t } else { 0.5 };
            let u = a.1 + (b.1 - a.1) * t - Vec3::ONE;
            positions.push(geom.grid_to_world(u));
            (positions.len() - 1) as u32
        })
    };
    for z in 0..p - 1 {
        for y in 0..p - 1 {
            for x in 0..p - 1 {
                // The corners' values first: most cubes are all inside or all outside, and
                // need nothing else.
                let mut corner_value = [0.0f32; 8];
                let mut inside = 0;
                for (k, v) in corner_value.iter_mut().enumerate() {
                    *v = at(x + (k & 1), y + ((k >> 1) & 1), z + ((k >> 2) & 1));
                    inside += (*v > iso) as usize;
                }
                if inside == 0 || inside == 8 {
                    continue;
                }
                let corner: [(u64, Vec3, f32); 8] = std::array::from_fn(|k| {
                    let (cx, cy, cz) = (x + (k & 1), y + ((k >> 1) & 1), z + ((k >> 2) & 1));
                    (
                        id(cx, cy, cz),
                        Vec3::new(cx as f32, cy as f32, cz as f32),
                        corner_value[k],
                    )
                });
                for tet in &tets {
                    let v: [(u64, Vec3, f32); 4] = tet.map(|k| corner[k]);
                    // Corner lists and faces in fixed arrays (no allocation per
                    // tetrahedron: the fit extracts a surface at every iso level it tries).
                    let (mut ins, mut outs) = ([0usize; 4], [0usize; 4]);
                    let (mut ni, mut no) = (0, 0);
                    for i in 0..4 {
                        if v[i].2 > iso {
                            ins[ni] = i;
                            ni += 1;
                        } else {
                            outs[no] = i;
                            no += 1;
                        }
                    }
                    if ni == 0 || no == 0 {
                        continue;
                    }
                    let (ins, outs) = (&ins[..ni], &outs[..no]);
                    let cin = ins.iter().map(|&i| v[i].1).sum::<Vec3>() / ins.len() as f32;
                    let cout = outs.iter().map(|&i| v[i].1).sum::<Vec3>() / outs.len() as f32;
                    let outward = cout - cin;
                    let mid = |i: usize, j: usize| 0.5 * (v[i].1 + v[j].1);
                    let mut faces = [[(0usize, 0usize); 3]; 2];
                    let count = match ins.len() {
                        1 | 3 => {
                            let (lone, others) = if ins.len() == 1 {
                                (ins[0], outs)
                            } else {
                                (outs[0], ins)
                            };
                            faces[0] = [(lone, others[0]), (lone, others[1]), (lone, others[2])];
                            1
                        }
                        _ => {
                            let (a, b, c, d) = (ins[0], ins[1], outs[0], outs[1]);
                            faces = [[(a, c), (a, d), (b, d)], [(a, c), (b, d), (b, c)]];
                            2
                        }
                    };
                    for &f in &faces[..count] {
                        let m = f.map(|(i, j)| mid(i, j));
                        let normal = (m[1] - m[0]).cross(m[2] - m[0]);
                        let f = if normal.dot(outward) < 0.0 {
                            [f[0], f[2], f[1]]
                        } else {
                            f
                        };
                        let tri = f.map(|(i, j)| vertex(v[i], v[j], &mut positions));
                        triangles.push(tri);
                    }
                }
            }
        }
    }
    TriangleMesh {
        positions,
        colours: None,
        triangles,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::mesh::mesh_stats::mesh_stats;

    #[test]
    fn sphere_is_closed_outward_and_has_the_right_volume() {
        let geom = GridGeometry {
            n: 20,
            min: Vec3::ZERO,
            voxel: 0.1,
        };
        let c = Vec3::splat(1.0);
        let r = 0.6f32;
        let value: Vec<f32> = (0..geom.len())
            .map(|i| {
                let [x, y, z] = geom.coords(i);
                let p = geom.grid_to_world(Vec3::new(x as f32, y as f32, z as f32));
                0.5 + (r - (p - c).length()) * 2.0
            })
            .collect();
        let m = extract_surface(&geom, &value, 0.5);
        m.validate().unwrap();
        let s = mesh_stats(&m);
        assert!(s.watertight && s.oriented, "{s:?}");
        assert_eq!(s.components, 1);
        let v = m.signed_volume() as f32;
        let expect = 4.0 / 3.0 * std::f32::consts::PI * r.powi(3);
        assert!((v - expect).abs() < 0.03 * expect, "{v} vs {expect}");
    }

    #[test]
    fn field_touching_the_border_is_still_closed() {
        let geom = GridGeometry {
            n: 6,
            min: Vec3::ZERO,
            voxel: 1.0,
        };
        let value: Vec<f32> = (0..geom.len())
            .map(|i| ((i * 13) % 7) as f32 / 6.0)
            .collect();
        let m = extract_surface(&geom, &value, 0.5);
        let s = mesh_stats(&m);
        assert!(s.watertight && s.oriented, "{s:?}");
        assert!(m.signed_volume() > 0.0);
    }
}
