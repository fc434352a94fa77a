//! `mia bench` reliability (issue 16, points 5 and 6, and the kill -9 crash test): the exit
//! code when jobs fail and the resume that replaces their error records; merge of shards
//! (missing shards named, several folders, 1-based numbering, bit-exact values, records of
//! another build refused); kill -9 at random moments then `--resume` giving the records of an
//! uninterrupted run.

use crate::common;
use common::*;
use std::path::Path;
use std::time::{Duration, Instant};

/// A record without what differs between runs of the same job: times, memory, and the
/// folders (relative to each run's bench folder).
fn comparable(r: &serde_json::Value) -> serde_json::Value {
    let mut r = r.clone();
    for k in ["time_s", "wall_s", "peak_rss_bytes"] {
        r.as_object_mut().unwrap().remove(k);
    }
    r
}

fn sorted_comparable(path: &Path) -> Vec<serde_json::Value> {
    let mut v: Vec<serde_json::Value> = json_lines(path).iter().map(comparable).collect();
    v.sort_by_key(|r| (r["pair_id"].to_string(), r["config"].to_string()));
    v
}

#[test]
fn failed_jobs_exit_1_and_resume_replaces_their_error_records() {
    let dir = tempfile::tempdir().unwrap();
    let suite = tiny_suite(dir.path(), 60);
    // The second pair's front target is a truncated PNG: its two jobs fail.
    let bad = dir.path().join("targets/bad.png");
    std::fs::write(&bad, b"\x89PNG\r\n\x1a\n truncated").unwrap();
    let text = std::fs::read_to_string(&suite).unwrap().replacen(
        "front = \"targets/star.png\"",
        "front = \"targets/bad.png\"",
        1,
    );
    std::fs::write(&suite, text).unwrap();
    let out = dir.path().join("b");
    let run = mia(&["bench", "--suite", p(&suite), "--out", p(&out)]);
    let err = String::from_utf8_lossy(&run.stderr);
    assert_eq!(run.status.code(), Some(1), "{err}");
    assert!(err.contains("2 of 4 jobs run failed"), "{err}");
    let results = out.join("results.jsonl");
    assert_eq!(json_lines(&results).len(), 4);
    // The input fixed, a resume reruns the two failed jobs and replaces their records.
    std::fs::copy(dir.path().join("targets/star.png"), &bad).unwrap();
    let resumed = ok(&mia(&[
        "bench",
        "--suite",
        p(&suite),
        "--out",
        p(&out),
        "--resume",
    ]));
    assert!(
        resumed.contains("2 jobs run, 2 skipped, 0 failed"),
        "{resumed}"
    );
    let recs = json_lines(&results);
    assert_eq!(recs.len(), 4, "one record per job");
    assert!(recs.iter().all(|r| r["error"].is_null()));
    let tables: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("tables.json")).unwrap()).unwrap();
    assert_eq!(tables["failed"], 0);
}

