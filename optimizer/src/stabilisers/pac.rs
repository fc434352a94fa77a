//! PAC: projection-alignment component screening (the paper's §PAC). The occupied voxels
//! are split into face-connected (6-connected) components `S_k`; each is rendered alone in
//! both views and scored by its alignment with the target masks,
//! `s_k = min over views of (rendered alpha inside the target / rendered alpha)`: the share
//! of what it shows that the pictures ask for, 1 for a part inside both silhouettes, 0 for a
//! floater outside either one. Components with `s_k < tau` are removed — unless removing
//! them would cost more picture than it cleans (`keep_paying`, on by default; off is the
//! paper's rule as written): a component is also kept when the target pixels it adds to the
//! components kept before it outweigh the background pixels it adds (both summed over the
//! two views). Components are judged in decreasing order of the target area they cover (the
//! main body first); one that adds fewer than `min_gain` target pixels to the kept ones
//! (hidden or redundant) is removed in any case. Finally voxels with fewer than
//! `min_neighbours` occupied 26-neighbours are dropped.
//!
//! Before session 6 the score was `IoU − Out − 0.3·Fill + 0.05·ln(size/largest)` over
//! 26-connected components with the best four kept: a correct stroke of a many-stroke glyph
//! has a small IoU and a large Fill against the whole picture, so it scored below the bar and
//! was removed (the CJK pair 0002 lost SS 0.876 → 0.307, docs/stabilisers.md).

use super::pwa::ViewTargets;
use crate::error::{ConfigError, EVERY_AT_LEAST_ONE};
use crate::field::{BlockGrid, DesignField};
use crate::mesh::{label_components, label_components_with, member_neighbours};
use crate::render::render_alpha_in_box;
use crate::render::DesignView;
use crate::render::{MarchSettings, Volume};
use serde::{Deserialize, Serialize};

/// PAC: projection-alignment component screening.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct PacConfig {
    pub enabled: bool,
    /// Run every this many iterations (100) …
    pub every: usize,
    /// … after this share of the iterations (0.6).
    pub start: f32,
    /// Components are sets of voxels with density > max(min_threshold, t2_factor·T2)
    /// (0.15, 0.3) …
    pub min_threshold: f32,
    pub t2_factor: f32,
    /// … connected through faces (true, the paper) or also through edges and corners.
    pub face_connected: bool,
    /// Components under this share of the grid's voxels are dropped unscored. Unset (the
    /// default): [`SINGLE_PART_MIN_SIZE`] (0.001, the released code's limit) for a one-part
    /// print (`[mesh] single_part`), where a speck would need a strut; 0 when parts are
    /// allowed, so that every component is judged by its alignment, as the paper's PAC
    /// does. A size limit relative to the grid drops small valid strokes (a CJK glyph's dots
    /// are a few hundred voxels at 128³ against 2,097 for 0.1%; docs/stabilisers.md).
    pub min_size: Option<f32>,
    /// The final clean-up at the iso level removes separate solid pieces under this share of
    /// the grid (see [`drop_small_solids`]); unset: as `min_size`.
    pub final_min_size: Option<f32>,
    /// Alignment threshold: components scoring below it are removed unless they pay for
    /// themselves (0.5).
    pub tau: f32,
    /// Also keep a component under `tau` whose unique gain exceeds its unique cost (true);
    /// false is the paper's rule as written, every component under `tau` removed.
    pub keep_paying: bool,
    /// A component whose unique coverage of the targets is under this many pixels (at the
    /// scoring resolution, both views together) is removed (1).
    pub min_gain: f32,
    /// Voxels with fewer occupied 26-neighbours than this are dropped (4).
    pub min_neighbours: usize,
    /// Final PAC before meshing at this occupancy (0.4).
    pub final_threshold: f32,
    /// Removed voxels get this logit (−8: occupancy about 0.0003 at t1 = 1).
    pub removed_logit: f32,
    /// Components are scored at the design resolution divided by this (2).
    pub score_downsample: u32,
}

