//! The optimisation loop: each iteration samples a viewer angle in the scene's range, a
//! stratified batch of rays in both views, renders them, evaluates the pixel losses, back-
//! propagates into the grid, adds the grid regularisers and IVP, and takes an Adam step on the
//! parameters SCD's stage lets move; PAC prunes components on its schedule. Every random
//! choice derives from (seed, iteration), so a run resumed from a checkpoint continues exactly
//! as an uninterrupted one, and the result does not depend on the thread count.

use crate::adam::Adam;
use crate::config::DesignConfig;
use crate::error::DesignError;
use crate::field::{BlockGrid, DensityParams, DesignField};
use crate::grid::GridGeometry;
use crate::live::LiveSet;
use crate::losses::{
    colour_tv, laplacian_residuals, pixel_losses, robust_weights, DensityRegulariser, LossTerms,
    PixelGrad, PixelLossWeights, RegValues, RegWeights,
};
use crate::phases::{self, Phase};
use crate::render::{
    design_views, sample_batch_angles, DesignView, MarchSettings, RayBatch, Volume, VolumeRenderer,
};
use crate::schedule::{
    density_params, learning_rate, outside_weight, progress, smoothness_decay, sparsity_ramp,
    stage_plan,
};
use crate::stabilisers::{
    interior_mask, pac, IvpPenalty, PacReport, PacScoring, Stage, StagePlan, ViewTargets,
};
use crate::sweep::{density_sweep, LogitState, SweepInputs};
use indicatif::ProgressBar;
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rayon::prelude::*;
use scenes::{Scene, ViewerAngle};
use serde::{Deserialize, Serialize};

/// Timed checkpoints keep at least this many times their own write time apart (at most
/// about 5% of the run spent writing them).
const CHECKPOINT_SHARE_INVERSE: f64 = 20.0;

/// Logits are kept in this range (occupancy saturates long before).
const LOGIT_BOUND: f32 = 30.0;

/// Everything fixed during one design.
pub struct Problem<'a> {
    /// The scene, with the design projection applied.
    pub scene: &'a Scene,
    /// The effective configuration.
    pub cfg: &'a DesignConfig,
    pub geom: GridGeometry,
    pub width: u32,
    pub height: u32,
    /// Direct and mirror targets at the design resolution.
    pub targets: [ViewTargets; 2],
    /// The same at PAC's scoring resolution.
    pub score_targets: [ViewTargets; 2],
    /// Distance between points along a ray, metres.
    pub spacing: f32,
}

impl Problem<'_> {
    pub fn settings(&self) -> MarchSettings {
        MarchSettings {
            termination: self.cfg.render.termination_transmittance,
            skip: self.cfg.render.skip_density,
        }
    }

    /// The viewer angle of iteration `it`: uniform over the share `render.angle_spread` of
    /// the scene's ranges around their centre.
    pub fn angle(&self, it: usize) -> ViewerAngle {
        self.angle_of(it, 0)
    }

    /// The `k`-th of iteration `it`'s `render.angles_per_iteration` angles (`k = 0` is
    /// [`Problem::angle`]).
    pub fn angle_of(&self, it: usize, k: usize) -> ViewerAngle {
        let v = &self.scene.viewer;
        let mut rng = ChaCha8Rng::seed_from_u64(
            self.cfg.seed
                ^ 0xA5A5_0000_0000
                ^ (it as u64).wrapping_mul(0xD1B5_4A32_D192_ED03)
                ^ (k as u64).wrapping_mul(0x8CB9_2BA7_2F3D_8DD7),
        );
        let spread = self.cfg.render.angle_spread;
        let draw = |r: [f32; 2], u: f32| 0.5 * (r[0] + r[1]) + (u - 0.5) * spread * (r[1] - r[0]);
        let e = draw(v.elevation, rng.random::<f32>());
        let a = draw(v.azimuth, rng.random::<f32>());
        ViewerAngle::new(it, e, a)
    }

    pub fn centre_views(&self, width: u32, height: u32) -> [DesignView; 2] {
        let a = scenes::centre_angle(&self.scene.viewer);
        design_views(self.scene, &a, width, height)
    }
}

