//! The stabilisers as the paper defines them (issue 12, point 2): PAC screens face-connected
//! components by their alignment and keeps what the pictures need; PWA's weight is the
//! anisotropic `d_min / d_max`; IVP holds internal voxels at a hard floor.

#![allow(clippy::needless_range_loop)]

use crate::common;

use optimizer::stabilisers::{
    interior_mask, ivp_floor, position_ratio, screen_components, IvpConfig, IvpMode, PacConfig,
    PwaConfig, PwaForm, ViewTargets,
};
use optimizer::{run_pac, DensityParams, DesignConfig, DesignField, GridGeometry};
use scenes::Projection;

/// A target of `w × h` whose mask is `mask` (1 inside).
fn view_targets(mask: Vec<f32>, w: u32, h: u32) -> ViewTargets {
    let alpha = mask.clone();
    let t = common::target_from_alpha(&alpha, w, h, [1.0, 0.0, 0.0], "t");
    ViewTargets::new(
        &t,
        &t,
        &PwaConfig::default(),
        &optimizer::losses::ShapeLossConfig::default(),
    )
}

/// A 1-D "image" of 20 pixels, target on 0..12: component renders as alpha rows.
fn strip(range: std::ops::Range<usize>, value: f32) -> Vec<f32> {
    (0..20)
        .map(|p| if range.contains(&p) { value } else { 0.0 })
        .collect()
}

#[test]
fn pac_keeps_what_only_it_covers_and_drops_floaters_and_hidden_parts() {
    let mask: Vec<f32> = (0..20).map(|p| (p < 12) as u8 as f32).collect();
    let t = view_targets(mask, 20, 1);
    let targets = [&t, &t];
    // 0: the main part (0..8 in both views); 1: a small stroke (9..11), well aligned; 2: a
    // floater outside both targets (14..18); 3: a part hidden behind the main one in both
    // views (2..5); 4: a stroke with a fin: it covers 8..12 and shows 12..14 of background in
    // view 0 (alignment 4/6 there, under tau = 0.8 below).
    let comps: Vec<[Vec<f32>; 2]> = vec![
        [strip(0..8, 1.0), strip(0..8, 1.0)],
        [strip(9..11, 1.0), strip(9..11, 1.0)],
        [strip(14..18, 1.0), strip(14..18, 1.0)],
        [strip(2..5, 1.0), strip(2..5, 1.0)],
        [strip(8..14, 1.0), strip(8..12, 1.0)],
    ];
    let cfg = PacConfig {
        tau: 0.8,
        ..Default::default()
    };
    let s = screen_components(&comps, targets, &cfg);
    assert!((s[1].alignment - 1.0).abs() < 1e-6, "{:?}", s[1]);
    assert!(
        s[2].alignment < 1e-6 && s[2].unique_gain < 1e-3,
        "{:?}",
        s[2]
    );
    assert!(
        s[3].alignment > 0.99 && s[3].unique_gain < 1e-3,
        "{:?}",
        s[3]
    );
    assert!((s[4].alignment - 4.0 / 6.0).abs() < 1e-5, "{:?}", s[4]);
    // Judged after the main part (coverage 16 > 8), the finned stroke adds 8 target pixels
    // and 2 background ones: it pays for itself; the small stroke then adds nothing.
    assert!((s[4].unique_gain - 8.0).abs() < 1e-3, "{:?}", s[4]);
    assert!((s[4].unique_cost - 2.0).abs() < 1e-3, "{:?}", s[4]);
    let keep = |s: &[optimizer::stabilisers::ComponentScore]| -> Vec<bool> {
        s.iter().map(|c| c.keep).collect()
    };
    assert_eq!(keep(&s), [true, false, false, false, true], "{s:?}");
    // The paper's rule as written drops the finned stroke; the small stroke, judged after
    // it against the kept main part only, is now the only cover of 9..11 and stays.
    let strict = PacConfig {
        keep_paying: false,
        ..cfg.clone()
    };
    let s = screen_components(&comps, targets, &strict);
    assert_eq!(keep(&s), [true, true, false, false, false], "{s:?}");
    assert!((s[1].unique_gain - 4.0).abs() < 1e-3, "{:?}", s[1]);
    // Two identical aligned parts: one stays (neither is dropped for the other's sake).
    let twins = vec![
        [strip(0..8, 1.0), strip(0..8, 1.0)],
        [strip(0..8, 1.0), strip(0..8, 1.0)],
        [strip(9..11, 1.0), strip(9..11, 1.0)],
    ];
    let s = screen_components(&twins, targets, &cfg);
    assert_eq!(keep(&s), [true, false, true], "{s:?}");
    // A floater that one view accepts and the other rejects: alignment 0, and the 2 target
    // pixels it adds do not pay for the 4 background ones, so it goes.
    let comps = vec![
        [strip(0..8, 1.0), strip(0..8, 1.0)],
        [strip(8..10, 1.0), strip(14..18, 1.0)],
    ];
    let s = screen_components(&comps, targets, &cfg);
    assert!(s[1].alignment < 1e-6);
    assert_eq!(keep(&s), [true, false]);
}

