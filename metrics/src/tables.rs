//! The paper's comparison and ablation tables (DESIGN.md §7) built from bench records: mean ±
//! 95% confidence interval over pairs, n, the paper's value beside ours, and a paired test of
//! each config against Full.

use serde::{Deserialize, Serialize};

/// Mean and the half width of its 95% confidence interval (Student t) over `n` values.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct MeanCi {
    pub mean: f64,
    /// Half width of the 95% interval; 0 when n < 2.
    pub ci95: f64,
    pub n: usize,
}

/// The paper's published figures for one row.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct PaperRow {
    pub sl: f64,
    pub nl: f64,
    pub ss: f64,
    pub cs: Option<f64>,
    pub time_s: Option<f64>,
    pub memory_gb: Option<f64>,
}

/// Two-sided p-values of a paired t-test of this config against Full on the same pairs.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
pub struct PValues {
    pub sl: Option<f64>,
    pub nl: Option<f64>,
    pub ss: Option<f64>,
    pub cs: Option<f64>,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TableRow {
    /// Config label: `Full`, `-PAC`, `-PWA`, `-IVP`, `-SCD`, `SA`, `SAR`, `automia-dual`.
    pub config: String,
    pub n: usize,
    pub sl: Option<MeanCi>,
    pub nl: Option<MeanCi>,
    pub ss: Option<MeanCi>,
    pub cs: Option<MeanCi>,
    pub time_s: Option<MeanCi>,
    pub peak_rss_mb: Option<MeanCi>,
    pub paper: Option<PaperRow>,
    pub p_vs_full: Option<PValues>,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct CategoryTable {
    pub category: String,
    pub rows: Vec<TableRow>,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Tables {
    /// SA, SAR, AutoMIA (Full) and automia-dual, in the paper's layout.
    pub main: Vec<TableRow>,
    /// Full, -PAC, -PWA, -IVP, -SCD.
    pub ablation: Vec<TableRow>,
    pub per_category: Vec<CategoryTable>,
    /// Distinct pairs with at least one successful record.
    pub pairs: usize,
    /// Records that carry an error and were left out.
    pub failed: usize,
}

use crate::error::MetricsError;
use crate::results::BenchRecord;
use crate::stats::{mean_ci, paired_t_test};
use std::collections::{BTreeMap, BTreeSet};
use std::fmt::Write as _;
use std::path::Path;

/// Rows of the main comparison, in the paper's order (`Full` is AutoMIA).
pub const MAIN_CONFIGS: [&str; 4] = ["SA", "SAR", "Full", "automia-dual"];
/// Rows of the ablation, in the paper's order.
pub const ABLATION_CONFIGS: [&str; 5] = ["Full", "-PAC", "-PWA", "-IVP", "-SCD"];
/// The reference config of the paired tests.
pub const REFERENCE_CONFIG: &str = "Full";
/// Bytes per megabyte in `peak_rss_mb` (decimal, as the paper's GB).
const BYTES_PER_MB: f64 = 1e6;
const MB_PER_GB: f64 = 1e3;

/// The paper's figures (DESIGN.md §7) for a config label, `None` for configs the paper lacks.
pub fn paper_row(config: &str) -> Option<PaperRow> {
    let row = |sl, nl, ss, cs, time_s, memory_gb| PaperRow {
        sl,
        nl,
        ss,
        cs,
        time_s,
        memory_gb,
    };
    Some(match config {
        "SA" => row(0.827, 0.507, 0.499, None, Some(50.0), Some(2.5)),
        "SAR" => row(0.834, 0.120, 0.668, None, Some(140.0), Some(3.3)),
        "Full" => row(0.989, 0.049, 0.931, Some(0.018), Some(76.0), Some(2.6)),
        "-PAC" => row(0.910, 0.248, 0.629, Some(0.323), None, None),
        "-PWA" => row(0.822, 0.373, 0.790, Some(0.034), None, None),
        "-IVP" => row(0.979, 0.050, 0.748, Some(0.021), None, None),
        "-SCD" => row(0.755, 0.101, 0.548, Some(0.050), None, None),
        _ => return None,
    })
}

/// Canonical form of a config label: trimmed, with the typographic minus `−` as `-`.
pub fn normalize_config(label: &str) -> String {
    label.trim().replace('−', "-")
}

/// The label printed for a config (`Full` is the paper's "AutoMIA" in the main table).
fn display_name(config: &str, main: bool) -> String {
    match config {
        "Full" if main => "AutoMIA (Full)".to_string(),
        "SA" => "SA (shadow art)".to_string(),
        "SAR" => "SAR (shadow art revisited)".to_string(),
        "automia-dual" => "AutoMIA, two colour fields".to_string(),
        c => c.replace('-', "− "),
    }
}

/// Successful records of one config, keyed by (suite, pair id); a later record of the same
/// pair replaces an earlier one (a re-run after `--resume`).
type ByPair<'a> = BTreeMap<(&'a str, &'a str), &'a BenchRecord>;

fn row_for(config: &str, recs: &ByPair, full: Option<&ByPair>) -> TableRow {
    let values = |f: &dyn Fn(&BenchRecord) -> Option<f64>| -> Vec<f64> {
        recs.values().filter_map(|r| f(r)).collect()
    };
    let p_vs_full = match full {
        Some(full) if config != REFERENCE_CONFIG => {
            let common: Vec<(&BenchRecord, &BenchRecord)> = recs
                .iter()
                .filter_map(|(k, r)| full.get(k).map(|f| (*r, *f)))
                .collect();
            let test = |f: &dyn Fn(&BenchRecord) -> Option<f64>| {
                let (a, b): (Vec<f64>, Vec<f64>) = common
                    .iter()
                    .filter_map(|(r, f_)| Some((f(r)?, f(f_)?)))
                    .unzip();
                paired_t_test(&a, &b)
            };
            (!common.is_empty()).then(|| PValues {
                sl: test(&|r| Some(r.sl)),
                nl: test(&|r| Some(r.nl)),
                ss: test(&|r| Some(r.ss)),
                cs: test(&|r| r.cs),
            })
        }
        _ => None,
    };
    TableRow {
        config: config.to_string(),
        n: recs.len(),
        sl: mean_ci(&values(&|r| Some(r.sl))),
        nl: mean_ci(&values(&|r| Some(r.nl))),
        ss: mean_ci(&values(&|r| Some(r.ss))),
        cs: mean_ci(&values(&|r| r.cs)),
        time_s: mean_ci(&values(&|r| Some(r.time_s))),
        peak_rss_mb: mean_ci(&values(&|r| Some(r.peak_rss_bytes as f64 / BYTES_PER_MB))),
        paper: paper_row(config),
        p_vs_full,
    }
}

/// Groups successful records by config, in the order: main configs, ablation configs, then any
/// other label alphabetically.
fn group<'a>(records: &[&'a BenchRecord]) -> Vec<(String, ByPair<'a>)> {
    let mut by_config: BTreeMap<String, ByPair<'a>> = BTreeMap::new();
    for r in records {
        by_config
            .entry(normalize_config(&r.config))
            .or_default()
            .insert((r.suite.as_str(), r.pair_id.as_str()), r);
    }
    let known: Vec<&str> = MAIN_CONFIGS
        .iter()
        .chain(ABLATION_CONFIGS.iter().skip(1))
        .copied()
        .collect();
    let mut out: Vec<(String, ByPair<'a>)> = Vec::new();
    for k in &known {
        if let Some(v) = by_config.remove(*k) {
            out.push((k.to_string(), v));
        }
    }
    out.extend(by_config);
    out
}

/// Rows for `configs` (every one, with n = 0 where no record has it, so the paper's value
/// still shows), then rows for `extra` configs that have records.
fn rows(configs: &[&str], grouped: &[(String, ByPair)], extra: &[String]) -> Vec<TableRow> {
    let empty = ByPair::new();
    let find = |c: &str| grouped.iter().find(|(k, _)| k == c).map(|(_, v)| v);
    let full = find(REFERENCE_CONFIG);
    configs
        .iter()
        .map(|c| c.to_string())
        .chain(extra.iter().cloned())
        .map(|c| row_for(&c, find(&c).unwrap_or(&empty), full))
        .collect()
}

/// The main comparison, the ablation and the per-category tables of a benchmark run
/// (DESIGN.md §7). Records with `error` are counted in `failed` and left out.
pub fn build_tables(records: &[BenchRecord]) -> Tables {
    let ok: Vec<&BenchRecord> = records.iter().filter(|r| r.error.is_none()).collect();
    let failed = records.len() - ok.len();
    let pairs: BTreeSet<(&str, &str)> = ok
        .iter()
        .map(|r| (r.suite.as_str(), r.pair_id.as_str()))
        .collect();
    let grouped = group(&ok);
    let known: BTreeSet<&str> = MAIN_CONFIGS
        .iter()
        .chain(&ABLATION_CONFIGS)
        .copied()
        .collect();
    let extra: Vec<String> = grouped
        .iter()
        .map(|(k, _)| k.clone())
        .filter(|k| !known.contains(k.as_str()))
        .collect();
    let main = rows(&MAIN_CONFIGS, &grouped, &extra);
    let ablation = rows(&ABLATION_CONFIGS, &grouped, &[]);
    let categories: BTreeSet<&str> = ok.iter().map(|r| r.category.as_str()).collect();
    let per_category = categories
        .into_iter()
        .map(|cat| {
            let in_cat: Vec<&BenchRecord> =
                ok.iter().copied().filter(|r| r.category == cat).collect();
            let g = group(&in_cat);
            let full = g
                .iter()
                .find(|(k, _)| k == REFERENCE_CONFIG)
                .map(|(_, v)| v);
            CategoryTable {
                category: cat.to_string(),
                rows: g.iter().map(|(c, recs)| row_for(c, recs, full)).collect(),
            }
        })
        .collect();
    Tables {
        main,
        ablation,
        per_category,
        pairs: pairs.len(),
        failed,
    }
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
            Ok(r) => records.push(r),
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

fn fmt_metric(m: Option<MeanCi>, paper: Option<f64>) -> String {
    let ours = match m {
        Some(m) => format!("{:.3} ± {:.3}", m.mean, m.ci95),
        None => "–".to_string(),
    };
    match paper {
        Some(p) => format!("{ours} ({p:.3})"),
        None => ours,
    }
}

fn fmt_time(m: Option<MeanCi>, paper: Option<f64>) -> String {
    let ours = match m {
        Some(m) => format!("{:.1} ± {:.1} s", m.mean, m.ci95),
        None => "–".to_string(),
    };
    match paper {
        Some(p) => format!("{ours} ({p:.0} s)"),
        None => ours,
    }
}

fn fmt_memory(m: Option<MeanCi>, paper_gb: Option<f64>) -> String {
    let ours = match m {
        Some(m) if m.mean >= MB_PER_GB => {
            format!("{:.2} ± {:.2} GB", m.mean / MB_PER_GB, m.ci95 / MB_PER_GB)
        }
        Some(m) => format!("{:.0} ± {:.0} MB", m.mean, m.ci95),
        None => "–".to_string(),
    };
    match paper_gb {
        Some(p) => format!("{ours} ({p:.1} GB)"),
        None => ours,
    }
}

fn fmt_p(p: Option<f64>) -> String {
    match p {
        None => "–".to_string(),
        Some(p) if p < 1e-4 => "< 0.0001".to_string(),
        Some(p) => format!("{p:.4}"),
    }
}

fn table(out: &mut String, head: &str, rows: &[TableRow], main: bool, with_cost: bool) {
    let cost_head = if with_cost { " Time | Memory |" } else { "" };
    let cost_rule = if with_cost { "---|---|" } else { "" };
    let _ = writeln!(out, "| {head} | n | SL ↑ | NL ↓ | SS ↑ | CS ↓ |{cost_head}");
    let _ = writeln!(out, "|---|---|---|---|---|---|{cost_rule}");
    for r in rows {
        let p = r.paper;
        let _ = write!(
            out,
            "| {} | {} | {} | {} | {} | {} |",
            display_name(&r.config, main),
            r.n,
            fmt_metric(r.sl, p.map(|p| p.sl)),
            fmt_metric(r.nl, p.map(|p| p.nl)),
            fmt_metric(r.ss, p.map(|p| p.ss)),
            fmt_metric(r.cs, p.and_then(|p| p.cs)),
        );
        if with_cost {
            let _ = write!(
                out,
                " {} | {} |",
                fmt_time(r.time_s, p.and_then(|p| p.time_s)),
                fmt_memory(r.peak_rss_mb, p.and_then(|p| p.memory_gb)),
            );
        }
        out.push('\n');
    }
}

fn p_table(out: &mut String, rows: &[TableRow], main: bool) {
    let tested: Vec<&TableRow> = rows.iter().filter(|r| r.p_vs_full.is_some()).collect();
    if tested.is_empty() {
        let _ = writeln!(out, "\nNo paired test: no config shares pairs with Full.");
        return;
    }
    let _ = writeln!(
        out,
        "\nPaired t-test against Full on the pairs both have (two-sided p):\n"
    );
    let _ = writeln!(out, "| Config | p SL | p NL | p SS | p CS |");
    let _ = writeln!(out, "|---|---|---|---|---|");
    for r in tested {
        let p = r.p_vs_full.unwrap_or_default();
        let _ = writeln!(
            out,
            "| {} | {} | {} | {} | {} |",
            display_name(&r.config, main),
            fmt_p(p.sl),
            fmt_p(p.nl),
            fmt_p(p.ss),
            fmt_p(p.cs)
        );
    }
}

impl Tables {
    /// The tables as Markdown: the main comparison and the ablation in the paper's column
    /// layout with the paper's value in brackets beside ours, the paired tests, and the
    /// per-category breakdown.
    pub fn to_markdown(&self) -> String {
        let mut out = String::new();
        let _ = writeln!(out, "# Benchmark tables\n");
        let _ = writeln!(
            out,
            "{} pairs; {} failed records left out. Each cell: mean ± half width of the 95% \
             confidence interval (Student t) over the pairs, the paper's value in brackets. \
             n: pairs per row. Memory: peak resident memory of the design (the paper's is \
             GPU memory on an RTX 3090).\n",
            self.pairs, self.failed
        );
        let _ = writeln!(out, "## Main comparison\n");
        table(&mut out, "Method", &self.main, true, true);
        p_table(&mut out, &self.main, true);
        let _ = writeln!(out, "\n## Ablation\n");
        table(&mut out, "Config", &self.ablation, false, true);
        p_table(&mut out, &self.ablation, false);
        let _ = writeln!(out, "\n## Per category\n");
        let _ = writeln!(
            out,
            "The bracketed values are the paper's figures over all of Mirror-2D (it gives no \
             per-category breakdown).\n"
        );
        if self.per_category.is_empty() {
            let _ = writeln!(out, "No successful records.");
        }
        for c in &self.per_category {
            let _ = writeln!(out, "### {}\n", c.category);
            table(&mut out, "Config", &c.rows, false, false);
            out.push('\n');
        }
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::results::Printability;

    fn record(pair: usize, config: &str, category: &str, quality: f64) -> BenchRecord {
        BenchRecord {
            suite: "quick".into(),
            pair_id: format!("p{pair}"),
            category: category.into(),
            config: config.into(),
            method: "automia".into(),
            grid: 32,
            iters: 100,
            seed: 0,
            front: "a.png".into(),
            mirror: "b.png".into(),
            // Small pair-dependent spread so intervals are non-zero.
            ss: quality - 0.01 * pair as f64,
            cs: (config != "SA").then_some(0.05 + 0.002 * pair as f64),
            nl: 1.0 - quality + 0.003 * pair as f64,
            sl: quality + 0.001 * (pair % 3) as f64,
            design_ss: None,
            design_cs: None,
            time_s: 10.0 + pair as f64,
            peak_rss_bytes: 500_000_000 + 1_000_000 * pair as u64,
            printability: Printability::default(),
            views: Vec::new(),
            design_dir: String::new(),
            render_dir: String::new(),
            error: None,
        }
    }

    fn records() -> Vec<BenchRecord> {
        let mut v = Vec::new();
        for pair in 0..6 {
            let cat = if pair < 3 { "latin" } else { "shape" };
            v.push(record(pair, "Full", cat, 0.9));
            v.push(record(pair, "−PAC", cat, 0.7)); // typographic minus is accepted
            v.push(record(pair, "SA", cat, 0.5));
        }
        let mut failed = record(9, "Full", "latin", 0.9);
        failed.error = Some("optimizer diverged".into());
        v.push(failed);
        v
    }

    #[test]
    fn tables_are_complete_and_well_formed() {
        let t = build_tables(&records());
        assert_eq!((t.pairs, t.failed), (6, 1));
        let configs: Vec<&str> = t.main.iter().map(|r| r.config.as_str()).collect();
        assert_eq!(configs, MAIN_CONFIGS);
        let configs: Vec<&str> = t.ablation.iter().map(|r| r.config.as_str()).collect();
        assert_eq!(configs, ABLATION_CONFIGS);
        let full = &t.main[2];
        assert_eq!(full.n, 6);
        let ss = full.ss.unwrap();
        assert!((ss.mean - (0.9 - 0.025)).abs() < 1e-12);
        assert!(ss.ci95 > 0.0);
        assert_eq!(full.paper.unwrap().ss, 0.931);
        assert!(full.p_vs_full.is_none());
        // SAR has no records but keeps its paper row.
        assert_eq!(t.main[1].n, 0);
        assert!(t.main[1].ss.is_none() && t.main[1].paper.is_some());
        // SA has no colour; its difference to Full is constant in SS: p = 0.
        let sa = &t.main[0];
        assert!(sa.cs.is_none());
        let p = sa.p_vs_full.unwrap();
        assert_eq!(p.cs, None);
        assert_eq!(p.ss, Some(0.0));
        let pac = &t.ablation[1];
        assert_eq!(pac.n, 6);
        assert!(pac.p_vs_full.unwrap().sl.is_some());
        assert_eq!(t.per_category.len(), 2);
        assert_eq!(t.per_category[0].category, "latin");
        assert!(t
            .per_category
            .iter()
            .all(|c| c.rows.len() == 3 && c.rows.iter().all(|r| r.n == 3)));
        // JSON round trip.
        let json = serde_json::to_string(&t).unwrap();
        let back: Tables = serde_json::from_str(&json).unwrap();
        assert_eq!(back.main.len(), t.main.len());
        assert_eq!(back.per_category.len(), t.per_category.len());
        let (a, b) = (back.main[2].ss.unwrap(), ss);
        assert!((a.mean - b.mean).abs() < 1e-12 && a.n == b.n);
    }

    #[test]
    fn markdown_has_every_row_and_consistent_columns() {
        let md = build_tables(&records()).to_markdown();
        for needle in [
            "## Main comparison",
            "## Ablation",
            "### latin",
            "### shape",
            "AutoMIA (Full)",
            "(0.931)",
            "− SCD",
            "| SL ↑ | NL ↓ | SS ↑ | CS ↓ | Time | Memory |",
            "(2.6 GB)",
            "1 failed",
        ] {
            assert!(md.contains(needle), "missing {needle:?} in\n{md}");
        }
        // Every table line of a table has the same number of cells as its header.
        let mut cols = None;
        for line in md.lines() {
            if line.starts_with('|') {
                let n = line.matches('|').count();
                match cols {
                    None => cols = Some(n),
                    Some(c) => assert_eq!(c, n, "ragged row: {line}"),
                }
            } else {
                cols = None;
            }
        }
    }

    #[test]
    fn later_record_of_a_pair_replaces_the_earlier() {
        let mut v = records();
        let mut again = record(0, "Full", "latin", 0.9);
        again.ss = 0.0;
        v.push(again);
        let t = build_tables(&v);
        assert_eq!(t.main[2].n, 6);
        let expected = (0.0 + (1..6).map(|p| 0.9 - 0.01 * p as f64).sum::<f64>()) / 6.0;
        assert!((t.main[2].ss.unwrap().mean - expected).abs() < 1e-12);
    }

    #[test]
    fn reads_jsonl_and_names_bad_lines() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("results.jsonl");
        let good = serde_json::to_string(&record(0, "Full", "latin", 0.9)).unwrap();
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
}