impl Default for PacConfig {
    fn default() -> Self {
        PacConfig {
            enabled: true,
            every: 100,
            start: 0.6,
            min_threshold: 0.15,
            t2_factor: 0.3,
            face_connected: true,
            min_size: None,
            final_min_size: None,
            tau: 0.5,
            keep_paying: true,
            min_gain: 1.0,
            min_neighbours: 4,
            final_threshold: 0.4,
            removed_logit: -8.0,
            score_downsample: 2,
        }
    }
}

/// The released code's size limit of PAC's components, as a share of the grid's voxels: the
/// default of a one-part print.
pub const SINGLE_PART_MIN_SIZE: f32 = 0.001;

impl PacConfig {
    /// `(min_size, final_min_size)` in force: as set, else [`SINGLE_PART_MIN_SIZE`] for a
    /// one-part print and 0 when parts are allowed.
    pub fn size_limits(&self, single_part: bool) -> (f32, f32) {
        let default = if single_part {
            SINGLE_PART_MIN_SIZE
        } else {
            0.0
        };
        (
            self.min_size.unwrap_or(default),
            self.final_min_size.unwrap_or(default),
        )
    }

    pub fn validate(&self) -> Result<(), ConfigError> {
        ConfigError::finite(&[
            ("pac.start", self.start),
            ("pac.min_threshold", self.min_threshold),
            ("pac.t2_factor", self.t2_factor),
            ("pac.min_size", self.min_size.unwrap_or(0.0)),
            ("pac.final_min_size", self.final_min_size.unwrap_or(0.0)),
            ("pac.tau", self.tau),
            ("pac.min_gain", self.min_gain),
            ("pac.final_threshold", self.final_threshold),
            ("pac.removed_logit", self.removed_logit),
        ])?;
        ConfigError::unit("pac.final_threshold", self.final_threshold)?;
        ConfigError::unit("pac.tau", self.tau)?;
        if self.every == 0 {
            return Err(ConfigError::rule(EVERY_AT_LEAST_ONE));
        }
        if self.score_downsample == 0 {
            return Err(ConfigError::rule(
                "pac.score_downsample: must be at least 1",
            ));
        }
        Ok(())
    }
}

/// The views and targets components are scored against.
pub struct PacScoring<'a> {
    pub views: [DesignView; 2],
    pub targets: [&'a ViewTargets; 2],
    pub spacing: f32,
    pub settings: MarchSettings,
}

#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
pub struct PacReport {
    pub iter: usize,
    pub threshold: f32,
    /// Components above the size limit (scored) and below it (dropped unscored).
    pub scored: usize,
    pub too_small: usize,
    pub kept: usize,
    /// Alignment score of each scored component, best first.
    pub scores: Vec<f32>,
    /// Components kept although their alignment is under `tau`, because the target pixels
    /// only they cover outweigh the background they add.
    #[serde(default)]
    pub kept_for_coverage: usize,
    pub removed_voxels: usize,
    pub isolated_voxels: usize,
}

/// What one component shows, rendered alone, against the targets and the components kept
/// before it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ComponentScore {
    /// `min over views of Σ alpha·mask / Σ alpha` (1 for a view it does not show in).
    pub alignment: f32,
    /// `Σ alpha·mask` over both views: how much of the pictures it covers, alone; components
    /// are judged in decreasing order of it.
    pub coverage: f32,
    /// Target pixels it covers that the components kept before it leave uncovered,
    /// `Σ mask·alpha·T_kept` (both views, `T_kept` their transmittance).
    pub unique_gain: f32,
    /// Background pixels it adds beyond them, `Σ (1 − mask)·alpha·T_kept`.
    pub unique_cost: f32,
    pub keep: bool,
}