/// Two separate cubes: a large one and a small one apart from it.
fn two_cubes(g: &GridGeometry) -> Vec<f32> {
    let big = common::cube(g, 6, 16);
    (0..g.len())
        .map(|i| {
            let small = g.coords(i).iter().all(|&c| (20..25).contains(&c));
            big[i].max(small as u8 as f32)
        })
        .collect()
}

#[test]
fn pac_keeps_a_small_correct_part_of_a_many_part_target() {
    // The CJK failure of session 5: the targets are the renders of two separate solids; a
    // design equal to them must keep both, whatever the small one's IoU against the whole
    // picture (under the former score it was about −0.3 and the part was removed).
    let cfg = DesignConfig {
        grid: 32,
        ..Default::default()
    };
    let o = common::problem_for(common::scene(Projection::Perspective), cfg, &two_cubes);
    let problem = o.problem();
    let geom = o.geom;
    let solid = two_cubes(&geom);
    let mut field = DesignField::new(geom, &o.cfg.field, 1);
    for i in 0..geom.len() {
        field.logits[i] = if solid[i] > 0.5 { 5.0 } else { -8.0 };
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
    assert_eq!(report.kept, 2, "{report:?}");
    assert!(report.scores.iter().all(|&s| s > 0.7), "{report:?}");
    // Only the isolated-voxel pass may touch anything: cube corners have 7 neighbours.
    assert_eq!(report.removed_voxels, 0, "{report:?}");
    for i in 0..geom.len() {
        if solid[i] > 0.5 {
            assert_eq!(field.logits[i], 5.0, "voxel {:?} removed", geom.coords(i));
        }
    }
    // Face connectivity: two cubes touching along an edge only are two components.
    let edge = |g: &GridGeometry| -> Vec<f32> {
        (0..g.len())
            .map(|i| {
                let c = g.coords(i);
                let a = c.iter().all(|&v| (8..14).contains(&v));
                let b =
                    (14..20).contains(&c[0]) && (14..20).contains(&c[1]) && (8..14).contains(&c[2]);
                (a || b) as u8 as f32
            })
            .collect()
    };
    let member = edge(&geom);
    let mut field = DesignField::new(geom, &o.cfg.field, 1);
    for i in 0..geom.len() {
        field.logits[i] = if member[i] > 0.5 { 5.0 } else { -8.0 };
    }
    field.evaluate(p, &mut occ, &mut dens);
    let report = run_pac(&problem, &mut field, &dens, 0.15, &dens, 0);
    assert_eq!(report.scored, 2, "{report:?}");
}

#[test]
fn pwa_ratio_is_d_min_over_d_max_and_anisotropic() {
    // A horizontal bar, 30 × 2 pixels, in a 60 × 40 image.
    let (w, h) = (60usize, 40usize);
    let inside: Vec<bool> = (0..w * h)
        .map(|i| (15..45).contains(&(i % w)) && (19..21).contains(&(i / w)))
        .collect();
    let mask: Vec<f32> = inside.iter().map(|&b| b as u8 as f32).collect();
    let t = view_targets(mask, w as u32, h as u32);
    let r = position_ratio(&inside, &t.distance, w, PwaForm::Anisotropic);
    // Exact against brute force over every mask pixel.
    for i in (0..w * h).step_by(7) {
        let (x, y) = ((i % w) as f32, (i / w) as f32);
        let d_max = (0..w * h)
            .filter(|&j| inside[j])
            .map(|j| ((j % w) as f32 - x).hypot((j / w) as f32 - y))
            .fold(0.0f32, f32::max);
        assert!((r[i] - t.distance[i] / d_max).abs() < 1e-5, "pixel {i}");
    }
    // Ten pixels above the bar's middle against ten pixels beyond its end: the same
    // distance, and the ratio is larger beside the middle (the mask reaches far from u
    // beyond the end, so d_max is large there).
    let above = 9 * w + 30;
    let beyond = 20 * w + 54;
    assert!((t.distance[above] - t.distance[beyond]).abs() < 1e-3);
    assert!(r[above] > 1.5 * r[beyond], "{} vs {}", r[above], r[beyond]);
    // The weights: 1 on the mask, up to w_max, and the same ordering.
    let cfg = PwaConfig::default();
    assert!(inside
        .iter()
        .zip(&t.far_weight)
        .all(|(&b, &f)| !b || f == 1.0));
    let max = t.far_weight.iter().cloned().fold(0.0, f32::max);
    assert!((max - cfg.w_max).abs() < 1e-4);
    assert!(t.far_weight[above] > t.far_weight[beyond]);
    // The released code's form is isotropic: equal distances, equal weights.
    let d = position_ratio(&inside, &t.distance, w, PwaForm::Distance);
    assert_eq!(d[above], d[beyond]);
}

#[test]
fn ivp_floor_raises_internal_voxels_to_the_floor_and_nothing_else() {
    let geom = GridGeometry {
        n: 12,
        min: glam::Vec3::ZERO,
        voxel: 1.0,
    };
    // A solid cube at 2..10 with a weak core at 5..7; the eroded interior is 4..8.
    let p = DensityParams {
        t1: 2.0,
        t2: 1.0,
        b: 1.0,
    };
    let mut field = DesignField::new(geom, &DesignConfig::default().field, 1);
    for i in 0..geom.len() {
        let c = geom.coords(i);
        let cube = c.iter().all(|&v| (2..10).contains(&v));
        let core = c.iter().all(|&v| (5..7).contains(&v));
        field.logits[i] = if core {
            0.4
        } else if cube {
            0.75
        } else {
            -8.0
        };
    }
    let before = field.logits.clone();
    let (mut occ, mut dens) = (Vec::new(), Vec::new());
    field.evaluate(p, &mut occ, &mut dens);
    let cfg = IvpConfig {
        mode: IvpMode::Floor,
        ..Default::default()
    };
    let mut interior = Vec::new();
    interior_mask(&geom, &occ, &cfg, &mut interior);
    let raised = ivp_floor(&mut field.logits, &interior, p, &cfg);
    field.evaluate(p, &mut occ, &mut dens);
    let mut count = 0;
    for i in 0..geom.len() {
        let c = geom.coords(i);
        if interior[i] {
            count += 1;
            assert!(occ[i] >= cfg.floor - 1e-5, "{c:?}: {}", occ[i]);
        } else {
            assert_eq!(field.logits[i], before[i], "{c:?} moved");
        }
    }
    assert_eq!(count, 64);
    // At t1 = 2, b = 1 the shell's logit 0.75 gives occupancy 0.62 (over the floor), the
    // core's 0.4 gives 0.45 (solid, but under the floor): only the 2³ core is raised.
    assert_eq!(raised, 8);
    // The released code's form leaves the logits to its penalty.
    let mut logits = before.clone();
    let loss = IvpConfig {
        mode: IvpMode::Loss,
        ..Default::default()
    };
    assert_eq!(ivp_floor(&mut logits, &interior, p, &loss), 0);
    assert_eq!(logits, before);
}

#[test]
fn a_component_rendered_over_its_own_box_gives_the_full_render_bits() {
    use optimizer::render::{
        design_views, render_alpha_in_box, render_view, MarchSettings, Volume,
    };
    use optimizer::BlockGrid;
    let settings = MarchSettings {
        termination: 1e-3,
        skip: 1e-4,
    };
    for projection in [Projection::Perspective, Projection::Orthographic] {
        let scene = common::scene(projection);
        let geom = GridGeometry::new(&scene, 32);
        let angle = scenes::centre_angle(&scene.viewer);
        let views = design_views(&scene, &angle, 48, 40);
        let spacing = scene.object.extent / 64.0;
        // Boxes in the middle, on block boundaries and against three of the grid's faces.
        for (lo, hi) in [
            ([10, 12, 9], [13, 14, 15]),
            ([8, 4, 16], [12, 8, 20]),
            ([26, 14, 12], [31, 20, 16]),
            ([12, 26, 12], [16, 31, 31]),
        ] {
            let inside = |c: [usize; 3]| (0..3).all(|a| (lo[a]..=hi[a]).contains(&c[a]));
            let density: Vec<f32> = (0..geom.len())
                .map(|i| {
                    if inside(geom.coords(i)) {
                        0.2 + ((i * 7919) % 101) as f32 / 130.0
                    } else {
                        0.0
                    }
                })
                .collect();
            let mut full = BlockGrid::default();
            full.build(&geom, &density, 4);
            let mut sparse = BlockGrid::default();
            sparse.clear(geom.n, 4);
            for i in (0..geom.len()).filter(|&i| density[i] > 0.0) {
                sparse.include(geom.coords(i), density[i]);
            }
            assert_eq!(full.max, sparse.max, "{projection} {lo:?}");
            let vol = Volume {
                geom: &geom,
                density: &density,
                colour: None,
                blocks: &sparse,
            };
            let mut seen = false;
            for view in &views {
                let whole: Vec<u32> = render_view(&vol, view, spacing, &settings)
                    .iter()
                    .map(|p| p.alpha.to_bits())
                    .collect();
                let boxed: Vec<u32> = render_alpha_in_box(&vol, view, spacing, &settings, lo, hi)
                    .iter()
                    .map(|a| a.to_bits())
                    .collect();
                seen |= whole.iter().any(|&b| b != 0);
                assert_eq!(whole, boxed, "{projection} {lo:?}");
            }
            assert!(seen, "{projection} {lo:?}: in neither view");
            // Resetting every voxel empties the blocks of a volume that is otherwise empty.
            for i in (0..geom.len()).filter(|&i| density[i] > 0.0) {
                sparse.reset(geom.coords(i));
            }
            assert!(sparse.max.iter().all(|&m| m == 0.0));
        }
    }
}

#[test]
fn pac_scores_small_parts_when_parts_are_allowed_and_drops_them_for_one_part() {
    // A correct small part (a cube of 5³ = 125 voxels) under the released code's size limit,
    // 0.1% of the 64³ grid (262 voxels): a one-part print drops it unscored, a design whose
    // parts are allowed scores it and keeps it (the paper's PAC has no size limit).
    let cfg = |single_part: bool| {
        let mut c = DesignConfig {
            grid: 64,
            ..Default::default()
        };
        c.mesh.single_part = single_part;
        c
    };
    assert_eq!(PacConfig::default().size_limits(true), (0.001, 0.001));
    assert_eq!(PacConfig::default().size_limits(false), (0.0, 0.0));
    let set = PacConfig {
        min_size: Some(0.01),
        ..Default::default()
    };
    assert_eq!(set.size_limits(false), (0.01, 0.0));
    for single_part in [true, false] {
        let o = common::problem_for(
            common::scene(Projection::Perspective),
            cfg(single_part),
            &|g| {
                let big = common::cube(g, 12, 32);
                (0..g.len())
                    .map(|i| {
                        let small = g.coords(i).iter().all(|&c| (40..45).contains(&c));
                        big[i].max(small as u8 as f32)
                    })
                    .collect()
            },
        );
        let problem = o.problem();
        let geom = o.geom;
        let mut field = DesignField::new(geom, &o.cfg.field, 1);
        for i in 0..geom.len() {
            let c = geom.coords(i);
            let solid = c.iter().all(|&c| (12..32).contains(&c))
                || c.iter().all(|&c| (40..45).contains(&c));
            field.logits[i] = if solid { 5.0 } else { -8.0 };
        }
        let p = DensityParams {
            t1: 1.0,
            t2: 1.0,
            b: 0.0,
        };
        let (mut occ, mut dens) = (Vec::new(), Vec::new());
        field.evaluate(p, &mut occ, &mut dens);
        let report = run_pac(&problem, &mut field, &dens, 0.15, &dens, 0);
        let small_kept = field.logits[geom.index(42, 42, 42)] == 5.0;
        if single_part {
            assert_eq!((report.scored, report.too_small), (1, 1), "{report:?}");
            assert!(!small_kept, "{report:?}");
        } else {
            assert_eq!(
                (report.scored, report.too_small, report.kept),
                (2, 0, 2),
                "{report:?}"
            );
            assert!(small_kept, "{report:?}");
        }
    }
}
