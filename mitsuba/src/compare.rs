//! Statistical comparison of two Monte Carlo renders of the same scene (ours and Mitsuba's),
//! deciding "equal up to noise" with numbers instead of eyeballing.
//!
//! Each image comes with a per-pixel variance of its pixel mean. For every `block`×`block`
//! tile and channel, the difference of the tile means is divided by its standard error (the
//! pixels are independent, so tile variances add): a z-score. The images agree when at most
//! `max_outlier_share` of the tiles have |z| > `z_threshold`, and every channel's whole-image
//! mean differs by less than `max_mean_se` standard errors and less than `max_mean_rel` of
//! the reference's mean. Pixels whose two variances are both zero (directly seen emitters,
//! black background) get a variance floor of (`relative_floor` · value)², so float rounding
//! cannot fail a tile that both renderers compute exactly.

use crate::error::CompareError;
use serde::{Deserialize, Serialize};

/// Thresholds of the check, with the defaults of issue 6.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct CompareConfig {
    /// Tile side in pixels.
    pub block: usize,
    /// |z| above which a tile counts as an outlier.
    pub z_threshold: f64,
    /// Largest share of outlier tiles that still passes.
    pub max_outlier_share: f64,
    /// Largest whole-image mean difference, in standard errors.
    pub max_mean_se: f64,
    /// Largest whole-image mean difference, relative to the reference mean.
    pub max_mean_rel: f64,
    /// Relative variance floor for noise-free pixels.
    pub relative_floor: f64,
}

impl Default for CompareConfig {
    fn default() -> Self {
        CompareConfig {
            block: 8,
            z_threshold: 4.0,
            max_outlier_share: 0.01,
            max_mean_se: 3.0,
            max_mean_rel: 0.01,
            relative_floor: 1e-5,
        }
    }
}