/// One line of the loss log.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct LogEntry {
    pub iter: usize,
    pub stage: String,
    pub total: f32,
    #[serde(flatten)]
    pub terms: LossTerms,
    pub lr: f32,
    pub t1: f32,
    pub t2: f32,
    pub b: f32,
    pub elevation_deg: f32,
    pub azimuth_deg: f32,
}

/// The optimiser's state: what a checkpoint holds.
#[derive(Debug, Clone, PartialEq)]
pub struct OptimState {
    pub field: DesignField,
    pub adam_logits: Adam,
    pub adam_colours: Vec<Adam>,
    /// The next iteration to run.
    pub next_iter: usize,
    pub log: Vec<LogEntry>,
    pub pac: Vec<PacReport>,
}

impl OptimState {
    pub fn new(field: DesignField) -> OptimState {
        let len = field.geom.len();
        OptimState {
            adam_logits: Adam::new(len),
            adam_colours: (0..field.colours.len())
                .map(|_| Adam::new(3 * len))
                .collect(),
            field,
            next_iter: 0,
            log: Vec::new(),
            pac: Vec::new(),
        }
    }
}

/// Buffers reused by every iteration.
#[derive(Default)]
struct Workspace {
    occ: Vec<f32>,
    dens: Vec<f32>,
    blocks: BlockGrid,
    batch: RayBatch,
    /// The iteration's design views, one pair per angle.
    views: Vec<[DesignView; 2]>,
    /// The robust objective's weight of each angle.
    angle_weight: Vec<f32>,
    renderer: VolumeRenderer,
    pgrads: Vec<PixelGrad>,
    grad: Vec<f32>,
    grad_colour: Vec<Vec<[f32; 3]>>,
    interior: Vec<bool>,
    interior_count: usize,
    live: LiveSet,
    residual: Vec<f32>,
    frozen: Vec<bool>,
}

/// Runs iterations from `state.next_iter`; returns `true` when the run is complete and
/// `false` when it stopped early (`output.stop_after`). `checkpoint` is called on the
/// checkpoint schedule and when stopping early.
pub fn optimise<F>(
    problem: &Problem,
    state: &mut OptimState,
    bar: &ProgressBar,
    checkpoint: F,
) -> Result<bool, DesignError>
where
    F: FnMut(&OptimState) -> Result<(), DesignError>,
{
    let started_at = state.next_iter;
    optimise_until(
        problem,
        state,
        problem.cfg.iters,
        started_at,
        bar,
        checkpoint,
    )
}

/// As [`optimise`], but stops before iteration `end` (≤ `iters`; the schedule still spans
/// all `iters`): the coarse stage of a coarse-to-fine run ends so. `output.stop_after`
/// counts the iterations since `started_at` (where this session began). Returns `true`
/// when `end` was reached.
pub fn optimise_until<F>(
    problem: &Problem,
    state: &mut OptimState,
    end: usize,
    started_at: usize,
    bar: &ProgressBar,
    mut checkpoint: F,
) -> Result<bool, DesignError>
where
    F: FnMut(&OptimState) -> Result<(), DesignError>,
{
    let cfg = problem.cfg;
    let end = end.min(cfg.iters);
    let geom = problem.geom;
    let len = geom.len();
    let fields = state.field.colours.len();
    let mut ws = Workspace {
        renderer: VolumeRenderer::new(geom.n),
        grad: vec![0.0; len],
        grad_colour: vec![vec![[0.0; 3]; len]; fields],
        frozen: state.field.region.iter().map(|&r| !r).collect(),
        ..Default::default()
    };
    let settings = problem.settings();
    let first = state.next_iter;
    let mut last_checkpoint = std::time::Instant::now();
    // How long the last checkpoint took to write: the timed interval is at least
    // `CHECKPOINT_SHARE_INVERSE` times that, so a large grid (805 MB at 256³) does not spend
    // a fifth of its run writing checkpoints.
    let mut last_write_s = 0.0f64;
    for it in first..end {
        // Loss values are summed on logged iterations only (the gradients need no sums).
        let logged = it.is_multiple_of(cfg.output.log_every) || it + 1 == cfg.iters;
        let terms = iteration(problem, state, &mut ws, it, &settings, logged);
        let stage = stage_plan(cfg, it).stage;
        if logged {
            state.log.push(log_entry(problem, it, terms));
        }
        if pac_due(cfg, it) {
            let t0 = std::time::Instant::now();
            scheduled_pac(problem, state, &mut ws, it);
            phases::lap(Phase::Pac, t0);
        }
        state.next_iter = it + 1;
        bar.set_position(state.next_iter as u64);
        if logged {
            bar.set_message(format!("{} loss {:.4}", stage.name(), terms.total()));
        }
        let done_here = state.next_iter - started_at;
        let stop = cfg.output.stop_after > 0
            && done_here >= cfg.output.stop_after
            && state.next_iter < cfg.iters;
        let scheduled = cfg.output.checkpoint_every > 0
            && state.next_iter.is_multiple_of(cfg.output.checkpoint_every)
            && state.next_iter < cfg.iters;
        let timed = cfg.output.checkpoint_every_s > 0.0
            && last_checkpoint.elapsed().as_secs_f64()
                >= cfg
                    .output
                    .checkpoint_every_s
                    .max(CHECKPOINT_SHARE_INVERSE * last_write_s)
            && state.next_iter < cfg.iters;
        if stop || scheduled || timed {
            let started = std::time::Instant::now();
            checkpoint(state)?;
            last_write_s = started.elapsed().as_secs_f64();
            last_checkpoint = std::time::Instant::now();
        }
        if stop {
            return Ok(false);
        }
    }
    Ok(true)
}

