//! `mia report` end to end: a synthetic bench folder (records, targets, previews, renders,
//! EXR AOVs) becomes a report that headless Chromium opens from disk with every image loaded
//! and no console errors; the screenshot is kept at `target/report-screenshot.png` (a CI
//! artefact). Also: bad input exits 1 with a message naming the file.

use crate::common;
use common::*;
use reports::synthetic::{write_bench, SyntheticBench};
use std::path::{Path, PathBuf};
use std::process::Command;

fn mia() -> Command {
    Command::new(env!("CARGO_BIN_EXE_mia"))
}

/// The Chromium binary: `$MIA_CHROMIUM`, else the first of the usual names on PATH.
fn chromium() -> PathBuf {
    if let Some(p) = std::env::var_os("MIA_CHROMIUM") {
        return PathBuf::from(p);
    }
    let path = std::env::var_os("PATH").unwrap_or_default();
    for name in ["chromium", "chromium-browser", "google-chrome", "chrome"] {
        for dir in std::env::split_paths(&path) {
            let candidate = dir.join(name);
            if candidate.is_file() {
                return candidate;
            }
        }
    }
    panic!(
        "headless Chromium is not installed (looked for chromium, chromium-browser, \
         google-chrome on PATH and $MIA_CHROMIUM): run scripts/setup, which installs Debian's \
         `chromium` package"
    );
}

/// Runs headless Chromium on `page` with a fresh profile and no network side traffic.
fn run_chromium(page: &Path, profile: &Path, extra: &[String]) -> std::process::Output {
    let url = format!("file://{}", page.canonicalize().unwrap().display());
    Command::new(chromium())
        .args([
            "--headless",
            "--no-sandbox",
            "--disable-gpu",
            "--disable-background-networking",
            "--disable-component-update",
            "--disable-sync",
            "--no-first-run",
            "--hide-scrollbars",
            "--enable-logging=stderr",
            "--v=0",
            // Let the load event and the self-check run before dumping or capturing.
            "--virtual-time-budget=15000",
        ])
        .arg(format!("--user-data-dir={}", profile.display()))
        .args(extra)
        .arg(url)
        .output()
        .expect("cannot start chromium")
}

/// Value of attribute `name` of the element with `id="selfcheck"` in a DOM dump.
fn selfcheck_attr(dom: &str, name: &str) -> Option<String> {
    let start = dom.find("id=\"selfcheck\"")?;
    let tag_start = dom[..start].rfind('<')?;
    let tag_end = start + dom[start..].find('>')?;
    let tag = &dom[tag_start..tag_end];
    let key = format!("{name}=\"");
    let v = tag.find(&key)? + key.len();
    Some(tag[v..v + tag[v..].find('"')?].to_string())
}

fn console_lines(stderr: &str) -> Vec<&str> {
    stderr
        .lines()
        .filter(|l| l.contains(":CONSOLE") || l.contains("Uncaught"))
        .collect()
}

