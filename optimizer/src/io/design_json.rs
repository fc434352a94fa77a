//! `design.json`: what a design run did, with what, and how well (the effective
//! configuration, inputs and their hashes, timings, loss log, PAC reports, design-time
//! metrics, mesh figures, the grid files' layout, warnings).

use crate::coarse::coarse_plan;
use crate::config::DesignConfig;
use crate::grid::GridGeometry;
use crate::mesh::PrintedMesh;
use crate::optimise::{run_end, OptimState};
use crate::targets::Target;
use scenes::Scene;
use serde::Serialize;
use std::path::Path;

/// Seconds spent in each step of a design.
#[derive(Debug, Clone, Copy, Default, Serialize, PartialEq)]
pub struct Timings {
    pub targets: f64,
    pub optimize: f64,
    /// The part of this run's `optimize` spent on the coarse grid (0 without a coarse stage,
    /// or when the run resumed past it); the rest ran on the design grid.
    pub optimize_coarse: f64,
    pub mesh: f64,
    pub total: f64,
}

/// Everything `design.json` reports.
pub struct DesignRecord<'a> {
    /// The effective configuration.
    pub cfg: &'a DesignConfig,
    /// The scene, with the design projection applied.
    pub scene: &'a Scene,
    pub front: &'a Path,
    pub mirror: &'a Path,
    pub front_sha: &'a str,
    pub mirror_sha: &'a str,
    pub render_size: (u32, u32),
    pub timings: Timings,
    pub peak_rss_bytes: u64,
    /// The optimiser's final state (none for the visual hull).
    pub state: Option<&'a OptimState>,
    pub targets: [&'a Target; 2],
    /// Design-time (IoU, colour error) of the printed solid and of the soft density.
    pub metrics: [(f32, f32); 2],
    pub soft_metrics: [(f32, f32); 2],
    /// The mesh step's record: extraction level, cavities, decimation, the mesh's IoU.
    pub printed: &'a PrintedMesh,
    pub geom: &'a GridGeometry,
    pub warnings: &'a [String],
}

