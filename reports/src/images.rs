//! Images of the gallery: loading, thumbnails, target and predicted masks, and the error maps
//! (mask agreement and colour error) computed from the path tracer's AOVs or from PNGs.

use crate::config::ReportConfig;
use formats::aov::AovError;
use formats::target::ForegroundRule;
use image::{imageops::FilterType, DynamicImage, Rgba, RgbaImage};
use scenes::ViewKind;
use std::io::Cursor;
use std::path::Path;

/// Why an image of the gallery could not be used. The text is what the gallery's placeholder
/// shows after "unreadable: " (the caller names the file).
#[derive(Debug, thiserror::Error)]
pub enum ImageError {
    #[error(transparent)]
    Image(#[from] image::ImageError),
    /// An EXR without the view's tag channel.
    #[error("no `{0}` channel")]
    MissingChannel(String),
    #[error("{0}")]
    Exr(String),
    #[error(transparent)]
    Io(#[from] std::io::Error),
}

impl From<AovError> for ImageError {
    fn from(e: AovError) -> Self {
        match e {
            AovError::MissingChannel { channel, .. } => ImageError::MissingChannel(channel),
            AovError::Read { message, .. } | AovError::Write { message, .. } => {
                ImageError::Exr(message)
            }
            e @ (AovError::TooLarge { .. } | AovError::MultiLevel { .. }) => {
                ImageError::Exr(e.to_string())
            }
        }
    }
}

/// Mask agreement colours: both masks, predicted only (stray material), target only (missing
/// material), neither.
pub const BOTH: [u8; 4] = [46, 160, 67, 255];
pub const PREDICTED_ONLY: [u8; 4] = [214, 39, 40, 255];
pub const TARGET_ONLY: [u8; 4] = [31, 119, 220, 255];
pub const NEITHER: [u8; 4] = [245, 245, 245, 255];
/// Colour error maps: pixels outside P ∩ T.
pub const OUTSIDE: [u8; 4] = [225, 225, 225, 255];
/// Colour ramp of the colour error maps, from no error to full scale (dark to bright, as in
/// the magma/inferno maps, readable in greyscale).
const RAMP: [[f32; 3]; 5] = [
    [0.0, 0.0, 0.02],
    [0.32, 0.07, 0.43],
    [0.72, 0.21, 0.33],
    [0.98, 0.55, 0.04],
    [0.99, 0.99, 0.75],
];

/// Opens an image; the error text says what is wrong (the caller names the file).
pub fn load(path: &Path) -> Result<DynamicImage, ImageError> {
    Ok(image::open(path)?)
}

/// The left half of an optimizer preview, which shows the design's render left of its target
/// (`[render | target]`), when the image has that layout for a target of aspect
/// `target_aspect` (width / height); otherwise the image itself.
pub fn preview_render_half(img: &DynamicImage, target_aspect: f64) -> DynamicImage {
    const ASPECT_TOLERANCE: f64 = 0.02;
    let (w, h) = (img.width(), img.height());
    let half = w / 2;
    if w % 2 == 0 && h > 0 && ((half as f64 / h as f64) - target_aspect).abs() < ASPECT_TOLERANCE {
        img.crop_imm(0, 0, half, h)
    } else {
        img.clone()
    }
}

/// PNG bytes of an image.
pub fn encode_png(img: &RgbaImage) -> Result<Vec<u8>, ImageError> {
    let mut bytes = Vec::new();
    img.write_to(&mut Cursor::new(&mut bytes), image::ImageFormat::Png)?;
    Ok(bytes)
}

/// A thumbnail no larger than `max_side` on its longest side, or `None` when the image is
/// already small enough to show as it is.
pub fn thumbnail(img: &DynamicImage, max_side: u32) -> Option<RgbaImage> {
    let (w, h) = (img.width(), img.height());
    if w.max(h) <= max_side {
        return None;
    }
    let scale = max_side as f32 / w.max(h) as f32;
    let tw = ((w as f32 * scale).round() as u32).max(1);
    let th = ((h as f32 * scale).round() as u32).max(1);
    Some(image::imageops::resize(
        &img.to_rgba8(),
        tw,
        th,
        FilterType::Triangle,
    ))
}

/// A foreground mask with the sRGB colour of every pixel (in [0, 1]).
#[derive(Debug, Clone)]
pub struct MaskedImage {
    pub width: u32,
    pub height: u32,
    pub mask: Vec<bool>,
    pub rgb: Vec<[f32; 3]>,
    /// True when `rgb` is the surface albedo (EXR AOV); false when it is a shaded colour.
    pub rgb_is_albedo: bool,
}

/// Foreground of a picture: by alpha (> `cfg.target_alpha_threshold`) when it has transparent
/// pixels, otherwise every pixel farther than `tolerance` (max over RGB, in [0, 1]) from the
/// border's median colour: the segmentation rule of `formats::target`. The image is first
/// resampled to `width × height` (the render size).
pub fn foreground(
    img: &DynamicImage,
    width: u32,
    height: u32,
    tolerance: f32,
    cfg: &ReportConfig,
) -> MaskedImage {
    // The rule is decided on the whole picture (formats::target, as the optimizer segments
    // its targets), then applied to the resampled pixels.
    let rule = ForegroundRule::of_image(img, cfg.target_alpha_threshold, tolerance);
    let rgba = img.to_rgba8();
    let resized = if rgba.dimensions() == (width, height) {
        rgba
    } else {
        image::imageops::resize(&rgba, width, height, FilterType::Triangle)
    };
    let n = (width * height) as usize;
    let mut mask = Vec::with_capacity(n);
    let mut rgb = Vec::with_capacity(n);
    for p in resized.pixels() {
        let [r, g, b, a] = p.0.map(|v| f32::from(v) / 255.0);
        mask.push(rule.is_foreground([r, g, b, a]));
        rgb.push([r, g, b]);
    }
    MaskedImage {
        width,
        height,
        mask,
        rgb,
        rgb_is_albedo: false,
    }
}

/// The predicted mask and albedo of one view from the path tracer's EXR (read through
/// `formats::aov`): channel `tag.<view>` (> the metrics' `tag_threshold`) and `albedo.R/G/B`.
pub fn exr_view(
    path: &Path,
    view: ViewKind,
    cfg: &ReportConfig,
) -> Result<MaskedImage, ImageError> {
    let aov = formats::aov::read_tag_albedo(path, view)?;
    let n = aov.width * aov.height;
    let mask = metrics::mask_above(&aov.tag, cfg.metrics.tag_threshold);
    let (rgb, rgb_is_albedo) = match aov.albedo {
        Some(albedo) => (albedo, true),
        None => (vec![[0.0; 3]; n], false),
    };
    Ok(MaskedImage {
        width: aov.width as u32,
        height: aov.height as u32,
        mask,
        rgb,
        rgb_is_albedo,
    })
}

/// Agreement of a predicted and a target mask of the same size.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MapStats {
    pub both: usize,
    pub predicted_only: usize,
    pub target_only: usize,
    /// |P ∩ T| / |P ∪ T|; 1 when both masks are empty.
    pub iou: f64,
    /// Mean over P ∩ T of mean |rgb − target| over RGB; `None` when P ∩ T is empty.
    pub colour_error: Option<f64>,
}

/// The mask error map (colours `BOTH`, `PREDICTED_ONLY`, `TARGET_ONLY`, `NEITHER`), the colour
/// error map over P ∩ T (ramp up to `colour_error_full_scale`, `OUTSIDE` elsewhere) and their
/// statistics. Both inputs must have the same size.
pub fn error_maps(
    predicted: &MaskedImage,
    target: &MaskedImage,
    cfg: &ReportConfig,
) -> (RgbaImage, RgbaImage, MapStats) {
    debug_assert_eq!(
        (predicted.width, predicted.height),
        (target.width, target.height)
    );
    let (w, h) = (predicted.width, predicted.height);
    let mut mask_map = RgbaImage::new(w, h);
    let mut colour_map = RgbaImage::new(w, h);
    for (i, (m, c)) in mask_map
        .pixels_mut()
        .zip(colour_map.pixels_mut())
        .enumerate()
    {
        let (p, t) = (predicted.mask[i], target.mask[i]);
        *m = Rgba(match (p, t) {
            (true, true) => BOTH,
            (true, false) => PREDICTED_ONLY,
            (false, true) => TARGET_ONLY,
            (false, false) => NEITHER,
        });
        *c = Rgba(if p && t {
            let e = metrics::colour_difference(predicted.rgb[i], target.rgb[i]) / 3.0;
            ramp(e / cfg.colour_error_full_scale)
        } else {
            OUTSIDE
        });
    }
    // The numbers are the metrics crate's (the one owner of IoU and colour error).
    let counts = metrics::mask_counts(&predicted.mask, &target.mask);
    let stats = MapStats {
        both: counts.intersection,
        predicted_only: counts.predicted - counts.intersection,
        target_only: counts.target - counts.intersection,
        iou: metrics::shape_score(&predicted.mask, &target.mask),
        colour_error: metrics::colour_error(
            &predicted.mask,
            &target.mask,
            &predicted.rgb,
            &target.rgb,
        ),
    };
    (mask_map, colour_map, stats)
}

/// Piecewise-linear colour ramp over `RAMP` for `t` in [0, 1] (clamped).
fn ramp(t: f32) -> [u8; 4] {
    let t = t.clamp(0.0, 1.0) * (RAMP.len() - 1) as f32;
    let i = (t.floor() as usize).min(RAMP.len() - 2);
    let f = t - i as f32;
    let mut out = [255u8; 4];
    for c in 0..3 {
        let v = RAMP[i][c] + (RAMP[i + 1][c] - RAMP[i][c]) * f;
        out[c] = (v * 255.0).round() as u8;
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    fn square(size: u32, lo: u32, hi: u32, fg: [u8; 4], bg: [u8; 4]) -> DynamicImage {
        DynamicImage::ImageRgba8(RgbaImage::from_fn(size, size, |x, y| {
            if (lo..hi).contains(&x) && (lo..hi).contains(&y) {
                Rgba(fg)
            } else {
                Rgba(bg)
            }
        }))
    }

    #[test]
    fn foreground_uses_alpha_or_the_border_colour() {
        let cfg = ReportConfig::default();
        let opaque = square(8, 2, 6, [0, 0, 0, 255], [255, 255, 255, 255]);
        let m = foreground(&opaque, 8, 8, cfg.background_tolerance, &cfg);
        assert_eq!(m.mask.iter().filter(|&&b| b).count(), 16);
        // White subject on transparent black: alpha decides, not the colour.
        let alpha = square(8, 0, 4, [255, 255, 255, 255], [0, 0, 0, 0]);
        let m = foreground(&alpha, 8, 8, cfg.background_tolerance, &cfg);
        assert_eq!(m.mask.iter().filter(|&&b| b).count(), 16);
        assert!(m.mask[0] && !m.mask[63]);
    }

    #[test]
    fn error_map_counts_and_colours_each_case() {
        let cfg = ReportConfig::default();
        let t = foreground(
            &square(4, 0, 2, [0, 0, 0, 255], [255; 4]),
            4,
            4,
            cfg.background_tolerance,
            &cfg,
        );
        let mut p = t.clone();
        // Predicted: the target's 2×2 block shifted right by one pixel, in grey.
        p.mask = (0..16)
            .map(|i| (i % 4 == 1 || i % 4 == 2) && i < 8)
            .collect();
        p.rgb = vec![[0.5, 0.5, 0.5]; 16];
        let (mask_map, colour_map, s) = error_maps(&p, &t, &cfg);
        assert_eq!((s.both, s.predicted_only, s.target_only), (2, 2, 2));
        assert!((s.iou - 2.0 / 6.0).abs() < 1e-12);
        assert!((s.colour_error.unwrap() - 0.5).abs() < 1e-6);
        assert_eq!(mask_map.get_pixel(0, 0).0, TARGET_ONLY);
        assert_eq!(mask_map.get_pixel(1, 0).0, BOTH);
        assert_eq!(mask_map.get_pixel(2, 0).0, PREDICTED_ONLY);
        assert_eq!(mask_map.get_pixel(3, 3).0, NEITHER);
        assert_eq!(
            colour_map.get_pixel(1, 0).0,
            ramp(1.0),
            "0.5 saturates the 0.25 scale"
        );
        assert_eq!(colour_map.get_pixel(0, 0).0, OUTSIDE);
    }

    #[test]
    fn preview_half_is_cut_only_for_the_side_by_side_layout() {
        let side_by_side = DynamicImage::ImageRgba8(RgbaImage::from_fn(20, 10, |x, _| {
            Rgba(if x < 10 { [0, 0, 0, 255] } else { [255; 4] })
        }));
        let left = preview_render_half(&side_by_side, 1.0);
        assert_eq!((left.width(), left.height()), (10, 10));
        assert!(left.to_rgba8().pixels().all(|p| p.0 == [0, 0, 0, 255]));
        // A 2:1 target's preview is 4:1; a plain 2:1 image of a 2:1 target stays whole.
        assert_eq!(preview_render_half(&side_by_side, 2.0).width(), 20);
    }

    #[test]
    fn exr_tags_and_albedo_are_read_by_channel_name() {
        use exr::prelude::*;
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("v.exr");
        let (w, h) = (3usize, 2usize);
        let tag: Vec<f32> = vec![1.0, 0.6, 0.4, 0.0, 0.9, 0.1];
        let albedo_r: Vec<f32> = vec![0.25; w * h];
        let chans = AnyChannels::sort(SmallVec::from_vec(vec![
            AnyChannel::new("tag.mirror", FlatSamples::F32(tag)),
            AnyChannel::new("tag.direct", FlatSamples::F32(vec![0.0; w * h])),
            AnyChannel::new("albedo.R", FlatSamples::F32(albedo_r)),
            AnyChannel::new("albedo.G", FlatSamples::F32(vec![0.5; w * h])),
            AnyChannel::new("albedo.B", FlatSamples::F32(vec![0.75; w * h])),
        ]));
        let layer = Layer::new(
            (w, h),
            LayerAttributes::default(),
            Encoding::FAST_LOSSLESS,
            chans,
        );
        Image::from_layer(layer).write().to_file(&path).unwrap();
        let cfg = ReportConfig::default();
        let m = exr_view(&path, ViewKind::Mirror, &cfg).unwrap();
        assert_eq!((m.width, m.height), (3, 2));
        assert_eq!(m.mask, vec![true, true, false, false, true, false]);
        assert!(m.rgb_is_albedo);
        assert_eq!(m.rgb[4], [0.25, 0.5, 0.75]);
        assert!(exr_view(&path, ViewKind::Hero, &cfg)
            .unwrap_err()
            .to_string()
            .contains("tag.hero"));
    }
}
