//! Target images to masks and colours in the view frame: the one owner of target decoding,
//! segmentation ([`ForegroundRule`]: alpha, else the border colour) and resampling.
//!
//! The image is fitted into the frame preserving its aspect (scaled to touch the frame on one
//! axis, centred) in normalised frame coordinates, so the fitting is the same at every output
//! resolution: the metrics call [`load_target`] at the path tracer's size and get the same
//! shape the optimizer saw at its own. Each output pixel averages a grid of sub-samples;
//! a sub-sample's foreground value is the bilinear interpolation of the source's 0/1
//! foreground, its colour the nearest foreground source pixel's.

use image::DynamicImage;
use std::path::{Path, PathBuf};

/// Segmentation and resampling settings (the optimizer's `[targets]` section holds the same
/// keys and converts to this).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SegmentConfig {
    /// RGBA images: alpha above this is foreground (default 0.5).
    pub alpha_threshold: f32,
    /// RGB images (or RGBA with no transparent pixel): a pixel is foreground when a channel
    /// differs from the border's median colour by more than this, in sRGB units (default 0.1).
    pub background_tolerance: f32,
    /// Refuse images whose foreground covers more than this share of the pixels (default
    /// 0.99): nothing would be left to carve.
    pub max_foreground: f32,
    /// Most sub-samples per output pixel and axis when reducing a large image (default 8).
    pub max_supersample: u32,
}

impl Default for SegmentConfig {
    fn default() -> Self {
        SegmentConfig {
            alpha_threshold: 0.5,
            background_tolerance: 0.1,
            max_foreground: 0.99,
            max_supersample: 8,
        }
    }
}

/// Largest target picture, in pixels (8192²): a design resamples its targets to a few hundred
/// pixels across, and a larger picture would need gigabytes to decode and segment.
pub const MAX_TARGET_PIXELS: u64 = 8192 * 8192;

/// Errors of target loading; each names the file and what is wrong.
#[derive(Debug, thiserror::Error)]
pub enum TargetError {
    #[error("{path}: cannot read image: {message}")]
    Io { path: PathBuf, message: String },
    #[error("{path}: the image is {width}×{height} pixels, more than a target may have ({} megapixels, 8192×8192); scale it down (a design uses a few hundred pixels across)", MAX_TARGET_PIXELS / 1_000_000)]
    TooLarge {
        path: PathBuf,
        width: u32,
        height: u32,
    },
    #[error("{path}: not a readable PNG/JPEG/WebP image (corrupt or unsupported): {message}")]
    Decode { path: PathBuf, message: String },
    #[error("{path}: the image is {width}×{height} pixels; it needs at least one pixel")]
    Size {
        path: PathBuf,
        width: u32,
        height: u32,
    },
    #[error("{path}: the foreground is empty ({how}); draw the shape on a plain background or use transparency")]
    Empty { path: PathBuf, how: String },
    #[error("{path}: the foreground fills {:.1}% of the image ({how}); nothing is left to carve — use a plain background or transparency", fraction * 100.0)]
    Full {
        path: PathBuf,
        fraction: f32,
        how: String,
    },
    #[error("{path}: the foreground covers no pixel at {width}×{height} once fitted into the view frame (it is too thin or too small)")]
    TooSmall {
        path: PathBuf,
        width: u32,
        height: u32,
    },
}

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

/// Loads a target with the default [`SegmentConfig`].
pub fn load_target(path: &Path, width: u32, height: u32) -> Result<Target, TargetError> {
    load_target_with(path, width, height, &SegmentConfig::default())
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
    let bytes = std::fs::read(path).map_err(|e| TargetError::Io {
        path: path.to_path_buf(),
        message: e.to_string(),
    })?;
    let decode_error = |e: image::ImageError| TargetError::Decode {
        path: path.to_path_buf(),
        message: e.to_string(),
    };
    let reader = || {
        image::ImageReader::new(std::io::Cursor::new(bytes.as_slice()))
            .with_guessed_format()
            .map_err(|e| decode_error(image::ImageError::IoError(e)))
    };
    // The size first (from the header): a valid but huge picture is refused by name, not
    // called corrupt by the decoder's memory limit.
    let (width, height) = reader()?.into_dimensions().map_err(decode_error)?;
    let too_large = || TargetError::TooLarge {
        path: path.to_path_buf(),
        width,
        height,
    };
    if u64::from(width) * u64::from(height) > MAX_TARGET_PIXELS {
        return Err(too_large());
    }
    reader()?.decode().map_err(|e| match e {
        image::ImageError::Limits(_) => too_large(),
        e => decode_error(e),
    })
}

