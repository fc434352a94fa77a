//! The rasterised mesh masks (`scenes::mesh_silhouette`, what the optimizer measures its mesh
//! with) agree with the path tracer's tag AOVs, including the mirror disk's edge and the
//! object hiding part of its own reflection.

use glam::Vec3;
use pathtracer::{render_camera, RenderSettings};
use scenes::{mesh_silhouette, Scene, TriangleMesh, ViewKind, ViewerAngle};
use std::path::Path;

fn scene() -> Scene {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../scenes/desk_mirror.toml");
    Scene::load(Path::new(path)).unwrap()
}

/// A block, a thin bar (2 mm, about 3 pixels here) and a small cube apart: thin strokes
/// and several parts, as designs have.
fn shapes(o: Vec3) -> TriangleMesh {
    let mut m = TriangleMesh::cuboid(
        o + Vec3::new(-0.02, -0.02, -0.01),
        o + Vec3::new(0.0, 0.01, 0.01),
        None,
    );
    for (lo, hi) in [
        (
            Vec3::new(0.005, -0.03, -0.001),
            Vec3::new(0.007, 0.03, 0.001),
        ),
        (
            Vec3::new(0.015, 0.015, -0.005),
            Vec3::new(0.025, 0.025, 0.005),
        ),
    ] {
        let part = TriangleMesh::cuboid(o + lo, o + hi, None);
        let base = m.positions.len() as u32;
        m.positions.extend(part.positions);
        m.triangles
            .extend(part.triangles.iter().map(|t| t.map(|v| v + base)));
    }
    m
}

fn agreement(
    scene: &Scene,
    mesh: &TriangleMesh,
    angle: &ViewerAngle,
    kind: ViewKind,
) -> (f64, usize) {
    let size = 96;
    let mut camera = scene.camera(kind, angle);
    camera.width = size;
    camera.height = size;
    let settings = RenderSettings {
        spp: 16,
        ..RenderSettings::default()
    };
    let film = render_camera(scene, mesh, &camera, &settings);
    let tag = match kind {
        ViewKind::Mirror => &film.aovs.tag_mirror,
        _ => &film.aovs.tag_direct,
    };
    let traced: Vec<bool> = tag.iter().map(|&t| t > 0.5).collect();
    let raster = mesh_silhouette(scene, mesh, angle, kind, size, size);
    let both = traced
        .iter()
        .zip(&raster)
        .filter(|(a, b)| **a && **b)
        .count();
    let either = traced
        .iter()
        .zip(&raster)
        .filter(|(a, b)| **a || **b)
        .count();
    (both as f64 / either.max(1) as f64, either)
}

#[test]
fn rasterised_masks_match_the_tags_at_the_nominal_view() {
    let s = scene();
    let mesh = shapes(s.object.center);
    let angle = scenes::centre_angle(&s.viewer);
    for kind in [ViewKind::Direct, ViewKind::Mirror] {
        let (iou, pixels) = agreement(&s, &mesh, &angle, kind);
        assert!(pixels > 300, "{kind:?}: only {pixels} pixels");
        assert!(iou > 0.97, "{kind:?}: rasterised vs traced IoU {iou}");
    }
}

#[test]
fn rasterised_mirror_mask_knows_the_disk_and_the_blocked_reflection() {
    let s = scene();
    let mesh = shapes(s.object.center);
    // Low: the object hides part of its own reflection. At 10° ignoring that drops the
    // agreement to 0.95, so this bound needs the blocked-reflection rule.
    let low = ViewerAngle::new(0, 10.0, 0.0);
    let (iou, _) = agreement(&s, &mesh, &low, ViewKind::Mirror);
    assert!(iou > 0.97, "blocked reflection: IoU {iou}");
    // A mirror that only shows part of the reflection.
    let mut small = s.clone();
    small.mirror.radius = 0.012;
    let nominal = scenes::centre_angle(&s.viewer);
    let (iou, pixels) = agreement(&small, &mesh, &nominal, ViewKind::Mirror);
    assert!(pixels > 100);
    // Edge pixels of the disk differ (the tags average jittered samples): a looser bound.
    assert!(iou > 0.94, "small disk: IoU {iou}");
    // The small disk does cut the reflection.
    let full = mesh_silhouette(&s, &mesh, &nominal, ViewKind::Mirror, 96, 96);
    let cut = mesh_silhouette(&small, &mesh, &nominal, ViewKind::Mirror, 96, 96);
    assert!(cut.iter().filter(|&&m| m).count() < full.iter().filter(|&&m| m).count() * 9 / 10);
}
