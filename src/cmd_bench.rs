//! `mia bench`: run a benchmark suite into results.jsonl and the paper's tables.

use crate::GlobalArgs;
use anyhow::{Context, Result};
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
    /// Join the results-shard-I-of-N.jsonl files of one or several bench folders into
    /// results.jsonl and write the tables. Every shard 1..N must be there and complete
    /// (else the error names the missing ones), and every record of the same suite and build.
    Merge {
        /// Bench folders holding the shard results (for example one per cluster node).
        #[arg(required = true)]
        dirs: Vec<PathBuf>,
        /// Folder for results.jsonl and the tables (default: the first folder).
        #[arg(long)]
        out: Option<PathBuf>,
        /// Merge what is there even when shards are missing or incomplete (and say which).
        #[arg(long)]
        allow_partial: bool,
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
    /// Run only shard i of n, 1 ≤ i ≤ n (like Slurm array task ids), e.g. 1/4; results go to
    /// results-shard-i-of-n.jsonl.
    #[arg(long, value_name = "i/n")]
    pub shard: Option<String>,
    /// Continue a previous run in the same folder: skip finished jobs, rerun failed ones
    /// (their error records are replaced); with --slurm, submit only the missing shards.
    #[arg(long)]
    pub resume: bool,
    #[command(flatten)]
    pub slurm: SlurmArgs,
}

#[derive(Args, Debug)]
pub struct SlurmArgs {
    /// Run the suite as a Slurm job array, one task per shard: writes OUT/slurm/array.sbatch,
    /// submits it with sbatch and records the job in OUT/slurm/job.json.
    #[arg(long)]
    pub slurm: bool,
    /// Array tasks (shards) [default: one per job, at most 100].
    #[arg(long, requires = "slurm", value_name = "N")]
    pub tasks: Option<usize>,
    /// Slurm partition [default: the cluster's].
    #[arg(long, requires = "slurm", value_name = "P")]
    pub partition: Option<String>,
    /// Time limit per task, HH:MM:SS [default: estimated from measured jobs × 1.5, else the
    /// partition's].
    #[arg(long, requires = "slurm", value_name = "HH:MM:SS")]
    pub time: Option<String>,
    /// CPUs per task (mia uses as many threads).
    #[arg(long, requires = "slurm", value_name = "C")]
    pub cpus_per_task: Option<u32>,
    /// Memory per task, e.g. 2G [default: estimated from measured jobs × 1.3, else the
    /// partition's].
    #[arg(long, requires = "slurm", value_name = "M")]
    pub mem: Option<String>,
    /// Wait for the array job (polling squeue), then merge and print the tables; failed or
    /// timed-out tasks are listed with their logs.
    #[arg(long, requires = "slurm")]
    pub wait: bool,
    /// Only write the script and print the plan (tasks, estimated time and memory per task).
    #[arg(long, requires = "slurm")]
    pub dry_run: bool,
    /// results.jsonl of earlier runs to estimate per-task time and memory from (repeatable).
    #[arg(long, requires = "slurm", value_name = "FILE")]
    pub estimate_from: Vec<PathBuf>,
    /// Seconds between squeue polls with --wait.
    #[arg(long, requires = "slurm", default_value_t = 10.0, value_name = "S")]
    pub poll_seconds: f64,
}

pub fn run(global: &GlobalArgs, args: &BenchArgs) -> Result<()> {
    if let Some(BenchCommand::Merge {
        dirs,
        out,
        allow_partial,
    }) = &args.command
    {
        let m = pipeline::shards::merge(dirs, out.as_deref(), *allow_partial)?;
        for p in &m.partial {
            eprintln!("warning: merged without: {p}");
        }
        if !global.quiet {
            print_merge(&m)?;
        }
        return Ok(());
    }
    let (Some(suite), Some(out)) = (&args.run.suite, &args.run.out) else {
        anyhow::bail!("`mia bench` needs --suite FILE and --out DIR (or `mia bench merge DIR`)");
    };
    if args.run.slurm.slurm {
        return run_slurm(global, args, suite, out);
    }
    let shard = args
        .run
        .shard
        .as_deref()
        .map(pipeline::shards::parse_shard)
        .transpose()?;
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
    anyhow::ensure!(
        summary.failed == 0,
        "{} of {} jobs run failed (error records in {}); `--resume` reruns them",
        summary.failed,
        summary.ran,
        summary.results.display()
    );
    Ok(())
}

fn print_merge(m: &pipeline::shards::MergeSummary) -> Result<()> {
    println!(
        "merged {} records ({} failed) into {}",
        m.records,
        m.failed,
        m.results.display()
    );
    println!("{}", std::fs::read_to_string(&m.tables_md)?);
    Ok(())
}

fn run_slurm(
    global: &GlobalArgs,
    args: &BenchArgs,
    suite: &std::path::Path,
    out: &std::path::Path,
) -> Result<()> {
    let s = &args.run.slurm;
    anyhow::ensure!(
        args.run.shard.is_none(),
        "--slurm makes the shards itself: drop --shard (or use --tasks N)"
    );
    anyhow::ensure!(
        s.poll_seconds.is_finite() && s.poll_seconds > 0.0,
        "--poll-seconds must be a positive number"
    );
    let opts = pipeline::slurm::SlurmOptions {
        suite: suite.to_path_buf(),
        out_dir: out.to_path_buf(),
        tasks: s.tasks,
        resources: pipeline::slurm::script::TaskResources {
            partition: s.partition.clone(),
            time: s.time.clone(),
            cpus_per_task: s.cpus_per_task,
            mem: s.mem.clone(),
        },
        wait: s.wait,
        dry_run: s.dry_run,
        resume: args.run.resume,
        mia: std::env::current_exe().context("cannot locate the mia executable")?,
        estimate_from: s.estimate_from.clone(),
        poll: std::time::Duration::from_secs_f64(s.poll_seconds),
        progress: !global.quiet,
    };
    let o = pipeline::slurm::run_slurm(&opts)?;
    if global.quiet {
        return Ok(());
    }
    println!("array script: {} ({} tasks)", o.script.display(), o.tasks);
    match &o.estimate {
        Some(e) => {
            println!("estimate per task (from measured jobs):");
            for b in &e.basis {
                println!("  {b}");
            }
            println!(
                "  longest task {:.0} s ({} jobs), peak memory {:.0} MB; {:.1} task-hours in all; \
                 limits asked: --time {} --mem {}",
                e.max_time_s(),
                e.tasks.iter().map(|t| t.jobs).max().unwrap_or(0),
                e.max_mem_bytes() / 1e6,
                e.total_time_s() / 3600.0,
                s.time.as_deref().unwrap_or(&e.time_limit),
                s.mem.as_deref().unwrap_or(&e.mem_limit),
            );
        }
        None => println!(
            "no measured jobs to estimate from (pass --estimate-from results.jsonl): the \
             tasks get the partition's default time and memory"
        ),
    }
    if let Some(id) = &o.job_id {
        println!("submitted job {id} (array tasks {:?})", o.submitted);
    } else if s.dry_run {
        println!(
            "dry run: nothing submitted (`sbatch {}` submits it)",
            o.script.display()
        );
    }
    if let Some(m) = &o.merged {
        print_merge(m)?;
    }
    Ok(())
}
