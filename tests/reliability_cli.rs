//! Regression tests of the bad-input probe of issue 16: each reproducer of points 1–4 and
//! 7–9 either works (a documented result) or gives a clear error naming the input and exits
//! 1 — never a panic or a hang.

use crate::common;
use common::*;
use std::os::unix::ffi::OsStrExt;
use std::path::{Path, PathBuf};
use std::process::{Command, Output, Stdio};
use std::time::{Duration, Instant};

fn mia_in(cwd: &Path, args: &[&std::ffi::OsStr]) -> Output {
    let o = Command::new(env!("CARGO_BIN_EXE_mia"))
        .current_dir(cwd)
        .args(args)
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(!err.contains("panicked"), "{err}");
    o
}

fn mia(cwd: &Path, args: &[&str]) -> Output {
    let args: Vec<&std::ffi::OsStr> = args.iter().map(std::ffi::OsStr::new).collect();
    mia_in(cwd, &args)
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

fn ok(o: &Output) {
    assert!(
        o.status.success(),
        "exit {:?}: {}",
        o.status.code(),
        stderr(o)
    );
}

/// Exit 1 with `needles` in the message.
fn fails_with(o: &Output, needles: &[&str]) {
    let err = stderr(o);
    assert_eq!(o.status.code(), Some(1), "{err}");
    for n in needles {
        assert!(err.contains(n), "expected `{n}` in: {err}");
    }
}

fn cube_ply() -> PathBuf {
    root().join("fuzz/corpus/ply/cube_binary.ply")
}

fn targets(dir: &Path) -> (PathBuf, PathBuf) {
    let (front, mirror) = (dir.join("sun.png"), dir.join("star.png"));
    dataset::demo::sun(64).save(&front).unwrap();
    dataset::demo::gradient_star(64).save(&mirror).unwrap();
    (front, mirror)
}

fn walk(dir: &Path) -> Vec<PathBuf> {
    let mut out = Vec::new();
    for e in std::fs::read_dir(dir).unwrap().flatten() {
        let p = e.path();
        if p.is_dir() {
            out.extend(walk(&p));
        } else {
            out.push(p);
        }
    }
    out
}

const SMALL_RENDER: [&str; 6] = ["--angles", "1", "--spp", "1", "--size", "12"];

#[test]
fn point1_a_mesh_path_that_is_not_utf8_renders_and_writes_render_json() {
    let dir = tempfile::tempdir().unwrap();
    let name = std::ffi::OsStr::from_bytes(b"x_\xff.ply");
    let mesh = dir.path().join(name);
    std::fs::copy(cube_ply(), &mesh).unwrap();
    let out = dir.path().join("out");
    let mut args: Vec<&std::ffi::OsStr> = vec!["--quiet".as_ref(), "render".as_ref()];
    args.push(mesh.as_os_str());
    args.extend(["--out".as_ref(), out.as_os_str()]);
    args.extend(SMALL_RENDER.iter().map(std::ffi::OsStr::new));
    ok(&mia_in(dir.path(), &args));
    let json: serde_json::Value =
        serde_json::from_slice(&std::fs::read(out.join("render.json")).unwrap()).unwrap();
    assert!(
        json["mesh"].as_str().unwrap().ends_with("x_\u{fffd}.ply"),
        "{}",
        json["mesh"]
    );
}

/// A synthetic bench whose first records carry `edit`ed values.
fn bench_with(dir: &Path, edit: &dyn Fn(usize, &mut serde_json::Value)) -> PathBuf {
    let bench = dir.join("bench");
    reports::synthetic::write_bench(&bench, &reports::synthetic::SyntheticBench::default())
        .unwrap();
    let path = bench.join("results.jsonl");
    let text = std::fs::read_to_string(&path).unwrap();
    let mut lines = Vec::new();
    for (i, l) in text.lines().enumerate() {
        let mut v: serde_json::Value = serde_json::from_str(l).unwrap();
        edit(i, &mut v);
        lines.push(format!("{v}\n"));
    }
    std::fs::write(&path, lines.concat()).unwrap();
    bench
}

#[test]
fn points2_3_out_of_range_metrics_become_failed_records_in_the_report() {
    let dir = tempfile::tempdir().unwrap();
    // ss = 1e308 made the paired t-test panic, time_s = 1e308 hung the time plot, ss = −5
    // was accepted silently.
    let bench = bench_with(dir.path(), &|i, v| match i {
        0 => v["ss"] = serde_json::json!(1e308),
        1 => v["time_s"] = serde_json::json!(1e308),
        2 => v["ss"] = serde_json::json!(-5.0),
        _ => {}
    });
    let out = dir.path().join("report");
    let t = Instant::now();
    let mut child = Command::new(env!("CARGO_BIN_EXE_mia"))
        .args(["--quiet", "report", "--bench"])
        .arg(&bench)
        .arg("--out")
        .arg(&out)
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let status = loop {
        if let Some(s) = child.try_wait().unwrap() {
            break s;
        }
        if t.elapsed() > Duration::from_secs(120) {
            let _ = child.kill();
            panic!("mia report hangs on out-of-range records");
        }
        std::thread::sleep(Duration::from_millis(100));
    };
    assert!(status.success());
    let html = std::fs::read_to_string(out.join("index.html")).unwrap();
    for needle in ["ss = 1e308", "time_s = 1e308", "ss = -5e0", "out of range"] {
        assert!(html.contains(needle), "the report lists `{needle}`");
    }
    let records = metrics::read_results_jsonl(&bench.join("results.jsonl")).unwrap();
    let invalid = |r: &&metrics::BenchRecord| {
        r.error
            .as_deref()
            .is_some_and(|e| e.starts_with("invalid record"))
    };
    assert_eq!(records.iter().filter(invalid).count(), 3);
}

#[test]
fn point4_threads_have_an_upper_bound() {
    let o = mia(
        &root(),
        &[
            "--threads",
            "10000",
            "scene",
            "check",
            "scenes/desk_mirror.toml",
        ],
    );
    fails_with(&o, &["--threads", "256", "10000"]);
    let o = mia(
        &root(),
        &[
            "--threads",
            "0",
            "scene",
            "check",
            "scenes/desk_mirror.toml",
        ],
    );
    fails_with(&o, &["--threads"]);
}

#[test]
fn point7_outputs_work_from_another_working_directory() {
    let work = tempfile::tempdir().unwrap();
    let elsewhere = tempfile::tempdir().unwrap();
    targets(work.path());
    // Designed with paths relative to `work` (pictures and scene file), used from `elsewhere`.
    std::fs::copy(
        root().join("scenes/desk_mirror.toml"),
        work.path().join("my_scene.toml"),
    )
    .unwrap();
    let design = work.path().join("d");
    ok(&mia(
        work.path(),
        &[
            "--quiet",
            "design",
            "--front",
            "sun.png",
            "--mirror",
            "star.png",
            "--scene",
            "my_scene.toml",
            "--grid",
            "16",
            "--iters",
            "20",
            "--out",
            "d",
        ],
    ));
    let json: serde_json::Value =
        serde_json::from_slice(&std::fs::read(design.join("design.json")).unwrap()).unwrap();
    for path in [&json["inputs"]["front"]["path"], &json["scene"]] {
        let path = path.as_str().unwrap();
        assert!(Path::new(path).is_absolute(), "{path}");
    }
    // render without scenes/desk_mirror.toml in the working directory: the built-in scene.
    let renders = work.path().join("r");
    let mut args = vec!["--quiet", "render"];
    let (mesh, rdir) = (design.join("design.ply"), renders.clone());
    args.extend([mesh.to_str().unwrap(), "--out", rdir.to_str().unwrap()]);
    args.extend(SMALL_RENDER);
    ok(&mia(elsewhere.path(), &args));
    let o = mia(
        elsewhere.path(),
        &[
            "--quiet",
            "eval",
            "--design",
            design.to_str().unwrap(),
            "--renders",
            renders.to_str().unwrap(),
        ],
    );
    ok(&o);
    // design --resume of a design made elsewhere (a relative checkpoint path used to fail).
    ok(&mia(
        elsewhere.path(),
        &["--quiet", "design", "--resume", design.to_str().unwrap()],
    ));
}

#[test]
fn point7_bench_records_store_paths_a_report_finds_from_anywhere() {
    let work = tempfile::tempdir().unwrap();
    targets(work.path());
    std::fs::write(
        work.path().join("s.toml"),
        format!(
            "scene = \"{}\"\ngrid = 16\niters = 20\nangles = 1\nspp = 1\nrender_size = 16\nhero = false\n\
             configs = [\"hull\"]\n\n[[pairs]]\nid = \"a\"\ncategory = \"shape\"\nfront = \"sun.png\"\nmirror = \"star.png\"\n",
            root().join("scenes/desk_mirror.toml").display()
        ),
    )
    .unwrap();
    ok(&mia(
        work.path(),
        &["--quiet", "bench", "--suite", "s.toml", "--out", "b"],
    ));
    let records = metrics::read_results_jsonl(&work.path().join("b/results.jsonl")).unwrap();
    assert!(
        Path::new(&records[0].front).is_absolute(),
        "{}",
        records[0].front
    );
    let elsewhere = tempfile::tempdir().unwrap();
    let bench = work.path().join("b");
    let out = elsewhere.path().join("rep");
    ok(&mia(
        elsewhere.path(),
        &[
            "--quiet",
            "report",
            "--bench",
            bench.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
        ],
    ));
    let copied = |name: &str| {
        walk(&out)
            .iter()
            .any(|f| f.file_name().is_some_and(|n| n == name))
    };
    assert!(
        copied("target_front.png") && copied("target_mirror.png"),
        "the gallery finds the targets from another folder: {:#?}",
        walk(&out)
    );
}

#[test]
fn point8_messages_name_the_problem() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let (front, mirror) = targets(d);
    let s = |p: &Path| p.to_str().unwrap().to_string();
    // A valid but huge PNG: refused by its size, not called corrupt.
    let huge = d.join("huge.png");
    image::GrayImage::new(8200, 8200).save(&huge).unwrap();
    let o = mia(
        d,
        &[
            "design",
            "--front",
            &s(&huge),
            "--mirror",
            &s(&mirror),
            "--grid",
            "16",
            "--out",
            "o",
        ],
    );
    fails_with(&o, &["huge.png", "8200×8200", "megapixels"]);
    assert!(!stderr(&o).contains("corrupt"), "{}", stderr(&o));
    // PLY parser internals stay out of the message.
    let bad = d.join("bad.ply");
    std::fs::write(
        &bad,
        "ply\nformat ascii 1.0\nelement vertex x\nend_header\n",
    )
    .unwrap();
    let o = mia(d, &["render", &s(&bad), "--out", "r"]);
    fails_with(&o, &["bad.ply", "malformed PLY header"]);
    assert!(!stderr(&o).contains("LineCol") && !stderr(&o).contains("ParseError"));
    // A --front path that is not UTF-8 and does not exist is named.
    let odd = d.join(std::ffi::OsStr::from_bytes(b"f_\xfe.png"));
    let args: Vec<&std::ffi::OsStr> = vec![
        "design".as_ref(),
        "--front".as_ref(),
        odd.as_os_str(),
        "--mirror".as_ref(),
        mirror.as_os_str(),
        "--out".as_ref(),
        "o".as_ref(),
    ];
    fails_with(&mia_in(d, &args), &["f_\u{fffd}.png"]);
    // verify --min-ss must be a number in [0, 1].
    let o = mia(
        d,
        &[
            "verify",
            &s(&cube_ply()),
            "--front",
            &s(&front),
            "--mirror",
            &s(&mirror),
            "--min-ss",
            "nan",
        ],
    );
    fails_with(&o, &["--min-ss", "NaN"]);
    // Scene values far outside room scale.
    let scene = std::fs::read_to_string(root().join("scenes/desk_mirror.toml")).unwrap();
    for (key, value, needle) in [
        ("radius = ", "1e30", "mirror.radius"),
        ("max_depth = ", "100000000", "render.max_depth"),
    ] {
        let edited: String = scene
            .lines()
            .map(|l| {
                if l.trim_start().starts_with(key) {
                    format!("{key}{value}\n")
                } else {
                    format!("{l}\n")
                }
            })
            .collect();
        assert_ne!(edited, scene, "{key} is in the scene");
        let f = d.join("s.toml");
        std::fs::write(&f, edited).unwrap();
        fails_with(&mia(d, &["scene", "check", &s(&f)]), &["s.toml", needle]);
    }
    let mut light = scene.clone();
    light.push_str("\n[environment]\nradiance = [1e30, 1e30, 1e30]\n");
    if !scene.contains("[environment]") {
        let f = d.join("l.toml");
        std::fs::write(&f, light).unwrap();
        fails_with(
            &mia(d, &["scene", "check", &s(&f)]),
            &["environment.radiance"],
        );
    }
    // A mesh that is one degenerate face, fitted: a warning says it renders nothing.
    let flat = d.join("flat.obj");
    std::fs::write(&flat, "v 0 0 0\nv 1 1 1\nv 2 2 2\nf 1 2 3\n").unwrap();
    let mut args = vec!["render", "flat.obj", "--fit", "--out", "rf"];
    args.extend(SMALL_RENDER);
    let o = mia(d, &args);
    ok(&o);
    assert!(stderr(&o).contains("degenerate"), "{}", stderr(&o));
}

