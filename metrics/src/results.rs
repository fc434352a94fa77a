//! The results record: the records a benchmark writes, one JSON line per (pair, config) in
//! `results.jsonl`, appended as each job finishes so an interrupted run keeps everything it
//! finished and `--resume` can skip it; and its reader, appender and merger, which tables,
//! reports and the pipeline all use. Field names are the file format: change them only
//! together with every reader.

use crate::error::MetricsError;
use serde::{Deserialize, Serialize};
use std::collections::{BTreeMap, HashSet};
use std::io::Write;
use std::path::Path;

/// Printability of one mesh (DESIGN.md §6), reported beside the four metrics.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct Printability {
    /// Connected components (by shared vertices).
    pub components: usize,
    /// Every edge is shared by exactly two faces.
    pub watertight: bool,
    /// Edges shared by more than two faces.
    pub non_manifold_edges: usize,
    /// Edges used by one face only.
    pub boundary_edges: usize,
    /// Enclosed volume, cm³.
    pub volume_cm3: f64,
    /// Surface area, cm².
    pub area_cm2: f64,
    /// Axis-aligned bounding box, metres: [min, max].
    pub bbox_min: [f64; 3],
    pub bbox_max: [f64; 3],
    /// Estimate of the thinnest wall, millimetres (see the printability module).
    pub thinnest_wall_mm: f64,
    pub vertices: usize,
    pub triangles: usize,
}

/// The metrics of one view at one sampled angle.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ViewMetrics {
    pub angle_index: usize,
    pub elevation_deg: f64,
    pub azimuth_deg: f64,
    /// `direct` or `mirror`.
    pub view: String,
    /// Shape score (IoU), ↑.
    pub ss: f64,
    /// Colour error over P ∩ T, ↓; `None` when P ∩ T is empty.
    pub cs: Option<f64>,
    /// Noise level, ↓.
    pub nl: f64,
    /// Pixels in the predicted and the target mask.
    pub predicted_pixels: usize,
    pub target_pixels: usize,
}

/// One (pair, config) result of a benchmark run.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct BenchRecord {
    /// Suite name (the suite file's stem).
    pub suite: String,
    /// Identifier of the image pair, unique within the suite.
    pub pair_id: String,
    /// Category of the pair (latin, digit, cjk, emoji, shape, ...).
    pub category: String,
    /// Config label as in the paper's tables: `Full`, `-PAC`, `-PWA`, `-IVP`, `-SCD`, `SA`,
    /// `SAR`, `automia-dual`.
    pub config: String,
    /// Optimizer method: `automia`, `automia-dual`, `sar` or `sa`.
    pub method: String,
    pub grid: u32,
    pub iters: u32,
    pub seed: u64,
    /// Target images (paths as given in the suite or dataset manifest).
    pub front: String,
    pub mirror: String,
    /// Means over views and angles (DESIGN.md §6); `cs` is `None` for methods without colour.
    pub ss: f64,
    pub cs: Option<f64>,
    pub nl: f64,
    pub sl: f64,
    /// The same SS/CS computed by the optimizer's own renderer at design time.
    pub design_ss: Option<f64>,
    pub design_cs: Option<f64>,
    /// Wall time of the design, seconds, and its peak resident memory, bytes.
    pub time_s: f64,
    pub peak_rss_bytes: u64,
    pub printability: Printability,
    /// Per view and sampled angle.
    pub views: Vec<ViewMetrics>,
    /// Folders of this result, relative to the bench folder: `design.json`,
    /// `preview_*.png`, `design.ply` in the first; `render.json` and the renders in the second.
    pub design_dir: String,
    pub render_dir: String,
    /// Set when the run failed; the metrics are then meaningless and tables skip the record.
    #[serde(default)]
    pub error: Option<String>,
}

/// Reads a `results.jsonl` (one [`BenchRecord`] per line; blank lines are skipped). Errors
/// name the file and the line.
pub fn read_results_jsonl(path: &Path) -> Result<Vec<BenchRecord>, MetricsError> {
    let text = std::fs::read_to_string(path).map_err(|e| MetricsError::File {
        path: path.to_path_buf(),
        message: format!("cannot read: {e}"),
    })?;
    let lines: Vec<&str> = text.lines().collect();
    let mut records = Vec::with_capacity(lines.len());
    for (i, line) in lines.iter().enumerate() {
        if line.trim().is_empty() {
            continue;
        }
        match serde_json::from_str(line) {
            // Out-of-range values make an error record (see the validity module).
            Ok(r) => records.push(crate::validity::checked(r)),
            // A last line without its newline was torn by a killed run: the bench appends
            // whole lines, so it is skipped rather than failing the whole file.
            Err(_) if i + 1 == lines.len() && !text.ends_with('\n') => {}
            Err(e) => {
                return Err(MetricsError::File {
                    path: path.to_path_buf(),
                    message: format!("line {}: not a bench record: {e}", i + 1),
                })
            }
        }
    }
    Ok(records)
}

