//! `mia report`: the static HTML quality report of a bench folder.

use crate::GlobalArgs;
use anyhow::Result;
use clap::Args;
use reports::{ReportConfig, RunMeta};
use std::path::PathBuf;

#[derive(Args, Debug)]
pub struct ReportArgs {
    /// Bench folder holding results.jsonl and the design/render folders its records name.
    #[arg(long, value_name = "BDIR")]
    pub bench: PathBuf,
    /// Output folder; gets index.html and assets/ (images, thumbnails, error maps, SVG plots).
    #[arg(long, value_name = "RDIR")]
    pub out: PathBuf,
    /// Nightly history (JSON lines): plotted, and this run is checked against it for
    /// regressions. Read only; `mia nightly` appends to it.
    #[arg(long, value_name = "FILE")]
    pub history: Option<PathBuf>,
    /// Report settings (TOML; see reports::ReportConfig for the keys and defaults).
    #[arg(long, value_name = "FILE")]
    pub config: Option<PathBuf>,
    /// The suite file the bench ran, recorded in the run metadata.
    #[arg(long, value_name = "FILE")]
    pub suite: Option<PathBuf>,
}

pub fn run(global: &GlobalArgs, args: &ReportArgs) -> Result<()> {
    let cfg = match &args.config {
        Some(path) => ReportConfig::load(path)?,
        None => ReportConfig::default(),
    };
    let mut meta = RunMeta::detect(std::path::Path::new("."), rayon::current_num_threads());
    meta.versions
        .insert("mia".into(), env!("CARGO_PKG_VERSION").into());
    if let Some(suite) = &args.suite {
        meta.suite_file = suite.display().to_string();
    }
    let summary = reports::write_report_with(
        &args.bench,
        &args.out,
        args.history.as_deref(),
        &meta,
        &cfg,
        !global.quiet,
    )?;
    for m in &summary.missing {
        eprintln!(
            "warning: {}: missing or unreadable: {m}",
            args.bench.display()
        );
    }
    for r in &summary.regressions {
        eprintln!("warning: regression: {r}");
    }
    if !global.quiet {
        println!(
            "{}: {} records ({} failed) of {} pairs, {} images, {} plots, {} designs not \
             printable{}",
            summary.index.display(),
            summary.records,
            summary.failed,
            summary.pairs,
            summary.images,
            summary.plots,
            summary.printability_failures,
            if args.history.is_some() {
                format!(", {} regressions", summary.regressions.len())
            } else {
                String::new()
            }
        );
    }
    Ok(())
}
