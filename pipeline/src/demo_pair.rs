//! The built-in pair of the demo, drawn in code so that `mia demo` needs nothing but the
//! binary: the front target is a sun (a disk with a warm radial gradient and a ring), the
//! mirror target a five-pointed star with a cool vertical gradient. Both are RGBA with a
//! transparent background and similar widths (inside the method's 1.5× limit).

use image::{Rgba, RgbaImage};

/// Supersampling per axis for anti-aliased edges.
const SUPERSAMPLE: u32 = 4;

fn lerp(a: [f32; 3], b: [f32; 3], t: f32) -> [f32; 3] {
    std::array::from_fn(|i| a[i] + (b[i] - a[i]) * t.clamp(0.0, 1.0))
}

/// Rasterises `inside(x, y) -> Option<colour>` over [−1, 1]² (y up) into a `size`² RGBA image.
fn draw(size: u32, inside: impl Fn(f32, f32) -> Option<[f32; 3]>) -> RgbaImage {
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
    draw(size, |x, y| {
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
pub fn star(size: u32) -> RgbaImage {
    let outer = 0.85f32;
    let inner = 0.38f32;
    draw(size, move |x, y| {
        // The star polygon of the optimizer's demo pair (image y points down there).
        optimizer::demo::in_star(x, -y, 5, inner, outer)
            .then(|| lerp([0.15, 0.55, 0.95], [0.55, 0.2, 0.8], (1.0 - y) * 0.5))
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn coverage(img: &RgbaImage) -> f32 {
        img.pixels().map(|p| p[3] as f32 / 255.0).sum::<f32>() / (img.width() * img.height()) as f32
    }

    #[test]
    fn shapes_have_their_areas() {
        // Disk of radius 0.8 in a square of side 2: π·0.64/4.
        let s = sun(128);
        assert!((coverage(&s) - std::f32::consts::PI * 0.64 / 4.0).abs() < 0.01);
        // Star: 10 triangles (centre, tip, notch) with area ½·R·r·sin(36°) each.
        let st = star(128);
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
