//! `run_design` end to end at 32³ on the drawn demo pair (a disk and a star): design-time IoU
//! of at least 0.9 in both views, a watertight single-component mesh and every output file;
//! identical outputs for a fixed seed with 1 and 2 threads; a resumed run equal to an
//! uninterrupted one; bad inputs refused with messages that name the problem.

// Index loops over voxels and channels read plainer than zipped iterators here.
#![allow(clippy::needless_range_loop)]

use crate::common;

use optimizer::{run_design, run_design_resumable, DesignConfig, DesignError, Method};
use std::path::Path;

fn demo(dir: &Path) -> (std::path::PathBuf, std::path::PathBuf) {
    dataset::demo::write_demo_pair(dir, 128).unwrap()
}

fn scene() -> scenes::Scene {
    let mut s = common::scene(scenes::Projection::Perspective);
    s.source = Some(common::scene_path());
    s
}

fn outputs(dir: &Path) -> Vec<Vec<u8>> {
    ["density.npy", "color.npy", "design.ply"]
        .iter()
        .map(|f| std::fs::read(dir.join(f)).unwrap())
        .collect()
}

fn loss_log(dir: &Path) -> serde_json::Value {
    let j: serde_json::Value =
        serde_json::from_slice(&std::fs::read(dir.join("design.json")).unwrap()).unwrap();
    j["loss_log"].clone()
}

/// A resumable design on a pool of `threads` threads.
fn design_with_threads(
    threads: usize,
    scene: &scenes::Scene,
    (front, mirror): (&Path, &Path),
    cfg: &DesignConfig,
    dir: &Path,
    resume: Option<&Path>,
) -> optimizer::DesignSummary {
    rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .unwrap()
        .install(|| run_design_resumable(scene, front, mirror, cfg, dir, false, resume).unwrap())
}

#[test]
fn disk_and_star_at_32_cubed() {
    let tmp = tempfile::tempdir().unwrap();
    let (a, b) = demo(tmp.path());
    let mut cfg = DesignConfig {
        grid: 32,
        seed: 7,
        ..Default::default()
    };
    // The optimizer's quality, without the plinth that rests the design on the table: on
    // this pair it has to be visible and costs the mirror view (README, Printing).
    // The star ends in points above the table, so by default it gets the plinth too
    // (`[mesh] rest_floating`).
    cfg.mesh.rest_on_table = false;
    cfg.mesh.rest_floating = false;
    let out = tmp.path().join("out");
    let s = run_design(&scene(), &a, &b, &cfg, &out, false).unwrap();
    assert!(
        s.iou[0] >= 0.9 && s.iou[1] >= 0.9,
        "design-time IoU {:?}",
        s.iou
    );
    let m = s.mesh.unwrap();
    assert!(m.watertight && m.oriented, "{m:?}");
    assert_eq!(m.components, 1, "{m:?}");
    assert!(m.volume_cm3 > 1.0);
    for f in [
        "design.ply",
        "design.obj",
        "density.npy",
        "color.npy",
        "design.json",
        "preview_direct.png",
        "preview_mirror.png",
        "checkpoint",
    ] {
        assert!(out.join(f).is_file(), "{f} missing");
    }
    let j: serde_json::Value =
        serde_json::from_slice(&std::fs::read(out.join("design.json")).unwrap()).unwrap();
    assert_eq!(j["method"], "automia");
    assert_eq!(j["seed"], 7);
    assert_eq!(j["grid"], 32);
    assert_eq!(j["iters"], 800);
    assert_eq!(j["projection"], "perspective");
    assert_eq!(j["inputs"]["front"]["sha256"].as_str().unwrap().len(), 64);
    assert!(j["timings_s"]["total"].as_f64().unwrap() > 0.0);
    assert!(j["peak_rss_bytes"].as_u64().unwrap() > 1_000_000);
    // Logged every 10 iterations up to the colour stage, which the printed colours (from
    // the pictures) make unnecessary: iterations 0, 10, …, 550.
    assert_eq!(j["colour_stage_skipped"]["from_iteration"], 560);
    assert_eq!(j["loss_log"].as_array().unwrap().len(), 56);
    assert!(j["loss_log"][0]["bce"].as_f64().is_some() && j["loss_log"][0]["stage"] == "shape");
    assert!(
        (j["design_metrics"]["direct"]["iou"].as_f64().unwrap() - s.iou[0] as f64).abs() < 1e-6
    );
    assert_eq!(j["mesh"]["watertight"], true);
    assert_eq!(j["stabilisers"]["pac"], true);
    assert_eq!(j["config"]["grid"], 32);
    // The PLY is binary with uchar colours.
    let ply = std::fs::read(out.join("design.ply")).unwrap();
    let head = String::from_utf8_lossy(&ply[..300]);
    assert!(head.contains("binary_little_endian") && head.contains("uchar red"));
}

