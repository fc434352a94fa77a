//! `mia`: the command line. It parses arguments and calls the library crates; all logic lives
//! in the crates.

use anyhow::{Context, Result};
use clap::{Args, Parser, Subcommand};
use std::path::PathBuf;
use std::process::ExitCode;

mod cmd_bench;
mod cmd_dataset;
mod cmd_demo;
mod cmd_design;
mod cmd_eval;
mod cmd_export;
mod cmd_mitsuba;
mod cmd_nightly;
mod cmd_render;
mod cmd_report;
mod cmd_verify;
mod commands;

#[derive(Parser, Debug)]
#[command(
    name = "mia",
    version,
    about = "Mirror illusion art: design an object that shows picture A directly and picture B \
             in a mirror, verify it with a path tracer, and measure it",
    propagate_version = true
)]
pub struct Cli {
    #[command(flatten)]
    pub global: GlobalArgs,
    #[command(subcommand)]
    pub command: Command,
}

#[derive(Args, Debug, Clone)]
pub struct GlobalArgs {
    /// Print nothing but errors and warnings (no progress bars, no tables).
    #[arg(long, short, global = true)]
    pub quiet: bool,
    /// Worker threads, 1 to 256 (default: all cores).
    #[arg(long, global = true, value_name = "N")]
    pub threads: Option<usize>,
}

#[derive(Subcommand, Debug)]
pub enum Command {
    /// Validate and inspect scene files.
    #[command(subcommand)]
    Scene(SceneCommand),
    /// Design a mirror-illusion object from two pictures (AutoMIA or a baseline): a
    /// watertight, vertex-coloured mesh (design.ply/.obj), the voxel grid (.npy), previews
    /// of the printed mesh, design.json and a checkpoint to --resume from.
    Design(cmd_design::DesignArgs),
    /// Write a Mirror-2D-like benchmark set of image pairs (Latin letters, digits, CJK
    /// characters, emoji, shapes) with manifest.json and manifest.csv.
    Dataset(cmd_dataset::DatasetArgs),
    /// Write a design as a print file: millimetres, z up, standing on the bed (3MF with
    /// colour, OBJ, PLY or VRML 2.0), in full colour or quantised to filaments
    /// (--filaments K, --palette); checks parts, tipping, walls and overhangs.
    Export(cmd_export::ExportArgs),
    /// Render a mesh in a scene with the path tracer: per sampled viewer angle, the direct,
    /// mirror and hero views as multi-layer EXR (rgb, albedo, tag.direct, tag.mirror, depth,
    /// normal, variance) and sRGB PNG, plus render.json.
    Render(cmd_render::RenderArgs),
    /// Write a static, offline HTML report of a bench folder: comparison and ablation tables
    /// (mean ± 95% CI beside the paper's values), SVG plots, a gallery with error maps,
    /// printability and run metadata; with --history, trends and regression flags.
    Report(cmd_report::ReportArgs),
    /// Measure a design's path-traced renders: SS, CS, NL per view and angle, SL and
    /// printability of the mesh, beside the design-time scores, time and memory; writes
    /// metrics.json.
    Eval(cmd_eval::EvalArgs),
    /// Render any mesh (ours or another tool's) and say per view and angle whether the
    /// illusion holds, and why not; exits 1 when a view is poor.
    Verify(cmd_verify::VerifyArgs),
    /// Run a benchmark suite (pairs × configs) into results.jsonl and the paper's tables;
    /// `mia bench merge DIR` joins shards.
    Bench(cmd_bench::BenchArgs),
    /// Run the whole pipeline on a built-in pair: design, path-trace, evaluate, report.
    Demo(cmd_demo::DemoArgs),
    /// Nightly quality job: bench a suite, write the report with past nights' trends, append
    /// tonight to the history; exits 1 when a metric regressed beyond its confidence interval.
    Nightly(cmd_nightly::NightlyArgs),
    /// Cross-check the path tracer against Mitsuba 3: export scenes, compare renders with
    /// statistics, time both renderers.
    #[command(subcommand)]
    Mitsuba(cmd_mitsuba::MitsubaCommand),
}

#[derive(Subcommand, Debug)]
pub enum SceneCommand {
    /// Validate a scene and print the direct, mirror and hero cameras for K sampled angles,
    /// with warnings where the mirror is too small or the object hides its own reflection.
    Check(SceneCheckArgs),
}

#[derive(Args, Debug)]
pub struct SceneCheckArgs {
    /// Scene file (TOML).
    pub file: PathBuf,
    /// Print JSON instead of a table.
    #[arg(long)]
    pub json: bool,
    /// Number of sampled viewer angles (default: the scene's `viewer.angles`).
    #[arg(long, value_name = "K")]
    pub angles: Option<usize>,
    /// Seed of the angle sampling (default: the scene's `render.seed`).
    #[arg(long)]
    pub seed: Option<u64>,
}

/// The most worker threads `--threads` accepts: far more than any machine this runs on has
/// cores, few enough that starting them costs milliseconds (10,000 threads made a 16 px
/// render take a minute).
pub const MAX_THREADS: usize = 256;

fn run(cli: Cli) -> Result<()> {
    if let Some(n) = cli.global.threads {
        anyhow::ensure!(
            (1..=MAX_THREADS).contains(&n),
            "--threads must be between 1 and {MAX_THREADS} (got {n})"
        );
        rayon::ThreadPoolBuilder::new()
            .num_threads(n)
            .build_global()
            .context("cannot set up the thread pool")?;
    }
    match cli.command {
        Command::Scene(SceneCommand::Check(args)) => commands::scene_check(&cli.global, &args),
        Command::Dataset(args) => cmd_dataset::run(&cli.global, &args),
        Command::Design(args) => cmd_design::run(&cli.global, &args),
        Command::Export(args) => cmd_export::run(&cli.global, &args),
        Command::Render(args) => cmd_render::run(&cli.global, &args),
        Command::Report(args) => cmd_report::run(&cli.global, &args),
        Command::Eval(args) => cmd_eval::run(&cli.global, &args),
        Command::Verify(args) => cmd_verify::run(&cli.global, &args),
        Command::Bench(args) => cmd_bench::run(&cli.global, &args),
        Command::Demo(args) => cmd_demo::run(&cli.global, &args),
        Command::Nightly(args) => cmd_nightly::run(&cli.global, &args),
        Command::Mitsuba(cmd) => cmd_mitsuba::run(&cli.global, &cmd),
    }
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    match run(cli) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {}", pipeline::error_text(&e));
            ExitCode::from(1)
        }
    }
}
