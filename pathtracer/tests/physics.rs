//! Analytic and reference tests of the renderer (DESIGN.md §9): white furnace, irradiance
//! from a rectangle, mirror geometry and reflectance, tags against analytic projections,
//! thread-count independence, Mitsuba's max_depth meaning, and refusal of bad input.

use glam::Vec3;
use pathtracer::{
    build_world, mesh_warnings, render_camera, render_scene, render_world, RenderSettings,
};
use scenes::{sample_angles, Camera, Projection, Scene, TriangleMesh, ViewKind};
use std::path::Path;

const DESK: &str = include_str!("../../scenes/desk_mirror.toml");

fn scene(text: &str) -> Scene {
    Scene::parse(text, Path::new("test.toml")).unwrap()
}

/// A minimal scene: mirror, object volume, viewer, and the given extra TOML.
fn bare_scene(mirror: &str, extra: &str) -> Scene {
    scene(&format!(
        "[mirror]\n{mirror}\n[object]\ncenter = [0.0, 0.0, 0.3]\nextent = 0.1\n\
         [viewer]\ndistance = 1.0\nelevation = [20.0, 20.0]\nazimuth = [0.0, 0.0]\nframe = 0.2\n\
         image_size = [32, 32]\n{extra}"
    ))
}

fn mean(v: &[[f32; 3]], k: usize) -> f64 {
    v.iter().map(|x| x[k] as f64).sum::<f64>() / v.len() as f64
}

fn white_cube() -> TriangleMesh {
    TriangleMesh::cuboid(
        Vec3::new(-0.04, -0.04, 0.26),
        Vec3::new(0.04, 0.04, 0.34),
        Some([1.0, 1.0, 1.0]),
    )
}

fn furnace_scene() -> Scene {
    // A perfect mirror with a white back and a white cube in a uniform environment L = 0.7.
    bare_scene(
        "center = [0.0, 0.0, 0.0]\nnormal = [0.0, 0.0, 1.0]\nradius = 0.15\n\
         reflectance = [1.0, 1.0, 1.0]\nback_color = [1.0, 1.0, 1.0]",
        "[environment]\nradiance = [0.7, 0.7, 0.7]",
    )
}

fn furnace_camera(s: &Scene, size: u32) -> Camera {
    Camera {
        position: Vec3::new(0.15, 0.25, 1.0),
        look_at: Vec3::new(0.0, 0.0, 0.15),
        up: Vec3::Y,
        projection: Projection::Perspective,
        fov_x_deg: 30.0,
        ortho_width: 1.0,
        width: size,
        height: s.viewer.image_size[1].min(size),
    }
}

#[test]
fn white_furnace_without_roulette_is_exact() {
    // Albedo 1 everywhere and no path cut short: every sample carries exactly L.
    let s = furnace_scene();
    let settings = RenderSettings {
        spp: 8,
        max_depth: 1000,
        rr_depth: 1000,
        ..Default::default()
    };
    let film = render_camera(&s, &white_cube(), &furnace_camera(&s, 32), &settings);
    let covered = film.aovs.tag_direct.iter().filter(|&&t| t > 0.0).count();
    assert!(
        covered > 50,
        "the cube must fill part of the image: {covered}"
    );
    for (i, c) in film.aovs.rgb.iter().enumerate() {
        for &x in c {
            assert!((x - 0.7).abs() < 1e-5, "pixel {i}: {c:?}");
        }
    }
}

#[test]
fn white_furnace_with_roulette_within_computed_noise() {
    // With Russian roulette from the first bounce the estimator is unbiased but noisy: the
    // image mean must lie within 4 standard errors, computed from the per-pixel variance of
    // the mean (the pixels are independent, so the variance of the image mean is
    // Σ var_i / N²).
    let s = furnace_scene();
    let settings = RenderSettings {
        spp: 16,
        max_depth: 1000,
        rr_depth: 1,
        ..Default::default()
    };
    let film = render_camera(&s, &white_cube(), &furnace_camera(&s, 32), &settings);
    let a = &film.aovs;
    let n = a.rgb.len() as f64;
    let m = mean(&a.rgb, 0);
    let se = (a.variance.iter().map(|v| v[0] as f64).sum::<f64>()).sqrt() / n;
    assert!(se > 0.0, "roulette must add noise");
    assert!((m - 0.7).abs() < 4.0 * se, "mean {m}, standard error {se}");
}

