//! The `sa` baseline (shadow art, Mitra & Pauly 2009, `baselines/sa.rs`): on a consistent pair
//! (the renders of one solid) the deformation does nothing and `sa` is the visual hull; on an
//! inconsistent pair (a wide, short bar against a tall, narrow one) the inconsistent pixels
//! fall and the warp stays within its bound; bad settings are refused with the field named;
//! `run_design` records what the warp did in design.json.

use crate::common;

use optimizer::render::design_views;
use optimizer::{
    run_design, shadow_art, visual_hull, DesignConfig, DesignField, GridGeometry, Method, SaConfig,
    Target,
};
use scenes::Projection;

fn iou(a: &[f32], b: &[f32]) -> f32 {
    let (mut i, mut u) = (0usize, 0usize);
    for (&x, &y) in a.iter().zip(b) {
        let (x, y) = (x > 0.5, y > 0.5);
        i += (x && y) as usize;
        u += (x || y) as usize;
    }
    i as f32 / u.max(1) as f32
}

/// A target whose foreground is the pixel box `[x0, x1) × [y0, y1)` (shares of the frame).
fn box_target(w: u32, h: u32, x: [f32; 2], y: [f32; 2], name: &str) -> Target {
    let alpha: Vec<f32> = (0..w * h)
        .map(|k| {
            let (px, py) = ((k % w) as f32 / w as f32, (k / w) as f32 / h as f32);
            (px >= x[0] && px < x[1] && py >= y[0] && py < y[1]) as u8 as f32
        })
        .collect();
    common::target_from_alpha(&alpha, w, h, [0.8, 0.2, 0.1], name)
}

#[test]
fn a_consistent_pair_is_not_deformed_and_gives_the_visual_hull() {
    let scene = common::scene(Projection::Perspective);
    let cfg = DesignConfig {
        grid: 32,
        ..Default::default()
    };
    let geom = GridGeometry::new(&scene, cfg.grid);
    let (w, h) = cfg.render_size(scene.viewer.image_size);
    let spacing = scene.object.extent / cfg.points_per_side() as f32;
    let views = design_views(&scene, &scenes::centre_angle(&scene.viewer), w, h);
    let solid = common::cube(&geom, 9, 23);
    let alpha = common::render_alpha(&geom, &solid, &views, spacing);
    let ta = common::target_from_alpha(&alpha[0], w, h, [0.9, 0.1, 0.1], "direct");
    let tb = common::target_from_alpha(&alpha[1], w, h, [0.1, 0.2, 0.9], "mirror");
    let region = DesignField::new(geom, &cfg.field, 1).region;

    let sa = shadow_art(&geom, &region, &views, [&ta, &tb], &cfg.sa).unwrap();
    let r = &sa.report;
    for v in r.views {
        assert!(v.foreground_pixels > 50, "{r:?}");
        assert_eq!(
            (v.inconsistent_before, v.inconsistent_after),
            (0, 0),
            "{r:?}"
        );
        assert_eq!(v.max_displacement_px, 0.0, "{r:?}");
    }
    assert_eq!((r.steps, r.kept_step), (0, 0));
    assert_eq!(sa.targets[0].mask, ta.mask);
    assert_eq!(sa.targets[1].mask, tb.mask);
    let hull = visual_hull(&geom, &region, &views, [&ta, &tb]);
    let warped = visual_hull(&geom, &region, &views, [&sa.targets[0], &sa.targets[1]]);
    assert!(hull.iter().any(|&s| s));
    assert_eq!(warped, hull);
}

#[test]
fn an_inconsistent_pair_becomes_more_consistent_with_a_bounded_warp() {
    let scene = common::scene(Projection::Perspective);
    let cfg = DesignConfig {
        grid: 32,
        ..Default::default()
    };
    let geom = GridGeometry::new(&scene, cfg.grid);
    let (w, h) = cfg.render_size(scene.viewer.image_size);
    let views = design_views(&scene, &scenes::centre_angle(&scene.viewer), w, h);
    let region = DesignField::new(geom, &cfg.field, 1).region;
    // Direct: a wide, short bar. Mirror: a tall, narrow one. Rows of the tall bar that the
    // short bar's cone does not reach have no support.
    let ta = box_target(w, h, [0.25, 0.75], [0.42, 0.58], "wide");
    let tb = box_target(w, h, [0.4, 0.6], [0.15, 0.85], "tall");

    let sa = shadow_art(&geom, &region, &views, [&ta, &tb], &cfg.sa).unwrap();
    let r = &sa.report;
    let before: usize = r.views.iter().map(|v| v.inconsistent_before).sum();
    let after: usize = r.views.iter().map(|v| v.inconsistent_after).sum();
    let fg: usize = r.views.iter().map(|v| v.foreground_pixels).sum();
    assert!(before as f32 > 0.1 * fg as f32, "{r:?}");
    assert!((after as f32) < 0.5 * before as f32, "{r:?}");
    assert!(r.kept_step > 0 && r.steps <= cfg.sa.iters, "{r:?}");
    // Each node moves at most max_displacement · width per axis.
    let bound = cfg.sa.max_displacement * w as f32 * 2f32.sqrt();
    for v in r.views {
        assert!(v.max_displacement_px <= bound + 1e-3, "{r:?}");
        assert!(v.mean_displacement_px <= v.max_displacement_px, "{r:?}");
    }
    assert!(
        r.views.iter().any(|v| v.mean_displacement_px > 0.5),
        "{r:?}"
    );
    // The wide bar narrows into the support (IoU 0.45 with the original at the defaults)
    // but neither vanishes nor moves away; the consistent tall one stays as it was.
    let kept = iou(&sa.targets[0].mask, &ta.mask);
    let area = |t: &Target| t.mask.iter().filter(|&&m| m > 0.5).count() as f32;
    assert!(kept > 0.35, "IoU {kept}: {r:?}");
    assert!(area(&sa.targets[0]) > 0.4 * area(&ta), "{r:?}");
    assert!(iou(&sa.targets[1].mask, &tb.mask) > 0.95, "{r:?}");
    // The hull of the deformed pictures covers more of the wide one than the hull of the
    // originals covers of the original (the point of making them consistent).
    let warped = [&sa.targets[0], &sa.targets[1]];
    let before = coverage(
        &geom,
        &visual_hull(&geom, &region, &views, [&ta, &tb]),
        &views[0],
        &ta,
    );
    let after = coverage(
        &geom,
        &visual_hull(&geom, &region, &views, warped),
        &views[0],
        warped[0],
    );
    assert!(after > before + 0.1, "{before} → {after}: {r:?}");
}

