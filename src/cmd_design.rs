//! `mia design`: two target images to a printable, vertex-coloured mirror-illusion mesh.

use crate::GlobalArgs;
use anyhow::{bail, Context, Result};
use clap::Args;
use optimizer::{checkpoint, run_design_resumable, DesignConfig, Method};
use scenes::{Projection, Scene};
use std::path::{Path, PathBuf};

/// The default scene, used when `scenes/desk_mirror.toml` is not in the working directory.
const EMBEDDED_SCENE: &str = include_str!("../scenes/desk_mirror.toml");
const DEFAULT_SCENE: &str = "scenes/desk_mirror.toml";

#[derive(Args, Debug)]
pub struct DesignArgs {
    /// Picture A, seen directly (PNG/JPEG/WebP; transparency or a plain background).
    #[arg(long, value_name = "A.png", required_unless_present = "resume")]
    pub front: Option<PathBuf>,
    /// Picture B, as the viewer sees it in the mirror.
    #[arg(long, value_name = "B.png", required_unless_present = "resume")]
    pub mirror: Option<PathBuf>,
    /// Scene file (default: scenes/desk_mirror.toml, or the built-in copy if that file is
    /// not in the working directory).
    #[arg(long, value_name = "FILE")]
    pub scene: Option<PathBuf>,
    /// Output folder (design.ply, design.obj, density.npy, color.npy, design.json,
    /// previews, checkpoint); with --resume, defaults to the resumed folder.
    #[arg(long, value_name = "DIR", required_unless_present = "resume")]
    pub out: Option<PathBuf>,
    /// Voxels per side of the design grid, 16–512 (default 128).
    #[arg(long, value_name = "N")]
    pub grid: Option<usize>,
    /// Optimisation iterations (default 800).
    #[arg(long, value_name = "N")]
    pub iters: Option<usize>,
    /// Seed of every random choice (default 0).
    #[arg(long, value_name = "S")]
    pub seed: Option<u64>,
    /// automia (default), automia-dual, sa (shadow art), sar (Shadow Art Revisited) or hull (the visual hull).
    #[arg(long, value_name = "METHOD")]
    pub method: Option<String>,
    /// Turn off pruning by component scores.
    #[arg(long)]
    pub no_pac: bool,
    /// Turn off the distance-weighted shape loss.
    #[arg(long)]
    pub no_pwa: bool,
    /// Turn off interior volume preservation.
    #[arg(long)]
    pub no_ivp: bool,
    /// Turn off staged shape/colour decoupling (one joint stage).
    #[arg(long)]
    pub no_scd: bool,
    /// Decimate the mesh to this share of its triangles, in (0, 1] (default 1: none); the
    /// surface moves by at most `mesh.decimate_max_error` voxels (0.5).
    #[arg(long, value_name = "KEEP")]
    pub decimate: Option<f32>,
    /// Projection of the design views: perspective or orthographic (default: the scene's).
    #[arg(long, value_name = "P")]
    pub projection: Option<String>,
    /// TOML file with any parameter of any stage (see design.json's `config`).
    #[arg(long, value_name = "FILE")]
    pub config: Option<PathBuf>,
    /// Accept a design of several separate parts (multi-part art) and keep every part the
    /// optimizer kept; by default the mesh keeps the largest part only (`[mesh] single_part`),
    /// and a print of more than one part is a printability failure (no print file, exit 1).
    #[arg(long)]
    pub allow_parts: bool,
    /// Accept a design that tips over (it will need a base); by default a failure.
    #[arg(long)]
    pub allow_tipping: bool,
    /// Rest any design on the scene's table with a plinth under its lowest part
    /// (`[mesh] rest_on_table`). By default only a design that would float above the table
    /// gets one (`[mesh] rest_floating`); a design that reaches the table stands on it as
    /// designed (README "Printing"). The print file stands on the export's flat foot either
    /// way.
    #[arg(long)]
    pub rest_on_table: bool,
    /// Continue an interrupted design from DIR/checkpoint.
    #[arg(long, value_name = "DIR")]
    pub resume: Option<PathBuf>,
}

