//! Checks that a scene can work as a mirror illusion from every sampled viewer angle:
//! the mirror must be large enough to hold the reflection of the whole design volume, and the
//! object must not hide its own reflection. Both are reported as warnings with numbers.

use crate::angles::ViewerAngle;
use crate::geometry::MirrorPlane;
use crate::scene::Scene;
use glam::Vec3;
use serde::Serialize;

/// Sample points per cube axis for the coverage and occlusion estimates.
const SAMPLES_PER_AXIS: usize = 7;

#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Warning {
    /// Machine-readable kind: `mirror-too-small`, `self-occlusion`, `viewer-behind-mirror`.
    pub kind: &'static str,
    /// Index of the sampled angle the warning is about.
    pub angle_index: usize,
    pub message: String,
}

/// What the checks found at one viewer angle.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct AngleCheck {
    pub angle: ViewerAngle,
    /// Mirror radius (m) needed so that every sampled point of the reflected design volume is
    /// seen inside the disk.
    pub required_mirror_radius: f32,
    /// Share of the reflected volume's sample points whose line of sight misses the disk.
    pub outside_mirror_fraction: f32,
    /// Share of the reflected volume's sample points whose line of sight to the mirror passes
    /// through the design volume itself.
    pub occluded_fraction: f32,
    /// Angle (degrees) between the directions to `o` and to `o'` seen from the camera.
    pub separation_deg: f32,
}

#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct CheckReport {
    pub angles: Vec<AngleCheck>,
    pub warnings: Vec<Warning>,
}

/// Slab test: does the segment from `a` to `b` pass through the box [lo, hi]? The segment's
/// end points themselves are excluded by a small margin so touching faces do not count.
fn segment_hits_box(a: Vec3, b: Vec3, lo: Vec3, hi: Vec3) -> bool {
    let d = b - a;
    let mut t0: f32 = 1e-4;
    let mut t1: f32 = 1.0 - 1e-4;
    for i in 0..3 {
        if d[i].abs() < 1e-12 {
            if a[i] < lo[i] || a[i] > hi[i] {
                return false;
            }
        } else {
            let inv = 1.0 / d[i];
            let (mut ta, mut tb) = ((lo[i] - a[i]) * inv, (hi[i] - a[i]) * inv);
            if ta > tb {
                std::mem::swap(&mut ta, &mut tb);
            }
            t0 = t0.max(ta);
            t1 = t1.min(tb);
            if t0 > t1 {
                return false;
            }
        }
    }
    true
}

/// Checks one viewer angle.
pub fn check_angle(scene: &Scene, angle: &ViewerAngle) -> AngleCheck {
    let plane: MirrorPlane = scene.mirror_plane();
    let c = scene.viewer_position(angle);
    let mirror_cam = scene.mirror_camera(angle);
    let forward = mirror_cam.basis().forward;
    let orthographic = mirror_cam.projection == crate::camera::Projection::Orthographic;
    let (lo, hi) = (scene.object.min(), scene.object.max());
    let n = SAMPLES_PER_AXIS;
    let mut required: f32 = 0.0;
    let mut outside = 0usize;
    let mut occluded = 0usize;
    let mut total = 0usize;
    for i in 0..n {
        for j in 0..n {
            for k in 0..n {
                let f = |q: usize| q as f32 / (n - 1) as f32;
                let real = lo + (hi - lo) * Vec3::new(f(i), f(j), f(k));
                let virt = plane.reflect_point(real);
                total += 1;
                // The line of sight to the virtual point: from the camera centre, or for an
                // orthographic view parallel to the axis from the camera's plane.
                let start = if orthographic {
                    virt - forward * (virt - c).dot(forward)
                } else {
                    c
                };
                let dir = virt - start;
                match plane.intersect_plane(start, dir) {
                    Some(t) => {
                        let hit = start + t * dir;
                        let r = (hit - plane.center).length();
                        required = required.max(r);
                        if r > plane.radius {
                            outside += 1;
                        }
                        if segment_hits_box(start, hit, lo, hi) {
                            occluded += 1;
                        }
                    }
                    None => {
                        required = f32::INFINITY;
                        outside += 1;
                    }
                }
            }
        }
    }
    let to_o = (scene.object.center - c).normalize();
    let to_virtual = (plane.reflect_point(scene.object.center) - c).normalize();
    AngleCheck {
        angle: *angle,
        required_mirror_radius: required,
        outside_mirror_fraction: outside as f32 / total as f32,
        occluded_fraction: occluded as f32 / total as f32,
        separation_deg: to_o.angle_between(to_virtual).to_degrees(),
    }
}

