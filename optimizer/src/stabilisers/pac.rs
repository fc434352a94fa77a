//! PAC: pruning by component scores. The occupied voxels are split into 26-connected
//! components; tiny ones are dropped; each remaining one is rendered alone in both views and
//! scored `w_iou·mean IoU − w_out·mean Out − w_fill·mean Fill + w_size·ln(size / largest)`
//! (IoU soft; Out the far-weighted share of its rendered alpha outside the target, far
//! weights normalised by their maximum; Fill the share of the target it leaves uncovered).
//! The best `keep` components scoring at least `min_score` stay (the best one always);
//! finally voxels with fewer than `min_neighbours` occupied neighbours are dropped. A floater
//! that one view accepts (it projects inside that target) is still removed when the other
//! view rejects it.

use super::pwa::ViewTargets;
use crate::error::{ConfigError, EVERY_AT_LEAST_ONE};
use crate::field::{BlockGrid, DesignField};
use crate::mesh::{label_components, label_components_with, member_neighbours};
use crate::render::render_view;
use crate::render::DesignView;
use crate::render::{MarchSettings, Volume};
use serde::{Deserialize, Serialize};

/// PAC: pruning by component scores.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct PacConfig {
    pub enabled: bool,
    /// Run every this many iterations (100) …
    pub every: usize,
    /// … after this share of the iterations (0.6).
    pub start: f32,
    /// Components are 26-connected sets of voxels with density > max(min_threshold,
    /// t2_factor·T2) (0.15, 0.3).
    pub min_threshold: f32,
    pub t2_factor: f32,
    /// Components under this share of the grid's voxels are dropped unscored (0.001).
    pub min_size: f32,
    /// Score `iou·IoU − out·Out − fill·Fill + size·ln(size / largest)` (1, 1, 0.3, 0.05).
    pub w_iou: f32,
    pub w_out: f32,
    pub w_fill: f32,
    pub w_size: f32,
    /// Keep at most this many components (4) with a score of at least `min_score` (0.1);
    /// the best one is always kept.
    pub keep: usize,
    pub min_score: f32,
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
            min_size: 0.001,
            w_iou: 1.0,
            w_out: 1.0,
            w_fill: 0.3,
            w_size: 0.05,
            keep: 4,
            min_score: 0.1,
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
            ("pac.w_iou", self.w_iou),
            ("pac.w_out", self.w_out),
            ("pac.w_fill", self.w_fill),
            ("pac.w_size", self.w_size),
            ("pac.min_score", self.min_score),
            ("pac.final_threshold", self.final_threshold),
            ("pac.removed_logit", self.removed_logit),
        ])?;
        ConfigError::unit("pac.final_threshold", self.final_threshold)?;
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
    pub scores: Vec<f32>,
    pub removed_voxels: usize,
    pub isolated_voxels: usize,
}

/// Score of one component's renders.
pub fn component_score(
    alphas: [&[f32]; 2],
    targets: [&ViewTargets; 2],
    size: usize,
    largest: usize,
    cfg: &PacConfig,
) -> f32 {
    let mut iou = 0.0;
    let mut out = 0.0;
    let mut fill = 0.0;
    for v in 0..2 {
        let t = targets[v];
        let (mut i, mut u, mut o, mut total, mut cover, mut tsum) =
            (0.0f64, 0.0f64, 0.0f64, 0.0f64, 0.0f64, 0.0f64);
        for (p, &a) in alphas[v].iter().enumerate() {
            let (a, m) = (a as f64, t.mask[p] as f64);
            i += a * m;
            u += a + m - a * m;
            o += a * (1.0 - m) * (t.far_weight[p] / t.far_max) as f64;
            total += a;
            cover += a * m;
            tsum += m;
        }
        iou += if u > 0.0 { i / u } else { 0.0 };
        out += if total > 0.0 { o / total } else { 0.0 };
        fill += if tsum > 0.0 { 1.0 - cover / tsum } else { 0.0 };
    }
    let size_term = (size as f64 / largest.max(1) as f64).ln();
    (cfg.w_iou as f64 * iou / 2.0 - cfg.w_out as f64 * out / 2.0 - cfg.w_fill as f64 * fill / 2.0
        + cfg.w_size as f64 * size_term) as f32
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
    let (labels, sizes) = label_components(&geom, &member);
    let min_size = ((cfg.min_size * geom.len() as f32).ceil() as usize).max(1);
    let largest = sizes.iter().skip(1).cloned().max().unwrap_or(0);
    let mut scored: Vec<(u32, f32)> = Vec::new();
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
        let renders: Vec<Vec<f32>> = scoring
            .views
            .iter()
            .map(|v| {
                render_view(&vol, v, scoring.spacing, &scoring.settings)
                    .iter()
                    .map(|p| p.alpha)
                    .collect()
            })
            .collect();
        let s = component_score(
            [&renders[0], &renders[1]],
            scoring.targets,
            size,
            largest,
            cfg,
        );
        scored.push((k as u32, s));
    }
    // Best first; ties by label, so the order is reproducible.
    scored.sort_by(|a, b| b.1.total_cmp(&a.1).then(a.0.cmp(&b.0)));
    let mut keep = vec![false; sizes.len()];
    if scored.is_empty() && sizes.len() > 1 {
        // Every component is below the size limit: keep the largest rather than nothing.
        let best = (1..sizes.len()).max_by_key(|&k| (sizes[k], std::cmp::Reverse(k)));
        keep[best.unwrap()] = true;
    }
    for (rank, &(k, s)) in scored.iter().enumerate() {
        if rank == 0 || (rank < cfg.keep && s >= cfg.min_score) {
            keep[k as usize] = true;
        }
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
    PacReport {
        iter,
        threshold,
        scored: scored.len(),
        too_small,
        kept: keep.iter().filter(|&&k| k).count(),
        scores: scored.iter().map(|s| s.1).collect(),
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
