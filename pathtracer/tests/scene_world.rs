//! A [`SceneWorld`] built once renders what [`render_scene`] renders with its own world
//! build, value for value, for renders with other sampling settings too (`mia verify` renders
//! the sampled angles and then the metrics-only nominal view in one world); settings that
//! change the world itself are refused with a message. About 0.5 s (48² views, a box).

use glam::Vec3;
use pathtracer::{
    read_aovs, render_scene, AdaptiveSampling, MirrorCoating, RenderSettings, Sampling, SceneWorld,
};
use scenes::{sample_angles, Scene, TriangleMesh, ViewKind};
use std::path::Path;

fn scene() -> Scene {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../scenes/desk_mirror.toml");
    Scene::load(Path::new(path)).unwrap()
}

#[test]
fn one_world_renders_as_separate_builds_do() {
    let scene = scene();
    let o = scene.object.center;
    let mesh = TriangleMesh::cuboid(
        o + Vec3::new(-0.02, -0.03, -0.01),
        o + Vec3::new(0.02, 0.01, 0.01),
        None,
    );
    let angles = sample_angles(&scene.viewer, 2, 0);
    let base = RenderSettings {
        spp: 8,
        size: Some([48, 48]),
        ..RenderSettings::from_scene(&scene)
    };
    // A second render as verify's nominal view: adaptive, no radiance, other angles.
    let metrics_only = RenderSettings {
        sampling: Sampling::Adaptive(AdaptiveSampling {
            radiance_min_spp: 0,
            ..Default::default()
        }),
        ..base.clone()
    };
    let tmp = tempfile::tempdir().unwrap();
    let world = SceneWorld::build(&scene, &mesh, None, &base).unwrap();
    let cases = [
        (&base, &angles[..], "fixed"),
        (&metrics_only, &angles[1..], "metrics"),
    ];
    for (settings, angles, name) in cases {
        let views = [ViewKind::Direct, ViewKind::Mirror];
        let shared = world
            .render_scene(
                &scene,
                angles,
                &views,
                settings,
                &tmp.path().join(format!("{name}-shared")),
                false,
            )
            .unwrap();
        let own = render_scene(
            &scene,
            &mesh,
            angles,
            &views,
            settings,
            &tmp.path().join(format!("{name}-own")),
            false,
        )
        .unwrap();
        assert_eq!(shared.outputs.len(), own.outputs.len());
        assert_eq!(shared.mesh_triangles, own.mesh_triangles);
        for (a, b) in shared.outputs.iter().zip(&own.outputs) {
            assert_eq!(a.samples, b.samples, "{name}");
            let (x, y) = (read_aovs(&a.exr).unwrap(), read_aovs(&b.exr).unwrap());
            assert_eq!(x.rgb, y.rgb, "{name}");
            assert_eq!(x.tag_direct, y.tag_direct, "{name}");
            assert_eq!(x.tag_mirror, y.tag_mirror, "{name}");
            assert_eq!(x.albedo, y.albedo, "{name}");
            let seen = x.tag_direct.iter().chain(&x.tag_mirror).any(|&t| t > 0.5);
            assert!(seen, "{name}: the box is seen");
        }
    }
    // What the world holds cannot change between its renders.
    let other = RenderSettings {
        mirror_coating: MirrorCoating::Silver,
        ..base.clone()
    };
    let err = world
        .render_scene(
            &scene,
            &angles,
            &[ViewKind::Direct],
            &other,
            tmp.path(),
            false,
        )
        .unwrap_err()
        .to_string();
    assert!(err.contains("mirror coating"), "{err}");
}
