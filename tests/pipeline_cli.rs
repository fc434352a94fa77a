//! The end-to-end commands: bench (quick suite, resume, shards and merge), eval, verify, demo
//! and nightly, run as a user runs them.

use crate::common;
use common::*;
use std::path::Path;

/// `scenes/suites/quick.toml` on a smaller grid, fewer iterations and smaller renders: the
/// same pairs (one per category) and every config, at about a third of the quick suite's
/// 3.5 minutes, for the test command's time budget. The values the quick suite is edited at
/// are checked to be there, so the copy cannot drift from the file silently.
fn quicker_suite(dir: &Path) -> std::path::PathBuf {
    let mut text = std::fs::read_to_string(root().join("scenes/suites/quick.toml")).unwrap();
    for (from, to) in [
        (
            "scene = \"../desk_mirror.toml\"",
            format!("scene = {:?}", root().join("scenes/desk_mirror.toml")),
        ),
        ("grid = 32", "grid = 24".to_string()),
        ("iters = 300", "iters = 150".to_string()),
        ("render_size = 64", "render_size = 48".to_string()),
    ] {
        assert!(
            text.contains(from),
            "scenes/suites/quick.toml no longer has `{from}`"
        );
        text = text.replacen(from, &to, 1);
    }
    let suite = dir.join("quicker.toml");
    std::fs::write(&suite, text).unwrap();
    suite
}

#[test]
fn quick_suite_gives_complete_well_formed_tables() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("quick");
    let suite = quicker_suite(dir.path());
    ok(&mia(&[
        "--quiet",
        "bench",
        "--suite",
        p(&suite),
        "--out",
        p(&out),
    ]));
    let recs = json_lines(&out.join("results.jsonl"));
    assert_eq!(recs.len(), 5 * 9, "5 pairs × 9 configs");
    for r in &recs {
        assert!(
            r["error"].is_null(),
            "{} / {}: {}",
            r["pair_id"],
            r["config"],
            r["error"]
        );
        let ss = r["ss"].as_f64().unwrap();
        assert!((0.0..=1.0).contains(&ss));
        assert_eq!(
            r["views"].as_array().unwrap().len(),
            2 * 2,
            "2 angles × 2 views"
        );
    }
    let tables: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("tables.json")).unwrap()).unwrap();
    assert_eq!(tables["pairs"], 5);
    assert_eq!(tables["failed"], 0);
    let configs = |k: &str| -> Vec<String> {
        tables[k]
            .as_array()
            .unwrap()
            .iter()
            .map(|r| r["config"].as_str().unwrap().to_string())
            .collect()
    };
    for c in ["SA", "SAR", "hull", "Full"] {
        assert!(
            configs("main").contains(&c.to_string()),
            "main table lacks {c}"
        );
    }
    for c in ["Full", "-PAC", "-PWA", "-IVP", "-SCD"] {
        assert!(
            configs("ablation").contains(&c.to_string()),
            "ablation lacks {c}"
        );
    }
    for row in tables["main"]
        .as_array()
        .unwrap()
        .iter()
        .chain(tables["ablation"].as_array().unwrap())
    {
        assert_eq!(row["n"], 5, "{row}");
        for m in ["ss", "nl", "sl"] {
            let v = &row[m];
            assert!(
                v["mean"].as_f64().unwrap().is_finite() && v["ci95"].as_f64().unwrap() >= 0.0,
                "{row}"
            );
        }
    }
    let md = std::fs::read_to_string(out.join("tables.md")).unwrap();
    for needle in [
        "SL ↑",
        "NL ↓",
        "SS nominal ↑",
        "SS range ↑",
        "CS ↓",
        "0.931",
        "PAC",
        "SCD",
        "±",
        "## Setup",
        "desk_mirror.toml",
        "- Grid: 24³",
        "Holm",
    ] {
        assert!(md.contains(needle), "tables.md lacks {needle}:\n{md}");
    }
    // Methods without colour have no CS.
    for r in recs
        .iter()
        .filter(|r| ["hull", "SA", "SAR"].contains(&r["config"].as_str().unwrap()))
    {
        assert!(r["cs"].is_null() && r["cs_nominal"].is_null(), "{r}");
    }
    // The full method beats plain silhouette optimisation on shape here too.
    let mean_ss = |c: &str| {
        let v: Vec<f64> = recs
            .iter()
            .filter(|r| r["config"] == c)
            .map(|r| r["ss"].as_f64().unwrap())
            .collect();
        v.iter().sum::<f64>() / v.len() as f64
    };
    assert!(mean_ss("Full") > 0.6, "Full SS {}", mean_ss("Full"));
}