/// Where the run ends: `cfg.iters`, or the first iteration of SCD's colour-only stage when
/// `[schedule] skip_unused_colour_stage` applies: the printed colours come from the pictures
/// (`[mesh] colour_from_views` and `colour_fill_unseen`), so the only thing that stage moves,
/// the field's colours, is not printed. `fine_from` is where the design grid's iterations
/// begin (the coarse stage's end, or 0): a colour stage starting earlier is kept, so the
/// skipped iterations' PAC passes run on the grid they were scheduled on.
pub fn run_end(cfg: &DesignConfig, fine_from: usize) -> usize {
    let s = &cfg.schedule;
    if !(s.skip_unused_colour_stage && cfg.mesh.colour_from_views && cfg.mesh.colour_fill_unseen) {
        return cfg.iters;
    }
    // The stages are in order (shape, joint, colour), so every iteration after the colour
    // stage's first is in it too.
    match (0..cfg.iters).find(|&it| stage_plan(cfg, it).stage == Stage::Colour) {
        Some(start) if start >= fine_from => start,
        _ => cfg.iters,
    }
}

/// Completes a run that stopped at [`run_end`] before `cfg.iters`: the skipped iterations
/// would move only the field's colours (the density is frozen in SCD's colour stage), so the
/// density after them is what their scheduled PAC passes leave, and those run here in order.
/// The colours stay as the last iteration run left them.
pub fn skip_to_end(problem: &Problem, state: &mut OptimState) {
    let cfg = problem.cfg;
    let mut ws = Workspace::default();
    for it in state.next_iter..cfg.iters {
        debug_assert!(
            !stage_plan(cfg, it).move_density,
            "only a density-frozen stage is skipped"
        );
        if pac_due(cfg, it) {
            let t0 = std::time::Instant::now();
            scheduled_pac(problem, state, &mut ws, it);
            phases::lap(Phase::Pac, t0);
        }
    }
    state.next_iter = state.next_iter.max(cfg.iters);
}

/// The loss log's line for iteration `it`.
fn log_entry(problem: &Problem, it: usize, terms: LossTerms) -> LogEntry {
    let cfg = problem.cfg;
    let p = density_params(cfg, it);
    let a = problem.angle(it);
    LogEntry {
        iter: it,
        stage: stage_plan(cfg, it).stage.name().into(),
        total: terms.total(),
        terms,
        lr: learning_rate(cfg, it),
        t1: p.t1,
        t2: p.t2,
        b: p.b,
        elevation_deg: a.elevation_deg,
        azimuth_deg: a.azimuth_deg,
    }
}

/// Whether PAC prunes after iteration `it`: every `pac.every` iterations from `pac.start`.
fn pac_due(cfg: &DesignConfig, it: usize) -> bool {
    cfg.pac.enabled
        && progress(it, cfg.iters) >= cfg.pac.start
        && (it + 1).is_multiple_of(cfg.pac.every)
}

