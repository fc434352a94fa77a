//! `run_design`: everything `mia design` does — targets, optimisation (or the visual hull),
//! final PAC, mesh, colour bake, design-time metrics and the output files.

use crate::bake::bake_colours;
use crate::baselines::{projection_colours, visual_hull};
use crate::checkpoint::{self, CheckpointHeader};
use crate::components::fill_cavities;
use crate::config::{DesignConfig, Method};
use crate::decimate::{decimate, DecimateSettings};
use crate::error::DesignError;
use crate::field::{BlockGrid, DesignField};
use crate::grid::GridGeometry;
use crate::marching::extract_surface;
use crate::mesh_stats::{mesh_stats, MeshStats};
use crate::npy::write_npy;
use crate::optimize::{optimise, run_pac, OptimState, Problem};
use crate::pac::drop_small_solids;
use crate::preview::{preview_image, write_png};
use crate::pwa::ViewTargets;
use crate::raymarcher::Volume;
use crate::render::{mask_metrics, render_view};
use crate::schedule::final_params;
use crate::smoothing::taubin;
use crate::targets::{load_target_with, pair_warnings, Target};
use indicatif::{ProgressBar, ProgressStyle};
use scenes::{PlyColours, Scene};
use serde::Serialize;
use sha2::{Digest, Sha256};
use std::path::{Path, PathBuf};
use std::time::Instant;

#[derive(Debug, Clone, Copy, Default, Serialize, PartialEq)]
pub struct Timings {
    pub targets: f64,
    pub optimize: f64,
    pub mesh: f64,
    pub total: f64,
}

/// What a design run returns (also written, in more detail, to `design.json`).
#[derive(Debug, Clone, Serialize)]
pub struct DesignSummary {
    pub out_dir: PathBuf,
    pub method: Method,
    pub grid: usize,
    pub iters: usize,
    pub seed: u64,
    /// False when the run stopped early (`output.stop_after`), leaving only a checkpoint.
    pub completed: bool,
    /// Iterations done so far.
    pub iterations_done: usize,
    /// Design-time IoU and colour error, direct then mirror (at the nominal angle).
    pub iou: [f32; 2],
    pub colour_error: [f32; 2],
    pub mesh: Option<MeshStats>,
    pub timings: Timings,
    pub peak_rss_bytes: u64,
    pub warnings: Vec<String>,
}

/// Peak resident set size of this process (VmHWM), 0 where /proc is unavailable.
pub fn peak_rss_bytes() -> u64 {
    std::fs::read_to_string("/proc/self/status")
        .ok()
        .and_then(|s| {
            s.lines().find(|l| l.starts_with("VmHWM:")).and_then(|l| {
                l.split_whitespace()
                    .nth(1)
                    .and_then(|v| v.parse::<u64>().ok())
            })
        })
        .map_or(0, |kb| kb * 1024)
}

pub fn sha256_file(path: &Path) -> Result<String, DesignError> {
    let bytes = std::fs::read(path).map_err(|e| DesignError::io(path, e))?;
    let digest = Sha256::digest(&bytes);
    Ok(digest.iter().map(|b| format!("{b:02x}")).collect())
}

/// Designs with the default checkpoint behaviour and no resume.
pub fn run_design(
    scene: &Scene,
    front: &Path,
    mirror: &Path,
    config: &DesignConfig,
    out_dir: &Path,
    progress: bool,
) -> Result<DesignSummary, DesignError> {
    run_design_resumable(scene, front, mirror, config, out_dir, progress, None)
}

fn differing_keys(a: &DesignConfig, b: &DesignConfig) -> Vec<String> {
    let (va, vb) = (
        serde_json::to_value(a).unwrap(),
        serde_json::to_value(b).unwrap(),
    );
    let (Some(ma), Some(mb)) = (va.as_object(), vb.as_object()) else {
        return vec!["config".into()];
    };
    ma.iter()
        .filter(|(k, v)| mb.get(*k) != Some(*v))
        .map(|(k, _)| k.clone())
        .collect()
}

