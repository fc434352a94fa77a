//! Exact Euclidean distance transform of a binary image (Felzenszwalb & Huttenlocher's
//! lower envelope of parabolas, one pass per axis).

const FAR: f32 = 1e20;

/// 1D squared distance transform of `f` into `d`; `v`, `z` are work buffers.
fn edt_1d(f: &[f32], d: &mut [f32], v: &mut [usize], z: &mut [f32]) {
    let n = f.len();
    let mut k = 0usize;
    v[0] = 0;
    z[0] = f32::NEG_INFINITY;
    z[1] = f32::INFINITY;
    for q in 1..n {
        loop {
            let p = v[k];
            let s =
                ((f[q] + (q * q) as f32) - (f[p] + (p * p) as f32)) / (2.0 * (q as f32 - p as f32));
            if s <= z[k] && k > 0 {
                k -= 1;
                continue;
            }
            if s <= z[k] {
                // k == 0 and the new parabola dominates from −∞.
                v[0] = q;
                z[0] = f32::NEG_INFINITY;
                z[1] = f32::INFINITY;
                break;
            }
            k += 1;
            v[k] = q;
            z[k] = s;
            z[k + 1] = f32::INFINITY;
            break;
        }
    }
    k = 0;
    for (q, dq) in d.iter_mut().enumerate() {
        while z[k + 1] < q as f32 {
            k += 1;
        }
        let p = v[k];
        let dx = q as f32 - p as f32;
        *dq = dx * dx + f[p];
    }
}

/// Distance in pixels from every pixel to the nearest pixel where `feature` is true (0 on
/// features; a large value everywhere if there is none).
pub fn distance_to(feature: &[bool], width: usize, height: usize) -> Vec<f32> {
    let mut g: Vec<f32> = feature.iter().map(|&f| if f { 0.0 } else { FAR }).collect();
    let m = width.max(height);
    let mut f = vec![0.0f32; m];
    let mut d = vec![0.0f32; m];
    let mut v = vec![0usize; m];
    let mut z = vec![0.0f32; m + 1];
    for x in 0..width {
        for y in 0..height {
            f[y] = g[y * width + x];
        }
        edt_1d(&f[..height], &mut d[..height], &mut v, &mut z);
        for y in 0..height {
            g[y * width + x] = d[y];
        }
    }
    for y in 0..height {
        f[..width].copy_from_slice(&g[y * width..(y + 1) * width]);
        edt_1d(&f[..width], &mut d[..width], &mut v, &mut z);
        g[y * width..(y + 1) * width].copy_from_slice(&d[..width]);
    }
    g.into_iter().map(|s| s.min(FAR).sqrt()).collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn matches_brute_force() {
        let (w, h) = (23, 17);
        let feat: Vec<bool> = (0..w * h).map(|i| (i * 7 + i / 5) % 19 == 0).collect();
        let d = distance_to(&feat, w, h);
        for y in 0..h {
            for x in 0..w {
                let mut best = f32::INFINITY;
                for j in 0..h {
                    for i in 0..w {
                        if feat[j * w + i] {
                            let dx = x as f32 - i as f32;
                            let dy = y as f32 - j as f32;
                            best = best.min((dx * dx + dy * dy).sqrt());
                        }
                    }
                }
                assert!((d[y * w + x] - best).abs() < 1e-3, "{x},{y}");
            }
        }
    }
}
