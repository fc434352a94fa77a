//! Per-phase wall-clock timers of the optimisation loop, for profiling (`bench_design`
//! prints them). Process-wide counters: one `Instant::now()` pair per phase and iteration,
//! which costs nothing next to an iteration (tens of milliseconds), and nothing the
//! optimiser computes depends on them.

use std::sync::atomic::{AtomicU64, Ordering};
use std::time::Instant;

/// The phases of one iteration, in loop order.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Phase {
    /// Logits → occupancy and density, block maxima, the live set.
    Evaluate,
    /// The iteration's views and ray batch.
    Sample,
    /// The forward march of every ray.
    Forward,
    /// Pixel losses and their gradients.
    Losses,
    /// The backward march, filing each point's gradient in its chunk's slab buckets.
    Backward,
    /// Clearing the gradients and the deterministic scatter of the buckets into the grid.
    Scatter,
    /// IVP's interior mask (every `ivp.update_every` iterations) and the Laplacian residual.
    Regularisers,
    /// The fused density sweep (`crate::sweep`): the regularisers' gradient, IVP's penalty,
    /// the chain rule to the logits, Adam on the logits.
    DensityAdam,
    /// Colour TV.
    ColourTv,
    /// Adam on the colours.
    ColourAdam,
    /// PAC during the run.
    Pac,
    /// Mesh step: the plinth that rests the design on the table.
    MeshRest,
    /// Mesh step: separate parts joined by struts or dropped, legs added (`mesh/join.rs`,
    /// `mesh/legs.rs`).
    MeshParts,
    /// Mesh step: the extraction level's fit (cavities, iso-surfaces, smoothing, silhouettes
    /// per level tried; `mesh/fit.rs`).
    MeshFit,
    /// Mesh step: the colour bake and the colours from the views.
    MeshColour,
    /// Mesh step: validation, statistics and decimation.
    MeshCheck,
    /// Mesh step: the printed mesh's silhouettes over the viewing range.
    MeshRange,
}

const PHASES: [Phase; 11] = [
    Phase::Evaluate,
    Phase::Sample,
    Phase::Forward,
    Phase::Losses,
    Phase::Backward,
    Phase::Scatter,
    Phase::Regularisers,
    Phase::DensityAdam,
    Phase::ColourTv,
    Phase::ColourAdam,
    Phase::Pac,
];

/// The mesh step's parts, in order.
const MESH_PHASES: [Phase; 6] = [
    Phase::MeshRest,
    Phase::MeshParts,
    Phase::MeshFit,
    Phase::MeshColour,
    Phase::MeshCheck,
    Phase::MeshRange,
];

static NANOS: [AtomicU64; 17] = [const { AtomicU64::new(0) }; 17];
/// The live set's share of the grid summed over iterations (parts per million), the
/// iterations counted, and the ray points the forward march recorded (the non-empty ones,
/// each an 8-corner gather).
static LIVE: [AtomicU64; 3] = [const { AtomicU64::new(0) }; 3];

impl Phase {
    pub fn name(self) -> &'static str {
        match self {
            Phase::Evaluate => "evaluate + blocks + live set",
            Phase::Sample => "views + ray batch",
            Phase::Forward => "forward march",
            Phase::Losses => "pixel losses",
            Phase::Backward => "backward march (filing)",
            Phase::Scatter => "clear + scatter",
            Phase::Regularisers => "IVP interior + residual",
            Phase::DensityAdam => "density sweep (reg., IVP, Adam)",
            Phase::ColourTv => "colour TV",
            Phase::ColourAdam => "colour Adam",
            Phase::Pac => "PAC",
            Phase::MeshRest => "rest on the table (plinth)",
            Phase::MeshParts => "parts joined or dropped, legs",
            Phase::MeshFit => "iso-level fit (marching, smoothing, IoU)",
            Phase::MeshColour => "colour bake + colours from views",
            Phase::MeshCheck => "validate, statistics, decimation",
            Phase::MeshRange => "silhouettes over the viewing range",
        }
    }
}

/// Adds the time since `since` to `phase`; returns now, the start of the next phase.
#[inline]
pub fn lap(phase: Phase, since: Instant) -> Instant {
    let now = Instant::now();
    NANOS[phase as usize].fetch_add((now - since).as_nanos() as u64, Ordering::Relaxed);
    now
}

/// Records one iteration's live-set size (`voxels` of `len`), in parts per million.
pub fn record_live(voxels: usize, len: usize) {
    LIVE[0].fetch_add(
        (voxels as u64 * 1_000_000) / len.max(1) as u64,
        Ordering::Relaxed,
    );
    LIVE[1].fetch_add(1, Ordering::Relaxed);
}

/// Records the ray points one forward march recorded.
pub fn record_points(points: usize) {
    LIVE[2].fetch_add(points as u64, Ordering::Relaxed);
}

/// What the counters hold.
pub struct PhaseReport {
    /// Seconds per phase, in loop order.
    pub seconds: Vec<(&'static str, f64)>,
    /// Seconds per part of the mesh step, in order.
    pub mesh_seconds: Vec<(&'static str, f64)>,
    /// Mean live share of the grid per iteration.
    pub live_share: f64,
    /// Mean recorded (non-empty) ray points per iteration.
    pub points: f64,
}

/// The counters since the process started (or the last [`reset`]).
pub fn report() -> PhaseReport {
    let secs = |list: &[Phase]| {
        list.iter()
            .map(|&p| {
                (
                    p.name(),
                    NANOS[p as usize].load(Ordering::Relaxed) as f64 * 1e-9,
                )
            })
            .collect()
    };
    let (seconds, mesh_seconds) = (secs(&PHASES), secs(&MESH_PHASES));
    let iters = LIVE[1].load(Ordering::Relaxed).max(1) as f64;
    PhaseReport {
        seconds,
        mesh_seconds,
        live_share: LIVE[0].load(Ordering::Relaxed) as f64 * 1e-6 / iters,
        points: LIVE[2].load(Ordering::Relaxed) as f64 / iters,
    }
}

/// Zeroes every counter.
pub fn reset() {
    for a in NANOS.iter().chain(LIVE.iter()) {
        a.store(0, Ordering::Relaxed);
    }
}
