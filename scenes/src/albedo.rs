//! What a view sees of a coloured mesh: the path tracer's `albedo` AOV where its tag sees
//! the object (DESIGN.md §5), computed by a depth-buffered rasterisation at pixel centres.
//! Each pixel takes the vertex colours of the nearest triangle under its centre, interpolated
//! at the point its ray meets that triangle. The mirror view sees the reflection through the
//! open part of the disk, as [`crate::mesh_silhouette`] does, so the pixels it marks are the
//! silhouette's.
//!
//! Why: the design step shows and scores the printed mesh (its previews and design-time
//! colour error) without building a BVH or path tracing it.

use crate::camera::Camera;
use crate::mesh::TriangleMesh;
use crate::silhouette::mirror_pixels_open;
use crate::visibility::nearest_hits;
use crate::{Scene, ViewKind, ViewerAngle};
use glam::Vec3;

/// The colour `kind` at `angle` sees at each pixel of a `width` × `height` image (row-major,
/// row 0 at the top), `None` where it does not see `mesh`. Colours are the mesh's as stored
/// (sRGB-encoded, interpolated linearly in that encoding); an uncoloured mesh reads as mid
/// grey. The hero view is treated as the direct view.
pub fn mesh_albedo(
    scene: &Scene,
    mesh: &TriangleMesh,
    angle: &ViewerAngle,
    kind: ViewKind,
    width: u32,
    height: u32,
) -> Vec<Option<[f32; 3]>> {
    let mut camera = scene.camera(kind, angle);
    camera.width = width;
    camera.height = height;
    match kind {
        ViewKind::Direct | ViewKind::Hero => nearest_colours(&camera, mesh, |p| p),
        ViewKind::Mirror => {
            let plane = scene.mirror_plane();
            let mut seen = nearest_colours(&camera, mesh, |p| plane.reflect_point(p));
            let open = mirror_pixels_open(scene, &camera, mesh);
            for (s, open) in seen.iter_mut().zip(open) {
                if !open {
                    *s = None;
                }
            }
            seen
        }
    }
}

fn nearest_colours(
    camera: &Camera,
    mesh: &TriangleMesh,
    place: impl Fn(Vec3) -> Vec3,
) -> Vec<Option<[f32; 3]>> {
    let w = camera.width as usize;
    let placed: Vec<Vec3> = mesh.positions.iter().map(|&p| place(p)).collect();
    let hits = nearest_hits(camera, mesh, &placed, &place);
    let prepared = camera.prepared();
    let grey = [0.5f32; 3];
    hits.into_iter()
        .enumerate()
        .map(|(pixel, (t_hit, t))| {
            if t == u32::MAX {
                return None;
            }
            let Some(colours) = mesh.colours.as_ref() else {
                return Some(grey);
            };
            // Barycentric weights of the hit point in the triangle's plane.
            let tri = mesh.triangles[t as usize];
            let [a, b, c] = tri.map(|v| placed[v as usize]);
            let (e1, e2) = (b - a, c - a);
            let n = e1.cross(e2);
            let ray = prepared.generate_ray((pixel % w) as f32 + 0.5, (pixel / w) as f32 + 0.5);
            let d = ray.at(t_hit) - a;
            let nn = n.dot(n);
            let wb = (d.cross(e2).dot(n) / nn).clamp(0.0, 1.0);
            let wc = (e1.cross(d).dot(n) / nn).clamp(0.0, 1.0);
            let [ia, ib, ic] = tri.map(|v| colours[v as usize]);
            let wa = (1.0 - wb - wc).max(0.0);
            let sum = wa + wb + wc;
            Some([0, 1, 2].map(|k| ((wa * ia[k] + wb * ib[k] + wc * ic[k]) / sum).clamp(0.0, 1.0)))
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::angles::centre_angle;
    use crate::mesh_silhouette;

    fn scene() -> Scene {
        let path = concat!(env!("CARGO_MANIFEST_DIR"), "/desk_mirror.toml");
        Scene::load(std::path::Path::new(path)).unwrap()
    }

    /// A cube whose vertices are coloured by a function of their position.
    fn coloured_cube(s: &Scene, colour: impl Fn(Vec3) -> [f32; 3]) -> TriangleMesh {
        let o = s.object.center;
        let mut cube = TriangleMesh::cuboid(o - Vec3::splat(0.01), o + Vec3::splat(0.01), None);
        cube.colours = Some(cube.positions.iter().map(|&p| colour(p - o)).collect());
        cube
    }

    #[test]
    fn the_albedo_covers_the_silhouettes_pixels() {
        let s = scene();
        let angle = centre_angle(&s.viewer);
        let cube = coloured_cube(&s, |_| [0.2, 0.4, 0.6]);
        for kind in [ViewKind::Direct, ViewKind::Mirror] {
            let albedo = mesh_albedo(&s, &cube, &angle, kind, 96, 96);
            let mask = mesh_silhouette(&s, &cube, &angle, kind, 96, 96);
            assert!(mask.iter().filter(|&&m| m).count() > 50, "{kind:?}");
            for (a, m) in albedo.iter().zip(&mask) {
                assert_eq!(a.is_some(), *m, "{kind:?}");
                if let Some(c) = a {
                    for (got, want) in c.iter().zip([0.2, 0.4, 0.6]) {
                        assert!((got - want).abs() < 1e-5, "{kind:?}: {c:?}");
                    }
                }
            }
        }
    }

    #[test]
    fn each_view_sees_the_colour_of_the_side_facing_it() {
        // Red where the vertex is nearer the direct camera than the cube's centre, blue
        // elsewhere: the direct view sees mostly red (its near side), and the mirror view,
        // which looks at the cube from behind (through the reflection), mostly blue.
        let s = scene();
        let angle = centre_angle(&s.viewer);
        let eye = s.camera(ViewKind::Direct, &angle).position;
        let o = s.object.center;
        let towards = (eye - o).normalize();
        let cube = coloured_cube(&s, |d| {
            if d.dot(towards) > 0.0 {
                [1.0, 0.0, 0.0]
            } else {
                [0.0, 0.0, 1.0]
            }
        });
        let mean = |kind| {
            let seen: Vec<[f32; 3]> = mesh_albedo(&s, &cube, &angle, kind, 96, 96)
                .into_iter()
                .flatten()
                .collect();
            let n = seen.len() as f32;
            [0, 1, 2].map(|k| seen.iter().map(|c| c[k]).sum::<f32>() / n)
        };
        let direct = mean(ViewKind::Direct);
        let mirror = mean(ViewKind::Mirror);
        assert!(
            direct[0] > 0.6 && direct[0] > 2.0 * direct[2],
            "direct {direct:?}"
        );
        assert!(mirror[2] > mirror[0], "mirror {mirror:?}");
        assert!(mirror[2] - mirror[0] > direct[2] - direct[0] + 0.3);
    }
}
