//! Which vertices of a mesh a view sees, and through which pixel: a depth-buffered
//! rasterisation of the mesh in the view's camera (the mirror view sees the mesh's
//! reflection, through the open part of the disk), then a depth test per vertex. The printed
//! colours come from it: a surface point is coloured from the picture of the view that sees
//! it (see the optimizer's `mesh::view_colours`).

use crate::camera::{Camera, Projection};
use crate::mesh::TriangleMesh;
use crate::silhouette::{for_each_covered_pixel, mirror_pixels_open};
use crate::{Scene, ViewKind, ViewerAngle};
use glam::Vec3;

/// Where a view sees one vertex.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SeenVertex {
    /// Row-major pixel index (row 0 at the top) the vertex projects into.
    pub pixel: usize,
    /// Cosine between the vertex normal and the direction to the camera (> 0): how squarely
    /// the view sees the surface there, i.e. how many pixels a patch of it covers.
    pub facing: f32,
}

/// For every vertex of `mesh`, where the view `kind` at `angle` (`width` × `height` pixels)
/// sees it, or `None` when it faces away, projects outside the frame (or outside the open
/// part of the mirror), or lies more than `depth_tolerance` metres behind the nearest
/// surface at its pixel. `normals` are outward unit vertex normals. The hero view is
/// treated as the direct view.
pub fn vertex_visibility(
    scene: &Scene,
    mesh: &TriangleMesh,
    normals: &[Vec3],
    angle: &ViewerAngle,
    kind: ViewKind,
    (width, height): (u32, u32),
    depth_tolerance: f32,
) -> Vec<Option<SeenVertex>> {
    let mut camera = scene.camera(kind, angle);
    camera.width = width;
    camera.height = height;
    match kind {
        ViewKind::Direct | ViewKind::Hero => {
            visible(&camera, mesh, normals, |p| p, |n| n, None, depth_tolerance)
        }
        ViewKind::Mirror => {
            let plane = scene.mirror_plane();
            let open = mirror_pixels_open(scene, &camera, mesh);
            visible(
                &camera,
                mesh,
                normals,
                |p| plane.reflect_point(p),
                |n| plane.reflect_direction(n),
                Some(&open),
                depth_tolerance,
            )
        }
    }
}

/// Distance along the camera ray (perspective: from the eye; orthographic: along the axis).
fn ray_distance(camera: &Camera, p: Vec3) -> f32 {
    let rel = p - camera.position;
    match camera.projection {
        Projection::Perspective => rel.length(),
        Projection::Orthographic => rel.dot(camera.basis().forward),
    }
}

/// The nearest surface under each pixel centre: the exact distance along the pixel's ray to
/// the covering triangle's plane, and that triangle (`u32::MAX` and infinity where none
/// covers it). `placed` are the mesh's vertices after `place`.
pub(crate) fn nearest_hits(
    camera: &Camera,
    mesh: &TriangleMesh,
    placed: &[Vec3],
    place: impl Fn(Vec3) -> Vec3,
) -> Vec<(f32, u32)> {
    let (w, h) = (camera.width as usize, camera.height as usize);
    let mut nearest = vec![(f32::INFINITY, u32::MAX); w * h];
    let prepared = camera.prepared();
    for_each_covered_pixel(camera, mesh, place, |t, x, y| {
        let [a, b, c] = mesh.triangles[t].map(|v| placed[v as usize]);
        let n = (b - a).cross(c - a);
        let ray = prepared.generate_ray(x as f32 + 0.5, y as f32 + 0.5);
        let denom = n.dot(ray.dir);
        if denom.abs() < 1e-20 {
            return;
        }
        let t_hit = n.dot(a - ray.origin) / denom;
        let slot = &mut nearest[y * w + x];
        if t_hit > 0.0 && t_hit < slot.0 {
            *slot = (t_hit, t as u32);
        }
    });
    nearest
}