/// As [`run_design`]; with `resume`, continues from `resume/checkpoint` (same inputs and
/// configuration, except the `output` section, are required).
pub fn run_design_resumable(
    scene: &Scene,
    front: &Path,
    mirror: &Path,
    config: &DesignConfig,
    out_dir: &Path,
    progress: bool,
    resume: Option<&Path>,
) -> Result<DesignSummary, DesignError> {
    let t_total = Instant::now();
    let cfg = config.effective();
    cfg.validate()
        .map_err(|m| DesignError::Config(format!("configuration: {m}")))?;
    let mut scene = scene.clone();
    if let Some(p) = cfg.projection {
        scene.viewer.projection = p;
    }
    let projection = scene.viewer.projection;

    // Targets.
    let t_targets = Instant::now();
    let (w, h) = cfg.render_size(scene.viewer.image_size);
    let ta = load_target_with(front, w, h, &cfg.targets)?;
    let tb = load_target_with(mirror, w, h, &cfg.targets)?;
    let ds = cfg.pac.score_downsample;
    let (sw, sh) = ((w / ds).max(8), (h / ds).max(8));
    let sa = load_target_with(front, sw, sh, &cfg.targets)?;
    let sb = load_target_with(mirror, sw, sh, &cfg.targets)?;
    let mut warnings = pair_warnings(&ta, &tb, cfg.grid, &cfg.targets);
    let front_sha = sha256_file(front)?;
    let mirror_sha = sha256_file(mirror)?;
    let geom = GridGeometry::new(&scene, cfg.grid);
    let spacing = scene.object.extent / cfg.points_per_side() as f32;
    let vt = |t: &Target, o: &Target| ViewTargets::new(t, o, &cfg.pwa, &cfg.shape_loss);
    let problem = Problem {
        scene: &scene,
        cfg: &cfg,
        geom,
        width: w,
        height: h,
        targets: [vt(&ta, &tb), vt(&tb, &ta)],
        score_targets: [vt(&sa, &sb), vt(&sb, &sa)],
        spacing,
    };
    let time_targets = t_targets.elapsed().as_secs_f64();
    std::fs::create_dir_all(out_dir).map_err(|e| DesignError::io(out_dir, e))?;

    // Optimisation (or the visual hull).
    let t_opt = Instant::now();
    let centre = problem.centre_views(w, h);
    let fields = if cfg.method == Method::AutomiaDual {
        2
    } else {
        1
    };
    let field = DesignField::new(geom, &cfg.field, fields);
    let mut prior_optimize = 0.0;
    let mut state: Option<OptimState> = None;
    let (mut occupancy, density, colour) = if cfg.method == Method::Sa {
        let solid = visual_hull(&geom, &field.region, &centre, [&ta, &tb]);
        if !solid.iter().any(|&s| s) {
            return Err(DesignError::Mesh(
                "the visual hull of the two silhouettes is empty: no voxel projects into both targets".into(),
            ));
        }
        let occ: Vec<f32> = solid.iter().map(|&s| s as u8 as f32).collect();
        let colour = projection_colours(&geom, &solid, &centre, [&ta, &tb], cfg.field.init_colour);
        (occ.clone(), occ, colour)
    } else {
        let mut st = match resume {
            None => OptimState::new(field),
            Some(dir) => {
                let path = dir.join(checkpoint::FILE_NAME);
                let (header, st) = checkpoint::load(&path, field)?;
                if header.front_sha256 != front_sha || header.mirror_sha256 != mirror_sha {
                    return Err(DesignError::Resume {
                        path,
                        message: "the input images differ from the checkpoint's (SHA-256 mismatch)"
                            .into(),
                    });
                }
                let mut theirs = header.config.clone();
                theirs.output = cfg.output.clone();
                // Decimation happens after the optimisation, so a resume may change it.
                theirs.mesh.decimate = cfg.mesh.decimate;
                theirs.mesh.decimate_max_error = cfg.mesh.decimate_max_error;
                theirs.mesh.decimate_colour_weight = cfg.mesh.decimate_colour_weight;
                if theirs != cfg {
                    return Err(DesignError::Resume {
                        path,
                        message: format!(
                            "the configuration differs from the checkpoint's in: {}",
                            differing_keys(&theirs, &cfg).join(", ")
                        ),
                    });
                }
                prior_optimize = header.optimize_seconds;
                st
            }
        };
        let bar = if progress {
            let b = ProgressBar::new(cfg.iters as u64);
            b.set_style(
                ProgressStyle::with_template("{prefix} [{bar:30}] {pos}/{len} {msg} (ETA {eta})")
                    .unwrap()
                    .progress_chars("=> "),
            );
            b.set_prefix(format!("design {}³ {}", cfg.grid, cfg.method.name()));
            b
        } else {
            ProgressBar::hidden()
        };
        bar.set_position(st.next_iter as u64);
        let ckpt_path = out_dir.join(checkpoint::FILE_NAME);
        let header_for = |s: &OptimState, secs: f64| CheckpointHeader {
            next_iter: s.next_iter,
            config: cfg.clone(),
            scene: scene.source.clone(),
            scene_toml: Some(scene.to_toml()),
            front: front.to_path_buf(),
            mirror: mirror.to_path_buf(),
            front_sha256: front_sha.clone(),
            mirror_sha256: mirror_sha.clone(),
            fields,
            adam_logit_steps: s.adam_logits.steps,
            adam_colour_steps: s.adam_colours.iter().map(|a| a.steps).collect(),
            log: s.log.clone(),
            pac: s.pac.clone(),
            optimize_seconds: secs,
        };
        let completed = optimise(&problem, &mut st, &bar, |s| {
            checkpoint::save(
                &ckpt_path,
                &header_for(s, prior_optimize + t_opt.elapsed().as_secs_f64()),
                s,
            )
        })?;
        bar.finish_and_clear();
        checkpoint::save(
            &ckpt_path,
            &header_for(&st, prior_optimize + t_opt.elapsed().as_secs_f64()),
            &st,
        )?;
        if !completed {
            return Ok(DesignSummary {
                out_dir: out_dir.to_path_buf(),
                method: cfg.method,
                grid: cfg.grid,
                iters: cfg.iters,
                seed: cfg.seed,
                completed: false,
                iterations_done: st.next_iter,
                iou: [0.0; 2],
                colour_error: [0.0; 2],
                mesh: None,
                timings: Timings {
                    targets: time_targets,
                    optimize: prior_optimize + t_opt.elapsed().as_secs_f64(),
                    mesh: 0.0,
                    total: t_total.elapsed().as_secs_f64(),
                },
                peak_rss_bytes: peak_rss_bytes(),
                warnings,
            });
        }
        let fp = final_params(&cfg);
        let (mut occ, mut dens) = (Vec::new(), Vec::new());
        st.field.evaluate(fp, &mut occ, &mut dens);
        if cfg.pac.enabled {
            let mut report = run_pac(
                &problem,
                &mut st.field,
                &occ,
                cfg.pac.final_threshold,
                &dens,
                cfg.iters,
            );
            st.field.evaluate(fp, &mut occ, &mut dens);
            report.isolated_voxels +=
                drop_small_solids(&mut st.field, &occ, cfg.mesh.iso, &cfg.pac);
            st.pac.push(report);
            st.field.evaluate(fp, &mut occ, &mut dens);
        }
        let colour = if cfg.method == Method::Sar {
            let solid: Vec<bool> = occ.iter().map(|&o| o > cfg.mesh.iso).collect();
            projection_colours(&geom, &solid, &centre, [&ta, &tb], cfg.field.init_colour)
        } else {
            st.field.export_colour()
        };
        state = Some(st);
        (occ, dens, colour)
    };
    let time_optimize = prior_optimize + t_opt.elapsed().as_secs_f64();

    // Mesh.
    let t_mesh = Instant::now();
    let filled_cavities = fill_cavities(&geom, &mut occupancy, cfg.mesh.iso);
    let mut mesh = extract_surface(&geom, &occupancy, cfg.mesh.iso);
    if mesh.triangles.is_empty() {
        return Err(DesignError::Mesh(format!(
            "the design is empty: no voxel's occupancy exceeds the iso level {} after {} iterations",
            cfg.mesh.iso, cfg.iters
        )));
    }
    taubin(
        &mut mesh,
        cfg.mesh.taubin_iterations,
        cfg.mesh.taubin_lambda,
        cfg.mesh.taubin_mu,
    );
    bake_colours(&mut mesh, &geom, &occupancy, &colour, cfg.mesh.colour_inset);
    mesh.validate().map_err(DesignError::Mesh)?;
    let mut stats = mesh_stats(&mesh);
    let mut decimation = None;
    if cfg.mesh.decimate < 1.0 {
        let full = mesh.clone();
        let report = decimate(
            &mut mesh,
            &DecimateSettings {
                keep: cfg.mesh.decimate,
                max_error: cfg.mesh.decimate_max_error * geom.voxel,
                colour_weight: cfg.mesh.decimate_colour_weight * geom.voxel,
            },
        );
        let after = mesh_stats(&mesh);
        let kept_shape = after.watertight == stats.watertight
            && after.oriented == stats.oriented
            && after.components <= stats.components;
        if kept_shape && mesh.validate().is_ok() {
            stats = after;
            decimation = Some(report);
        } else {
            warnings.push(format!(
                "decimation to {} of {} triangles broke the surface (watertight {}, oriented {}, {} components); the full mesh is written",
                report.triangles_after, report.triangles_before, after.watertight, after.oriented, after.components
            ));
            mesh = full;
        }
    }
    if stats.components > 1 {
        warnings.push(format!(
            "the mesh has {} connected components",
            stats.components
        ));
    }
    let time_mesh = t_mesh.elapsed().as_secs_f64();

    // Design-time metrics at the nominal angle, rendering what gets printed: the solid
    // inside the mesh's iso-surface (opaque), with the exported colours. The soft final
    // density's renders are reported beside them.
    let solid: Vec<f32> = occupancy
        .iter()
        .map(|&o| (o > cfg.mesh.iso) as u8 as f32)
        .collect();
    let settings = problem.settings();
    let targets = [&ta, &tb];
    let render_both = |dens: &[f32]| {
        let mut blocks = BlockGrid::default();
        blocks.build(&geom, dens, cfg.render.block_size);
        let vol = Volume {
            geom: &geom,
            density: dens,
            colour: Some(&colour),
            blocks: &blocks,
        };
        [0, 1].map(|v| render_view(&vol, &centre[v], spacing, &settings))
    };
    let renders = render_both(&solid);
    let metrics = [0, 1].map(|v| mask_metrics(&renders[v], &targets[v].mask, &targets[v].colour));
    let soft = render_both(&density);
    let soft_metrics = [0, 1].map(|v| mask_metrics(&soft[v], &targets[v].mask, &targets[v].colour));

    // Outputs.
    let io = |p: PathBuf, r: std::io::Result<()>| r.map_err(|e| DesignError::io(p, e));
    let ply = out_dir.join("design.ply");
    io(ply.clone(), mesh.write_ply(&ply, PlyColours::SrgbUchar))?;
    let obj = out_dir.join("design.obj");
    io(obj.clone(), mesh.write_obj(&obj))?;
    let n = geom.n;
    let dpath = out_dir.join("density.npy");
    io(dpath.clone(), write_npy(&dpath, &[n, n, n], &occupancy))?;
    let cpath = out_dir.join("color.npy");
    io(
        cpath.clone(),
        write_npy(&cpath, &[n, n, n, 3], colour.as_flattened()),
    )?;
    for (v, name) in ["preview_direct.png", "preview_mirror.png"]
        .iter()
        .enumerate()
    {
        let p = out_dir.join(name);
        io(
            p.clone(),
            write_png(&p, &preview_image(&renders[v], targets[v])),
        )?;
    }
    let timings = Timings {
        targets: time_targets,
        optimize: time_optimize,
        mesh: time_mesh,
        total: t_total.elapsed().as_secs_f64(),
    };
    let rss = peak_rss_bytes();
    let (log, pac) = match &state {
        Some(s) => (
            serde_json::to_value(&s.log).unwrap(),
            serde_json::to_value(&s.pac).unwrap(),
        ),
        None => (serde_json::json!([]), serde_json::json!([])),
    };
    let view_json = |v: usize| {
        serde_json::json!({
            "iou": metrics[v].0,
            "color_error": metrics[v].1,
            "foreground_fraction": targets[v].foreground_fraction,
            "foreground_from": targets[v].foreground_from,
            "source_size": [targets[v].source_size.0, targets[v].source_size.1],
        })
    };
    let centre_angle = scenes::angles::centre_angle(&scene.viewer);
    let json = serde_json::json!({
        "method": cfg.method.name(),
        "seed": cfg.seed,
        "grid": cfg.grid,
        "iters": cfg.iters,
        "projection": projection.to_string(),
        "scene": scene.source.as_ref().map(|p| p.display().to_string()),
        "scene_name": scene.display_name(),
        "render_size": [w, h],
        "inputs": {
            "front": {"path": front.display().to_string(), "sha256": front_sha},
            "mirror": {"path": mirror.display().to_string(), "sha256": mirror_sha},
        },
        "config": cfg,
        "timings_s": timings,
        "peak_rss_bytes": rss,
        "threads": rayon::current_num_threads(),
        "loss_log": log,
        "pac": pac,
        "design_metrics": {
            "angle": centre_angle,
            "rendered": "the solid occupancy > mesh.iso, opaque, with the exported colours",
            "direct": view_json(0),
            "mirror": view_json(1),
            "soft_density": {
                "direct": {"iou": soft_metrics[0].0, "color_error": soft_metrics[0].1},
                "mirror": {"iou": soft_metrics[1].0, "color_error": soft_metrics[1].1},
            },
        },
        "mesh": {
            "vertices": stats.vertices,
            "triangles": stats.triangles,
            "components": stats.components,
            "watertight": stats.watertight,
            "oriented": stats.oriented,
            "volume_cm3": stats.volume_cm3,
            "filled_cavity_voxels": filled_cavities,
            "decimation": decimation.map(|d| serde_json::json!({
                "keep": cfg.mesh.decimate,
                "triangles_before": d.triangles_before,
                "triangles_after": d.triangles_after,
                "max_deviation_m": d.error,
            })),
        },
        "grid_files": {
            "density.npy": "occupancy sigmoid(t1·logit − b) in [0, 1] at voxel centres, shape (N, N, N) indexed [z][y][x]; the mesh is its iso-surface at mesh.iso",
            "color.npy": "sRGB colour in [0, 1] (the printed field), shape (N, N, N, 3) indexed [z][y][x][channel]",
            "origin_m": geom.min.to_array(),
            "voxel_m": geom.voxel,
        },
        "stabilisers": {
            "pac": cfg.pac.enabled,
            "pwa": cfg.pwa.enabled,
            "ivp": cfg.ivp.enabled,
            "scd": cfg.scd.enabled,
        },
        "warnings": warnings,
    });
    let jpath = out_dir.join("design.json");
    let text =
        serde_json::to_string_pretty(&json).map_err(|e| DesignError::Config(e.to_string()))?;
    io(
        jpath.clone(),
        scenes::atomic::write_bytes(&jpath, text.as_bytes()),
    )?;
    Ok(DesignSummary {
        out_dir: out_dir.to_path_buf(),
        method: cfg.method,
        grid: cfg.grid,
        iters: cfg.iters,
        seed: cfg.seed,
        completed: true,
        iterations_done: cfg.iters,
        iou: [metrics[0].0, metrics[1].0],
        colour_error: [metrics[0].1, metrics[1].1],
        mesh: Some(stats),
        timings,
        peak_rss_bytes: rss,
        warnings,
    })
}