#[test]
fn point9_a_design_checkpoints_by_time_and_resume_says_when_there_is_nothing() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let (front, mirror) = targets(d);
    // Nothing to resume: an empty folder, and no folder.
    std::fs::create_dir(d.join("empty")).unwrap();
    fails_with(
        &mia(d, &["design", "--resume", "empty"]),
        &["empty", "nothing to resume", "checkpoint_every_s"],
    );
    fails_with(
        &mia(d, &["design", "--resume", "none"]),
        &["none", "nothing to resume"],
    );
    // Iteration checkpoints off, time checkpoints every 0.2 s: a design killed early still
    // leaves a checkpoint, and `--resume` continues from it.
    let cfg = d.join("c.toml");
    std::fs::write(
        &cfg,
        "[output]\ncheckpoint_every = 0\ncheckpoint_every_s = 0.2\n",
    )
    .unwrap();
    let out = d.join("o");
    let mut child = Command::new(env!("CARGO_BIN_EXE_mia"))
        .current_dir(d)
        .args([
            "--quiet", "design", "--grid", "24", "--iters", "100000", "--config",
        ])
        .arg(&cfg)
        .arg("--front")
        .arg(&front)
        .arg("--mirror")
        .arg(&mirror)
        .arg("--out")
        .arg(&out)
        .spawn()
        .unwrap();
    let t = Instant::now();
    while !out.join("checkpoint").exists() && t.elapsed() < Duration::from_secs(120) {
        assert!(
            child.try_wait().unwrap().is_none(),
            "the design ended early"
        );
        std::thread::sleep(Duration::from_millis(50));
    }
    child.kill().unwrap();
    child.wait().unwrap();
    let (header, _, _) =
        optimizer::checkpoint::read_header(&out.join("checkpoint")).expect("a whole checkpoint");
    assert!(header.next_iter > 0 && header.next_iter < 100000);
    // Resume for one more iteration (stop_after is in the `output` section, which a resume
    // may change).
    std::fs::write(
        &cfg,
        "[output]\ncheckpoint_every = 0\ncheckpoint_every_s = 0.2\nstop_after = 1\n",
    )
    .unwrap();
    let o = mia(
        d,
        &[
            "design", "--resume", "o", "--config", "c.toml", "--grid", "24", "--iters", "100000",
        ],
    );
    ok(&o);
    let (after, _, _) = optimizer::checkpoint::read_header(&out.join("checkpoint")).unwrap();
    assert!(after.next_iter > header.next_iter);
}
