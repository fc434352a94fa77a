//! The nightly history: one JSON line per run with per-config means and 95% intervals, and the
//! regression rule that turns two nights into alerts.
//!
//! # Regression rule
//!
//! For every config `c` and metric `m` of the current entry, the *baseline* is the latest
//! earlier entry of the same suite that has `m` for `c` (entries with the same date, commit and
//! suite as the current one are the current run itself and are skipped). With the baseline
//! mean `μ₀ ± h₀` and the current `μ₁ ± h₁` (`h`: half widths of the 95% intervals), the *bad
//! change* is `μ₁ − μ₀` for metrics where lower is better (CS, NL, time) and `μ₀ − μ₁` where
//! higher is better (SS, SL). The metric has regressed when
//!
//! `bad change > max(tolerance_m, √(h₀² + h₁²))`,
//!
//! that is, the 95% interval of the difference of the two means (independent runs, normal
//! approximation) lies entirely on the bad side, and the move is larger than the metric's
//! tolerance (`RegressionConfig`; for time the tolerance is relative to `μ₀`, and at least
//! `time_abs_s` seconds). The tolerance
//! keeps deterministic one-pair runs (interval 0) from flagging rounding-level changes.
//!
//! A metric whose definition changed (SL since it is measured at a fixed physical scale,
//! `metrics::sl`) carries its definition's version in the entry; an entry measured under
//! another version is no baseline for it, so a new definition starts its own history
//! instead of raising a false alarm.

use crate::config::RegressionConfig;
use crate::error::ReportError;
use metrics::{MeanCi, TableRow, Tables};
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;
use std::path::Path;

/// Per-config summary stored in the history.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ConfigStats {
    /// Pairs that entered the means.
    pub n: usize,
    /// SS over the sampled angles, and at the nominal view (absent in older entries).
    pub ss: Option<MeanCi>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub ss_nominal: Option<MeanCi>,
    pub cs: Option<MeanCi>,
    pub nl: Option<MeanCi>,
    pub sl: Option<MeanCi>,
    pub time_s: Option<MeanCi>,
}

/// One night (or one run) of the history file.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct HistoryEntry {
    /// UTC date and time of the run, ISO 8601.
    pub date: String,
    pub commit: String,
    /// Suite name; regressions compare entries of the same suite only.
    pub suite: String,
    /// By config label (`Full`, `-PAC`, `hull`, ...).
    pub configs: BTreeMap<String, ConfigStats>,
    /// Definition version by metric key, for metrics past their first definition; a metric
    /// absent here (every metric of an older entry) was measured under version 1.
    #[serde(default, skip_serializing_if = "BTreeMap::is_empty")]
    pub definitions: BTreeMap<String, u32>,
}

impl HistoryEntry {
    /// Summarises the tables of one run (main and ablation rows; `Full` appears once).
    pub fn from_tables(date: &str, commit: &str, suite: &str, tables: &Tables) -> Self {
        let mut configs = BTreeMap::new();
        for row in tables.main.iter().chain(&tables.ablation) {
            configs
                .entry(row.config.clone())
                .or_insert_with(|| ConfigStats::from_row(row));
        }
        HistoryEntry {
            date: date.to_string(),
            commit: commit.to_string(),
            suite: suite.to_string(),
            configs,
            definitions: Metric::ALL
                .iter()
                .filter(|m| m.definition() > 1)
                .map(|m| (m.key().to_string(), m.definition()))
                .collect(),
        }
    }

    /// The version of `metric`'s definition this entry was measured under.
    pub fn definition(&self, metric: Metric) -> u32 {
        self.definitions.get(metric.key()).copied().unwrap_or(1)
    }

    fn same_run(&self, other: &HistoryEntry) -> bool {
        self.date == other.date && self.commit == other.commit && self.suite == other.suite
    }
}

impl ConfigStats {
    fn from_row(row: &TableRow) -> Self {
        ConfigStats {
            n: row.n,
            ss: row.ss,
            ss_nominal: row.ss_nominal,
            cs: row.cs,
            nl: row.nl,
            sl: row.sl,
            time_s: row.time_s,
        }
    }

