//! The printed mesh keeps the voxel design (issue 11, point 1): `design.json` reports the
//! mesh's IoU per view at the nominal view beside the voxel IoU, the two stay within 0.02 on
//! the demo pair when the design views use the verifier's pixel grid, the extraction level
//! search never does worse than the plain level, and `mia design` warns when the mesh drifts.

use crate::common;

use optimizer::{run_design, DesignConfig};
use std::path::Path;

fn scene() -> scenes::Scene {
    let mut s = common::scene(scenes::Projection::Perspective);
    s.source = Some(common::scene_path());
    s
}

fn design_json(dir: &Path) -> serde_json::Value {
    serde_json::from_slice(&std::fs::read(dir.join("design.json")).unwrap()).unwrap()
}

#[test]
fn printed_mesh_iou_stays_within_0_02_of_the_voxel_design_on_the_demo_pair() {
    let tmp = tempfile::tempdir().unwrap();
    let (a, b) = dataset::demo::write_demo_pair(tmp.path(), 256).unwrap();
    let mut cfg = DesignConfig {
        grid: 64,
        seed: 3,
        ..Default::default()
    };
    // The verifier's pixel grid (the scene's 256² image), as a 128³ design has by default.
    cfg.render.width = 256;
    // The mesh's fidelity to the voxel design, without the plinth that rests it on the
    // table (on this pair a visible one, whose cost README, Printing, measures; the star
    // ends in points above the table, so `rest_floating` would grow it too), and without
    // the legs that carry it there by default (`legs_to_table`: thin struts, whose voxels
    // and smoothed surface differ by more than the strokes', mirror 0.945 vs 0.921).
    cfg.mesh.rest_on_table = false;
    cfg.mesh.rest_floating = false;
    cfg.mesh.legs_to_table = false;
    let out = tmp.path().join("out");
    let s = run_design(&scene(), &a, &b, &cfg, &out, false).unwrap();
    for v in 0..2 {
        assert!(
            (s.mesh_iou[v] - s.iou[v]).abs() <= 0.02,
            "view {v}: mesh IoU {:?} vs voxel IoU {:?}",
            s.mesh_iou,
            s.iou
        );
        assert!(s.mesh_iou[v] > 0.95, "mesh IoU {:?}", s.mesh_iou);
    }
    assert!(
        !s.warnings
            .iter()
            .any(|w| w.contains("differs from the voxel design")),
        "{:?}",
        s.warnings
    );
    let j = design_json(&out);
    let m = &j["design_metrics"]["mesh"];
    assert_eq!(m["image_size"], serde_json::json!([256, 256]));
    for (v, name) in ["direct", "mirror"].iter().enumerate() {
        assert!((m[name]["iou"].as_f64().unwrap() - s.mesh_iou[v] as f64).abs() < 1e-6);
        assert!((m[name]["voxel_iou"].as_f64().unwrap() - s.iou[v] as f64).abs() < 1e-6);
    }
    // The level search: the chosen level's trial is at least as good as the plain level's.
    let trials = j["mesh"]["iso_trials"].as_array().unwrap();
    assert_eq!(trials[0]["iso"].as_f64().unwrap() as f32, 0.5);
    assert!(trials.len() >= 2);
    let mean = |t: &serde_json::Value| {
        (t["iou"][0].as_f64().unwrap() + t["iou"][1].as_f64().unwrap()) / 2.0
    };
    let chosen = j["mesh"]["iso"].as_f64().unwrap();
    let best = trials
        .iter()
        .find(|t| (t["iso"].as_f64().unwrap() - chosen).abs() < 1e-6)
        .unwrap();
    assert!(mean(best) >= mean(&trials[0]));
    assert_eq!(j["mesh"]["components"], 1);
}

#[test]
fn a_mesh_that_drifts_from_the_design_is_warned_about() {
    let tmp = tempfile::tempdir().unwrap();
    let (a, b) = dataset::demo::write_demo_pair(tmp.path(), 128).unwrap();
    let mut cfg = DesignConfig {
        grid: 24,
        iters: 200,
        seed: 1,
        ..Default::default()
    };
    // Heavy smoothing at the plain level shrinks the surface well inside the design.
    cfg.mesh.iso_search = false;
    cfg.mesh.taubin_iterations = 400;
    cfg.mesh.taubin_mu = -0.5;
    let out = tmp.path().join("out");
    let s = run_design(&scene(), &a, &b, &cfg, &out, false).unwrap();
    let gap = (0..2)
        .map(|v| (s.mesh_iou[v] - s.iou[v]).abs())
        .fold(0.0f32, f32::max);
    assert!(gap > 0.02, "mesh {:?} voxel {:?}", s.mesh_iou, s.iou);
    assert!(
        s.warnings
            .iter()
            .any(|w| w.contains("differs from the voxel design")),
        "{:?}",
        s.warnings
    );
    let j = design_json(&out);
    assert_eq!(j["mesh"]["iso_trials"].as_array().unwrap().len(), 1);
}