/// Screens the components from their renders (`alphas[k][v]`: component k's alpha in view
/// v): in decreasing order of coverage (the main body first), a component stays when it is
/// aligned (`alignment ≥ tau`) or, with `keep_paying`, pays for itself
/// (`unique_gain > unique_cost`), and adds at least `min_gain` target pixels to what the
/// components kept before it cover; the first always stays. Judging against the kept ones
/// only (not all others) keeps one of two overlapping parts rather than dropping both as
/// redundant.
pub fn screen_components(
    alphas: &[[Vec<f32>; 2]],
    targets: [&ViewTargets; 2],
    cfg: &PacConfig,
) -> Vec<ComponentScore> {
    let mut out: Vec<ComponentScore> = alphas
        .iter()
        .map(|a| {
            let mut s = ComponentScore {
                alignment: 1.0,
                coverage: 0.0,
                unique_gain: 0.0,
                unique_cost: 0.0,
                keep: false,
            };
            for v in 0..2 {
                let (mut inside, mut total) = (0.0f64, 0.0f64);
                for (&x, &m) in a[v].iter().zip(&targets[v].mask) {
                    inside += (x * m) as f64;
                    total += x as f64;
                }
                if total > 0.0 {
                    s.alignment = s.alignment.min((inside / total) as f32);
                }
                s.coverage += inside as f32;
            }
            s
        })
        .collect();
    let mut order: Vec<usize> = (0..alphas.len()).collect();
    order.sort_by(|&a, &b| out[b].coverage.total_cmp(&out[a].coverage).then(a.cmp(&b)));
    // Transmittance of the kept components, per view and pixel.
    let mut clear: [Vec<f32>; 2] = [
        vec![1.0; targets[0].mask.len()],
        vec![1.0; targets[1].mask.len()],
    ];
    for (rank, &k) in order.iter().enumerate() {
        let (mut gain, mut cost) = (0.0f64, 0.0f64);
        for v in 0..2 {
            for ((&x, &m), &t) in alphas[k][v].iter().zip(&targets[v].mask).zip(&clear[v]) {
                gain += (m * x * t) as f64;
                cost += ((1.0 - m) * x * t) as f64;
            }
        }
        let s = &mut out[k];
        s.unique_gain = gain as f32;
        s.unique_cost = cost as f32;
        let aligned = s.alignment >= cfg.tau;
        let pays = cfg.keep_paying && s.unique_gain > s.unique_cost;
        s.keep = rank == 0 || ((aligned || pays) && s.unique_gain >= cfg.min_gain);
        if s.keep {
            for v in 0..2 {
                for (t, &x) in clear[v].iter_mut().zip(&alphas[k][v]) {
                    *t *= 1.0 - x;
                }
            }
        }
    }
    out
}

