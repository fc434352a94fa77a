//! Exact Euclidean distance transform of a binary mask (Felzenszwalb & Huttenlocher, "Distance
//! Transforms of Sampled Functions", 2012).
//!
//! For every pixel `p` the transform gives `min over q in mask of |p − q|²`, with pixel centres
//! on the integer grid. It is separable: a 1D transform of every column of the indicator
//! function `f(q) = 0 if q in mask, ∞ otherwise`, then a 1D transform of every row of the
//! result. Each 1D pass computes the lower envelope of the parabolas `(x − q)² + f(q)` in
//! linear time, so the whole transform is O(W·H) and exact (no chamfer approximation).

use rayon::prelude::*;

/// Squared Euclidean distance, in pixels², from every pixel to the nearest pixel with
/// `mask[i] == true`, row-major `width × height`. Pixels are `f64::INFINITY` when the mask is
/// empty.
///
/// # Panics
/// When `mask.len() != width * height` (a caller bug, not user input).
pub fn squared_distance_transform(mask: &[bool], width: usize, height: usize) -> Vec<f64> {
    assert_eq!(mask.len(), width * height, "mask size does not match");
    if width == 0 || height == 0 {
        return Vec::new();
    }
    // Pass 1 over columns. Work on the transposed image so that both passes run over
    // contiguous rows (cache-friendly, and each row is an independent rayon task).
    let mut transposed = vec![0.0f64; width * height];
    transposed.par_chunks_mut(height).enumerate().for_each_init(
        || Scratch::new(height),
        |scratch, (x, column)| {
            for (y, f) in column.iter_mut().enumerate() {
                *f = if mask[y * width + x] {
                    0.0
                } else {
                    f64::INFINITY
                };
            }
            transform_1d(column, scratch);
        },
    );
    // Pass 2 over rows of the column result.
    let mut out = vec![0.0f64; width * height];
    out.par_chunks_mut(width).enumerate().for_each_init(
        || Scratch::new(width),
        |scratch, (y, row)| {
            for (x, f) in row.iter_mut().enumerate() {
                *f = transposed[x * height + y];
            }
            transform_1d(row, scratch);
        },
    );
    out
}

/// Euclidean distance (pixels) from every pixel to the nearest mask pixel.
pub fn distance_transform(mask: &[bool], width: usize, height: usize) -> Vec<f64> {
    let mut d = squared_distance_transform(mask, width, height);
    d.iter_mut().for_each(|v| *v = v.sqrt());
    d
}

/// Buffers of one 1D pass, reused across rows so the hot loop does not allocate.
struct Scratch {
    /// Locations of the parabolas in the lower envelope.
    v: Vec<usize>,
    /// Boundaries between envelope parabolas (`z[k]`..`z[k+1]` is where `v[k]` is lowest).
    z: Vec<f64>,
    /// Copy of the input samples.
    f: Vec<f64>,
}

impl Scratch {
    fn new(n: usize) -> Self {
        Scratch {
            v: vec![0; n],
            z: vec![0.0; n + 1],
            f: vec![0.0; n],
        }
    }
}

/// In-place 1D squared distance transform of sampled function `d` (∞ = no parabola).
fn transform_1d(d: &mut [f64], s: &mut Scratch) {
    let n = d.len();
    s.f[..n].copy_from_slice(d);
    let f = &s.f;
    // Build the lower envelope from the finite samples only: an infinite parabola never
    // contributes, and skipping it avoids ∞ − ∞ in the intersection formula.
    let mut k: isize = -1;
    for q in 0..n {
        if !f[q].is_finite() {
            continue;
        }
        loop {
            if k < 0 {
                k = 0;
                s.v[0] = q;
                s.z[0] = f64::NEG_INFINITY;
                s.z[1] = f64::INFINITY;
                break;
            }
            let vk = s.v[k as usize];
            // Intersection of the parabolas rooted at q and at vk.
            let qf = q as f64;
            let vf = vk as f64;
            let sx = ((f[q] + qf * qf) - (f[vk] + vf * vf)) / (2.0 * (qf - vf));
            if sx <= s.z[k as usize] {
                k -= 1;
                continue;
            }
            k += 1;
            s.v[k as usize] = q;
            s.z[k as usize] = sx;
            s.z[k as usize + 1] = f64::INFINITY;
            break;
        }
    }
    if k < 0 {
        d.iter_mut().for_each(|x| *x = f64::INFINITY);
        return;
    }
    let mut j = 0usize;
    for (x, out) in d.iter_mut().enumerate() {
        let xf = x as f64;
        while s.z[j + 1] < xf {
            j += 1;
        }
        let vj = s.v[j] as f64;
        *out = (xf - vj) * (xf - vj) + f[s.v[j]];
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{RngExt, SeedableRng};

    fn brute_force(mask: &[bool], w: usize, h: usize) -> Vec<f64> {
        let mut out = vec![f64::INFINITY; w * h];
        for y in 0..h {
            for x in 0..w {
                for qy in 0..h {
                    for qx in 0..w {
                        if mask[qy * w + qx] {
                            let dx = x as f64 - qx as f64;
                            let dy = y as f64 - qy as f64;
                            out[y * w + x] = out[y * w + x].min(dx * dx + dy * dy);
                        }
                    }
                }
            }
        }
        out
    }

    #[test]
    fn matches_brute_force_on_random_masks() {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(7);
        for &(w, h, density) in &[(1, 1, 0.5), (17, 9, 0.02), (23, 31, 0.1), (40, 40, 0.005)] {
            let mask: Vec<bool> = (0..w * h).map(|_| rng.random::<f64>() < density).collect();
            let fast = squared_distance_transform(&mask, w, h);
            let slow = brute_force(&mask, w, h);
            for (i, (a, b)) in fast.iter().zip(&slow).enumerate() {
                assert!(
                    a == b || (a.is_infinite() && b.is_infinite()),
                    "{w}x{h} pixel {i}: fast {a} brute {b}"
                );
            }
        }
    }

    #[test]
    fn single_point_gives_exact_distances() {
        let (w, h) = (9, 7);
        let mut mask = vec![false; w * h];
        mask[3 * w + 4] = true;
        let d = distance_transform(&mask, w, h);
        assert_eq!(d[3 * w + 4], 0.0);
        assert_eq!(d[3 * w + 7], 3.0);
        assert!((d[0] - (16.0f64 + 9.0).sqrt()).abs() < 1e-12);
    }

    #[test]
    fn empty_mask_is_infinite() {
        let d = squared_distance_transform(&[false; 12], 4, 3);
        assert!(d.iter().all(|v| v.is_infinite()));
    }
}
