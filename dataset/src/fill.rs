//! Fills of glyphs and shapes: solid, two-tone, linear and radial gradients (sRGB bytes),
//! drawn at random and painted over a coverage map.

use image::{Rgba, RgbaImage};
use rand::RngExt;
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};

/// A fill of a glyph or shape. Colours are sRGB bytes.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(tag = "fill", rename_all = "snake_case")]
pub enum Fill {
    Solid {
        #[serde(rename = "color")]
        colour: [u8; 3],
    },
    /// `a` on one side of a line through the centre at `angle_deg`, `b` on the other.
    TwoTone {
        a: [u8; 3],
        b: [u8; 3],
        angle_deg: f32,
    },
    /// From `a` to `b` across the foreground along `angle_deg`.
    Linear {
        a: [u8; 3],
        b: [u8; 3],
        angle_deg: f32,
    },
    /// From `inner` at the centre to `outer` at the foreground's rim.
    Radial { inner: [u8; 3], outer: [u8; 3] },
}

fn hex(c: [u8; 3]) -> String {
    format!("#{:02x}{:02x}{:02x}", c[0], c[1], c[2])
}

impl Fill {
    pub fn describe(&self) -> String {
        match *self {
            Fill::Solid { colour } => format!("solid {}", hex(colour)),
            Fill::TwoTone { a, b, angle_deg } => {
                format!("two-tone {}/{} at {angle_deg:.0}°", hex(a), hex(b))
            }
            Fill::Linear { a, b, angle_deg } => {
                format!("linear {}→{} at {angle_deg:.0}°", hex(a), hex(b))
            }
            Fill::Radial { inner, outer } => format!("radial {}→{}", hex(inner), hex(outer)),
        }
    }
}

fn random_colour(rng: &mut ChaCha8Rng) -> [u8; 3] {
    // Saturated, mid-to-bright colours: visible on the print and distinct from each other.
    let h = rng.random_range(0.0f32..360.0);
    let s = rng.random_range(0.55f32..1.0);
    let v = rng.random_range(0.45f32..0.95);
    hsv_to_rgb(h, s, v)
}

fn hsv_to_rgb(h: f32, s: f32, v: f32) -> [u8; 3] {
    let c = v * s;
    let hp = (h / 60.0).rem_euclid(6.0);
    let x = c * (1.0 - (hp % 2.0 - 1.0).abs());
    let (r, g, b) = match hp as u32 {
        0 => (c, x, 0.0),
        1 => (x, c, 0.0),
        2 => (0.0, c, x),
        3 => (0.0, x, c),
        4 => (x, 0.0, c),
        _ => (c, 0.0, x),
    };
    let m = v - c;
    [r, g, b].map(|u| ((u + m) * 255.0).round().clamp(0.0, 255.0) as u8)
}

pub(crate) fn random_fill(rng: &mut ChaCha8Rng) -> Fill {
    let a = random_colour(rng);
    let mut b = random_colour(rng);
    // Keep the two colours of a fill apart, or a gradient reads as solid.
    for _ in 0..8 {
        let d: i32 = a
            .iter()
            .zip(&b)
            .map(|(x, y)| (*x as i32 - *y as i32).abs())
            .sum();
        if d > 120 {
            break;
        }
        b = random_colour(rng);
    }
    let angle_deg = rng.random_range(0.0f32..180.0);
    match rng.random_range(0..4u32) {
        0 => Fill::Solid { colour: a },
        1 => Fill::TwoTone { a, b, angle_deg },
        2 => Fill::Linear { a, b, angle_deg },
        _ => Fill::Radial { inner: a, outer: b },
    }
}

/// The fill's colour at `p`, the position relative to the image centre in units of the
/// foreground's half extent (so the foreground spans about [−1, 1]).
pub(crate) fn fill_at(fill: &Fill, p: [f32; 2]) -> [u8; 3] {
    let dir = |deg: f32| {
        let r = deg.to_radians();
        [r.cos(), r.sin()]
    };
    let mix = |a: [u8; 3], b: [u8; 3], t: f32| {
        let t = t.clamp(0.0, 1.0);
        [0, 1, 2].map(|i| (a[i] as f32 + (b[i] as f32 - a[i] as f32) * t).round() as u8)
    };
    match *fill {
        Fill::Solid { colour } => colour,
        Fill::TwoTone { a, b, angle_deg } => {
            let d = dir(angle_deg);
            if p[0] * d[0] + p[1] * d[1] < 0.0 {
                a
            } else {
                b
            }
        }
        Fill::Linear { a, b, angle_deg } => {
            let d = dir(angle_deg);
            mix(a, b, 0.5 * (p[0] * d[0] + p[1] * d[1]) + 0.5)
        }
        Fill::Radial { inner, outer } => mix(inner, outer, (p[0] * p[0] + p[1] * p[1]).sqrt()),
    }
}

/// Colours a coverage map with a fill into an RGBA image (transparent where uncovered).
pub(crate) fn paint(coverage: &[f32], size: u32, fill: &Fill, half_extent: f32) -> RgbaImage {
    let c = size as f32 / 2.0;
    RgbaImage::from_fn(size, size, |x, y| {
        let a = coverage[(y * size + x) as usize].clamp(0.0, 1.0);
        if a <= 0.0 {
            return Rgba([0, 0, 0, 0]);
        }
        let p = [
            (x as f32 + 0.5 - c) / half_extent,
            (y as f32 + 0.5 - c) / half_extent,
        ];
        let [r, g, b] = fill_at(fill, p);
        Rgba([r, g, b, (a * 255.0).round() as u8])
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fills_hit_their_colours() {
        let (a, b) = ([255, 0, 0], [0, 0, 255]);
        let lin = Fill::Linear {
            a,
            b,
            angle_deg: 0.0,
        };
        assert_eq!(fill_at(&lin, [-1.0, 0.0]), a);
        assert_eq!(fill_at(&lin, [1.0, 0.0]), b);
        assert_eq!(fill_at(&lin, [0.0, 0.7]), [128, 0, 128]);
        let two = Fill::TwoTone {
            a,
            b,
            angle_deg: 90.0,
        };
        assert_eq!(fill_at(&two, [0.0, -0.5]), a);
        assert_eq!(fill_at(&two, [0.0, 0.5]), b);
        assert_eq!(hsv_to_rgb(120.0, 1.0, 1.0), [0, 255, 0]);
    }
}