#[test]
fn merge_names_missing_shards_joins_folders_and_keeps_values_exact() {
    let dir = tempfile::tempdir().unwrap();
    let suite = tiny_suite(dir.path(), 60);
    let (a, b) = (dir.path().join("node-a"), dir.path().join("node-b"));
    for (folder, shard) in [(&a, "1/2"), (&b, "2/2")] {
        ok(&mia(&[
            "--quiet",
            "bench",
            "--suite",
            p(&suite),
            "--out",
            p(folder),
            "--shard",
            shard,
        ]));
    }
    assert!(a.join("results-shard-1-of-2.jsonl").exists());
    // One folder alone misses shard 2: an error naming it, unless --allow-partial.
    let half = mia(&["bench", "merge", p(&a)]);
    let err = String::from_utf8_lossy(&half.stderr);
    assert_eq!(half.status.code(), Some(1), "{err}");
    assert!(
        err.contains("shard 2/2 is missing") && err.contains("--allow-partial"),
        "{err}"
    );
    assert!(!a.join("results.jsonl").exists(), "no output on error");
    let partial = mia(&["bench", "merge", p(&a), "--allow-partial"]);
    ok(&partial);
    assert!(String::from_utf8_lossy(&partial.stderr).contains("shard 2/2 is missing"));
    assert_eq!(json_lines(&a.join("results.jsonl")).len(), 2);
    // Both folders: every record, once, into --out; twice gives the same bytes.
    let merged = dir.path().join("merged");
    ok(&mia(&[
        "--quiet",
        "bench",
        "merge",
        p(&a),
        p(&b),
        "--out",
        p(&merged),
    ]));
    let first = std::fs::read(merged.join("results.jsonl")).unwrap();
    ok(&mia(&[
        "--quiet",
        "bench",
        "merge",
        p(&a),
        p(&b),
        "--out",
        p(&merged),
    ]));
    assert_eq!(std::fs::read(merged.join("results.jsonl")).unwrap(), first);
    let recs = json_lines(&merged.join("results.jsonl"));
    assert_eq!(recs.len(), 4);
    // Each value is the shard's, to the bit (the merge used to round some by one ULP), and
    // the folders point at the shard folders.
    let mut from_shards: Vec<serde_json::Value> = json_lines(&a.join("results-shard-1-of-2.jsonl"))
        .into_iter()
        .chain(json_lines(&b.join("results-shard-2-of-2.jsonl")))
        .collect();
    from_shards.sort_by_key(|r| (r["pair_id"].to_string(), r["config"].to_string()));
    for (m, s) in recs.iter().zip(&from_shards) {
        for k in ["ss", "cs", "nl", "sl", "time_s", "design_ss"] {
            assert_eq!(
                m[k].as_f64().map(f64::to_bits),
                s[k].as_f64().map(f64::to_bits),
                "{k}"
            );
        }
        assert_eq!(m["views"], s["views"]);
        assert!(Path::new(m["design_dir"].as_str().unwrap()).is_absolute());
    }
    // A shard of another build is refused, naming the file.
    let other = b.join("results-shard-2-of-2.jsonl");
    let text = std::fs::read_to_string(&other).unwrap();
    let retagged: String = json_lines(&other)
        .into_iter()
        .map(|mut r| {
            r["commit"] = serde_json::json!("0000000000other");
            format!("{}\n", serde_json::to_string(&r).unwrap())
        })
        .collect();
    std::fs::write(&other, retagged).unwrap();
    let mixed = mia(&["bench", "merge", p(&a), p(&b)]);
    let err = String::from_utf8_lossy(&mixed.stderr);
    assert_eq!(mixed.status.code(), Some(1), "{err}");
    assert!(
        err.contains("results-shard-2-of-2.jsonl") && err.contains("commit 0000000000other"),
        "{err}"
    );
    std::fs::write(&other, text).unwrap();
    // A Slurm dry run (no Slurm needed) writes the array script with limits estimated from
    // these measured jobs, and submits nothing.
    let plan_dir = dir.path().join("plan");
    let dry = ok(&mia(&[
        "bench",
        "--suite",
        p(&suite),
        "--out",
        p(&plan_dir),
        "--slurm",
        "--tasks",
        "2",
        "--dry-run",
        "--estimate-from",
        p(&merged.join("results.jsonl")),
    ]));
    assert!(
        dry.contains("longest task") && dry.contains("Full: 2 measured job(s) at grid 16³"),
        "{dry}"
    );
    let script = std::fs::read_to_string(plan_dir.join("slurm/array.sbatch")).unwrap();
    for needle in [
        "#SBATCH --array=1-2",
        "#SBATCH --time=00:05:00",
        "#SBATCH --mem=512M",
        "--shard \"${SLURM_ARRAY_TASK_ID}/2\" --resume",
    ] {
        assert!(script.contains(needle), "{needle}:\n{script}");
    }
    assert!(!plan_dir.join("slurm/job.json").exists());
    assert!(!plan_dir.join("suite.json").exists());
    // A 0-based shard file of an older version is named, not silently merged.
    std::fs::write(b.join("results-shard-0-of-2.jsonl"), "").unwrap();
    let old = mia(&["bench", "merge", p(&a), p(&b)]);
    let err = String::from_utf8_lossy(&old.stderr);
    assert_eq!(old.status.code(), Some(1), "{err}");
    assert!(
        err.contains("results-shard-0-of-2.jsonl") && err.contains("numbered from 1"),
        "{err}"
    );
}

/// xorshift64*: the crash moments, from a fixed seed.
struct Rng(u64);
impl Rng {
    fn unit(&mut self) -> f64 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        (self.0.wrapping_mul(0x2545F4914F6CDD1D) >> 11) as f64 / (1u64 << 53) as f64
    }
}

#[test]
fn kill_9_at_random_moments_then_resume_gives_the_records_of_an_uninterrupted_run() {
    let dir = tempfile::tempdir().unwrap();
    let suite = tiny_suite(dir.path(), 60);
    let whole = dir.path().join("whole");
    let t0 = Instant::now();
    ok(&mia(&[
        "--quiet",
        "bench",
        "--suite",
        p(&suite),
        "--out",
        p(&whole),
    ]));
    let span = t0.elapsed().as_secs_f64();
    let crashed = dir.path().join("crashed");
    let mut rng = Rng(0x5EED_0016);
    let mut kills = 0;
    for round in 0..4 {
        let mut args = vec![
            "--quiet",
            "bench",
            "--suite",
            p(&suite),
            "--out",
            p(&crashed),
        ];
        if round > 0 || crashed.join("results.jsonl").exists() {
            args.push("--resume");
        }
        let mut child = mia_cmd(&args).spawn().unwrap();
        // Anywhere in the run: while the dataset, a design, a render or an append is busy.
        let at = Duration::from_secs_f64(span * (0.05 + 0.9 * rng.unit()));
        std::thread::sleep(at);
        if child.try_wait().unwrap().is_none() {
            child.kill().unwrap(); // SIGKILL
            kills += 1;
        }
        child.wait().unwrap();
        // Whatever is on disk reads back: whole records only, one per job.
        let path = crashed.join("results.jsonl");
        if path.exists() {
            let text = std::fs::read_to_string(&path).unwrap();
            let complete: Vec<&str> = text.lines().filter(|l| l.ends_with('}')).collect();
            let mut keys: Vec<String> = complete
                .iter()
                .filter_map(|l| serde_json::from_str::<serde_json::Value>(l).ok())
                .map(|r| format!("{}/{}", r["pair_id"], r["config"]))
                .collect();
            let n = keys.len();
            keys.dedup();
            assert_eq!(keys.len(), n, "a job recorded twice:\n{text}");
        }
    }
    assert!(kills >= 2, "only {kills} runs were still busy when killed");
    ok(&mia(&[
        "--quiet",
        "bench",
        "--suite",
        p(&suite),
        "--out",
        p(&crashed),
        "--resume",
    ]));
    assert_eq!(
        sorted_comparable(&crashed.join("results.jsonl")),
        sorted_comparable(&whole.join("results.jsonl")),
        "records after {kills} kills and resumes differ from an uninterrupted run"
    );
}
