//! What this machine's memory allows the optimizer's two kinds of per-iteration work, for a
//! roofline-style estimate (PERFORMANCE.md, "Session 10"): the streaming rate of full-grid
//! passes, and the rate of random trilinear stencils (8 corners) over a 128³ grid of f32,
//! which is what every ray point of the march and of the gradient scatter touches.
//!
//! `cargo run --release -p optimizer --example bench_memory [-- --threads N]`

use rayon::prelude::*;
use std::time::Instant;

fn main() {
    let threads = std::env::args()
        .skip_while(|a| a != "--threads")
        .nth(1)
        .and_then(|t| t.parse::<usize>().ok());
    if let Some(t) = threads {
        rayon::ThreadPoolBuilder::new()
            .num_threads(t)
            .build_global()
            .expect("thread pool");
    }
    let threads = rayon::current_num_threads();

    // Streaming read: sum a 1 GiB array, best of 3.
    let len = 256 << 20;
    let big: Vec<f32> = (0..len).map(|i| (i % 7) as f32).collect();
    let mut best = f64::MAX;
    for _ in 0..3 {
        let t = Instant::now();
        let s: f32 = big.par_chunks(1 << 16).map(|c| c.iter().sum::<f32>()).sum();
        std::hint::black_box(s);
        best = best.min(t.elapsed().as_secs_f64());
    }
    println!(
        "streaming read: {:.1} GB/s ({threads} threads)",
        (len * 4) as f64 / best / 1e9
    );
    drop(big);

    // Random 8-corner stencils over a 128³ f32 grid (8 MiB), independent of each other.
    let n = 128usize;
    let grid: Vec<f32> = (0..n * n * n).map(|i| i as f32).collect();
    let stencils = 50_000_000usize;
    let span = grid.len() - n * n - n - 2;
    let t = Instant::now();
    let s: f32 = (0..stencils)
        .into_par_iter()
        .with_min_len(1 << 14)
        .map(|k| {
            let mut h = (k as u64).wrapping_mul(0x9E37_79B9_7F4A_7C15);
            h ^= h >> 29;
            let i0 = h as usize % span;
            let corners = [
                i0,
                i0 + 1,
                i0 + n,
                i0 + n + 1,
                i0 + n * n,
                i0 + n * n + 1,
                i0 + n * n + n,
                i0 + n * n + n + 1,
            ];
            corners.iter().map(|&i| grid[i]).sum::<f32>()
        })
        .sum();
    std::hint::black_box(s);
    let e = t.elapsed().as_secs_f64();
    println!(
        "random 8-corner stencils over a 128³ f32 grid: {:.0} M/s ({:.1} ns each per thread)",
        stencils as f64 / e / 1e6,
        e * threads as f64 / stencils as f64 * 1e9
    );

    // Dependent loads over the same 8 MiB (the latency no independent work hides).
    let mut next: Vec<u32> = (0..grid.len() as u32).collect();
    let mut x = 88_172_645_463_325_252u64;
    for i in (1..next.len()).rev() {
        x ^= x << 13;
        x ^= x >> 7;
        x ^= x << 17;
        next.swap(i, (x % (i as u64 + 1)) as usize);
    }
    let steps = 20_000_000;
    let t = Instant::now();
    let mut p = 0usize;
    for _ in 0..steps {
        p = next[p] as usize;
    }
    std::hint::black_box(p);
    println!(
        "dependent loads over 8 MiB: {:.1} ns each",
        t.elapsed().as_secs_f64() / steps as f64 * 1e9
    );
}
