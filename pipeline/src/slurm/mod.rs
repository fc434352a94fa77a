//! `mia bench --slurm`: a suite as one Slurm job array, one array task per shard. The
//! submitter prepares the bench folder once (the generated dataset, `suite.json`), writes
//! `B/slurm/array.sbatch`, submits it with `sbatch --parsable` and records the job in
//! `B/slurm/job.json`. With `wait` it polls `squeue` until the job has left the queue, then
//! checks every shard's results file: complete shards are merged into `results.jsonl` and the
//! tables; failed, cancelled or timed-out tasks are listed by id with their log, and
//! `resume` resubmits only the shards that are missing or short of jobs.

pub mod estimate;
pub mod queue;
pub mod script;

use crate::bench::suite_pairs;
use crate::shards::{self, MergeSummary, RunPlan, Shard, ShardProgress};
use crate::suite::{PairSpec, Suite};
use anyhow::{Context, Result};
use estimate::{Estimate, Margins};
use script::{ArrayScript, TaskResources};
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};
use std::time::{Duration, SystemTime, UNIX_EPOCH};

/// Array tasks when `--tasks` is not given: one per job, at most this many.
pub const DEFAULT_MAX_TASKS: usize = 100;
/// Seconds between two `squeue` polls when waiting (default of [`SlurmOptions::poll`]).
pub const DEFAULT_POLL: Duration = Duration::from_secs(10);

#[derive(Debug, Clone)]
pub struct SlurmOptions {
    pub suite: PathBuf,
    pub out_dir: PathBuf,
    /// Array tasks (shards); default `min(jobs, DEFAULT_MAX_TASKS)`, on resume the
    /// submitted run's.
    pub tasks: Option<usize>,
    pub resources: TaskResources,
    pub wait: bool,
    pub dry_run: bool,
    pub resume: bool,
    /// The `mia` executable the tasks run (an absolute path every node can reach).
    pub mia: PathBuf,
    /// Results files of earlier runs to estimate per-task time and memory from (the bench
    /// folder's own shard files are used too).
    pub estimate_from: Vec<PathBuf>,
    pub poll: Duration,
    pub progress: bool,
}

/// `B/slurm/job.json`: the array job(s) of a bench folder.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct JobFile {
    pub suite: String,
    pub tasks: usize,
    pub script: PathBuf,
    /// Every `sbatch`, first to last (a resume adds one with only the missing shards).
    pub submissions: Vec<Submission>,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Submission {
    pub job_id: String,
    /// The array task ids submitted, as given to `--array` (`1-4`, `2,3`).
    pub array: String,
    /// Seconds since the Unix epoch.
    pub submitted_unix: u64,
}

/// What `--slurm` did.
#[derive(Debug, Clone)]
pub struct SlurmOutcome {
    pub script: PathBuf,
    pub tasks: usize,
    /// The task ids submitted now (empty: nothing left to submit).
    pub submitted: Vec<usize>,
    pub job_id: Option<String>,
    pub estimate: Option<Estimate>,
    /// With `wait` (or nothing left to submit): the merge of the finished shards.
    pub merged: Option<MergeSummary>,
}

fn slurm_dir(out_dir: &Path) -> PathBuf {
    out_dir.join("slurm")
}

impl JobFile {
    fn path(out_dir: &Path) -> PathBuf {
        slurm_dir(out_dir).join("job.json")
    }

    pub fn load(out_dir: &Path) -> Result<Option<JobFile>> {
        let path = Self::path(out_dir);
        if !path.exists() {
            return Ok(None);
        }
        let text = std::fs::read_to_string(&path)
            .with_context(|| format!("{}: cannot read", path.display()))?;
        serde_json::from_str(&text)
            .map(Some)
            .with_context(|| format!("{}: not a mia Slurm job file", path.display()))
    }

    fn save(&self, out_dir: &Path) -> Result<()> {
        crate::write_json_atomic(&Self::path(out_dir), self)
    }
}

/// `1-4`, or `2,5,7` for a subset, as sbatch's `--array` takes it.
pub fn array_spec(tasks: &[usize], count: usize) -> String {
    if tasks.len() == count && tasks.iter().copied().eq(1..=count) {
        return format!("1-{count}");
    }
    tasks
        .iter()
        .map(|t| t.to_string())
        .collect::<Vec<_>>()
        .join(",")
}

fn absolute(p: &Path) -> Result<PathBuf> {
    std::fs::canonicalize(p).with_context(|| format!("{}: cannot resolve the path", p.display()))
}

/// The plan a dry run shows without touching the bench folder: generated pairs stand in by
/// placeholder ids (their count and order are all that assigns jobs to shards).
fn dry_plan(suite: &Suite, scene: &Path) -> RunPlan {
    let mut pairs: Vec<PairSpec> = suite.pairs.clone();
    if let Some(d) = &suite.dataset {
        pairs.extend((0..d.count).map(|i| PairSpec {
            id: format!("dataset-{i:04}"),
            category: "generated".into(),
            front: PathBuf::new(),
            mirror: PathBuf::new(),
        }));
    }
    RunPlan::new(suite, scene, &pairs)
}

