//! `mia export` against real consumers: PrusaSlicer (Debian `prusa-slicer`, headless) reads the
//! 3MF and OBJ exports at the design's size in millimetres, as one manifold part, slices them,
//! and with `--filaments 2` and a two-extruder printer the G-code changes tools; lib3mf (the
//! 3MF Consortium's library, PyPI `lib3mf` in `.venv`, installed by scripts/setup) reads the
//! colours back; `mia export --verify` path-traces the design and the painted export side by
//! side. Each consumer that cannot start is skipped with the reason printed.
//! `mia design` of a design in several parts fails (exit 1, `printable: false`) unless
//! `--allow-parts`.
//! Added time: about 40–50 s on 2 cores (a 32³ design, three `--info` runs, one slice, two
//! small renders), and about 10 s for two 24³ designs of 200 iterations.

use crate::common;
use common::*;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn mia() -> Command {
    Command::new(env!("CARGO_BIN_EXE_mia"))
}

fn ok(o: Output, what: &str) -> String {
    assert!(
        o.status.success(),
        "{what} failed: {}\n{}",
        String::from_utf8_lossy(&o.stderr),
        String::from_utf8_lossy(&o.stdout)
    );
    String::from_utf8_lossy(&o.stdout).into_owned()
}

/// `key = value` lines of `prusa-slicer --info`.
fn info(file: &Path) -> std::collections::HashMap<String, String> {
    let o = Command::new("prusa-slicer")
        .arg("--info")
        .arg(file)
        .output()
        .unwrap();
    ok(o, "prusa-slicer --info")
        .lines()
        .filter_map(|l| {
            let (k, v) = l.split_once('=')?;
            Some((k.trim().to_string(), v.trim().to_string()))
        })
        .collect()
}

fn prusa_slicer_runs() -> bool {
    match Command::new("prusa-slicer").arg("--help").output() {
        Ok(o) if o.status.success() => true,
        Ok(o) => {
            eprintln!(
                "skipping the PrusaSlicer checks: `prusa-slicer --help` exited {}",
                o.status
            );
            false
        }
        Err(e) => {
            eprintln!("skipping the PrusaSlicer checks: prusa-slicer cannot start: {e}");
            false
        }
    }
}

fn lib3mf_python() -> Option<PathBuf> {
    let python = root().join(".venv/bin/python");
    match Command::new(&python).args(["-c", "import lib3mf"]).output() {
        Ok(o) if o.status.success() => Some(python),
        Ok(o) => {
            eprintln!(
                "skipping the lib3mf checks: {} cannot import lib3mf: {}",
                python.display(),
                String::from_utf8_lossy(&o.stderr).trim()
            );
            None
        }
        Err(e) => {
            eprintln!(
                "skipping the lib3mf checks: {} cannot start: {e}",
                python.display()
            );
            None
        }
    }
}

