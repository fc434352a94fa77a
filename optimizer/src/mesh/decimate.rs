//! Optional decimation of the printed mesh: quadric edge collapse (meshoptimizer's
//! simplifier, through the `meshopt` crate), with the vertex colours as attributes so colour
//! edges are kept, then unused vertices dropped.
//!
//! meshoptimizer's simplifier keeps the topology of a closed manifold (it collapses only
//! edges whose removal keeps the surface manifold and rejects collapses that flip
//! triangles), so a watertight, oriented input stays watertight and oriented; the caller
//! still checks and falls back to the full mesh when it did not.

use meshopt::{simplify_with_attributes_and_locks_decoder, SimplifyOptions};
use scenes::TriangleMesh;

/// Settings of the decimation (`[mesh]` in the design config).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DecimateSettings {
    /// Share of triangles to keep, in (0, 1]; 1 switches decimation off.
    pub keep: f32,
    /// Largest allowed surface deviation in metres (absolute).
    pub max_error: f32,
    /// Weight of each colour channel (sRGB, 0–1) against position error in metres.
    pub colour_weight: f32,
}

/// What decimation did.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DecimateReport {
    pub triangles_before: usize,
    pub triangles_after: usize,
    /// The surface deviation meshoptimizer reports, metres.
    pub error: f32,
}

/// Removes pairs of triangles on the same three vertices with opposite orientations.
///
/// meshoptimizer does not test the link condition, so a collapse next to a thin part can fold
/// two faces onto each other: a zero-volume "fin" whose pair of triangles makes the edge it
/// hangs from non-manifold. Such a pair encloses nothing; dropping both restores the closed
/// surface.
fn cancel_fins(indices: &[u32]) -> Vec<u32> {
    use std::collections::HashMap;
    // Key: the sorted vertex triple; value: indices of the triangles, by orientation parity.
    let mut by_set: HashMap<[u32; 3], (Vec<usize>, Vec<usize>)> = HashMap::new();
    for (k, t) in indices.chunks_exact(3).enumerate() {
        let mut key = [t[0], t[1], t[2]];
        key.sort_unstable();
        // Even permutation of the sorted triple: the same cyclic order.
        let even =
            [t[0], t[1], t[2]] == key || [t[1], t[2], t[0]] == key || [t[2], t[0], t[1]] == key;
        let e = by_set.entry(key).or_default();
        if even {
            e.0.push(k);
        } else {
            e.1.push(k);
        }
    }
    let mut drop = vec![false; indices.len() / 3];
    for (even, odd) in by_set.values() {
        for (&a, &b) in even.iter().zip(odd) {
            drop[a] = true;
            drop[b] = true;
        }
    }
    indices
        .chunks_exact(3)
        .zip(&drop)
        .filter(|(_, &d)| !d)
        .flat_map(|(t, _)| t.iter().copied())
        .collect()
}