/// A render as the comparison sees it: pixel means and the variance of each mean.
#[derive(Debug, Clone, Copy)]
pub struct NoisyImage<'a> {
    pub width: usize,
    pub height: usize,
    pub mean: &'a [[f32; 3]],
    pub variance: &'a [[f32; 3]],
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ChannelStats {
    pub ours_mean: f64,
    pub reference_mean: f64,
    pub difference: f64,
    pub standard_error: f64,
    /// difference / standard error.
    pub z: f64,
    /// |difference| / reference mean.
    pub relative_difference: f64,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct CompareResult {
    pub width: usize,
    pub height: usize,
    pub blocks: usize,
    pub outlier_blocks: usize,
    pub outlier_share: f64,
    pub max_abs_z: f64,
    /// R, G, B.
    pub channels: Vec<ChannelStats>,
    pub pass: bool,
    /// Why it failed, in words (empty when it passed).
    pub failures: Vec<String>,
    pub config: CompareConfig,
}

fn floored(v_a: f64, v_b: f64, value: f64, floor: f64) -> f64 {
    let v = v_a + v_b;
    let f = (floor * value).powi(2) + 1e-30;
    v.max(f)
}

/// Compares `ours` against `reference` (same size).
pub fn compare_images(
    ours: NoisyImage,
    reference: NoisyImage,
    config: &CompareConfig,
) -> Result<CompareResult, CompareError> {
    if ours.width != reference.width || ours.height != reference.height {
        return Err(CompareError::SizeMismatch {
            ours_width: ours.width,
            ours_height: ours.height,
            reference_width: reference.width,
            reference_height: reference.height,
        });
    }
    let (w, h) = (ours.width, ours.height);
    let n = w * h;
    for (name, img) in [("ours", &ours), ("reference", &reference)] {
        if img.mean.len() != n || img.variance.len() != n {
            return Err(CompareError::Buffers {
                image: name,
                width: w,
                height: h,
            });
        }
    }
    if config.block == 0 {
        return Err(CompareError::ZeroBlock);
    }
    let b = config.block;
    let (bx, by) = (w.div_ceil(b), h.div_ceil(b));
    let mut outliers = 0;
    let mut max_abs_z: f64 = 0.0;
    for ty in 0..by {
        for tx in 0..bx {
            let mut diff = [0f64; 3];
            let mut var = [0f64; 3];
            let mut count = 0usize;
            for y in ty * b..((ty + 1) * b).min(h) {
                for x in tx * b..((tx + 1) * b).min(w) {
                    let i = y * w + x;
                    count += 1;
                    for c in 0..3 {
                        let (a, r) = (ours.mean[i][c] as f64, reference.mean[i][c] as f64);
                        diff[c] += a - r;
                        var[c] += floored(
                            ours.variance[i][c] as f64,
                            reference.variance[i][c] as f64,
                            0.5 * (a.abs() + r.abs()),
                            config.relative_floor,
                        );
                    }
                }
            }
            let mut outlier = false;
            for c in 0..3 {
                // Means over the tile: both the difference and its variance scale by 1/count.
                let z = (diff[c] / count as f64) / (var[c].sqrt() / count as f64);
                let z = if z.is_finite() { z } else { f64::INFINITY };
                max_abs_z = max_abs_z.max(z.abs());
                outlier |= z.abs() > config.z_threshold;
            }
            outliers += outlier as usize;
        }
    }
    let blocks = bx * by;
    let outlier_share = outliers as f64 / blocks as f64;

    let mut channels = Vec::with_capacity(3);
    let mut failures = Vec::new();
    for c in 0..3 {
        let (mut so, mut sr, mut sv) = (0f64, 0f64, 0f64);
        for i in 0..n {
            let (a, r) = (ours.mean[i][c] as f64, reference.mean[i][c] as f64);
            so += a;
            sr += r;
            sv += floored(
                ours.variance[i][c] as f64,
                reference.variance[i][c] as f64,
                0.5 * (a.abs() + r.abs()),
                config.relative_floor,
            );
        }
        let (mo, mr) = (so / n as f64, sr / n as f64);
        let se = sv.sqrt() / n as f64;
        let d = mo - mr;
        let rel = if mr.abs() > 0.0 {
            d.abs() / mr.abs()
        } else if d == 0.0 {
            0.0
        } else {
            f64::INFINITY
        };
        let z = d / se;
        let name = ["R", "G", "B"][c];
        if z.abs() >= config.max_mean_se {
            failures.push(format!(
                "channel {name}: whole-image means differ by {:.2} standard errors (ours {mo:.6}, reference {mr:.6})",
                z.abs()
            ));
        }
        if rel >= config.max_mean_rel {
            failures.push(format!(
                "channel {name}: whole-image means differ by {:.2}% (ours {mo:.6}, reference {mr:.6})",
                100.0 * rel
            ));
        }
        channels.push(ChannelStats {
            ours_mean: mo,
            reference_mean: mr,
            difference: d,
            standard_error: se,
            z,
            relative_difference: rel,
        });
    }
    if outlier_share > config.max_outlier_share {
        failures.insert(
            0,
            format!(
                "{outliers} of {blocks} {b}×{b} tiles ({:.1}%) differ by more than {} standard errors (largest |z| {:.1})",
                100.0 * outlier_share,
                config.z_threshold,
                max_abs_z
            ),
        );
    }
    Ok(CompareResult {
        width: w,
        height: h,
        blocks,
        outlier_blocks: outliers,
        outlier_share,
        max_abs_z,
        channels,
        pass: failures.is_empty(),
        failures,
        config: *config,
    })
}

/// A side-by-side picture for people: ours | reference | signed difference × `gain` (red where
/// ours is brighter, blue where the reference is), all tone-mapped with the same exposure.
pub fn side_by_side(
    ours: NoisyImage,
    reference: NoisyImage,
    exposure: f32,
    gain: f32,
) -> image::RgbImage {
    let (w, h) = (ours.width as u32, ours.height as u32);
    let mut out = image::RgbImage::new(3 * w, h);
    let enc = |x: f32| (scenes::linear_to_srgb(x * exposure) * 255.0).round() as u8;
    for y in 0..h {
        for x in 0..w {
            let i = (y * w + x) as usize;
            let a = ours.mean[i];
            let r = reference.mean[i];
            out.put_pixel(x, y, image::Rgb(a.map(enc)));
            out.put_pixel(x + w, y, image::Rgb(r.map(enc)));
            let d = (0..3).map(|c| a[c] - r[c]).sum::<f32>() / 3.0 * exposure * gain;
            let m = (d.abs().min(1.0) * 255.0) as u8;
            let px = if d >= 0.0 { [m, 0, 0] } else { [0, 0, m] };
            out.put_pixel(x + 2 * w, y, image::Rgb(px));
        }
    }
    out
}

/// An exposure that maps the 99th percentile of luminance to 0.9, for previews.
pub fn auto_exposure(mean: &[[f32; 3]]) -> f32 {
    let mut lum: Vec<f32> = mean
        .iter()
        .map(|c| 0.2126 * c[0] + 0.7152 * c[1] + 0.0722 * c[2])
        .filter(|x| x.is_finite())
        .collect();
    if lum.is_empty() {
        return 1.0;
    }
    let k = ((lum.len() - 1) as f32 * 0.99) as usize;
    let (_, p, _) = lum.select_nth_unstable_by(k, |a, b| a.total_cmp(b));
    if *p > 0.0 {
        0.9 / *p
    } else {
        1.0
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{RngExt, SeedableRng};

    /// A smooth test picture with Gaussian noise of known variance per pixel mean.
    fn noisy(
        w: usize,
        h: usize,
        scale: f32,
        sigma: f32,
        seed: u64,
        flip_x: bool,
    ) -> (Vec<[f32; 3]>, Vec<[f32; 3]>) {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
        let mut mean = Vec::with_capacity(w * h);
        for y in 0..h {
            for x in 0..w {
                let xx = if flip_x { w - 1 - x } else { x };
                let base = [
                    0.2 + 0.6 * xx as f32 / w as f32,
                    0.3 + 0.4 * y as f32 / h as f32,
                    0.5,
                ];
                // Box–Muller for normal noise.
                let mut px = [0f32; 3];
                for c in 0..3 {
                    let u1: f32 = rng.random::<f32>().max(1e-7);
                    let u2: f32 = rng.random();
                    let g = (-2.0 * u1.ln()).sqrt() * (std::f32::consts::TAU * u2).cos();
                    px[c] = scale * base[c] + sigma * g;
                }
                mean.push(px);
            }
        }
        (mean, vec![[sigma * sigma; 3]; w * h])
    }

    fn img<'a>(w: usize, h: usize, m: &'a (Vec<[f32; 3]>, Vec<[f32; 3]>)) -> NoisyImage<'a> {
        NoisyImage {
            width: w,
            height: h,
            mean: &m.0,
            variance: &m.1,
        }
    }

    #[test]
    fn independent_noise_of_the_same_image_passes() {
        let (w, h) = (64, 48);
        let a = noisy(w, h, 1.0, 0.05, 1, false);
        let b = noisy(w, h, 1.0, 0.05, 2, false);
        let r = compare_images(img(w, h, &a), img(w, h, &b), &CompareConfig::default()).unwrap();
        assert!(r.pass, "{:?}", r.failures);
        assert_eq!(r.blocks, 8 * 6);
    }

    #[test]
    fn a_ten_percent_darker_image_fails() {
        let (w, h) = (64, 48);
        let a = noisy(w, h, 0.9, 0.05, 1, false);
        let b = noisy(w, h, 1.0, 0.05, 2, false);
        let r = compare_images(img(w, h, &a), img(w, h, &b), &CompareConfig::default()).unwrap();
        assert!(!r.pass);
        assert!(r.channels.iter().all(|c| c.difference < 0.0));
    }

    #[test]
    fn a_left_right_flip_fails_even_with_equal_means() {
        let (w, h) = (64, 48);
        let a = noisy(w, h, 1.0, 0.02, 1, true);
        let b = noisy(w, h, 1.0, 0.02, 2, false);
        let r = compare_images(img(w, h, &a), img(w, h, &b), &CompareConfig::default()).unwrap();
        assert!(!r.pass);
        assert!(r.outlier_share > 0.5, "{}", r.outlier_share);
    }

    #[test]
    fn exact_noise_free_images_pass_and_sizes_must_match() {
        let m = vec![[0.5f32; 3]; 16];
        let v = vec![[0f32; 3]; 16];
        let a = NoisyImage {
            width: 4,
            height: 4,
            mean: &m,
            variance: &v,
        };
        assert!(
            compare_images(a, a, &CompareConfig::default())
                .unwrap()
                .pass
        );
        let b = NoisyImage {
            width: 2,
            height: 8,
            mean: &m,
            variance: &v,
        };
        assert!(compare_images(a, b, &CompareConfig::default()).is_err());
    }
}
