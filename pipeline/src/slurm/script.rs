//! The array job script, `B/slurm/array.sbatch`: one array task per shard; task id i runs
//! `mia bench --shard i/n --resume` (so a resubmitted task continues its own shard file).

use std::path::{Path, PathBuf};

/// What the `#SBATCH` lines ask for. `None` leaves the cluster's default.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct TaskResources {
    pub partition: Option<String>,
    /// Time limit per task, `HH:MM:SS` (or any form sbatch accepts).
    pub time: Option<String>,
    pub cpus_per_task: Option<u32>,
    /// Memory per task, as sbatch takes it (`4G`, `800M`).
    pub mem: Option<String>,
}

/// Everything the script names. Paths must be absolute: tasks start in another folder, on
/// other nodes.
#[derive(Debug, Clone)]
pub struct ArrayScript {
    pub job_name: String,
    pub mia: PathBuf,
    pub suite: PathBuf,
    pub out_dir: PathBuf,
    pub tasks: usize,
    pub resources: TaskResources,
}

/// The log of array task `task` of job `job_id` (sbatch's `%a` and `%A` in [`ArrayScript`]).
pub fn log_path(out_dir: &Path, task: usize, job_id: &str) -> PathBuf {
    out_dir
        .join("slurm")
        .join("logs")
        .join(format!("shard-{task}-job{job_id}.log"))
}

/// Quotes a string for a POSIX shell: in single quotes, with each `'` written as `'\''`.
pub fn sh_quote(s: &str) -> String {
    format!("'{}'", s.replace('\'', r"'\''"))
}

impl ArrayScript {
    pub fn render(&self) -> String {
        let logs = self.out_dir.join("slurm").join("logs");
        let mut s = String::new();
        s.push_str("#!/bin/bash\n");
        s.push_str(&format!(
            "# Written by `mia bench --slurm`: {} array tasks, task i runs shard i/{} of {}.\n\
             # Submit with `sbatch array.sbatch` (mia does); `--array=LIST` resubmits some.\n",
            self.tasks,
            self.tasks,
            self.suite.display()
        ));
        // Slurm reads #SBATCH lines verbatim (no shell): a job name without spaces.
        let name: String = self
            .job_name
            .chars()
            .map(|c| {
                if c.is_ascii_alphanumeric() || "-_.".contains(c) {
                    c
                } else {
                    '_'
                }
            })
            .collect();
        s.push_str(&format!("#SBATCH --job-name=mia-bench-{name}\n"));
        s.push_str(&format!("#SBATCH --array=1-{}\n", self.tasks));
        s.push_str(&format!(
            "#SBATCH --output={}/shard-%a-job%A.log\n",
            logs.display()
        ));
        s.push_str("#SBATCH --ntasks=1\n");
        let r = &self.resources;
        if let Some(p) = &r.partition {
            s.push_str(&format!("#SBATCH --partition={p}\n"));
        }
        if let Some(t) = &r.time {
            s.push_str(&format!("#SBATCH --time={t}\n"));
        }
        if let Some(c) = r.cpus_per_task {
            s.push_str(&format!("#SBATCH --cpus-per-task={c}\n"));
        }
        if let Some(m) = &r.mem {
            s.push_str(&format!("#SBATCH --mem={m}\n"));
        }
        s.push_str("set -euo pipefail\n");
        s.push_str(
            "echo \"mia bench: array task ${SLURM_ARRAY_TASK_ID} of job ${SLURM_ARRAY_JOB_ID} on \
             $(hostname) at $(date -u +%FT%TZ)\"\n",
        );
        s.push_str(&format!(
            "exec {} --threads \"${{SLURM_CPUS_PER_TASK:-1}}\" bench --suite {} --out {} \
             --shard \"${{SLURM_ARRAY_TASK_ID}}/{}\" --resume\n",
            sh_quote(&self.mia.display().to_string()),
            sh_quote(&self.suite.display().to_string()),
            sh_quote(&self.out_dir.display().to_string()),
            self.tasks
        ));
        s
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn script_maps_array_ids_to_shards_and_quotes_paths() {
        let script = ArrayScript {
            job_name: "night ly".into(),
            mia: "/opt/mia/bin/mia".into(),
            suite: "/data/it's/nightly.toml".into(),
            out_dir: "/scratch/b".into(),
            tasks: 12,
            resources: TaskResources {
                partition: Some("cpu".into()),
                time: Some("01:30:00".into()),
                cpus_per_task: Some(4),
                mem: Some("2G".into()),
            },
        }
        .render();
        for needle in [
            "#SBATCH --array=1-12\n",
            "#SBATCH --job-name=mia-bench-night_ly\n",
            "#SBATCH --output=/scratch/b/slurm/logs/shard-%a-job%A.log\n",
            "#SBATCH --partition=cpu\n",
            "#SBATCH --time=01:30:00\n",
            "#SBATCH --cpus-per-task=4\n",
            "#SBATCH --mem=2G\n",
            "--shard \"${SLURM_ARRAY_TASK_ID}/12\" --resume",
            r"'/data/it'\''s/nightly.toml'",
        ] {
            assert!(script.contains(needle), "{needle} not in\n{script}");
        }
        assert_eq!(
            log_path(Path::new("/b"), 3, "17"),
            PathBuf::from("/b/slurm/logs/shard-3-job17.log")
        );
    }
}
