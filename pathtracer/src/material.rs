//! Materials (pbrt-v4 `BxDF`, Mitsuba 3 `BSDF`): Lambertian diffuse and a smooth conductor.
//!
//! All colours here are linear RGB; the object's sRGB vertex colours are decoded before they
//! reach a material.

use glam::Vec3;
use serde::{Deserialize, Serialize};
use std::f32::consts::{FRAC_1_PI, FRAC_PI_2};

/// The coating of the mirror: a constant RGB reflectance (the scene's `mirror.reflectance`),
/// or that reflectance times the Fresnel reflectance of a metal, as Mitsuba 3's `conductor`
/// with `specular_reflectance` does.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum MirrorCoating {
    #[default]
    Constant,
    Silver,
    Aluminium,
}

impl MirrorCoating {
    /// Complex index of refraction (η, k) at the R, G, B primaries, as Mitsuba 3's built-in
    /// `Ag` and `Al` spectra integrate to in its RGB mode.
    pub fn eta_k(self) -> Option<(Vec3, Vec3)> {
        match self {
            MirrorCoating::Constant => None,
            MirrorCoating::Silver => Some((
                Vec3::new(0.155_265, 0.116_723, 0.138_342),
                Vec3::new(4.828_35, 3.122_25, 2.146_96),
            )),
            MirrorCoating::Aluminium => Some((
                Vec3::new(1.657_46, 0.880_369, 0.521_229),
                Vec3::new(9.223_87, 6.269_52, 4.837),
            )),
        }
    }
}

/// Unpolarised Fresnel reflectance of a conductor with complex IOR η + ik (pbrt-v4 FrComplex).
pub fn fresnel_conductor(cos_i: f32, eta: f32, k: f32) -> f32 {
    #[derive(Clone, Copy)]
    struct C(f32, f32);
    impl C {
        fn add(self, o: C) -> C {
            C(self.0 + o.0, self.1 + o.1)
        }
        fn sub(self, o: C) -> C {
            C(self.0 - o.0, self.1 - o.1)
        }
        fn mul(self, o: C) -> C {
            C(self.0 * o.0 - self.1 * o.1, self.0 * o.1 + self.1 * o.0)
        }
        fn div(self, o: C) -> C {
            let d = o.0 * o.0 + o.1 * o.1;
            C(
                (self.0 * o.0 + self.1 * o.1) / d,
                (self.1 * o.0 - self.0 * o.1) / d,
            )
        }
        fn norm(self) -> f32 {
            self.0 * self.0 + self.1 * self.1
        }
        fn sqrt(self) -> C {
            let n = self.norm().sqrt();
            if n == 0.0 {
                return C(0.0, 0.0);
            }
            let t1 = (0.5 * (n + self.0.abs())).sqrt();
            let t2 = 0.5 * self.1 / t1;
            if self.0 >= 0.0 {
                C(t1, t2)
            } else {
                C(t2.abs(), t1.copysign(self.1))
            }
        }
    }
    let cos_i = cos_i.clamp(0.0, 1.0);
    let sin2_i = 1.0 - cos_i * cos_i;
    let eta = C(eta, k);
    let sin2_t = C(sin2_i, 0.0).div(eta.mul(eta));
    let cos_t = C(1.0, 0.0).sub(sin2_t).sqrt();
    let ci = C(cos_i, 0.0);
    let r_parl = eta.mul(ci).sub(cos_t).div(eta.mul(ci).add(cos_t));
    let r_perp = ci.sub(eta.mul(cos_t)).div(ci.add(eta.mul(cos_t)));
    0.5 * (r_parl.norm() + r_perp.norm())
}

/// What a surface does to light at a shading point.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Bsdf {
    /// Lambertian reflection with this linear albedo.
    Diffuse(Vec3),
    /// A perfectly smooth conductor (a delta BSDF).
    Conductor {
        reflectance: Vec3,
        eta_k: Option<(Vec3, Vec3)>,
    },
}

impl Bsdf {
    /// Reflectance of the conductor for incidence cosine `cos_i`.
    pub fn conductor_weight(reflectance: Vec3, eta_k: Option<(Vec3, Vec3)>, cos_i: f32) -> Vec3 {
        match eta_k {
            None => reflectance,
            Some((eta, k)) => {
                reflectance
                    * Vec3::new(
                        fresnel_conductor(cos_i, eta.x, k.x),
                        fresnel_conductor(cos_i, eta.y, k.y),
                        fresnel_conductor(cos_i, eta.z, k.z),
                    )
            }
        }
    }
}

/// An orthonormal frame around a unit normal (Duff et al. 2017, branchless).
#[derive(Debug, Clone, Copy)]
pub struct Frame {
    pub s: Vec3,
    pub t: Vec3,
    pub n: Vec3,
}

impl Frame {
    pub fn new(n: Vec3) -> Self {
        let sign = 1.0f32.copysign(n.z);
        let a = -1.0 / (sign + n.z);
        let b = n.x * n.y * a;
        Frame {
            s: Vec3::new(1.0 + sign * n.x * n.x * a, sign * b, -sign * n.x),
            t: Vec3::new(b, sign + n.y * n.y * a, -n.y),
            n,
        }
    }

