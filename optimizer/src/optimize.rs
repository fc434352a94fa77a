//! The optimisation loop: each iteration samples a viewer angle in the scene's range, a
//! stratified batch of rays in both views, renders them, evaluates the pixel losses, back-
//! propagates into the grid, adds the grid regularisers and IVP, and takes an Adam step on the
//! parameters SCD's stage lets move; PAC prunes components on its schedule. Every random
//! choice derives from (seed, iteration), so a run resumed from a checkpoint continues exactly
//! as an uninterrupted one, and the result does not depend on the thread count.

use crate::adam::Adam;
use crate::config::DesignConfig;
use crate::error::DesignError;
use crate::field::{BlockGrid, DesignField};
use crate::gradients::{GradBuckets, PointGrad};
use crate::grid::GridGeometry;
use crate::ivp::{interior_mask, ivp_loss};
use crate::live::LiveSet;
use crate::losses::{pixel_losses, LossTerms, PixelGrad, PixelLossWeights};
use crate::pac::{pac, PacReport, PacScoring};
use crate::pwa::ViewTargets;
use crate::ray_sampler::{design_views, sample_batch, DesignView, RayBatch};
use crate::raymarcher::{backward, forward, MarchSettings, Pixel, Point, Volume};
use crate::regularisers::{colour_tv, density_regularisers, RegWeights};
use crate::schedule::{
    density_params, learning_rate, outside_weight, progress, smoothness_decay, sparsity_ramp,
    stage_plan,
};
use indicatif::ProgressBar;
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rayon::prelude::*;
use scenes::{Scene, ViewerAngle};
use serde::{Deserialize, Serialize};

/// Rays per backward chunk: the unit of parallel work and of the deterministic summation.
const CHUNK_RAYS: usize = 128;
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
        let v = &self.scene.viewer;
        let mut rng = ChaCha8Rng::seed_from_u64(
            self.cfg.seed ^ 0xA5A5_0000_0000 ^ (it as u64).wrapping_mul(0xD1B5_4A32_D192_ED03),
        );
        let spread = self.cfg.render.angle_spread;
        let draw = |r: [f32; 2], u: f32| 0.5 * (r[0] + r[1]) + (u - 0.5) * spread * (r[1] - r[0]);
        let e = draw(v.elevation, rng.random::<f32>());
        let a = draw(v.azimuth, rng.random::<f32>());
        ViewerAngle::new(it, e, a)
    }

    pub fn centre_views(&self, width: u32, height: u32) -> [DesignView; 2] {
        let a = scenes::angles::centre_angle(&self.scene.viewer);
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

/// One chunk's forward results: every ray's recorded points (ray `k` ends at `ends[k]`)
/// and pixel.
#[derive(Default)]
struct ChunkRecord {
    points: Vec<Point>,
    ends: Vec<u32>,
    pixels: Vec<Pixel>,
}

/// Buffers reused by every iteration.
#[derive(Default)]
struct Workspace {
    records: Vec<ChunkRecord>,
    occ: Vec<f32>,
    dens: Vec<f32>,
    blocks: BlockGrid,
    batch: RayBatch,
    pixels: Vec<Pixel>,
    pgrads: Vec<PixelGrad>,
    chunks: Vec<(usize, usize, usize)>,
    buckets: GradBuckets,
    grad: Vec<f32>,
    grad_occ: Vec<f32>,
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
    mut checkpoint: F,
) -> Result<bool, DesignError>
where
    F: FnMut(&OptimState) -> Result<(), DesignError>,
{
    let cfg = problem.cfg;
    let geom = problem.geom;
    let len = geom.len();
    let fields = state.field.colours.len();
    let mut ws = Workspace {
        buckets: GradBuckets::new(geom.n),
        grad: vec![0.0; len],
        grad_occ: vec![0.0; len],
        grad_colour: vec![vec![[0.0; 3]; len]; fields],
        frozen: state.field.region.iter().map(|&r| !r).collect(),
        ..Default::default()
    };
    let settings = problem.settings();
    let first = state.next_iter;
    for it in first..cfg.iters {
        // Loss values are summed on logged iterations only (the gradients need no sums).
        let logged = it.is_multiple_of(cfg.output.log_every) || it + 1 == cfg.iters;
        let terms = iteration(problem, state, &mut ws, it, &settings, logged);
        let p = density_params(cfg, it);
        let plan = stage_plan(cfg, it);
        if logged {
            let a = problem.angle(it);
            state.log.push(LogEntry {
                iter: it,
                stage: plan.stage.name().into(),
                total: terms.total(),
                terms,
                lr: learning_rate(cfg, it),
                t1: p.t1,
                t2: p.t2,
                b: p.b,
                elevation_deg: a.elevation_deg,
                azimuth_deg: a.azimuth_deg,
            });
        }
        if cfg.pac.enabled
            && progress(it, cfg.iters) >= cfg.pac.start
            && (it + 1).is_multiple_of(cfg.pac.every)
        {
            let p = density_params(cfg, it + 1);
            state.field.evaluate(p, &mut ws.occ, &mut ws.dens);
            let threshold = cfg.pac.min_threshold.max(cfg.pac.t2_factor * p.t2);
            let report = run_pac(problem, &mut state.field, &ws.dens, threshold, &ws.dens, it);
            state.pac.push(report);
        }
        state.next_iter = it + 1;
        bar.set_position(state.next_iter as u64);
        if logged {
            bar.set_message(format!("{} loss {:.4}", plan.stage.name(), terms.total()));
        }
        let done_here = state.next_iter - first;
        let stop = cfg.output.stop_after > 0
            && done_here >= cfg.output.stop_after
            && state.next_iter < cfg.iters;
        let scheduled = cfg.output.checkpoint_every > 0
            && state.next_iter.is_multiple_of(cfg.output.checkpoint_every)
            && state.next_iter < cfg.iters;
        if stop || scheduled {
            checkpoint(state)?;
        }
        if stop {
            return Ok(false);
        }
    }
    Ok(true)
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
        it,
        problem.cfg.render.block_size,
    )
}