fn load_scene(path: Option<&Path>) -> Result<Scene> {
    match path {
        Some(p) => Ok(Scene::load(p)?),
        None if Path::new(DEFAULT_SCENE).is_file() => Ok(Scene::load(Path::new(DEFAULT_SCENE))?),
        None => Ok(Scene::parse(
            EMBEDDED_SCENE,
            Path::new("<built-in desk_mirror.toml>"),
        )?),
    }
}

pub fn run(global: &GlobalArgs, args: &DesignArgs) -> Result<()> {
    let header = match &args.resume {
        Some(dir) => Some(checkpoint::read_header(&checkpoint::in_folder(dir)?)?.0),
        None => None,
    };
    let mut cfg = match (&args.config, &header) {
        (Some(p), _) => {
            let text = std::fs::read_to_string(p)
                .with_context(|| format!("{}: cannot read config", p.display()))?;
            DesignConfig::from_toml(&text).map_err(|e| anyhow::anyhow!("{}: {e}", p.display()))?
        }
        (None, Some(h)) => h.config.clone(),
        (None, None) => DesignConfig::default(),
    };
    if let Some(g) = args.grid {
        cfg.grid = g;
    }
    if let Some(i) = args.iters {
        cfg.iters = i;
    }
    if let Some(s) = args.seed {
        cfg.seed = s;
    }
    if let Some(m) = &args.method {
        cfg.method = Method::parse(m).with_context(|| {
            format!("--method `{m}`: expected automia, automia-dual, sa (shadow art), sar or hull (the visual hull)")
        })?;
    }
    if let Some(k) = args.decimate {
        cfg.mesh.decimate = k;
    }
    if let Some(p) = &args.projection {
        cfg.projection = Some(match p.as_str() {
            "perspective" => Projection::Perspective,
            "orthographic" => Projection::Orthographic,
            _ => bail!("--projection `{p}`: expected perspective or orthographic"),
        });
    }
    cfg.mesh.rest_on_table |= args.rest_on_table;
    // Parts allowed: the mesh keeps every part PAC kept (else only the largest).
    cfg.mesh.single_part &= !args.allow_parts;
    cfg.pac.enabled &= !args.no_pac;
    cfg.pwa.enabled &= !args.no_pwa;
    cfg.ivp.enabled &= !args.no_ivp;
    cfg.scd.enabled &= !args.no_scd;
    // Checked here as well as in the library so that the message names the config file.
    if let (Err(e), Some(p)) = (cfg.validate(), &args.config) {
        bail!("{e} (from {} and the command line)", p.display());
    }
    let pick = |given: &Option<PathBuf>, saved: Option<&PathBuf>, what: &str| -> Result<PathBuf> {
        given
            .clone()
            .or_else(|| saved.cloned())
            .with_context(|| format!("--{what} is required"))
    };
    let front = pick(&args.front, header.as_ref().map(|h| &h.front), "front")?;
    let mirror = pick(&args.mirror, header.as_ref().map(|h| &h.mirror), "mirror")?;
    let out = pick(&args.out, args.resume.as_ref(), "out")?;
    let saved = header
        .as_ref()
        .filter(|_| args.scene.is_none())
        .and_then(|h| Some((h.scene_toml.clone()?, h.scene.clone())));
    let scene = match saved {
        // The scene keeps the file name it was loaded from, or none for the built-in scene,
        // so that design.json names the same scene as the run that was interrupted.
        Some((text, source)) => {
            let name = source
                .clone()
                .unwrap_or_else(|| PathBuf::from("<checkpoint scene>"));
            let mut s = Scene::parse(&text, &name)?;
            s.source = source;
            s
        }
        None => load_scene(args.scene.as_deref())?,
    };
    let summary = run_design_resumable(
        &scene,
        &front,
        &mirror,
        &cfg,
        &out,
        !global.quiet,
        args.resume.as_deref(),
    )?;
    for w in &summary.warnings {
        eprintln!("warning: {w}");
    }
    if !summary.completed {
        if !global.quiet {
            println!(
                "stopped after iteration {} of {}; continue with `mia design --resume {}`",
                summary.iterations_done,
                summary.iters,
                out.display()
            );
        }
        return Ok(());
    }
    if !global.quiet {
        let m = summary.mesh.expect("a completed design has a mesh");
        println!(
            "{} {}³ in {:.1} s (targets {:.1}, optimize {:.1}, mesh {:.1}), peak RSS {:.0} MB",
            summary.method.name(),
            summary.grid,
            summary.timings.total,
            summary.timings.targets,
            summary.timings.optimize,
            summary.timings.mesh,
            summary.peak_rss_bytes as f64 / 1e6
        );
        println!(
            "design-time IoU (the voxels, with the field's colours): direct {:.4}, mirror {:.4}; colour error: direct {:.4}, mirror {:.4}",
            summary.iou[0], summary.iou[1], summary.colour_error[0], summary.colour_error[1]
        );
        println!(
            "printed mesh (as `mia eval` measures it) at the nominal view: IoU direct {:.4}, mirror {:.4}; colour error: direct {:.4}, mirror {:.4}",
            summary.mesh_iou[0], summary.mesh_iou[1], summary.mesh_colour_error[0], summary.mesh_colour_error[1]
        );
        if let Some(r) = &summary.robust_range {
            let span = |s: Option<[f32; 2]>| {
                s.map_or("none".to_string(), |[a, b]| format!("{a:.1}°–{b:.1}°"))
            };
            println!(
                "robust range (both views IoU ≥ {}): {:.0}% of {} angles; elevation {}, azimuth {}; mean IoU {:.3} / {:.3}, worst {:.3} / {:.3}",
                r.min_iou,
                100.0 * r.robust_share,
                r.angles.len(),
                span(r.elevation_deg),
                span(r.azimuth_deg),
                r.mean_iou[0],
                r.mean_iou[1],
                r.worst_iou[0],
                r.worst_iou[1]
            );
        }
        println!(
            "mesh: {} vertices, {} triangles, {} component(s), watertight {}, {:.2} cm³",
            m.vertices, m.triangles, m.components, m.watertight, m.volume_cm3
        );
        println!("wrote {}", out.display());
    }
    write_print_file(global, args, &out)
}