/// PAC during the run, on the density the next iteration would see.
fn scheduled_pac(problem: &Problem, state: &mut OptimState, ws: &mut Workspace, it: usize) {
    let cfg = problem.cfg;
    let p = density_params(cfg, it + 1);
    state.field.evaluate(p, &mut ws.occ, &mut ws.dens);
    let threshold = cfg.pac.min_threshold.max(cfg.pac.t2_factor * p.t2);
    let report = run_pac(problem, &mut state.field, &ws.dens, threshold, &ws.dens, it);
    state.pac.push(report);
}

/// PAC on `value > threshold`, scored at the centre angle at PAC's resolution.
pub fn run_pac(
    problem: &Problem,
    field: &mut DesignField,
    value: &[f32],
    threshold: f32,
    density: &[f32],
    it: usize,
) -> PacReport {
    let st = &problem.score_targets;
    let scoring = PacScoring {
        views: problem.centre_views(st[0].width, st[0].height),
        targets: [&st[0], &st[1]],
        spacing: problem.spacing,
        settings: problem.settings(),
    };
    pac(
        field,
        value,
        threshold,
        density,
        &scoring,
        &problem.cfg.pac,
        problem.cfg.pac.size_limits(problem.cfg.mesh.single_part).0,
        it,
        problem.cfg.render.block_size,
    )
}

/// One iteration: evaluate the field, render a batch and back-propagate its pixel losses,
/// then step the parameters SCD's stage lets move.
fn iteration(
    problem: &Problem,
    state: &mut OptimState,
    ws: &mut Workspace,
    it: usize,
    settings: &MarchSettings,
    logged: bool,
) -> LossTerms {
    let cfg = problem.cfg;
    let p = density_params(cfg, it);
    let plan = stage_plan(cfg, it);
    let lr = learning_rate(cfg, it);
    let t0 = std::time::Instant::now();
    evaluate_field(problem, &state.field, ws, p);
    phases::lap(Phase::Evaluate, t0);
    phases::record_live(ws.live.voxels(), problem.geom.len());
    let mut terms = render_and_backpropagate(problem, &state.field, ws, it, settings, &plan);
    if plan.move_density {
        density_step(problem, state, ws, it, p, lr, logged, &mut terms);
    }
    if plan.move_colour {
        colour_step(problem, state, ws, lr, &plan, logged, &mut terms);
    }
    terms
}

/// Occupancy and density at this iteration's mapping, the skipping blocks and the live set.
fn evaluate_field(problem: &Problem, field: &DesignField, ws: &mut Workspace, p: DensityParams) {
    let (cfg, geom) = (problem.cfg, problem.geom);
    field.evaluate_with_blocks(
        p,
        &mut ws.occ,
        &mut ws.dens,
        &mut ws.blocks,
        cfg.render.block_size,
    );
    ws.live.build(geom.n, &ws.blocks, cfg.render.skip_density);
}

