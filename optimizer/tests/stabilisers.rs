//! One test per stabiliser on a constructed case: PAC removes a planted floater that one
//! view accepts; PWA's weights grow with the distance to the mask (and, unlike plain BCE,
//! make a far stray pixel cost more than a near one); IVP keeps a hollow-prone interior
//! filled; SCD changes which parameters move in each stage.

// Index loops over voxels and channels read plainer than zipped iterators here.
#![allow(clippy::needless_range_loop)]

use crate::common;

use glam::Vec3;
use indicatif::ProgressBar;
use optimizer::final_params;
use optimizer::losses::ShapeLossConfig;
use optimizer::stabilisers::PwaConfig;
use optimizer::stabilisers::ViewTargets;
use optimizer::{optimise, run_pac, OptimState};
use optimizer::{DensityParams, DesignField};
use optimizer::{DesignConfig, ScdMode};
use scenes::Projection;

fn pixel_in(view: &optimizer::render::DesignView, t: &ViewTargets, p: Vec3) -> bool {
    match view.project(p) {
        Some((x, y)) if x >= 0.0 && y >= 0.0 && x < t.width as f32 && y < t.height as f32 => {
            t.mask[y as usize * t.width as usize + x as usize] > 0.5
        }
        _ => false,
    }
}

#[test]
fn pac_removes_a_floater_that_only_one_view_accepts() {
    let cfg = DesignConfig {
        grid: 32,
        ..Default::default()
    };
    let o = common::problem_for(common::scene(Projection::Perspective), cfg, &|g| {
        common::cube(g, 11, 21)
    });
    let problem = o.problem();
    let geom = o.geom;
    let views = problem.centre_views(o.score[0].width, o.score[0].height);
    // Find a 4³ blob, clear of the cube, whose every corner projects inside the direct
    // target but whose centre projects outside the mirror target.
    let corner = |lo: [usize; 3], k: usize| {
        geom.grid_to_world(Vec3::new(
            (lo[0] + 3 * (k & 1)) as f32,
            (lo[1] + 3 * ((k >> 1) & 1)) as f32,
            (lo[2] + 3 * (k >> 2)) as f32,
        ))
    };
    let mut found = None;
    'search: for z in 2..27 {
        for y in 2..27 {
            for x in 2..27 {
                let lo = [x, y, z];
                let clear = (0..3).any(|a| lo[a] + 4 + 2 <= 11 || lo[a] >= 21 + 2);
                if !clear {
                    continue;
                }
                let centre =
                    geom.grid_to_world(Vec3::new(x as f32 + 1.5, y as f32 + 1.5, z as f32 + 1.5));
                if (0..8).all(|k| pixel_in(&views[0], &o.score[0], corner(lo, k)))
                    && !pixel_in(&views[1], &o.score[1], centre)
                {
                    found = Some(lo);
                    break 'search;
                }
            }
        }
    }
    let lo = found.expect("a floater position the direct view accepts and the mirror view rejects");
    let mut field = DesignField::new(geom, &o.cfg.field, 1);
    let in_blob = |c: [usize; 3]| (0..3).all(|a| (lo[a]..lo[a] + 4).contains(&c[a]));
    let in_cube = |c: [usize; 3]| c.iter().all(|&v| (11..21).contains(&v));
    for i in 0..geom.len() {
        let c = geom.coords(i);
        field.logits[i] = if in_blob(c) || in_cube(c) { 5.0 } else { -8.0 };
    }
    let p = DensityParams {
        t1: 1.0,
        t2: 1.0,
        b: 0.0,
    };
    let (mut occ, mut dens) = (Vec::new(), Vec::new());
    field.evaluate(p, &mut occ, &mut dens);
    let report = run_pac(&problem, &mut field, &dens, 0.15, &dens, 0);
    assert_eq!(report.scored, 2, "{report:?}");
    assert_eq!(report.kept, 1, "{report:?}");
    assert!(
        report.scores[0] > 0.5 && report.scores[1] < 0.1,
        "{report:?}"
    );
    for i in 0..geom.len() {
        let c = geom.coords(i);
        if in_blob(c) {
            assert_eq!(
                field.logits[i], o.cfg.pac.removed_logit,
                "floater voxel {c:?} kept"
            );
        }
        if in_cube(c) {
            assert_eq!(field.logits[i], 5.0, "cube voxel {c:?} removed");
        }
    }
}

#[test]
fn pwa_makes_far_strays_cost_more_than_near_ones() {
    // The released code's isotropic form (the paper's anisotropic one is tested in
    // stabilisers_paper.rs): the weight grows with the distance alone.
    let mut cfg = DesignConfig {
        grid: 24,
        ..Default::default()
    };
    cfg.pwa.form = optimizer::stabilisers::PwaForm::Distance;
    let o = common::problem_for(common::scene(Projection::Perspective), cfg.clone(), &|g| {
        common::cube(g, 8, 16)
    });
    let t = &o.targets[0];
    let off = ViewTargets::new(
        &common::target_from_alpha(&t.mask, t.width, t.height, [1.0; 3], "direct"),
        &common::target_from_alpha(&t.mask, t.width, t.height, [1.0; 3], "direct"),
        &PwaConfig {
            enabled: false,
            ..Default::default()
        },
        &ShapeLossConfig::default(),
    );
    // Background pixels ordered by distance to the mask: the far weight never decreases
    // and spans 1 … w_max; without PWA it is 1 everywhere.
    let mut bg: Vec<usize> = (0..t.mask.len()).filter(|&i| t.mask[i] < 0.5).collect();
    bg.sort_by(|&a, &b| t.distance[a].total_cmp(&t.distance[b]));
    for w in bg.windows(2) {
        assert!(t.far_weight[w[1]] >= t.far_weight[w[0]] - 1e-6);
    }
    let (near, far) = (bg[0], *bg.last().unwrap());
    assert!(t.far_weight[near] < 1.05 && (t.far_weight[far] - cfg.pwa.w_max).abs() < 1e-4);
    assert!(off.far_weight.iter().all(|&w| w == 1.0));
    assert!(t.bce_weight[far] > 2.5 * off.bce_weight[far]);
}

