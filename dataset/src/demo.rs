//! The built-in image pairs, drawn in code so that tests, benchmarks and `mia demo` need no
//! pictures of their own. Both are kept pixel for pixel as recorded figures and tests use them.
//!
//! - The **design pair** ([`disk`], [`star`], written by [`write_demo_pair`]): a coloured disk
//!   for the direct view and a five-pointed star for the mirror, opaque RGB on white. Used by
//!   the optimizer's tests and benchmark and by anyone who wants to try `mia design`.
//! - The **`mia demo` pair** ([`sun`], [`gradient_star`]): a sun (a disk with a warm radial
//!   gradient and a ring) and a five-pointed star with a cool vertical gradient, RGBA with a
//!   transparent background and similar widths (inside the method's 1.5× limit).

use crate::picture::png_bytes;
use crate::polygon::inside_polygon;
use image::{Rgb, RgbImage, Rgba, RgbaImage};
use std::path::{Path, PathBuf};

/// Writes an RGB image as PNG, atomically.
fn write_png(path: &Path, img: &RgbImage) -> std::io::Result<()> {
    let bytes = png_bytes(img).map_err(std::io::Error::other)?;
    scenes::atomic::write_bytes(path, &bytes)
}

/// A disk filling 70% of a `size`² image, red at the top shading to orange at the bottom.
pub fn disk(size: u32) -> RgbImage {
    let mut img = RgbImage::from_pixel(size, size, Rgb([255, 255, 255]));
    let c = size as f32 * 0.5;
    let r = size as f32 * 0.35;
    for y in 0..size {
        for x in 0..size {
            let (dx, dy) = (x as f32 + 0.5 - c, y as f32 + 0.5 - c);
            if dx * dx + dy * dy <= r * r {
                let t = ((dy / r) * 0.5 + 0.5).clamp(0.0, 1.0);
                img.put_pixel(x, y, Rgb([220, (40.0 + 120.0 * t) as u8, 30]));
            }
        }
    }
    img
}

/// The demo stars' outline: `2·points` vertices alternately at radius `outer` and `inner`,
/// the first tip up (y down). The angle is computed as `i / k · τ` and the vertices are listed
/// last first, so that [`inside_polygon`] takes every edge from the same end as the code that
/// first drew these pictures: the pictures stay identical to the bit (recorded figures and
/// tests depend on them), which the shape category's own vertex order would not give.
fn demo_star(points: u32, outer: f32, inner: f32) -> Vec<[f32; 2]> {
    let k = 2 * points as usize;
    (0..k)
        .rev()
        .map(|i| {
            let a = i as f32 / k as f32 * std::f32::consts::TAU;
            let r = if i.is_multiple_of(2) { outer } else { inner };
            [r * a.sin(), -r * a.cos()]
        })
        .collect()
}

/// A blue five-pointed star spanning 76% of a `size`² image.
pub fn star(size: u32) -> RgbImage {
    let mut img = RgbImage::from_pixel(size, size, Rgb([255, 255, 255]));
    let c = size as f32 * 0.5;
    let r1 = size as f32 * 0.38;
    let r0 = r1 * 0.5;
    let poly = demo_star(5, r1, r0);
    for y in 0..size {
        for x in 0..size {
            let (dx, dy) = (x as f32 + 0.5 - c, y as f32 + 0.5 - c);
            if inside_polygon(&poly, [dx, dy]) {
                img.put_pixel(x, y, Rgb([40, 70, 200]));
            }
        }
    }
    img
}

/// Writes `front.png` (disk) and `mirror.png` (star) into `dir`; returns their paths.
pub fn write_demo_pair(dir: &Path, size: u32) -> std::io::Result<(PathBuf, PathBuf)> {
    let a = dir.join("front.png");
    let b = dir.join("mirror.png");
    write_png(&a, &disk(size))?;
    write_png(&b, &star(size))?;
    Ok((a, b))
}

// The `mia demo` pair.

/// Supersampling per axis for anti-aliased edges.
const SUPERSAMPLE: u32 = 4;

fn lerp(a: [f32; 3], b: [f32; 3], t: f32) -> [f32; 3] {
    std::array::from_fn(|i| a[i] + (b[i] - a[i]) * t.clamp(0.0, 1.0))
}