/// Decimates `mesh` in place towards `keep × triangles`, never beyond `max_error`.
pub fn decimate(mesh: &mut TriangleMesh, s: &DecimateSettings) -> DecimateReport {
    let before = mesh.triangles.len();
    if s.keep >= 1.0 || before == 0 {
        return DecimateReport {
            triangles_before: before,
            triangles_after: before,
            error: 0.0,
        };
    }
    let indices: Vec<u32> = mesh.triangles.as_flattened().to_vec();
    let positions: Vec<[f32; 3]> = mesh.positions.iter().map(|p| p.to_array()).collect();
    let (attributes, weights): (Vec<f32>, Vec<f32>) = match &mesh.colours {
        Some(c) => (c.as_flattened().to_vec(), vec![s.colour_weight; 3]),
        None => (Vec::new(), Vec::new()),
    };
    let stride = if attributes.is_empty() {
        0
    } else {
        3 * size_of::<f32>()
    };
    // One lock flag per vertex (none locked): the C API reads the array when it is given.
    let locks = vec![false; positions.len()];
    let target = ((before as f64 * s.keep.max(0.0) as f64) as usize * 3).max(3);
    let mut error = 0.0f32;
    let kept = simplify_with_attributes_and_locks_decoder(
        &indices,
        &positions,
        &attributes,
        &weights,
        stride,
        &locks,
        target,
        s.max_error,
        SimplifyOptions::ErrorAbsolute,
        Some(&mut error),
    );
    let kept = cancel_fins(&kept);
    // Compact: renumber the vertices the kept triangles use, in first-use order.
    let mut remap = vec![u32::MAX; positions.len()];
    let mut new_positions = Vec::new();
    let mut new_colours = mesh.colours.as_ref().map(|_| Vec::new());
    let mut triangles = Vec::with_capacity(kept.len() / 3);
    for t in kept.chunks_exact(3) {
        let tri = [t[0], t[1], t[2]].map(|v| {
            let slot = &mut remap[v as usize];
            if *slot == u32::MAX {
                *slot = new_positions.len() as u32;
                new_positions.push(mesh.positions[v as usize]);
                if let (Some(out), Some(c)) = (new_colours.as_mut(), mesh.colours.as_ref()) {
                    out.push(c[v as usize]);
                }
            }
            *slot
        });
        triangles.push(tri);
    }
    mesh.positions = new_positions;
    mesh.colours = new_colours;
    mesh.triangles = triangles;
    DecimateReport {
        triangles_before: before,
        triangles_after: mesh.triangles.len(),
        error,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::grid::GridGeometry;
    use crate::mesh::marching::extract_surface;
    use crate::mesh::mesh_stats::mesh_stats;
    use glam::Vec3;

    /// A marched sphere of radius 10 voxels in a 32³ grid, coloured by height.
    fn sphere() -> (TriangleMesh, f32) {
        let geom = GridGeometry {
            n: 32,
            min: Vec3::splat(-0.016),
            voxel: 0.001,
        };
        let mut occ = vec![0.0f32; geom.len()];
        for z in 0..32 {
            for y in 0..32 {
                for x in 0..32 {
                    let d = Vec3::new(x as f32, y as f32, z as f32) - Vec3::splat(15.5);
                    occ[geom.index(x, y, z)] = (10.0 - d.length() + 0.5).clamp(0.0, 1.0);
                }
            }
        }
        let mut m = extract_surface(&geom, &occ, 0.5);
        let colours = m
            .positions
            .iter()
            .map(|p| {
                if p.y > 0.0 {
                    [1.0, 0.0, 0.0]
                } else {
                    [0.0, 0.0, 1.0]
                }
            })
            .collect();
        m.colours = Some(colours);
        (m, geom.voxel)
    }

    #[test]
    fn keeps_a_closed_surface_closed_and_oriented() {
        let (mut m, voxel) = sphere();
        let full = mesh_stats(&m);
        assert!(full.watertight && full.oriented && full.components == 1);
        let r = decimate(
            &mut m,
            &DecimateSettings {
                keep: 0.25,
                max_error: voxel,
                colour_weight: voxel,
            },
        );
        let after = mesh_stats(&m);
        assert_eq!(r.triangles_after, m.triangles.len());
        assert!(
            r.triangles_after <= r.triangles_before / 3,
            "{} -> {}",
            r.triangles_before,
            r.triangles_after
        );
        assert!(after.watertight && after.oriented, "{after:?}");
        assert_eq!(after.components, 1);
        // The volume moves by little (a voxel-sized error on a 10-voxel sphere is a few %).
        let dv = (after.volume_cm3 - full.volume_cm3).abs() / full.volume_cm3;
        assert!(
            dv < 0.05,
            "volume {} -> {}",
            full.volume_cm3,
            after.volume_cm3
        );
        assert!(r.error <= voxel * 1.0001, "error {}", r.error);
        // Every vertex is used and colours follow their vertices.
        let colours = m.colours.as_ref().unwrap();
        assert_eq!(colours.len(), m.positions.len());
        let mut used = vec![false; m.positions.len()];
        for t in &m.triangles {
            for &i in t {
                used[i as usize] = true;
            }
        }
        assert!(used.iter().all(|&u| u));
        for (p, c) in m.positions.iter().zip(colours) {
            if p.y > 0.0 {
                assert_eq!(*c, [1.0, 0.0, 0.0]);
            }
        }
    }

    #[test]
    fn keep_one_is_the_identity() {
        let (mut m, voxel) = sphere();
        let copy = m.clone();
        let r = decimate(
            &mut m,
            &DecimateSettings {
                keep: 1.0,
                max_error: voxel,
                colour_weight: voxel,
            },
        );
        assert_eq!(r.triangles_after, r.triangles_before);
        assert_eq!(m, copy);
    }
}