#[test]
fn exports_reach_prusaslicer_and_lib3mf_at_size_standing_in_colour() {
    let tmp = tempfile::tempdir().unwrap();
    let (a, b) = dataset::demo::write_demo_pair(tmp.path(), 96).unwrap();
    let dir = tmp.path().join("design");
    let o = mia()
        .current_dir(root())
        .args(["--threads", "2", "design", "--grid", "32", "--iters", "300"])
        .arg("--rest-on-table")
        .arg("--front")
        .arg(&a)
        .arg("--mirror")
        .arg(&b)
        .arg("--out")
        .arg(&dir)
        .output()
        .unwrap();
    let stdout = ok(o, "mia design");
    // `mia design` writes the print file itself.
    let three_mf = dir.join("print/design.3mf");
    assert!(three_mf.is_file(), "no print/design.3mf: {stdout}");
    let obj = dir.join("print/design.obj");
    ok(
        mia()
            .arg("export")
            .arg(&dir)
            .arg("--out")
            .arg(&obj)
            .output()
            .unwrap(),
        "mia export --out design.obj",
    );
    let k2 = dir.join("print/k2.3mf");
    ok(
        mia()
            .arg("export")
            .arg(&dir)
            .args(["--filaments", "2", "--out"])
            .arg(&k2)
            .output()
            .unwrap(),
        "mia export --filaments 2",
    );
    let record = json(&dir.join("design.json"));
    let exports = &record["print"]["exports"];
    let full = &exports["print/design.3mf"];
    assert_eq!(full["units"], "mm", "{full}");
    let palette: Vec<String> = exports["print/k2.3mf"]["filaments"]["palette"]
        .as_array()
        .unwrap()
        .iter()
        .map(|c| c.as_str().unwrap().to_string())
        .collect();
    assert_eq!(palette.len(), 2);

    // The design's own size, from the scene-coordinate mesh: metres, y up → mm, z up (a flat
    // foot, when the export needs one, keeps the height).
    let mesh = scenes::read_mesh(&dir.join("design.ply")).unwrap();
    let (lo, hi) = mesh.bounds().unwrap();
    let expected = [
        1000.0 * (hi.x - lo.x) as f64,
        1000.0 * (hi.z - lo.z) as f64,
        1000.0 * (hi.y - lo.y) as f64,
    ];
    assert!(full["stand"]["stands"].as_bool().unwrap(), "{full}");
    assert_eq!(full["stand"]["parts"], 1);
    assert_eq!(record["print"]["printable"], true);
    // The design rests on the scene's table: its lowest point is the table top.
    let rest = &record["mesh"]["rest_on_table"];
    let top = rest["table_top_m"].as_f64().unwrap();
    assert!(
        (lo.y as f64 - top).abs() < 1e-6 && rest["clearance_m"] == 0.0,
        "lowest point {} m, table top {top} m: {rest}",
        lo.y
    );

    if prusa_slicer_runs() {
        for file in [&three_mf, &obj, &k2] {
            let i = info(file);
            for (k, key) in ["size_x", "size_y", "size_z"].iter().enumerate() {
                let v: f64 = i[*key].parse().unwrap();
                assert!(
                    (v / expected[k] - 1.0).abs() < 0.01,
                    "{}: {key} = {v} mm, the design is {:.2} mm",
                    file.display(),
                    expected[k]
                );
            }
            let min_z: f64 = i["min_z"].parse().unwrap();
            assert!(min_z.abs() < 1e-3, "standing on the bed: min_z {min_z}");
            assert_eq!(i["manifold"], "yes", "{}", file.display());
            assert_eq!(i["number_of_parts"], "1", "{}", file.display());
        }
        // Slice the painted export for a two-extruder printer: the G-code changes tools.
        let gcode = tmp.path().join("k2.gcode");
        let o = Command::new("prusa-slicer")
            .arg("--export-gcode")
            .arg("--load")
            .arg(root().join("tests/fixtures/prusa/two_extruders.ini"))
            .arg(&k2)
            .arg("--output")
            .arg(&gcode)
            .output()
            .unwrap();
        ok(o, "prusa-slicer --export-gcode");
        let text = std::fs::read_to_string(&gcode).unwrap();
        let tool = |t: &str| text.lines().filter(|l| l.trim() == t).count();
        assert!(
            text.lines().any(|l| l.starts_with("G1 ")),
            "G-code has moves"
        );
        assert!(
            tool("T0") > 0 && tool("T1") > 0,
            "both extruders used: T0 ×{}, T1 ×{}",
            tool("T0"),
            tool("T1")
        );
    }

    if let Some(python) = lib3mf_python() {
        let read = |file: &Path| -> serde_json::Value {
            let o = Command::new(&python)
                .arg(root().join("scripts/check_3mf.py"))
                .arg(file)
                .output()
                .unwrap();
            serde_json::from_str(&ok(o, "check_3mf.py")).unwrap()
        };
        let f = read(&three_mf);
        assert_eq!(f["unit"], "millimeter");
        assert_eq!(
            f["triangles"].as_u64().unwrap() as usize,
            mesh.triangles.len()
        );
        assert_eq!(f["coloured_corners"], 3 * mesh.triangles.len() as u64);
        // The corners' mean colour as lib3mf reads it is the design's, to 8-bit rounding.
        let colours = mesh.colours.as_ref().unwrap();
        let mut mean = [0.0f64; 3];
        for t in &mesh.triangles {
            for &v in t {
                for c in 0..3 {
                    mean[c] += colours[v as usize][c] as f64;
                }
            }
        }
        for c in 0..3 {
            let ours = mean[c] / (3 * mesh.triangles.len()) as f64;
            let theirs = f["mean_colour"][c].as_f64().unwrap();
            assert!(
                (ours - theirs).abs() < 1.0 / 255.0,
                "channel {c}: {ours} vs {theirs}"
            );
        }
        assert!(
            f["colours"].as_object().unwrap().len() > 2,
            "a full colour field"
        );
        let key = f["metadata"]
            .as_object()
            .unwrap()
            .iter()
            .find(|(k, _)| k.ends_with(":export"))
            .map(|(_, v)| v.as_str().unwrap().to_string())
            .expect("mia:export metadata");
        assert!(key.starts_with("mia-export units=mm"), "{key}");
        // The painted export uses exactly the two filament colours.
        let p = read(&k2);
        let mut used: Vec<String> = p["colours"].as_object().unwrap().keys().cloned().collect();
        used.sort();
        let mut want = palette.clone();
        want.sort();
        assert_eq!(used, want);
    }

    // Verify what will be printed: the design and the painted export, path-traced side by
    // side (small renders: this checks the path, not the quality).
    let o = mia()
        .arg("export")
        .arg(&dir)
        .args(["--filaments", "2", "--out"])
        .arg(&k2)
        .args([
            "--verify", "--angles", "1", "--spp", "4", "--size", "64", "--json",
        ])
        .output()
        .unwrap();
    let v: serde_json::Value = serde_json::from_str(&ok(o, "mia export --verify")).unwrap();
    let (d, e) = (&v["verify"]["design"], &v["verify"]["export"]);
    let (dss, ess) = (d["ss"].as_f64().unwrap(), e["ss"].as_f64().unwrap());
    assert!(ess > 0.5 && (dss - ess).abs() < 0.05, "SS {dss} → {ess}");
    let (dcs, ecs) = (d["cs"].as_f64().unwrap(), e["cs"].as_f64().unwrap());
    assert!(
        dcs != ecs,
        "the quantised colours are rendered: CS {dcs} → {ecs}"
    );
    let j = json(&dir.join("design.json"));
    assert_eq!(
        j["print"]["exports"]["print/k2.3mf"]["verify"]["export"]["cs"],
        e["cs"]
    );
    // The print, placed back in the scene by its frame, rests on the table and prints.
    let p = &v["verify"]["export_print"];
    assert_eq!(p["printable"], true, "{p}");
    assert!(p["table_clearance_mm"].as_f64().unwrap().abs() < 0.5, "{p}");
}