#[test]
fn report_opens_in_headless_chromium_with_all_images_and_no_errors() {
    let browser = chromium();
    let dir = tempfile::tempdir().unwrap();
    let bench = dir.path().join("bench");
    let out = dir.path().join("report");
    let spec = SyntheticBench {
        omit: vec!["renders/digit-7/c-PAC/angle01_hero.png".into()],
        angles: 3,
        ..SyntheticBench::default()
    };
    let records = write_bench(&bench, &spec).unwrap();
    // One earlier night with a clearly better Full SS, so the history section and a flag show.
    let tables = metrics::build_tables(&records);
    let mut past =
        reports::HistoryEntry::from_tables("2026-12-12T03:00:00Z", "abc", "quick", &tables);
    let ss = past.configs.get_mut("Full").unwrap().ss.as_mut().unwrap();
    // Today's Full SS is 0.3 lower than that night's: beyond today's interval (the baseline's
    // is set to 0) and the 0.01 tolerance. (Lowered today rather than raised in the past: the
    // history refuses an SS above 1.)
    ss.ci95 = 0.0;
    let results = bench.join("results.jsonl");
    let lowered: String = std::fs::read_to_string(&results)
        .unwrap()
        .lines()
        .map(|l| {
            let mut v: serde_json::Value = serde_json::from_str(l).unwrap();
            if v["config"] == "Full" {
                v["ss"] = serde_json::json!((v["ss"].as_f64().unwrap() - 0.3).max(0.0));
            }
            format!("{v}\n")
        })
        .collect();
    std::fs::write(&results, lowered).unwrap();
    let hist = dir.path().join("history.jsonl");
    reports::history::append(&hist, &past).unwrap();

    let run = mia()
        .args(["--quiet", "report", "--bench"])
        .arg(&bench)
        .arg("--out")
        .arg(&out)
        .arg("--history")
        .arg(&hist)
        .arg("--suite")
        .arg("scenes/suites/quick.toml")
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&run.stderr);
    assert!(run.status.success(), "{stderr}");
    assert!(
        stderr.contains("angle01_hero.png"),
        "missing file warned: {stderr}"
    );
    assert!(stderr.contains("regression: Full SS"), "{stderr}");
    let index = out.join("index.html");
    let html = std::fs::read_to_string(&index).unwrap();
    let img_count = html.matches("<img ").count();
    assert!(img_count > 50, "{img_count} images");

    let profile = tempfile::tempdir().unwrap();
    let dump = run_chromium(&index, profile.path(), &["--dump-dom".to_string()]);
    let dom = String::from_utf8_lossy(&dump.stdout);
    let log = String::from_utf8_lossy(&dump.stderr);
    assert!(dump.status.success(), "{} failed: {log}", browser.display());
    assert_eq!(
        selfcheck_attr(&dom, "data-status").as_deref(),
        Some("ok"),
        "self-check: {:?} broken images, {:?} errors; banner: {}",
        selfcheck_attr(&dom, "data-broken"),
        selfcheck_attr(&dom, "data-errors"),
        dom.split("id=\"selfcheck\"")
            .nth(1)
            .unwrap_or("")
            .chars()
            .take(400)
            .collect::<String>()
    );
    assert_eq!(
        selfcheck_attr(&dom, "data-images"),
        Some(img_count.to_string()),
        "the browser saw every <img> of the file"
    );
    assert!(
        console_lines(&log).is_empty(),
        "console output: {:?}",
        console_lines(&log)
    );

    let shot = root().join("target/report-screenshot.png");
    let _ = std::fs::remove_file(&shot);
    std::fs::create_dir_all(shot.parent().unwrap()).unwrap();
    let profile = tempfile::tempdir().unwrap();
    let capture = run_chromium(
        &index,
        profile.path(),
        &[
            format!("--screenshot={}", shot.display()),
            "--window-size=1280,2000".to_string(),
        ],
    );
    let log = String::from_utf8_lossy(&capture.stderr);
    assert!(capture.status.success(), "{log}");
    assert!(
        console_lines(&log).is_empty(),
        "console output: {:?}",
        console_lines(&log)
    );
    let img = reports::images::load(&shot)
        .unwrap_or_else(|e| panic!("{}: {e}", shot.display()))
        .to_rgb8();
    assert_eq!(img.dimensions(), (1280, 2000));
    // A rendered page, not a blank one: many distinct colours.
    let mut colours: Vec<[u8; 3]> = img.pixels().step_by(97).map(|p| p.0).collect();
    colours.sort_unstable();
    colours.dedup();
    assert!(
        colours.len() > 50,
        "screenshot looks blank ({} colours)",
        colours.len()
    );
}

#[test]
fn missing_bench_folder_exits_1_naming_the_file() {
    let dir = tempfile::tempdir().unwrap();
    let out = mia()
        .args(["report", "--bench"])
        .arg(dir.path().join("nope"))
        .arg("--out")
        .arg(dir.path().join("r"))
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(1));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("nope/results.jsonl"), "{err}");
    assert!(!err.contains("panicked"), "{err}");
}

#[test]
fn bad_report_config_exits_1_naming_the_file_and_key() {
    let dir = tempfile::tempdir().unwrap();
    let bench = dir.path().join("bench");
    write_bench(&bench, &SyntheticBench::default()).unwrap();
    let cfg = dir.path().join("report.toml");
    std::fs::write(&cfg, "thumb_pixels = 100\n").unwrap();
    let out = mia()
        .args(["report", "--bench"])
        .arg(&bench)
        .arg("--out")
        .arg(dir.path().join("r"))
        .arg("--config")
        .arg(&cfg)
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(1));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("report.toml") && err.contains("thumb_pixels"),
        "{err}"
    );
}
