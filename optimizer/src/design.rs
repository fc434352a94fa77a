//! `run_design`: everything `mia design` does, as named steps — prepare the targets,
//! initialise (or resume) the field, optimise (or build the visual hull), the final PAC and
//! colours, the printed mesh, the design-time metrics, write the outputs.

use crate::adam::Adam;
use crate::baselines::{optimise_sar, projection_colours, shadow_art, visual_hull, SaReport};
use crate::coarse::{coarse_plan, upsample_state};
use crate::config::{DesignConfig, Method};
use crate::error::DesignError;
use crate::field::{BlockGrid, DesignField};
use crate::grid::GridGeometry;
use crate::io::checkpoint::{self, CheckpointHeader};
use crate::io::{design_json, write_design_json, write_outputs, DesignRecord, Timings};
use crate::mesh::{printed_mesh, table_under, MeshConfig, MeshStats, MeshTargets, RobustRange};
use crate::optimise::{optimise_until, run_end, run_pac, skip_to_end, OptimState, Problem};
use crate::render::{mask_metrics, render_view, DesignView, Pixel, Volume};
use crate::schedule::final_params;
use crate::stabilisers::{drop_small_solids, ViewTargets};
use crate::targets::{load_target_with, pair_warnings, Target};
use indicatif::{ProgressBar, ProgressStyle};