/// Differential-area to parallel-rectangle form factor, the rectangle (a × b) having one
/// corner straight above the point at height h.
fn form_factor_corner(a: f64, b: f64, h: f64) -> f64 {
    let (x, y) = (a / h, b / h);
    let (sx, sy) = ((1.0 + x * x).sqrt(), (1.0 + y * y).sqrt());
    (x / sx * (y / sx).atan() + y / sy * (x / sy).atan()) / (2.0 * std::f64::consts::PI)
}

#[test]
fn irradiance_from_a_rectangle_matches_the_form_factor() {
    // A grey table top lit by a 1.6 × 1.2 m panel 0.25 m above it, its corner straight above
    // the measured point; direct light only (max_depth 2: camera ray plus one light segment).
    // The panel is large and close, so BSDF sampling carries a good part of the MIS estimate:
    // a wrong weight on either strategy shifts the mean by many standard errors.
    // Outgoing radiance L_o = ρ/π · E with E = L_e · π · F, so L_o = ρ · L_e · F.
    let s = bare_scene(
        "center = [5.0, 1.0, -5.0]\nnormal = [0.0, 0.0, 1.0]\nradius = 0.05",
        "[table]\ntop_center = [0.0, 0.0, 0.0]\nsize = [4.0, 4.0]\ncolor = [0.5, 0.5, 0.5]\n\
         [[lights]]\ncenter = [0.8, 0.25, 0.6]\nsize = [1.6, 1.2]\nnormal = [0.0, -1.0, 0.0]\n\
         up = [0.0, 0.0, 1.0]\nradiance = [2.0, 3.0, 4.0]",
    );
    let camera = Camera {
        position: Vec3::new(0.0, 0.2, 0.0),
        look_at: Vec3::ZERO,
        up: Vec3::Z,
        projection: Projection::Orthographic,
        fov_x_deg: 1.0,
        // A 10 µm patch: the irradiance varies by far less than the noise over it.
        ortho_width: 1e-5,
        width: 16,
        height: 16,
    };
    // The mesh stays out of the way, far off to the side.
    let mesh = TriangleMesh::cuboid(Vec3::splat(8.0), Vec3::splat(8.1), None);
    let settings = RenderSettings {
        spp: 256,
        max_depth: 2,
        ..Default::default()
    };
    let film = render_camera(&s, &mesh, &camera, &settings);
    let f = form_factor_corner(1.6, 1.2, 0.25);
    let n = film.aovs.rgb.len() as f64;
    for (k, le) in [2.0f64, 3.0, 4.0].into_iter().enumerate() {
        let expected = 0.5 * le * f;
        let m = mean(&film.aovs.rgb, k);
        let se = film
            .aovs
            .variance
            .iter()
            .map(|v| v[k] as f64)
            .sum::<f64>()
            .sqrt()
            / n;
        assert!(se > 0.0 && se < 0.01 * expected, "se {se}");
        assert!(
            (m - expected).abs() < 3.0 * se,
            "channel {k}: {m} vs {expected} (3 SE = {})",
            3.0 * se
        );
    }
}

fn marker_scene(reflectance: f32) -> Scene {
    // A mirror at z = 0 facing +z; a small emitter 0.3 m in front facing it.
    bare_scene(
        &format!(
            "center = [0.0, 0.0, 0.0]\nnormal = [0.0, 0.0, 1.0]\nradius = 0.2\n\
             reflectance = [{reflectance}, {reflectance}, {reflectance}]"
        ),
        "[[lights]]\ncenter = [0.05, -0.04, 0.3]\nsize = [0.01, 0.01]\nnormal = [0.0, 0.0, -1.0]\n\
         radiance = [50.0, 50.0, 50.0]",
    )
}

fn marker_camera() -> Camera {
    Camera {
        position: Vec3::new(-0.1, 0.15, 1.0),
        look_at: Vec3::ZERO,
        up: Vec3::Y,
        projection: Projection::Perspective,
        fov_x_deg: 30.0,
        ortho_width: 1.0,
        width: 96,
        height: 96,
    }
}

