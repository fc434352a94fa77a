//! Shards of a bench run and their merge. Shard `i` of `n` (1 ≤ i ≤ n, numbered like Slurm
//! array task ids) runs the jobs whose position in the suite's job list is `i − 1` modulo `n`
//! and writes only its own `results-shard-I-of-N.jsonl`, so tasks on different nodes sharing a
//! network file system never write the same file. `suite.json` (the run's plan: suite, pairs,
//! configs) says which jobs each shard owes; merge checks every shard is there and complete,
//! joins the shard files of one or several folders into `results.jsonl` and writes the
//! tables. Merging is idempotent: its output depends on the shard files only.

use crate::suite::{jobs, PairSpec, Suite};
use anyhow::{Context, Result};
use metrics::BenchRecord;
use serde::{Deserialize, Serialize};
use std::collections::{BTreeMap, HashSet};
use std::path::{Path, PathBuf};

/// The plan file of a bench folder.
pub const PLAN_FILE: &str = "suite.json";

/// Shard `index` of `count`, 1-based.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord)]
pub struct Shard {
    pub index: usize,
    pub count: usize,
}

impl Shard {
    /// The results file of this shard in a bench folder.
    pub fn file_name(&self) -> String {
        format!("results-shard-{}-of-{}.jsonl", self.index, self.count)
    }

    /// Reads `results-shard-I-of-N.jsonl`; `None` for other names.
    pub fn from_file_name(name: &str) -> Option<(usize, usize)> {
        let rest = name
            .strip_prefix("results-shard-")?
            .strip_suffix(".jsonl")?;
        let (i, n) = rest.split_once("-of-")?;
        Some((i.parse().ok()?, n.parse().ok()?))
    }
}

impl std::fmt::Display for Shard {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{}/{}", self.index, self.count)
    }
}

/// Parses `--shard i/n` with 1 ≤ i ≤ n. The 0-based form of older versions (`0/n`) is refused
/// with a message saying how to number shards now.
pub fn parse_shard(s: &str) -> Result<Shard> {
    let (a, b) = s
        .split_once('/')
        .with_context(|| format!("--shard `{s}`: expected i/n, for example 1/4"))?;
    let num = |t: &str| -> Result<usize> {
        t.trim()
            .parse()
            .with_context(|| format!("--shard `{s}`: `{t}` is not a number"))
    };
    let (index, count) = (num(a)?, num(b)?);
    anyhow::ensure!(count >= 1, "--shard `{s}`: n must be at least 1");
    anyhow::ensure!(
        index != 0,
        "--shard `{s}`: shards are numbered 1..{count}, like Slurm array task ids (shard 0 \
         was the first shard of older mia versions: use 1/{count} for it, and i+1 for each i)"
    );
    anyhow::ensure!(
        index <= count,
        "--shard `{s}`: need 1 ≤ i ≤ n (shards are numbered 1..{count})"
    );
    Ok(Shard { index, count })
}

/// `suite.json`: what a bench folder runs, written before the first job so that merge and
/// `--resume --slurm` know which jobs every shard owes.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RunPlan {
    pub suite: String,
    pub file: PathBuf,
    pub scene: PathBuf,
    pub grid: u32,
    pub iters: Option<u32>,
    pub angles: usize,
    pub spp: u32,
    pub render_size: u32,
    pub seed: u64,
    pub configs: Vec<String>,
    pub pairs: Vec<PairSpec>,
}

impl RunPlan {
    pub fn new(suite: &Suite, scene: &Path, pairs: &[PairSpec]) -> RunPlan {
        RunPlan {
            suite: suite.display_name(),
            file: suite.source.clone(),
            scene: scene.to_path_buf(),
            grid: suite.grid,
            iters: suite.iters,
            angles: suite.angles,
            spp: suite.spp,
            render_size: suite.render_size,
            seed: suite.seed,
            configs: suite.configs.clone(),
            pairs: pairs.to_vec(),
        }
    }

    pub fn load(dir: &Path) -> Result<RunPlan> {
        let path = dir.join(PLAN_FILE);
        let text = std::fs::read_to_string(&path)
            .with_context(|| format!("{}: cannot read the bench plan", path.display()))?;
        serde_json::from_str(&text)
            .with_context(|| format!("{}: not a bench plan (suite.json)", path.display()))
    }

    /// Writes `suite.json` unless the folder has it with the same content: shards of one run
    /// find it already written (by the first shard or by `mia bench --slurm`) and leave it.
    pub fn save(&self, dir: &Path) -> Result<()> {
        if let Ok(existing) = RunPlan::load(dir) {
            if existing == *self {
                return Ok(());
            }
        }
        crate::write_json_atomic(&dir.join(PLAN_FILE), self)
    }

