//! Vertex colours from the pictures themselves: every vertex that a design view sees (depth
//! tested against the mesh, as the path tracer would see it) takes the target's colour at
//! the pixel it projects into; a vertex both views see blends them by how squarely each view
//! sees it. Vertices no view sees keep the colour baked from the optimised field.
//!
//! Why: the field's colours are trained through the soft volume model, where a stroke's
//! colour is spread over the voxels along each ray, and the same voxel is pulled towards
//! both pictures. On the printed surface only the outermost layer is seen, and mostly by one
//! view; colouring it from that view's picture is what the verifier's albedo measures
//! (DESIGN.md §6, CS).

use super::bake::vertex_normals;
use crate::targets::Target;
use rayon::prelude::*;
use scenes::{vertex_visibility, Scene, TriangleMesh, ViewKind, ViewerAngle};

/// What the colouring did.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct ViewColourReport {
    /// Vertices coloured from the direct picture only, the mirror picture only, and both.
    pub direct_only: usize,
    pub mirror_only: usize,
    pub both: usize,
    /// Vertices no view sees inside its picture's mask: they keep the field's colour.
    pub unseen: usize,
}

/// Recolours `mesh` (which must carry the field's baked colours) from `targets` (direct,
/// mirror; at the resolution they are sampled at) seen from the views at each of `angles`
/// (all weighted alike).
/// `depth_tolerance` (metres) is how far behind the nearest surface at its pixel a vertex
/// may lie and still count as seen. `sharpness` ≥ 1 raises each view's weight (the cosine
/// it sees the surface at) to that power: 1 blends, large values pick the better view.
/// With `fill_unseen`, vertices no view sees take their colour from the nearest seen ones
/// (see [`fill_from_seen`]) instead of keeping the field's.
pub fn colour_from_views(
    mesh: &mut TriangleMesh,
    scene: &Scene,
    angles: &[ViewerAngle],
    targets: [&Target; 2],
    depth_tolerance: f32,
    sharpness: f32,
    fill_unseen: bool,
) -> ViewColourReport {
    let normals = vertex_normals(mesh);
    let vertices = mesh.positions.len();
    // Per vertex: the weighted colour sum, the weight, and which views saw it.
    let mut sum = vec![[0.0f32; 4]; vertices];
    let mut seen_by = vec![[false; 2]; vertices];
    for angle in angles {
        for kind in [ViewKind::Direct, ViewKind::Mirror] {
            let v = kind_index(kind);
            let t = targets[v];
            let seen = vertex_visibility(
                scene,
                mesh,
                &normals,
                angle,
                kind,
                (t.width, t.height),
                depth_tolerance,
            );
            sum.par_iter_mut()
                .zip(seen_by.par_iter_mut())
                .zip(seen.par_iter())
                .for_each(|((acc, by), s)| {
                    let Some(s) = s.filter(|s| t.mask[s.pixel] > 0.5) else {
                        return;
                    };
                    let w = s.facing.powf(sharpness);
                    let c = t.colour[s.pixel];
                    for ch in 0..3 {
                        acc[ch] += w * c[ch];
                    }
                    acc[3] += w;
                    by[v] = true;
                });
        }
    }
    let triangles = &mesh.triangles;
    let Some(colours) = mesh.colours.as_mut() else {
        return ViewColourReport::default();
    };
    for (colour, acc) in colours.iter_mut().zip(&sum) {
        if acc[3] > 0.0 {
            *colour = [0, 1, 2].map(|ch| (acc[ch] / acc[3]).clamp(0.0, 1.0));
        }
    }
    if fill_unseen {
        let seen: Vec<bool> = sum.iter().map(|acc| acc[3] > 0.0).collect();
        fill_from_seen(triangles, colours, &seen);
    }
    let mut report = ViewColourReport::default();
    for by in seen_by {
        match by {
            [true, true] => report.both += 1,
            [true, false] => report.direct_only += 1,
            [false, true] => report.mirror_only += 1,
            [false, false] => report.unseen += 1,
        }
    }
    report
}

/// Gives every vertex not `seen` the mean colour of its neighbours nearer (in edges) to the
/// seen ones, layer by layer outwards from them; vertices of parts with no seen vertex keep
/// their colour.
///
/// Why: the triangles where a view's sight of the surface ends (a rounded stroke turning
/// away, a vertex just behind a nearer surface) have seen and unseen corners, and are
/// drawn with the colour interpolated between them. The field's colour at an unseen corner
/// is a soft mix of both pictures, which bled into the seen side as a seam of the other
/// picture's colour.
pub fn fill_from_seen(triangles: &[[u32; 3]], colours: &mut [[f32; 3]], seen: &[bool]) {
    let n = colours.len();
    // Each vertex's distinct edge neighbours, so every neighbour counts once.
    let (start, neighbours) = super::smoothing::vertex_neighbours(n, triangles);
    let around = |v: usize| &neighbours[start[v]..start[v + 1]];
    let mut done = seen.to_vec();
    let mut layer: Vec<usize> = (0..n)
        .filter(|&v| !done[v] && around(v).iter().any(|&u| done[u as usize]))
        .collect();
    while !layer.is_empty() {
        // Each vertex of the layer from the neighbours finished before the layer, so the
        // result does not depend on the order within it.
        let filled: Vec<[f32; 3]> = layer
            .iter()
            .map(|&v| {
                let (mut acc, mut count) = ([0.0f32; 3], 0.0f32);
                for &u in around(v).iter().filter(|&&u| done[u as usize]) {
                    for ch in 0..3 {
                        acc[ch] += colours[u as usize][ch];
                    }
                    count += 1.0;
                }
                acc.map(|c| c / count)
            })
            .collect();
        for (&v, c) in layer.iter().zip(filled) {
            colours[v] = c;
            done[v] = true;
        }
        let mut frontier: Vec<usize> = layer
            .iter()
            .flat_map(|&v| around(v).iter().map(|&u| u as usize))
            .filter(|&u| !done[u])
            .collect();
        frontier.sort_unstable();
        frontier.dedup();
        layer = frontier;
    }
}

fn kind_index(kind: ViewKind) -> usize {
    match kind {
        ViewKind::Mirror => 1,
        _ => 0,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn unseen_vertices_take_the_nearest_seen_colours_layer_by_layer() {
        // A strip of triangles over vertices 0..6 (each triangle i, i + 1, i + 2), and a
        // separate triangle 6, 7, 8 that no view sees.
        let triangles = vec![[0, 1, 2], [1, 3, 2], [2, 3, 4], [3, 5, 4], [6, 7, 8]];
        let red = [1.0, 0.0, 0.0];
        let blue = [0.0, 0.0, 1.0];
        let field = [0.5, 0.5, 0.5];
        let mut colours = vec![red, blue, field, field, field, field, field, field, field];
        let seen = [true, true, false, false, false, false, false, false, false];
        fill_from_seen(&triangles, &mut colours, &seen);
        assert_eq!(colours[0], red, "seen vertices keep their colour");
        assert_eq!(colours[1], blue);
        // Vertex 2 touches 0 and 1; vertex 3 touches 1 only among the seen.
        assert_eq!(colours[2], [0.5, 0.0, 0.5]);
        assert_eq!(colours[3], blue);
        // Vertices 4 and 5 are the second layer: 4 touches 2 and 3 of the first, 5 only 3
        // (its other neighbour, 4, is of its own layer).
        assert_eq!(colours[4], [0.25, 0.0, 0.75]);
        assert_eq!(colours[5], blue);
        // A part no view sees keeps the field's colour.
        assert!(colours[6..].iter().all(|&c| c == field));
    }
}