    pub fn get(&self, metric: Metric) -> Option<MeanCi> {
        match metric {
            Metric::Ss => self.ss,
            Metric::SsNominal => self.ss_nominal,
            Metric::Cs => self.cs,
            Metric::Nl => self.nl,
            Metric::Sl => self.sl,
            Metric::Time => self.time_s,
        }
    }
}

/// The metrics the history tracks.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Metric {
    /// SS over the sampled angles.
    Ss,
    /// SS at the nominal view.
    SsNominal,
    Cs,
    Nl,
    Sl,
    Time,
}

impl Metric {
    pub const ALL: [Metric; 6] = [
        Metric::SsNominal,
        Metric::Ss,
        Metric::Cs,
        Metric::Nl,
        Metric::Sl,
        Metric::Time,
    ];

    pub fn higher_is_better(self) -> bool {
        matches!(self, Metric::Ss | Metric::SsNominal | Metric::Sl)
    }

    pub fn name(self) -> &'static str {
        match self {
            Metric::Ss => "SS range",
            Metric::SsNominal => "SS nominal",
            Metric::Cs => "CS",
            Metric::Nl => "NL",
            Metric::Sl => "SL",
            Metric::Time => "design time",
        }
    }

    /// Lower-case identifier for file names (`ss`, ..., `time`).
    pub fn key(self) -> &'static str {
        match self {
            Metric::Ss => "ss",
            Metric::SsNominal => "ss_nominal",
            Metric::Cs => "cs",
            Metric::Nl => "nl",
            Metric::Sl => "sl",
            Metric::Time => "time",
        }
    }

    /// Axis label with unit and direction.
    pub fn label(self) -> &'static str {
        match self {
            Metric::Ss => "SS over the sampled angles (IoU, higher is better)",
            Metric::SsNominal => "SS at the nominal view (IoU, higher is better)",
            Metric::Cs => "CS (colour error, lower is better)",
            Metric::Nl => "NL (noise level, lower is better)",
            Metric::Sl => "SL (smooth level, higher is better)",
            Metric::Time => "design time (s, lower is better)",
        }
    }

    /// The version of the metric's current definition: 2 for SL (fixed physical scale since
    /// issue 12; version 1 tended to 1 as a mesh was refined), 1 for the others.
    pub fn definition(self) -> u32 {
        match self {
            Metric::Sl => 2,
            _ => 1,
        }
    }

    fn tolerance(self, cfg: &RegressionConfig, baseline_mean: f64) -> f64 {
        match self {
            Metric::Ss | Metric::SsNominal => cfg.ss,
            Metric::Cs => cfg.cs,
            Metric::Nl => cfg.nl,
            Metric::Sl => cfg.sl,
            Metric::Time => (cfg.time_rel * baseline_mean.abs()).max(cfg.time_abs_s),
        }
    }
}

/// One metric of one config that got worse beyond its confidence interval.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Regression {
    pub config: String,
    pub metric: Metric,
    pub previous: MeanCi,
    pub current: MeanCi,
    /// Date and commit of the baseline entry.
    pub previous_date: String,
    pub previous_commit: String,
    /// The change in the bad direction (positive), and the threshold it exceeded.
    pub bad_change: f64,
    pub threshold: f64,
}

impl std::fmt::Display for Regression {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "{} {}: {:.4} ± {:.4} (n={}) -> {:.4} ± {:.4} (n={}), worse by {:.4} > {:.4} \
             (baseline {} {})",
            self.config,
            self.metric.name(),
            self.previous.mean,
            self.previous.ci95,
            self.previous.n,
            self.current.mean,
            self.current.ci95,
            self.current.n,
            self.bad_change,
            self.threshold,
            self.previous_date,
            short_commit(&self.previous_commit)
        )
    }
}

/// The first 10 characters of a commit hash, plus `-dirty` when present.
pub fn short_commit(commit: &str) -> String {
    let dirty = commit.ends_with("-dirty");
    let hash = commit.trim_end_matches("-dirty");
    let short: String = hash.chars().take(10).collect();
    if dirty {
        format!("{short}-dirty")
    } else {
        short
    }
}

