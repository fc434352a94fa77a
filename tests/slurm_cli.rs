//! `mia bench --slurm` on a real Slurm cluster (issue 17): the single-node cluster of
//! `scripts/slurm-local` (started here unless one is running, stopped again if started here).
//! A tiny suite run as a 2-task job array with `--wait` merges to the records of a local
//! `mia bench` (times aside); an array task cancelled mid-run (`scancel`) is listed with its
//! state and log, and `--resume --slurm` resubmits only it and completes the run. Skips, with
//! the reason printed, only when the cluster cannot start on this machine.

use crate::common;
use common::*;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};
use std::time::{Duration, Instant};

fn slurm_local(arg: &str) -> std::io::Result<Output> {
    Command::new(root().join("scripts/slurm-local"))
        .arg(arg)
        .output()
}

/// The local cluster for the test's lifetime.
struct Cluster {
    conf: PathBuf,
    started_here: bool,
}

impl Cluster {
    fn up() -> Result<Cluster, String> {
        let running = slurm_local("status").is_ok_and(|o| o.status.success());
        if !running {
            let o =
                slurm_local("start").map_err(|e| format!("cannot run scripts/slurm-local: {e}"))?;
            if !o.status.success() {
                return Err(format!(
                    "scripts/slurm-local start failed: {}{}",
                    String::from_utf8_lossy(&o.stdout),
                    String::from_utf8_lossy(&o.stderr)
                ));
            }
        }
        let env = slurm_local("env").map_err(|e| e.to_string())?;
        let line = String::from_utf8_lossy(&env.stdout);
        let conf = line
            .trim()
            .strip_prefix("export SLURM_CONF=")
            .ok_or_else(|| format!("scripts/slurm-local env printed `{line}`"))?;
        Ok(Cluster {
            conf: PathBuf::from(conf),
            started_here: !running,
        })
    }

    fn cmd(&self, program: &str, args: &[&str]) -> Command {
        let mut c = Command::new(program);
        c.current_dir(root())
            .args(args)
            .env("SLURM_CONF", &self.conf);
        c
    }

    fn mia(&self, args: &[&str]) -> Output {
        let o = self.cmd(env!("CARGO_BIN_EXE_mia"), args).output().unwrap();
        assert!(!String::from_utf8_lossy(&o.stderr).contains("panicked"));
        o
    }
}

impl Drop for Cluster {
    fn drop(&mut self) {
        if self.started_here {
            let _ = slurm_local("stop");
        }
    }
}

/// Records sorted by job, without times and memory (which differ from run to run).
fn comparable(path: &Path) -> Vec<serde_json::Value> {
    let mut v: Vec<serde_json::Value> = std::fs::read_to_string(path)
        .unwrap()
        .lines()
        .map(|l| {
            let mut r: serde_json::Value = serde_json::from_str(l).unwrap();
            for k in ["time_s", "wall_s", "peak_rss_bytes"] {
                r.as_object_mut().unwrap().remove(k);
            }
            r
        })
        .collect();
    v.sort_by_key(|r| (r["pair_id"].to_string(), r["config"].to_string()));
    v
}