#[test]
fn mirror_reflects_a_marker_where_geometry_predicts() {
    let s = marker_scene(0.9);
    let mesh = TriangleMesh::cuboid(Vec3::splat(8.0), Vec3::splat(8.1), None);
    let settings = RenderSettings {
        spp: 16,
        max_depth: 2,
        ..Default::default()
    };
    let cam = marker_camera();
    let film = render_camera(&s, &mesh, &cam, &settings);
    let a = &film.aovs;
    // Radiance-weighted centroid of the image (everything else is black).
    let (mut sx, mut sy, mut sw) = (0.0f64, 0.0f64, 0.0f64);
    for y in 0..a.height {
        for x in 0..a.width {
            let l = a.rgb[y * a.width + x][1] as f64;
            sx += l * (x as f64 + 0.5);
            sy += l * (y as f64 + 0.5);
            sw += l;
        }
    }
    assert!(sw > 0.0, "the reflection is not visible");
    let plane = s.mirror_plane();
    let virtual_marker = plane.reflect_point(s.lights[0].center);
    let (px, py) = cam.project(virtual_marker).unwrap();
    let (cx, cy) = (sx / sw, sy / sw);
    assert!(
        (cx - px as f64).abs() < 0.5 && (cy - py as f64).abs() < 0.5,
        "centroid ({cx:.2}, {cy:.2}) vs predicted ({px:.2}, {py:.2})"
    );
    // The marker itself (not its reflection) faces away from the camera and is black there.
    let (dx, dy) = cam.project(s.lights[0].center).unwrap();
    let i = dy as usize * a.width + dx as usize;
    assert_eq!(a.rgb[i], [0.0; 3], "direct view of the marker's back");
}

#[test]
fn mirror_reflectance_scales_reflected_radiance() {
    let mesh = TriangleMesh::cuboid(Vec3::splat(8.0), Vec3::splat(8.1), None);
    let settings = RenderSettings {
        spp: 8,
        max_depth: 2,
        ..Default::default()
    };
    let total = |rho: f32| {
        let f = render_camera(&marker_scene(rho), &mesh, &marker_camera(), &settings);
        f.aovs.rgb.iter().map(|c| c[0] as f64).sum::<f64>()
    };
    let (full, half) = (total(0.9), total(0.45));
    assert!(full > 0.0);
    // Same seeds, same paths: the ratio is exact up to rounding.
    assert!((half / full - 0.5).abs() < 1e-5, "{half} / {full}");
    // And the reflected radiance is ρ·L_e: the brightest pixel is fully covered by the marker.
    let f = render_camera(&marker_scene(0.9), &mesh, &marker_camera(), &settings);
    let peak = f.aovs.rgb.iter().map(|c| c[0]).fold(0.0f32, f32::max);
    assert!((peak - 0.9 * 50.0).abs() < 1e-3, "{peak}");
}

/// Convex hull (counter-clockwise) of 2D points, Andrew's monotone chain.
fn hull(mut p: Vec<(f64, f64)>) -> Vec<(f64, f64)> {
    p.sort_by(|a, b| a.partial_cmp(b).unwrap());
    let cross = |o: (f64, f64), a: (f64, f64), b: (f64, f64)| {
        (a.0 - o.0) * (b.1 - o.1) - (a.1 - o.1) * (b.0 - o.0)
    };
    let mut h: Vec<(f64, f64)> = Vec::new();
    for pass in 0..2 {
        let start = h.len();
        let iter: Box<dyn Iterator<Item = &(f64, f64)>> = if pass == 0 {
            Box::new(p.iter())
        } else {
            Box::new(p.iter().rev())
        };
        for &q in iter {
            while h.len() >= start + 2 && cross(h[h.len() - 2], h[h.len() - 1], q) <= 0.0 {
                h.pop();
            }
            h.push(q);
        }
        h.pop();
    }
    h
}

/// Signed distance in pixels from a point to the hull's boundary (negative inside).
fn hull_distance(h: &[(f64, f64)], q: (f64, f64)) -> f64 {
    let mut inside = true;
    let mut d = f64::INFINITY;
    for i in 0..h.len() {
        let (a, b) = (h[i], h[(i + 1) % h.len()]);
        let (ex, ey) = (b.0 - a.0, b.1 - a.1);
        let (qx, qy) = (q.0 - a.0, q.1 - a.1);
        let t = ((qx * ex + qy * ey) / (ex * ex + ey * ey)).clamp(0.0, 1.0);
        d = d.min(((qx - t * ex).powi(2) + (qy - t * ey).powi(2)).sqrt());
        // Image y points down, so the hull's "counter-clockwise" is clockwise on screen;
        // inside means the same side of every edge.
        if ex * qy - ey * qx < 0.0 {
            inside = false;
        }
    }
    let all_other_side = (0..h.len()).all(|i| {
        let (a, b) = (h[i], h[(i + 1) % h.len()]);
        (b.0 - a.0) * (q.1 - a.1) - (b.1 - a.1) * (q.0 - a.0) <= 0.0
    });
    if inside || all_other_side {
        -d
    } else {
        d
    }
}

