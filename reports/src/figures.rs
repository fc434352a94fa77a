//! The report's plots, built from bench records and the history: SS over viewing elevation per
//! config, SS and NL distributions per config, design time per grid size, and each metric
//! over past nights.

use crate::config::ReportConfig;
use crate::error::ReportError;
use crate::history::{HistoryEntry, Metric, Regression};
use crate::plots::{self, LinePlot, Point, Series, XAxis};
use metrics::mean_ci;
use metrics::record_config;
use metrics::BenchRecord;
use std::collections::BTreeMap;

/// One written plot: file name under `assets/plots`, title and the SVG text.
pub struct Figure {
    pub file: String,
    pub title: String,
    pub svg: String,
    /// One sentence on how to read it.
    pub note: String,
}

/// Configs in table order (main, ablation, then others by name) among those present.
pub fn config_order(records: &[&BenchRecord]) -> Vec<String> {
    let mut present: Vec<String> = records.iter().map(|r| record_config(r)).collect();
    present.sort();
    present.dedup();
    let mut out: Vec<String> = Vec::new();
    for c in metrics::MAIN_CONFIGS
        .iter()
        .chain(metrics::ABLATION_CONFIGS.iter())
    {
        if present.iter().any(|p| p == c) && !out.iter().any(|o| o == c) {
            out.push(c.to_string());
        }
    }
    for p in present {
        if !out.contains(&p) {
            out.push(p);
        }
    }
    out
}

fn point(values: &[f64], x: f64) -> Option<Point> {
    mean_ci(values).map(|m| Point {
        x,
        y: m.mean,
        err: m.ci95,
        flagged: false,
    })
}

/// SS over viewing elevation: per config, the mean ± 95% CI of the per-view SS (direct and
/// mirror, every pair and sampled angle) in `cfg.elevation_bins` equal bins, at bin centres.
pub fn ss_over_elevation(
    records: &[&BenchRecord],
    cfg: &ReportConfig,
) -> Result<Option<Figure>, ReportError> {
    let views = || records.iter().flat_map(|r| r.views.iter());
    let lo = views()
        .map(|v| v.elevation_deg)
        .fold(f64::INFINITY, f64::min);
    let hi = views()
        .map(|v| v.elevation_deg)
        .fold(f64::NEG_INFINITY, f64::max);
    if !lo.is_finite() {
        return Ok(None);
    }
    let bins = cfg.elevation_bins;
    let width = ((hi - lo) / bins as f64).max(f64::EPSILON);
    let mut series = Vec::new();
    for config in config_order(records) {
        let mut per_bin: Vec<Vec<f64>> = vec![Vec::new(); bins];
        for r in records.iter().filter(|r| record_config(r) == config) {
            for v in &r.views {
                let b = (((v.elevation_deg - lo) / width) as usize).min(bins - 1);
                per_bin[b].push(v.ss);
            }
        }
        let points: Vec<Point> = per_bin
            .iter()
            .enumerate()
            .filter_map(|(b, vals)| point(vals, lo + width * (b as f64 + 0.5)))
            .collect();
        if !points.is_empty() {
            series.push(Series {
                label: config,
                points,
            });
        }
    }
    let title = "SS over viewing elevation";
    let svg = plots::line_plot(
        "ss_elevation",
        &LinePlot {
            title,
            x_label: "viewer elevation Θ (degrees)",
            y_label: "SS (IoU, higher is better)",
            x_axis: XAxis::Numeric,
            y_range: Some((0.0, 1.05)),
            series: &series,
        },
        cfg.plot_size,
    )?;
    Ok(Some(Figure {
        file: "ss_over_elevation.svg".into(),
        title: title.into(),
        svg,
        note: format!(
            "Mean per-view SS (direct and mirror) in {bins} elevation bins over \
             {lo:.1}–{hi:.1}°, error bars: 95% CI. The robustness curve the paper lists as a \
             limitation."
        ),
    }))
}

/// Box-and-points distribution of one per-record metric per config.
pub fn distribution(
    records: &[&BenchRecord],
    metric: Metric,
    cfg: &ReportConfig,
) -> Result<Figure, ReportError> {
    let value = |r: &BenchRecord| match metric {
        Metric::Ss => Some(r.ss),
        Metric::SsNominal => r.ss_nominal,
        Metric::Nl => Some(r.nl),
        Metric::Cs => r.cs,
        Metric::Sl => Some(r.sl),
        Metric::Time => Some(r.time_s),
    };
    let groups: Vec<(String, Vec<f64>)> = config_order(records)
        .into_iter()
        .map(|c| {
            let vals = records
                .iter()
                .filter(|r| record_config(r) == c)
                .filter_map(|r| value(r))
                .collect();
            (c, vals)
        })
        .collect();
    let title = format!("{} per config", metric.name());
    let svg = plots::distribution_plot(
        &format!("dist_{}", metric.name()),
        &title,
        metric.label(),
        (0.0, 1.0),
        &groups,
        cfg.plot_size,
    )?;
    Ok(Figure {
        file: format!("distribution_{}.svg", metric.key()),
        title,
        svg,
        note: "One point per pair; box: quartiles, thick line: median, whiskers: range.".into(),
    })
}

