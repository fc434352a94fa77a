//! `mia dataset` end to end: a small set is deterministic for a seed, has every category whose
//! source is installed, decodes, and keeps each pair within the width limit; bad input exits 1
//! with a message naming the problem.

use std::path::Path;
use std::process::Command;

fn mia() -> Command {
    Command::new(env!("CARGO_BIN_EXE_mia"))
}

fn run_dataset(out: &Path, count: &str, seed: &str) -> std::process::Output {
    run_dataset_threads(out, count, seed, "2")
}

fn run_dataset_threads(out: &Path, count: &str, seed: &str, threads: &str) -> std::process::Output {
    mia()
        .args(["--threads", threads])
        .args([
            "--quiet", "dataset", "--size", "96", "--count", count, "--seed", seed,
        ])
        .arg("--out")
        .arg(out)
        .output()
        .unwrap()
}

fn read_all(dir: &Path) -> Vec<(String, Vec<u8>)> {
    let mut files: Vec<(String, Vec<u8>)> = Vec::new();
    for sub in [dir.to_path_buf(), dir.join("images")] {
        for e in std::fs::read_dir(&sub).unwrap() {
            let p = e.unwrap().path();
            if p.is_file() {
                let rel = p.strip_prefix(dir).unwrap().to_string_lossy().into_owned();
                files.push((rel, std::fs::read(&p).unwrap()));
            }
        }
    }
    files.sort();
    files
}

/// Span of the columns holding a pixel with alpha above one half (computed here, not with the
/// library's own function, so a bug there cannot hide).
fn foreground_width(width: u32, height: u32, alpha: impl Fn(u32, u32) -> u8) -> u32 {
    let cols: Vec<u32> = (0..width)
        .filter(|&x| (0..height).any(|y| alpha(x, y) > 127))
        .collect();
    match (cols.first(), cols.last()) {
        (Some(a), Some(b)) => b - a + 1,
        _ => 0,
    }
}

#[test]
fn ten_pairs_are_deterministic_complete_and_within_the_width_limit() {
    let tmp = tempfile::tempdir().unwrap();
    let (a, b) = (tmp.path().join("a"), tmp.path().join("b"));
    // One and two worker threads must give the same bytes.
    for (dir, threads) in [(&a, "2"), (&b, "1")] {
        let out = run_dataset_threads(dir, "10", "7", threads);
        assert!(
            out.status.success(),
            "{}",
            String::from_utf8_lossy(&out.stderr)
        );
    }
    let files = read_all(&a);
    assert_eq!(
        files,
        read_all(&b),
        "same seed, different bytes or thread count dependence"
    );
    assert_eq!(
        files.len(),
        2 + 20,
        "manifest.json, manifest.csv and 20 images"
    );

    let manifest: serde_json::Value =
        serde_json::from_slice(&std::fs::read(a.join("manifest.json")).unwrap()).unwrap();
    assert_eq!(manifest["seed"], 7);
    let pairs = manifest["pairs"].as_array().unwrap();
    assert_eq!(pairs.len(), 10);
    let categories: Vec<&str> = pairs
        .iter()
        .map(|p| p["category"].as_str().unwrap())
        .collect();
    let fonts = [
        (
            "latin",
            "/usr/share/fonts/truetype/dejavu/DejaVuSans-Bold.ttf",
        ),
        (
            "digit",
            "/usr/share/fonts/truetype/dejavu/DejaVuSans-Bold.ttf",
        ),
        ("cjk", "/usr/share/fonts/truetype/wqy/wqy-zenhei.ttc"),
        ("emoji", "/usr/share/fonts/truetype/noto/NotoColorEmoji.ttf"),
    ];
    let overridden = ["MIA_FONT_LATIN", "MIA_FONT_CJK", "MIA_FONT_EMOJI"]
        .iter()
        .any(|v| std::env::var_os(v).is_some());
    if !overridden {
        for (cat, font) in fonts {
            assert_eq!(
                categories.contains(&cat),
                Path::new(font).exists(),
                "category {cat} vs font {font}"
            );
        }
    }
    assert!(categories.contains(&"shape"));

    for p in pairs {
        let mut widths = Vec::new();
        for key in ["front", "mirror"] {
            let path = a.join(p[key].as_str().unwrap());
            let img = dataset::load_picture(&path).unwrap();
            assert_eq!(img.dimensions(), (96, 96), "{}", path.display());
            assert_eq!(img.get_pixel(0, 0)[3], 0, "background must be transparent");
            let w = foreground_width(img.width(), img.height(), |x, y| img.get_pixel(x, y)[3]);
            assert!(w > 0, "{} has an empty foreground", path.display());
            assert_eq!(w as u64, p[format!("{key}_width_px")].as_u64().unwrap());
            widths.push(w as f64);
            assert!(p[format!("{key}_source")]["kind"].is_string());
        }
        let ratio = widths[0].max(widths[1]) / widths[0].min(widths[1]);
        assert!(ratio <= 1.5, "pair {} has width ratio {ratio}", p["id"]);
        assert!(p["seed"].as_u64().is_some());
    }
    let csv = std::fs::read_to_string(a.join("manifest.csv")).unwrap();
    assert_eq!(csv.lines().count(), 11);
    assert!(csv.starts_with("id,category,front,mirror,front_source,mirror_source,seed"));

    // Another seed gives another set.
    let c = tmp.path().join("c");
    assert!(run_dataset(&c, "10", "8").status.success());
    assert_ne!(read_all(&c), files);
}

#[test]
fn bad_input_exits_1_with_a_clear_message() {
    let tmp = tempfile::tempdir().unwrap();
    let out = run_dataset(&tmp.path().join("x"), "0", "1");
    assert_eq!(out.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&out.stderr).contains("count must be at least 1"));

    let file = tmp.path().join("file");
    std::fs::write(&file, "x").unwrap();
    let out = run_dataset(&file, "2", "1");
    assert_eq!(out.status.code(), Some(1));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("file") && err.contains("not a folder"),
        "{err}"
    );

    let out = mia()
        .args(["dataset", "--count", "2", "--cjk-font"])
        .arg(tmp.path().join("missing.ttc"))
        .arg("--out")
        .arg(tmp.path().join("y"))
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(1));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("missing.ttc") && err.contains("cannot read"),
        "{err}"
    );
    assert!(!err.contains("panicked"), "{err}");
}
