//! The mesh keeps the design: the printed surface's silhouettes, measured with the
//! verifier's image model, and the iso level chosen so they stay as wide as designed.
//!
//! Why the iso level moves: the optimizer's emission–absorption renderer sees a soft
//! boundary. A ray grazing the low-occupancy voxels around a stroke still accumulates
//! opacity, so the designed silhouette is wider than the occupancy-0.5 surface, and Taubin
//! smoothing thins strokes further. Measured at 64³ on five generated pairs (one per
//! category), the mesh at iso 0.5 covered 1–4% fewer target pixels than the voxel design.
//! So the mesh is extracted at the lowest of a few iso levels at or below `mesh.iso` that
//! best keeps the nominal-view silhouettes of both views, after smoothing, measured the way
//! `mia eval` measures the path-traced mesh (scene image size, the same target framing, the
//! tag masks by [`scenes::mesh_silhouette`]). Lowering the level only grows the parts that
//! exist at `mesh.iso` (hysteresis): voxels above the lower level that are not
//! face-connected to a voxel above `mesh.iso` are emptied, so no new floating part appears.

use super::components::{fill_cavities, label_components_with};
use super::config::MeshConfig;
use super::join::{join_parts, JoinReport, JoinSettings};
use super::legs::{add_legs, LegReport, LegSettings};
use super::marching::extract_surface;
use super::smoothing::taubin;
use crate::grid::GridGeometry;
use crate::render::design_views;
use crate::targets::Target;
use rayon::prelude::*;
use scenes::{mesh_silhouette, Scene, TriangleMesh, ViewKind, ViewerAngle};
use serde::Serialize;

/// The mesh IoU of the direct and mirror views at one viewer angle, against targets loaded
/// at the scene's image size.
pub fn mesh_iou(
    scene: &Scene,
    mesh: &TriangleMesh,
    angle: &ViewerAngle,
    targets: [&Target; 2],
) -> [f32; 2] {
    [ViewKind::Direct, ViewKind::Mirror].map(|kind| {
        let t = targets[(kind == ViewKind::Mirror) as usize];
        let seen = mesh_silhouette(scene, mesh, angle, kind, t.width, t.height);
        metrics::shape_score(&seen, &metrics::mask_above(&t.mask, 0.5)) as f32
    })
}

/// One tried iso level.
#[derive(Debug, Clone, Serialize, PartialEq)]
pub struct IsoTrial {
    pub iso: f32,
    /// Mesh IoU, direct then mirror, at the nominal angle.
    pub iou: [f32; 2],
}

/// The mesh of an occupancy field and how its iso level was chosen.
pub struct FittedMesh {
    pub mesh: TriangleMesh,
    pub iso: f32,
    /// Empty voxels in sealed cavities that were filled (see [`fill_cavities`]).
    pub filled_cavity_voxels: usize,
    /// Voxels above the chosen level dropped because they do not touch the design's parts.
    pub dropped_voxels: usize,
    /// What `[mesh] single_part` did: parts joined by struts or dropped (`mesh/join.rs`).
    pub parts: JoinReport,
    /// What `[mesh] legs` did, when it ran.
    pub legs: Option<LegReport>,
    pub trials: Vec<IsoTrial>,
}

/// Empties the voxels above `low` that are not face-connected to a voxel above `high`;
/// returns how many.
pub fn keep_grown_parts(geom: &GridGeometry, occupancy: &mut [f32], high: f32, low: f32) -> usize {
    if low >= high {
        return 0;
    }
    let above: Vec<bool> = occupancy.iter().map(|&o| o > low).collect();
    let (labels, sizes) = label_components_with(geom, &above, false);
    let mut anchored = vec![false; sizes.len()];
    for (i, &l) in labels.iter().enumerate() {
        if l > 0 && occupancy[i] > high {
            anchored[l as usize] = true;
        }
    }
    let mut dropped = 0;
    for (i, &l) in labels.iter().enumerate() {
        if l > 0 && !anchored[l as usize] {
            occupancy[i] = 0.0;
            dropped += 1;
        }
    }
    dropped
}

