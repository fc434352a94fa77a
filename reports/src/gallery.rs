//! The gallery: per pair the two targets, and per config the optimizer's previews, the
//! path-traced direct / mirror / hero views at every sampled angle, and error maps (target vs
//! predicted mask; colour error over P ∩ T). Images are copied (with thumbnails) under
//! `RDIR/assets`; a file that is missing or unreadable becomes a placeholder cell that says so
//! (the jobs themselves are in `gallery_jobs.rs`).
//!
//! The work is planned first (a list of jobs and a layout that refers to them by index), then
//! the jobs run in parallel and the layout is filled in, so the page does not depend on the
//! thread count.

use crate::config::ReportConfig;
use crate::gallery_jobs::{load_targets, run_job, Job, JobOut, Predicted, Source};
use crate::html::{esc, slug};
use crate::summary::{display_config, pair_anchor};
use metrics::BenchRecord;
use rayon::prelude::*;
use scenes::ViewKind;
use std::collections::{BTreeMap, HashMap};
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

/// Views rendered per sampled angle, in gallery order.
const RENDER_VIEWS: [ViewKind; 3] = ViewKind::ALL;
/// Views with a target (the hero view has none).
const TARGET_VIEWS: [ViewKind; 2] = [ViewKind::Direct, ViewKind::Mirror];

struct ConfigBlock {
    heading: String,
    info: String,
    open: bool,
    rows: Vec<(String, Vec<usize>)>,
}

struct PairBlock {
    anchor: String,
    title: String,
    targets: Vec<usize>,
    configs: Vec<ConfigBlock>,
}

/// The gallery's HTML and what it wrote.
pub struct Gallery {
    pub html: String,
    pub images: usize,
    pub missing: Vec<String>,
}

/// Resolves a path from a record: absolute as it is, else relative to the bench folder, else
/// relative to the working directory (suites name targets from the repository root).
fn resolve(bench_dir: &Path, p: &str) -> PathBuf {
    let path = Path::new(p);
    if path.is_absolute() {
        return path.to_path_buf();
    }
    let in_bench = bench_dir.join(path);
    if in_bench.exists() || !path.exists() {
        in_bench
    } else {
        path.to_path_buf()
    }
}

fn source(bench_dir: &Path, dir: &str, name: &str) -> Source {
    let rel = Path::new(dir).join(name);
    Source {
        path: bench_dir.join(&rel),
        shown: rel.to_string_lossy().into_owned(),
    }
}

/// Gives each distinct label a distinct slug (labels that clean to the same text get `_2`, ...).
#[derive(Default)]
struct Slugs(HashMap<String, usize>, HashMap<String, String>);

impl Slugs {
    fn get(&mut self, label: &str) -> String {
        if let Some(s) = self.1.get(label) {
            return s.clone();
        }
        let base = slug(label);
        let count = self.0.entry(base.clone()).or_insert(0);
        *count += 1;
        let s = if *count == 1 {
            base
        } else {
            format!("{base}_{count}")
        };
        self.1.insert(label.to_string(), s.clone());
        s
    }
}

/// Sampled angles of a record: (index, elevation°, azimuth°), from its per-view metrics, or
/// from the render files when the record has none.
fn angles_of(record: &BenchRecord, bench_dir: &Path) -> Vec<(usize, Option<(f64, f64)>)> {
    let mut angles: BTreeMap<usize, Option<(f64, f64)>> = BTreeMap::new();
    for v in &record.views {
        angles.insert(v.angle_index, Some((v.elevation_deg, v.azimuth_deg)));
    }
    if angles.is_empty() {
        if let Ok(dir) = std::fs::read_dir(bench_dir.join(&record.render_dir)) {
            for e in dir.flatten() {
                let name = e.file_name().to_string_lossy().into_owned();
                let index = name
                    .strip_prefix("angle")
                    .and_then(|r| r.split_once('_'))
                    .and_then(|(i, _)| i.parse::<usize>().ok());
                if let Some(i) = index {
                    angles.entry(i).or_insert(None);
                }
            }
        }
    }
    angles.into_iter().collect()
}

fn recorded(record: &BenchRecord, angle: usize, view: ViewKind) -> Option<f64> {
    record
        .views
        .iter()
        .find(|v| v.angle_index == angle && v.view == view.name())
        .map(|v| v.ss)
}

