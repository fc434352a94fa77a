//! The paper's comparison and ablation tables (DESIGN.md §7) built from bench records: mean ±
//! 95% confidence interval over pairs, n, the paper's value beside ours, and a paired test of
//! each config against Full. Their Markdown form is in `markdown.rs`.

use serde::{Deserialize, Serialize};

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
    /// SS over the sampled angles.
    pub ss: Option<MeanCi>,
    /// SS at the nominal view (records that carry it).
    #[serde(default)]
    pub ss_nominal: Option<MeanCi>,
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

use crate::results::BenchRecord;
use crate::stats::{mean_ci, paired_t_test, MeanCi};
use std::collections::{BTreeMap, BTreeSet};

/// Rows of the main comparison, in the paper's order (`Full` is AutoMIA).
pub const MAIN_CONFIGS: [&str; 4] = ["SA", "SAR", "Full", "automia-dual"];
/// Rows of the ablation, in the paper's order.
pub const ABLATION_CONFIGS: [&str; 5] = ["Full", "-PAC", "-PWA", "-IVP", "-SCD"];
/// The reference config of the paired tests.
pub const REFERENCE_CONFIG: &str = "Full";
/// Bytes per megabyte in `peak_rss_mb` (decimal, as the paper's GB).
const BYTES_PER_MB: f64 = 1e6;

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
        ss_nominal: mean_ci(&values(&|r| r.ss_nominal)),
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
            ss_nominal: None,
            cs_nominal: None,
            design_ss: None,
            design_cs: None,
            time_s: 10.0 + pair as f64,
            peak_rss_bytes: 500_000_000 + 1_000_000 * pair as u64,
            wall_s: 0.0,
            printability: Printability::default(),
            views: Vec::new(),
            design_dir: String::new(),
            render_dir: String::new(),
            commit: String::new(),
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
            "| SL ↑ | NL ↓ | SS nominal ↑ | SS range ↑ | CS ↓ | Time | Memory |",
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
}
