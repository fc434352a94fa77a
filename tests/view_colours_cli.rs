//! The printed colours come from the pictures of the views that see each vertex
//! (`[mesh] colour_from_views`, the default): measured on path-traced albedo at the nominal
//! view, the demo pair's CS is lower than with the optimised field's colours, and low in
//! absolute terms; the colour-edge refinement and the fill of unseen vertices lower it
//! further without moving the surface. And `design.json`'s robust-range sweep holds the
//! nominal view at its centre.

use crate::common;
use common::*;
use std::path::Path;
use std::process::Command;

fn mia() -> Command {
    Command::new(env!("CARGO_BIN_EXE_mia"))
}

fn run(cmd: &mut Command) -> Vec<u8> {
    let o = cmd.output().unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    o.stdout
}

/// Designs the demo pair at 32³ with `config`, renders the nominal view and returns
/// (`mia eval --json`, design.json).
fn design_and_eval(tmp: &Path, name: &str, config: &str) -> (serde_json::Value, serde_json::Value) {
    let (a, b) = dataset::demo::write_demo_pair(tmp, 128).unwrap();
    let cfg = tmp.join(format!("{name}.toml"));
    std::fs::write(&cfg, config).unwrap();
    let design = tmp.join(name);
    run(mia()
        .current_dir(root())
        .args([
            "--quiet", "design", "--grid", "32", "--iters", "300", "--config",
        ])
        .arg(&cfg)
        .arg("--front")
        .arg(&a)
        .arg("--mirror")
        .arg(&b)
        .arg("--out")
        .arg(&design));
    let renders = tmp.join(format!("{name}-renders"));
    run(mia()
        .current_dir(root())
        .arg("--quiet")
        .arg("render")
        .arg(design.join("design.ply"))
        .args(["--angles", "1", "--spp", "16", "--views", "direct,mirror"])
        .arg("--out")
        .arg(&renders));
    let eval = serde_json::from_slice(&run(mia()
        .current_dir(root())
        .args(["--quiet", "eval", "--json", "--design"])
        .arg(&design)
        .arg("--renders")
        .arg(&renders)))
    .unwrap();
    let dj = serde_json::from_slice(&std::fs::read(design.join("design.json")).unwrap()).unwrap();
    (eval, dj)
}

#[test]
fn colours_from_the_views_lower_the_path_traced_colour_error() {
    let tmp = tempfile::tempdir().unwrap();
    let (field, _) = design_and_eval(tmp.path(), "field", "[mesh]\ncolour_from_views = false\n");
    let (views, dj) = design_and_eval(tmp.path(), "views", "");
    let cs = |e: &serde_json::Value| e["cs"].as_f64().unwrap();
    assert!(
        cs(&views) < 0.8 * cs(&field) && cs(&views) < 0.03,
        "CS from the views {} vs from the field {}",
        cs(&views),
        cs(&field)
    );
    let counts = &dj["mesh"]["colour_from_views"];
    for k in ["direct_only", "mirror_only"] {
        assert!(counts[k].as_u64().unwrap() > 0, "{k}: {counts}");
    }
    // The shape is the same either way.
    let ss = |e: &serde_json::Value| e["ss"].as_f64().unwrap();
    assert!((ss(&views) - ss(&field)).abs() < 1e-3);

    // Before the colour-edge refinement and the fill of unseen vertices (session 8's
    // defaults): a higher CS, the same shape; the refined mesh stays closed.
    let (plain, plain_dj) = design_and_eval(
        tmp.path(),
        "plain",
        "[mesh]\ncolour_fill_unseen = false\ncolour_refine_levels = 0\n",
    );
    assert!(
        cs(&views) < 0.9 * cs(&plain),
        "CS refined and filled {} vs plain {}",
        cs(&views),
        cs(&plain)
    );
    assert!((ss(&views) - ss(&plain)).abs() < 2e-3);
    let passes = dj["mesh"]["colour_refine"].as_array().unwrap();
    assert!(!passes.is_empty() && passes[0]["split_edges"].as_u64().unwrap() > 0);
    assert!(plain_dj["mesh"]["colour_refine"]
        .as_array()
        .unwrap()
        .is_empty());
    assert!(
        dj["mesh"]["triangles"].as_u64().unwrap() > plain_dj["mesh"]["triangles"].as_u64().unwrap()
    );
    assert_eq!(dj["mesh"]["watertight"], true);

    // The robust-range sweep: 5 × 5 angles over the scene's range, the nominal view at its
    // centre with the same IoU design_metrics.mesh reports.
    let range = &dj["design_metrics"]["mesh"]["range"];
    let angles = range["angles"].as_array().unwrap();
    assert_eq!(angles.len(), 25);
    for (v, view) in ["direct", "mirror"].iter().enumerate() {
        let centre = angles[12]["iou"][v].as_f64().unwrap();
        let nominal = dj["design_metrics"]["mesh"][view]["iou"].as_f64().unwrap();
        assert!(
            (centre - nominal).abs() < 1e-6,
            "{view}: {centre} vs {nominal}"
        );
        let worst = range["worst_iou"][v].as_f64().unwrap();
        assert!(worst <= centre && worst > 0.0);
    }
    let share = range["robust_share"].as_f64().unwrap();
    assert!((0.0..=1.0).contains(&share));
}
