//! Which pixels of a view see a mesh: the path tracer's tag AOVs (DESIGN.md §5), computed by
//! rasterising the mesh at pixel centres instead of path tracing it.
//!
//! The direct view sees the mesh where a camera ray through the pixel centre meets it. The
//! mirror view sees it where the camera ray meets the mirror *disk* (not the infinite plane),
//! is not blocked by the real object on its way there, and its reflection meets the mesh:
//! the same three conditions as `tag.mirror`. Measured against the path tracer's tags
//! (`tag > 0.5`, 16 jittered samples per pixel) the masks differ only on edge pixels.
//!
//! A rasteriser rather than a ray caster: the union of the projected triangles is all a
//! mask needs (no depth order), and one pass over the triangles is cheaper than a BVH.

use crate::camera::Camera;
use crate::mesh::TriangleMesh;
use crate::{Scene, ViewKind, ViewerAngle};
use glam::Vec3;

/// The mask of `kind` at `angle` (for the hero view, its direct hits), `width` × `height`
/// pixels, row-major with row 0 at the top: true where the view sees `mesh`.
pub fn mesh_silhouette(
    scene: &Scene,
    mesh: &TriangleMesh,
    angle: &ViewerAngle,
    kind: ViewKind,
    width: u32,
    height: u32,
) -> Vec<bool> {
    let mut camera = scene.camera(kind, angle);
    camera.width = width;
    camera.height = height;
    match kind {
        // The hero view's mask is its `tag.direct`: the object seen directly.
        ViewKind::Direct | ViewKind::Hero => rasterise(&camera, mesh, |p| p),
        ViewKind::Mirror => {
            let plane = scene.mirror_plane();
            let mut mask = rasterise(&camera, mesh, |p| plane.reflect_point(p));
            let open = mirror_pixels_open(scene, &camera, mesh);
            for (seen, open) in mask.iter_mut().zip(open) {
                *seen &= open;
            }
            mask
        }
    }
}

/// The mirror camera's pixels through which a reflection can be seen at all: the ray through
/// the pixel centre meets the mirror *disk* and the real object does not block it on the way
/// (the first leg of `tag.mirror`).
pub(crate) fn mirror_pixels_open(scene: &Scene, camera: &Camera, mesh: &TriangleMesh) -> Vec<bool> {
    let plane = scene.mirror_plane();
    let blocked = rasterise(camera, mesh, |p| p);
    let width = camera.width;
    let prepared = camera.prepared();
    blocked
        .iter()
        .enumerate()
        .map(|(i, &blocked)| {
            let (x, y) = (i as u32 % width, i as u32 / width);
            let ray = prepared.generate_ray(x as f32 + 0.5, y as f32 + 0.5);
            let on_disk = plane
                .intersect_plane(ray.origin, ray.dir)
                .is_some_and(|t| (ray.at(t) - plane.center).length() <= plane.radius);
            on_disk && !blocked
        })
        .collect()
}

/// Marks every pixel whose centre lies inside a triangle of `mesh` after `place` (the mirror
/// reflection, or none) and the camera's projection.
fn rasterise(camera: &Camera, mesh: &TriangleMesh, place: impl Fn(Vec3) -> Vec3) -> Vec<bool> {
    let w = camera.width as usize;
    let mut mask = vec![false; w * camera.height as usize];
    for_each_covered_pixel(camera, mesh, place, |_, x, y| mask[y * w + x] = true);
    mask
}

/// Calls `visit(triangle index, x, y)` for every pixel whose centre lies inside a triangle
/// of `mesh` after `place` and the camera's projection (either winding; triangles with a
/// vertex behind the camera are skipped).
pub(crate) fn for_each_covered_pixel(
    camera: &Camera,
    mesh: &TriangleMesh,
    place: impl Fn(Vec3) -> Vec3,
    mut visit: impl FnMut(usize, usize, usize),
) {
    let (w, h) = (camera.width as usize, camera.height as usize);
    let prepared = camera.prepared();
    let projected: Vec<Option<(f32, f32)>> = mesh
        .positions
        .iter()
        .map(|&p| prepared.project(place(p)))
        .collect();
    for (t, tri) in mesh.triangles.iter().enumerate() {
        let [Some(a), Some(b), Some(c)] = tri.map(|v| projected[v as usize]) else {
            continue;
        };
        let area = edge(a, b, c);
        if area == 0.0 {
            continue;
        }
        // The pixel centres (k + 0.5) the triangle's box holds.
        let x0 = ceil_int(a.0.min(b.0).min(c.0) - 0.5).max(0) as usize;
        let y0 = ceil_int(a.1.min(b.1).min(c.1) - 0.5).max(0) as usize;
        let x1 = floor_int(a.0.max(b.0).max(c.0) - 0.5).min(w as i64 - 1);
        let y1 = floor_int(a.1.max(b.1).max(c.1) - 0.5).min(h as i64 - 1);
        if x1 < x0 as i64 || y1 < y0 as i64 {
            continue;
        }
        for y in y0..=y1 as usize {
            for x in x0..=x1 as usize {
                let p = (x as f32 + 0.5, y as f32 + 0.5);
                let (e0, e1, e2) = (edge(b, c, p), edge(c, a, p), edge(a, b, p));
                // Either winding: the union of triangles needs no facing test.
                let inside = if area > 0.0 {
                    e0 >= 0.0 && e1 >= 0.0 && e2 >= 0.0
                } else {
                    e0 <= 0.0 && e1 <= 0.0 && e2 <= 0.0
                };
                if inside {
                    visit(t, x, y);
                }
            }
        }
    }
}