/// Records to estimate from: the given files and the bench folder's shard files.
fn measured(opts: &SlurmOptions, tasks: usize) -> Result<Vec<metrics::BenchRecord>> {
    let mut files = opts.estimate_from.clone();
    files.extend((1..=tasks).map(|index| {
        opts.out_dir.join(
            Shard {
                index,
                count: tasks,
            }
            .file_name(),
        )
    }));
    let mut out = Vec::new();
    for f in files {
        out.extend(metrics::load_results(&f)?);
    }
    Ok(out)
}

fn say(opts: &SlurmOptions, msg: &str) {
    if opts.progress {
        eprintln!("slurm: {msg}");
    }
}

/// Runs `mia bench --slurm` (see the module docs).
pub fn run_slurm(opts: &SlurmOptions) -> Result<SlurmOutcome> {
    // The tasks get absolute paths; the plan made here must be the one they make (pair paths
    // are resolved against the suite file and the bench folder), or each task would rewrite
    // suite.json.
    let suite_abs = absolute(&opts.suite)?;
    let suite = Suite::load(&suite_abs)?;
    let scene = suite.resolve(&suite.scene);
    anyhow::ensure!(
        opts.tasks != Some(0),
        "--tasks must be at least 1 (one array task per shard)"
    );
    let previous = JobFile::load(&opts.out_dir)?;
    if !opts.resume && !opts.dry_run {
        if let Some(p) = &previous {
            anyhow::bail!(
                "{}: a Slurm run was submitted here already (job {}); pass --resume to \
                 submit only its missing shards, or choose another --out",
                JobFile::path(&opts.out_dir).display(),
                p.submissions.last().map_or("?", |s| s.job_id.as_str())
            );
        }
    }
    let (plan, out_abs) = if opts.dry_run {
        let out_abs = if opts.out_dir.exists() {
            absolute(&opts.out_dir)?
        } else {
            std::env::current_dir()?.join(&opts.out_dir)
        };
        (dry_plan(&suite, &scene), out_abs)
    } else {
        std::fs::create_dir_all(slurm_dir(&opts.out_dir).join("logs")).with_context(|| {
            format!("{}: cannot create the bench folder", opts.out_dir.display())
        })?;
        let out_abs = absolute(&opts.out_dir)?;
        // Prepared once here, so that the tasks read the dataset and plan and write only
        // their own shard files.
        let pairs = suite_pairs(&suite, &out_abs, true)?;
        let plan = RunPlan::new(&suite, &scene, &pairs);
        plan.save(&out_abs)?;
        (plan, out_abs)
    };
    let jobs = plan.all_jobs().len();
    let tasks = match (&previous, opts.tasks) {
        (Some(p), Some(t)) if opts.resume && p.tasks != t => anyhow::bail!(
            "--tasks {t}: the run in {} was submitted with {} tasks; resume keeps them",
            opts.out_dir.display(),
            p.tasks
        ),
        (Some(p), _) if opts.resume => p.tasks,
        (_, Some(t)) => t,
        (_, None) => jobs.min(DEFAULT_MAX_TASKS),
    };
    anyhow::ensure!(
        tasks <= jobs,
        "--tasks {tasks}: the suite has only {jobs} jobs (every task needs at least one)"
    );
    let estimate = estimate::estimate(
        &plan,
        tasks,
        &measured(opts, tasks)?,
        optimizer::DesignConfig::default().iters as u32,
        Margins::default(),
    );
    // Limits not given take the estimate's (margins included).
    let mut resources = opts.resources.clone();
    if let Some(e) = &estimate {
        resources.time.get_or_insert_with(|| e.time_limit.clone());
        resources.mem.get_or_insert_with(|| e.mem_limit.clone());
    }
    let script_path = slurm_dir(&opts.out_dir).join("array.sbatch");
    let script = ArrayScript {
        job_name: suite.display_name(),
        mia: opts.mia.clone(),
        suite: suite_abs,
        out_dir: out_abs,
        tasks,
        resources,
    };
    scenes::atomic::write_bytes(&script_path, script.render().as_bytes())
        .with_context(|| format!("{}: cannot write", script_path.display()))?;
    let mut outcome = SlurmOutcome {
        script: script_path.clone(),
        tasks,
        submitted: Vec::new(),
        job_id: None,
        estimate,
        merged: None,
    };
    if opts.dry_run {
        outcome.submitted = (1..=tasks).collect();
        return Ok(outcome);
    }
    let mut job = previous.unwrap_or(JobFile {
        suite: suite.display_name(),
        tasks,
        script: script_path.clone(),
        submissions: Vec::new(),
    });
    let todo: Vec<usize> = if opts.resume {
        for s in &job.submissions {
            let active = queue::active_tasks(&s.job_id)?;
            if !active.is_empty() {
                let list: Vec<String> = active.iter().map(|(i, st)| format!("{i} {st}")).collect();
                anyhow::bail!(
                    "job {} still has tasks in the queue ({}): wait for them (`--wait`) or \
                     cancel them (`scancel {}`) before resuming",
                    s.job_id,
                    list.join(", "),
                    s.job_id
                );
            }
        }
        shards::shard_progress(&opts.out_dir, tasks)?
            .iter()
            .filter(|p| !p.complete())
            .map(|p| p.shard.index)
            .collect()
    } else {
        (1..=tasks).collect()
    };
    if todo.is_empty() {
        say(
            opts,
            &format!("all {tasks} shards are complete: nothing to submit"),
        );
        outcome.merged = Some(shards::merge(
            std::slice::from_ref(&opts.out_dir),
            None,
            false,
        )?);
        return Ok(outcome);
    }
    let array = array_spec(&todo, tasks);
    let job_id = queue::submit(&script_path, Some(&array))?;
    job.submissions.push(Submission {
        job_id: job_id.clone(),
        array: array.clone(),
        submitted_unix: SystemTime::now()
            .duration_since(UNIX_EPOCH)
            .map_or(0, |d| d.as_secs()),
    });
    job.save(&opts.out_dir)?;
    say(
        opts,
        &format!("submitted job {job_id}: array tasks {array} of {tasks}"),
    );
    outcome.submitted = todo;
    outcome.job_id = Some(job_id.clone());
    if !opts.wait {
        return Ok(outcome);
    }
    wait_for(opts, &job_id)?;
    let progress = shards::shard_progress(&opts.out_dir, tasks)?;
    let unfinished: Vec<&ShardProgress> = progress.iter().filter(|p| !p.complete()).collect();
    if !unfinished.is_empty() {
        anyhow::bail!(
            "{} of {tasks} array tasks did not finish their shard:\n{}\nresubmit only those \
             with: mia bench --suite {} --out {} --slurm --resume --wait",
            unfinished.len(),
            describe_unfinished(&opts.out_dir, &job, &unfinished),
            opts.suite.display(),
            opts.out_dir.display()
        );
    }
    outcome.merged = Some(shards::merge(
        std::slice::from_ref(&opts.out_dir),
        None,
        false,
    )?);
    Ok(outcome)
}

