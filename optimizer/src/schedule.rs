//! Everything that changes with the iteration: the density mapping (T1, T2, b), the learning
//! rate, the outside-term ramp, the regulariser ramps and SCD's stage (its rule is in
//! `stabilisers/scd.rs`).

use crate::config::{DesignConfig, Method};
use crate::field::DensityParams;
use crate::stabilisers::StagePlan;

/// Share of the run done at iteration `it` of `iters` (0 at the first, <1 at the last).
pub fn progress(it: usize, iters: usize) -> f32 {
    it as f32 / iters.max(1) as f32
}

pub fn density_params(cfg: &DesignConfig, it: usize) -> DensityParams {
    let s = progress(it, cfg.iters);
    let mut start = 0.0f32;
    let phases = &cfg.schedule.phases;
    for p in phases {
        if s < p.until || std::ptr::eq(p, phases.last().unwrap()) {
            let u = ((s - start) / (p.until - start).max(1e-6)).clamp(0.0, 1.0);
            let lerp = |r: [f32; 2]| r[0] + (r[1] - r[0]) * u;
            return DensityParams {
                t1: lerp(p.t1),
                t2: lerp(p.t2),
                b: lerp(p.b),
            };
        }
        start = p.until;
    }
    unreachable!("validated: at least one phase")
}

/// The mapping after the last iteration, used for export and the final metrics.
pub fn final_params(cfg: &DesignConfig) -> DensityParams {
    let p = cfg.schedule.phases.last().expect("validated");
    DensityParams {
        t1: p.t1[1],
        t2: p.t2[1],
        b: p.b[1],
    }
}

pub fn learning_rate(cfg: &DesignConfig, it: usize) -> f32 {
    if progress(it, cfg.iters) >= cfg.schedule.lr_decay_at {
        cfg.adam.lr * cfg.schedule.lr_decay
    } else {
        cfg.adam.lr
    }
}

/// Weight of the outside term: `outside_start`, ramping to `outside_end` over the last
/// `outside_ramp` of the run.
pub fn outside_weight(cfg: &DesignConfig, it: usize) -> f32 {
    let s = progress(it, cfg.iters);
    let l = &cfg.shape_loss;
    let from = 1.0 - l.outside_ramp;
    if l.outside_ramp <= 0.0 || s < from {
        l.outside_start
    } else {
        let u = ((s - from) / l.outside_ramp).clamp(0.0, 1.0);
        l.outside_start + (l.outside_end - l.outside_start) * u
    }
}

/// Factor of the decaying smoothness terms: 1 at the start, 0 at the end.
pub fn smoothness_decay(cfg: &DesignConfig, it: usize) -> f32 {
    1.0 - progress(it, cfg.iters)
}

/// Factor of the sparsity and binarisation terms: 0 before `ramp_from`, then linear to 1.
pub fn sparsity_ramp(cfg: &DesignConfig, it: usize) -> f32 {
    let r = &cfg.regularisers;
    let s = progress(it, cfg.iters);
    if s < r.ramp_from {
        0.0
    } else if r.ramp_length <= 0.0 {
        1.0
    } else {
        ((s - r.ramp_from) / r.ramp_length).clamp(0.0, 1.0)
    }
}

/// SCD's plan for iteration `it` (`sar` optimises no colour).
pub fn stage_plan(cfg: &DesignConfig, it: usize) -> StagePlan {
    cfg.scd
        .plan(progress(it, cfg.iters), cfg.method != Method::Sar)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn schedule_matches_the_published_phases() {
        let cfg = DesignConfig {
            iters: 1000,
            ..Default::default()
        };
        let p0 = density_params(&cfg, 0);
        assert_eq!((p0.t1, p0.t2, p0.b), (0.3, 0.15, 0.0));
        let p = density_params(&cfg, 100);
        assert!((p.t1 - 0.5).abs() < 1e-5 && (p.t2 - 0.5).abs() < 1e-5);
        let p = density_params(&cfg, 650);
        assert!((p.t1 - 2.25).abs() < 1e-4 && (p.b - 0.5).abs() < 1e-4);
        let f = final_params(&cfg);
        assert_eq!((f.t1, f.t2, f.b), (5.0, 0.3, 1.0));
        assert_eq!(learning_rate(&cfg, 749), 0.05);
        assert!((learning_rate(&cfg, 750) - 0.005).abs() < 1e-7);
        assert_eq!(outside_weight(&cfg, 700), 1.0);
        assert!((outside_weight(&cfg, 900) - 2.5).abs() < 1e-4);
        assert_eq!(sparsity_ramp(&cfg, 399), 0.0);
        assert!((sparsity_ramp(&cfg, 500) - 0.5).abs() < 1e-5);
    }
}