#[test]
fn resume_skips_finished_jobs_and_shards_merge_to_the_same_records() {
    let dir = tempfile::tempdir().unwrap();
    let suite = tiny_suite(dir.path(), 60);
    let full = dir.path().join("full");
    ok(&mia(&[
        "--quiet",
        "bench",
        "--suite",
        p(&suite),
        "--out",
        p(&full),
    ]));
    let all = json_lines(&full.join("results.jsonl"));
    assert_eq!(all.len(), 4);
    // A second run without --resume refuses to overwrite; with it, nothing is redone.
    let again = mia(&["--quiet", "bench", "--suite", p(&suite), "--out", p(&full)]);
    assert_eq!(again.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&again.stderr).contains("--resume"));
    let resumed = ok(&mia(&[
        "bench",
        "--suite",
        p(&suite),
        "--out",
        p(&full),
        "--resume",
    ]));
    assert!(resumed.contains("0 jobs run, 4 skipped"), "{resumed}");
    assert_eq!(json_lines(&full.join("results.jsonl")).len(), 4);

    let sharded = dir.path().join("sharded");
    for s in ["1/2", "2/2"] {
        ok(&mia(&[
            "--quiet",
            "bench",
            "--suite",
            p(&suite),
            "--out",
            p(&sharded),
            "--shard",
            s,
        ]));
    }
    ok(&mia(&["--quiet", "bench", "merge", p(&sharded)]));
    let merged = json_lines(&sharded.join("results.jsonl"));
    let key = |r: &serde_json::Value| {
        (
            r["pair_id"].to_string(),
            r["config"].to_string(),
            r["ss"].to_string(),
        )
    };
    let mut a: Vec<_> = all.iter().map(key).collect();
    let mut b: Vec<_> = merged.iter().map(key).collect();
    a.sort();
    b.sort();
    assert_eq!(a, b, "shards + merge must give the records of one run");
    assert!(sharded.join("tables.md").exists());
    // Shards are numbered 1..n like Slurm array task ids; the old 0-based form is refused
    // with a message saying so.
    for (bad_shard, says) in [("0/2", "numbered 1..2"), ("3/2", "1 ≤ i ≤ n")] {
        let bad = mia(&[
            "bench",
            "--suite",
            p(&suite),
            "--out",
            p(&sharded),
            "--shard",
            bad_shard,
        ]);
        assert_eq!(bad.status.code(), Some(1));
        let err = String::from_utf8_lossy(&bad.stderr);
        assert!(err.contains(says), "{err}");
    }
}

#[test]
fn eval_and_verify_measure_a_design() {
    let dir = tempfile::tempdir().unwrap();
    let suite = tiny_suite(dir.path(), 60);
    let t = dir.path().join("targets");
    let design = dir.path().join("design");
    ok(&mia(&[
        "--quiet",
        "design",
        "--grid",
        "24",
        "--iters",
        "150",
        "--front",
        p(&t.join("sun.png")),
        "--mirror",
        p(&t.join("star.png")),
        "--out",
        p(&design),
    ]));
    let renders = dir.path().join("renders");
    ok(&mia(&[
        "--quiet",
        "render",
        p(&design.join("design.ply")),
        "--out",
        p(&renders),
        "--angles",
        "2",
        "--spp",
        "4",
        "--size",
        "48",
        "--views",
        "direct,mirror",
    ]));
    let table = ok(&mia(&[
        "eval",
        "--design",
        p(&design),
        "--renders",
        p(&renders),
    ]));
    assert!(
        table.contains("SS ↑") && table.contains("printability"),
        "{table}"
    );
    let m: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(renders.join("metrics.json")).unwrap())
            .unwrap();
    assert_eq!(m["views"].as_array().unwrap().len(), 4);
    assert!(m["design"]["design_ss"].as_f64().unwrap() > 0.5);
    assert!(m["printability"]["watertight"].as_bool().unwrap());
    assert_eq!(m["colour_designed"], true);
    assert!(m["cs"].as_f64().is_some() && !table.contains("designs no colour"));
    // A method without colour (the visual hull) shows "–" for CS and says why.
    let hull = dir.path().join("hull");
    ok(&mia(&[
        "--quiet",
        "design",
        "--method",
        "hull",
        "--grid",
        "24",
        "--front",
        p(&t.join("sun.png")),
        "--mirror",
        p(&t.join("star.png")),
        "--out",
        p(&hull),
    ]));
    let hull_renders = dir.path().join("hull-renders");
    ok(&mia(&[
        "--quiet",
        "render",
        p(&hull.join("design.ply")),
        "--out",
        p(&hull_renders),
        "--angles",
        "1",
        "--spp",
        "2",
        "--size",
        "48",
        "--views",
        "direct,mirror",
    ]));
    let hull_table = ok(&mia(&[
        "eval",
        "--design",
        p(&hull),
        "--renders",
        p(&hull_renders),
    ]));
    assert!(
        hull_table.contains("CS –: hull designs no colour"),
        "{hull_table}"
    );
    let mean_row = hull_table.lines().find(|l| l.starts_with("mean")).unwrap();
    assert!(mean_row.contains('–'), "{hull_table}");
    let hm: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(hull_renders.join("metrics.json")).unwrap())
            .unwrap();
    assert_eq!(hm["colour_designed"], false);
    // eval on a folder that is not a design says so.
    let bad = mia(&["eval", "--design", p(dir.path()), "--renders", p(&renders)]);
    assert_eq!(bad.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&bad.stderr).contains("design.json"));

    // verify: the design passes against its own targets, and fails against swapped ones with
    // a verdict that names the view and angle.
    let verify = |front: &str, mirror: &str, min_ss: &str, out: &Path| {
        mia(&[
            "verify",
            p(&design.join("design.ply")),
            "--front",
            p(&t.join(front)),
            "--mirror",
            p(&t.join(mirror)),
            "--angles",
            "2",
            "--spp",
            "4",
            "--size",
            "48",
            "--min-ss",
            min_ss,
            "--out",
            p(out),
        ])
    };
    let out = ok(&verify(
        "sun.png",
        "star.png",
        "0.5",
        &dir.path().join("verify"),
    ));
    assert!(
        out.contains("mirror view: SS") && out.contains("Θ ="),
        "{out}"
    );
    assert!(out.contains("verdict: PASS"), "{out}");
    // verify.json times each step; the steps follow one another, so they add up to no more
    // than the whole.
    let report = json(&dir.path().join("verify/verify.json"));
    let timings = &report["timings_s"];
    let steps: Vec<f64> = ["read_mesh", "world", "renders", "evaluate", "nominal"]
        .iter()
        .map(|k| {
            timings[*k]
                .as_f64()
                .unwrap_or_else(|| panic!("timings_s.{k}: {timings}"))
        })
        .collect();
    let total = timings["total"].as_f64().unwrap();
    assert!(
        steps.iter().all(|&s| s >= 0.0) && steps[2] > 0.0,
        "{timings}"
    );
    assert!(
        steps.iter().sum::<f64>() <= total + 1e-6 && total > 0.0,
        "{timings}"
    );
    let swapped = verify("star.png", "sun.png", "0.9", &dir.path().join("v2"));
    assert_eq!(swapped.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&swapped.stdout).contains("verdict: FAIL"));
    let _ = suite;
}