fn iteration(
    problem: &Problem,
    state: &mut OptimState,
    ws: &mut Workspace,
    it: usize,
    settings: &MarchSettings,
    logged: bool,
) -> LossTerms {
    let cfg = problem.cfg;
    let geom = problem.geom;
    let p = density_params(cfg, it);
    let plan = stage_plan(cfg, it);
    let lr = learning_rate(cfg, it);
    let field = &mut state.field;
    field.evaluate(p, &mut ws.occ, &mut ws.dens);
    ws.blocks.build(&geom, &ws.dens, cfg.render.block_size);
    ws.live.build(geom.n, &ws.blocks, cfg.render.skip_density);

    let angle = problem.angle(it);
    let views = design_views(problem.scene, &angle, problem.width, problem.height);
    sample_batch(
        &views,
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

    // Forward, in fixed chunks of rays, recording each ray's points for the backward pass.
    let batch = &ws.batch;
    ws.chunks.clear();
    for v in 0..2 {
        let (s, e) = batch.ranges[v];
        let mut a = s;
        while a < e {
            let b = (a + CHUNK_RAYS).min(e);
            ws.chunks.push((v, a, b));
            a = b;
        }
    }
    let nchunks = ws.chunks.len();
    if ws.records.len() < nchunks {
        ws.records.resize_with(nchunks, ChunkRecord::default);
    }
    ws.records[..nchunks]
        .par_iter_mut()
        .zip(ws.chunks.par_iter())
        .for_each(|(rec, &(v, s, e))| {
            rec.points.clear();
            rec.ends.clear();
            rec.pixels.clear();
            for r in s..e {
                let px = forward(&vols[v], &batch.points[r], settings, Some(&mut rec.points));
                rec.pixels.push(px);
                rec.ends.push(rec.points.len() as u32);
            }
        });
    ws.pixels.clear();
    for rec in &ws.records[..nchunks] {
        ws.pixels.extend_from_slice(&rec.pixels);
    }

    // Pixel losses per view.
    let mut terms = LossTerms::default();
    ws.pgrads.resize(batch.len(), PixelGrad::default());
    let w = PixelLossWeights {
        shape: plan.shape_weight,
        colour: plan.colour_weight,
        outside: outside_weight(cfg, it),
    };
    for v in 0..2 {
        let (s, e) = batch.ranges[v];
        pixel_losses(
            &problem.targets[v],
            &batch.pixel[s..e],
            &ws.pixels[s..e],
            &cfg.shape_loss,
            &cfg.colour_loss,
            w,
            &mut terms,
            &mut ws.pgrads[s..e],
        );
    }

    // Backward into per-chunk, per-slab buckets; then the deterministic scatter.
    ws.buckets.prepare(nchunks);
    let slab_z = ws.buckets.slab_z();
    let n = geom.n;
    let dual = field.colours.len() > 1;
    let pgrads = &ws.pgrads;
    ws.buckets.chunks[..nchunks]
        .par_iter_mut()
        .zip(ws.records[..nchunks].par_iter())
        .zip(ws.chunks.par_iter())
        .for_each(|((bucket, rec), &(v, s, e))| {
            let field_id = if dual { v as u8 } else { 0 };
            let mut start = 0usize;
            for (k, r) in (s..e).enumerate() {
                let end = rec.ends[k] as usize;
                let g = pgrads[r];
                if g.alpha != 0.0 || g.colour != [0.0; 3] {
                    backward(&rec.points[start..end], g.alpha, g.colour, |pos, gd, gc| {
                        GradBuckets::file(
                            slab_z,
                            n,
                            bucket,
                            PointGrad {
                                pos,
                                density: gd,
                                colour: gc,
                                field: field_id,
                            },
                        )
                    });
                }
                start = end;
            }
        });
    // Points lie in live blocks only, so only live runs need clearing.
    let live = &ws.live;
    clear_live(&mut ws.grad, n, live);
    if plan.move_colour {
        for f in &mut ws.grad_colour {
            clear_live(f, n, live);
        }
    }
    ws.buckets.scatter(
        &geom,
        nchunks,
        &mut ws.grad,
        &mut ws.grad_colour,
        plan.move_colour,
    );

    if plan.move_density {
        clear_live(&mut ws.grad_occ, n, live);
        if cfg.ivp.enabled
            && (it.is_multiple_of(cfg.ivp.update_every) || ws.interior.len() != geom.len())
        {
            interior_mask(&geom, &ws.occ, &cfg.ivp, &mut ws.interior);
            ws.interior_count = ws.interior.iter().filter(|&&b| b).count();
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
        let rv = density_regularisers(
            &geom,
            &ws.occ,
            interior,
            rw,
            live,
            &mut ws.residual,
            &mut ws.grad_occ,
            logged,
        );
        terms.laplacian = rv.laplacian;
        terms.tv = rv.tv;
        terms.sparsity = rv.sparsity;
        terms.binarisation = rv.binarisation;
        if cfg.ivp.enabled {
            terms.ivp = ivp_loss(
                n,
                &ws.occ,
                &ws.interior,
                ws.interior_count,
                &cfg.ivp,
                live,
                &mut ws.grad_occ,
            );
        }
        // Chain rule to the logits: ρ = clip(o·t2), o = sigmoid(t1·l − b).
        let (t1, t2) = (p.t1, p.t2);
        let occ = &ws.occ;
        let grad_occ = &ws.grad_occ;
        ws.grad.par_chunks_mut(n).enumerate().for_each(|(row, g)| {
            for &(x0, x1) in live.runs(row % n, row / n) {
                for x in x0 as usize..x1 as usize {
                    let i = row * n + x;
                    let o = occ[i];
                    let through_density = if o * t2 < 1.0 { g[x] * t2 } else { 0.0 };
                    g[x] = (through_density + grad_occ[i]) * t1 * o * (1.0 - o);
                }
            }
        });
        state.adam_logits.step_live(
            &cfg.adam,
            lr,
            &mut field.logits,
            &ws.grad,
            1,
            live,
            Some(&ws.frozen),
            (-LOGIT_BOUND, LOGIT_BOUND),
        );
    }
    if plan.move_colour {
        let lr_c = lr * cfg.adam.colour_lr_factor * plan.colour_lr_factor;
        for (f, colour) in field.colours.iter_mut().enumerate() {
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
        }
    }
    terms
}

/// Zeroes the live runs of a per-voxel array.
fn clear_live<T: Copy + Default + Send>(a: &mut [T], n: usize, live: &LiveSet) {
    a.par_chunks_mut(n).enumerate().for_each(|(row, r)| {
        for &(x0, x1) in live.runs(row % n, row / n) {
            r[x0 as usize..x1 as usize].fill(T::default());
        }
    });
}