use scenes::{centre_angle, Scene, ViewKind};
use serde::Serialize;
use sha2::{Digest, Sha256};
use std::path::{Path, PathBuf};
use std::time::Instant;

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
    /// IoU of the printed mesh, direct then mirror, at the nominal angle and the scene's
    /// image size (what `mia eval` measures on the path-traced mesh there).
    pub mesh_iou: [f32; 2],
    /// CS of the printed mesh's colours, direct then mirror, at the nominal angle and the
    /// scene's image size (what `mia eval` measures on the path-traced albedo there).
    pub mesh_colour_error: [f32; 2],
    /// The printed mesh's IoU over the scene's viewing range (`[mesh] range_*`).
    pub robust_range: Option<RobustRange>,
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
    // design.json and the checkpoint store the targets' paths: absolute, so `mia eval` and
    // `--resume` find them from any working directory.
    let (front, mirror) = (&absolute(front), &absolute(mirror));
    let cfg = config.effective();
    cfg.validate()?;
    let mut scene = scene.clone();
    if let Some(p) = cfg.projection {
        scene.viewer.projection = p;
    }

    let t_targets = Instant::now();
    let inputs = prepare_targets(&scene, front, mirror, &cfg)?;
    let mut warnings = inputs.warnings.clone();
    let problem = inputs.problem(&scene, &cfg);
    let time_targets = t_targets.elapsed().as_secs_f64();
    std::fs::create_dir_all(out_dir).map_err(|e| DesignError::io(out_dir, e))?;

    // Optimisation (or the visual hull).
    let t_opt = Instant::now();
    let (w, h) = (inputs.width, inputs.height);
    let centre = problem.centre_views(w, h);
    let targets = [&inputs.front, &inputs.mirror];
    let field = initialise_field(&cfg, &problem);
    // Coarse-to-fine: the coarse stage's own targets and problem (its warnings are the fine
    // ones', so they are not repeated).
    let coarse = coarse_plan(&cfg);
    let coarse_inputs = match &coarse {
        Some(c) if !matches!(cfg.method, Method::Hull | Method::Sar | Method::Sa) => {
            Some(prepare_targets(&scene, front, mirror, &c.cfg)?)
        }
        _ => None,
    };
    let coarse_stage = coarse
        .as_ref()
        .zip(coarse_inputs.as_ref())
        .map(|(c, inp)| CoarseStage {
            problem: inp.problem(&scene, &c.cfg),
            end: c.end,
        });
    let mut sa_report = None;
    let mut time_coarse = 0.0;
    let (grids, state, prior_optimize) = if cfg.method == Method::Hull {
        (
            visual_hull_grids(&problem, &field, &centre, targets)?,
            None,
            0.0,
        )
    } else if cfg.method == Method::Sa {
        let (g, report) = shadow_art_grids(&problem, &field, &centre, targets)?;
        sa_report = Some(report);
        (g, None, 0.0)
    } else if cfg.method == Method::Sar {
        (sar_grids(&problem, &centre, targets)?, None, 0.0)
    } else {
        let (st, prior) = initial_state(&field, coarse_stage.as_ref(), &cfg, &inputs, resume)?;
        let run = RunContext {
            problem: &problem,
            inputs: &inputs,
            front,
            mirror,
            ckpt_path: out_dir.join(checkpoint::FILE_NAME),
            t_opt,
            prior_optimize: prior,
        };
        let (mut st, completed, coarse_seconds) =
            run_optimisation(&run, coarse_stage.as_ref(), &field, st, progress)?;
        time_coarse = coarse_seconds;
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
                mesh_iou: [0.0; 2],
                mesh_colour_error: [0.0; 2],
                robust_range: None,
                mesh: None,
                timings: Timings {
                    targets: time_targets,
                    optimize: prior + t_opt.elapsed().as_secs_f64(),
                    optimize_coarse: time_coarse,
                    mesh: 0.0,
                    total: t_total.elapsed().as_secs_f64(),
                },
                peak_rss_bytes: peak_rss_bytes(),
                warnings,
            });
        }
        let grids = final_grids(&problem, &mut st);
        // The grids are all the rest needs of the field and the optimiser (design.json
        // reports the log and PAC): free the logits, colours and Adam's moments (49 bytes a
        // voxel, 0.8 GB at 256³) before the mesh step.
        st.field = DesignField {
            geom: st.field.geom,
            logits: Vec::new(),
            colours: Vec::new(),
            region: Vec::new(),
        };
        st.adam_logits = Adam::new(0);
        st.adam_colours = Vec::new();
        (grids, Some(st), prior)
    };
    let FinalGrids {
        mut occupancy,
        density,
        colour,
    } = grids;
    let time_optimize = prior_optimize + t_opt.elapsed().as_secs_f64();

    let t_mesh = Instant::now();
    let against = MeshTargets {
        scene: &scene,
        nominal: centre_angle(&scene.viewer),
        targets: [&inputs.eval_front, &inputs.eval_mirror],
    };
    let mesh = printed_mesh(
        &problem.geom,
        &mut occupancy,
        &colour,
        &cfg.mesh,
        &against,
        cfg.iters,
        &mut warnings,
    )?;
    let time_mesh = t_mesh.elapsed().as_secs_f64();

    let m = design_metrics(&problem, &occupancy, &density, &colour, &centre, targets);
    warnings.extend(fidelity_warnings(
        [m.metrics[0].0, m.metrics[1].0],
        mesh.iou,
        cfg.mesh.fidelity_tolerance,
    ));

    // The previews show the printed mesh as the verifier's albedo sees it, at the nominal
    // view and the scene's image size.
    let previews = mesh.albedo.each_ref().map(|view| {
        view.iter()
            .map(|a| match a {
                Some(c) => Pixel {
                    alpha: 1.0,
                    colour: *c,
                },
                None => Pixel::default(),
            })
            .collect::<Vec<_>>()
    });
    write_outputs(
        out_dir,
        &mesh.mesh,
        &problem.geom,
        &occupancy,
        &colour,
        &previews,
        against.targets,
    )?;
    let timings = Timings {
        targets: time_targets,
        optimize: time_optimize,
        optimize_coarse: time_coarse,
        mesh: time_mesh,
        total: t_total.elapsed().as_secs_f64(),
    };
    let rss = peak_rss_bytes();
    let mut json = design_json(&DesignRecord {
        cfg: &cfg,
        scene: &scene,
        front,
        mirror,
        front_sha: &inputs.front_sha,
        mirror_sha: &inputs.mirror_sha,
        render_size: (w, h),
        timings,
        peak_rss_bytes: rss,
        state: state.as_ref(),
        targets,
        metrics: m.metrics,
        soft_metrics: m.soft_metrics,
        printed: &mesh,
        geom: &problem.geom,
        warnings: &warnings,
    });
    if let Some(r) = &sa_report {
        // What shadow art's deformation did (pixels at the design render size).
        json["sa_warp"] = serde_json::to_value(r)?;
    }
    write_design_json(out_dir, &json)?;
    Ok(DesignSummary {
        out_dir: out_dir.to_path_buf(),
        method: cfg.method,
        grid: cfg.grid,
        iters: cfg.iters,
        seed: cfg.seed,
        completed: true,
        iterations_done: cfg.iters,
        iou: [m.metrics[0].0, m.metrics[1].0],
        colour_error: [m.metrics[0].1, m.metrics[1].1],
        mesh_iou: mesh.iou,
        mesh_colour_error: mesh.colour_error,
        robust_range: Some(mesh.range.clone()),
        mesh: Some(mesh.stats),
        timings,
        peak_rss_bytes: rss,
        warnings,
    })
}

