//! `mia render` end to end: outputs and render.json for a small mesh, warnings for an
//! uncoloured mesh, and exit code 1 with a message naming the file for bad input.

use scenes::{PlyColours, TriangleMesh};
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn mia() -> Command {
    Command::new(env!("CARGO_BIN_EXE_mia"))
}

fn scene() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("scenes/desk_mirror.toml")
}

/// A 5 cm cube at the design volume's centre, as OBJ text (the root package has no glam).
fn cube_obj(colours: bool) -> String {
    let (o, h) = ([0.0f32, 0.79, 0.045], 0.025f32);
    let mut text = String::new();
    for i in 0..8 {
        let c = |k: usize| o[k] + if i & (1 << k) != 0 { h } else { -h };
        text.push_str(&format!("v {} {} {}", c(0), c(1), c(2)));
        text.push_str(if colours { " 0.9 0.1 0.2\n" } else { "\n" });
    }
    for q in [
        [0, 4, 6, 2],
        [1, 3, 7, 5],
        [0, 1, 5, 4],
        [2, 6, 7, 3],
        [0, 2, 3, 1],
        [4, 5, 7, 6],
    ] {
        text.push_str(&format!(
            "f {} {} {} {}\n",
            q[0] + 1,
            q[1] + 1,
            q[2] + 1,
            q[3] + 1
        ));
    }
    text
}

fn cube(colours: bool) -> TriangleMesh {
    let dir = tempfile::tempdir().unwrap();
    let p = dir.path().join("cube.obj");
    std::fs::write(&p, cube_obj(colours)).unwrap();
    scenes::read_mesh(&p).unwrap()
}

fn render(mesh: &Path, out: &Path, extra: &[&str]) -> Output {
    mia()
        .arg("render")
        .arg(mesh)
        .arg("--scene")
        .arg(scene())
        .arg("--out")
        .arg(out)
        // Small defaults, unless the case sets them itself.
        .args(
            [["--angles", "1"], ["--spp", "4"], ["--size", "40x32"]]
                .iter()
                .filter(|[flag, _]| !extra.contains(flag))
                .flatten(),
        )
        .args(extra)
        .output()
        .unwrap()
}

#[test]
fn renders_views_with_aovs_and_render_json() {
    let dir = tempfile::tempdir().unwrap();
    let mesh = dir.path().join("cube.ply");
    cube(true).write_ply(&mesh, PlyColours::SrgbUchar).unwrap();
    let out = dir.path().join("out");
    let o = render(
        &mesh,
        &out,
        &["--views", "direct,mirror", "--seed", "3", "--quiet"],
    );
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert!(o.stdout.is_empty(), "--quiet prints nothing");
    let json: serde_json::Value =
        serde_json::from_slice(&std::fs::read(out.join("render.json")).unwrap()).unwrap();
    assert_eq!(json["spp"], 4);
    assert_eq!(json["seed"], 3);
    assert_eq!(json["size"], serde_json::json!([40, 32]));
    assert_eq!(json["outputs"].as_array().unwrap().len(), 2);
    assert!(json["samples_per_second"].as_f64().unwrap() > 0.0);
    for (view, tag) in [("direct", 0), ("mirror", 1)] {
        let a = pathtracer::read_aovs(&out.join(format!("angle00_{view}.exr"))).unwrap();
        assert_eq!((a.width, a.height), (40, 32));
        let t = if tag == 0 {
            &a.tag_direct
        } else {
            &a.tag_mirror
        };
        let covered = t.iter().filter(|&&x| x > 0.5).count();
        assert!(covered > 200, "{view}: {covered} tagged pixels");
        // Tagged pixels carry the cube's stored colour (uchar-rounded 0.9 → 230/255).
        let i = t.iter().position(|&x| x == 1.0).unwrap();
        assert!(
            (a.albedo[i][0] - 230.0 / 255.0).abs() < 1e-5,
            "{:?}",
            a.albedo[i]
        );
        assert!(out.join(format!("angle00_{view}.png")).exists());
    }
    assert!(!out.join("angle00_hero.exr").exists());
}

#[test]
fn uncoloured_mesh_renders_grey_with_a_warning() {
    let dir = tempfile::tempdir().unwrap();
    let mesh = dir.path().join("plain.obj");
    cube(false).write_obj(&mesh).unwrap();
    let o = render(&mesh, &dir.path().join("out"), &["--views", "direct"]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        err.contains("warning") && err.contains("grey") && err.contains("plain.obj"),
        "{err}"
    );
}

#[test]
fn bad_input_exits_1_naming_the_problem() {
    let dir = tempfile::tempdir().unwrap();
    let mut bytes = Vec::new();
    cube(true)
        .write_ply_to(&mut bytes, PlyColours::SrgbUchar)
        .unwrap();
    let cut = dir.path().join("cut.ply");
    std::fs::write(&cut, &bytes[..bytes.len() - 9]).unwrap();
    let good = dir.path().join("good.ply");
    std::fs::write(&good, &bytes).unwrap();
    let out = dir.path().join("out");
    let cases: [(&Path, &[&str], &str); 5] = [
        (&cut, &[], "cut.ply"),
        (&dir.path().join("missing.obj"), &[], "missing.obj"),
        (&good, &["--views", "side"], "unknown view `side`"),
        (&good, &["--size", "0x4"], "--size"),
        (&good, &["--spp", "0"], "--spp"),
    ];
    for (mesh, extra, needle) in cases {
        let o = render(mesh, &out, extra);
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(1), "{needle}: {err}");
        assert!(err.contains(needle), "expected `{needle}` in: {err}");
        assert!(!err.contains("panicked"), "{err}");
    }
}