#[test]
fn tags_match_analytic_projections_of_a_cube() {
    let s = scene(DESK);
    let o = s.object.center;
    let half = 0.025;
    let cube = TriangleMesh::cuboid(
        o - Vec3::splat(half),
        o + Vec3::splat(half),
        Some([0.8, 0.2, 0.1]),
    );
    let angle = sample_angles(&s.viewer, 1, 0)[0];
    let settings = RenderSettings {
        spp: 8,
        max_depth: 1,
        size: Some([128, 128]),
        ..Default::default()
    };
    let world = build_world(&s, &cube, &settings);
    let plane = s.mirror_plane();
    for kind in [ViewKind::Direct, ViewKind::Mirror] {
        let cam = settings.camera(&s, kind, &angle);
        let film = render_world(&world, &cam, &settings, 1);
        let corners: Vec<(f64, f64)> = scenes::ObjectVolume {
            center: o,
            extent: 2.0 * half,
        }
        .corners()
        .iter()
        .map(|&c| {
            let c = if kind == ViewKind::Mirror {
                plane.reflect_point(c)
            } else {
                c
            };
            let (x, y) = cam.project(c).unwrap();
            (x as f64, y as f64)
        })
        .collect();
        let h = hull(corners);
        let tag = if kind == ViewKind::Direct {
            &film.aovs.tag_direct
        } else {
            &film.aovs.tag_mirror
        };
        let other = if kind == ViewKind::Direct {
            &film.aovs.tag_mirror
        } else {
            &film.aovs.tag_direct
        };
        let (mut inside, mut wrong) = (0, 0);
        for y in 0..film.aovs.height {
            for x in 0..film.aovs.width {
                let i = y * film.aovs.width + x;
                let d = hull_distance(&h, (x as f64 + 0.5, y as f64 + 0.5));
                let expected = d < 0.0;
                inside += expected as usize;
                // Pixels within one pixel of the outline are partly covered: skipped.
                if d.abs() > 1.0 && (tag[i] > 0.5) != expected {
                    wrong += 1;
                }
                if kind == ViewKind::Mirror {
                    // The albedo of a tagged pixel is the cube's stored colour.
                    if tag[i] == 1.0 {
                        let a = film.aovs.albedo[i];
                        assert!((a[0] - 0.8).abs() < 1e-5 && (a[2] - 0.1).abs() < 1e-5);
                    }
                }
            }
        }
        assert!(inside > 1000, "{kind}: cube covers only {inside} pixels");
        assert_eq!(
            wrong, 0,
            "{kind}: {wrong} interior pixels disagree with the projection"
        );
        // The direct view must not see the cube through the mirror at its centre, and vice versa.
        let centre = (film.aovs.height / 2) * film.aovs.width + film.aovs.width / 2;
        assert_eq!(other[centre], 0.0, "{kind}");
    }
}

#[test]
fn same_seed_same_image_for_one_and_two_threads() {
    let s = scene(DESK);
    let o = s.object.center;
    let cube = TriangleMesh::cuboid(
        o - Vec3::splat(0.03),
        o + Vec3::splat(0.03),
        Some([0.3, 0.6, 0.9]),
    );
    let angle = sample_angles(&s.viewer, 1, 0)[0];
    let settings = RenderSettings {
        spp: 4,
        size: Some([48, 40]),
        seed: 17,
        tile_size: 8,
        ..Default::default()
    };
    let cam = settings.camera(&s, ViewKind::Hero, &angle);
    let run = |threads: usize| {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap();
        pool.install(|| render_camera(&s, &cube, &cam, &settings))
            .aovs
    };
    let (a, b) = (run(1), run(2));
    assert_eq!(a, b);
    let other_seed = render_camera(
        &s,
        &cube,
        &cam,
        &RenderSettings {
            seed: 18,
            ..settings.clone()
        },
    )
    .aovs;
    assert_ne!(a.rgb, other_seed.rgb, "the seed must matter");
}

