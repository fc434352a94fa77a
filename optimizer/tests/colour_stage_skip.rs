//! `[schedule] skip_unused_colour_stage`: when the printed colours come from the pictures, the
//! run ends where SCD's colour-only stage would begin, runs that stage's PAC passes, and
//! prints the same mesh, byte for byte, as the run that optimises the field's colours to the
//! end; with the field's colours printed, the stage runs.

use crate::common;

use optimizer::{run_design, DesignConfig};
use std::path::Path;

fn scene() -> scenes::Scene {
    let mut s = common::scene(scenes::Projection::Perspective);
    s.source = Some(common::scene_path());
    s
}

fn read(dir: &Path, file: &str) -> Vec<u8> {
    std::fs::read(dir.join(file)).unwrap()
}

fn design_json(dir: &Path) -> serde_json::Value {
    serde_json::from_slice(&read(dir, "design.json")).unwrap()
}

#[test]
fn skipping_the_colour_stage_prints_the_same_mesh() {
    let tmp = tempfile::tempdir().unwrap();
    let (a, b) = dataset::demo::write_demo_pair(tmp.path(), 128).unwrap();
    let mut cfg = DesignConfig {
        grid: 32,
        iters: 60,
        seed: 3,
        ..Default::default()
    };
    cfg.mesh.rest_on_table = false;
    // PAC every 6 iterations from 60% of the run: three of its passes (after iterations 47,
    // 53 and 59) fall in the colour stage (from iteration 42, 70% of 60).
    cfg.pac.every = 6;
    let skip_dir = tmp.path().join("skip");
    let skipped = run_design(&scene(), &a, &b, &cfg, &skip_dir, false).unwrap();
    let mut full_cfg = cfg.clone();
    full_cfg.schedule.skip_unused_colour_stage = false;
    let full_dir = tmp.path().join("full");
    let full = run_design(&scene(), &a, &b, &full_cfg, &full_dir, false).unwrap();

    // The same shape and printed colours.
    for file in ["density.npy", "design.ply", "design.obj"] {
        assert!(
            read(&skip_dir, file) == read(&full_dir, file),
            "{file} differs"
        );
    }
    assert_eq!(skipped.mesh_iou, full.mesh_iou);
    assert_eq!(skipped.mesh_colour_error, full.mesh_colour_error);
    // The field's colours are the joint stage's: the stage was skipped.
    assert!(read(&skip_dir, "color.npy") != read(&full_dir, "color.npy"));

    let (js, jf) = (design_json(&skip_dir), design_json(&full_dir));
    assert_eq!(js["colour_stage_skipped"]["from_iteration"], 42);
    assert!(jf["colour_stage_skipped"].is_null());
    // The colour stage's PAC passes ran in both, with the same results.
    let pac_iters = |j: &serde_json::Value| -> Vec<u64> {
        j["pac"]
            .as_array()
            .unwrap()
            .iter()
            .map(|r| r["iter"].as_u64().unwrap())
            .collect()
    };
    assert!(
        pac_iters(&js).iter().filter(|&&it| it >= 42).count() >= 3,
        "{:?}",
        pac_iters(&js)
    );
    assert_eq!(js["pac"], jf["pac"]);
    // The loss log of the skipped run ends before the colour stage.
    let last_logged = |j: &serde_json::Value| {
        j["loss_log"].as_array().unwrap().last().unwrap()["iter"]
            .as_u64()
            .unwrap()
    };
    assert!(last_logged(&js) < 42);
    assert_eq!(last_logged(&jf), 59);

    // With the field's colours printed, the colour stage is part of the product and runs.
    let mut field_cfg = cfg.clone();
    field_cfg.mesh.colour_from_views = false;
    let field_dir = tmp.path().join("field");
    run_design(&scene(), &a, &b, &field_cfg, &field_dir, false).unwrap();
    assert!(design_json(&field_dir)["colour_stage_skipped"].is_null());
    assert!(read(&field_dir, "color.npy") == read(&full_dir, "color.npy"));
}
