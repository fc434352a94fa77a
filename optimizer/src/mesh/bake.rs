//! Vertex colours from the colour field. Each vertex samples the field a little inside the
//! surface along its normal, weighting the 8 trilinear corners by their occupancy, so the
//! untrained colours of empty voxels never bleed into the surface and thin-surface colours
//! come from the outer solid voxels.

use crate::grid::GridGeometry;
use crate::render::stencil;
use glam::Vec3;
use rayon::prelude::*;
use scenes::TriangleMesh;

/// Area-weighted vertex normals (unit, outward for an outward-oriented mesh).
pub fn vertex_normals(m: &TriangleMesh) -> Vec<Vec3> {
    let mut n = vec![Vec3::ZERO; m.positions.len()];
    for t in &m.triangles {
        let [a, b, c] = t.map(|i| m.positions[i as usize]);
        let f = (b - a).cross(c - a);
        for &i in t {
            n[i as usize] += f;
        }
    }
    n.into_iter().map(|v| v.normalize_or_zero()).collect()
}

/// Bakes vertex colours (sRGB) into `m`; `inset_voxels` is the sampling depth in voxels.
pub fn bake_colours(
    m: &mut TriangleMesh,
    geom: &GridGeometry,
    occupancy: &[f32],
    colour: &[[f32; 3]],
    inset_voxels: f32,
) {
    let normals = vertex_normals(m);
    let colours: Vec<[f32; 3]> = m
        .positions
        .par_iter()
        .zip(normals.par_iter())
        .map(|(&p, &nrm)| {
            let u = geom.world_to_grid(p - nrm * (inset_voxels * geom.voxel));
            let st = stencil(geom, u.to_array());
            let mut sum = [0.0f32; 3];
            let mut wsum = 0.0f32;
            let mut plain = [0.0f32; 3];
            for j in 0..8 {
                let c = colour[st.index[j]];
                let w = st.weight[j] * occupancy[st.index[j]];
                for ch in 0..3 {
                    sum[ch] += w * c[ch];
                    plain[ch] += st.weight[j] * c[ch];
                }
                wsum += w;
            }
            let out = if wsum > 1e-6 {
                sum.map(|s| s / wsum)
            } else {
                plain
            };
            out.map(|c| c.clamp(0.0, 1.0))
        })
        .collect();
    m.colours = Some(colours);
}