#[test]
fn same_output_with_one_and_two_threads_and_after_resume() {
    let tmp = tempfile::tempdir().unwrap();
    let (a, b) = demo(tmp.path());
    let cfg = DesignConfig {
        grid: 24,
        iters: 150,
        seed: 3,
        ..Default::default()
    };
    let sc = scene();
    let run = |threads: usize, dir: &Path, cfg: &DesignConfig, resume: Option<&Path>| {
        design_with_threads(threads, &sc, (&a, &b), cfg, dir, resume)
    };
    let one = tmp.path().join("one");
    let two = tmp.path().join("two");
    run(1, &one, &cfg, None);
    run(2, &two, &cfg, None);
    assert!(outputs(&one) == outputs(&two), "1 and 2 threads differ");
    assert_eq!(loss_log(&one), loss_log(&two));
    // Interrupted after 70 iterations, then resumed: the same as running straight through.
    let part = tmp.path().join("part");
    let mut first = cfg.clone();
    first.output.stop_after = 70;
    let s = run(2, &part, &first, None);
    assert!(!s.completed && s.iterations_done == 70);
    assert!(!part.join("design.ply").exists());
    let s = run(2, &part, &cfg, Some(&part));
    assert!(s.completed);
    assert!(outputs(&part) == outputs(&two), "resumed run differs");
    assert_eq!(loss_log(&part), loss_log(&two));
    // Resuming with another configuration is refused, naming what differs.
    let other = DesignConfig {
        seed: 4,
        ..cfg.clone()
    };
    let e = rayon::ThreadPoolBuilder::new()
        .num_threads(1)
        .build()
        .unwrap()
        .install(|| {
            run_design_resumable(
                &sc,
                &a,
                &b,
                &other,
                &tmp.path().join("x"),
                false,
                Some(&part),
            )
            .unwrap_err()
        });
    assert!(e.to_string().contains("seed"), "{e}");
}

#[test]
fn coarse_to_fine_is_deterministic_and_resumes_in_either_stage() {
    let tmp = tempfile::tempdir().unwrap();
    let (a, b) = demo(tmp.path());
    let mut cfg = DesignConfig {
        grid: 64,
        iters: 60,
        seed: 5,
        ..Default::default()
    };
    cfg.schedule.coarse_until = 0.5;
    cfg.schedule.coarse_min_grid = 32;
    let sc = scene();
    let run = |threads: usize, dir: &Path, cfg: &DesignConfig, resume: Option<&Path>| {
        design_with_threads(threads, &sc, (&a, &b), cfg, dir, resume)
    };
    let one = tmp.path().join("one");
    let two = tmp.path().join("two");
    let s = run(1, &one, &cfg, None);
    // (Too few iterations to converge: this test is about determinism and resuming.)
    assert!(s.completed && s.mesh.is_some());
    // design.json says how much of the optimisation ran on the coarse grid.
    let t = s.timings;
    assert!(
        t.optimize_coarse > 0.0 && t.optimize_coarse < t.optimize,
        "{t:?}"
    );
    run(2, &two, &cfg, None);
    assert!(outputs(&one) == outputs(&two), "1 and 2 threads differ");
    // Stopped in the coarse stage (20 < 30) and in the fine stage (40), then resumed.
    for stop in [20, 40] {
        let part = tmp.path().join(format!("part{stop}"));
        let mut first = cfg.clone();
        first.output.stop_after = stop;
        let s = run(2, &part, &first, None);
        assert!(!s.completed && s.iterations_done == stop, "{stop}: {s:?}");
        let s = run(2, &part, &cfg, Some(&part));
        assert!(s.completed);
        assert!(
            outputs(&part) == outputs(&two),
            "resumed at {stop}: differs"
        );
        assert_eq!(loss_log(&part), loss_log(&two));
    }
    // The coarse stage changes the run: the result is not the single-grid one.
    let single = tmp.path().join("single");
    let mut plain = cfg.clone();
    plain.schedule.coarse_until = 0.0;
    let s = run(2, &single, &plain, None);
    assert_eq!(s.timings.optimize_coarse, 0.0);
    assert!(outputs(&single) != outputs(&two));
}

