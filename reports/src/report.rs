//! `write_report`: reads a bench folder (`results.jsonl` and the design/render folders it
//! names) and writes `RDIR/index.html` with its assets.

use crate::config::ReportConfig;
use crate::error::ReportError;
use crate::figures::{self, Figure};
use crate::history::{self, HistoryEntry, Regression};
use crate::html::{esc, rel_url};
use crate::meta::RunMeta;
use crate::{gallery, images, page, summary};
use metrics::BenchRecord;
use metrics::Tables;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

/// What `write_report` wrote and found.
#[derive(Debug, Clone)]
pub struct ReportSummary {
    /// `RDIR/index.html`.
    pub index: PathBuf,
    /// Records read, and those that carry an error.
    pub records: usize,
    pub failed: usize,
    pub pairs: usize,
    /// Image files written under `RDIR/assets` (copies, thumbnails, error maps) and plots.
    pub images: usize,
    pub plots: usize,
    /// Files the gallery wanted but could not find or read (as the records name them).
    pub missing: Vec<String>,
    /// Designs failing a printability check.
    pub printability_failures: usize,
    pub tables: Tables,
    /// This run as a history line, for `history::append`.
    pub entry: HistoryEntry,
    /// Regressions against the history (empty without `--history`).
    pub regressions: Vec<Regression>,
}

/// [`write_report_with`] with the default settings and no progress bar.
pub fn write_report(
    bench_dir: &Path,
    out_dir: &Path,
    history: Option<&Path>,
    meta: &RunMeta,
) -> Result<ReportSummary, ReportError> {
    write_report_with(
        bench_dir,
        out_dir,
        history,
        meta,
        &ReportConfig::default(),
        false,
    )
}

/// Reads `bench_dir/results.jsonl`, builds the tables with `metrics::build_tables`
/// and writes the report into `out_dir`. With `history`, the file is read (not written: the
/// nightly job appends `summary.entry` itself), its entries are plotted and the current run is
/// checked for regressions. `progress` shows a progress bar over the gallery images.
pub fn write_report_with(
    bench_dir: &Path,
    out_dir: &Path,
    history: Option<&Path>,
    meta: &RunMeta,
    cfg: &ReportConfig,
    progress: bool,
) -> Result<ReportSummary, ReportError> {
    cfg.validate().map_err(|e| ReportError::Invalid {
        path: PathBuf::from("report config"),
        message: e.0,
    })?;
    let results = bench_dir.join("results.jsonl");
    let records = metrics::read_results_jsonl(&results)?;
    if records.is_empty() {
        return Err(ReportError::Invalid {
            path: results,
            message: "no bench records (the file is empty)".into(),
        });
    }
    let tables = metrics::build_tables(&records);
    write_report_from(
        bench_dir, out_dir, history, meta, cfg, progress, &records, &tables,
    )
}

