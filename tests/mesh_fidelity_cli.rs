//! What `mia design` reports as the printed mesh's IoU is what the path tracer then measures:
//! `design.json`'s `design_metrics.mesh` against `mia render --angles 1` (the nominal view)
//! and `mia eval`, per view, within 0.01.

use crate::common;
use common::*;
use std::process::Command;

fn mia() -> Command {
    Command::new(env!("CARGO_BIN_EXE_mia"))
}

fn run(cmd: &mut Command) -> Vec<u8> {
    let o = cmd.output().unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    o.stdout
}

#[test]
fn design_time_mesh_iou_is_the_path_traced_ss_at_the_nominal_view() {
    let tmp = tempfile::tempdir().unwrap();
    let (a, b) = dataset::demo::write_demo_pair(tmp.path(), 128).unwrap();
    let design = tmp.path().join("design");
    run(mia()
        .current_dir(root())
        .args(["--quiet", "design", "--grid", "32", "--iters", "300"])
        .arg("--front")
        .arg(&a)
        .arg("--mirror")
        .arg(&b)
        .arg("--out")
        .arg(&design));
    let renders = tmp.path().join("renders");
    run(mia()
        .current_dir(root())
        .arg("--quiet")
        .arg("render")
        .arg(design.join("design.ply"))
        .args(["--angles", "1", "--spp", "16", "--views", "direct,mirror"])
        .arg("--out")
        .arg(&renders));
    let eval: serde_json::Value = serde_json::from_slice(&run(mia()
        .current_dir(root())
        .args(["--quiet", "eval", "--json", "--design"])
        .arg(&design)
        .arg("--renders")
        .arg(&renders)))
    .unwrap();
    let dj: serde_json::Value =
        serde_json::from_slice(&std::fs::read(design.join("design.json")).unwrap()).unwrap();
    for view in ["direct", "mirror"] {
        let traced = eval["per_view"][view]["ss"].as_f64().unwrap();
        let predicted = dj["design_metrics"]["mesh"][view]["iou"].as_f64().unwrap();
        assert!(
            (traced - predicted).abs() < 0.01,
            "{view}: path-traced SS {traced} vs design.json's mesh IoU {predicted}"
        );
    }
}