fn visible(
    camera: &Camera,
    mesh: &TriangleMesh,
    normals: &[Vec3],
    place: impl Fn(Vec3) -> Vec3,
    place_normal: impl Fn(Vec3) -> Vec3,
    open: Option<&[bool]>,
    depth_tolerance: f32,
) -> Vec<Option<SeenVertex>> {
    let (w, h) = (camera.width as usize, camera.height as usize);
    let placed: Vec<Vec3> = mesh.positions.iter().map(|&p| place(p)).collect();
    let depth: Vec<f32> = nearest_hits(camera, mesh, &placed, &place)
        .into_iter()
        .map(|(t, _)| t)
        .collect();
    let forward = camera.basis().forward;
    let prepared = camera.prepared();
    placed
        .iter()
        .zip(normals)
        .map(|(&p, &n)| {
            let (px, py) = prepared.project(p)?;
            if px < 0.0 || py < 0.0 || px >= w as f32 || py >= h as f32 {
                return None;
            }
            let pixel = py as usize * w + px as usize;
            if open.is_some_and(|open| !open[pixel]) {
                return None;
            }
            let to_camera = match camera.projection {
                Projection::Perspective => (camera.position - p).normalize_or_zero(),
                Projection::Orthographic => -forward,
            };
            let facing = place_normal(n).dot(to_camera);
            if facing <= 0.0 || ray_distance(camera, p) > depth[pixel] + depth_tolerance {
                return None;
            }
            Some(SeenVertex { pixel, facing })
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::angles::centre_angle;

    fn scene() -> Scene {
        let path = concat!(env!("CARGO_MANIFEST_DIR"), "/desk_mirror.toml");
        Scene::load(std::path::Path::new(path)).unwrap()
    }

    fn normals(m: &TriangleMesh) -> Vec<Vec3> {
        let mut n = vec![Vec3::ZERO; m.positions.len()];
        for t in &m.triangles {
            let [a, b, c] = t.map(|i| m.positions[i as usize]);
            for &i in t {
                n[i as usize] += (b - a).cross(c - a);
            }
        }
        n.into_iter().map(|v| v.normalize_or_zero()).collect()
    }

    #[test]
    fn a_cube_shows_its_near_corner_and_hides_its_far_one() {
        let s = scene();
        let o = s.object.center;
        let cube = TriangleMesh::cuboid(o - Vec3::splat(0.01), o + Vec3::splat(0.01), None);
        let angle = centre_angle(&s.viewer);
        let n = normals(&cube);
        for kind in [ViewKind::Direct, ViewKind::Mirror] {
            let camera = s.camera(kind, &angle);
            let eye = match kind {
                ViewKind::Mirror => s.mirror_plane().reflect_point(camera.position),
                _ => camera.position,
            };
            let seen = vertex_visibility(&s, &cube, &n, &angle, kind, (128, 128), 1e-3);
            // The corner nearest the (virtual) eye is seen, the farthest is not.
            let dist = |i: usize| (cube.positions[i] - eye).length();
            let near = (0..8).min_by(|&a, &b| dist(a).total_cmp(&dist(b))).unwrap();
            let far = (0..8).max_by(|&a, &b| dist(a).total_cmp(&dist(b))).unwrap();
            assert!(seen[near].is_some(), "{kind:?}: near corner unseen");
            assert!(seen[far].is_none(), "{kind:?}: far corner seen");
            assert!(seen[near].unwrap().facing > 0.0);
        }
    }

    #[test]
    fn a_vertex_behind_a_wall_is_hidden() {
        let s = scene();
        let angle = centre_angle(&s.viewer);
        let camera = s.direct_camera(&angle);
        let o = s.object.center;
        // A small cube, and a large plate between it and the camera.
        let small = TriangleMesh::cuboid(o - Vec3::splat(0.002), o + Vec3::splat(0.002), None);
        let towards = (camera.position - o).normalize();
        let c = o + towards * 0.02;
        let plate = TriangleMesh::cuboid(c - Vec3::splat(0.015), c + Vec3::splat(0.015), None);
        let mut both = small.clone();
        let k = both.positions.len() as u32;
        both.positions.extend(plate.positions.iter().copied());
        both.triangles
            .extend(plate.triangles.iter().map(|t| t.map(|i| i + k)));
        let n = normals(&both);
        let alone = vertex_visibility(
            &s,
            &small,
            &normals(&small),
            &angle,
            ViewKind::Direct,
            (128, 128),
            1e-3,
        );
        assert!(alone.iter().any(Option::is_some));
        let seen = vertex_visibility(&s, &both, &n, &angle, ViewKind::Direct, (128, 128), 1e-3);
        assert!(seen[..8].iter().all(Option::is_none), "{:?}", &seen[..8]);
        assert!(seen[8..].iter().any(Option::is_some));
    }
}