    pub fn to_world(self, v: Vec3) -> Vec3 {
        v.x * self.s + v.y * self.t + v.z * self.n
    }
}

/// Cosine-weighted direction on the hemisphere around +z; its pdf is `cos θ / π`.
#[inline]
pub fn sample_cosine_hemisphere(u: [f32; 2]) -> Vec3 {
    let r = u[0].sqrt();
    let (s, c) = sin_cos_turn(u[1]);
    Vec3::new(r * c, r * s, (1.0 - u[0]).max(0.0).sqrt())
}

/// sin and cos of the angle 2π·`u`, `u` in [0, 1] (the azimuth of a direction sample), by
/// polynomials on the nearest quarter turn's remainder: within 2.5e-7 of the true values
/// (tested), against glibc's `sincosf`, a call that took 3% of a direct view's time.
#[inline(always)]
pub fn sin_cos_turn(u: f32) -> (f32, f32) {
    // Nearest quarter turn, and the rest of the angle in [−π/4, π/4] (u·4 − q is exact).
    let q = (u * 4.0 + 0.5) as i32;
    let x = (u * 4.0 - q as f32) * FRAC_PI_2;
    let x2 = x * x;
    // Taylor series to x⁹ and x⁸: the first terms left out are below 2e-9 and 3e-8 there.
    let s = x
        * (1.0
            + x2 * (-1.0 / 6.0
                + x2 * (1.0 / 120.0 + x2 * (-1.0 / 5040.0 + x2 * (1.0 / 362_880.0)))));
    let c = 1.0 + x2 * (-0.5 + x2 * (1.0 / 24.0 + x2 * (-1.0 / 720.0 + x2 * (1.0 / 40_320.0))));
    // Turning by q quarters: odd q swaps sine and cosine; the signs follow q's second bit.
    let (a, b) = if q & 1 != 0 { (c, s) } else { (s, c) };
    let flip_a = ((q & 2) as u32) << 30;
    let flip_b = (((q + 1) & 2) as u32) << 30;
    (
        f32::from_bits(a.to_bits() ^ flip_a),
        f32::from_bits(b.to_bits() ^ flip_b),
    )
}

/// Lambertian BRDF value `albedo / π`.
#[inline]
pub fn lambert_f(albedo: Vec3) -> Vec3 {
    albedo * FRAC_1_PI
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The polynomial sine and cosine of a turn fraction match f64's within 2.5e-7 over
    /// [0, 1], quarter-turn boundaries included.
    #[test]
    fn sin_cos_turn_is_accurate() {
        let mut worst = 0.0f64;
        let n = 1 << 20;
        for i in 0..=n {
            let u = i as f32 / n as f32;
            let (s, c) = sin_cos_turn(u);
            let phi = std::f64::consts::TAU * u as f64;
            worst = worst
                .max((s as f64 - phi.sin()).abs())
                .max((c as f64 - phi.cos()).abs());
        }
        assert!(worst < 2.5e-7, "worst error {worst:e}");
    }

    /// Cosine-sampled directions turned into a frame are unit length to a few ulp without
    /// normalising (the integrator relies on it).
    #[test]
    fn frame_turns_cosine_samples_into_unit_directions() {
        let mut rng = crate::sampler::PixelSampler::new(9, 0, 0);
        for _ in 0..100_000 {
            let n = Vec3::new(rng.next_1d(), rng.next_1d(), rng.next_1d()) * 2.0 - 1.0;
            if n.length() < 0.1 {
                continue;
            }
            let local = sample_cosine_hemisphere(rng.next_2d());
            let d = Frame::new(n.normalize()).to_world(local);
            assert!((d.length() - 1.0).abs() < 1e-6, "|d| = {}", d.length());
            assert!(local.z >= 0.0);
        }
    }

    #[test]
    fn fresnel_limits() {
        // Normal incidence: ((η−1)² + k²) / ((η+1)² + k²); grazing: 1.
        let (eta, k) = (0.155, 4.83);
        let f0 = ((eta - 1.0f32).powi(2) + k * k) / ((eta + 1.0f32).powi(2) + k * k);
        assert!((fresnel_conductor(1.0, eta, k) - f0).abs() < 1e-5);
        assert!((fresnel_conductor(0.0, eta, k) - 1.0).abs() < 1e-4);
        assert!(fresnel_conductor(0.7, 1.66, 9.2) > 0.9);
    }

    #[test]
    fn frame_is_orthonormal() {
        for n in [
            Vec3::Z,
            -Vec3::Z,
            Vec3::new(0.3, -0.5, 0.2).normalize(),
            Vec3::X,
        ] {
            let f = Frame::new(n);
            assert!(
                f.s.dot(f.t).abs() < 1e-6 && f.s.dot(n).abs() < 1e-6 && f.t.dot(n).abs() < 1e-6
            );
            assert!((f.s.cross(f.t) - n).length() < 1e-5);
        }
    }
}