/// Samples this iteration's angle and rays, renders them, evaluates the pixel losses and
/// sums their gradients into `ws.grad` (density) and `ws.grad_colour`.
fn render_and_backpropagate(
    problem: &Problem,
    field: &DesignField,
    ws: &mut Workspace,
    it: usize,
    settings: &MarchSettings,
    plan: &StagePlan,
) -> LossTerms {
    let cfg = problem.cfg;
    let geom = problem.geom;
    let t0 = std::time::Instant::now();
    let angles = cfg.render.angles_per_iteration.max(1);
    ws.views.clear();
    ws.views.extend((0..angles).map(|k| {
        let angle = problem.angle_of(it, k);
        design_views(problem.scene, &angle, problem.width, problem.height)
    }));
    sample_batch_angles(
        &ws.views,
        &geom,
        problem.spacing,
        cfg.render.rays_per_view,
        cfg.render.jitter,
        cfg.seed,
        it,
        &mut ws.batch,
    );
    let need_colour = plan.colour_weight > 0.0;
    let vols: [Volume; 2] = [0, 1].map(|v| Volume {
        geom: &geom,
        density: &ws.dens,
        colour: need_colour.then(|| field.colour_for_view(v)),
        blocks: &ws.blocks,
    });
    let batch = &ws.batch;
    let t0 = phases::lap(Phase::Sample, t0);
    // The colour loss reads only the pixels inside each view's target.
    let masks = need_colour.then(|| [0, 1].map(|v| problem.targets[v].mask.as_slice()));
    let pixels = ws.renderer.forward(&vols, batch, settings, masks);
    let t0 = phases::lap(Phase::Forward, t0);

    // Pixel losses per view and angle, each angle weighted by the robust objective.
    let mut terms = LossTerms::default();
    ws.pgrads.resize(batch.len(), PixelGrad::default());
    let w = PixelLossWeights {
        shape: plan.shape_weight,
        colour: plan.colour_weight,
        outside: outside_weight(cfg, it),
    };
    angle_weights(
        problem,
        batch,
        pixels,
        cfg.render.robust_share,
        &mut ws.angle_weight,
    );
    for v in 0..2 {
        for (k, &(s, e)) in batch.groups[v].iter().enumerate() {
            // Each angle's losses are means over its rays; dividing by the number of angles
            // keeps the total the mean over angles (as one angle's with K = 1).
            let scale = ws.angle_weight[k] / angles as f32;
            let wk = PixelLossWeights {
                shape: w.shape * scale,
                colour: w.colour * scale,
                outside: w.outside,
            };
            pixel_losses(
                &problem.targets[v],
                &batch.pixel[s..e],
                &pixels[s..e],
                &cfg.shape_loss,
                &cfg.colour_loss,
                wk,
                &mut terms,
                &mut ws.pgrads[s..e],
            );
        }
    }

    let n = geom.n;
    let t0 = phases::lap(Phase::Losses, t0);
    ws.renderer.backward(n, &ws.pgrads, field.colours.len() > 1);
    let t0 = phases::lap(Phase::Backward, t0);
    // Points lie in live blocks only, so only live runs need clearing.
    let live = &ws.live;
    // The colour stage moves no density, so its density gradient is neither cleared nor
    // summed (nothing reads it).
    if plan.move_density {
        clear_live(&mut ws.grad, n, live);
    }
    if plan.move_colour {
        for f in &mut ws.grad_colour {
            clear_live(f, n, live);
        }
    }
    ws.renderer.scatter(
        &geom,
        &mut ws.grad,
        &mut ws.grad_colour,
        plan.move_density,
        plan.move_colour,
    );
    phases::lap(Phase::Scatter, t0);
    terms
}

/// The robust objective's weight of each of the batch's angles (see
/// `RenderConfig::robust_share`): 1 each when `robust_share` is 0 or there is one angle.
fn angle_weights(
    problem: &Problem,
    batch: &RayBatch,
    pixels: &[crate::render::Pixel],
    robust_share: f32,
    out: &mut Vec<f32>,
) {
    let k = batch.groups[0].len();
    if k < 2 || robust_share == 0.0 {
        out.clear();
        out.resize(k, 1.0);
        return;
    }
    // Soft IoU of each angle, both views pooled.
    let iou: Vec<f32> = (0..k)
        .map(|a| {
            let (mut inter, mut union) = (0.0f32, 0.0f32);
            for v in 0..2 {
                let (s, e) = batch.groups[v][a];
                let mask = &problem.targets[v].mask;
                for r in s..e {
                    let (p, m) = (pixels[r].alpha, mask[batch.pixel[r] as usize]);
                    inter += p * m;
                    union += p + m - p * m;
                }
            }
            inter / union.max(1e-6)
        })
        .collect();
    robust_weights(&iou, robust_share, out);
}