    /// The (pair, config) keys shard `i` of `n` owes.
    pub fn shard_jobs(&self, shard: Shard) -> Vec<(String, String)> {
        jobs(&self.pairs, &self.configs, Some(shard))
            .iter()
            .map(|j| j.key())
            .collect()
    }

    /// Every (pair, config) key of the run.
    pub fn all_jobs(&self) -> Vec<(String, String)> {
        jobs(&self.pairs, &self.configs, None)
            .iter()
            .map(|j| j.key())
            .collect()
    }
}

/// How far one shard got.
#[derive(Debug, Clone, PartialEq)]
pub struct ShardProgress {
    pub shard: Shard,
    /// Its results file (in the first folder that has it, else where it would be written).
    pub file: PathBuf,
    pub exists: bool,
    /// Jobs it owes, jobs with a record, jobs whose record is an error record.
    pub owed: usize,
    pub done: usize,
    pub failed: usize,
}

impl ShardProgress {
    /// Every job has a record and none failed.
    pub fn complete(&self) -> bool {
        self.done == self.owed && self.failed == 0
    }

    pub fn describe(&self) -> String {
        if !self.exists {
            format!("shard {}: missing ({})", self.shard, self.file.display())
        } else {
            format!(
                "shard {}: {} of {} jobs done, {} failed ({})",
                self.shard,
                self.done,
                self.owed,
                self.failed,
                self.file.display()
            )
        }
    }
}

/// The progress of every shard 1..=n of the plan of `dir` (shard files in `dir`).
pub fn shard_progress(dir: &Path, count: usize) -> Result<Vec<ShardProgress>> {
    let plan = RunPlan::load(dir)?;
    (1..=count)
        .map(|index| {
            let shard = Shard { index, count };
            let file = dir.join(shard.file_name());
            let records = metrics::load_results(&file)?;
            Ok(progress_of(&plan, shard, file, &records))
        })
        .collect()
}

fn progress_of(
    plan: &RunPlan,
    shard: Shard,
    file: PathBuf,
    records: &[BenchRecord],
) -> ShardProgress {
    let owed: HashSet<(String, String)> = plan.shard_jobs(shard).into_iter().collect();
    let mine: Vec<&BenchRecord> = records.iter().filter(|r| owed.contains(&r.key())).collect();
    ShardProgress {
        shard,
        exists: file.exists(),
        file,
        owed: owed.len(),
        done: mine.len(),
        failed: mine.iter().filter(|r| r.error.is_some()).count(),
    }
}

/// What a merge did.
#[derive(Debug, Clone)]
pub struct MergeSummary {
    pub results: PathBuf,
    pub tables_md: PathBuf,
    pub records: usize,
    pub failed: usize,
    /// Shards missing or short of jobs (merged anyway with `allow_partial`).
    pub partial: Vec<String>,
}

/// One shard results file found in a folder.
struct ShardFile {
    path: PathBuf,
    index: usize,
    count: usize,
}

fn scan(dir: &Path) -> Result<Vec<ShardFile>> {
    let mut found = Vec::new();
    for entry in std::fs::read_dir(dir)
        .with_context(|| format!("{}: cannot list the bench folder", dir.display()))?
    {
        let path = entry?.path();
        let Some(name) = path.file_name().and_then(|n| n.to_str()) else {
            continue;
        };
        if let Some((index, count)) = Shard::from_file_name(name) {
            found.push(ShardFile {
                path: path.clone(),
                index,
                count,
            });
        }
    }
    found.sort_by_key(|f| f.index);
    Ok(found)
}

