//! The direct, mirror and hero views of a scene for a viewer angle (DESIGN.md §3).
//!
//! - Direct view: the camera `C(Θ, φ)` looking at the object's centre `o`.
//! - Mirror view: the same camera looking at the virtual object `o' = R(o)` through the
//!   mirror. It equals the virtual camera `R(C)` looking at `o`, flipped left-right; the
//!   target B is given as the viewer sees it in the mirror, i.e. in this view's pixel order.
//! - Hero view: the same camera position, framing the design volume and the mirror together.

use crate::angles::ViewerAngle;
use crate::camera::{Camera, Projection};
use crate::geometry::MirrorPlane;
use crate::scene::Scene;
use glam::Vec3;
use serde::{Deserialize, Serialize};

#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum ViewKind {
    Direct,
    Mirror,
    Hero,
}

impl ViewKind {
    pub const ALL: [ViewKind; 3] = [ViewKind::Direct, ViewKind::Mirror, ViewKind::Hero];

    pub fn name(self) -> &'static str {
        match self {
            ViewKind::Direct => "direct",
            ViewKind::Mirror => "mirror",
            ViewKind::Hero => "hero",
        }
    }

    pub fn parse(s: &str) -> Option<ViewKind> {
        match s.trim() {
            "direct" => Some(ViewKind::Direct),
            "mirror" => Some(ViewKind::Mirror),
            "hero" => Some(ViewKind::Hero),
            _ => None,
        }
    }
}

impl std::fmt::Display for ViewKind {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

/// One view: a camera, what it is for and the angle it belongs to.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct View {
    pub kind: ViewKind,
    pub angle: ViewerAngle,
    pub camera: Camera,
}

#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct ViewSet {
    pub direct: View,
    pub mirror: View,
    pub hero: View,
}

impl ViewSet {
    pub fn get(&self, kind: ViewKind) -> &View {
        match kind {
            ViewKind::Direct => &self.direct,
            ViewKind::Mirror => &self.mirror,
            ViewKind::Hero => &self.hero,
        }
    }
}

/// Unit vector from the object towards the viewer at (Θ, φ).
pub fn viewer_direction(scene: &Scene, angle: &ViewerAngle) -> Vec3 {
    let front = scene.front_axis();
    let side = Vec3::Y.cross(front).normalize();
    let (st, ct) = angle.elevation_deg.to_radians().sin_cos();
    let (sp, cp) = angle.azimuth_deg.to_radians().sin_cos();
    (ct * (cp * front + sp * side) + st * Vec3::Y).normalize()
}

impl Scene {
    /// Camera position `C(Θ, φ)`: at `viewer.distance` from the object's centre.
    pub fn viewer_position(&self, angle: &ViewerAngle) -> Vec3 {
        self.object.center + self.viewer.distance * viewer_direction(self, angle)
    }

    fn framed_camera(&self, position: Vec3, look_at: Vec3, projection: Projection) -> Camera {
        let [width, height] = self.viewer.image_size;
        let d = (look_at - position).length();
        Camera {
            position,
            look_at,
            up: Vec3::Y,
            projection,
            fov_x_deg: (2.0 * (self.viewer.frame / (2.0 * d)).atan()).to_degrees(),
            ortho_width: self.viewer.frame,
            width,
            height,
        }
    }

    /// The direct view: `C` looking at `o`, covering `frame` metres at `o`.
    pub fn direct_camera(&self, angle: &ViewerAngle) -> Camera {
        self.framed_camera(
            self.viewer_position(angle),
            self.object.center,
            self.viewer.projection,
        )
    }

    /// The mirror view: `C` looking at `o' = R(o)`, covering `frame` metres at `o'`.
    pub fn mirror_camera(&self, angle: &ViewerAngle) -> Camera {
        let plane = self.mirror_plane();
        self.framed_camera(
            self.viewer_position(angle),
            plane.reflect_point(self.object.center),
            self.viewer.projection,
        )
    }

    /// The hero view: from `C`, a perspective camera that frames the design volume and the
    /// mirror disk (with its frame) together with a 10% margin.
    pub fn hero_camera(&self, angle: &ViewerAngle) -> Camera {
        let position = self.viewer_position(angle);
        let plane = self.mirror_plane();
        let mut points: Vec<Vec3> = self.object.corners().to_vec();
        let rim = self.mirror.radius + self.mirror.frame.as_ref().map_or(0.0, |f| f.width);
        let t = plane.normal.any_orthonormal_vector();
        let b = plane.normal.cross(t);
        for i in 0..32 {
            let a = i as f32 / 32.0 * std::f32::consts::TAU;
            points.push(plane.center + rim * (a.cos() * t + a.sin() * b));
        }
        let look_at = 0.5 * (self.object.center + plane.center);
        let [width, height] = self.viewer.image_size;
        let mut cam = Camera {
            position,
            look_at,
            up: Vec3::Y,
            projection: Projection::Perspective,
            fov_x_deg: 60.0,
            ortho_width: 1.0,
            width,
            height,
        };
        let basis = cam.basis();
        let aspect = cam.aspect();
        let mut tan_needed: f32 = 0.0;
        for p in points {
            let r = p - position;
            let depth = r.dot(basis.forward).max(1e-4);
            tan_needed = tan_needed
                .max((r.dot(basis.right) / depth).abs())
                .max((r.dot(basis.up) / depth).abs() * aspect);
        }
        cam.fov_x_deg = (2.0 * (1.1 * tan_needed).atan()).to_degrees();
        cam
    }