/// Runs the checks at every angle and turns problems into warnings with numbers.
pub fn check_scene(scene: &Scene, angles: &[ViewerAngle]) -> CheckReport {
    let plane = scene.mirror_plane();
    let mut warnings = Vec::new();
    let mut checks = Vec::new();
    for angle in angles {
        let at = format!(
            "at elevation {:.1}°, azimuth {:.1}°",
            angle.elevation_deg, angle.azimuth_deg
        );
        let c = scene.viewer_position(angle);
        if plane.signed_distance(c) <= 0.0 {
            warnings.push(Warning {
                kind: "viewer-behind-mirror",
                angle_index: angle.index,
                message: format!(
                    "{at} the camera is {:.3} m behind the mirror plane and cannot see the \
                     reflection",
                    -plane.signed_distance(c)
                ),
            });
        }
        let check = check_angle(scene, angle);
        if check.outside_mirror_fraction > 0.0 {
            warnings.push(Warning {
                kind: "mirror-too-small",
                angle_index: angle.index,
                message: format!(
                    "{at} {:.0}% of the reflected design volume falls outside the mirror: it \
                     needs a radius of {:.1} cm, the mirror has {:.1} cm",
                    100.0 * check.outside_mirror_fraction,
                    100.0 * check.required_mirror_radius,
                    100.0 * plane.radius
                ),
            });
        }
        if check.occluded_fraction > 0.0 {
            warnings.push(Warning {
                kind: "self-occlusion",
                angle_index: angle.index,
                message: format!(
                    "{at} the object hides {:.0}% of its own reflection (directions to the \
                     object and to its reflection are {:.1}° apart); raise the elevation or \
                     move the object away from the mirror",
                    100.0 * check.occluded_fraction,
                    check.separation_deg
                ),
            });
        }
        checks.push(check);
    }
    CheckReport {
        angles: checks,
        warnings,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn scene() -> Scene {
        Scene::parse(
            include_str!("../desk_mirror.toml"),
            std::path::Path::new("desk_mirror.toml"),
        )
        .unwrap()
    }

    #[test]
    fn segment_box() {
        let (lo, hi) = (Vec3::splat(-1.0), Vec3::splat(1.0));
        assert!(segment_hits_box(
            Vec3::new(-3.0, 0.0, 0.0),
            Vec3::new(3.0, 0.0, 0.0),
            lo,
            hi
        ));
        assert!(!segment_hits_box(
            Vec3::new(-3.0, 2.0, 0.0),
            Vec3::new(3.0, 2.0, 0.0),
            lo,
            hi
        ));
        assert!(!segment_hits_box(
            Vec3::new(-3.0, 0.0, 0.0),
            Vec3::new(-2.0, 0.0, 0.0),
            lo,
            hi
        ));
    }

    #[test]
    fn default_scene_has_no_warnings() {
        let s = scene();
        let angles = crate::sample_angles(&s.viewer, 16, 1);
        let r = check_scene(&s, &angles);
        assert!(r.warnings.is_empty(), "{:#?}", r.warnings);
    }

    #[test]
    fn low_viewer_is_warned_about_self_occlusion() {
        let s = scene();
        let r = check_scene(&s, &[ViewerAngle::new(0, 0.0, 0.0)]);
        let w = r
            .warnings
            .iter()
            .find(|w| w.kind == "self-occlusion")
            .unwrap();
        assert!(w.message.contains('%'));
        assert!(r.angles[0].occluded_fraction > 0.5);
    }

    #[test]
    fn small_mirror_is_warned_with_the_radius_needed() {
        let mut s = scene();
        s.mirror.radius = 0.02;
        let r = check_scene(&s, &[ViewerAngle::new(0, 35.0, 0.0)]);
        let w = r
            .warnings
            .iter()
            .find(|w| w.kind == "mirror-too-small")
            .unwrap();
        assert!(w.message.contains("needs a radius of"));
        assert!(r.angles[0].required_mirror_radius > 0.02);
    }
}
