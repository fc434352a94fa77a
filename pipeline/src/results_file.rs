//! `results.jsonl`: one [`BenchRecord`] per line, appended as each job finishes, so an
//! interrupted run keeps everything it finished and `--resume` can skip it.

use metrics::results::BenchRecord;
use std::collections::HashSet;
use std::io::Write;
use std::path::Path;

/// Reads every complete record (a missing file has none); see
/// [`metrics::tables::read_results_jsonl`] for torn last lines and malformed ones.
pub fn load(path: &Path) -> anyhow::Result<Vec<BenchRecord>> {
    if !path.exists() {
        return Ok(Vec::new());
    }
    Ok(metrics::tables::read_results_jsonl(path)?)
}

/// Keys (pair id, config) of the records that finished without error.
pub fn finished(records: &[BenchRecord]) -> HashSet<(String, String)> {
    records
        .iter()
        .filter(|r| r.error.is_none())
        .map(|r| (r.pair_id.clone(), r.config.clone()))
        .collect()
}

/// Appends one record as one line and flushes it to disk. A torn trailing line left by an
/// earlier crash is cut first so the new line starts on its own.
pub fn append(path: &Path, record: &BenchRecord) -> anyhow::Result<()> {
    let mut line = serde_json::to_string(record)?;
    line.push('\n');
    if let Ok(text) = std::fs::read(path) {
        if !text.is_empty() && !text.ends_with(b"\n") {
            let cut = text.iter().rposition(|&b| b == b'\n').map_or(0, |p| p + 1);
            let f = std::fs::OpenOptions::new().write(true).open(path)?;
            f.set_len(cut as u64)?;
        }
    }
    let mut f = std::fs::OpenOptions::new()
        .create(true)
        .append(true)
        .open(path)
        .map_err(|e| anyhow::anyhow!("{}: cannot open for appending: {e}", path.display()))?;
    f.write_all(line.as_bytes())?;
    f.sync_data()?;
    Ok(())
}

/// Joins result files (for example one per shard), keeping the last record of each
/// (pair, config), and writes them atomically to `out`.
pub fn merge(inputs: &[&Path], out: &Path) -> anyhow::Result<Vec<BenchRecord>> {
    let mut by_key: std::collections::BTreeMap<(String, String), BenchRecord> = Default::default();
    for p in inputs {
        anyhow::ensure!(p.exists(), "{}: no such results file", p.display());
        for r in load(p)? {
            by_key.insert((r.pair_id.clone(), r.config.clone()), r);
        }
    }
    let records: Vec<BenchRecord> = by_key.into_values().collect();
    let mut text = String::new();
    for r in &records {
        text.push_str(&serde_json::to_string(r)?);
        text.push('\n');
    }
    scenes::atomic::write_bytes(out, text.as_bytes())?;
    Ok(records)
}
