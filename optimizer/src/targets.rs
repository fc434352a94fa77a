//! Target images to masks and colours in the view frame.
//!
//! The image is fitted into the frame preserving its aspect (scaled to touch the frame on one
//! axis, centred) in normalised frame coordinates, so the fitting is the same at every output
//! resolution: the metrics call [`load_target`] at the path tracer's size and get the same
//! shape the optimizer saw at its own. Each output pixel averages a grid of sub-samples;
//! a sub-sample's foreground value is the bilinear interpolation of the source's 0/1
//! foreground, its colour the nearest foreground source pixel's.

use crate::config::TargetConfig;
use crate::error::TargetError;
use image::DynamicImage;
use std::path::{Path, PathBuf};

/// A target picture in the view frame: row-major, row 0 at the top.
#[derive(Debug, Clone, PartialEq)]
pub struct Target {
    pub width: u32,
    pub height: u32,
    /// 1 for foreground, 0 for background.
    pub mask: Vec<f32>,
    /// sRGB in [0, 1]; on background pixels the image's background colour.
    pub colour: Vec<[f32; 3]>,
    /// Share of the frame's pixels that are foreground.
    pub foreground_fraction: f32,
    /// Source image size.
    pub source_size: (u32, u32),
    /// How the foreground was found: `"alpha"` or `"border colour"`.
    pub foreground_from: &'static str,
    /// Background colour (sRGB): the border median, or white for alpha images.
    pub background: [f32; 3],
    pub path: PathBuf,
}

impl Target {
    pub fn index(&self, x: u32, y: u32) -> usize {
        (y * self.width + x) as usize
    }

    /// Width in pixels of the foreground's bounding box (0 when empty).
    pub fn foreground_width(&self) -> u32 {
        let (mut lo, mut hi) = (u32::MAX, 0u32);
        for y in 0..self.height {
            for x in 0..self.width {
                if self.mask[self.index(x, y)] > 0.5 {
                    lo = lo.min(x);
                    hi = hi.max(x + 1);
                }
            }
        }
        hi.saturating_sub(lo)
    }

    /// Mean colour of the foreground.
    pub fn mean_foreground_colour(&self) -> [f32; 3] {
        let mut sum = [0.0f64; 3];
        let mut n = 0.0f64;
        for (m, c) in self.mask.iter().zip(&self.colour) {
            if *m > 0.5 {
                for k in 0..3 {
                    sum[k] += c[k] as f64;
                }
                n += 1.0;
            }
        }
        sum.map(|s| (s / n.max(1.0)) as f32)
    }
}

/// Loads a target with the default [`TargetConfig`].
pub fn load_target(path: &Path, width: u32, height: u32) -> Result<Target, TargetError> {
    load_target_with(path, width, height, &TargetConfig::default())
}

/// The source image's foreground as 0/1 values and its colours, row-major.
struct Source {
    width: u32,
    height: u32,
    fg: Vec<f32>,
    colour: Vec<[f32; 3]>,
    foreground_from: &'static str,
    background: [f32; 3],
}

fn decode(path: &Path) -> Result<DynamicImage, TargetError> {
    let bytes = std::fs::read(path).map_err(|source| TargetError::Io {
        path: path.to_path_buf(),
        source,
    })?;
    let reader = image::ImageReader::new(std::io::Cursor::new(bytes))
        .with_guessed_format()
        .map_err(|e| TargetError::Decode {
            path: path.to_path_buf(),
            message: e.to_string(),
        })?;
    reader.decode().map_err(|e| TargetError::Decode {
        path: path.to_path_buf(),
        message: e.to_string(),
    })
}

fn median(values: &mut [f32]) -> f32 {
    values.sort_by(f32::total_cmp);
    values[values.len() / 2]
}

