//! Lights (pbrt-v4 `Light`, Mitsuba 3 `Emitter`): one-sided rectangular area lights with RGB
//! radiance, chosen for next-event estimation in proportion to their power, and an optional
//! constant environment that rays leaving the scene see.

use crate::shape::Rect;
use glam::Vec3;

#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RectLight {
    pub rect: Rect,
    /// Emitted radiance on the normal's side, linear RGB.
    pub radiance: Vec3,
}

/// A point sampled on a light for next-event estimation.
#[derive(Debug, Clone, Copy)]
pub struct LightSample {
    /// Unit direction from the shading point to the light point.
    pub dir: Vec3,
    pub dist: f32,
    /// The sampled point on the light.
    pub point: Vec3,
    /// Radiance arriving along `-dir` (zero from the back side).
    pub radiance: Vec3,
    /// Solid-angle density of having sampled this direction (light choice included).
    pub pdf: f32,
}

#[derive(Debug, Clone, Default)]
pub struct LightSet {
    pub lights: Vec<RectLight>,
    /// Probability of choosing each light, and its running sum.
    pick: Vec<f32>,
    /// Each light's area, computed once (it was a cross product and a square root per
    /// sample).
    area: Vec<f32>,
    cdf: Vec<f32>,
    pub environment: Option<Vec3>,
}

impl LightSet {
    pub fn new(lights: Vec<RectLight>, environment: Option<Vec3>) -> Self {
        let power: Vec<f32> = lights
            .iter()
            .map(|l| l.rect.area() * (l.radiance.x + l.radiance.y + l.radiance.z))
            .collect();
        let total: f32 = power.iter().sum();
        let pick: Vec<f32> = if total > 0.0 {
            power.iter().map(|p| p / total).collect()
        } else {
            vec![1.0 / lights.len().max(1) as f32; lights.len()]
        };
        let mut acc = 0.0;
        let cdf = pick
            .iter()
            .map(|p| {
                acc += p;
                acc
            })
            .collect();
        let area = lights.iter().map(|l| l.rect.area()).collect();
        LightSet {
            lights,
            pick,
            area,
            cdf,
            environment,
        }
    }

    /// Probability that next-event estimation picks light `i`.
    pub fn pick_probability(&self, i: usize) -> f32 {
        self.pick[i]
    }

    /// Samples a light (with `u_pick`) and a point on it uniformly by area (with `u`), as
    /// seen from `p`. `None` when there are no lights or the point is degenerate.
    #[inline]
    pub fn sample(&self, p: Vec3, u_pick: f32, u: [f32; 2]) -> Option<(usize, LightSample)> {
        if self.lights.is_empty() {
            return None;
        }
        let i = self
            .cdf
            .iter()
            .position(|&c| u_pick < c)
            .unwrap_or(self.lights.len() - 1);
        let l = &self.lights[i];
        let q = l.rect.point(u[0], u[1]);
        let d = q - p;
        let dist2 = d.length_squared();
        if dist2 <= 0.0 {
            return None;
        }
        let dist = dist2.sqrt();
        // One packed division (the same IEEE results as three scalar ones).
        let dir = Vec3::from(glam::Vec3A::from(d) / dist);
        let cos_l = -dir.dot(l.rect.normal);
        if cos_l <= 0.0 {
            return None;
        }
        Some((
            i,
            LightSample {
                dir,
                dist,
                point: q,
                radiance: l.radiance,
                pdf: self.pick[i] * dist2 / (self.area[i] * cos_l),
            },
        ))
    }

    /// Solid-angle density with which [`LightSet::sample`] would produce a direction that hits
    /// light `i` at distance `dist` with cosine `cos_l` at the light.
    #[inline]
    pub fn pdf(&self, i: usize, dist: f32, cos_l: f32) -> f32 {
        self.pick[i] * dist * dist / (self.area[i] * cos_l.max(1e-12))
    }
}