/// The report from records and tables already at hand (the tables need not come from
/// `build_tables`).
#[allow(clippy::too_many_arguments)]
pub fn write_report_from(
    bench_dir: &Path,
    out_dir: &Path,
    history: Option<&Path>,
    meta: &RunMeta,
    cfg: &ReportConfig,
    progress: bool,
    records: &[BenchRecord],
    tables: &Tables,
) -> Result<ReportSummary, ReportError> {
    let ok: Vec<&BenchRecord> = records.iter().filter(|r| r.error.is_none()).collect();
    let failed: Vec<&BenchRecord> = records.iter().filter(|r| r.error.is_some()).collect();
    let mut suites: Vec<String> = records.iter().map(|r| r.suite.clone()).collect();
    suites.sort();
    suites.dedup();
    let suite = suites.join("+");
    let entry = HistoryEntry::from_tables(&meta.date, &meta.git_commit, &suite, tables);

    // History: past runs of this suite, then this run.
    let (regressions, history_entries, baselines) = match history {
        Some(path) => {
            let past = history::load(path)?;
            let regressions = history::detect_regressions_with(&past, &entry, &cfg.regression);
            let mut same: Vec<HistoryEntry> = past
                .into_iter()
                .filter(|e| {
                    e.suite == entry.suite && !(e.date == entry.date && e.commit == entry.commit)
                })
                .collect();
            let baselines = same.len();
            same.push(entry.clone());
            (regressions, Some(same), baselines)
        }
        None => (Vec::new(), None, 0),
    };

    // Plots.
    let figs: Vec<Figure> = figures::record_figures_of(&ok, cfg)?;
    let hist_figs = match &history_entries {
        Some(entries) => figures::history_plots(entries, &regressions, cfg)?,
        None => Vec::new(),
    };
    let plot_dir = PathBuf::from("assets").join("plots");
    for f in figs.iter().chain(&hist_figs) {
        let path = out_dir.join(&plot_dir).join(&f.file);
        scenes::atomic::write_bytes(&path, f.svg.as_bytes())
            .map_err(|e| ReportError::io(&path, e))?;
    }
    let plot_html = |figs: &[Figure]| {
        let mut s = String::from("<div class=\"plots\">\n");
        for f in figs {
            let rel = rel_url(&plot_dir.join(&f.file));
            let _ = writeln!(
                s,
                "<figure class=\"plot\"><a class=\"zoom\" href=\"{rel}\" title=\"{t}\"><img src=\"{rel}\" \
                 alt=\"{t}\" /></a><figcaption>{}</figcaption></figure>",
                esc(&f.note),
                t = esc(&f.title),
            );
        }
        s.push_str("</div>\n");
        s
    };

    // Gallery.
    let bar = if progress {
        let bar = indicatif::ProgressBar::new(0);
        bar.set_style(
            indicatif::ProgressStyle::with_template("report images {bar:30} {pos}/{len} {eta}")
                .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar()),
        );
        bar
    } else {
        indicatif::ProgressBar::hidden()
    };
    let gallery = gallery::build(&ok, bench_dir, out_dir, cfg, &bar);
    bar.finish_and_clear();

    let (print_html, print_failures) = summary::printability_section(&ok, cfg);
    let mut seeds: Vec<u64> = ok.iter().map(|r| r.seed).collect();
    seeds.sort_unstable();
    seeds.dedup();

    // Page.
    let title = format!("mia report: {suite}");
    let mut header = format!(
        "<h1>{}</h1>\n<div class=\"sub\">{} · commit {} · {}</div>\n<div class=\"badges\">",
        esc(&title),
        esc(if meta.date.is_empty() {
            "date unknown"
        } else {
            &meta.date
        }),
        esc(&summary::commit_label(meta)),
        esc(if meta.machine.is_empty() {
            "machine unknown"
        } else {
            &meta.machine
        }),
    );
    let badge =
        |class: &str, text: String| format!("<span class=\"badge {class}\">{}</span>", esc(&text));
    header.push_str(&badge("", format!("{} pairs", tables.pairs)));
    header.push_str(&badge("", format!("{} records", records.len())));
    header.push_str(&badge(
        if failed.is_empty() { "b-good" } else { "b-bad" },
        format!("{} failed", failed.len()),
    ));
    header.push_str(&badge(
        if print_failures == 0 {
            "b-good"
        } else {
            "b-bad"
        },
        format!("{print_failures} not printable"),
    ));
    if history.is_some() {
        header.push_str(&badge(
            if regressions.is_empty() {
                "b-good"
            } else {
                "b-bad"
            },
            format!("{} regressions", regressions.len()),
        ));
    }
    if !gallery.missing.is_empty() {
        header.push_str(&badge(
            "b-bad",
            format!("{} files missing", gallery.missing.len()),
        ));
    }
    header.push_str("</div>");

    let mut body = String::new();
    let mut nav = vec![("summary", "Summary"), ("plots", "Plots")];
    if history_entries.is_some() {
        nav.push(("history", "History"));
    }
    nav.extend([
        ("gallery", "Gallery"),
        ("printability", "Printability"),
        ("meta", "Run"),
    ]);
    if let Some(entries) = &history_entries {
        // Regressions first: they are what the nightly reader looks for.
        let _ = write!(
            body,
            "<section class=\"top\" id=\"history\"><h2>History</h2>\n{}<p class=\"note\">{} \
             run(s) of suite <code>{}</code> including this one. Regression rule: the bad change \
             of a config's mean exceeds both the 95% interval of the difference, √(h₀² + h₁²), \
             and the metric's tolerance (SS {}, CS {}, NL {}, SL {}, time {}% and at least {} s).</p>\n{}</section>\n",
            summary::regressions_section(&regressions, baselines),
            entries.len(),
            esc(&suite),
            cfg.regression.ss,
            cfg.regression.cs,
            cfg.regression.nl,
            cfg.regression.sl,
            cfg.regression.time_rel * 100.0,
            cfg.regression.time_abs_s,
            plot_html(&hist_figs)
        );
    }
    let _ = write!(
        body,
        "<section class=\"top\" id=\"summary\"><h2>Summary</h2>\n{}</section>\n",
        summary::tables_section(tables)
    );
    let _ = write!(
        body,
        "<section class=\"top\" id=\"plots\"><h2>Plots</h2>\n{}</section>\n",
        if figs.is_empty() {
            "<p class=\"missing\">No successful records to plot.</p>\n".to_string()
        } else {
            plot_html(&figs)
        }
    );
    let legend = format!(
        "<p class=\"note legend\">Mask error maps:<span style=\"background:{}\"></span>both\
         <span style=\"background:{}\"></span>predicted only (stray material)\
         <span style=\"background:{}\"></span>target only (missing material). Colour error maps: \
         dark = exact, bright = |albedo − target| ≥ {:.2}, grey = outside P ∩ T. Masks come \
         from the EXR's <code>tag.*</code> AOVs when present, else (approximate) from the PNG.</p>\n",
        css_rgb(images::BOTH),
        css_rgb(images::PREDICTED_ONLY),
        css_rgb(images::TARGET_ONLY),
        cfg.colour_error_full_scale
    );
    let missing_note = if gallery.missing.is_empty() {
        String::new()
    } else {
        let mut s = format!(
            "<details><summary class=\"bad\">{} file(s) missing or unreadable</summary><ul>",
            gallery.missing.len()
        );
        for m in &gallery.missing {
            let _ = write!(s, "<li><code>{}</code></li>", esc(m));
        }
        s.push_str("</ul></details>\n");
        s
    };
    let _ = write!(
        body,
        "<section class=\"top\" id=\"gallery\"><h2>Gallery</h2>\n{legend}{missing_note}{}</section>\n",
        gallery.html
    );
    let _ = write!(
        body,
        "<section class=\"top\" id=\"printability\"><h2>Printability</h2>\n{print_html}{}</section>\n",
        if failed.is_empty() {
            String::new()
        } else {
            format!("<h3>Failed runs</h3>\n{}", summary::failures_section(&failed))
        }
    );
    let _ = write!(
        body,
        "<section class=\"top\" id=\"meta\"><h2>Run metadata</h2>\n{}</section>\n",
        summary::meta_section(meta, &seeds, &suites)
    );
    let html = page::page(&title, &header, &nav, &body);
    let index = out_dir.join("index.html");
    scenes::atomic::write_bytes(&index, html.as_bytes()).map_err(|e| ReportError::io(&index, e))?;
    Ok(ReportSummary {
        index,
        records: records.len(),
        failed: failed.len(),
        pairs: tables.pairs,
        images: gallery.images,
        plots: figs.len() + hist_figs.len(),
        missing: gallery.missing,
        printability_failures: print_failures,
        tables: tables.clone(),
        entry,
        regressions,
    })
}