fn segment(img: &DynamicImage, path: &Path, cfg: &TargetConfig) -> Result<Source, TargetError> {
    let (w, h) = (img.width(), img.height());
    if w == 0 || h == 0 {
        return Err(TargetError::Size {
            path: path.to_path_buf(),
            width: w,
            height: h,
        });
    }
    let rgba = img.to_rgba32f();
    let px: Vec<[f32; 4]> = rgba.pixels().map(|p| p.0).collect();
    let has_transparency = img.color().has_alpha() && px.iter().any(|p| p[3] < 0.999);
    let (fg, background, from) = if has_transparency {
        let fg: Vec<f32> = px
            .iter()
            .map(|p| (p[3] > cfg.alpha_threshold) as u8 as f32)
            .collect();
        (fg, [1.0, 1.0, 1.0], "alpha")
    } else {
        // Border pixels give the background colour; the median ignores a shape that touches
        // the border in a few places.
        let mut border: [Vec<f32>; 3] = [Vec::new(), Vec::new(), Vec::new()];
        for y in 0..h {
            for x in 0..w {
                if x == 0 || y == 0 || x + 1 == w || y + 1 == h {
                    let p = px[(y * w + x) as usize];
                    for k in 0..3 {
                        border[k].push(p[k]);
                    }
                }
            }
        }
        let bg = [
            median(&mut border[0]),
            median(&mut border[1]),
            median(&mut border[2]),
        ];
        let fg = px
            .iter()
            .map(|p| {
                let d = (0..3).map(|k| (p[k] - bg[k]).abs()).fold(0.0, f32::max);
                (d > cfg.background_tolerance) as u8 as f32
            })
            .collect();
        (fg, bg, "border colour")
    };
    let count = fg.iter().filter(|&&v| v > 0.5).count();
    let how = match from {
        "alpha" => format!("alpha > {}", cfg.alpha_threshold),
        _ => format!(
            "pixels differing from the border colour [{:.2}, {:.2}, {:.2}] by more than {}",
            background[0], background[1], background[2], cfg.background_tolerance
        ),
    };
    if count == 0 {
        return Err(TargetError::Empty {
            path: path.to_path_buf(),
            how,
        });
    }
    let fraction = count as f32 / fg.len() as f32;
    if fraction > cfg.max_foreground {
        return Err(TargetError::Full {
            path: path.to_path_buf(),
            fraction,
            how,
        });
    }
    Ok(Source {
        width: w,
        height: h,
        fg,
        colour: px.iter().map(|p| [p[0], p[1], p[2]]).collect(),
        foreground_from: from,
        background,
    })
}

impl Source {
    fn fg_at(&self, x: i64, y: i64) -> f32 {
        if x < 0 || y < 0 || x >= self.width as i64 || y >= self.height as i64 {
            0.0
        } else {
            self.fg[(y as u32 * self.width + x as u32) as usize]
        }
    }

    /// Bilinear foreground at source position (x, y) in pixels (pixel centres at +0.5).
    fn coverage(&self, x: f32, y: f32) -> f32 {
        let fx = x - 0.5;
        let fy = y - 0.5;
        let x0 = fx.floor();
        let y0 = fy.floor();
        let (tx, ty) = (fx - x0, fy - y0);
        let (x0, y0) = (x0 as i64, y0 as i64);
        let a = self.fg_at(x0, y0) * (1.0 - tx) + self.fg_at(x0 + 1, y0) * tx;
        let b = self.fg_at(x0, y0 + 1) * (1.0 - tx) + self.fg_at(x0 + 1, y0 + 1) * tx;
        a * (1.0 - ty) + b * ty
    }

    /// Colour of the nearest foreground pixel among the 2×2 around (x, y), else the nearest.
    fn colour(&self, x: f32, y: f32) -> Option<[f32; 3]> {
        let xi = (x.floor() as i64).clamp(0, self.width as i64 - 1);
        let yi = (y.floor() as i64).clamp(0, self.height as i64 - 1);
        let nearest = (yi as u32 * self.width + xi as u32) as usize;
        if self.fg[nearest] > 0.5 {
            return Some(self.colour[nearest]);
        }
        let fx = (x - 0.5).floor() as i64;
        let fy = (y - 0.5).floor() as i64;
        for (dx, dy) in [(0, 0), (1, 0), (0, 1), (1, 1)] {
            if self.fg_at(fx + dx, fy + dy) > 0.5 {
                let i = ((fy + dy) as u32 * self.width + (fx + dx) as u32) as usize;
                return Some(self.colour[i]);
            }
        }
        None
    }
}

