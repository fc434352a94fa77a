//! `mia bench`: run a benchmark suite into results.jsonl and the paper's tables.

use crate::GlobalArgs;
use anyhow::Result;
use clap::{Args, Subcommand};
use std::path::PathBuf;

#[derive(Args, Debug)]
#[command(args_conflicts_with_subcommands = true)]
pub struct BenchArgs {
    #[command(subcommand)]
    pub command: Option<BenchCommand>,
    #[command(flatten)]
    pub run: BenchRunArgs,
}

#[derive(Subcommand, Debug)]
pub enum BenchCommand {
    /// Join the results-shard-*.jsonl files of a bench folder into results.jsonl and write
    /// the tables.
    Merge {
        /// Bench folder holding the shard results.
        dir: PathBuf,
    },
}

#[derive(Args, Debug)]
pub struct BenchRunArgs {
    /// Suite file (TOML), for example scenes/suites/quick.toml.
    #[arg(long)]
    pub suite: Option<PathBuf>,
    /// Bench output folder.
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Run only shard i of n (0-based), e.g. 0/4; results go to results-shard-i-of-n.jsonl.
    #[arg(long, value_name = "i/n")]
    pub shard: Option<String>,
    /// Continue a previous run in the same folder, skipping finished (pair, config) jobs.
    #[arg(long)]
    pub resume: bool,
}

pub fn run(global: &GlobalArgs, args: &BenchArgs) -> Result<()> {
    if let Some(BenchCommand::Merge { dir }) = &args.command {
        let (out, n) = pipeline::bench::merge_shards(dir)?;
        if !global.quiet {
            println!("merged {n} records into {}", out.display());
            println!("{}", std::fs::read_to_string(dir.join("tables.md"))?);
        }
        return Ok(());
    }
    let (Some(suite), Some(out)) = (&args.run.suite, &args.run.out) else {
        anyhow::bail!("`mia bench` needs --suite FILE and --out DIR (or `mia bench merge DIR`)");
    };
    let shard = args
        .run
        .shard
        .as_deref()
        .map(pipeline::suite::parse_shard)
        .transpose()
        .map_err(anyhow::Error::msg)?;
    let summary = pipeline::bench::run_bench(&pipeline::bench::BenchOptions {
        suite: suite.clone(),
        out_dir: out.clone(),
        shard,
        resume: args.run.resume,
        progress: !global.quiet,
    })?;
    if !global.quiet {
        println!(
            "{} jobs run, {} skipped, {} failed; results in {}",
            summary.ran,
            summary.skipped,
            summary.failed,
            summary.results.display()
        );
        if let Some(md) = &summary.tables_md {
            println!("{}", std::fs::read_to_string(md)?);
        }
    }
    Ok(())
}