#[test]
fn slurm_array_matches_a_local_run_and_resume_completes_a_cancelled_task() {
    let cluster = match Cluster::up() {
        Ok(c) => c,
        Err(reason) => {
            eprintln!("skipping the Slurm test: {reason}");
            return;
        }
    };
    let t0 = Instant::now();
    let dir = tempfile::tempdir().unwrap();
    let suite = tiny_suite(dir.path(), 150);
    let local = dir.path().join("local");
    ok(&cluster.mia(&["--quiet", "bench", "--suite", p(&suite), "--out", p(&local)]));
    let want = comparable(&local.join("results.jsonl"));
    assert_eq!(want.len(), 4);

    // The suite as a 2-task array, waited for and merged.
    let arr = dir.path().join("array");
    let slurm_args = |out: &Path, extra: &[&'static str]| -> Vec<String> {
        let mut v: Vec<String> = [
            "bench",
            "--suite",
            p(&suite),
            "--out",
            p(out),
            "--slurm",
            "--tasks",
            "2",
            "--wait",
            "--poll-seconds",
            "0.5",
        ]
        .iter()
        .map(|s| s.to_string())
        .collect();
        v.extend(extra.iter().map(|s| s.to_string()));
        v
    };
    let args = slurm_args(&arr, &[]);
    let argv: Vec<&str> = args.iter().map(String::as_str).collect();
    let out = ok(&cluster.mia(&argv));
    assert!(
        out.contains("submitted job") && out.contains("merged 4 records (0 failed)"),
        "{out}"
    );
    assert!(
        out.contains("SS nominal ↑"),
        "the tables are printed:\n{out}"
    );
    let script = std::fs::read_to_string(arr.join("slurm/array.sbatch")).unwrap();
    assert!(script.contains("#SBATCH --array=1-2"), "{script}");
    let job: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(arr.join("slurm/job.json")).unwrap())
            .unwrap();
    let first_id = job["submissions"][0]["job_id"]
        .as_str()
        .unwrap()
        .to_string();
    for task in 1..=2 {
        let log = arr.join(format!("slurm/logs/shard-{task}-job{first_id}.log"));
        let text = std::fs::read_to_string(&log).unwrap();
        assert!(text.contains("0 failed"), "{}: {text}", log.display());
    }
    assert_eq!(
        comparable(&arr.join("results.jsonl")),
        want,
        "Slurm array + merge must give the records of a local run"
    );

    // Cancel array task 1 (both Full designs) as soon as it runs; the wait lists it.
    let cut = dir.path().join("cancelled");
    let args = slurm_args(&cut, &[]);
    let child = cluster
        .cmd(
            env!("CARGO_BIN_EXE_mia"),
            &args.iter().map(String::as_str).collect::<Vec<_>>(),
        )
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    let deadline = Instant::now() + Duration::from_secs(60);
    let task_id = loop {
        assert!(Instant::now() < deadline, "task 1 never ran");
        let job = std::fs::read_to_string(cut.join("slurm/job.json")).ok();
        if let Some(id) = job
            .and_then(|t| serde_json::from_str::<serde_json::Value>(&t).ok())
            .and_then(|j| j["submissions"][0]["job_id"].as_str().map(String::from))
        {
            let q = cluster
                .cmd("squeue", &["-h", "-j", &id, "-o", "%i %T"])
                .output()
                .unwrap();
            let q = String::from_utf8_lossy(&q.stdout).into_owned();
            if q.lines().any(|l| l == format!("{id}_1 RUNNING")) {
                break format!("{id}_1");
            }
        }
        std::thread::sleep(Duration::from_millis(50));
    };
    ok(&cluster.cmd("scancel", &[&task_id]).output().unwrap());
    let waited = child.wait_with_output().unwrap();
    let err = String::from_utf8_lossy(&waited.stderr);
    assert_eq!(waited.status.code(), Some(1), "{err}");
    assert!(
        err.contains("1 of 2 array tasks did not finish")
            && err.contains("array task 1: CANCELLED")
            && err.contains("shard-1-job")
            && err.contains("--resume"),
        "{err}"
    );
    assert!(
        !cut.join("results.jsonl").exists(),
        "no merge of a partial run"
    );
    // The resume submits task 1 only and completes the run.
    let args = slurm_args(&cut, &["--resume"]);
    let out = ok(&cluster.mia(&args.iter().map(String::as_str).collect::<Vec<_>>()));
    assert!(out.contains("(array tasks [1])"), "{out}");
    assert!(out.contains("merged 4 records (0 failed)"), "{out}");
    assert_eq!(comparable(&cut.join("results.jsonl")), want);
    eprintln!(
        "Slurm test: {:.0} s (cluster {})",
        t0.elapsed().as_secs_f64(),
        if cluster.started_here {
            "started for the test"
        } else {
            "already running"
        }
    );
}