/// Runs PAC on the voxels where `value > threshold`, rendering with `density`; writes
/// `removed_logit` into the logits of every pruned voxel.
#[allow(clippy::too_many_arguments)]
pub fn pac(
    field: &mut DesignField,
    value: &[f32],
    threshold: f32,
    density: &[f32],
    scoring: &PacScoring,
    cfg: &PacConfig,
    min_size: f32,
    iter: usize,
    block_size: usize,
) -> PacReport {
    let geom = field.geom;
    let member: Vec<bool> = value.iter().map(|&v| v > threshold).collect();
    let (labels, sizes) = if cfg.face_connected {
        label_components_with(&geom, &member, false)
    } else {
        label_components(&geom, &member)
    };
    let min_size = ((min_size * geom.len() as f32).ceil() as usize).max(1);
    let members = voxels_by_label(&labels, &sizes);
    let mut scored_labels: Vec<usize> = Vec::new();
    let mut renders: Vec<[Vec<f32>; 2]> = Vec::new();
    let mut too_small = 0;
    // One component at a time in an otherwise empty volume: its voxels are written into
    // `buf` and its blocks raised, it is rendered over its own pixel box, and both are
    // cleared again (a full-grid fill and block build per component cost more than its
    // render).
    let mut buf = vec![0.0f32; geom.len()];
    let mut blocks = BlockGrid::default();
    blocks.clear(geom.n, block_size);
    for (k, &size) in sizes.iter().enumerate().skip(1) {
        if size < min_size {
            too_small += 1;
            continue;
        }
        let voxels = &members[k];
        let (mut lo, mut hi) = ([usize::MAX; 3], [0usize; 3]);
        for &i in voxels {
            let i = i as usize;
            buf[i] = density[i];
            let c = geom.coords(i);
            blocks.include(c, density[i]);
            for a in 0..3 {
                lo[a] = lo[a].min(c[a]);
                hi[a] = hi[a].max(c[a]);
            }
        }
        let vol = Volume {
            geom: &geom,
            density: &buf,
            colour: None,
            blocks: &blocks,
        };
        let alpha = |v: &DesignView| {
            render_alpha_in_box(&vol, v, scoring.spacing, &scoring.settings, lo, hi)
        };
        renders.push([alpha(&scoring.views[0]), alpha(&scoring.views[1])]);
        scored_labels.push(k);
        for &i in voxels {
            buf[i as usize] = 0.0;
            blocks.reset(geom.coords(i as usize));
        }
    }
    let scores = screen_components(&renders, scoring.targets, cfg);
    let rescued = scores
        .iter()
        .filter(|s| s.keep && s.alignment < cfg.tau)
        .count();
    let mut keep = vec![false; sizes.len()];
    if scored_labels.is_empty() && sizes.len() > 1 {
        // Every component is below the size limit: keep the largest rather than nothing.
        let best = (1..sizes.len()).max_by_key(|&k| (sizes[k], std::cmp::Reverse(k)));
        keep[best.unwrap()] = true;
    }
    for (j, &k) in scored_labels.iter().enumerate() {
        keep[k] = scores[j].keep;
    }
    let mut removed = 0;
    for i in 0..geom.len() {
        let l = labels[i] as usize;
        if l != 0 && !keep[l] {
            field.logits[i] = cfg.removed_logit;
            removed += 1;
        }
    }
    let kept_member: Vec<bool> = labels.iter().map(|&l| l != 0 && keep[l as usize]).collect();
    let mut isolated = 0;
    for i in 0..geom.len() {
        if kept_member[i] && member_neighbours(&geom, &kept_member, i) < cfg.min_neighbours {
            field.logits[i] = cfg.removed_logit;
            isolated += 1;
        }
    }
    let mut sorted: Vec<f32> = scores.iter().map(|s| s.alignment).collect();
    sorted.sort_by(|a, b| b.total_cmp(a));
    PacReport {
        iter,
        threshold,
        scored: scored_labels.len(),
        too_small,
        kept: keep.iter().filter(|&&k| k).count(),
        scores: sorted,
        kept_for_coverage: rescued,
        removed_voxels: removed,
        isolated_voxels: isolated,
    }
}

/// The voxel indices of each label (`labels` from a component labelling with `sizes[k]`
/// voxels of label `k`), in increasing index order.
fn voxels_by_label(labels: &[u32], sizes: &[usize]) -> Vec<Vec<u32>> {
    let mut members: Vec<Vec<u32>> = sizes
        .iter()
        .enumerate()
        .map(|(k, &s)| Vec::with_capacity(if k == 0 { 0 } else { s }))
        .collect();
    for (i, &l) in labels.iter().enumerate() {
        if l != 0 {
            members[l as usize].push(i as u32);
        }
    }
    members
}

/// Final clean-up at the iso level: removes solid (`value > iso`) 6-connected components
/// smaller than `min_size` (`final_min_size` in force) of the grid that the final PAC's coarser threshold joined to a
/// kept one. Returns the number of voxels removed.
pub fn drop_small_solids(
    field: &mut DesignField,
    value: &[f32],
    iso: f32,
    min_size: f32,
    cfg: &PacConfig,
) -> usize {
    let geom = field.geom;
    let member: Vec<bool> = value.iter().map(|&v| v > iso).collect();
    let (labels, sizes) = label_components_with(&geom, &member, false);
    let min_size = ((min_size * geom.len() as f32).ceil() as usize).max(1);
    let largest = (1..sizes.len()).max_by_key(|&k| (sizes[k], std::cmp::Reverse(k)));
    let mut removed = 0;
    for i in 0..geom.len() {
        let l = labels[i] as usize;
        if l != 0 && sizes[l] < min_size && Some(l) != largest {
            field.logits[i] = cfg.removed_logit;
            removed += 1;
        }
    }
    removed
}