/// A short description of the design from its `design.json` (seed, grid, warnings).
fn design_info(record: &BenchRecord, bench_dir: &Path) -> String {
    let mut s = format!(
        "method <code>{}</code> · grid {}³ · {} iterations · seed {} · SS {:.3} · CS {} · NL \
         {:.3} · SL {:.3} · {:.1} s",
        esc(&record.method),
        record.grid,
        record.iters,
        record.seed,
        record.ss,
        record
            .cs
            .map(|c| format!("{c:.3}"))
            .unwrap_or_else(|| "–".into()),
        record.nl,
        record.sl,
        record.time_s
    );
    if let (Some(dss), dcs) = (record.design_ss, record.design_cs) {
        let _ = write!(
            s,
            " · design-time SS {dss:.3}{}",
            dcs.map(|c| format!(", CS {c:.3}")).unwrap_or_default()
        );
    }
    let path = bench_dir.join(&record.design_dir).join("design.json");
    match std::fs::read_to_string(&path)
        .ok()
        .and_then(|t| serde_json::from_str::<serde_json::Value>(&t).ok())
    {
        Some(json) => {
            if let Some(warnings) = json.get("warnings").and_then(|w| w.as_array()) {
                for w in warnings {
                    let text = w
                        .as_str()
                        .map(str::to_string)
                        .unwrap_or_else(|| w.to_string());
                    let _ = write!(s, "<br /><span class=\"warn\">⚠ {}</span>", esc(&text));
                }
            }
        }
        None => {
            let _ = write!(
                s,
                "<br /><span class=\"warn\">design.json missing or unreadable: <code>{}</code></span>",
                esc(&Path::new(&record.design_dir).join("design.json").to_string_lossy())
            );
        }
    }
    s
}