/// The JSON document written to `design.json`.
pub fn design_json(r: &DesignRecord) -> serde_json::Value {
    let (cfg, scene, stats, geom) = (r.cfg, r.scene, &r.printed.stats, r.geom);
    let (metrics, soft_metrics, targets) = (&r.metrics, &r.soft_metrics, &r.targets);
    let (w, h) = r.render_size;
    let (log, pac) = match r.state {
        Some(s) => (
            serde_json::to_value(&s.log).unwrap(),
            serde_json::to_value(&s.pac).unwrap(),
        ),
        None => (serde_json::json!([]), serde_json::json!([])),
    };
    let view_json = |v: usize| {
        serde_json::json!({
            "iou": metrics[v].0,
            "color_error": metrics[v].1,
            "foreground_fraction": targets[v].foreground_fraction,
            "foreground_from": targets[v].foreground_from,
            "source_size": [targets[v].source_size.0, targets[v].source_size.1],
        })
    };
    let centre_angle = scenes::centre_angle(&scene.viewer);
    let printed = r.printed;
    let [ew, eh] = scene.viewer.image_size;
    let mesh_view = |v: usize| {
        serde_json::json!({
            "iou": printed.iou[v],
            "colour_error": printed.colour_error[v],
            "voxel_iou": metrics[v].0,
            "gap": printed.iou[v] - metrics[v].0,
        })
    };
    // Where the run ended before `iters` (`[schedule] skip_unused_colour_stage`).
    let colour_stage_skipped = r.state.and_then(|_| {
        let end = run_end(cfg, coarse_plan(cfg).map_or(0, |c| c.end));
        (end < cfg.iters).then(|| serde_json::json!({
            "from_iteration": end,
            "why": "the printed colours come from the pictures ([mesh] colour_from_views), so SCD's colour-only stage, which moves only the field's colours, was not run; its PAC passes were (the density is frozen in that stage), so the shape is the same; the field's colours, the previews and the design-time colour error are the joint stage's",
        }))
    });
    let mut doc = serde_json::json!({
        "method": cfg.method.name(),
        "seed": cfg.seed,
        "grid": cfg.grid,
        "iters": cfg.iters,
        "projection": scene.viewer.projection.to_string(),
        // Absolute, so that `mia eval` and `mia verify` find the files from any folder.
        "scene": scene.source.as_ref().map(|p| absolute(p)),
        "scene_name": scene.display_name(),
        "render_size": [w, h],
        "inputs": {
            "front": {"path": absolute(r.front), "sha256": r.front_sha},
            "mirror": {"path": absolute(r.mirror), "sha256": r.mirror_sha},
        },
        "config": cfg,
        "timings_s": r.timings,
        "peak_rss_bytes": r.peak_rss_bytes,
        "threads": rayon::current_num_threads(),
        "loss_log": log,
        "pac": pac,
        "design_metrics": {
            "angle": centre_angle,
            "rendered": "the solid occupancy > mesh.iso, opaque, with the exported colours",
            "direct": view_json(0),
            "mirror": view_json(1),
            "soft_density": {
                "direct": {"iou": soft_metrics[0].0, "color_error": soft_metrics[0].1},
                "mirror": {"iou": soft_metrics[1].0, "color_error": soft_metrics[1].1},
            },
            "mesh": {
                "rendered": "the printed mesh's tag masks at pixel centres (scenes::mesh_silhouette: mirror disk and blocked reflections included) and its albedo (scenes::mesh_albedo, the previews), at the scene's image size, targets loaded as mia eval loads them",
                "image_size": [ew, eh],
                "tolerance": cfg.mesh.fidelity_tolerance,
                "direct": mesh_view(0),
                "mirror": mesh_view(1),
                "range": printed.range,
            },
        },
        "mesh": {
            "vertices": stats.vertices,
            "triangles": stats.triangles,
            "components": stats.components,
            "watertight": stats.watertight,
            "oriented": stats.oriented,
            "volume_cm3": stats.volume_cm3,
            "filled_cavity_voxels": printed.filled_cavities,
            "iso": printed.iso,
            "iso_trials": printed.iso_trials,
            "unanchored_voxels_dropped": printed.dropped_voxels,
            "parts_dropped": printed.parts.dropped,
            "part_voxels_dropped": printed.parts.dropped_voxels,
            "parts_joined": printed.parts.joined,
            "joining": &printed.parts,
            "legs": &printed.legs,
            "rest_on_table": match (&printed.rest, printed.rest_skipped) {
                (Some(r), _) => serde_json::to_value(r).unwrap_or_default(),
                (None, Some(why)) => serde_json::json!({"skipped": why}),
                (None, None) => serde_json::Value::Null,
            },
            "colour_from_views": printed.view_colours.map(|c| serde_json::json!({
                "direct_only": c.direct_only,
                "mirror_only": c.mirror_only,
                "both": c.both,
                "unseen": c.unseen,
            })),
            "colour_refine": printed.colour_refine.iter().map(|p| serde_json::json!({
                "split_edges": p.split_edges,
                "triangles_after": p.triangles_after,
            })).collect::<Vec<_>>(),
            "decimation": printed.decimation.as_ref().map(|d| serde_json::json!({
                "keep": cfg.mesh.decimate,
                "triangles_before": d.triangles_before,
                "triangles_after": d.triangles_after,
                "max_deviation_m": d.error,
            })),
        },
        "grid_files": {
            "density.npy": "occupancy sigmoid(t1·logit − b) in [0, 1] at voxel centres, shape (N, N, N) indexed [z][y][x]; the mesh is its iso-surface at mesh.iso (the level chosen, see mesh.iso_trials)",
            "color.npy": "sRGB colour in [0, 1] (the printed field), shape (N, N, N, 3) indexed [z][y][x][channel]",
            "origin_m": geom.min.to_array(),
            "voxel_m": geom.voxel,
        },
        "stabilisers": {
            "pac": cfg.pac.enabled,
            "pwa": cfg.pwa.enabled,
            "ivp": cfg.ivp.enabled,
            "scd": cfg.scd.enabled,
        },
        "warnings": r.warnings,
    });
    doc["mesh"]["table_contact"] = serde_json::to_value(printed.table_contact).unwrap_or_default();
    doc["colour_stage_skipped"] = serde_json::to_value(colour_stage_skipped).unwrap_or_default();
    doc
}

/// `path` made absolute against the working folder (as given when that fails).
fn absolute(path: &std::path::Path) -> String {
    std::path::absolute(path)
        .unwrap_or_else(|_| path.to_path_buf())
        .display()
        .to_string()
}