fn median(values: &mut [f32]) -> f32 {
    values.sort_by(f32::total_cmp);
    values[values.len() / 2]
}

/// The median colour (sRGB in [0, 1]) of the image's one-pixel border: the background of a
/// picture whose subject does not touch every edge (the median ignores a shape that touches
/// the border in a few places).
pub fn border_colour(img: &DynamicImage) -> [f32; 3] {
    let rgba = img.to_rgba32f();
    let (w, h) = rgba.dimensions();
    let mut border: [Vec<f32>; 3] = [Vec::new(), Vec::new(), Vec::new()];
    for y in 0..h {
        for x in 0..w {
            if x == 0 || y == 0 || x + 1 == w || y + 1 == h {
                let p = rgba.get_pixel(x, y).0;
                for k in 0..3 {
                    border[k].push(p[k]);
                }
            }
        }
    }
    [
        median(&mut border[0]),
        median(&mut border[1]),
        median(&mut border[2]),
    ]
}

/// How a picture's foreground is told from its background: the segmentation rule of every
/// target (and of the reports' PNG fallback), decided once per image.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum ForegroundRule {
    /// The image has a transparent pixel: foreground where alpha exceeds `threshold`.
    Alpha { threshold: f32 },
    /// Opaque image: foreground where a channel differs from `background` (the border's
    /// median colour) by more than `tolerance`, in sRGB units in [0, 1].
    BorderColour {
        background: [f32; 3],
        tolerance: f32,
    },
}

impl ForegroundRule {
    /// The rule of `img`: alpha when it has a transparent pixel, else its border colour.
    pub fn of_image(img: &DynamicImage, alpha_threshold: f32, background_tolerance: f32) -> Self {
        let has_transparency =
            img.color().has_alpha() && img.to_rgba32f().pixels().any(|p| p.0[3] < 0.999);
        if has_transparency {
            ForegroundRule::Alpha {
                threshold: alpha_threshold,
            }
        } else {
            ForegroundRule::BorderColour {
                background: border_colour(img),
                tolerance: background_tolerance,
            }
        }
    }

    /// Whether a pixel (RGBA in [0, 1]) is foreground.
    pub fn is_foreground(&self, p: [f32; 4]) -> bool {
        match *self {
            ForegroundRule::Alpha { threshold } => p[3] > threshold,
            ForegroundRule::BorderColour {
                background,
                tolerance,
            } => {
                (0..3)
                    .map(|k| (p[k] - background[k]).abs())
                    .fold(0.0, f32::max)
                    > tolerance
            }
        }
    }

    /// The background colour: the border median, or white for alpha images.
    pub fn background(&self) -> [f32; 3] {
        match *self {
            ForegroundRule::Alpha { .. } => [1.0, 1.0, 1.0],
            ForegroundRule::BorderColour { background, .. } => background,
        }
    }

    /// `"alpha"` or `"border colour"`, as [`Target::foreground_from`] reports it.
    pub fn name(&self) -> &'static str {
        match self {
            ForegroundRule::Alpha { .. } => "alpha",
            ForegroundRule::BorderColour { .. } => "border colour",
        }
    }

    /// The rule in words, for error messages.
    fn describe(&self) -> String {
        match *self {
            ForegroundRule::Alpha { threshold } => format!("alpha > {threshold}"),
            ForegroundRule::BorderColour {
                background,
                tolerance,
            } => format!(
                "pixels differing from the border colour [{:.2}, {:.2}, {:.2}] by more than {}",
                background[0], background[1], background[2], tolerance
            ),
        }
    }
}

fn segment(img: &DynamicImage, path: &Path, cfg: &SegmentConfig) -> Result<Source, TargetError> {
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
    let rule = ForegroundRule::of_image(img, cfg.alpha_threshold, cfg.background_tolerance);
    let fg: Vec<f32> = px
        .iter()
        .map(|&p| rule.is_foreground(p) as u8 as f32)
        .collect();
    let count = fg.iter().filter(|&&v| v > 0.5).count();
    if count == 0 {
        return Err(TargetError::Empty {
            path: path.to_path_buf(),
            how: rule.describe(),
        });
    }
    let fraction = count as f32 / fg.len() as f32;
    if fraction > cfg.max_foreground {
        return Err(TargetError::Full {
            path: path.to_path_buf(),
            fraction,
            how: rule.describe(),
        });
    }
    Ok(Source {
        width: w,
        height: h,
        fg,
        colour: px.iter().map(|p| [p[0], p[1], p[2]]).collect(),
        foreground_from: rule.name(),
        background: rule.background(),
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
    cfg: &SegmentConfig,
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
}