#[test]
fn max_depth_has_mitsubas_meaning() {
    // max_depth 1: only emitters seen directly, so a view of the object in the lit room is
    // black; 2 adds direct light; more depth adds indirect light (never less).
    let s = scene(DESK);
    let o = s.object.center;
    let cube = TriangleMesh::cuboid(
        o - Vec3::splat(0.03),
        o + Vec3::splat(0.03),
        Some([0.5, 0.5, 0.5]),
    );
    let angle = sample_angles(&s.viewer, 1, 0)[0];
    let base = RenderSettings {
        spp: 4,
        size: Some([24, 24]),
        ..Default::default()
    };
    let cam = base.camera(&s, ViewKind::Direct, &angle);
    let world = build_world(&s, &cube, &base);
    let total = |d: u32| {
        let f = render_world(
            &world,
            &cam,
            &RenderSettings {
                max_depth: d,
                ..base.clone()
            },
            0,
        );
        f.aovs.rgb.iter().map(|c| c[1] as f64).sum::<f64>()
    };
    assert_eq!(total(1), 0.0);
    let (d2, d8) = (total(2), total(8));
    assert!(d2 > 0.0 && d8 > d2 * 1.05, "{d2} {d8}");
}

#[test]
fn bad_input_is_refused_and_odd_meshes_are_warned_about() {
    let s = scene(DESK);
    let dir = tempfile::tempdir().unwrap();
    let angles = sample_angles(&s.viewer, 1, 0);
    let mut nan = TriangleMesh::cuboid(Vec3::ZERO, Vec3::ONE, None);
    nan.positions[3].z = f32::NAN;
    let e = render_scene(
        &s,
        &nan,
        &angles,
        &[ViewKind::Direct],
        &RenderSettings::default(),
        dir.path(),
        false,
    )
    .unwrap_err()
    .to_string();
    assert!(e.contains("vertex 3"), "{e}");
    let e = render_scene(
        &s,
        &TriangleMesh::default(),
        &angles,
        &[ViewKind::Direct],
        &RenderSettings::default(),
        dir.path(),
        false,
    )
    .unwrap_err()
    .to_string();
    assert!(e.contains("empty"), "{e}");
    let ok = TriangleMesh::cuboid(s.object.min(), s.object.max(), None);
    let e = render_scene(
        &s,
        &ok,
        &angles,
        &[ViewKind::Direct],
        &RenderSettings {
            spp: 0,
            ..Default::default()
        },
        dir.path(),
        false,
    )
    .unwrap_err()
    .to_string();
    assert!(e.contains("spp"), "{e}");

    let w = mesh_warnings(&s, &ok);
    assert_eq!(w.len(), 1, "{w:?}");
    assert!(w[0].contains("no vertex colours"));
    // A slab through the mirror (10 mm behind it) and out of the room (0.5 m beyond the wall).
    let through = TriangleMesh::cuboid(
        Vec3::new(-0.02, 0.8, s.mirror.center.z - 0.01),
        Vec3::new(0.02, 0.85, 0.0),
        Some([1.0; 3]),
    );
    let w = mesh_warnings(&s, &through);
    assert!(
        w.iter()
            .any(|m| m.contains("intersects the mirror") && m.contains("10.00 mm")),
        "{w:?}"
    );
    let out = TriangleMesh::cuboid(
        Vec3::new(1.9, 1.0, 0.0),
        Vec3::new(2.5, 1.1, 0.1),
        Some([1.0; 3]),
    );
    let w = mesh_warnings(&s, &out);
    assert!(
        w.iter()
            .any(|m| m.contains("leaves the room") && m.contains("500.0 mm")),
        "{w:?}"
    );
}

#[test]
fn fit_scales_and_centres_a_foreign_mesh_into_the_design_volume() {
    let s = scene(DESK);
    // A 2 m × 1 m × 0.5 m box somewhere else, as a foreign tool might export it.
    let foreign = TriangleMesh::cuboid(Vec3::new(3.0, -1.0, 2.0), Vec3::new(5.0, 0.0, 2.5), None);
    let fitted = pathtracer::fit_mesh(&foreign, &s.object);
    let (lo, hi) = fitted.bounds().unwrap();
    let size = hi - lo;
    assert!(
        (size.max_element() - s.object.extent).abs() < 1e-5,
        "{size}"
    );
    assert!((size.y / size.x - 0.5).abs() < 1e-4, "aspect kept");
    assert!(((lo + hi) * 0.5 - s.object.center).length() < 1e-5);
    assert!(mesh_warnings(&s, &fitted)
        .iter()
        .all(|w| w.contains("no vertex colours")));
}