    pub fn camera(&self, kind: ViewKind, angle: &ViewerAngle) -> Camera {
        match kind {
            ViewKind::Direct => self.direct_camera(angle),
            ViewKind::Mirror => self.mirror_camera(angle),
            ViewKind::Hero => self.hero_camera(angle),
        }
    }

    pub fn views(&self, angle: &ViewerAngle) -> ViewSet {
        let view = |kind| View {
            kind,
            angle: *angle,
            camera: self.camera(kind, angle),
        };
        ViewSet {
            direct: view(ViewKind::Direct),
            mirror: view(ViewKind::Mirror),
            hero: view(ViewKind::Hero),
        }
    }
}

/// The virtual camera `R(C)` looking at `o`: the mirror view seen from behind the mirror.
/// Its image is the mirror view's image flipped left-right (reflection reverses handedness).
pub fn virtual_camera(mirror_view: &Camera, plane: &MirrorPlane) -> Camera {
    Camera {
        position: plane.reflect_point(mirror_view.position),
        look_at: plane.reflect_point(mirror_view.look_at),
        up: plane.reflect_direction(mirror_view.up),
        ..*mirror_view
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::camera::Projection;
    use rand::{RngExt, SeedableRng};

    fn scene() -> Scene {
        let text = include_str!("../desk_mirror.toml");
        Scene::parse(text, std::path::Path::new("desk_mirror.toml")).unwrap()
    }

    #[test]
    fn camera_position_has_distance_and_elevation() {
        let s = scene();
        let a = ViewerAngle::new(0, 30.0, 15.0);
        let c = s.viewer_position(&a);
        let r = c - s.object.center;
        assert!((r.length() - s.viewer.distance).abs() < 1e-5);
        assert!((r.y / r.length() - 30f32.to_radians().sin()).abs() < 1e-5);
        let front = s.front_axis();
        let h = Vec3::new(r.x, 0.0, r.z).normalize();
        assert!((h.angle_between(front).to_degrees() - 15.0).abs() < 1e-3);
        // Azimuth 0 is straight in front of the mirror.
        let c0 = s.viewer_position(&ViewerAngle::new(0, 0.0, 0.0));
        assert!((c0 - s.object.center).normalize().dot(s.mirror.normal) > 0.999);
    }

    #[test]
    fn frame_covers_the_same_width_at_both_look_at_points() {
        let s = scene();
        let a = ViewerAngle::new(0, 35.0, 5.0);
        let d = s.direct_camera(&a);
        let m = s.mirror_camera(&a);
        let dd = (d.look_at - d.position).length();
        let dm = (m.look_at - m.position).length();
        assert!(dm > dd, "the reflection is farther away");
        assert!((d.footprint_width(dd) - s.viewer.frame).abs() < 1e-5);
        assert!((m.footprint_width(dm) - s.viewer.frame).abs() < 1e-5);
    }

    #[test]
    fn mirror_view_is_the_virtual_camera_flipped_left_right() {
        // Project random real points: where the virtual camera R(C) sees X, the mirror view
        // sees R(X) at the horizontally mirrored pixel and the same row.
        let s = scene();
        let plane = s.mirror_plane();
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(7);
        for projection in [Projection::Perspective, Projection::Orthographic] {
            let mut s = s.clone();
            s.viewer.projection = projection;
            for &(e, az) in &[(20.0, 0.0), (35.0, -12.0), (45.0, 20.0)] {
                let a = ViewerAngle::new(0, e, az);
                let mirror = s.mirror_camera(&a);
                let virt = virtual_camera(&mirror, &plane);
                for _ in 0..200 {
                    let x = s.object.center
                        + s.object.extent
                            * Vec3::new(
                                rng.random::<f32>() - 0.5,
                                rng.random::<f32>() - 0.5,
                                rng.random::<f32>() - 0.5,
                            );
                    let (u, v) = virt.project(x).unwrap();
                    let (um, vm) = mirror.project(plane.reflect_point(x)).unwrap();
                    let w = mirror.width as f32;
                    assert!(
                        (um - (w - u)).abs() < 2e-3,
                        "{projection} {um} vs {}",
                        w - u
                    );
                    assert!((vm - v).abs() < 2e-3);
                }
            }
        }
    }

    #[test]
    fn mirror_view_rays_reflect_onto_the_object() {
        let s = scene();
        let plane = s.mirror_plane();
        let a = ViewerAngle::new(0, 30.0, 0.0);
        let m = s.mirror_camera(&a);
        let r = m.generate_ray(m.width as f32 * 0.5, m.height as f32 * 0.5);
        let t = plane.intersect_plane(r.origin, r.dir).unwrap();
        let hit = r.at(t);
        let out = plane.reflect_direction(r.dir);
        let to_o = (s.object.center - hit).normalize();
        assert!(out.dot(to_o) > 0.99999);
    }

    #[test]
    fn hero_view_sees_object_and_mirror() {
        let s = scene();
        let a = ViewerAngle::new(0, 30.0, 10.0);
        let h = s.hero_camera(&a);
        for p in s.object.corners().into_iter().chain([s.mirror.center]) {
            let (x, y) = h.project(p).unwrap();
            assert!(x >= 0.0 && x <= h.width as f32 && y >= 0.0 && y <= h.height as f32);
        }
    }
}