/// Applies the module's regression rule with the default tolerances.
pub fn detect_regressions(history: &[HistoryEntry], current: &HistoryEntry) -> Vec<Regression> {
    detect_regressions_with(history, current, &RegressionConfig::default())
}

/// Applies the module's regression rule to `current` against `history` (oldest first).
pub fn detect_regressions_with(
    history: &[HistoryEntry],
    current: &HistoryEntry,
    cfg: &RegressionConfig,
) -> Vec<Regression> {
    let mut found = Vec::new();
    for (config, stats) in &current.configs {
        for metric in Metric::ALL {
            let Some(cur) = stats.get(metric) else {
                continue;
            };
            let baseline = history.iter().rev().find_map(|e| {
                if e.suite != current.suite
                    || e.same_run(current)
                    || e.definition(metric) != current.definition(metric)
                {
                    return None;
                }
                e.configs
                    .get(config)
                    .and_then(|s| s.get(metric))
                    .map(|m| (e, m))
            });
            let Some((entry, prev)) = baseline else {
                continue;
            };
            let bad_change = if metric.higher_is_better() {
                prev.mean - cur.mean
            } else {
                cur.mean - prev.mean
            };
            let interval = (prev.ci95 * prev.ci95 + cur.ci95 * cur.ci95).sqrt();
            let threshold = metric.tolerance(cfg, prev.mean).max(interval);
            if bad_change > threshold {
                found.push(Regression {
                    config: config.clone(),
                    metric,
                    previous: prev,
                    current: cur,
                    previous_date: entry.date.clone(),
                    previous_commit: entry.commit.clone(),
                    bad_change,
                    threshold,
                });
            }
        }
    }
    found
}

/// Reads every entry of a history file (oldest first). A missing file is an empty history;
/// a line that does not parse is an error naming the file and line.
pub fn load(history: &Path) -> Result<Vec<HistoryEntry>, ReportError> {
    let text = match std::fs::read_to_string(history) {
        Ok(t) => t,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(Vec::new()),
        Err(e) => return Err(ReportError::io(history, e)),
    };
    let mut entries = Vec::new();
    for (i, line) in text.lines().enumerate() {
        if line.trim().is_empty() {
            continue;
        }
        let entry: HistoryEntry = serde_json::from_str(line).map_err(|e| ReportError::Parse {
            path: history.to_path_buf(),
            line: i + 1,
            message: format!("not a history entry: {e}"),
        })?;
        if let Some(problem) = out_of_range(&entry) {
            return Err(ReportError::Parse {
                path: history.to_path_buf(),
                line: i + 1,
                message: problem,
            });
        }
        entries.push(entry);
    }
    Ok(entries)
}

/// The first value of `entry` that the history plots cannot show: a mean outside its
/// metric's range (SS, CS, NL, SL in [0, 1]; time in [0, `metrics::MAX_TIME_S`]) or a
/// half width that is negative, not finite or a thousand times wider than that range.
fn out_of_range(entry: &HistoryEntry) -> Option<String> {
    for (config, stats) in &entry.configs {
        for metric in Metric::ALL {
            let Some(m) = stats.get(metric) else { continue };
            let hi = if metric == Metric::Time {
                metrics::MAX_TIME_S
            } else {
                1.0
            };
            // A half width may exceed the range (few pairs, wide spread), not by orders.
            for (what, v, top) in [("mean", m.mean, hi), ("ci95", m.ci95, 1e3 * hi)] {
                if !(v.is_finite() && (0.0..=top).contains(&v)) {
                    return Some(format!(
                        "`{config}` {} {what} = {v:e} is out of range (expected in [0, {top}])",
                        metric.key()
                    ));
                }
            }
        }
    }
    None
}

