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
pub fn colour_from_views(
    mesh: &mut TriangleMesh,
    scene: &Scene,
    angles: &[ViewerAngle],
    targets: [&Target; 2],
    depth_tolerance: f32,
    sharpness: f32,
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
    let Some(colours) = mesh.colours.as_mut() else {
        return ViewColourReport::default();
    };
    for (colour, acc) in colours.iter_mut().zip(&sum) {
        if acc[3] > 0.0 {
            *colour = [0, 1, 2].map(|ch| (acc[ch] / acc[3]).clamp(0.0, 1.0));
        }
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

fn kind_index(kind: ViewKind) -> usize {
    match kind {
        ViewKind::Mirror => 1,
        _ => 0,
    }
}
