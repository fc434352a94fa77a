//! **SS**, shape score ↑ (DESIGN.md §6):
//!
//! `SS = |P ∩ T| / |P ∪ T|`
//!
//! the intersection over union of the predicted mask `P` (pixels whose `tag` AOV exceeds 0.5 in
//! the view's own render) and the target mask `T` (the target's foreground resampled to the
//! render size). When both masks are empty the views agree perfectly and SS is 1.

/// Pixel counts of the two masks and of their intersection and union.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct MaskCounts {
    pub predicted: usize,
    pub target: usize,
    pub intersection: usize,
    pub union: usize,
}

pub fn mask_counts(predicted: &[bool], target: &[bool]) -> MaskCounts {
    let mut c = MaskCounts {
        predicted: 0,
        target: 0,
        intersection: 0,
        union: 0,
    };
    for (&p, &t) in predicted.iter().zip(target) {
        c.predicted += p as usize;
        c.target += t as usize;
        c.intersection += (p && t) as usize;
        c.union += (p || t) as usize;
    }
    c
}

/// The hard mask of soft values: set where a value exceeds `threshold` (a `tag` AOV, a
/// target's 0/1 mask, a renderer's alpha; DESIGN.md §6 uses 0.5).
pub fn mask_above(values: &[f32], threshold: f32) -> Vec<bool> {
    values.iter().map(|&v| v > threshold).collect()
}

/// IoU of two masks of equal length.
pub fn shape_score(predicted: &[bool], target: &[bool]) -> f64 {
    let c = mask_counts(predicted, target);
    if c.union == 0 {
        1.0
    } else {
        c.intersection as f64 / c.union as f64
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A `w × h` mask with the axis-aligned rectangle [x0, x1) × [y0, y1) set.
    pub fn rect(w: usize, h: usize, x0: usize, y0: usize, x1: usize, y1: usize) -> Vec<bool> {
        (0..w * h)
            .map(|i| {
                let (x, y) = (i % w, i / w);
                x >= x0 && x < x1 && y >= y0 && y < y1
            })
            .collect()
    }

    #[test]
    fn overlapping_rectangles_have_known_iou() {
        // 10×10 squares offset by 5 px in x: intersection 50, union 150.
        let p = rect(30, 20, 0, 0, 10, 10);
        let t = rect(30, 20, 5, 0, 15, 10);
        assert!((shape_score(&p, &t) - 50.0 / 150.0).abs() < 1e-12);
        let c = mask_counts(&p, &t);
        assert_eq!(
            (c.predicted, c.target, c.intersection, c.union),
            (100, 100, 50, 150)
        );
    }

    #[test]
    fn identical_disjoint_and_empty() {
        let a = rect(8, 8, 1, 1, 4, 4);
        let b = rect(8, 8, 5, 5, 8, 8);
        assert_eq!(shape_score(&a, &a), 1.0);
        assert_eq!(shape_score(&a, &b), 0.0);
        assert_eq!(shape_score(&[false; 4], &[false; 4]), 1.0);
        assert_eq!(shape_score(&[false; 4], &[true, false, false, false]), 0.0);
    }
}