/// Share of `target`'s foreground within a pixel of a voxel centre of `solid` seen in `view`.
fn coverage(
    geom: &GridGeometry,
    solid: &[bool],
    view: &optimizer::render::DesignView,
    target: &Target,
) -> f32 {
    let (w, h) = (target.width as i64, target.height as i64);
    let mut hit = vec![false; (w * h) as usize];
    for (i, _) in solid.iter().enumerate().filter(|(_, &s)| s) {
        let [x, y, z] = geom.coords(i);
        let p = geom.grid_to_world(glam::Vec3::new(x as f32, y as f32, z as f32));
        let Some((px, py)) = view.project(p) else {
            continue;
        };
        for dy in -1..=1 {
            for dx in -1..=1 {
                let (qx, qy) = (px as i64 + dx, py as i64 + dy);
                if (0..w).contains(&qx) && (0..h).contains(&qy) {
                    hit[(qy * w + qx) as usize] = true;
                }
            }
        }
    }
    let fg: Vec<usize> = (0..hit.len()).filter(|&k| target.mask[k] > 0.5).collect();
    fg.iter().filter(|&&k| hit[k]).count() as f32 / fg.len().max(1) as f32
}

#[test]
fn bad_settings_are_refused_with_the_field_named() {
    for (toml, field) in [
        ("[sa]\ncontrol_cells = 1\n", "sa.control_cells"),
        ("[sa]\nlr = 0.0\n", "sa.lr"),
        ("[sa]\nmax_displacement = 0.9\n", "sa.max_displacement"),
        ("[sa]\narap_weight = -1.0\n", "sa.arap_weight"),
    ] {
        let cfg = DesignConfig::from_toml(&format!("method = \"sa\"\n{toml}")).unwrap();
        let e = cfg.validate().unwrap_err().to_string();
        assert!(e.contains(field), "{toml}: {e}");
    }
    let e = DesignConfig::from_toml("[sa]\nitres = 3\n")
        .unwrap_err()
        .to_string();
    assert!(e.contains("itres"), "{e}");
    let cfg = DesignConfig {
        method: Method::Sa,
        sa: SaConfig {
            tolerance_px: f32::NAN,
            ..Default::default()
        },
        ..Default::default()
    };
    let tmp = tempfile::tempdir().unwrap();
    let (a, b) = dataset::demo::write_demo_pair(tmp.path(), 64).unwrap();
    let out = tmp.path().join("out");
    let e = run_design(
        &common::scene(Projection::Perspective),
        &a,
        &b,
        &cfg,
        &out,
        false,
    )
    .unwrap_err()
    .to_string();
    assert!(e.contains("sa.tolerance_px"), "{e}");
    assert!(!out.join("design.json").exists());
}

#[test]
fn a_design_records_what_the_warp_did() {
    let tmp = tempfile::tempdir().unwrap();
    let (a, b) = dataset::demo::write_demo_pair(tmp.path(), 128).unwrap();
    let mut scene = common::scene(Projection::Perspective);
    scene.source = Some(common::scene_path());
    let cfg = DesignConfig {
        grid: 24,
        method: Method::Sa,
        ..Default::default()
    };
    let out = tmp.path().join("sa");
    let s = run_design(&scene, &a, &b, &cfg, &out, false).unwrap();
    assert!(!s.method.designs_colour());
    let m = s.mesh.unwrap();
    assert!(m.watertight, "{m:?}");
    assert!(s.iou[0] > 0.5 && s.iou[1] > 0.5, "{:?}", s.iou);
    let j: serde_json::Value =
        serde_json::from_slice(&std::fs::read(out.join("design.json")).unwrap()).unwrap();
    assert_eq!(j["method"], "sa");
    let warp = &j["sa_warp"];
    for v in 0..2 {
        let r = &warp["views"][v];
        for key in [
            "foreground_pixels",
            "inconsistent_before",
            "inconsistent_after",
            "max_displacement_px",
            "mean_displacement_px",
        ] {
            assert!(r[key].is_number(), "{key}: {warp}");
        }
        assert!(r["inconsistent_after"].as_u64() <= r["inconsistent_before"].as_u64());
    }
    assert!(warp["steps"].as_u64().unwrap() <= cfg.sa.iters as u64);
}
