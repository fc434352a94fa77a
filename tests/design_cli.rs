//! `mia design` end to end through the binary: a small design on drawn pictures writes every
//! output, and bad input exits 1 with a message that names the file or the flag.

use crate::common;
use std::path::{Path, PathBuf};

/// The binary with no arguments yet.
fn mia() -> std::process::Command {
    common::mia_cmd(&[])
}

fn draw(dir: &Path) -> (PathBuf, PathBuf) {
    let (a, b) = dataset::demo::write_demo_pair(dir, 96).unwrap();
    (a, b)
}

#[test]
fn design_writes_every_output_and_resumes() {
    let tmp = tempfile::tempdir().unwrap();
    let (a, b) = draw(tmp.path());
    let out = tmp.path().join("out");
    let cfg = tmp.path().join("cfg.toml");
    std::fs::write(&cfg, "[output]\nstop_after = 30\n").unwrap();
    // Run outside the repository, so the design is made in the built-in scene.
    let o = mia()
        .current_dir(tmp.path())
        .args([
            "--quiet",
            "--threads",
            "2",
            "design",
            "--grid",
            "16",
            "--iters",
            "60",
            "--seed",
            "5",
        ])
        .arg("--front")
        .arg(&a)
        .arg("--mirror")
        .arg(&b)
        .arg("--out")
        .arg(&out)
        .arg("--config")
        .arg(&cfg)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert!(out.join("checkpoint").is_file() && !out.join("design.json").exists());
    // A resume with another optimisation setting is refused, naming it.
    let o = mia()
        .current_dir(tmp.path())
        .args(["design", "--resume"])
        .arg(&out)
        .args(["--grid", "16", "--iters", "61", "--seed", "5"])
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(1), "{err}");
    assert!(
        err.contains("differs from the checkpoint's in: iters"),
        "{err}"
    );
    assert!(!out.join("design.json").exists());
    // Resume: inputs, config and seed come from the checkpoint; stop_after is lifted, and the
    // mesh step's settings may change (it runs after the optimisation).
    std::fs::write(
        &cfg,
        "[output]\nstop_after = 0\n[mesh]\ntaubin_iterations = 4\n",
    )
    .unwrap();
    let o = mia()
        .current_dir(tmp.path())
        .args(["design", "--resume"])
        .arg(&out)
        .arg("--config")
        .arg(&cfg)
        .args([
            "--grid",
            "16",
            "--iters",
            "60",
            "--seed",
            "5",
            "--decimate",
            "0.5",
        ])
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let stdout = String::from_utf8_lossy(&o.stdout);
    assert!(stdout.contains("design-time IoU"), "{stdout}");
    for f in [
        "design.ply",
        "design.obj",
        "density.npy",
        "color.npy",
        "design.json",
        "preview_direct.png",
        "preview_mirror.png",
    ] {
        assert!(out.join(f).is_file(), "{f} missing");
    }
    let j: serde_json::Value =
        serde_json::from_slice(&std::fs::read(out.join("design.json")).unwrap()).unwrap();
    assert_eq!(j["grid"], 16);
    assert_eq!(j["seed"], 5);
    // Made in the built-in scene, the resumed design names no scene file (as the
    // uninterrupted run does), so `mia eval` finds its SL scale.
    assert!(j["scene"].is_null(), "scene {}", j["scene"]);
    assert_eq!(j["config"]["mesh"]["taubin_iterations"], 4);
    assert_eq!(j["mesh"]["watertight"], true);
    // Decimated to about half, still closed (the full mesh would be written with a warning).
    let d = &j["mesh"]["decimation"];
    let (before, after) = (
        d["triangles_before"].as_u64().unwrap(),
        d["triangles_after"].as_u64().unwrap(),
    );
    assert!(after < before && after as f64 >= 0.4 * before as f64, "{d}");
    assert_eq!(j["mesh"]["triangles"].as_u64().unwrap(), after);
}

#[test]
fn bad_input_exits_1_with_a_clear_message() {
    let tmp = tempfile::tempdir().unwrap();
    let (a, b) = draw(tmp.path());
    let corrupt = tmp.path().join("broken.png");
    std::fs::write(&corrupt, b"\x89PNG garbage").unwrap();
    let cases: Vec<(Vec<String>, &str)> = vec![
        (
            vec!["--front".into(), corrupt.display().to_string()],
            "broken.png",
        ),
        (vec!["--grid".into(), "8".into()], "16–512"),
        (vec!["--method".into(), "magic".into()], "--method `magic`"),
        (vec!["--decimate".into(), "0".into()], "mesh.decimate"),
        (
            vec!["--projection".into(), "fisheye".into()],
            "--projection `fisheye`",
        ),
    ];
    for (extra, needle) in cases {
        let mut cmd = mia();
        cmd.args(["--quiet", "design", "--out"])
            .arg(tmp.path().join("o"));
        if !extra.contains(&"--front".to_string()) {
            cmd.arg("--front").arg(&a);
        }
        cmd.arg("--mirror").arg(&b).args(&extra);
        let o = cmd.output().unwrap();
        assert_eq!(o.status.code(), Some(1), "{extra:?}");
        let err = String::from_utf8_lossy(&o.stderr);
        assert!(err.contains(needle), "{extra:?}: {err}");
        assert!(!err.contains("panicked"), "{err}");
    }
}