/// Plans and runs the gallery of `records` (successful ones, grouped by pair).
pub fn build(
    records: &[&BenchRecord],
    bench_dir: &Path,
    out_dir: &Path,
    cfg: &ReportConfig,
    progress: &indicatif::ProgressBar,
) -> Gallery {
    let mut jobs: Vec<Job> = Vec::new();
    let push = |jobs: &mut Vec<Job>, job: Job| {
        jobs.push(job);
        jobs.len() - 1
    };
    // Pairs in id order; configs with the reference (Full, shown open) first, then the
    // tables' order (main, ablation, the rest).
    let order: Vec<&str> = std::iter::once(&metrics::REFERENCE_CONFIG)
        .chain(metrics::MAIN_CONFIGS.iter())
        .chain(metrics::ABLATION_CONFIGS.iter())
        .copied()
        .collect();
    let rank = |c: &str| {
        let c = metrics::normalize_config(c);
        order.iter().position(|o| *o == c).unwrap_or(order.len())
    };
    let mut by_pair: BTreeMap<(&str, &str), Vec<&BenchRecord>> = BTreeMap::new();
    for r in records {
        by_pair
            .entry((r.suite.as_str(), r.pair_id.as_str()))
            .or_default()
            .push(r);
    }
    let mut pair_slugs = Slugs::default();
    let mut blocks = Vec::new();
    for ((suite, pair), mut recs) in by_pair {
        recs.sort_by_key(|r| (rank(&r.config), r.config.clone()));
        let pslug = pair_slugs.get(&format!("{suite}/{pair}"));
        let base = PathBuf::from("assets").join(&pslug);
        let first = recs[0];
        let mut targets = Vec::new();
        let target_src: Vec<Source> = [&first.front, &first.mirror]
            .iter()
            .map(|p| Source {
                path: resolve(bench_dir, p),
                shown: p.to_string(),
            })
            .collect();
        for (src, (name, label)) in target_src.iter().zip([
            ("front", "target A (direct)"),
            ("mirror", "target B (as seen in the mirror)"),
        ]) {
            let ext = src
                .path
                .extension()
                .map(|e| e.to_string_lossy().to_lowercase())
                .unwrap_or_else(|| "png".into());
            targets.push(push(
                &mut jobs,
                Job::Copy {
                    src: src.clone(),
                    dest: base.join(format!("target_{name}.{ext}")),
                    caption: label.to_string(),
                },
            ));
        }
        let mut config_slugs = Slugs::default();
        let mut configs = Vec::new();
        for (k, r) in recs.iter().enumerate() {
            let cdir = base.join(config_slugs.get(&r.config));
            let mut rows = Vec::new();
            let mut design_row = Vec::new();
            for (t, view) in TARGET_VIEWS.iter().enumerate() {
                let name = format!("preview_{view}.png");
                let src = source(bench_dir, &r.design_dir, &name);
                design_row.push(push(
                    &mut jobs,
                    Job::Copy {
                        src: src.clone(),
                        dest: cdir.join(&name),
                        caption: format!("optimizer preview, {view} (design | target)"),
                    },
                ));
                design_row.push(push(
                    &mut jobs,
                    Job::ErrorMaps {
                        predicted: Predicted::Preview { src },
                        target: target_src[t].clone(),
                        dest_stem: cdir.join(format!("preview_{view}")),
                        caption: format!("design {view}"),
                        recorded_ss: None,
                    },
                ));
            }
            rows.push(("design (optimizer's renderer)".to_string(), design_row));
            for (angle, pose) in angles_of(r, bench_dir) {
                let mut row = Vec::new();
                for view in RENDER_VIEWS {
                    let name = format!("angle{angle:02}_{view}.png");
                    row.push(push(
                        &mut jobs,
                        Job::Copy {
                            src: source(bench_dir, &r.render_dir, &name),
                            dest: cdir.join(&name),
                            caption: format!("path traced, {view}"),
                        },
                    ));
                }
                for (t, view) in TARGET_VIEWS.iter().enumerate() {
                    let exr = source(
                        bench_dir,
                        &r.render_dir,
                        &format!("angle{angle:02}_{view}.exr"),
                    );
                    let png = source(
                        bench_dir,
                        &r.render_dir,
                        &format!("angle{angle:02}_{view}.png"),
                    );
                    let predicted = if exr.path.exists() {
                        Predicted::Exr {
                            src: exr,
                            view: *view,
                        }
                    } else {
                        Predicted::Png { src: png }
                    };
                    row.push(push(
                        &mut jobs,
                        Job::ErrorMaps {
                            predicted,
                            target: target_src[t].clone(),
                            dest_stem: cdir.join(format!("angle{angle:02}_{view}")),
                            caption: view.to_string(),
                            recorded_ss: recorded(r, angle, *view),
                        },
                    ));
                }
                let label = match pose {
                    Some((e, a)) => format!("angle {angle}<br />elev {e:.1}°<br />azim {a:+.1}°"),
                    None => format!("angle {angle}"),
                };
                rows.push((label, row));
            }
            configs.push(ConfigBlock {
                heading: esc(&display_config(&r.config, false)),
                info: design_info(r, bench_dir),
                open: k == 0,
                rows,
            });
        }
        blocks.push(PairBlock {
            anchor: pair_anchor(first),
            title: format!(
                "{} <span class=\"ci\">({} · {})</span>",
                esc(pair),
                esc(&first.category),
                esc(suite)
            ),
            targets,
            configs,
        });
    }

    progress.set_length(jobs.len() as u64);
    let outs: Vec<JobOut> = {
        let targets = load_targets(&jobs);
        jobs.par_iter()
            .map(|job| {
                let out = run_job(job, out_dir, cfg, &targets);
                progress.inc(1);
                out
            })
            .collect()
    };
    let mut html = String::new();
    for b in &blocks {
        let _ = write!(
            html,
            "<section class=\"pair\" id=\"{}\">\n<h3>{}</h3>\n<div class=\"row targets\">",
            esc(&b.anchor),
            b.title
        );
        for &j in &b.targets {
            html.extend(outs[j].cells.iter().map(String::as_str));
        }
        html.push_str("</div>\n");
        for c in &b.configs {
            let _ = write!(
                html,
                "<details class=\"config\"{}><summary>{}</summary>\n<p class=\"info\">{}</p>\n",
                if c.open { " open=\"open\"" } else { "" },
                c.heading,
                c.info
            );
            for (label, cells) in &c.rows {
                let _ = write!(
                    html,
                    "<div class=\"row\"><div class=\"rowlabel\">{label}</div>"
                );
                for &j in cells {
                    html.extend(outs[j].cells.iter().map(String::as_str));
                }
                html.push_str("</div>\n");
            }
            html.push_str("</details>\n");
        }
        html.push_str("</section>\n");
    }
    let images = outs.iter().map(|o| o.images).sum();
    let mut missing: Vec<String> = outs.into_iter().flat_map(|o| o.missing).collect();
    missing.sort();
    missing.dedup();
    Gallery {
        html,
        images,
        missing,
    }
}