/// A target of two discs side by side: designed without PAC, which would keep the best part
/// only, the pair gives separate blocks.
fn two_discs(path: &Path) {
    let img = image::RgbaImage::from_fn(96, 96, |x, y| {
        let d = |cx: f32| ((x as f32 - cx).powi(2) + (y as f32 - 48.0).powi(2)).sqrt();
        if d(24.0) < 14.0 || d(72.0) < 14.0 {
            image::Rgba([200, 40, 40, 255])
        } else {
            image::Rgba([0, 0, 0, 0])
        }
    });
    img.save(path).unwrap();
}

#[test]
fn a_design_of_several_parts_prints_as_one_joined_or_trimmed_unless_parts_are_allowed() {
    let tmp = tempfile::tempdir().unwrap();
    let a = tmp.path().join("a.png");
    two_discs(&a);
    // The design region keeps its lower margin here: without PAC, at 24³ the layer on the
    // table (in the region by default, `[field] region_to_floor`) grows specks of one or two
    // voxels that would be dropped or kept beside the discs and blur what this test counts.
    let region = tmp.path().join("region.toml");
    std::fs::write(&region, "[field]\nregion_to_floor = false\n").unwrap();
    let design = |out: &Path, extra: &[&str]| {
        mia()
            .current_dir(root())
            .args(["--threads", "2", "--quiet", "design", "--no-pac"])
            .args(["--grid", "24", "--iters", "200", "--front"])
            .arg(&a)
            .arg("--mirror")
            .arg(&a)
            .arg("--out")
            .arg(out)
            .args(extra)
            .output()
            .unwrap()
    };
    // By default ([mesh] single_part, join_parts) a strut joins the second disc, which shows
    // more of the pictures than the strut spoils, and the warning says so.
    let one = tmp.path().join("one");
    let o = design(&one, &["--config", p(&region)]);
    let err = String::from_utf8_lossy(&o.stderr).into_owned();
    ok(o, "mia design");
    assert!(
        err.contains("joined 1 separate part") && err.contains("--allow-parts"),
        "{err}"
    );
    let j = json(&one.join("design.json"));
    let m = &j["mesh"];
    assert_eq!(
        (m["parts_joined"].as_u64(), m["parts_dropped"].as_u64()),
        (Some(1), Some(0)),
        "{m}"
    );
    let d = &m["joining"]["decisions"][0];
    assert!(
        d["strut_cost_px"].as_f64().unwrap() < d["value_px"].as_f64().unwrap(),
        "{d}"
    );
    assert_eq!(m["components"], 1);
    assert_eq!(j["print"]["printable"], true, "{}", j["print"]);
    assert!(one.join("print/design.3mf").is_file());
    // Without joining, the largest part is kept.
    let cfg = tmp.path().join("nojoin.toml");
    std::fs::write(
        &cfg,
        "[field]\nregion_to_floor = false\n[mesh]\njoin_parts = false\n",
    )
    .unwrap();
    let trimmed = tmp.path().join("trimmed");
    let o = design(&trimmed, &["--config", p(&cfg)]);
    let err = String::from_utf8_lossy(&o.stderr).into_owned();
    ok(o, "mia design, join_parts = false");
    assert!(err.contains("dropped 1 separate part"), "{err}");
    let j = json(&trimmed.join("design.json"));
    assert_eq!(j["mesh"]["parts_dropped"], 1, "{}", j["mesh"]);
    assert_eq!(j["mesh"]["components"], 1);
    assert_eq!(j["print"]["printable"], true, "{}", j["print"]);
    // Allowed, both parts stay and print.
    let dir = tmp.path().join("parts");
    let o = design(&dir, &["--allow-parts", "--config", p(&region)]);
    ok(o, "mia design --allow-parts");
    assert!(dir.join("print/design.3mf").is_file());
    let j = json(&dir.join("design.json"));
    assert_eq!(j["print"]["printable"], true);
    assert_eq!(j["mesh"]["parts_dropped"], 0);
    assert!(
        j["print"]["exports"]["print/design.3mf"]["stand"]["parts"]
            .as_u64()
            .unwrap()
            > 1
    );
    // The export's own check still refuses several parts unless they are allowed.
    let o = mia()
        .current_dir(root())
        .args(["--quiet", "export"])
        .arg(&dir)
        .arg("--out")
        .arg(tmp.path().join("again.3mf"))
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(1), "{err}");
    assert!(
        err.contains("separate parts") && err.contains("--allow-parts"),
        "{err}"
    );
    assert!(!tmp.path().join("again.3mf").exists());
}