/// Reads every complete record, as [`read_results_jsonl`]; a missing file has none.
pub fn load_results(path: &Path) -> Result<Vec<BenchRecord>, MetricsError> {
    if !path.exists() {
        return Ok(Vec::new());
    }
    read_results_jsonl(path)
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
pub fn append_result(path: &Path, record: &BenchRecord) -> Result<(), MetricsError> {
    let io = |e: std::io::Error| MetricsError::Io {
        path: path.to_path_buf(),
        source: e,
    };
    let mut line = serde_json::to_string(record)?;
    line.push('\n');
    if let Ok(text) = std::fs::read(path) {
        if !text.is_empty() && !text.ends_with(b"\n") {
            let cut = text.iter().rposition(|&b| b == b'\n').map_or(0, |p| p + 1);
            let f = std::fs::OpenOptions::new()
                .write(true)
                .open(path)
                .map_err(io)?;
            f.set_len(cut as u64).map_err(io)?;
        }
    }
    let mut f = std::fs::OpenOptions::new()
        .create(true)
        .append(true)
        .open(path)
        .map_err(|e| MetricsError::File {
            path: path.to_path_buf(),
            message: format!("cannot open for appending: {e}"),
        })?;
    // On a failed write (a full disk) the file is cut back to its earlier records, so no torn
    // line is left for the next reader.
    let before = f.metadata().map_err(io)?.len();
    if let Err(e) = f.write_all(line.as_bytes()).and_then(|()| f.sync_data()) {
        let _ = f.set_len(before);
        return Err(io(e));
    }
    Ok(())
}

/// Joins result files (for example one per shard), keeping the last record of each
/// (pair, config), and writes them atomically to `out`.
pub fn merge_results(inputs: &[&Path], out: &Path) -> Result<Vec<BenchRecord>, MetricsError> {
    let mut by_key: BTreeMap<(String, String), BenchRecord> = BTreeMap::new();
    for p in inputs {
        if !p.exists() {
            return Err(MetricsError::File {
                path: p.to_path_buf(),
                message: "no such results file".into(),
            });
        }
        for r in load_results(p)? {
            by_key.insert((r.pair_id.clone(), r.config.clone()), r);
        }
    }
    let records: Vec<BenchRecord> = by_key.into_values().collect();
    write_results(out, &records)?;
    Ok(records)
}

/// Writes `records` as a whole `results.jsonl`, one line each, atomically.
pub fn write_results(path: &Path, records: &[BenchRecord]) -> Result<(), MetricsError> {
    let mut text = String::new();
    for r in records {
        text.push_str(&serde_json::to_string(r)?);
        text.push('\n');
    }
    scenes::atomic::write_bytes(path, text.as_bytes()).map_err(|e| MetricsError::Io {
        path: path.to_path_buf(),
        source: e,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn record(pair: usize, config: &str) -> BenchRecord {
        BenchRecord {
            suite: "quick".into(),
            pair_id: format!("p{pair}"),
            category: "latin".into(),
            config: config.into(),
            method: "automia".into(),
            grid: 32,
            iters: 100,
            seed: 0,
            front: "a.png".into(),
            mirror: "b.png".into(),
            ss: 0.9,
            cs: Some(0.02),
            nl: 0.05,
            sl: 0.98,
            design_ss: None,
            design_cs: None,
            time_s: 1.0,
            peak_rss_bytes: 1,
            printability: Printability::default(),
            views: vec![],
            design_dir: String::new(),
            render_dir: String::new(),
            error: None,
        }
    }

    #[test]
    fn reads_jsonl_and_names_bad_lines() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("results.jsonl");
        let good = serde_json::to_string(&record(0, "Full")).unwrap();
        std::fs::write(&path, format!("{good}\n\n{good}\n")).unwrap();
        assert_eq!(read_results_jsonl(&path).unwrap().len(), 2);
        std::fs::write(&path, format!("{good}\n{{\"suite\": 1}}\n")).unwrap();
        let err = read_results_jsonl(&path).unwrap_err().to_string();
        assert!(
            err.contains("results.jsonl") && err.contains("line 2"),
            "{err}"
        );
        // A torn last line (no newline) from a killed run is skipped.
        std::fs::write(&path, format!("{good}\n{}", &good[..good.len() / 2])).unwrap();
        assert_eq!(read_results_jsonl(&path).unwrap().len(), 1);
    }

    #[test]
    fn append_cuts_a_torn_line_and_merge_keeps_the_last_record() {
        let dir = tempfile::tempdir().unwrap();
        let a = dir.path().join("a.jsonl");
        let good = serde_json::to_string(&record(0, "Full")).unwrap();
        std::fs::write(&a, format!("{good}\n{}", &good[..10])).unwrap();
        let mut later = record(0, "Full");
        later.ss = 0.5;
        append_result(&a, &later).unwrap();
        let text = std::fs::read_to_string(&a).unwrap();
        assert_eq!(
            text,
            format!("{good}\n{}\n", serde_json::to_string(&later).unwrap())
        );
        let b = dir.path().join("b.jsonl");
        append_result(&b, &record(1, "SA")).unwrap();
        let out = dir.path().join("out.jsonl");
        let merged = merge_results(&[&a, &b], &out).unwrap();
        assert_eq!(merged.len(), 2);
        assert_eq!(merged[0].ss, 0.5);
        assert_eq!(load_results(&out).unwrap(), merged);
        assert_eq!(finished(&merged).len(), 2);
        let e = merge_results(&[&dir.path().join("none.jsonl")], &out).unwrap_err();
        assert!(e.to_string().contains("no such results file"), "{e}");
    }
}
