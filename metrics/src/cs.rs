//! **CS**, colour error ↓ (DESIGN.md §6):
//!
//! `CS = 1/|P ∩ T| · Σ_{p ∈ P ∩ T} (1/3) Σ_{c ∈ {r,g,b}} |albedo_c(p) − target_c(p)|`
//!
//! over the pixels both masks cover, with both colours as sRGB-encoded values in [0, 1] (the
//! path tracer's `albedo` AOV is the mesh's stored vertex colour, which is sRGB-encoded, and the
//! target PNG is sRGB). Colours are compared where the shape is right only, so CS measures
//! colour and SS measures shape. `None` when `P ∩ T` is empty: there is nothing to compare,
//! and 0 would wrongly read as a perfect colour.

/// Sum over RGB of the absolute difference of two colours (divide by 3 for the pixel's
/// error); the per-pixel term of [`colour_error`], also drawn by the reports' error maps.
pub fn colour_difference(a: [f32; 3], b: [f32; 3]) -> f32 {
    (a[0] - b[0]).abs() + (a[1] - b[1]).abs() + (a[2] - b[2]).abs()
}

/// Mean absolute RGB difference over the pixels where both masks are set.
pub fn colour_error(
    predicted: &[bool],
    target: &[bool],
    albedo: &[[f32; 3]],
    target_colour: &[[f32; 3]],
) -> Option<f64> {
    let mut sum = 0.0f64;
    let mut n = 0usize;
    for i in 0..predicted.len() {
        if predicted[i] && target[i] {
            let d = colour_difference(albedo[i], target_colour[i]);
            sum += f64::from(d) / 3.0;
            n += 1;
        }
    }
    (n > 0).then(|| sum / n as f64)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn known_offsets_give_known_error() {
        // Four overlapping pixels: two exact, one off by 0.3 in red only (0.1 mean),
        // one off by 0.2 in every channel (0.2 mean): CS = (0 + 0 + 0.1 + 0.2) / 4.
        let p = [true, true, true, true, true, false];
        let t = [true, true, true, true, false, true];
        let target = [[0.5, 0.5, 0.5]; 6];
        let mut albedo = [[0.5, 0.5, 0.5]; 6];
        albedo[2] = [0.8, 0.5, 0.5];
        albedo[3] = [0.3, 0.7, 0.3];
        // Pixels outside P ∩ T must not count, however wrong.
        albedo[4] = [1.0, 0.0, 1.0];
        albedo[5] = [0.0, 1.0, 0.0];
        let cs = colour_error(&p, &t, &albedo, &target).unwrap();
        assert!((cs - 0.075).abs() < 1e-6, "{cs}");
    }

    #[test]
    fn no_overlap_gives_none() {
        let c = [[0.0; 3]; 2];
        assert_eq!(colour_error(&[true, false], &[false, true], &c, &c), None);
    }
}
