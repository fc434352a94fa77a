//! Target images for the optimizer. Loading, segmentation and resampling have one owner,
//! `formats::target`; this module adds what only the design needs: loading with the
//! [`TargetConfig`] and the pair warnings.

use crate::config::TargetConfig;
use formats::target::SegmentConfig;
use std::path::Path;

pub use formats::target::{Target, TargetError};

/// The segmentation part of the optimizer's `[targets]` settings.
pub fn segment_config(cfg: &TargetConfig) -> SegmentConfig {
    SegmentConfig {
        alpha_threshold: cfg.alpha_threshold,
        background_tolerance: cfg.background_tolerance,
        max_foreground: cfg.max_foreground,
        max_supersample: cfg.max_supersample,
    }
}

/// Loads a target with the default [`TargetConfig`].
pub fn load_target(path: &Path, width: u32, height: u32) -> Result<Target, TargetError> {
    load_target_with(path, width, height, &TargetConfig::default())
}

/// Loads `path`, finds its foreground and fits it into a `width` × `height` frame
/// (`formats::target::load_target_with` with the optimizer's settings).
pub fn load_target_with(
    path: &Path,
    width: u32,
    height: u32,
    cfg: &TargetConfig,
) -> Result<Target, TargetError> {
    formats::target::load_target_with(path, width, height, &segment_config(cfg))
}

/// IoU of a mask with itself after box reduction to `grid` pixels across and nearest
/// upsampling back: how much of the shape a grid of that resolution can hold.
pub fn detail_iou(t: &Target, grid: usize) -> f32 {
    let (w, h) = (t.width as usize, t.height as usize);
    let gw = grid.min(w).max(1);
    let gh = ((grid as f64 * h as f64 / w as f64).round() as usize).clamp(1, h);
    let mut coarse = vec![0.0f32; gw * gh];
    let mut counts = vec![0.0f32; gw * gh];
    for y in 0..h {
        for x in 0..w {
            let c = (y * gh / h) * gw + x * gw / w;
            coarse[c] += t.mask[y * w + x];
            counts[c] += 1.0;
        }
    }
    let (mut inter, mut union) = (0.0f32, 0.0f32);
    for y in 0..h {
        for x in 0..w {
            let c = (y * gh / h) * gw + x * gw / w;
            let a = coarse[c] / counts[c] >= 0.5;
            let b = t.mask[y * w + x] > 0.5;
            inter += (a && b) as u8 as f32;
            union += (a || b) as u8 as f32;
        }
    }
    if union == 0.0 {
        1.0
    } else {
        inter / union
    }
}

/// Warnings about a target pair, with numbers: unequal widths and detail beyond the grid.
pub fn pair_warnings(a: &Target, b: &Target, grid: usize, cfg: &TargetConfig) -> Vec<String> {
    let mut out = Vec::new();
    let (wa, wb) = (a.foreground_width() as f32, b.foreground_width() as f32);
    let ratio = wa.max(wb) / wa.min(wb).max(1.0);
    if ratio > cfg.width_ratio_warning {
        out.push(format!(
            "the foregrounds' widths differ by {ratio:.2}× ({} px in {}, {} px in {} at {}×{}); \
             above {}× the method is known to leave one view incomplete",
            wa,
            a.path.display(),
            wb,
            b.path.display(),
            a.width,
            a.height,
            cfg.width_ratio_warning
        ));
    }
    for t in [a, b] {
        let iou = detail_iou(t, grid);
        if iou < cfg.detail_iou_warning {
            out.push(format!(
                "{}: the image has more detail than a {grid}³ grid can hold: reduced to \
                 {grid} pixels across it keeps an IoU of {iou:.3} with itself (below {}); \
                 use a larger --grid or a simpler picture",
                t.path.display(),
                cfg.detail_iou_warning
            ));
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use image::{Rgb, RgbImage};
    use std::path::PathBuf;

    fn save_rgb(dir: &Path, name: &str, img: &RgbImage) -> PathBuf {
        let p = dir.join(name);
        img.save(&p).unwrap();
        p
    }

    #[test]
    fn warnings_name_width_ratio_and_detail() {
        let dir = tempfile::tempdir().unwrap();
        let mut wide = RgbImage::from_pixel(100, 100, Rgb([255, 255, 255]));
        let mut narrow = wide.clone();
        for y in 40..60 {
            for x in 10..90 {
                wide.put_pixel(x, y, Rgb([0, 0, 0]));
            }
            for x in 45..55 {
                narrow.put_pixel(x, y, Rgb([0, 0, 0]));
            }
        }
        // Fine stripes: far more detail than 16 voxels can hold.
        let mut stripes = RgbImage::from_pixel(256, 256, Rgb([255, 255, 255]));
        for y in 20..236 {
            for x in 20..236 {
                if (x / 3) % 2 == 0 {
                    stripes.put_pixel(x, y, Rgb([0, 0, 0]));
                }
            }
        }
        let a = load_target(&save_rgb(dir.path(), "w.png", &wide), 64, 64).unwrap();
        let b = load_target(&save_rgb(dir.path(), "n.png", &narrow), 64, 64).unwrap();
        let s = load_target(&save_rgb(dir.path(), "s.png", &stripes), 128, 128).unwrap();
        let cfg = TargetConfig::default();
        let w = pair_warnings(&a, &b, 64, &cfg);
        assert!(w.iter().any(|m| m.contains("widths differ")), "{w:?}");
        assert!(pair_warnings(&a, &a, 64, &cfg).is_empty());
        let w = pair_warnings(&s, &s, 16, &cfg);
        assert!(w.iter().any(|m| m.contains("more detail")), "{w:?}");
    }
}