/// The two targets at the design resolution and at PAC's scoring resolution, the pair's
/// warnings and the inputs' hashes.
struct Inputs {
    width: u32,
    height: u32,
    front: Target,
    mirror: Target,
    score_front: Target,
    score_mirror: Target,
    /// At the scene's image size: what the printed mesh is measured against, as `mia eval`
    /// measures the path-traced mesh.
    eval_front: Target,
    eval_mirror: Target,
    warnings: Vec<String>,
    front_sha: String,
    mirror_sha: String,
}

impl Inputs {
    /// Everything the optimisation keeps fixed.
    fn problem<'a>(&self, scene: &'a Scene, cfg: &'a DesignConfig) -> Problem<'a> {
        let geom = GridGeometry::new(scene, cfg.grid);
        let spacing = scene.object.extent / cfg.points_per_side() as f32;
        let vt = |t: &Target, o: &Target| ViewTargets::new(t, o, &cfg.pwa, &cfg.shape_loss);
        let (ta, tb, sa, sb) = (
            &self.front,
            &self.mirror,
            &self.score_front,
            &self.score_mirror,
        );
        Problem {
            scene,
            cfg,
            geom,
            width: self.width,
            height: self.height,
            targets: [vt(ta, tb), vt(tb, ta)],
            score_targets: [vt(sa, sb), vt(sb, sa)],
            spacing,
        }
    }
}

/// Loads both pictures as targets in the design views' frame.
fn prepare_targets(
    scene: &Scene,
    front: &Path,
    mirror: &Path,
    cfg: &DesignConfig,
) -> Result<Inputs, DesignError> {
    let (w, h) = cfg.render_size(scene.viewer.image_size);
    let ta = load_target_with(front, w, h, &cfg.targets)?;
    let tb = load_target_with(mirror, w, h, &cfg.targets)?;
    let ds = cfg.pac.score_downsample;
    let (sw, sh) = ((w / ds).max(8), (h / ds).max(8));
    let sa = load_target_with(front, sw, sh, &cfg.targets)?;
    let sb = load_target_with(mirror, sw, sh, &cfg.targets)?;
    let [ew, eh] = scene.viewer.image_size;
    let ea = load_target_with(front, ew, eh, &cfg.targets)?;
    let eb = load_target_with(mirror, ew, eh, &cfg.targets)?;
    let warnings = pair_warnings(&ta, &tb, cfg.grid, &cfg.targets);
    let front_sha = sha256_file(front)?;
    let mirror_sha = sha256_file(mirror)?;
    Ok(Inputs {
        width: w,
        height: h,
        front: ta,
        mirror: tb,
        score_front: sa,
        score_mirror: sb,
        eval_front: ea,
        eval_mirror: eb,
        warnings,
        front_sha,
        mirror_sha,
    })
}

/// A warning per view whose printed mesh IoU differs from the voxel design's by more than
/// `tolerance`: the object the path tracer sees is then not the one the optimizer designed.
fn fidelity_warnings(voxel: [f32; 2], mesh: [f32; 2], tolerance: f32) -> Vec<String> {
    [ViewKind::Direct, ViewKind::Mirror]
        .iter()
        .enumerate()
        .filter(|&(v, _)| (mesh[v] - voxel[v]).abs() > tolerance)
        .map(|(v, kind)| {
            format!(
                "the printed mesh's {} IoU {:.3} differs from the voxel design's {:.3} by more than {tolerance} (design_metrics.mesh in design.json)",
                kind.name(), mesh[v], voxel[v]
            )
        })
        .collect()
}