/// Mean design time ± 95% CI per grid size, one line per config.
pub fn time_per_grid(records: &[&BenchRecord], cfg: &ReportConfig) -> Result<Figure, ReportError> {
    let mut series = Vec::new();
    for config in config_order(records) {
        let mut by_grid: BTreeMap<u32, Vec<f64>> = BTreeMap::new();
        for r in records.iter().filter(|r| record_config(r) == config) {
            by_grid.entry(r.grid).or_default().push(r.time_s);
        }
        let points: Vec<Point> = by_grid
            .iter()
            .filter_map(|(&g, t)| point(t, f64::from(g)))
            .collect();
        series.push(Series {
            label: config,
            points,
        });
    }
    let title = "Design time per grid size";
    let svg = plots::line_plot(
        "time_grid",
        &LinePlot {
            title,
            x_label: "grid size N (voxels per side)",
            y_label: "design wall time (s)",
            x_axis: XAxis::Numeric,
            y_range: None,
            series: &series,
        },
        cfg.plot_size,
    )?;
    Ok(Figure {
        file: "time_per_grid.svg".into(),
        title: title.into(),
        svg,
        note: "Mean wall time of the design per grid size, error bars: 95% CI over pairs.".into(),
    })
}

/// The report's plots of the successful records `ok`: SS over elevation, the SS and NL
/// distributions and the design time per grid size.
pub fn record_figures_of(
    ok: &[&BenchRecord],
    cfg: &ReportConfig,
) -> Result<Vec<Figure>, ReportError> {
    let mut figs = Vec::new();
    if let Some(f) = ss_over_elevation(ok, cfg)? {
        figs.push(f);
    }
    if !ok.is_empty() {
        if ok.iter().any(|r| r.ss_nominal.is_some()) {
            figs.push(distribution(ok, Metric::SsNominal, cfg)?);
        }
        figs.push(distribution(ok, Metric::Ss, cfg)?);
        figs.push(distribution(ok, Metric::Nl, cfg)?);
        figs.push(time_per_grid(ok, cfg)?);
    }
    Ok(figs)
}

/// The SVG text of every plot the report draws of `records` (the failed ones left out, as
/// in the report); for the fuzz target of results.jsonl and for tests.
pub fn record_figures(
    records: &[BenchRecord],
    cfg: &ReportConfig,
) -> Result<Vec<String>, ReportError> {
    let ok: Vec<&BenchRecord> = records.iter().filter(|r| r.error.is_none()).collect();
    Ok(record_figures_of(&ok, cfg)?
        .into_iter()
        .map(|f| f.svg)
        .collect())
}

/// Short x label of a history entry: the date's `MM-DD` (or the whole text when it is not ISO).
fn night_label(e: &HistoryEntry) -> String {
    e.date
        .get(5..10)
        .filter(|_| e.date.len() >= 10)
        .map(str::to_string)
        .unwrap_or_else(|| e.date.clone())
}

/// One plot per metric over `entries` (oldest first, the current run last), one line per
/// config; points of `regressions` (on the last entry) get a red ring.
pub fn history_plots(
    entries: &[HistoryEntry],
    regressions: &[Regression],
    cfg: &ReportConfig,
) -> Result<Vec<Figure>, ReportError> {
    let mut configs: Vec<String> = entries
        .iter()
        .flat_map(|e| e.configs.keys().cloned())
        .collect();
    configs.sort();
    configs.dedup();
    let labels: Vec<String> = entries.iter().map(night_label).collect();
    let last = entries.len().saturating_sub(1);
    let mut figures = Vec::new();
    for metric in Metric::ALL {
        // Nights measured under another definition of the metric (SL before its fixed scale)
        // are not on the same axis: only the current definition's nights are drawn.
        let definition = entries
            .last()
            .map_or(metric.definition(), |e| e.definition(metric));
        let older = entries.iter().any(|e| e.definition(metric) != definition);
        let series: Vec<Series> = configs
            .iter()
            .filter_map(|c| {
                let points: Vec<Point> = entries
                    .iter()
                    .enumerate()
                    .filter(|(_, e)| e.definition(metric) == definition)
                    .filter_map(|(i, e)| {
                        let m = e.configs.get(c)?.get(metric)?;
                        Some(Point {
                            x: i as f64,
                            y: m.mean,
                            err: m.ci95,
                            flagged: i == last
                                && regressions
                                    .iter()
                                    .any(|r| r.config == *c && r.metric == metric),
                        })
                    })
                    .collect();
                (!points.is_empty()).then(|| Series {
                    label: c.clone(),
                    points,
                })
            })
            .collect();
        if series.is_empty() {
            continue;
        }
        let title = if older {
            format!(
                "{} over nights (definition {definition}; older nights left out)",
                metric.name()
            )
        } else {
            format!("{} over nights", metric.name())
        };
        let svg = plots::line_plot(
            &format!("history_{}", metric.name()),
            &LinePlot {
                title: &title,
                x_label: "night (UTC date, MM-DD)",
                y_label: metric.label(),
                x_axis: XAxis::Categories(labels.clone()),
                y_range: (metric != Metric::Time).then_some((0.0, 1.05)),
                series: &series,
            },
            cfg.plot_size,
        )?;
        figures.push(Figure {
            file: format!("history_{}.svg", metric.key()),
            title,
            svg,
            note: "Mean ± 95% CI per night; a red ring marks a flagged regression.".into(),
        });
    }
    Ok(figures)
}
