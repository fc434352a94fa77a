//! `mia verify`'s default sampling ([`pipeline::verify::verify_adaptive`]) renders the direct
//! and mirror pictures to a looser noise target than [`pathtracer::AdaptiveSampling`]'s
//! default (0.5 against 0.25): they take fewer path samples, their geometry AOVs (which the
//! metrics read) are bit-identical, their mean brightness is the same to within noise, the
//! hero view is the same render value for value, and render.json says so. About 1 s of
//! rendering on two cores (64² views, a small box).

use glam::Vec3;
use pathtracer::{read_aovs, render_scene, AdaptiveSampling, RenderSettings, Sampling};
use pipeline::verify::{verify_adaptive, HERO_NOISE_TARGET, PICTURE_NOISE_TARGET};
use scenes::{sample_angles, Scene, TriangleMesh, ViewKind};
use std::path::Path;

fn scene() -> Scene {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../scenes/desk_mirror.toml");
    Scene::load(Path::new(path)).unwrap()
}

fn mean_luminance(rgb: &[[f32; 3]]) -> f64 {
    rgb.iter().map(|c| (c[0] + c[1] + c[2]) as f64).sum::<f64>() / rgb.len() as f64
}

#[test]
fn verify_pictures_take_fewer_samples_with_the_same_geometry() {
    assert!(PICTURE_NOISE_TARGET > AdaptiveSampling::default().noise_target);
    let scene = scene();
    let o = scene.object.center;
    let mesh = TriangleMesh::cuboid(
        o + Vec3::new(-0.02, -0.03, -0.01),
        o + Vec3::new(0.02, 0.01, 0.01),
        None,
    );
    let angles = sample_angles(&scene.viewer, 1, 0);
    let views = [ViewKind::Direct, ViewKind::Mirror, ViewKind::Hero];
    let render = |a: AdaptiveSampling, dir: &Path| {
        let settings = RenderSettings {
            spp: 32,
            size: Some([64, 64]),
            sampling: Sampling::Adaptive(a),
            ..RenderSettings::from_scene(&scene)
        };
        render_scene(&scene, &mesh, &angles, &views, &settings, dir, false).unwrap()
    };
    let tmp = tempfile::tempdir().unwrap();
    let ours = verify_adaptive();
    assert_eq!(ours.noise_target, PICTURE_NOISE_TARGET);
    assert_eq!(ours.hero_noise_target, Some(HERO_NOISE_TARGET));
    // Session 7's verify sampling: everything as now but the pictures to 0.25.
    let before = AdaptiveSampling {
        noise_target: AdaptiveSampling::default().noise_target,
        ..ours
    };
    let new = render(ours, &tmp.path().join("new"));
    let old = render(before, &tmp.path().join("old"));
    let by_view = |s: &pathtracer::RenderSummary, v: ViewKind| {
        s.outputs.iter().find(|o| o.view == v).unwrap().clone()
    };
    for v in [ViewKind::Direct, ViewKind::Mirror] {
        let (n, b) = (by_view(&new, v), by_view(&old, v));
        let (an, ab) = (read_aovs(&n.exr).unwrap(), read_aovs(&b.exr).unwrap());
        // What the metrics read: bit-identical.
        assert_eq!(an.tag_direct, ab.tag_direct, "{v}");
        assert_eq!(an.tag_mirror, ab.tag_mirror, "{v}");
        assert_eq!(an.albedo, ab.albedo, "{v}");
        assert_eq!(an.depth, ab.depth, "{v}");
        assert_eq!(an.normal, ab.normal, "{v}");
        assert_eq!(n.samples.geometry, b.samples.geometry, "{v}");
        // The picture: clearly fewer samples, but at least the first pass's, and the same
        // brightness to within its noise.
        let first = ours.radiance_min_spp as f64;
        assert!(
            n.samples.mean_spp >= first && n.samples.mean_spp < 0.8 * b.samples.mean_spp,
            "{v}: {} vs {} path spp",
            n.samples.mean_spp,
            b.samples.mean_spp
        );
        let (mn, mb) = (mean_luminance(&an.rgb), mean_luminance(&ab.rgb));
        assert!(
            mb > 0.0 && (mn / mb - 1.0).abs() < 0.05,
            "{v}: mean {mn} vs {mb}"
        );
    }
    // The hero view keeps its own target: the same render.
    let (n, b) = (by_view(&new, ViewKind::Hero), by_view(&old, ViewKind::Hero));
    assert_eq!(n.samples, b.samples);
    assert_eq!(
        read_aovs(&n.exr).unwrap().rgb,
        read_aovs(&b.exr).unwrap().rgb
    );
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&new.render_json).unwrap()).unwrap();
    assert!(
        json["sampling"]
            .as_str()
            .unwrap()
            .contains("standard error is 0.5 of its value"),
        "{}",
        json["sampling"]
    );
}