/// `mia bench merge DIR [DIR...]`: joins the shard files of every folder into
/// `out/results.jsonl` (`out` defaults to the first folder) and writes the tables. Every shard
/// 1..=n must be present once and hold all its jobs, unless `allow_partial`; records of
/// another suite or build are refused (see [`metrics::join_results`]).
pub fn merge(dirs: &[PathBuf], out: Option<&Path>, allow_partial: bool) -> Result<MergeSummary> {
    anyhow::ensure!(!dirs.is_empty(), "merge needs at least one bench folder");
    let out_dir = out.unwrap_or(&dirs[0]).to_path_buf();
    let mut files: Vec<ShardFile> = Vec::new();
    for d in dirs {
        files.extend(scan(d)?);
    }
    let listed = dirs
        .iter()
        .map(|d| d.display().to_string())
        .collect::<Vec<_>>()
        .join(", ");
    anyhow::ensure!(
        !files.is_empty(),
        "{listed}: no results-shard-*.jsonl to merge"
    );
    if let Some(f) = files.iter().find(|f| f.index == 0 || f.index > f.count) {
        anyhow::bail!(
            "{}: shard {} of {} is outside 1..{}: shards are numbered from 1 (like Slurm \
             array task ids) since this version; rename a 0-based older run's files i → i+1",
            f.path.display(),
            f.index,
            f.count,
            f.count
        );
    }
    let count = files[0].count;
    if let Some(f) = files.iter().find(|f| f.count != count) {
        anyhow::bail!(
            "{}: a shard of {} where {} has shards of {count}: merge the shards of one run",
            f.path.display(),
            f.count,
            files[0].path.display()
        );
    }
    let mut by_index: BTreeMap<usize, &ShardFile> = BTreeMap::new();
    for f in &files {
        if let Some(other) = by_index.insert(f.index, f) {
            anyhow::bail!(
                "shard {}/{count} is in two folders: {} and {}; keep one",
                f.index,
                other.path.display(),
                f.path.display()
            );
        }
    }
    // The plan says which jobs each shard owes; folders of one run hold the same plan.
    let mut plan: Option<(RunPlan, PathBuf)> = None;
    for d in dirs {
        if !d.join(PLAN_FILE).exists() {
            continue;
        }
        let p = RunPlan::load(d)?;
        match &plan {
            None => plan = Some((p, d.clone())),
            Some((first, fd)) if first.suite != p.suite || first.all_jobs() != p.all_jobs() => {
                anyhow::bail!(
                    "{}: the plan (suite `{}`, {} jobs) differs from {}'s (suite `{}`, {} \
                     jobs): merge only the folders of one run",
                    d.join(PLAN_FILE).display(),
                    p.suite,
                    p.all_jobs().len(),
                    fd.display(),
                    first.suite,
                    first.all_jobs().len()
                );
            }
            Some(_) => {}
        }
    }
    let mut partial = Vec::new();
    let mut loaded: Vec<(PathBuf, Vec<BenchRecord>)> = Vec::new();
    for index in 1..=count {
        let shard = Shard { index, count };
        match by_index.get(&index) {
            None => partial.push(format!(
                "shard {shard} is missing (no {} in {listed})",
                shard.file_name()
            )),
            Some(f) => {
                let records = metrics::load_results(&f.path)?;
                if let Some((p, _)) = &plan {
                    let prog = progress_of(p, shard, f.path.clone(), &records);
                    if prog.done < prog.owed {
                        partial.push(format!(
                            "shard {shard} is incomplete: {} of {} jobs in {}",
                            prog.done,
                            prog.owed,
                            f.path.display()
                        ));
                    }
                }
                loaded.push((f.path.clone(), records));
            }
        }
    }
    if !partial.is_empty() && !allow_partial {
        anyhow::bail!(
            "cannot merge: {}; run or resubmit those shards (`mia bench --resume`), or pass \
             --allow-partial to merge what is there",
            partial.join("; ")
        );
    }
    // Join with the one owner of the format (it checks the records are of one run), after
    // pointing the folders of records from other bench folders at where they are.
    let out_abs = std::fs::canonicalize(&out_dir).unwrap_or_else(|_| out_dir.clone());
    for (path, records) in &mut loaded {
        let dir = path.parent().unwrap_or(Path::new("."));
        let dir_abs = std::fs::canonicalize(dir).unwrap_or_else(|_| dir.to_path_buf());
        if dir_abs != out_abs {
            for r in records.iter_mut() {
                r.design_dir = dir_abs.join(&r.design_dir).display().to_string();
                r.render_dir = dir_abs.join(&r.render_dir).display().to_string();
            }
        }
    }
    let records = metrics::join_loaded(loaded)?;
    std::fs::create_dir_all(&out_dir)
        .with_context(|| format!("{}: cannot create the folder", out_dir.display()))?;
    let results = out_dir.join("results.jsonl");
    metrics::write_results(&results, &records)?;
    let tables_md = crate::bench::write_tables(&out_dir, &records)?;
    Ok(MergeSummary {
        results,
        tables_md,
        failed: records.iter().filter(|r| r.error.is_some()).count(),
        records: records.len(),
        partial,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn shards_are_numbered_from_one() {
        assert_eq!(parse_shard("2/2").unwrap(), Shard { index: 2, count: 2 });
        assert_eq!(parse_shard("1/1").unwrap(), Shard { index: 1, count: 1 });
        let zero = parse_shard("0/4").unwrap_err().to_string();
        assert!(zero.contains("1/4") && zero.contains("Slurm"), "{zero}");
        assert!(parse_shard("5/4").is_err());
        assert!(parse_shard("x").is_err());
        assert!(parse_shard("1/0").is_err());
        let s = Shard { index: 3, count: 7 };
        assert_eq!(Shard::from_file_name(&s.file_name()), Some((3, 7)));
        assert_eq!(Shard::from_file_name("results.jsonl"), None);
    }
}
