//! Mirror geometry: reflection of points and directions in the mirror's plane
//! (DESIGN.md §3: `R(x) = x − 2((x − c_m)·n) n`, `R(d) = d − 2(d·n) n`).

use glam::Vec3;

/// Reflects the point `x` in the plane through `center` with unit normal `normal`.
pub fn reflect_point(x: Vec3, center: Vec3, normal: Vec3) -> Vec3 {
    x - 2.0 * (x - center).dot(normal) * normal
}

/// Reflects the direction `d` in a plane with unit normal `normal`.
pub fn reflect_direction(d: Vec3, normal: Vec3) -> Vec3 {
    d - 2.0 * d.dot(normal) * normal
}

/// The infinite plane of the mirror, with the disk's extent for hit tests.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MirrorPlane {
    pub center: Vec3,
    /// Unit normal, pointing towards the viewer.
    pub normal: Vec3,
    pub radius: f32,
}

impl MirrorPlane {
    pub fn reflect_point(&self, x: Vec3) -> Vec3 {
        reflect_point(x, self.center, self.normal)
    }

    pub fn reflect_direction(&self, d: Vec3) -> Vec3 {
        reflect_direction(d, self.normal)
    }

    /// Signed distance of `x` from the plane (positive on the viewer's side).
    pub fn signed_distance(&self, x: Vec3) -> f32 {
        (x - self.center).dot(self.normal)
    }

    /// Parameter `t` where the ray `origin + t·dir` meets the plane, if it does so ahead.
    pub fn intersect_plane(&self, origin: Vec3, dir: Vec3) -> Option<f32> {
        let denom = dir.dot(self.normal);
        if denom.abs() < 1e-12 {
            return None;
        }
        let t = (self.center - origin).dot(self.normal) / denom;
        (t > 0.0).then_some(t)
    }

    /// Distance of the point where the line from `origin` towards `target` meets the plane
    /// from the mirror's centre, or `None` if the line does not meet the plane ahead.
    pub fn hit_radius(&self, origin: Vec3, target: Vec3) -> Option<f32> {
        let dir = target - origin;
        let t = self.intersect_plane(origin, dir)?;
        Some((origin + t * dir - self.center).length())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn plane() -> MirrorPlane {
        MirrorPlane {
            center: Vec3::new(0.1, 0.8, -0.2),
            normal: Vec3::new(0.3, 0.1, 1.0).normalize(),
            radius: 0.1,
        }
    }

    #[test]
    fn reflection_is_an_involution_and_keeps_distances() {
        let m = plane();
        let a = Vec3::new(0.3, 1.1, 0.4);
        let b = Vec3::new(-0.2, 0.5, 0.9);
        assert!((m.reflect_point(m.reflect_point(a)) - a).length() < 1e-6);
        let d = (m.reflect_point(a) - m.reflect_point(b)).length();
        assert!((d - (a - b).length()).abs() < 1e-6);
        assert!((m.signed_distance(m.reflect_point(a)) + m.signed_distance(a)).abs() < 1e-6);
    }

    #[test]
    fn points_on_the_plane_are_fixed_and_normal_flips() {
        let m = plane();
        let t = m.normal.any_orthonormal_vector();
        let p = m.center + 0.37 * t;
        assert!((m.reflect_point(p) - p).length() < 1e-6);
        assert!((m.reflect_direction(m.normal) + m.normal).length() < 1e-6);
        assert!((m.reflect_direction(t) - t).length() < 1e-6);
    }

    #[test]
    fn reflected_ray_matches_reflected_point() {
        // A ray that hits the plane and reflects passes through R(x) iff the straight line
        // passes through x: the law the mirror view relies on.
        let m = plane();
        let origin = Vec3::new(0.2, 1.0, 0.6);
        let virtual_target = Vec3::new(0.05, 0.75, -0.5);
        let dir = (virtual_target - origin).normalize();
        let t = m.intersect_plane(origin, dir).unwrap();
        let hit = origin + t * dir;
        let out = m.reflect_direction(dir);
        let real = m.reflect_point(virtual_target);
        let along = (real - hit).normalize();
        assert!((along - out).length() < 1e-5);
    }
}
