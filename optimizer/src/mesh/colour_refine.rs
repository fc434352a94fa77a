//! Finer colour where the colour changes: edges whose two vertices differ in colour are split
//! at their midpoints, and the new vertices take their colour from the pictures as every
//! other vertex does (`view_colours`).
//!
//! Why: vertex colours are interpolated across each triangle, so a colour edge of the
//! pictures (a glyph's outline, an emoji's details, the line where one view's picture hands
//! over to the other's) is smeared over a whole triangle. At 128³ on the desk scene a
//! triangle is about two target pixels across, at 64³ about three. Splitting only the
//! triangles a colour edge crosses puts vertices near the edge where they are needed and
//! leaves flat-coloured regions as they are.
//!
//! The midpoints lie on the triangles' planes, so the surface, its silhouettes and its
//! watertightness are unchanged: only the colouring gets finer. Every edge shared by two
//! triangles is split (or not) for both, so the mesh stays conforming. Written by hand: the
//! mesh crates at hand subdivide uniformly or move vertices (Loop, Catmull–Clark), which
//! would change the shape.

use std::collections::HashMap;

use scenes::TriangleMesh;

/// How the colour edges are refined.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RefineSettings {
    /// An edge is split when its vertices' colours differ by more than this in some channel
    /// (sRGB, 0–1).
    pub threshold: f32,
    /// Edges shorter than this are not split (metres): below a target pixel's footprint
    /// finer colour cannot show.
    pub min_edge: f32,
}

/// What one refinement pass did.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct RefinePass {
    pub split_edges: usize,
    pub triangles_after: usize,
}

/// Splits every edge of `mesh` whose endpoints' colours differ by more than
/// `settings.threshold` (and that is longer than `settings.min_edge`) at its midpoint, the
/// new vertex coloured with the mean of the two, and retriangulates each triangle by how
/// many of its edges were split (1 → 2, 2 → 3, 3 → 4 triangles, orientation kept). Returns
/// the indices of the new vertices (their colours are only a first guess: recolour them from
/// the views). A mesh without colours is left alone.
pub fn split_colour_edges(
    mesh: &mut TriangleMesh,
    settings: &RefineSettings,
) -> (RefinePass, Vec<u32>) {
    let Some(colours) = mesh.colours.as_ref() else {
        return (RefinePass::default(), Vec::new());
    };
    let differs = |a: u32, b: u32| {
        let (ca, cb) = (colours[a as usize], colours[b as usize]);
        (0..3).any(|k| (ca[k] - cb[k]).abs() > settings.threshold)
    };
    let min2 = settings.min_edge * settings.min_edge;
    let positions = &mesh.positions;
    let long =
        |a: u32, b: u32| positions[a as usize].distance_squared(positions[b as usize]) > min2;
    // Midpoint vertex of each split edge, keyed by the edge's sorted endpoints.
    let mut midpoints: HashMap<(u32, u32), u32> = HashMap::new();
    let mut new_positions = Vec::new();
    let mut new_colours = Vec::new();
    let first_new = mesh.positions.len() as u32;
    for t in &mesh.triangles {
        for k in 0..3 {
            let (a, b) = (t[k], t[(k + 1) % 3]);
            let key = (a.min(b), a.max(b));
            if midpoints.contains_key(&key) || !differs(a, b) || !long(a, b) {
                continue;
            }
            let index = first_new + new_positions.len() as u32;
            midpoints.insert(key, index);
            new_positions.push(0.5 * (positions[a as usize] + positions[b as usize]));
            let (ca, cb) = (colours[a as usize], colours[b as usize]);
            new_colours.push([0, 1, 2].map(|c| 0.5 * (ca[c] + cb[c])));
        }
    }
    if midpoints.is_empty() {
        return (
            RefinePass {
                split_edges: 0,
                triangles_after: mesh.triangles.len(),
            },
            Vec::new(),
        );
    }
    let mid = |a: u32, b: u32| midpoints.get(&(a.min(b), a.max(b))).copied();
    let mut triangles = Vec::with_capacity(mesh.triangles.len() + 3 * midpoints.len());
    for &t in &mesh.triangles {
        let m = [mid(t[0], t[1]), mid(t[1], t[2]), mid(t[2], t[0])];
        match m {
            [None, None, None] => triangles.push(t),
            [Some(a), Some(b), Some(c)] => {
                triangles.push([t[0], a, c]);
                triangles.push([a, t[1], b]);
                triangles.push([c, b, t[2]]);
                triangles.push([a, b, c]);
            }
            _ => {
                // Rotate so the split edges come first: edge k runs t[k] → t[k + 1].
                let split = |k: usize| m[k].is_some();
                let count = (0..3).filter(|&k| split(k)).count();
                let r = (0..3)
                    .find(|&k| {
                        if count == 1 {
                            split(k)
                        } else {
                            split(k) && split((k + 1) % 3)
                        }
                    })
                    .expect("one or two edges are split");
                let v = [t[r], t[(r + 1) % 3], t[(r + 2) % 3]];
                let m0 = m[r].expect("edge r is split");
                if count == 1 {
                    // v0 → m0 → v1, v2 opposite.
                    triangles.push([v[0], m0, v[2]]);
                    triangles.push([m0, v[1], v[2]]);
                } else {
                    // Edges v0v1 (m0) and v1v2 (m1) split; v2v0 not.
                    let m1 = m[(r + 1) % 3].expect("edge r + 1 is split");
                    triangles.push([m0, v[1], m1]);
                    // The quad v0, m0, m1, v2 by its shorter diagonal.
                    let p = |i: u32| {
                        if i < first_new {
                            mesh.positions[i as usize]
                        } else {
                            new_positions[(i - first_new) as usize]
                        }
                    };
                    if p(v[0]).distance_squared(p(m1)) <= p(m0).distance_squared(p(v[2])) {
                        triangles.push([v[0], m0, m1]);
                        triangles.push([v[0], m1, v[2]]);
                    } else {
                        triangles.push([v[0], m0, v[2]]);
                        triangles.push([m0, m1, v[2]]);
                    }
                }
            }
        }
    }
    let added: Vec<u32> = (first_new..first_new + new_positions.len() as u32).collect();
    mesh.positions.extend(new_positions);
    mesh.colours
        .as_mut()
        .expect("checked above")
        .extend(new_colours);
    mesh.triangles = triangles;
    (
        RefinePass {
            split_edges: added.len(),
            triangles_after: mesh.triangles.len(),
        },
        added,
    )
}

