//! The built-in demo pair, drawn with the image crate: a coloured disk for the direct view
//! and a five-pointed star for the mirror, on white. Used by the tests, the benchmark and
//! anyone who wants to try `mia design` without pictures of their own.

use image::{Rgb, RgbImage};
use std::path::{Path, PathBuf};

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

/// Whether (x, y) lies inside a star polygon with `points` tips (the first pointing up),
/// outer radius `r1`, inner `r0` (even–odd rule over its 2·points vertices), in image
/// coordinates (y down) about the star's centre.
pub fn in_star(x: f32, y: f32, points: u32, r0: f32, r1: f32) -> bool {
    let k = 2 * points as usize;
    let vertex = |i: usize| {
        let a = i as f32 / k as f32 * std::f32::consts::TAU;
        let r = if i.is_multiple_of(2) { r1 } else { r0 };
        (r * a.sin(), -r * a.cos())
    };
    let mut inside = false;
    for i in 0..k {
        let (xi, yi) = vertex(i);
        let (xj, yj) = vertex((i + 1) % k);
        if (yi > y) != (yj > y) && x < (xj - xi) * (y - yi) / (yj - yi) + xi {
            inside = !inside;
        }
    }
    inside
}

/// A blue five-pointed star spanning 76% of a `size`² image.
pub fn star(size: u32) -> RgbImage {
    let mut img = RgbImage::from_pixel(size, size, Rgb([255, 255, 255]));
    let c = size as f32 * 0.5;
    let r1 = size as f32 * 0.38;
    let r0 = r1 * 0.5;
    for y in 0..size {
        for x in 0..size {
            let (dx, dy) = (x as f32 + 0.5 - c, y as f32 + 0.5 - c);
            if in_star(dx, dy, 5, r0, r1) {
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
    crate::preview::write_png(&a, &disk(size))?;
    crate::preview::write_png(&b, &star(size))?;
    Ok((a, b))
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
}