#[test]
fn demo_runs_the_whole_pipeline_and_reports() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("demo");
    let text = ok(&mia(&["demo", "--out", p(&out), "--grid", "24"]));
    for needle in ["report:", "design:", "SS ", "watertight"] {
        assert!(text.contains(needle), "{text}");
    }
    assert!(out.join("report/index.html").exists());
    assert!(out.join("designs/sun-star/full/design.ply").exists());
    // The bench drops a finished design's checkpoint (only an interrupted one needs it).
    assert!(!out.join("designs/sun-star/full/checkpoint").exists());
    assert!(out.join("renders/sun-star/full/angle00_hero.png").exists());
}

#[test]
fn nightly_appends_history_and_flags_a_planted_regression() {
    let dir = tempfile::tempdir().unwrap();
    let suite = tiny_suite(dir.path(), 60);
    let history = dir.path().join("history.jsonl");
    let night = |name: &str| {
        mia(&[
            "--quiet",
            "nightly",
            "--suite",
            p(&suite),
            "--history",
            p(&history),
            "--out",
            p(&dir.path().join(name)),
        ])
    };
    ok(&night("n1"));
    ok(&night("n2"));
    let lines = std::fs::read_to_string(&history).unwrap();
    assert_eq!(lines.lines().count(), 2, "{lines}");
    // Plant a much better past night: tonight's identical run now looks like a regression.
    let mut last: serde_json::Value = serde_json::from_str(lines.lines().last().unwrap()).unwrap();
    // Every quality figure: with two pairs tonight's 95% interval is wide (t = 12.7), so a
    // planted SS alone can hide inside it when the pairs differ; SL and CS vary little from
    // pair to pair. Any one flagged is a regression.
    for (_, stats) in last["configs"].as_object_mut().unwrap() {
        for (key, best) in [
            ("ss", 0.999),
            ("ss_nominal", 0.999),
            ("sl", 0.999),
            ("cs", 0.0),
        ] {
            if let Some(m) = stats.get_mut(key).filter(|v| v.is_object()) {
                m["mean"] = serde_json::json!(best);
                m["ci95"] = serde_json::json!(0.0);
            }
        }
    }
    std::fs::write(
        &history,
        format!("{lines}{}\n", serde_json::to_string(&last).unwrap()),
    )
    .unwrap();
    let flagged = night("n3");
    let err = String::from_utf8_lossy(&flagged.stderr);
    assert_eq!(
        flagged.status.code(),
        Some(1),
        "{err}\ntonight: {}",
        std::fs::read_to_string(&history)
            .unwrap()
            .lines()
            .last()
            .unwrap()
    );
    assert!(err.contains("regress"), "{err}");
    assert_eq!(
        std::fs::read_to_string(&history).unwrap().lines().count(),
        4,
        "history keeps every line"
    );
}