#[test]
fn baselines_run_and_differ_as_documented() {
    let tmp = tempfile::tempdir().unwrap();
    let (a, b) = demo(tmp.path());
    let sc = scene();
    for method in [Method::Hull, Method::Sar, Method::AutomiaDual] {
        let cfg = DesignConfig {
            grid: 24,
            iters: 200,
            method,
            sar: optimizer::SarConfig {
                iters: 200,
                ..Default::default()
            },
            ..Default::default()
        };
        let out = tmp.path().join(method.name());
        let s = run_design(&sc, &a, &b, &cfg, &out, false).unwrap();
        let m = s.mesh.unwrap();
        assert!(
            m.watertight && m.components >= 1,
            "{}: {m:?}",
            method.name()
        );
        assert!(
            s.iou[0] > 0.6 && s.iou[1] > 0.6,
            "{}: {:?}",
            method.name(),
            s.iou
        );
        let j: serde_json::Value =
            serde_json::from_slice(&std::fs::read(out.join("design.json")).unwrap()).unwrap();
        assert_eq!(j["method"], method.name());
        if method == Method::Sar {
            assert_eq!(j["stabilisers"]["pac"], false);
            assert_eq!(j["stabilisers"]["ivp"], false);
            // Its own schedule and mesh step: 200 iterations, unsmoothed mesh at 0.05.
            assert_eq!(j["config"]["sar"]["iters"], 200);
            assert_eq!(j["iters"], 200);
            assert_eq!(j["config"]["mesh"]["taubin_iterations"], 0);
        }
    }
}

#[test]
fn bad_inputs_are_refused_with_clear_messages() {
    let tmp = tempfile::tempdir().unwrap();
    let (a, b) = demo(tmp.path());
    let sc = scene();
    let out = tmp.path().join("out");
    let cfg = DesignConfig {
        grid: 16,
        iters: 5,
        ..Default::default()
    };
    let corrupt = tmp.path().join("corrupt.png");
    std::fs::write(&corrupt, b"not an image at all").unwrap();
    let e = run_design(&sc, &corrupt, &b, &cfg, &out, false).unwrap_err();
    assert!(
        matches!(e, DesignError::Target(_)) && e.to_string().contains("corrupt.png"),
        "{e}"
    );
    let empty = tmp.path().join("empty.png");
    image::RgbImage::from_pixel(30, 30, image::Rgb([255, 255, 255]))
        .save(&empty)
        .unwrap();
    let e = run_design(&sc, &a, &empty, &cfg, &out, false).unwrap_err();
    assert!(
        e.to_string().contains("empty.png") && e.to_string().contains("empty"),
        "{e}"
    );
    let full = tmp.path().join("full.png");
    let mut img = image::RgbaImage::from_pixel(30, 30, image::Rgba([200, 0, 0, 255]));
    img.put_pixel(0, 0, image::Rgba([200, 0, 0, 250]));
    img.save(&full).unwrap();
    let e = run_design(&sc, &full, &b, &cfg, &out, false).unwrap_err();
    assert!(
        e.to_string().contains("full.png") && e.to_string().contains("fills"),
        "{e}"
    );
    for grid in [8, 600] {
        let e = run_design(
            &sc,
            &a,
            &b,
            &DesignConfig {
                grid,
                ..cfg.clone()
            },
            &out,
            false,
        )
        .unwrap_err();
        assert!(
            e.to_string().contains("grid") && e.to_string().contains("16–512"),
            "{e}"
        );
    }
    let mut nan = cfg.clone();
    nan.shape_loss.fill = f32::NAN;
    let e = run_design(&sc, &a, &b, &nan, &out, false).unwrap_err();
    assert!(
        e.to_string().contains("shape_loss.fill") && e.to_string().contains("non-finite"),
        "{e}"
    );
    assert!(!out.join("design.ply").exists());
}