#[test]
fn export_refuses_bad_input_with_a_clear_message() {
    let tmp = tempfile::tempdir().unwrap();
    let o = mia().arg("export").arg(tmp.path()).output().unwrap();
    assert_eq!(o.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&o.stderr).contains("not a design folder"));
    // A tiny closed design folder: a box in scene coordinates.
    let m = scenes::TriangleMesh::cuboid(
        glam::Vec3::new(-0.01, 0.76, 0.03),
        glam::Vec3::new(0.01, 0.78, 0.05),
        Some([0.5, 0.2, 0.1]),
    );
    m.write_ply(
        &tmp.path().join("design.ply"),
        scenes::PlyColours::SrgbUchar,
    )
    .unwrap();
    std::fs::write(tmp.path().join("design.json"), "{}").unwrap();
    for (args, needle) in [
        (vec!["--out", "x.stl"], "not an export format"),
        (vec!["--units", "inch"], "--units `inch`"),
        (vec!["--palette", "#12"], "`#12` is not #RRGGBB"),
        (vec!["--format", "obj", "--out", "a.ply"], "does not match"),
    ] {
        let o = mia()
            .arg("export")
            .arg(tmp.path())
            .args(&args)
            .output()
            .unwrap();
        assert_eq!(o.status.code(), Some(1), "{args:?}");
        let e = String::from_utf8_lossy(&o.stderr);
        assert!(e.contains(needle), "{args:?}: {e}");
    }
    // A 3MF without the recorded frame cannot be placed in a scene.
    let o = mia()
        .arg("export")
        .arg(tmp.path())
        .args(["--out"])
        .arg(tmp.path().join("box.3mf"))
        .output()
        .unwrap();
    ok(o, "mia export box");
    let j = json(&tmp.path().join("design.json"));
    let s = &j["print"]["exports"]["box.3mf"]["stand"]["size_mm"];
    assert!((s[2].as_f64().unwrap() - 20.0).abs() < 1e-3, "{s}");
}