/// Empties every face-connected part of the voxels above `level` but the largest; returns
/// the parts dropped and their voxels. The extraction's hysteresis ([`keep_grown_parts`])
/// then grows only the kept part at lower levels.
pub fn keep_largest_part(geom: &GridGeometry, occupancy: &mut [f32], level: f32) -> (usize, usize) {
    let above: Vec<bool> = occupancy.iter().map(|&o| o > level).collect();
    let (labels, sizes) = label_components_with(geom, &above, false);
    if sizes.len() <= 2 {
        return (0, 0);
    }
    let largest = (1..sizes.len()).max_by_key(|&l| sizes[l]).unwrap_or(1) as u32;
    let mut dropped_voxels = 0;
    for (i, &l) in labels.iter().enumerate() {
        if l > 0 && l != largest {
            occupancy[i] = 0.0;
            dropped_voxels += 1;
        }
    }
    (sizes.len() - 2, dropped_voxels)
}

/// Surface of `occupancy` at `iso` (hysteresis towards `cfg.iso`, cavities filled), smoothed.
/// `occupancy` is changed as the mesh needs (cavities filled, unanchored voxels emptied).
fn surface_at(
    geom: &GridGeometry,
    occupancy: &mut [f32],
    cfg: &MeshConfig,
    iso: f32,
) -> (TriangleMesh, usize, usize) {
    let dropped = keep_grown_parts(geom, occupancy, cfg.iso, iso);
    let filled = fill_cavities(geom, occupancy, iso);
    let mut mesh = extract_surface(geom, occupancy, iso);
    taubin(
        &mut mesh,
        cfg.taubin_iterations,
        cfg.taubin_lambda,
        cfg.taubin_mu,
    );
    (mesh, filled, dropped)
}

/// The layer legs stand on when they go down to the table (`[mesh] legs_to_table`): the
/// grid's bottom, when it lies on the table top.
pub(super) fn legs_floor(cfg: &MeshConfig, scene: &Scene, geom: &GridGeometry) -> Option<usize> {
    let top = super::rest::table_under(scene, geom).ok()?;
    (cfg.legs && cfg.legs_to_table && (geom.min.y - top).abs() < 0.5 * geom.voxel).then_some(0)
}

/// The iso levels tried: `cfg.iso` and, with the search on, every `iso_step` below it down
/// to `iso_lowest`.
pub fn iso_levels(cfg: &MeshConfig) -> Vec<f32> {
    let mut levels = vec![cfg.iso];
    if cfg.iso_search && cfg.iso_step > 0.0 {
        let mut k = 1;
        loop {
            let l = cfg.iso - k as f32 * cfg.iso_step;
            if l < cfg.iso_lowest - 1e-6 || l <= 0.0 {
                break;
            }
            levels.push(l);
            k += 1;
        }
    }
    levels
}

