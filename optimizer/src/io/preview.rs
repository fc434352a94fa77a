//! Preview images: the optimizer's render (over white) beside the target, as PNG.

use crate::render::Pixel;
use crate::targets::Target;
use image::{Rgb, RgbImage};
use std::path::Path;

fn to_u8(v: f32) -> u8 {
    (v.clamp(0.0, 1.0) * 255.0).round() as u8
}

/// The side-by-side image: render on the left, target on the right.
pub fn preview_image(pixels: &[Pixel], target: &Target) -> RgbImage {
    let (w, h) = (target.width, target.height);
    let mut img = RgbImage::new(2 * w, h);
    for y in 0..h {
        for x in 0..w {
            let i = target.index(x, y);
            let p = pixels[i];
            let rendered = [0, 1, 2].map(|k| to_u8(p.colour[k] + (1.0 - p.alpha)));
            img.put_pixel(x, y, Rgb(rendered));
            let t = if target.mask[i] > 0.5 {
                target.colour[i]
            } else {
                [1.0, 1.0, 1.0]
            };
            img.put_pixel(w + x, y, Rgb(t.map(to_u8)));
        }
    }
    img
}

pub fn write_png(path: &Path, img: &RgbImage) -> std::io::Result<()> {
    let mut bytes = Vec::new();
    img.write_to(
        &mut std::io::Cursor::new(&mut bytes),
        image::ImageFormat::Png,
    )
    .map_err(std::io::Error::other)?;
    scenes::atomic::write_bytes(path, &bytes)
}