/// The density's step: grid regularisers and IVP on the occupancy, the chain rule to the
/// logits, and Adam on the live, unfrozen logits.
#[allow(clippy::too_many_arguments)]
fn density_step(
    problem: &Problem,
    state: &mut OptimState,
    ws: &mut Workspace,
    it: usize,
    p: DensityParams,
    lr: f32,
    logged: bool,
    terms: &mut LossTerms,
) {
    let cfg = problem.cfg;
    let geom = problem.geom;
    let n = geom.n;
    let t0 = std::time::Instant::now();
    let live = &ws.live;
    if cfg.ivp.enabled
        && (it.is_multiple_of(cfg.ivp.update_every) || ws.interior.len() != geom.len())
    {
        interior_mask(&geom, &ws.occ, &cfg.ivp, &mut ws.interior);
        ws.interior_count = ws.interior.par_iter().filter(|&&b| b).count();
    }
    let interior: &[bool] = if cfg.ivp.enabled { &ws.interior } else { &[] };
    let r = &cfg.regularisers;
    let decay = smoothness_decay(cfg, it);
    let ramp = sparsity_ramp(cfg, it);
    let rw = RegWeights {
        laplacian: r.laplacian * decay,
        tv: r.tv * decay,
        sparsity: r.sparsity * ramp,
        binarisation: r.binarisation * ramp,
        tv_eps: r.tv_eps,
    };
    // The Laplacian's residual over the live set: its neighbours' entries are read by the
    // sweep's gathers, so it is a pass of its own; off the live set it is kept zero (the
    // live runs are cleared again after the sweep, not the whole grid every iteration).
    ws.residual.resize(geom.len(), 0.0);
    if rw.laplacian > 0.0 {
        laplacian_residuals(&geom, &ws.occ, live, &mut ws.residual);
    }
    let t0 = phases::lap(Phase::Regularisers, t0);
    let reg = DensityRegulariser::new(&geom, &ws.occ, interior, rw, &ws.residual);
    let ivp = if cfg.ivp.enabled {
        IvpPenalty::new(&ws.interior, ws.interior_count, &cfg.ivp)
    } else {
        None
    };
    let inputs = SweepInputs {
        n,
        occ: &ws.occ,
        grad_density: &ws.grad,
        params: p,
        reg: &reg,
        ivp,
        adam: state
            .adam_logits
            .begin_step(&cfg.adam, lr, (-LOGIT_BOUND, LOGIT_BOUND)),
        frozen: &ws.frozen,
        live,
    };
    let adam = &mut state.adam_logits;
    let sums = density_sweep(
        &inputs,
        LogitState {
            logits: &mut state.field.logits,
            m: &mut adam.m,
            v: &mut adam.v,
        },
        logged,
    );
    let rv = match sums {
        Some(s) => {
            terms.ivp = s.ivp;
            DensityRegulariser::values(&geom, rw, s.reg)
        }
        None => {
            terms.ivp = f32::NAN;
            RegValues::nan()
        }
    };
    terms.laplacian = rv.laplacian;
    terms.tv = rv.tv;
    terms.sparsity = rv.sparsity;
    terms.binarisation = rv.binarisation;
    if rw.laplacian > 0.0 {
        clear_live(&mut ws.residual, n, live);
    }
    crate::stabilisers::ivp_floor(&mut state.field.logits, interior, p, &cfg.ivp);
    phases::lap(Phase::DensityAdam, t0);
}

/// The colours' step: colour TV, then Adam on the live voxels of every colour field.
fn colour_step(
    problem: &Problem,
    state: &mut OptimState,
    ws: &mut Workspace,
    lr: f32,
    plan: &StagePlan,
    logged: bool,
    terms: &mut LossTerms,
) {
    let cfg = problem.cfg;
    let geom = problem.geom;
    let live = &ws.live;
    let lr_c = lr * cfg.adam.colour_lr_factor * plan.colour_lr_factor;
    for (f, colour) in state.field.colours.iter_mut().enumerate() {
        let t0 = std::time::Instant::now();
        terms.colour_tv += colour_tv(
            &geom,
            &ws.occ,
            cfg.mesh.iso,
            colour,
            cfg.colour_loss.tv * plan.colour_weight,
            cfg.regularisers.tv_eps,
            live,
            &mut ws.grad_colour[f],
            logged,
        );
        let t0 = phases::lap(Phase::ColourTv, t0);
        state.adam_colours[f].step_live(
            &cfg.adam,
            lr_c,
            colour.as_flattened_mut(),
            ws.grad_colour[f].as_flattened(),
            3,
            live,
            None,
            (0.0, 1.0),
        );
        phases::lap(Phase::ColourAdam, t0);
    }
}

/// Zeroes the live runs of a per-voxel array.
fn clear_live<T: Copy + Default + Send>(a: &mut [T], n: usize, live: &LiveSet) {
    a.par_chunks_mut(n).enumerate().for_each(|(row, r)| {
        for &(x0, x1) in live.runs(row % n, row / n) {
            r[x0 as usize..x1 as usize].fill(T::default());
        }
    });
}