/// Loads `path`, finds its foreground and fits it into a `width` × `height` frame.
pub fn load_target_with(
    path: &Path,
    width: u32,
    height: u32,
    cfg: &TargetConfig,
) -> Result<Target, TargetError> {
    if width == 0 || height == 0 {
        return Err(TargetError::Size {
            path: path.to_path_buf(),
            width,
            height,
        });
    }
    let img = decode(path)?;
    let src = segment(&img, path, cfg)?;
    // Normalised fitting: the image spans `sw × sh` of the frame's unit square.
    let (iw, ih) = (src.width as f64, src.height as f64);
    let frame_aspect = width as f64 / height as f64;
    let image_aspect = iw / ih;
    let (sw, sh) = if image_aspect >= frame_aspect {
        (1.0, frame_aspect / image_aspect)
    } else {
        (image_aspect / frame_aspect, 1.0)
    };
    let (ox, oy) = ((1.0 - sw) * 0.5, (1.0 - sh) * 0.5);
    // Source pixels per output pixel, to choose the sub-sample count.
    let reduction = (iw / (sw * width as f64)).max(ih / (sh * height as f64));
    let sub = (reduction.ceil() as u32).clamp(2, cfg.max_supersample.max(2));
    let n = (width * height) as usize;
    let mut mask = vec![0.0f32; n];
    let mut colour = vec![src.background; n];
    let mut count = 0usize;
    for y in 0..height {
        for x in 0..width {
            let mut cov = 0.0f32;
            let mut csum = [0.0f32; 3];
            let mut cn = 0.0f32;
            for sy in 0..sub {
                for sx in 0..sub {
                    let u = (x as f64 + (sx as f64 + 0.5) / sub as f64) / width as f64;
                    let v = (y as f64 + (sy as f64 + 0.5) / sub as f64) / height as f64;
                    let qx = ((u - ox) / sw * iw) as f32;
                    let qy = ((v - oy) / sh * ih) as f32;
                    if qx < 0.0 || qy < 0.0 || qx > iw as f32 || qy > ih as f32 {
                        continue;
                    }
                    if src.coverage(qx, qy) >= 0.5 {
                        cov += 1.0;
                        if let Some(c) = src.colour(qx, qy) {
                            for k in 0..3 {
                                csum[k] += c[k];
                            }
                            cn += 1.0;
                        }
                    }
                }
            }
            let i = (y * width + x) as usize;
            if cov / (sub * sub) as f32 >= 0.5 {
                mask[i] = 1.0;
                count += 1;
                if cn > 0.0 {
                    colour[i] = csum.map(|s| s / cn);
                }
            }
        }
    }
    if count == 0 {
        return Err(TargetError::TooSmall {
            path: path.to_path_buf(),
            width,
            height,
        });
    }
    Ok(Target {
        width,
        height,
        mask,
        colour,
        foreground_fraction: count as f32 / n as f32,
        source_size: (src.width, src.height),
        foreground_from: src.foreground_from,
        background: src.background,
        path: path.to_path_buf(),
    })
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
    use image::{Rgb, RgbImage, Rgba, RgbaImage};

    fn save_rgb(dir: &Path, name: &str, img: &RgbImage) -> PathBuf {
        let p = dir.join(name);
        img.save(&p).unwrap();
        p
    }

    #[test]
    fn border_background_and_aspect_fit_are_resolution_independent() {
        let dir = tempfile::tempdir().unwrap();
        // A 200×100 white image with a red square in the middle 50×50.
        let mut img = RgbImage::from_pixel(200, 100, Rgb([255, 255, 255]));
        for y in 25..75 {
            for x in 75..125 {
                img.put_pixel(x, y, Rgb([255, 0, 0]));
            }
        }
        let p = save_rgb(dir.path(), "a.png", &img);
        let small = load_target(&p, 64, 64).unwrap();
        let big = load_target(&p, 256, 256).unwrap();
        // Fitted by width: the 200 px span the frame, so the square spans a quarter of it.
        assert!((small.foreground_fraction - 1.0 / 16.0).abs() < 0.01);
        assert!((big.foreground_fraction - small.foreground_fraction).abs() < 0.005);
        assert_eq!(big.foreground_width(), 64);
        let c = big.colour[big.index(128, 128)];
        assert!(c[0] > 0.99 && c[1] < 0.01);
        assert_eq!(big.foreground_from, "border colour");
    }

    #[test]
    fn alpha_is_used_when_present() {
        let dir = tempfile::tempdir().unwrap();
        let mut img = RgbaImage::from_pixel(40, 40, Rgba([0, 0, 0, 0]));
        for y in 0..20 {
            for x in 0..40 {
                img.put_pixel(x, y, Rgba([0, 0, 255, 255]));
            }
        }
        let p = dir.path().join("a.png");
        img.save(&p).unwrap();
        let t = load_target(&p, 32, 32).unwrap();
        assert_eq!(t.foreground_from, "alpha");
        assert!((t.foreground_fraction - 0.5).abs() < 0.01);
        assert_eq!(t.mask[t.index(5, 2)], 1.0);
        assert_eq!(t.mask[t.index(5, 30)], 0.0);
    }

    #[test]
    fn bad_images_are_refused_with_the_file_named() {
        let dir = tempfile::tempdir().unwrap();
        let corrupt = dir.path().join("corrupt.png");
        std::fs::write(&corrupt, b"\x89PNG\r\n\x1a\nthis is not a png").unwrap();
        let e = load_target(&corrupt, 32, 32).unwrap_err().to_string();
        assert!(
            e.contains("corrupt.png") && e.contains("not a readable"),
            "{e}"
        );
        let missing = dir.path().join("missing.png");
        let e = load_target(&missing, 32, 32).unwrap_err().to_string();
        assert!(
            e.contains("missing.png") && e.contains("cannot read"),
            "{e}"
        );
        let blank = save_rgb(
            dir.path(),
            "blank.png",
            &RgbImage::from_pixel(20, 20, Rgb([9, 9, 9])),
        );
        let e = load_target(&blank, 32, 32).unwrap_err().to_string();
        assert!(e.contains("blank.png") && e.contains("empty"), "{e}");
        let mut full = RgbaImage::from_pixel(20, 20, Rgba([9, 9, 9, 255]));
        full.put_pixel(0, 0, Rgba([9, 9, 9, 254]));
        let p = dir.path().join("full.png");
        full.save(&p).unwrap();
        let e = load_target(&p, 32, 32).unwrap_err().to_string();
        assert!(e.contains("full.png") && e.contains("fills"), "{e}");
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
