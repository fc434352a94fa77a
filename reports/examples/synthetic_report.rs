//! Writes a synthetic bench folder and its report, to look at the page without running a
//! benchmark: `cargo run -p reports --release --example synthetic_report -- OUT_DIR`
//! `[PAIRS ANGLES SIZE]` (writes OUT_DIR/bench and OUT_DIR/report/index.html).

use reports::synthetic::{write_bench, SyntheticBench};
use std::path::PathBuf;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let out = PathBuf::from(
        std::env::args()
            .nth(1)
            .ok_or("usage: synthetic_report OUT_DIR")?,
    );
    let bench = out.join("bench");
    let arg = |i: usize, default: usize| -> Result<usize, Box<dyn std::error::Error>> {
        Ok(match std::env::args().nth(i) {
            Some(v) => v.parse()?,
            None => default,
        })
    };
    let mut spec = SyntheticBench {
        angles: arg(3, 3)?,
        size: arg(4, 48)? as u32,
        omit: vec!["renders/digit-7/c-PAC/angle01_hero.png".into()],
        ..SyntheticBench::default()
    };
    let pairs = arg(2, 2)?;
    let categories = ["digit", "latin", "shape"];
    spec.pairs
        .extend((2..pairs).map(|i| (format!("pair-{i:03}"), categories[i % 3].to_string())));
    spec.pairs.truncate(pairs);
    write_bench(&bench, &spec)?;
    let start = std::time::Instant::now();
    let meta = reports::RunMeta::detect(std::path::Path::new("."), rayon::current_num_threads());
    let summary = reports::write_report(&bench, &out.join("report"), None, &meta)?;
    println!(
        "{}: {} images, {} plots in {:.2} s",
        summary.index.display(),
        summary.images,
        summary.plots,
        start.elapsed().as_secs_f64()
    );
    Ok(())
}
