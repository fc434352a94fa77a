//! The `emoji` category: colour bitmaps of Noto Color Emoji (its CBDT table's embedded PNG
//! images), cropped, resampled premultiplied and centred.

use crate::config::DatasetConfig;
use crate::fonts::LoadedFont;
use ab_glyph::{Font, FontVec, GlyphImageFormat};
use image::{imageops, ImageBuffer, Rgba, RgbaImage};

/// Skin-tone modifiers have bitmaps (colour swatches) but are not pictures on their own.
const SKIN_TONE_MODIFIERS: std::ops::RangeInclusive<u32> = 0x1F3FB..=0x1F3FF;
/// Code point ranges searched for emoji with colour bitmaps (pictographs and symbols).
const EMOJI_RANGES: [(u32, u32); 3] = [(0x1F300, 0x1F5FF), (0x1F680, 0x1F6FF), (0x1F900, 0x1FAFF)];

pub(crate) fn emoji_chars(f: &FontVec) -> Vec<char> {
    let mut chars: Vec<char> = f
        .codepoint_ids()
        .filter(|&(id, c)| {
            let u = c as u32;
            EMOJI_RANGES.iter().any(|&(lo, hi)| (lo..=hi).contains(&u))
                && !SKIN_TONE_MODIFIERS.contains(&u)
                && matches!(
                    f.glyph_raster_image2(id, u16::MAX).map(|i| i.format),
                    Some(GlyphImageFormat::Png)
                )
        })
        .map(|(_, c)| c)
        .collect();
    chars.sort_unstable();
    chars.dedup();
    chars
}

pub(crate) fn emoji_picture(
    font: &LoadedFont,
    ch: char,
    config: &DatasetConfig,
) -> Option<RgbaImage> {
    let size = config.image_size;
    let img = font
        .font
        .glyph_raster_image2(font.font.glyph_id(ch), u16::MAX)?;
    let decoded = image::load_from_memory_with_format(img.data, image::ImageFormat::Png)
        .ok()?
        .to_rgba8();
    // Crop to the visible pixels so the foreground, not the bitmap's padding, fills the target.
    let (w, h) = decoded.dimensions();
    let (mut x0, mut y0, mut x1, mut y1) = (w, h, 0, 0);
    for (x, y, p) in decoded.enumerate_pixels() {
        if p[3] > 0 {
            (x0, y0, x1, y1) = (x0.min(x), y0.min(y), x1.max(x + 1), y1.max(y + 1));
        }
    }
    if x1 <= x0 || y1 <= y0 {
        return None;
    }
    let cropped = imageops::crop_imm(&decoded, x0, y0, x1 - x0, y1 - y0).to_image();
    let target = config.fill_fraction * size as f32;
    let s = target / (x1 - x0).max(y1 - y0) as f32;
    let nw = (((x1 - x0) as f32 * s).round() as u32).clamp(1, size);
    let nh = (((y1 - y0) as f32 * s).round() as u32).clamp(1, size);
    // Resample premultiplied, or transparent black pixels darken the rim.
    let premul: ImageBuffer<Rgba<f32>, Vec<f32>> =
        ImageBuffer::from_fn(cropped.width(), cropped.height(), |x, y| {
            let p = cropped.get_pixel(x, y).0.map(|v| v as f32 / 255.0);
            Rgba([p[0] * p[3], p[1] * p[3], p[2] * p[3], p[3]])
        });
    let resized = imageops::resize(&premul, nw, nh, imageops::FilterType::CatmullRom);
    let mut out = RgbaImage::new(size, size);
    let (ox, oy) = ((size - nw) / 2, (size - nh) / 2);
    for (x, y, p) in resized.enumerate_pixels() {
        let a = p[3].clamp(0.0, 1.0);
        if a <= 0.0 {
            continue;
        }
        let un = |v: f32| ((v / a).clamp(0.0, 1.0) * 255.0).round() as u8;
        out.put_pixel(
            x + ox,
            y + oy,
            Rgba([un(p[0]), un(p[1]), un(p[2]), (a * 255.0).round() as u8]),
        );
    }
    Some(out)
}