/// Appends one entry as a JSON line: reads the whole file, adds the line, writes a temporary
/// file beside it and renames it over the original, so a crash leaves either the old or the
/// new file and earlier lines (even ones this version cannot parse) are never lost.
pub fn append(history: &Path, entry: &HistoryEntry) -> Result<(), ReportError> {
    let mut bytes = match std::fs::read(history) {
        Ok(b) => b,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => Vec::new(),
        Err(e) => return Err(ReportError::io(history, e)),
    };
    if !bytes.is_empty() && !bytes.ends_with(b"\n") {
        bytes.push(b'\n');
    }
    let line = serde_json::to_string(entry).map_err(|e| ReportError::Invalid {
        path: history.to_path_buf(),
        message: format!("cannot serialise the history entry: {e}"),
    })?;
    bytes.extend_from_slice(line.as_bytes());
    bytes.push(b'\n');
    scenes::atomic::write_bytes(history, &bytes).map_err(|e| ReportError::io(history, e))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn mc(mean: f64, ci95: f64) -> Option<MeanCi> {
        Some(MeanCi { mean, ci95, n: 4 })
    }

    fn entry(date: &str, ss: f64, nl: f64, time: f64) -> HistoryEntry {
        let mut configs = BTreeMap::new();
        configs.insert(
            "Full".to_string(),
            ConfigStats {
                n: 4,
                ss: mc(ss, 0.02),
                ss_nominal: None,
                cs: mc(0.03, 0.005),
                nl: mc(nl, 0.01),
                sl: mc(0.98, 0.002),
                time_s: mc(time, 3.0),
            },
        );
        HistoryEntry {
            date: date.into(),
            commit: format!("c{date}"),
            suite: "nightly".into(),
            configs,
            definitions: BTreeMap::from([("sl".to_string(), 2)]),
        }
    }

    #[test]
    fn moves_inside_the_interval_or_for_the_better_are_not_flagged() {
        let cfg = RegressionConfig::default();
        let past = vec![entry("d1", 0.90, 0.05, 60.0)];
        // SS down by 0.02 < sqrt(2)·0.02; NL better; time 20% slower < 25%.
        let now = entry("d2", 0.88, 0.03, 72.0);
        assert!(detect_regressions_with(&past, &now, &cfg).is_empty());
    }

    #[test]
    fn a_second_long_design_time_is_judged_in_seconds_not_shares() {
        let cfg = RegressionConfig::default();
        let with_time = |date: &str, t: f64, h: f64| {
            let mut e = entry(date, 0.9, 0.05, t);
            e.configs.get_mut("Full").unwrap().time_s = mc(t, h);
            e
        };
        // 0.23 → 0.53 s (the load of a shared machine): 130% slower, 0.3 s, not flagged.
        let past = vec![with_time("d1", 0.234, 0.098)];
        let now = with_time("d2", 0.526, 0.208);
        assert!(detect_regressions_with(&past, &now, &cfg).is_empty());
        // 20 → 40 s is flagged: beyond both 25% and 5 s.
        let past = vec![with_time("d1", 20.0, 0.5)];
        let now = with_time("d2", 40.0, 0.5);
        let r = detect_regressions_with(&past, &now, &cfg);
        assert_eq!(r.len(), 1, "{r:?}");
        assert_eq!(r[0].metric, Metric::Time);
        assert!((r[0].threshold - 5.0).abs() < 1e-12, "{}", r[0].threshold);
    }

    #[test]
    fn a_drop_beyond_the_interval_is_flagged_with_numbers() {
        let cfg = RegressionConfig::default();
        let past = vec![entry("d1", 0.90, 0.05, 60.0), entry("d2", 0.91, 0.05, 60.0)];
        let now = entry("d3", 0.85, 0.05, 60.0);
        let r = detect_regressions_with(&past, &now, &cfg);
        assert_eq!(r.len(), 1, "{r:?}");
        assert_eq!(r[0].metric, Metric::Ss);
        assert_eq!(
            r[0].previous_date, "d2",
            "the latest earlier entry is the baseline"
        );
        assert!((r[0].bad_change - 0.06).abs() < 1e-12);
        assert!((r[0].threshold - (2.0f64 * 0.02 * 0.02).sqrt()).abs() < 1e-12);
        // Lower-is-better metrics regress upwards; time by its relative tolerance.
        let now = entry("d3", 0.91, 0.09, 90.0);
        let mut metrics: Vec<_> = detect_regressions_with(&past, &now, &cfg)
            .iter()
            .map(|r| r.metric)
            .collect();
        metrics.sort();
        assert_eq!(metrics, vec![Metric::Nl, Metric::Time]);
    }

    #[test]
    fn an_entry_of_an_older_definition_is_no_baseline_for_that_metric() {
        let cfg = RegressionConfig::default();
        // A night measured before SL's fixed scale: SL 0.98, and no `definitions` field.
        let line = serde_json::to_string(&entry("d1", 0.90, 0.05, 60.0))
            .unwrap()
            .replace(r#","definitions":{"sl":2}"#, "");
        assert!(!line.contains("definitions"), "{line}");
        let old: HistoryEntry = serde_json::from_str(&line).unwrap();
        assert_eq!(old.definition(Metric::Sl), 1);
        // Tonight SL is 0.91 under the new definition, and SS dropped too.
        let mut now = entry("d2", 0.80, 0.05, 60.0);
        now.configs.get_mut("Full").unwrap().sl = mc(0.91, 0.002);
        let metrics: Vec<_> = detect_regressions_with(std::slice::from_ref(&old), &now, &cfg)
            .iter()
            .map(|r| r.metric)
            .collect();
        assert_eq!(
            metrics,
            vec![Metric::Ss],
            "SL must not compare across definitions"
        );
        // The same drop under one definition is flagged.
        let mut same = old;
        same.definitions = now.definitions.clone();
        let metrics: Vec<_> = detect_regressions_with(&[same], &now, &cfg)
            .iter()
            .map(|r| r.metric)
            .collect();
        assert_eq!(metrics, vec![Metric::Ss, Metric::Sl]);
    }

    #[test]
    fn other_suites_and_the_run_itself_are_not_baselines() {
        let cfg = RegressionConfig::default();
        let mut other = entry("d1", 0.99, 0.01, 10.0);
        other.suite = "quick".into();
        let now = entry("d2", 0.80, 0.2, 100.0);
        assert!(detect_regressions_with(&[other, now.clone()], &now, &cfg).is_empty());
    }

    #[test]
    fn append_keeps_earlier_lines_and_load_reads_them_back() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("hist/history.jsonl");
        let a = entry("d1", 0.9, 0.05, 60.0);
        let b = entry("d2", 0.8, 0.05, 60.0);
        append(&path, &a).unwrap();
        // A last line without its newline (an older writer) must stay intact.
        let mut text = std::fs::read_to_string(&path).unwrap();
        text.pop();
        std::fs::write(&path, &text).unwrap();
        append(&path, &b).unwrap();
        assert_eq!(load(&path).unwrap(), vec![a, b]);
        let names: Vec<_> = std::fs::read_dir(path.parent().unwrap())
            .unwrap()
            .map(|e| e.unwrap().file_name())
            .collect();
        assert_eq!(names.len(), 1, "temporary file left: {names:?}");
        assert!(load(&dir.path().join("none.jsonl")).unwrap().is_empty());
    }

    #[test]
    fn a_corrupt_line_is_reported_with_file_and_line() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("h.jsonl");
        append(&path, &entry("d1", 0.9, 0.05, 60.0)).unwrap();
        let mut text = std::fs::read_to_string(&path).unwrap();
        text.push_str("{not json\n");
        std::fs::write(&path, text).unwrap();
        let err = load(&path).unwrap_err().to_string();
        assert!(err.contains("h.jsonl:2:"), "{err}");
    }

    #[test]
    fn an_out_of_range_value_is_reported_not_plotted() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("h.jsonl");
        append(&path, &entry("d1", 0.9, 0.05, 60.0)).unwrap();
        for (bad, needle) in [
            (entry("d2", 1e300, 0.05, 60.0), "ss mean = 1e300"),
            (entry("d2", 0.9, 0.05, 1e308), "time mean = 1e308"),
        ] {
            let mut text = std::fs::read_to_string(&path).unwrap();
            text.truncate(text.find('\n').unwrap() + 1);
            text.push_str(&format!("{}\n", serde_json::to_string(&bad).unwrap()));
            std::fs::write(&path, text).unwrap();
            let err = load(&path).unwrap_err().to_string();
            assert!(err.contains("h.jsonl:2:") && err.contains(needle), "{err}");
        }
    }
}