/// Polls `squeue` until job `job_id` has no task pending or running.
fn wait_for(opts: &SlurmOptions, job_id: &str) -> Result<()> {
    let mut last = String::new();
    loop {
        let active = queue::active_tasks(job_id)?;
        if active.is_empty() {
            return Ok(());
        }
        let now: Vec<String> = active.iter().map(|(i, s)| format!("{i} {s}")).collect();
        let now = now.join(", ");
        if now != last {
            say(opts, &format!("job {job_id}: {now}"));
            last = now;
        }
        std::thread::sleep(opts.poll);
    }
}

/// One line per unfinished shard: array task id, Slurm's state, what the shard holds, log.
fn describe_unfinished(out_dir: &Path, job: &JobFile, unfinished: &[&ShardProgress]) -> String {
    let states: Vec<(String, std::collections::BTreeMap<usize, String>)> = job
        .submissions
        .iter()
        .map(|s| (s.job_id.clone(), queue::task_states(&s.job_id)))
        .collect();
    unfinished
        .iter()
        .map(|p| {
            let task = p.shard.index;
            // The latest submission that ran this task.
            let last = job
                .submissions
                .iter()
                .rev()
                .find(|s| array_contains(&s.array, task));
            let state = last
                .and_then(|s| {
                    states
                        .iter()
                        .find(|(id, _)| *id == s.job_id)
                        .and_then(|(_, m)| m.get(&task).cloned())
                })
                .unwrap_or_else(|| "state unknown".into());
            let log = last
                .map(|s| {
                    script::log_path(out_dir, task, &s.job_id)
                        .display()
                        .to_string()
                })
                .unwrap_or_else(|| "no log".into());
            format!("  array task {task}: {state}; {}; log {log}", p.describe())
        })
        .collect::<Vec<_>>()
        .join("\n")
}

/// Whether an `--array` spec as written by [`array_spec`] holds `task`.
fn array_contains(spec: &str, task: usize) -> bool {
    spec.split(',').any(|part| match part.split_once('-') {
        Some((a, b)) => match (a.parse::<usize>(), b.parse::<usize>()) {
            (Ok(a), Ok(b)) => (a..=b).contains(&task),
            _ => false,
        },
        None => part.parse::<usize>() == Ok(task),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn array_specs() {
        assert_eq!(array_spec(&[1, 2, 3], 3), "1-3");
        assert_eq!(array_spec(&[2, 5], 6), "2,5");
        assert!(array_contains("1-4", 3) && !array_contains("1-4", 5));
        assert!(array_contains("2,5", 5) && !array_contains("2,5", 3));
    }
}
