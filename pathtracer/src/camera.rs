//! The camera (pbrt-v4 `Camera`, Mitsuba 3 `Sensor`): [`scenes::Camera`] with its frame
//! precomputed for fast ray generation, and a box pixel filter (one uniformly jittered
//! position per sample inside the pixel's square).

use glam::Vec3;
use scenes::{Camera, Projection};

#[derive(Debug, Clone, Copy)]
pub struct CameraSampler {
    pub camera: Camera,
    position: Vec3,
    forward: Vec3,
    /// Image-plane half-extent vectors (at unit distance, or in metres for orthographic).
    right: Vec3,
    up: Vec3,
    inv_w: f32,
    inv_h: f32,
}

impl CameraSampler {
    pub fn new(camera: &Camera) -> Self {
        let b = camera.basis();
        let half_x = match camera.projection {
            Projection::Perspective => (camera.fov_x_deg.to_radians() * 0.5).tan(),
            Projection::Orthographic => camera.ortho_width * 0.5,
        };
        let half_y = half_x / camera.aspect();
        CameraSampler {
            camera: *camera,
            position: camera.position,
            forward: b.forward,
            right: b.right * half_x,
            up: b.up * half_y,
            inv_w: 1.0 / camera.width as f32,
            inv_h: 1.0 / camera.height as f32,
        }
    }

    /// The ray through film position (`px`, `py`), in the conventions of
    /// [`scenes::Camera::generate_ray`] (x right, y down, pixel (i, j) is [i, i+1]×[j, j+1]).
    #[inline]
    pub fn ray(&self, px: f32, py: f32) -> (Vec3, Vec3) {
        let sx = 2.0 * px * self.inv_w - 1.0;
        let sy = 1.0 - 2.0 * py * self.inv_h;
        match self.camera.projection {
            Projection::Perspective => (
                self.position,
                (self.forward + sx * self.right + sy * self.up).normalize(),
            ),
            Projection::Orthographic => {
                (self.position + sx * self.right + sy * self.up, self.forward)
            }
        }
    }

    /// Box filter: a uniform position inside pixel (`x`, `y`).
    #[inline]
    pub fn pixel_ray(&self, x: u32, y: u32, u: [f32; 2]) -> (Vec3, Vec3) {
        self.ray(x as f32 + u[0], y as f32 + u[1])
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn matches_the_shared_camera() {
        for projection in [Projection::Perspective, Projection::Orthographic] {
            let cam = Camera {
                position: Vec3::new(0.2, 1.3, 0.5),
                look_at: Vec3::new(0.0, 0.8, 0.0),
                up: Vec3::Y,
                projection,
                fov_x_deg: 12.0,
                ortho_width: 0.1,
                width: 64,
                height: 40,
            };
            let s = CameraSampler::new(&cam);
            for &(px, py) in &[(0.0, 0.0), (10.5, 33.25), (64.0, 40.0)] {
                let r = cam.generate_ray(px, py);
                let (o, d) = s.ray(px, py);
                assert!((o - r.origin).length() < 1e-5 && (d - r.dir).length() < 1e-5);
            }
        }
    }
}
