//! `mia`: the command line. It parses arguments and calls the library crates; all logic lives
//! in the crates.

use anyhow::{Context, Result};
use clap::{Args, Parser, Subcommand};
use std::path::PathBuf;
use std::process::ExitCode;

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
    /// Worker threads (default: all cores).
    #[arg(long, global = true, value_name = "N")]
    pub threads: Option<usize>,
}

#[derive(Subcommand, Debug)]
pub enum Command {
    /// Validate and inspect scene files.
    #[command(subcommand)]
    Scene(SceneCommand),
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

fn run(cli: Cli) -> Result<()> {
    if let Some(n) = cli.global.threads {
        anyhow::ensure!(n >= 1, "--threads must be at least 1");
        rayon::ThreadPoolBuilder::new()
            .num_threads(n)
            .build_global()
            .context("cannot set up the thread pool")?;
    }
    match cli.command {
        Command::Scene(SceneCommand::Check(args)) => commands::scene_check(&cli.global, &args),
    }
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    match run(cli) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e:#}");
            ExitCode::from(1)
        }
    }
}
