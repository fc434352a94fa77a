//! The gallery's jobs and how they run: copying an image (with a thumbnail) under
//! `RDIR/assets`, or computing and writing the error maps of one view (target vs predicted
//! mask; colour error over P ∩ T). A file that is missing or unreadable becomes a placeholder
//! cell that says so. `gallery.rs` plans the jobs and lays out their cells.

use crate::config::ReportConfig;
use crate::html::{esc, rel_url};
use crate::images::{self, ImageError};
use image::DynamicImage;
use rayon::prelude::*;
use scenes::ViewKind;
use std::collections::HashMap;
use std::path::{Path, PathBuf};

/// A source file: where it is on disk and how the page names it.
#[derive(Debug, Clone)]
pub(crate) struct Source {
    pub(crate) path: PathBuf,
    pub(crate) shown: String,
}

#[derive(Debug, Clone)]
pub(crate) enum Predicted {
    /// The path tracer's EXR with `tag.<view>` and `albedo` AOVs.
    Exr { src: Source, view: ViewKind },
    /// A path-traced PNG whose foreground is estimated (alpha or border colour); its colours
    /// are shaded radiance, so it gets no colour error map.
    Png { src: Source },
    /// An optimizer preview `[render | target]`: the left half's colours are the design
    /// renderer's, so it gets a colour error map as well.
    Preview { src: Source },
}

#[derive(Debug, Clone)]
pub(crate) enum Job {
    Copy {
        src: Source,
        dest: PathBuf,
        caption: String,
    },
    ErrorMaps {
        predicted: Predicted,
        target: Source,
        dest_stem: PathBuf,
        caption: String,
        /// SS of this view and angle as the metrics recorded it, shown beside ours.
        recorded_ss: Option<f64>,
    },
}

/// What one job produced: HTML cells, images written, files that were missing or unreadable.
#[derive(Debug, Default)]
pub(crate) struct JobOut {
    pub(crate) cells: Vec<String>,
    pub(crate) images: usize,
    pub(crate) missing: Vec<String>,
}

/// Decodes every distinct target once.
pub(crate) fn load_targets(jobs: &[Job]) -> HashMap<PathBuf, Result<DynamicImage, ImageError>> {
    let mut paths: Vec<PathBuf> = jobs
        .iter()
        .filter_map(|j| match j {
            Job::ErrorMaps { target, .. } => Some(target.path.clone()),
            Job::Copy { .. } => None,
        })
        .collect();
    paths.sort();
    paths.dedup();
    paths
        .into_par_iter()
        .map(|p| {
            let img = images::load(&p);
            (p, img)
        })
        .collect()
}

fn figure(full: &Path, thumb: &Path, caption: &str, class: &str) -> String {
    format!(
        "<figure class=\"cell {class}\"><a class=\"zoom\" href=\"{}\" title=\"{}\"><img src=\"{}\" \
         alt=\"{}\" /></a><figcaption>{caption}</figcaption></figure>",
        esc(&rel_url(full)),
        esc(&strip_tags(caption)),
        esc(&rel_url(thumb)),
        esc(&strip_tags(caption)),
    )
}

/// Caption text without markup, for `title` and `alt` attributes.
fn strip_tags(html: &str) -> String {
    let mut out = String::new();
    let mut in_tag = false;
    for c in html.chars() {
        match c {
            '<' => in_tag = true,
            '>' if in_tag => {
                in_tag = false;
                out.push(' ');
            }
            _ if !in_tag => out.push(c),
            _ => {}
        }
    }
    let collapsed: Vec<&str> = out.split_whitespace().collect();
    // Entities in the caption stay encoded: `esc` of the result would double them, so decode
    // the few the captions use.
    collapsed
        .join(" ")
        .replace("&lt;", "<")
        .replace("&gt;", ">")
        .replace("&quot;", "\"")
        .replace("&#39;", "'")
        .replace("&amp;", "&")
}

fn placeholder(what: &str, shown: &str, caption: &str) -> String {
    format!(
        "<figure class=\"cell\"><div class=\"ph\">{}<br /><code>{}</code></div><figcaption>{caption}</figcaption></figure>",
        esc(what),
        esc(shown)
    )
}

/// Writes an image under `out_dir/dest` (the original bytes when given, else PNG) and a
/// thumbnail beside it when it is large; returns (full, thumbnail) paths relative to `out_dir`.
fn write_asset(
    out_dir: &Path,
    dest: &Path,
    img: &DynamicImage,
    original: Option<&[u8]>,
    cfg: &ReportConfig,
) -> Result<(PathBuf, PathBuf), ImageError> {
    let bytes = match original {
        Some(b) => b.to_vec(),
        None => images::encode_png(&img.to_rgba8())?,
    };
    scenes::atomic::write_bytes(&out_dir.join(dest), &bytes)?;
    match images::thumbnail(img, cfg.thumb_px) {
        Some(t) => {
            let stem = dest.file_stem().unwrap_or_default().to_string_lossy();
            let thumb = dest.with_file_name(format!("{stem}.thumb.png"));
            let bytes = images::encode_png(&t)?;
            scenes::atomic::write_bytes(&out_dir.join(&thumb), &bytes)?;
            Ok((dest.to_path_buf(), thumb))
        }
        None => Ok((dest.to_path_buf(), dest.to_path_buf())),
    }
}

