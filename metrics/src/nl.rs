//! **NL**, noise level ↓ (DESIGN.md §6):
//!
//! `NL = |{p ∈ P : d_T(p) > r}| / |P|`, with `r = 2` px
//!
//! where `d_T(p)` is the exact Euclidean distance from pixel `p` to the nearest pixel of the
//! target mask `T` ([`crate::edt`]). Predicted pixels within `r` of the target are edge
//! aliasing and are forgiven; the rest are stray blobs and floating voxels. NL is 0 when `P` is
//! empty (nothing stray) and 1 when `T` is empty but `P` is not.

use crate::edt::squared_distance_transform;

/// Default tolerance `r` of NL, pixels.
pub const DEFAULT_TOLERANCE_PX: f64 = 2.0;

/// Share of the predicted mask lying farther than `tolerance_px` from the target mask.
pub fn noise_level(
    predicted: &[bool],
    target: &[bool],
    width: usize,
    height: usize,
    tolerance_px: f64,
) -> f64 {
    let d2 = squared_distance_transform(target, width, height);
    noise_level_from_distances(predicted, &d2, tolerance_px)
}

/// NL from a precomputed squared distance transform of `T` (to share it between calls).
pub fn noise_level_from_distances(predicted: &[bool], target_d2: &[f64], tolerance_px: f64) -> f64 {
    let r2 = tolerance_px * tolerance_px;
    let mut n = 0usize;
    let mut stray = 0usize;
    for (&p, &d2) in predicted.iter().zip(target_d2) {
        if p {
            n += 1;
            stray += (d2 > r2) as usize;
        }
    }
    if n == 0 {
        0.0
    } else {
        stray as f64 / n as f64
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn set_rect(m: &mut [bool], w: usize, x0: usize, y0: usize, x1: usize, y1: usize) {
        for y in y0..y1 {
            for x in x0..x1 {
                m[y * w + x] = true;
            }
        }
    }

    #[test]
    fn stray_blob_counts_and_edge_fringe_does_not() {
        let (w, h) = (64, 64);
        let mut t = vec![false; w * h];
        set_rect(&mut t, w, 10, 10, 30, 30);
        // Prediction: the target grown by 2 px on every side (fringe, forgiven) plus a
        // 5×4 blob far away (stray). The grown square's corners reach farther than 2 px from
        // the target's corners: offsets (1, 2), (2, 1), (2, 2) at each of the 4 corners.
        let mut p = vec![false; w * h];
        set_rect(&mut p, w, 8, 8, 32, 32);
        set_rect(&mut p, w, 50, 50, 55, 54);
        let predicted = 24 * 24 + 20;
        let nl = noise_level(&p, &t, w, h, DEFAULT_TOLERANCE_PX);
        assert!(
            (nl - (20.0 + 12.0) / predicted as f64).abs() < 1e-12,
            "{nl}"
        );
    }

    #[test]
    fn fringe_of_three_pixels_is_partly_stray() {
        // A one-row target; prediction rows at distance 0, 1, 2, 3: only the last is stray.
        let (w, h) = (10, 8);
        let mut t = vec![false; w * h];
        set_rect(&mut t, w, 0, 2, w, 3);
        let mut p = vec![false; w * h];
        set_rect(&mut p, w, 0, 2, w, 6);
        assert!((noise_level(&p, &t, w, h, 2.0) - 0.25).abs() < 1e-12);
    }

    #[test]
    fn empty_cases() {
        let none = vec![false; 16];
        let all = vec![true; 16];
        assert_eq!(noise_level(&none, &all, 4, 4, 2.0), 0.0);
        assert_eq!(noise_level(&all, &none, 4, 4, 2.0), 1.0);
    }
}
