//! Benchmark of `run_design` on the built-in demo pair (disk / star), or the pair given by
//! `--pair A B`, in the default scene: prints wall time, per-stage timings, the optimiser's
//! per-phase times, peak RSS, design-time IoU and mesh counts per run, then the median wall
//! time.
//!
//! `cargo run --release -p optimizer --example bench_design -- --grid 128 [--runs 3]
//!  [--iters N] [--method automia|automia-dual|sar|hull] [--out DIR] [--config FILE]
//!  [--pair FRONT MIRROR]`

use optimizer::{run_design, DesignConfig, Method};
use scenes::Scene;
use std::path::{Path, PathBuf};
use std::time::Instant;

fn main() {
    if let Err(e) = run() {
        eprintln!("error: {e}");
        std::process::exit(1);
    }
}

// Any error, printed by `main`: an example needs no error type of its own.
fn run() -> Result<(), Box<dyn std::error::Error>> {
    let mut cfg = DesignConfig::default();
    let mut runs = 1usize;
    let mut out: Option<PathBuf> = None;
    let mut pair: Option<(PathBuf, PathBuf)> = None;
    let mut args = std::env::args().skip(1);
    while let Some(a) = args.next() {
        let mut value = || args.next().ok_or(format!("{a} needs a value"));
        match a.as_str() {
            "--grid" => cfg.grid = value()?.parse().map_err(|e| format!("--grid: {e}"))?,
            "--iters" => cfg.iters = value()?.parse().map_err(|e| format!("--iters: {e}"))?,
            "--runs" => runs = value()?.parse().map_err(|e| format!("--runs: {e}"))?,
            "--seed" => cfg.seed = value()?.parse().map_err(|e| format!("--seed: {e}"))?,
            "--method" => {
                let v = value()?;
                cfg.method = Method::parse(&v).ok_or(format!("--method: unknown method {v}"))?
            }
            "--out" => out = Some(PathBuf::from(value()?)),
            "--pair" => {
                let front = PathBuf::from(value()?);
                let mirror = PathBuf::from(args.next().ok_or("--pair needs two images")?);
                pair = Some((front, mirror));
            }
            "--config" => {
                let p = value()?;
                let text = std::fs::read_to_string(&p).map_err(|e| format!("{p}: {e}"))?;
                let mut c = DesignConfig::from_toml(&text).map_err(|e| format!("{p}: {e}"))?;
                c.grid = cfg.grid;
                cfg = c;
            }
            other => return Err(format!("unknown argument {other}").into()),
        }
    }
    let scene = Scene::parse(
        include_str!("../../scenes/desk_mirror.toml"),
        Path::new("scenes/desk_mirror.toml"),
    )?;
    let tmp = tempfile::tempdir()?;
    // The demo pair goes beside the runs with `--out`, so that `mia eval` can read the
    // targets their design.json names; else into a folder removed at the end.
    let (a, b) = match (pair, &out) {
        (Some(p), _) => p,
        (None, Some(o)) => {
            std::fs::create_dir_all(o)?;
            dataset::demo::write_demo_pair(o, 256)?
        }
        (None, None) => dataset::demo::write_demo_pair(tmp.path(), 256)?,
    };
    println!(
        "bench_design: grid {}³, {} iterations, method {}, {} threads, {} run(s)",
        cfg.grid,
        cfg.iters,
        cfg.method.name(),
        rayon::current_num_threads(),
        runs
    );
    let mut walls = Vec::new();
    for r in 0..runs {
        let dir = match &out {
            Some(o) => o.join(format!("run{r}")),
            None => tmp.path().join(format!("run{r}")),
        };
        optimizer::phases::reset();
        let t = Instant::now();
        let s = run_design(&scene, &a, &b, &cfg, &dir, false)?;
        let wall = t.elapsed().as_secs_f64();
        walls.push(wall);
        let m = s.mesh.unwrap();
        println!(
            "run {r}: wall {wall:.2} s (targets {:.2}, optimize {:.2} of which coarse grid {:.2}, mesh {:.2}), peak RSS {:.0} MB, \
             IoU direct {:.4} mirror {:.4} (printed mesh {:.4}/{:.4}), colour error {:.4}/{:.4} (printed mesh {:.4}/{:.4}), mesh {} v {} t, {} component(s), watertight {}",
            s.timings.targets,
            s.timings.optimize,
            s.timings.optimize_coarse,
            s.timings.mesh,
            s.peak_rss_bytes as f64 / 1e6,
            s.iou[0],
            s.iou[1],
            s.mesh_iou[0],
            s.mesh_iou[1],
            s.colour_error[0],
            s.colour_error[1],
            s.mesh_colour_error[0],
            s.mesh_colour_error[1],
            m.vertices,
            m.triangles,
            m.components,
            m.watertight
        );
        let rep = optimizer::phases::report();
        let sum: f64 = rep.seconds.iter().map(|p| p.1).sum();
        println!(
            "  optimiser phases (wall s, share of their sum {sum:.2} s; per iteration: live \
             share {:.3}, {:.0} recorded ray points):",
            rep.live_share, rep.points
        );
        for (name, secs) in rep.seconds {
            println!(
                "    {name:32} {secs:7.2} s {:5.1}%",
                100.0 * secs / sum.max(1e-9)
            );
        }
        let mesh_sum: f64 = rep.mesh_seconds.iter().map(|p| p.1).sum();
        println!("  mesh step parts (wall s, their sum {mesh_sum:.2} s):");
        for (name, secs) in rep.mesh_seconds {
            println!("    {name:42} {secs:7.2} s");
        }
    }
    walls.sort_by(f64::total_cmp);
    println!(
        "median wall {:.2} s over {} run(s); peak RSS {:.0} MB",
        walls[walls.len() / 2],
        walls.len(),
        optimizer::peak_rss_bytes() as f64 / 1e6
    );
    Ok(())
}