/// Extracts the mesh at the iso level (of [`iso_levels`]) whose smoothed surface has the
/// highest mean nominal-view IoU of the two views; ties keep the higher level. `occupancy`
/// ends as the chosen mesh needs it. An empty mesh at every level gives an empty mesh.
pub fn fit_mesh(
    geom: &GridGeometry,
    occupancy: &mut Vec<f32>,
    cfg: &MeshConfig,
    scene: &Scene,
    nominal: &ViewerAngle,
    targets: [&Target; 2],
) -> FittedMesh {
    let t0 = std::time::Instant::now();
    let mut trials = Vec::new();
    // Each design view at its target's size, as `mia eval` measures it.
    let views = {
        let [a, b] = targets;
        [
            design_views(scene, nominal, a.width, a.height)[0],
            design_views(scene, nominal, b.width, b.height)[1],
        ]
    };
    let parts = if !cfg.single_part {
        JoinReport::default()
    } else if cfg.join_parts {
        let set = JoinSettings {
            level: cfg.iso,
            diameter_voxels: cfg.join_strut_mm * 1e-3 / geom.voxel,
            step_cost_px: cfg.join_step_cost_px,
        };
        join_parts(geom, occupancy, &views, targets, &set)
    } else {
        let (dropped, dropped_voxels) = keep_largest_part(geom, occupancy, cfg.iso);
        JoinReport {
            parts: dropped + 1,
            dropped,
            dropped_voxels,
            ..JoinReport::default()
        }
    };
    let legs = cfg.legs.then(|| {
        let voxels = |mm: f32| mm * 1e-3 / geom.voxel;
        let set = LegSettings {
            level: cfg.iso,
            band_layers: voxels(cfg.rest_band_mm).ceil().max(1.0) as usize,
            margin_voxels: f64::from(voxels(cfg.rest_margin_mm)),
            diameter_voxels: voxels(cfg.join_strut_mm),
            step_cost_px: cfg.join_step_cost_px,
            max_legs: cfg.legs_max,
            floor: legs_floor(cfg, scene, geom),
        };
        add_legs(geom, occupancy, &views, targets, &set)
    });
    let t0 = crate::phases::lap(crate::phases::Phase::MeshParts, t0);
    // The best level so far: its score, level, mesh, cavity and dropped voxels, occupancy.
    let mut best: Option<(f32, f32, TriangleMesh, usize, usize, Vec<f32>)> = None;
    // The levels are independent: as many at once as there are threads (so memory stays
    // bounded), taken in level order so the first best level wins as before.
    let levels = iso_levels(cfg);
    for chunk in levels.chunks(rayon::current_num_threads().max(1)) {
        let tried: Vec<_> = chunk
            .par_iter()
            .map(|&iso| {
                let mut occ = occupancy.clone();
                let (mesh, filled, dropped) = surface_at(geom, &mut occ, cfg, iso);
                let iou =
                    (!mesh.triangles.is_empty()).then(|| mesh_iou(scene, &mesh, nominal, targets));
                (iso, mesh, filled, dropped, iou, occ)
            })
            .collect();
        for (iso, mesh, filled, dropped, iou, occ) in tried {
            let Some(iou) = iou else {
                continue;
            };
            trials.push(IsoTrial { iso, iou });
            let score = 0.5 * (iou[0] + iou[1]);
            if best.as_ref().is_none_or(|b| score > b.0) {
                best = Some((score, iso, mesh, filled, dropped, occ));
            }
        }
    }
    crate::phases::lap(crate::phases::Phase::MeshFit, t0);
    let (iso, mesh, filled_cavity_voxels, dropped_voxels) = match best {
        Some((_, iso, mesh, filled, dropped, occ)) => {
            *occupancy = occ;
            (iso, mesh, filled, dropped)
        }
        None => (cfg.iso, TriangleMesh::default(), 0, 0),
    };
    FittedMesh {
        mesh,
        iso,
        filled_cavity_voxels,
        dropped_voxels,
        parts,
        legs,
        trials,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::path::Path;

    fn geom(n: usize) -> GridGeometry {
        let scene = Scene::parse(
            include_str!("../../../scenes/desk_mirror.toml"),
            Path::new("desk_mirror.toml"),
        )
        .unwrap();
        GridGeometry::new(&scene, n)
    }

    #[test]
    fn only_the_largest_face_connected_part_is_kept() {
        let g = geom(8);
        let mut occ = vec![0.0f32; g.len()];
        let set = |occ: &mut Vec<f32>, x: usize, y: usize, z: usize, v: f32| {
            occ[(z * g.n + y) * g.n + x] = v;
        };
        // A 2×2×2 body, a one-voxel part touching it only along an edge (a separate part at
        // face connectivity) and a faint voxel below the level beside the small part.
        for (x, y, z) in [(1, 1, 1), (2, 1, 1), (1, 2, 1), (2, 2, 1)] {
            set(&mut occ, x, y, z, 0.9);
            set(&mut occ, x, y, z + 1, 0.9);
        }
        set(&mut occ, 3, 3, 1, 0.8);
        set(&mut occ, 4, 3, 1, 0.3);
        let before = occ.clone();
        assert_eq!(keep_largest_part(&g, &mut occ, 0.5), (1, 1));
        assert_eq!(occ[(g.n + 3) * g.n + 3], 0.0, "the small part is emptied");
        let changed = occ.iter().zip(&before).filter(|(a, b)| a != b).count();
        assert_eq!(
            changed, 1,
            "the body and voxels below the level are left alone"
        );
        // Hysteresis then grows nothing from the faint voxel: it touches no kept part.
        assert_eq!(keep_grown_parts(&g, &mut occ, 0.5, 0.2), 1);
        // One part: nothing to do.
        assert_eq!(keep_largest_part(&g, &mut occ, 0.5), (0, 0));
    }
}
