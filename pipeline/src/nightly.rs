//! `mia nightly`: bench a suite, write its report with the history of past nights, append
//! tonight to the history, and say whether any metric regressed (so a scheduler can alert).

use crate::bench::{run_bench, BenchOptions};
use anyhow::Result;
use std::path::{Path, PathBuf};

#[derive(Debug, Clone)]
pub struct NightlyOptions {
    pub suite: PathBuf,
    pub history: PathBuf,
    /// Report folder; the bench runs in `out/bench`.
    pub out: PathBuf,
    /// Continue an interrupted night's bench.
    pub resume: bool,
    pub progress: bool,
    pub meta: reports::RunMeta,
}

#[derive(Debug)]
pub struct NightlyOutcome {
    pub report: reports::ReportSummary,
    pub bench_dir: PathBuf,
}

pub fn run_nightly(opts: &NightlyOptions) -> Result<NightlyOutcome> {
    let bench_dir = opts.out.join("bench");
    run_bench(&BenchOptions {
        suite: opts.suite.clone(),
        out_dir: bench_dir.clone(),
        shard: None,
        resume: opts.resume,
        progress: opts.progress,
    })?;
    let report = reports::write_report(&bench_dir, &opts.out, Some(&opts.history), &opts.meta)?;
    // The report reads the history; tonight's line goes in only after it was written, so an
    // interrupted night never leaves a line without its report.
    reports::history::append(&opts.history, &report.entry)?;
    Ok(NightlyOutcome { report, bench_dir })
}

/// The history file's default place beside a report folder.
pub fn default_history(out: &Path) -> PathBuf {
    out.join("history.jsonl")
}