/// The initial field: one colour field, or two for `automia-dual`.
fn initialise_field(cfg: &DesignConfig, problem: &Problem) -> DesignField {
    let fields = if cfg.method == Method::AutomiaDual {
        2
    } else {
        1
    };
    let mut field = DesignField::new(problem.geom, &cfg.field, fields);
    if cfg.field.region_to_floor && table_under(problem.scene, &problem.geom).is_ok() {
        field.open_region_to_floor();
    }
    field
}

/// The final occupancy, density and exported colour of a design.
struct FinalGrids {
    occupancy: Vec<f32>,
    density: Vec<f32>,
    colour: Vec<[f32; 3]>,
}

/// The visual hull (`hull`), coloured by projection.
fn visual_hull_grids(
    problem: &Problem,
    field: &DesignField,
    centre: &[DesignView; 2],
    targets: [&Target; 2],
) -> Result<FinalGrids, DesignError> {
    let (cfg, geom) = (problem.cfg, &problem.geom);
    let solid = visual_hull(geom, &field.region, centre, targets);
    if !solid.iter().any(|&s| s) {
        return Err(DesignError::Mesh(
            "the visual hull of the two silhouettes is empty: no voxel projects into both targets"
                .into(),
        ));
    }
    let occ: Vec<f32> = solid.iter().map(|&s| s as u8 as f32).collect();
    let colour = projection_colours(geom, &solid, centre, targets, cfg.field.init_colour);
    Ok(FinalGrids {
        occupancy: occ.clone(),
        density: occ,
        colour,
    })
}

/// Shadow art (`baselines/sa.rs`): the visual hull of the deformed targets, coloured by
/// projecting the deformed targets.
fn shadow_art_grids(
    problem: &Problem,
    field: &DesignField,
    centre: &[DesignView; 2],
    targets: [&Target; 2],
) -> Result<(FinalGrids, SaReport), DesignError> {
    let sa = shadow_art(
        &problem.geom,
        &field.region,
        centre,
        targets,
        &problem.cfg.sa,
    )?;
    let warped = [&sa.targets[0], &sa.targets[1]];
    Ok((
        visual_hull_grids(problem, field, centre, warped)?,
        sa.report,
    ))
}

/// Shadow Art Revisited's densities (`baselines/sar.rs`), the solid voxels coloured by
/// projection for the renders (SAR designs no colour).
fn sar_grids(
    problem: &Problem,
    centre: &[DesignView; 2],
    targets: [&Target; 2],
) -> Result<FinalGrids, DesignError> {
    let (cfg, geom) = (problem.cfg, &problem.geom);
    let (density, _report) =
        optimise_sar(geom, centre, [&targets[0].mask, &targets[1].mask], &cfg.sar);
    let solid: Vec<bool> = density.iter().map(|&d| d > cfg.sar.threshold).collect();
    if !solid.iter().any(|&s| s) {
        return Err(DesignError::Mesh(format!(
            "sar: no voxel reached the density {} after {} iterations",
            cfg.sar.threshold, cfg.sar.iters
        )));
    }
    let colour = projection_colours(geom, &solid, centre, targets, cfg.field.init_colour);
    Ok(FinalGrids {
        occupancy: density.clone(),
        density,
        colour,
    })
}

/// `path` as an absolute path (as it is when the working directory cannot be read).
fn absolute(path: &Path) -> PathBuf {
    std::path::absolute(path).unwrap_or_else(|_| path.to_path_buf())
}

/// The coarse stage of a coarse-to-fine run: its problem (the coarse grid and targets) and
/// the iteration at which the fine stage starts.
struct CoarseStage<'a> {
    problem: Problem<'a>,
    end: usize,
}