fn hollow_prone(ivp: bool) -> f32 {
    let mut cfg = DesignConfig {
        grid: 24,
        iters: 240,
        ..Default::default()
    };
    cfg.ivp.enabled = ivp;
    cfg.pac.enabled = false;
    cfg.scd.enabled = false;
    // A strong sparsity term from the start: it pulls every voxel the rays do not defend
    // (the occluded interior) towards empty.
    cfg.regularisers.sparsity = 0.05;
    cfg.regularisers.ramp_from = 0.0;
    cfg.regularisers.ramp_length = 0.0;
    cfg.output.checkpoint_every = 0;
    let o = common::problem_for(common::scene(Projection::Perspective), cfg, &|g| {
        common::cube(g, 5, 19)
    });
    let problem = o.problem();
    let mut state = OptimState::new(DesignField::new(o.geom, &o.cfg.field, 1));
    optimise(&problem, &mut state, &ProgressBar::hidden(), |_| Ok(())).unwrap();
    let (mut occ, mut dens) = (Vec::new(), Vec::new());
    state
        .field
        .evaluate(final_params(&o.cfg), &mut occ, &mut dens);
    // Mean occupancy of the deep interior (three voxels and more inside the cube).
    let deep: Vec<f32> = (0..o.geom.len())
        .filter(|&i| o.geom.coords(i).iter().all(|&c| (9..15).contains(&c)))
        .map(|i| occ[i])
        .collect();
    deep.iter().sum::<f32>() / deep.len() as f32
}

#[test]
fn ivp_keeps_a_hollow_prone_interior_filled() {
    let with = hollow_prone(true);
    let without = hollow_prone(false);
    eprintln!("deep interior occupancy: with IVP {with}, without {without}");
    assert!(with > 0.5, "with IVP the interior stays solid: {with}");
    assert!(without < 0.2, "without IVP it is hollowed out: {without}");
}

/// Logits and colours after each of the given iteration counts.
fn snapshots(cfg: DesignConfig, stops: &[usize]) -> Vec<(Vec<f32>, Vec<[f32; 3]>)> {
    let o = common::problem_for(common::scene(Projection::Orthographic), cfg, &|g| {
        common::cube(g, 4, 12)
    });
    let problem = o.problem();
    let mut state = OptimState::new(DesignField::new(o.geom, &o.cfg.field, 1));
    let mut out = vec![(state.field.logits.clone(), state.field.colours[0].clone())];
    let mut done = 0;
    for &stop in stops {
        let mut c = o.cfg.clone();
        c.output.stop_after = stop - done;
        let p = optimizer::Problem {
            cfg: &c,
            ..o.problem()
        };
        optimise(&p, &mut state, &ProgressBar::hidden(), |_| Ok(())).unwrap();
        assert_eq!(state.next_iter, stop);
        done = stop;
        out.push((state.field.logits.clone(), state.field.colours[0].clone()));
    }
    drop(problem);
    out
}

#[test]
fn scd_changes_which_parameters_move_in_each_stage() {
    let mut cfg = DesignConfig {
        grid: 16,
        iters: 100,
        ..Default::default()
    };
    cfg.pac.enabled = false;
    cfg.output.checkpoint_every = 0;
    // Three stages: shape [0, 50), joint [50, 70), colour [70, 100).
    let s = snapshots(cfg.clone(), &[50, 70, 99]);
    let moved = |a: &[f32], b: &[f32]| a.iter().zip(b).filter(|(x, y)| x != y).count();
    let flat = |c: &[[f32; 3]]| c.as_flattened().to_vec();
    assert!(
        moved(&s[0].0, &s[1].0) > 100,
        "shape stage moves the density"
    );
    assert_eq!(
        moved(&flat(&s[0].1), &flat(&s[1].1)),
        0,
        "shape stage leaves colour alone"
    );
    assert!(
        moved(&s[1].0, &s[2].0) > 100,
        "joint stage moves the density …"
    );
    assert!(
        moved(&flat(&s[1].1), &flat(&s[2].1)) > 100,
        "… and the colour"
    );
    assert_eq!(
        moved(&s[2].0, &s[3].0),
        0,
        "colour stage freezes the density"
    );
    assert!(
        moved(&flat(&s[2].1), &flat(&s[3].1)) > 100,
        "colour stage moves the colour"
    );
    // The released code's two stages: shape until 60%, then colour only.
    cfg.scd.mode = ScdMode::TwoStage;
    let s = snapshots(cfg.clone(), &[60, 99]);
    assert_eq!(moved(&flat(&s[0].1), &flat(&s[1].1)), 0);
    assert_eq!(moved(&s[1].0, &s[2].0), 0);
    assert!(moved(&flat(&s[1].1), &flat(&s[2].1)) > 100);
    // Without SCD both move from the first iterations.
    cfg.scd.enabled = false;
    let s = snapshots(cfg, &[10]);
    assert!(moved(&s[0].0, &s[1].0) > 100 && moved(&flat(&s[0].1), &flat(&s[1].1)) > 100);
}