pub(crate) fn run_job(
    job: &Job,
    out_dir: &Path,
    cfg: &ReportConfig,
    targets: &HashMap<PathBuf, Result<DynamicImage, ImageError>>,
) -> JobOut {
    let mut out = JobOut::default();
    match job {
        Job::Copy { src, dest, caption } => {
            let caption = esc(caption);
            if !src.path.exists() {
                out.missing.push(src.shown.clone());
                out.cells.push(placeholder("missing", &src.shown, &caption));
                return out;
            }
            let loaded = std::fs::read(&src.path)
                .map_err(ImageError::from)
                .and_then(|bytes| {
                    let img = image::load_from_memory(&bytes)?;
                    // Side-by-side previews get a double-width cell.
                    let wide = img.width() >= 2 * img.height();
                    write_asset(out_dir, dest, &img, Some(&bytes), cfg).map(|(f, t)| (f, t, wide))
                });
            match loaded {
                Ok((full, thumb, wide)) => {
                    out.images += 1 + usize::from(full != thumb);
                    let class = if wide { "wide" } else { "" };
                    out.cells.push(figure(&full, &thumb, &caption, class));
                }
                Err(e) => {
                    out.missing.push(format!("{} ({e})", src.shown));
                    out.cells.push(placeholder(
                        &format!("unreadable: {e}"),
                        &src.shown,
                        &caption,
                    ));
                }
            }
        }
        Job::ErrorMaps {
            predicted,
            target,
            dest_stem,
            caption,
            recorded_ss,
        } => {
            let mask_caption = format!("mask error, {}", esc(caption));
            let colour_caption = format!("colour error, {}", esc(caption));
            let fail = |out: &mut JobOut, what: String, shown: &str| {
                out.cells.push(placeholder(&what, shown, &mask_caption));
            };
            let target_img = match targets.get(&target.path) {
                Some(Ok(img)) => img,
                Some(Err(e)) if target.path.exists() => {
                    fail(&mut out, format!("target unreadable: {e}"), &target.shown);
                    return out;
                }
                _ => {
                    fail(&mut out, "target missing".into(), &target.shown);
                    return out;
                }
            };
            let (src, source_note, colour_ok) = match predicted {
                Predicted::Exr { src, .. } => (src, "EXR tags", true),
                Predicted::Png { src } => (src, "PNG, approximate", false),
                Predicted::Preview { src } => (src, "preview PNG", true),
            };
            if !src.path.exists() {
                fail(&mut out, "missing".into(), &src.shown);
                return out;
            }
            let shown = &src.shown;
            let aspect = f64::from(target_img.width()) / f64::from(target_img.height().max(1));
            let pred = match predicted {
                Predicted::Exr { src, view } => images::exr_view(&src.path, *view, cfg),
                Predicted::Png { src } => images::load(&src.path).map(|img| {
                    let tol = cfg.render_background_tolerance;
                    images::foreground(&img, img.width(), img.height(), tol, cfg)
                }),
                Predicted::Preview { src } => images::load(&src.path).map(|img| {
                    let img = images::preview_render_half(&img, aspect);
                    let tol = cfg.background_tolerance;
                    images::foreground(&img, img.width(), img.height(), tol, cfg)
                }),
            };
            let pred = match pred {
                Ok(p) if p.width > 0 && p.height > 0 => p,
                Ok(_) => {
                    fail(&mut out, "empty image".into(), shown);
                    return out;
                }
                Err(e) => {
                    fail(&mut out, format!("unreadable: {e}"), shown);
                    return out;
                }
            };
            let target_mask = images::foreground(
                target_img,
                pred.width,
                pred.height,
                cfg.background_tolerance,
                cfg,
            );
            let (mask_map, colour_map, stats) = images::error_maps(&pred, &target_mask, cfg);
            let recorded = recorded_ss
                .map(|s| format!(" · recorded {s:.3}"))
                .unwrap_or_default();
            let mask_caption = format!(
                "{mask_caption}<br />IoU {:.3}{recorded} <span class=\"ci\">({source_note})</span>",
                stats.iou
            );
            let stem = dest_stem
                .file_name()
                .unwrap_or_default()
                .to_string_lossy()
                .into_owned();
            let mask_dest = dest_stem.with_file_name(format!("{stem}_err_mask.png"));
            match write_asset(
                out_dir,
                &mask_dest,
                &DynamicImage::ImageRgba8(mask_map),
                None,
                cfg,
            ) {
                Ok((full, thumb)) => {
                    out.images += 1 + usize::from(full != thumb);
                    out.cells.push(figure(&full, &thumb, &mask_caption, "map"));
                }
                Err(e) => out.cells.push(placeholder(
                    &format!("cannot write: {e}"),
                    &mask_dest.to_string_lossy(),
                    &mask_caption,
                )),
            }
            if colour_ok && (pred.rgb_is_albedo || matches!(predicted, Predicted::Preview { .. })) {
                let colour_caption = format!(
                    "{colour_caption}<br />CS {}",
                    stats
                        .colour_error
                        .map(|c| format!("{c:.3}"))
                        .unwrap_or_else(|| "– (P ∩ T empty)".into())
                );
                let dest = dest_stem.with_file_name(format!("{stem}_err_colour.png"));
                match write_asset(
                    out_dir,
                    &dest,
                    &DynamicImage::ImageRgba8(colour_map),
                    None,
                    cfg,
                ) {
                    Ok((full, thumb)) => {
                        out.images += 1 + usize::from(full != thumb);
                        out.cells
                            .push(figure(&full, &thumb, &colour_caption, "map"));
                    }
                    Err(e) => out.cells.push(placeholder(
                        &format!("cannot write: {e}"),
                        &dest.to_string_lossy(),
                        &colour_caption,
                    )),
                }
            }
        }
    }
    out
}
