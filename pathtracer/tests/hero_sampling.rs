//! The hero view's own noise target (`AdaptiveSampling::hero_noise_target`, `mia verify`'s
//! default 0.1): in `render_scene` the hero view takes more path samples and comes out less
//! noisy, the direct and mirror views are rendered exactly as without it, and render.json
//! says so. About 1 s of rendering on two cores (64² views, a small box).

use glam::Vec3;
use pathtracer::{read_aovs, render_scene, AdaptiveSampling, RenderSettings, Sampling};
use scenes::{sample_angles, Scene, TriangleMesh, ViewKind};
use std::path::Path;

fn scene() -> Scene {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../scenes/desk_mirror.toml");
    Scene::load(Path::new(path)).unwrap()
}

/// Mean over lit pixels of the relative standard error of the rgb mean (from the EXR's
/// variance layer: the variance of each pixel's mean).
fn relative_error(path: &Path) -> f64 {
    let aovs = read_aovs(path).unwrap();
    let (mut sum, mut n) = (0.0, 0usize);
    for (rgb, var) in aovs.rgb.iter().zip(&aovs.variance) {
        let y = (rgb[0] + rgb[1] + rgb[2]) as f64;
        if y > 1e-3 {
            sum += ((var[0] + var[1] + var[2]) as f64).sqrt() / y;
            n += 1;
        }
    }
    assert!(n > 1000, "too few lit pixels: {n}");
    sum / n as f64
}

#[test]
fn hero_noise_target_gives_the_hero_view_more_samples_only() {
    let scene = scene();
    let o = scene.object.center;
    let mesh = TriangleMesh::cuboid(
        o + Vec3::new(-0.02, -0.03, -0.01),
        o + Vec3::new(0.02, 0.01, 0.01),
        None,
    );
    let angles = sample_angles(&scene.viewer, 1, 0);
    let views = [ViewKind::Direct, ViewKind::Hero];
    let render = |hero: Option<f32>, dir: &Path| {
        let settings = RenderSettings {
            spp: 32,
            size: Some([64, 64]),
            sampling: Sampling::Adaptive(AdaptiveSampling {
                hero_noise_target: hero,
                ..Default::default()
            }),
            ..RenderSettings::from_scene(&scene)
        };
        render_scene(&scene, &mesh, &angles, &views, &settings, dir, false).unwrap()
    };
    let tmp = tempfile::tempdir().unwrap();
    let (plain_dir, hero_dir) = (tmp.path().join("plain"), tmp.path().join("hero"));
    let plain = render(None, &plain_dir);
    let hero = render(Some(0.1), &hero_dir);
    let by_view = |s: &pathtracer::RenderSummary, v: ViewKind| {
        s.outputs.iter().find(|o| o.view == v).unwrap().clone()
    };
    // The direct view is the same render, value for value.
    let (pd, hd) = (
        by_view(&plain, ViewKind::Direct),
        by_view(&hero, ViewKind::Direct),
    );
    assert_eq!(pd.samples, hd.samples);
    let (a, b) = (read_aovs(&pd.exr).unwrap(), read_aovs(&hd.exr).unwrap());
    assert_eq!(a.rgb, b.rgb);
    // The hero view takes clearly more samples (0.25 → 0.1 is 6.25× by the square law, the
    // cap of 32 and the first pass of 4 keep it below that) and is clearly less noisy.
    let (ph, hh) = (
        by_view(&plain, ViewKind::Hero),
        by_view(&hero, ViewKind::Hero),
    );
    assert!(
        hh.samples.mean_spp > 2.0 * ph.samples.mean_spp,
        "hero spp {} vs {}",
        hh.samples.mean_spp,
        ph.samples.mean_spp
    );
    assert!(hh.samples.mean_spp < 32.0);
    let (ep, eh) = (relative_error(&ph.exr), relative_error(&hh.exr));
    assert!(eh < 0.7 * ep, "hero relative error {eh} vs {ep}");
    // render.json says so, in words and parameters.
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&hero.render_json).unwrap()).unwrap();
    assert!(json["sampling"]
        .as_str()
        .unwrap()
        .contains("the hero view to 0.1"));
    let e = json["settings"]["sampling"]["hero_noise_target"]
        .as_f64()
        .unwrap();
    assert!((e - 0.1).abs() < 1e-6, "{e}");
    let plain_json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&plain.render_json).unwrap()).unwrap();
    assert!(!plain_json["sampling"].as_str().unwrap().contains("hero"));
}