/// `v.floor()` as an integer, for `v` within ±2³⁰ (beyond, clamped there: the callers clip
/// to the frame). Without SSE4.1 (the default x86-64 target) `f32::floor` is a libm call,
/// which was an eighth of the rasteriser's time; this is the same value in a conversion and
/// a compare. Exact: a float of magnitude 2²³ or more is an integer and converts exactly;
/// below that, the truncation is exact and off by one only for negative non-integers.
#[inline]
fn floor_int(v: f32) -> i64 {
    const LIMIT: f32 = (1u32 << 30) as f32;
    let v = v.clamp(-LIMIT, LIMIT);
    let t = v as i64;
    if (t as f32) > v {
        t - 1
    } else {
        t
    }
}

/// `v.ceil()` as an integer (see [`floor_int`]).
#[inline]
fn ceil_int(v: f32) -> i64 {
    -floor_int(-v)
}

fn edge(a: (f32, f32), b: (f32, f32), p: (f32, f32)) -> f32 {
    (b.0 - a.0) * (p.1 - a.1) - (b.1 - a.1) * (p.0 - a.0)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::angles::centre_angle;

    fn scene() -> Scene {
        let path = concat!(env!("CARGO_MANIFEST_DIR"), "/desk_mirror.toml");
        Scene::load(std::path::Path::new(path)).unwrap()
    }

    #[test]
    fn a_cube_covers_its_projected_square_in_the_direct_view() {
        let s = scene();
        let o = s.object.center;
        let half = 0.01;
        let cube = TriangleMesh::cuboid(o - Vec3::splat(half), o + Vec3::splat(half), None);
        let angle = centre_angle(&s.viewer);
        let mask = mesh_silhouette(&s, &cube, &angle, ViewKind::Direct, 64, 64);
        let cam = {
            let mut c = s.direct_camera(&angle);
            c.width = 64;
            c.height = 64;
            c
        };
        // The centre of the cube's projection is covered; a pixel far outside is not.
        let (cx, cy) = cam.project(o).unwrap();
        assert!(mask[cy as usize * 64 + cx as usize]);
        assert!(!mask[0]);
        // A 2 cm cube seen from 0.5 m in an 8 cm frame covers roughly (2/8)² of 64² pixels
        // times the cube's projected area factor (1 to 1.7 for an oblique view).
        let covered = mask.iter().filter(|&&m| m).count() as f32 / (64.0 * 64.0);
        assert!((0.055..0.12).contains(&covered), "covered {covered}");
    }

    #[test]
    fn integer_floor_and_ceil_are_the_float_ones() {
        let mut values = vec![0.0f32, -0.0, 0.5, -0.5, 1.0, -1.0, 255.5, -255.5, 8388607.5];
        values.extend([
            16777217.0,
            -16777217.0,
            0.49999997,
            -0.49999997,
            1e-30,
            -1e-30,
        ]);
        let mut x = 0x1234_5678u32;
        for _ in 0..100_000 {
            // A spread of magnitudes, both signs.
            x ^= x << 13;
            x ^= x >> 17;
            x ^= x << 5;
            let e = (x % 40) as i32 - 12;
            values.push(((x >> 8) as f32 / 16777216.0 - 0.5) * 2f32.powi(e));
        }
        for v in values {
            assert_eq!(floor_int(v), v.floor() as i64, "floor {v}");
            assert_eq!(ceil_int(v), v.ceil() as i64, "ceil {v}");
        }
    }

    #[test]
    fn the_mirror_view_needs_the_disk() {
        let s = scene();
        let o = s.object.center;
        let cube = TriangleMesh::cuboid(o - Vec3::splat(0.01), o + Vec3::splat(0.01), None);
        let angle = centre_angle(&s.viewer);
        let seen = mesh_silhouette(&s, &cube, &angle, ViewKind::Mirror, 64, 64);
        assert!(seen.iter().filter(|&&m| m).count() > 100);
        let mut small = s.clone();
        small.mirror.radius = 0.001;
        let unseen = mesh_silhouette(&small, &cube, &angle, ViewKind::Mirror, 64, 64);
        // A 1 mm disk shows at most the pixel or two whose rays meet it.
        let (a, b) = (
            seen.iter().filter(|&&m| m).count(),
            unseen.iter().filter(|&&m| m).count(),
        );
        assert!(b <= 4, "{b} of {a} pixels still seen in a 1 mm mirror");
    }
}
