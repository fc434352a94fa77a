//! PAC: projection-alignment component screening (the paper's §PAC). The occupied voxels
//! are split into face-connected (6-connected) components `S_k`; each is rendered alone in
//! both views and scored by its alignment with the target masks,
//! `s_k = min over views of (rendered alpha inside the target / rendered alpha)`: the share
//! of what it shows that the pictures ask for, 1 for a part inside both silhouettes, 0 for a
//! floater outside either one. Components with `s_k < tau` are removed — unless removing
//! them would cost more picture than it cleans: a component is also kept when the target
//! pixels only it covers outweigh the background pixels only it adds (its unique gain exceeds
//! its unique cost, both summed over the two views). A component that covers no target
//! pixel that the others leave uncovered (`unique gain < min_gain` pixels: hidden or
//! redundant) is removed in any case, and the component with the largest net gain always
//! stays. Finally voxels with fewer than `min_neighbours` occupied 26-neighbours are dropped.
//!
//! Before session 6 the score was `IoU − Out − 0.3·Fill + 0.05·ln(size/largest)` over
//! 26-connected components with the best four kept: a correct stroke of a many-stroke glyph
//! has a small IoU and a large Fill against the whole picture, so it scored below the bar and
//! was removed (the CJK pair 0002 lost SS 0.876 → 0.307, docs/stabilisers.md).

use super::pwa::ViewTargets;
use crate::error::{ConfigError, EVERY_AT_LEAST_ONE};
use crate::field::{BlockGrid, DesignField};
use crate::mesh::{label_components, label_components_with, member_neighbours};
use crate::render::render_view;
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
    /// Components under this share of the grid's voxels are dropped unscored (0.001).
    pub min_size: f32,
    /// Alignment threshold: components scoring below it are removed unless they pay for
    /// themselves (0.5).
    pub tau: f32,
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
            min_size: 0.001,
            tau: 0.5,
            min_gain: 1.0,
            min_neighbours: 4,
            final_threshold: 0.4,
            removed_logit: -8.0,
            score_downsample: 2,
        }
    }
}