/// Writes `print/design.3mf` (millimetres, z up, full colour) beside the design and the
/// verdict `print.printable` in design.json. A design that fails a print check (several
/// parts, tipping) keeps its scene-coordinate files and design.json (minutes of work, and
/// `mia export --allow-parts`/`--allow-tipping` can still print it), gets
/// `printable: false` with the failures and no print file, and the command exits 1, so
/// `mia design … && mia export …` stops there.
fn write_print_file(global: &GlobalArgs, args: &DesignArgs, out: &Path) -> Result<()> {
    let file = out.join(export::DEFAULT_PRINT_FILE);
    let mut cfg = export::ExportConfig::default();
    cfg.stand.allow_parts = args.allow_parts;
    cfg.stand.allow_tipping = args.allow_tipping;
    match export::export_design(out, &file, &cfg) {
        Ok(s) => {
            export::record_in_design_json(out, &s, None)?;
            export::record_printability(out, &[])?;
            for w in &s.stand.warnings {
                eprintln!("warning: {w}");
            }
            if !global.quiet {
                crate::cmd_export::print_summary(&s);
            }
            Ok(())
        }
        Err(export::ExportError::NotPrintable { failures, .. }) => {
            // A print file of an earlier run in this folder is not this design's.
            if file.exists() {
                std::fs::remove_file(&file).with_context(|| {
                    format!("{}: cannot remove the stale print file", file.display())
                })?;
            }
            export::record_printability(out, &failures)?;
            // What the user can do about it (a design that reaches the table gets no
            // plinth by default: it costs the illusion where a view sees it).
            let tips = failures.iter().any(|f| f.contains("tips"));
            let remedy = if tips {
                "\n  (design again with --rest-on-table to grow a supporting plinth, or accept it with --allow-tipping)"
            } else {
                ""
            };
            bail!(
                "{}: the design is not printable (design.json print.printable = false; the design files are kept):\n  {}{remedy}",
                out.display(),
                failures.join("\n  ")
            )
        }
        Err(e) => Err(e.into()),
    }
}
