//! Pictures of the set as files: read, write (PNG, atomically) and the foreground width.

use crate::error::{io_err, DatasetError};
use image::{EncodableLayout, ImageBuffer, ImageResult, PixelWithColorType, RgbaImage};
use std::path::Path;

/// Foreground width in pixels: the span of columns holding a pixel with alpha above one half.
pub fn foreground_width(img: &RgbaImage) -> u32 {
    let mut lo = u32::MAX;
    let mut hi = 0;
    for (x, _, p) in img.enumerate_pixels() {
        if p[3] > 127 {
            lo = lo.min(x);
            hi = hi.max(x + 1);
        }
    }
    hi.saturating_sub(lo)
}

/// Reads a picture of the set (any format the image crate reads) as RGBA; errors name the file.
pub fn load_picture(path: &Path) -> Result<RgbaImage, DatasetError> {
    let img = image::open(path).map_err(|e| io_err(path, format!("cannot decode: {e}")))?;
    Ok(img.to_rgba8())
}

/// An image encoded as PNG, in memory.
pub(crate) fn png_bytes<P>(img: &ImageBuffer<P, Vec<P::Subpixel>>) -> ImageResult<Vec<u8>>
where
    P: PixelWithColorType,
    [P::Subpixel]: EncodableLayout,
{
    let mut bytes = Vec::new();
    img.write_to(
        &mut std::io::Cursor::new(&mut bytes),
        image::ImageFormat::Png,
    )?;
    Ok(bytes)
}

pub(crate) fn encode_png(img: &RgbaImage, path: &Path) -> Result<(), DatasetError> {
    let bytes = png_bytes(img).map_err(|e| io_err(path, format!("cannot encode PNG: {e}")))?;
    scenes::atomic::write_bytes(path, &bytes).map_err(|e| io_err(path, e))
}
