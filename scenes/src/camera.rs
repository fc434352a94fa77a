//! A camera that both the optimizer and the path tracer use, so that the two agree on every
//! pixel. Conventions match Mitsuba 3's `look_at` sensor: image right is
//! `normalize(cross(forward, up))`, row 0 is at the top, and the perspective field of view is
//! the full horizontal angle.

use glam::Vec3;
use serde::{Deserialize, Serialize};

#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Projection {
    /// Pinhole camera (what a person or a phone sees).
    #[default]
    Perspective,
    /// Parallel projection, as in the paper's released code.
    Orthographic,
}

impl std::fmt::Display for Projection {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Projection::Perspective => write!(f, "perspective"),
            Projection::Orthographic => write!(f, "orthographic"),
        }
    }
}

/// A ray with a unit direction.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Ray {
    pub origin: Vec3,
    pub dir: Vec3,
}

impl Ray {
    pub fn at(&self, t: f32) -> Vec3 {
        self.origin + t * self.dir
    }
}

#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Camera {
    pub position: Vec3,
    pub look_at: Vec3,
    pub up: Vec3,
    pub projection: Projection,
    /// Full horizontal field of view in degrees (perspective only).
    pub fov_x_deg: f32,
    /// Width of the view in metres (orthographic only).
    pub ortho_width: f32,
    pub width: u32,
    pub height: u32,
}

/// The camera's orthonormal frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CameraBasis {
    pub forward: Vec3,
    pub right: Vec3,
    pub up: Vec3,
}

impl Camera {
    pub fn basis(&self) -> CameraBasis {
        let forward = (self.look_at - self.position).normalize();
        let right = forward.cross(self.up).normalize();
        let up = right.cross(forward);
        CameraBasis { forward, right, up }
    }

    pub fn aspect(&self) -> f32 {
        self.width as f32 / self.height as f32
    }

    /// Half extents of the image plane at unit distance (perspective) or in metres
    /// (orthographic), horizontally and vertically.
    fn half_extents(&self) -> (f32, f32) {
        let half_x = match self.projection {
            Projection::Perspective => (self.fov_x_deg.to_radians() * 0.5).tan(),
            Projection::Orthographic => self.ortho_width * 0.5,
        };
        (half_x, half_x / self.aspect())
    }

    /// The ray through the film position (`px`, `py`) in pixels: x in [0, width] to the
    /// right, y in [0, height] downwards; pixel (i, j) covers [i, i+1] × [j, j+1].
    pub fn generate_ray(&self, px: f32, py: f32) -> Ray {
        self.prepared().generate_ray(px, py)
    }

    /// Film position (in pixels, as [`Camera::generate_ray`] takes them) of a point, or `None`
    /// when it lies behind the camera.
    pub fn project(&self, p: Vec3) -> Option<(f32, f32)> {
        self.prepared().project(p)
    }

    /// This camera with its frame and image-plane extents worked out once, for callers that
    /// project or generate many points or rays.
    pub fn prepared(&self) -> PreparedCamera {
        PreparedCamera {
            camera: *self,
            basis: self.basis(),
            half: self.half_extents(),
        }
    }

    /// Width in metres that the view covers at distance `d` along the optical axis.
    pub fn footprint_width(&self, d: f32) -> f32 {
        match self.projection {
            Projection::Perspective => 2.0 * d * (self.fov_x_deg.to_radians() * 0.5).tan(),
            Projection::Orthographic => self.ortho_width,
        }
    }
}

/// A [`Camera`] with its frame and image-plane extents worked out once. Projecting a point
/// or generating a ray needs both, which take two normalisations, a cross product and a
/// tangent: the rasterisers and the optimizer's ray batches call them per vertex, pixel or
/// ray. The arithmetic is [`Camera`]'s own (its methods call these), so the values are the
/// same bit for bit.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PreparedCamera {
    camera: Camera,
    basis: CameraBasis,
    half: (f32, f32),
}

impl PreparedCamera {
    pub fn camera(&self) -> &Camera {
        &self.camera
    }

    /// [`Camera::generate_ray`].
    #[inline]
    pub fn generate_ray(&self, px: f32, py: f32) -> Ray {
        let c = &self.camera;
        let b = &self.basis;
        let (hx, hy) = self.half;
        let sx = (2.0 * px / c.width as f32 - 1.0) * hx;
        let sy = (1.0 - 2.0 * py / c.height as f32) * hy;
        match c.projection {
            Projection::Perspective => Ray {
                origin: c.position,
                dir: (b.forward + sx * b.right + sy * b.up).normalize(),
            },
            Projection::Orthographic => Ray {
                origin: c.position + sx * b.right + sy * b.up,
                dir: b.forward,
            },
        }
    }

    /// [`Camera::project`].
    #[inline]
    pub fn project(&self, p: Vec3) -> Option<(f32, f32)> {
        let c = &self.camera;
        let b = &self.basis;
        let (hx, hy) = self.half;
        let rel = p - c.position;
        let depth = rel.dot(b.forward);
        let (sx, sy) = match c.projection {
            Projection::Perspective => {
                if depth <= 1e-9 {
                    return None;
                }
                (rel.dot(b.right) / depth, rel.dot(b.up) / depth)
            }
            Projection::Orthographic => (rel.dot(b.right), rel.dot(b.up)),
        };
        let px = (sx / hx + 1.0) * 0.5 * c.width as f32;
        let py = (1.0 - sy / hy) * 0.5 * c.height as f32;
        Some((px, py))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn cam(projection: Projection) -> Camera {
        Camera {
            position: Vec3::new(0.0, 0.0, 1.0),
            look_at: Vec3::ZERO,
            up: Vec3::Y,
            projection,
            fov_x_deg: 40.0,
            ortho_width: 0.5,
            width: 64,
            height: 48,
        }
    }

    #[test]
    fn right_is_plus_x_when_looking_down_minus_z_and_row_zero_is_top() {
        let c = cam(Projection::Perspective);
        let b = c.basis();
        assert!((b.right - Vec3::X).length() < 1e-6);
        let top = c.generate_ray(32.0, 0.0);
        assert!(top.dir.y > 0.0);
        let right = c.generate_ray(64.0, 24.0);
        assert!(right.dir.x > 0.0);
        // Full horizontal angle between the left and right edges is the fov.
        let left = c.generate_ray(0.0, 24.0);
        let angle = left.dir.angle_between(right.dir).to_degrees();
        assert!((angle - 40.0).abs() < 1e-3, "{angle}");
    }

    #[test]
    fn project_inverts_generate_ray() {
        for projection in [Projection::Perspective, Projection::Orthographic] {
            let c = cam(projection);
            for &(px, py) in &[(0.5, 0.5), (10.25, 40.0), (63.0, 1.0), (32.0, 24.0)] {
                let r = c.generate_ray(px, py);
                let p = r.at(0.7);
                let (qx, qy) = c.project(p).unwrap();
                assert!(
                    (qx - px).abs() < 1e-3 && (qy - py).abs() < 1e-3,
                    "{projection}"
                );
            }
        }
    }

    #[test]
    fn orthographic_width_is_exact() {
        let c = cam(Projection::Orthographic);
        let a = c.generate_ray(0.0, 24.0).origin;
        let b = c.generate_ray(64.0, 24.0).origin;
        assert!(((b - a).length() - 0.5).abs() < 1e-6);
        assert!((c.footprint_width(3.0) - 0.5).abs() < 1e-6);
    }
}