/// Rasterises `inside(x, y) -> Option<colour>` over [−1, 1]² (y up) into a `size`² RGBA image.
fn draw_rgba(size: u32, inside: impl Fn(f32, f32) -> Option<[f32; 3]>) -> RgbaImage {
    let mut img = RgbaImage::new(size, size);
    let n = (SUPERSAMPLE * SUPERSAMPLE) as f32;
    for py in 0..size {
        for px in 0..size {
            let mut acc = [0f32; 3];
            let mut hits = 0f32;
            for sy in 0..SUPERSAMPLE {
                for sx in 0..SUPERSAMPLE {
                    let x = ((px * SUPERSAMPLE + sx) as f32 + 0.5) / (size * SUPERSAMPLE) as f32
                        * 2.0
                        - 1.0;
                    let y = 1.0
                        - ((py * SUPERSAMPLE + sy) as f32 + 0.5) / (size * SUPERSAMPLE) as f32
                            * 2.0;
                    if let Some(c) = inside(x, y) {
                        for i in 0..3 {
                            acc[i] += c[i];
                        }
                        hits += 1.0;
                    }
                }
            }
            if hits > 0.0 {
                let c = acc.map(|v| (v / hits * 255.0).round() as u8);
                img.put_pixel(
                    px,
                    py,
                    Rgba([c[0], c[1], c[2], (hits / n * 255.0).round() as u8]),
                );
            }
        }
    }
    img
}

/// The sun: a disk of radius 0.8 with a radial yellow-to-red gradient and a dark red ring.
pub fn sun(size: u32) -> RgbaImage {
    draw_rgba(size, |x, y| {
        let r = (x * x + y * y).sqrt();
        if r > 0.8 {
            None
        } else if r > 0.66 {
            Some([0.75, 0.12, 0.08])
        } else {
            Some(lerp([1.0, 0.9, 0.2], [0.95, 0.45, 0.1], r / 0.66))
        }
    })
}

/// A five-pointed star of outer radius 0.85 with a blue-to-violet vertical gradient.
pub fn gradient_star(size: u32) -> RgbaImage {
    let outer = 0.85f32;
    let inner = 0.38f32;
    let poly = demo_star(5, outer, inner);
    draw_rgba(size, move |x, y| {
        // The polygon is in image coordinates (y down); here y points up.
        inside_polygon(&poly, [x, -y])
            .then(|| lerp([0.15, 0.55, 0.95], [0.55, 0.2, 0.8], (1.0 - y) * 0.5))
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn star_has_five_tips_and_a_solid_centre() {
        let img = star(200);
        let fg = |x: u32, y: u32| img.get_pixel(x, y).0 != [255, 255, 255];
        assert!(fg(100, 100));
        assert!(fg(100, 30), "top tip");
        assert!(!fg(100, 170), "between the two lower tips");
        let count = img.pixels().filter(|p| p.0 != [255, 255, 255]).count() as f32;
        let share = count / 40000.0;
        assert!(share > 0.12 && share < 0.3, "{share}");
        assert!(disk(64).get_pixel(32, 32).0[0] == 220);
    }

    fn coverage(img: &RgbaImage) -> f32 {
        img.pixels().map(|p| p[3] as f32 / 255.0).sum::<f32>() / (img.width() * img.height()) as f32
    }

    #[test]
    fn shapes_have_their_areas() {
        // Disk of radius 0.8 in a square of side 2: π·0.64/4.
        let s = sun(128);
        assert!((coverage(&s) - std::f32::consts::PI * 0.64 / 4.0).abs() < 0.01);
        // Star: 10 triangles (centre, tip, notch) with area ½·R·r·sin(36°) each.
        let st = gradient_star(128);
        let expected = 10.0 * 0.5 * 0.85 * 0.38 * 36f32.to_radians().sin() / 4.0;
        assert!(
            (coverage(&st) - expected).abs() < 0.01,
            "{} vs {expected}",
            coverage(&st)
        );
        // Colourful: the star's top is bluer than its bottom.
        let top = st.get_pixel(64, 26);
        let bottom = st.get_pixel(45, 90);
        assert!(top[3] > 0 && bottom[3] > 0);
        assert!(top[2] as i32 - top[0] as i32 > bottom[2] as i32 - bottom[0] as i32);
    }
}