#[cfg(test)]
mod tests {
    use super::*;
    use glam::Vec3;

    /// A unit cube, red for x < 0.5 and blue beyond: four of its faces carry a colour edge.
    fn two_colour_cube() -> TriangleMesh {
        let mut m = TriangleMesh::cuboid(Vec3::ZERO, Vec3::ONE, None);
        m.colours = Some(
            m.positions
                .iter()
                .map(|p| {
                    if p.x < 0.5 {
                        [1.0, 0.0, 0.0]
                    } else {
                        [0.0, 0.0, 1.0]
                    }
                })
                .collect(),
        );
        m
    }

    #[test]
    fn colour_edges_are_split_and_the_surface_is_unchanged() {
        let mut m = two_colour_cube();
        let (area, volume) = (m.surface_area(), m.signed_volume());
        let before = m.triangles.len();
        let settings = RefineSettings {
            threshold: 0.1,
            min_edge: 0.01,
        };
        let (pass, added) = split_colour_edges(&mut m, &settings);
        // The cube's edges along x (four) and the face diagonals that cross from x = 0 to
        // x = 1 (one on each of the four side faces) change colour.
        assert_eq!(pass.split_edges, 8);
        assert_eq!(added.len(), 8);
        assert!(pass.triangles_after > before);
        assert_eq!(pass.triangles_after, m.triangles.len());
        m.validate().expect("still a valid, closed mesh");
        assert!((m.surface_area() - area).abs() < 1e-5);
        assert!(
            (m.signed_volume() - volume).abs() < 1e-6,
            "orientation kept"
        );
        for &i in &added {
            let p = m.positions[i as usize];
            assert!(
                (p.x - 0.5).abs() < 1e-6,
                "midpoints of x-crossing edges: {p}"
            );
            let c = m.colours.as_ref().unwrap()[i as usize];
            assert_eq!(c, [0.5, 0.0, 0.5]);
        }
        // Every edge is shared by exactly two triangles: the mesh stays conforming.
        let mut edges: HashMap<(u32, u32), usize> = HashMap::new();
        for t in &m.triangles {
            for k in 0..3 {
                let (a, b) = (t[k], t[(k + 1) % 3]);
                *edges.entry((a.min(b), a.max(b))).or_default() += 1;
            }
        }
        assert!(edges.values().all(|&n| n == 2));
    }

    #[test]
    fn flat_colour_short_edges_and_colourless_meshes_are_left_alone() {
        let mut flat = TriangleMesh::cuboid(Vec3::ZERO, Vec3::ONE, Some([0.3; 3]));
        let before = flat.clone();
        let s = RefineSettings {
            threshold: 0.1,
            min_edge: 0.01,
        };
        assert_eq!(split_colour_edges(&mut flat, &s).0.split_edges, 0);
        assert_eq!(flat.triangles, before.triangles);
        let mut cube = two_colour_cube();
        let long_only = RefineSettings {
            threshold: 0.1,
            min_edge: 2.0,
        };
        assert_eq!(split_colour_edges(&mut cube, &long_only).0.split_edges, 0);
        let mut bare = TriangleMesh::cuboid(Vec3::ZERO, Vec3::ONE, None);
        assert_eq!(split_colour_edges(&mut bare, &s).0.split_edges, 0);
    }
}