fn css_rgb(c: [u8; 4]) -> String {
    format!("rgb({}, {}, {})", c[0], c[1], c[2])
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::history::Metric;
    use crate::synthetic::{write_bench, SyntheticBench};
    use crate::xml::check_well_formed;

    fn meta() -> RunMeta {
        RunMeta {
            git_commit: "0123456789abcdef".into(),
            date: "2026-12-13T06:00:00Z".into(),
            machine: "test <host>".into(),
            threads: 2,
            ..RunMeta::default()
        }
    }

    /// Every `src` and `href` of the page is relative, stays inside the report and points at
    /// a file that exists; returns the `src` values.
    fn check_links(out: &Path, html: &str) -> Vec<String> {
        let els = check_well_formed(html).unwrap_or_else(|e| panic!("index.html: {e}"));
        let mut srcs = Vec::new();
        for el in &els {
            for key in ["src", "href"] {
                let Some(v) = el.attr(key) else { continue };
                if key == "href" && v.starts_with('#') {
                    let id = &v[1..];
                    assert!(
                        els.iter().any(|e| e.attr("id") == Some(id)),
                        "anchor {v} has no target"
                    );
                    continue;
                }
                assert!(
                    !v.contains("://") && !v.starts_with('/') && !v.contains(".."),
                    "{v}"
                );
                let decoded = v.replace("%20", " ");
                assert!(!decoded.contains('%'), "unexpected encoding in {v}");
                assert!(out.join(&decoded).is_file(), "{key}={v} does not exist");
                if key == "src" {
                    srcs.push(v.to_string());
                }
            }
        }
        srcs
    }

    #[test]
    fn report_is_well_formed_escaped_and_links_existing_files() {
        let dir = tempfile::tempdir().unwrap();
        let bench = dir.path().join("bench");
        let out = dir.path().join("report");
        let spec = SyntheticBench {
            omit: vec!["renders/digit-7/c-PAC/angle01_hero.png".into()],
            ..SyntheticBench::default()
        };
        let records = write_bench(&bench, &spec).unwrap();
        let summary = write_report(&bench, &out, None, &meta()).unwrap();
        assert_eq!(summary.records, records.len());
        assert_eq!((summary.failed, summary.pairs), (1, 2));
        assert_eq!(
            summary.missing,
            vec!["renders/digit-7/c-PAC/angle01_hero.png".to_string()]
        );
        // -PAC has two components, SA is leaky and too thin: two failing designs per pair.
        assert_eq!(summary.printability_failures, 4);
        let html = std::fs::read_to_string(&summary.index).unwrap();
        let srcs = check_links(&out, &html);
        assert_eq!(srcs.len(), html.matches("<img ").count());
        // 2 pairs × (2 targets + 3 configs × (2 previews + 2 design maps × 2 + 2 angles × 3
        // renders)) images minus the omitted one, plus error maps and 4 plots.
        assert!(srcs.len() > 2 * (2 + 3 * (2 + 4 + 6)), "{}", srcs.len());
        assert!(html.contains("latin &lt;A&amp;B&gt;"));
        assert!(!html.contains("<A&B>"));
        assert!(html.contains("test &lt;host&gt;"));
        assert!(html.contains("NaN loss at iteration 12 &lt;details&gt;"));
        assert!(html.contains("<code>renders/digit-7/c-PAC/angle01_hero.png</code>"));
        // The EXR path recomputes the recorded SS exactly (same masks), the PNG path at least
        // roughly: every map caption shows ours beside the record's.
        let mut exr_maps = 0;
        for fig in html.split("<figcaption>mask error").skip(1) {
            let cap = &fig[fig.find("IoU ").unwrap() + 4..fig.find("</figcaption>").unwrap()];
            let ours: f64 = cap[..5].parse().unwrap();
            if let Some(rest) = cap.split_once("recorded ") {
                let recorded: f64 = rest.1[..5].parse().unwrap();
                if cap.contains("EXR tags") {
                    exr_maps += 1;
                    assert_eq!(ours, recorded, "{cap}");
                } else {
                    assert!((ours - recorded).abs() < 0.05, "{cap}");
                }
            }
        }
        assert_eq!(
            exr_maps,
            2 * 2 * 2,
            "pairs × angles × views of the first config"
        );
        for f in [
            "ss_over_elevation",
            "distribution_ss_nominal",
            "distribution_ss",
            "distribution_nl",
            "time_per_grid",
        ] {
            let svg = std::fs::read_to_string(out.join(format!("assets/plots/{f}.svg"))).unwrap();
            check_well_formed(&svg).unwrap_or_else(|e| panic!("{f}: {e}"));
        }
        assert_eq!(summary.plots, 5);
        assert!(summary.regressions.is_empty());
        assert!(summary.entry.configs.contains_key("Full"));
    }

    #[test]
    fn history_flags_a_planted_regression_and_plots_every_metric() {
        let dir = tempfile::tempdir().unwrap();
        let bench = dir.path().join("bench");
        write_bench(&bench, &SyntheticBench::default()).unwrap();
        let hist = dir.path().join("history.jsonl");
        // Night 1: the same run (no regression against nothing); record it.
        let s1 = write_report(&bench, &dir.path().join("r1"), Some(&hist), &meta()).unwrap();
        assert!(s1.regressions.is_empty());
        history::append(&hist, &s1.entry).unwrap();
        // Night 2 claims a much better Full SS than today's: today regresses.
        let mut better = s1.entry.clone();
        better.date = "2026-12-13T07:00:00Z".into();
        better.commit = "feedface".into();
        history::append(&hist, &better).unwrap();
        // Today's Full SS is 0.3 lower than that night's (the planted values stay in [0, 1]:
        // the history and the records refuse values outside it).
        let results = bench.join("results.jsonl");
        let lowered: String = std::fs::read_to_string(&results)
            .unwrap()
            .lines()
            .map(|l| {
                let mut v: serde_json::Value = serde_json::from_str(l).unwrap();
                if v["config"] == "Full" {
                    v["ss"] = serde_json::json!((v["ss"].as_f64().unwrap() - 0.3).max(0.0));
                }
                format!("{v}\n")
            })
            .collect();
        std::fs::write(&results, lowered).unwrap();
        let mut m = meta();
        m.date = "2026-12-14T06:00:00Z".into();
        let s2 = write_report(&bench, &dir.path().join("r2"), Some(&hist), &m).unwrap();
        assert_eq!(s2.regressions.len(), 1, "{:?}", s2.regressions);
        assert_eq!(s2.regressions[0].config, "Full");
        assert_eq!(s2.regressions[0].metric, Metric::Ss);
        let html = std::fs::read_to_string(&s2.index).unwrap();
        check_links(&dir.path().join("r2"), &html);
        assert!(html.contains("1 regression(s)"));
        let ss =
            std::fs::read_to_string(dir.path().join("r2/assets/plots/history_ss.svg")).unwrap();
        check_well_formed(&ss).unwrap();
        assert!(ss.contains("#C80000"), "the regression is ringed");
        assert!(dir
            .path()
            .join("r2/assets/plots/history_time.svg")
            .is_file());
        assert_eq!(
            history::load(&hist).unwrap().len(),
            2,
            "the report does not append"
        );
    }

    #[test]
    fn bad_inputs_give_errors_naming_the_file() {
        let dir = tempfile::tempdir().unwrap();
        let err = write_report(dir.path(), &dir.path().join("out"), None, &meta()).unwrap_err();
        assert!(err.to_string().contains("results.jsonl"), "{err}");
        std::fs::write(dir.path().join("results.jsonl"), "{\"suite\": 1}\n").unwrap();
        let err = write_report(dir.path(), &dir.path().join("out"), None, &meta()).unwrap_err();
        assert!(
            err.to_string().contains("results.jsonl") && err.to_string().contains("line 1"),
            "{err}"
        );
        std::fs::write(dir.path().join("results.jsonl"), "\n").unwrap();
        let err = write_report(dir.path(), &dir.path().join("out"), None, &meta()).unwrap_err();
        assert!(err.to_string().contains("no bench records"), "{err}");
    }
}