/// A fresh optimiser state (on the coarse grid when the run starts coarse), or the one in
/// `resume/checkpoint` after checking that it was made from the same inputs and
/// configuration; with the optimisation seconds spent before.
fn initial_state(
    field: &DesignField,
    coarse: Option<&CoarseStage>,
    cfg: &DesignConfig,
    inputs: &Inputs,
    resume: Option<&Path>,
) -> Result<(OptimState, f64), DesignError> {
    let coarse_field = |c: &CoarseStage| initialise_field(cfg, &c.problem);
    let Some(dir) = resume else {
        let start = coarse.map_or_else(|| field.clone(), coarse_field);
        return Ok((OptimState::new(start), 0.0));
    };
    let path = dir.join(checkpoint::FILE_NAME);
    let (header, st) = checkpoint::load_with(&path, |h| match coarse {
        Some(c) if h.next_iter < c.end => coarse_field(c),
        _ => field.clone(),
    })?;
    if header.front_sha256 != inputs.front_sha || header.mirror_sha256 != inputs.mirror_sha {
        return Err(DesignError::Resume {
            path,
            message: "the input images differ from the checkpoint's (SHA-256 mismatch)".into(),
        });
    }
    let mut theirs = header.config.clone();
    theirs.output = cfg.output.clone();
    // The mesh step runs after the optimisation, so a resume may change its settings (a
    // finished design can be meshed again from its checkpoint); only `mesh.iso`, which the
    // final PAC and the design-time metrics use, must stay.
    theirs.mesh = MeshConfig {
        iso: theirs.mesh.iso,
        ..cfg.mesh.clone()
    };
    if theirs != *cfg {
        return Err(DesignError::Resume {
            path,
            message: format!(
                "the configuration differs from the checkpoint's in: {}",
                differing_keys(&theirs, cfg).join(", ")
            ),
        });
    }
    Ok((st, header.optimize_seconds))
}

/// What the optimisation run needs besides its state: the problem, the inputs (for the
/// checkpoint header), where to checkpoint and the clock.
struct RunContext<'a> {
    problem: &'a Problem<'a>,
    inputs: &'a Inputs,
    front: &'a Path,
    mirror: &'a Path,
    ckpt_path: PathBuf,
    t_opt: Instant,
    prior_optimize: f64,
}

impl RunContext<'_> {
    fn header(&self, s: &OptimState) -> CheckpointHeader {
        let (cfg, scene) = (self.problem.cfg, self.problem.scene);
        CheckpointHeader {
            next_iter: s.next_iter,
            config: cfg.clone(),
            scene: scene.source.clone(),
            scene_toml: Some(scene.to_toml()),
            front: self.front.to_path_buf(),
            mirror: self.mirror.to_path_buf(),
            front_sha256: self.inputs.front_sha.clone(),
            mirror_sha256: self.inputs.mirror_sha.clone(),
            fields: s.field.colours.len(),
            adam_logit_steps: s.adam_logits.steps,
            adam_colour_steps: s.adam_colours.iter().map(|a| a.steps).collect(),
            log: s.log.clone(),
            pac: s.pac.clone(),
            optimize_seconds: self.prior_optimize + self.t_opt.elapsed().as_secs_f64(),
        }
    }

    fn checkpoint(&self, s: &OptimState) -> Result<(), DesignError> {
        checkpoint::save(&self.ckpt_path, &self.header(s), s)
    }
}