impl PacConfig {
    pub fn validate(&self) -> Result<(), ConfigError> {
        ConfigError::finite(&[
            ("pac.start", self.start),
            ("pac.min_threshold", self.min_threshold),
            ("pac.t2_factor", self.t2_factor),
            ("pac.min_size", self.min_size),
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

/// What one component shows, rendered alone, against the targets and the other components.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ComponentScore {
    /// `min over views of Σ alpha·mask / Σ alpha` (1 for a view it does not show in).
    pub alignment: f32,
    /// Target pixels only this component covers, `Σ mask·alpha·(1 − others)`, both views.
    pub unique_gain: f32,
    /// Background pixels only this component adds, `Σ (1 − mask)·alpha·(1 − others)`.
    pub unique_cost: f32,
}

/// Scores every component from its renders: `alphas[k][v]` is component k's alpha in view v.
pub fn component_scores(
    alphas: &[[Vec<f32>; 2]],
    targets: [&ViewTargets; 2],
) -> Vec<ComponentScore> {
    let mut out: Vec<ComponentScore> = alphas
        .iter()
        .map(|_| ComponentScore {
            alignment: 1.0,
            unique_gain: 0.0,
            unique_cost: 0.0,
        })
        .collect();
    // Clamp so that ln(1 − a) stays finite; a pixel a component saturates is "covered by
    // the others" for every other component to within 1e-6.
    let clear = |a: f32| (1.0 - a as f64).max(1e-6);
    for v in 0..2 {
        let mask = &targets[v].mask;
        // Σ_k ln(1 − a_k): the transmittance of all components together, per pixel.
        let mut log_clear = vec![0.0f64; mask.len()];
        for a in alphas {
            for (l, &x) in log_clear.iter_mut().zip(&a[v]) {
                *l += clear(x).ln();
            }
        }
        for (k, a) in alphas.iter().enumerate() {
            let (mut inside, mut total, mut gain, mut cost) = (0.0f64, 0.0f64, 0.0f64, 0.0f64);
            for (p, &x) in a[v].iter().enumerate() {
                let (x, m) = (x as f64, mask[p] as f64);
                inside += x * m;
                total += x;
                // Transmittance of the others: all components' divided by this one's.
                let others_clear = (log_clear[p] - clear(x as f32).ln()).exp();
                gain += m * x * others_clear;
                cost += (1.0 - m) * x * others_clear;
            }
            let s = &mut out[k];
            if total > 0.0 {
                s.alignment = s.alignment.min((inside / total) as f32);
            }
            s.unique_gain += gain as f32;
            s.unique_cost += cost as f32;
        }
    }
    out
}

/// Which components stay: aligned (`alignment ≥ tau`) or paying for themselves
/// (`unique_gain > unique_cost`), and covering something (`unique_gain ≥ min_gain`); the one
/// with the largest net gain always. Returns (keep, kept for coverage only).
pub fn keep_components(scores: &[ComponentScore], cfg: &PacConfig) -> (Vec<bool>, Vec<bool>) {
    let best = (0..scores.len()).max_by(|&a, &b| {
        let net = |k: usize| scores[k].unique_gain - scores[k].unique_cost;
        net(a).total_cmp(&net(b)).then(b.cmp(&a))
    });
    let mut keep = vec![false; scores.len()];
    let mut rescued = vec![false; scores.len()];
    for (k, s) in scores.iter().enumerate() {
        let aligned = s.alignment >= cfg.tau;
        let pays = s.unique_gain > s.unique_cost;
        keep[k] = Some(k) == best || ((aligned || pays) && s.unique_gain >= cfg.min_gain);
        rescued[k] = keep[k] && !aligned && Some(k) != best;
    }
    (keep, rescued)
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
    let min_size = ((cfg.min_size * geom.len() as f32).ceil() as usize).max(1);
    let mut scored_labels: Vec<usize> = Vec::new();
    let mut renders: Vec<[Vec<f32>; 2]> = Vec::new();
    let mut too_small = 0;
    let mut buf = vec![0.0f32; geom.len()];
    let mut blocks = BlockGrid::default();
    for (k, &size) in sizes.iter().enumerate().skip(1) {
        if size < min_size {
            too_small += 1;
            continue;
        }
        for (i, b) in buf.iter_mut().enumerate() {
            *b = if labels[i] == k as u32 {
                density[i]
            } else {
                0.0
            };
        }
        blocks.build(&geom, &buf, block_size);
        let vol = Volume {
            geom: &geom,
            density: &buf,
            colour: None,
            blocks: &blocks,
        };
        let alpha = |v: &DesignView| -> Vec<f32> {
            render_view(&vol, v, scoring.spacing, &scoring.settings)
                .iter()
                .map(|p| p.alpha)
                .collect()
        };
        renders.push([alpha(&scoring.views[0]), alpha(&scoring.views[1])]);
        scored_labels.push(k);
    }
    let scores = component_scores(&renders, scoring.targets);
    let (keep_scored, rescued) = keep_components(&scores, cfg);
    let mut keep = vec![false; sizes.len()];
    if scored_labels.is_empty() && sizes.len() > 1 {
        // Every component is below the size limit: keep the largest rather than nothing.
        let best = (1..sizes.len()).max_by_key(|&k| (sizes[k], std::cmp::Reverse(k)));
        keep[best.unwrap()] = true;
    }
    for (j, &k) in scored_labels.iter().enumerate() {
        keep[k] = keep_scored[j];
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
        kept_for_coverage: rescued.iter().filter(|&&r| r).count(),
        removed_voxels: removed,
        isolated_voxels: isolated,
    }
}

/// Final clean-up at the iso level: removes solid (`value > iso`) 6-connected components
/// smaller than `min_size` of the grid that the final PAC's coarser threshold joined to a
/// kept one. Returns the number of voxels removed.
pub fn drop_small_solids(
    field: &mut DesignField,
    value: &[f32],
    iso: f32,
    cfg: &PacConfig,
) -> usize {
    let geom = field.geom;
    let member: Vec<bool> = value.iter().map(|&v| v > iso).collect();
    let (labels, sizes) = label_components_with(&geom, &member, false);
    let min_size = ((cfg.min_size * geom.len() as f32).ceil() as usize).max(1);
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
