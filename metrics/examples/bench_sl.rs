//! Time of the SL metric (`metrics::smooth_level`) on a mesh file, and its value to the bit,
//! so a change to the metric's code can be checked for speed and for the same result.
//!
//! `cargo run --release -p metrics --example bench_sl -- MESH.ply [--extent M] [--runs N]`
//! (`--extent`: the design cube's side in metres, default 0.07 as `scenes/desk_mirror.toml`).

use metrics::{smooth_level, SlConfig};
use std::path::PathBuf;
use std::time::Instant;

fn main() {
    if let Err(e) = run() {
        eprintln!("error: {e}");
        std::process::exit(1);
    }
}

// Any error, printed by `main`: an example needs no error type of its own.
fn run() -> Result<(), Box<dyn std::error::Error>> {
    let mut mesh: Option<PathBuf> = None;
    let (mut extent, mut runs) = (0.07f64, 3usize);
    let mut args = std::env::args().skip(1);
    while let Some(a) = args.next() {
        let mut value = || args.next().ok_or(format!("{a} needs a value"));
        match a.as_str() {
            "--extent" => extent = value()?.parse().map_err(|e| format!("--extent: {e}"))?,
            "--runs" => runs = value()?.parse().map_err(|e| format!("--runs: {e}"))?,
            _ if mesh.is_none() => mesh = Some(PathBuf::from(a)),
            other => return Err(format!("unknown argument {other}").into()),
        }
    }
    let path = mesh.ok_or("usage: bench_sl MESH.ply [--extent M] [--runs N]")?;
    let mesh = scenes::read_mesh(&path)?;
    let cfg = SlConfig::for_extent(extent);
    let mut times = Vec::new();
    for r in 0..runs.max(1) {
        let t = Instant::now();
        let s = smooth_level(&mesh, &cfg);
        let secs = t.elapsed().as_secs_f64();
        println!(
            "run {r}: {secs:.3} s, SL {} (bits {:016x}), {} centres, {} triangles, {} threads",
            s.sl,
            s.sl.to_bits(),
            s.centres,
            mesh.triangles.len(),
            rayon::current_num_threads()
        );
        times.push(secs);
    }
    times.sort_by(f64::total_cmp);
    println!(
        "median {:.3} s over {} run(s)",
        times[times.len() / 2],
        times.len()
    );
    Ok(())
}