/// Runs the optimisation with a progress bar, checkpointing on its schedule and at the end:
/// the coarse stage first if there is one and it is not done (then the state is upsampled
/// onto the grid of `fine`, the design's initial field). Returns the state, false when it
/// stopped early (`output.stop_after`), and the seconds this call spent on the coarse grid.
fn run_optimisation(
    run: &RunContext,
    coarse: Option<&CoarseStage>,
    fine: &DesignField,
    mut st: OptimState,
    progress: bool,
) -> Result<(OptimState, bool, f64), DesignError> {
    let cfg = run.problem.cfg;
    let bar = if progress {
        let b = ProgressBar::new(cfg.iters as u64);
        b.set_style(
            ProgressStyle::with_template("{prefix} [{bar:30}] {pos}/{len} {msg} (ETA {eta})")
                .unwrap()
                .progress_chars("=> "),
        );
        let grids = match coarse {
            Some(c) => format!("{}³→{}³", c.problem.geom.n, cfg.grid),
            None => format!("{}³", cfg.grid),
        };
        b.set_prefix(format!("design {grids} {}", cfg.method.name()));
        b
    } else {
        ProgressBar::hidden()
    };
    bar.set_position(st.next_iter as u64);
    let started_at = st.next_iter;
    let mut coarse_seconds = 0.0;
    if let Some(c) = coarse.filter(|c| st.next_iter < c.end) {
        let t_coarse = std::time::Instant::now();
        let reached = optimise_until(&c.problem, &mut st, c.end, started_at, &bar, |s| {
            run.checkpoint(s)
        })?;
        coarse_seconds = t_coarse.elapsed().as_secs_f64();
        if !reached {
            bar.finish_and_clear();
            run.checkpoint(&st)?;
            return Ok((st, false, coarse_seconds));
        }
        st = upsample_state(st, fine.clone());
    }
    let end = run_end(cfg, coarse.map_or(0, |c| c.end));
    let completed = optimise_until(run.problem, &mut st, end, started_at, &bar, |s| {
        run.checkpoint(s)
    })?;
    if completed && st.next_iter < cfg.iters {
        skip_to_end(run.problem, &mut st);
        bar.set_position(st.next_iter as u64);
    }
    bar.finish_and_clear();
    run.checkpoint(&st)?;
    Ok((st, completed, coarse_seconds))
}

/// The final mapping, the final PAC (with isolated voxels dropped) and the exported colour.
fn final_grids(problem: &Problem, st: &mut OptimState) -> FinalGrids {
    let cfg = problem.cfg;
    let fp = final_params(cfg);
    let (mut occ, mut dens) = (Vec::new(), Vec::new());
    st.field.evaluate(fp, &mut occ, &mut dens);
    if cfg.pac.enabled {
        let mut report = run_pac(
            problem,
            &mut st.field,
            &occ,
            cfg.pac.final_threshold,
            &dens,
            cfg.iters,
        );
        st.field.evaluate(fp, &mut occ, &mut dens);
        let final_min_size = cfg.pac.size_limits(cfg.mesh.single_part).1;
        report.isolated_voxels +=
            drop_small_solids(&mut st.field, &occ, cfg.mesh.iso, final_min_size, &cfg.pac);
        st.pac.push(report);
        st.field.evaluate(fp, &mut occ, &mut dens);
    }
    let colour = st.field.export_colour();
    FinalGrids {
        occupancy: occ,
        density: dens,
        colour,
    }
}

/// The design-time renders and (IoU, colour error) per view at the nominal angle.
struct DesignMetrics {
    metrics: [(f32, f32); 2],
    soft_metrics: [(f32, f32); 2],
}

/// Design-time metrics at the nominal angle, rendering what gets printed: the solid inside
/// the mesh's iso-surface (opaque), with the exported colours. The soft final density's
/// renders are reported beside them.
fn design_metrics(
    problem: &Problem,
    occupancy: &[f32],
    density: &[f32],
    colour: &[[f32; 3]],
    centre: &[DesignView; 2],
    targets: [&Target; 2],
) -> DesignMetrics {
    let (cfg, geom) = (problem.cfg, &problem.geom);
    let solid: Vec<f32> = occupancy
        .iter()
        .map(|&o| (o > cfg.mesh.iso) as u8 as f32)
        .collect();
    let settings = problem.settings();
    let render_both = |dens: &[f32]| {
        let mut blocks = BlockGrid::default();
        blocks.build(geom, dens, cfg.render.block_size);
        let vol = Volume {
            geom,
            density: dens,
            colour: Some(colour),
            blocks: &blocks,
        };
        [0, 1].map(|v| render_view(&vol, &centre[v], problem.spacing, &settings))
    };
    let renders = render_both(&solid);
    let metrics = [0, 1].map(|v| mask_metrics(&renders[v], &targets[v].mask, &targets[v].colour));
    let soft = render_both(density);
    let soft_metrics = [0, 1].map(|v| mask_metrics(&soft[v], &targets[v].mask, &targets[v].colour));
    DesignMetrics {
        metrics,
        soft_metrics,
    }
}
