//! The Slurm client commands mia calls: `sbatch` to submit, `squeue` to see what is still
//! queued or running, and `sacct` (where accounting is configured) or `scontrol` (finished
//! jobs stay in the controller's memory for `MinJobAge`) for the end state of each task.

use anyhow::{Context, Result};
use std::collections::BTreeMap;
use std::path::Path;
use std::process::{Command, Output};

fn run(program: &str, args: &[&str]) -> Result<Output> {
    Command::new(program).args(args).output().with_context(|| {
        format!(
            "cannot run `{program}`: is Slurm installed and this a submit host? (for a \
             cluster on this machine: scripts/slurm-local start, then export SLURM_CONF)"
        )
    })
}

fn stderr_of(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).trim().to_string()
}

/// `sbatch --parsable [--array=LIST] SCRIPT`: the job id.
pub fn submit(script: &Path, array: Option<&str>) -> Result<String> {
    let array_arg = array.map(|a| format!("--array={a}"));
    let mut args = vec!["--parsable"];
    if let Some(a) = &array_arg {
        args.push(a);
    }
    let script_s = script.display().to_string();
    args.push(&script_s);
    let o = run("sbatch", &args)?;
    anyhow::ensure!(
        o.status.success(),
        "sbatch {}: {}",
        script.display(),
        stderr_of(&o)
    );
    // `--parsable` prints `jobid` or `jobid;cluster`.
    let out = String::from_utf8_lossy(&o.stdout);
    let id = out.trim().split(';').next().unwrap_or("").to_string();
    anyhow::ensure!(
        !id.is_empty() && id.chars().all(|c| c.is_ascii_digit()),
        "sbatch {}: unexpected output `{}`",
        script.display(),
        out.trim()
    );
    Ok(id)
}

/// Tasks of job `job_id` still pending or running, as (squeue id, state), e.g.
/// (`17_2`, `RUNNING`) or (`17_[3-4]`, `PENDING`). A job the controller no longer knows has
/// none.
pub fn active_tasks(job_id: &str) -> Result<Vec<(String, String)>> {
    let o = run("squeue", &["-h", "-j", job_id, "-o", "%i %T"])?;
    if !o.status.success() {
        let err = stderr_of(&o);
        if err.contains("Invalid job id") {
            return Ok(Vec::new());
        }
        anyhow::bail!("squeue -j {job_id}: {err}");
    }
    Ok(String::from_utf8_lossy(&o.stdout)
        .lines()
        .filter_map(|l| l.split_once(' '))
        .map(|(i, s)| (i.to_string(), s.trim().to_string()))
        .collect())
}

/// End (or current) state of each array task of `job_id` by task id, from `sacct` when
/// accounting is on, else from `scontrol show job`; empty when neither knows the job.
pub fn task_states(job_id: &str) -> BTreeMap<usize, String> {
    let mut states = BTreeMap::new();
    if let Ok(o) = run(
        "sacct",
        &["-j", job_id, "-X", "-n", "-P", "-o", "JobID,State"],
    ) {
        if o.status.success() {
            for line in String::from_utf8_lossy(&o.stdout).lines() {
                let Some((id, state)) = line.split_once('|') else {
                    continue;
                };
                if let Some(task) = id
                    .split_once('_')
                    .and_then(|(_, t)| t.parse::<usize>().ok())
                {
                    // sacct says `CANCELLED by 0`: keep the state word.
                    let word = state.split_whitespace().next().unwrap_or(state);
                    states.insert(task, word.to_string());
                }
            }
            if !states.is_empty() {
                return states;
            }
        }
    }
    if let Ok(o) = run("scontrol", &["show", "job", "-o", job_id]) {
        if o.status.success() {
            for line in String::from_utf8_lossy(&o.stdout).lines() {
                let field = |k: &str| {
                    line.split_whitespace()
                        .find_map(|w| w.strip_prefix(k).map(|v| v.to_string()))
                };
                if let (Some(task), Some(state)) = (field("ArrayTaskId="), field("JobState=")) {
                    if let Ok(t) = task.parse::<usize>() {
                        states.insert(t, state);
                    }
                }
            }
        }
    }
    states
}
