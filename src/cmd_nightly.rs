//! `mia nightly`: bench + report + history, exiting 1 when a metric regressed.

use crate::GlobalArgs;
use anyhow::Result;
use clap::Args;
use std::path::PathBuf;

#[derive(Args, Debug)]
pub struct NightlyArgs {
    /// Suite file (TOML).
    #[arg(long, default_value = "scenes/suites/nightly.toml")]
    pub suite: PathBuf,
    /// History file (JSON lines, one per night); created when missing, never truncated.
    #[arg(long)]
    pub history: PathBuf,
    /// Report folder (index.html); the bench runs in OUT/bench.
    #[arg(long)]
    pub out: PathBuf,
    /// Continue tonight's interrupted bench instead of starting over.
    #[arg(long)]
    pub resume: bool,
}

pub fn run(global: &GlobalArgs, args: &NightlyArgs) -> Result<()> {
    let mut meta =
        reports::RunMeta::detect(std::path::Path::new("."), rayon::current_num_threads());
    meta.command = std::env::args().collect::<Vec<_>>().join(" ");
    meta.suite_file = args.suite.display().to_string();
    let outcome = pipeline::nightly::run_nightly(&pipeline::nightly::NightlyOptions {
        suite: args.suite.clone(),
        history: args.history.clone(),
        out: args.out.clone(),
        resume: args.resume,
        progress: !global.quiet,
        meta,
    })?;
    let r = &outcome.report;
    if !global.quiet {
        println!("report: {}", r.index.display());
        println!("history: {} (one line appended)", args.history.display());
    }
    for g in &r.regressions {
        eprintln!("regression: {g}");
    }
    anyhow::ensure!(
        r.regressions.is_empty(),
        "{} metric(s) regressed since the last night",
        r.regressions.len()
    );
    Ok(())
}
