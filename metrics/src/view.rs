//! The per-view evaluation: SS, CS and NL of one render against its target (DESIGN.md §6).
//! Inputs are plain buffers (row-major, `width × height`), so the crate needs no renderer: the
//! caller passes the path tracer's `tag.<view>` and `albedo` AOVs and the target resampled to
//! the render size.

use crate::error::MetricsError;
use crate::results::ViewMetrics;
use crate::{cs, nl, ss};
use serde::{Deserialize, Serialize};

/// Thresholds of the per-view metrics.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct MetricsConfig {
    /// A render pixel is predicted foreground when its `tag` AOV exceeds this (default 0.5:
    /// more than half of its samples hit the object).
    pub tag_threshold: f32,
    /// A target pixel is foreground when its mask value (alpha) exceeds this (default 0.5).
    pub target_threshold: f32,
    /// NL forgives predicted pixels within this distance of the target, pixels (default 2).
    pub nl_tolerance_px: f64,
}

impl Default for MetricsConfig {
    fn default() -> Self {
        MetricsConfig {
            tag_threshold: 0.5,
            target_threshold: 0.5,
            nl_tolerance_px: nl::DEFAULT_TOLERANCE_PX,
        }
    }
}

/// SS, CS and NL of one view.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct ViewScores {
    pub ss: f64,
    pub cs: Option<f64>,
    pub nl: f64,
    pub predicted_pixels: usize,
    pub target_pixels: usize,
}

impl ViewScores {
    /// The record form written to `metrics.json` and `results.jsonl`.
    pub fn to_view_metrics(
        &self,
        angle_index: usize,
        elevation_deg: f64,
        azimuth_deg: f64,
        view: &str,
    ) -> ViewMetrics {
        ViewMetrics {
            angle_index,
            elevation_deg,
            azimuth_deg,
            view: view.to_string(),
            ss: self.ss,
            cs: self.cs,
            nl: self.nl,
            predicted_pixels: self.predicted_pixels,
            target_pixels: self.target_pixels,
        }
    }
}

/// [`evaluate_view_with`] with the default thresholds.
pub fn evaluate_view(
    pred_tag: &[f32],
    albedo: &[[f32; 3]],
    target_mask: &[f32],
    target_colour: &[[f32; 3]],
    width: usize,
    height: usize,
) -> Result<ViewScores, MetricsError> {
    evaluate_view_with(
        &MetricsConfig::default(),
        pred_tag,
        albedo,
        target_mask,
        target_colour,
        width,
        height,
    )
}

/// SS, CS and NL of one view. `pred_tag` is the render's `tag.<view>` AOV, `albedo` its
/// `albedo` AOV (sRGB-encoded), `target_mask` the target's alpha in [0, 1] and `target_color`
/// its sRGB colour, all resampled to the render's `width × height`.
pub fn evaluate_view_with(
    config: &MetricsConfig,
    pred_tag: &[f32],
    albedo: &[[f32; 3]],
    target_mask: &[f32],
    target_colour: &[[f32; 3]],
    width: usize,
    height: usize,
) -> Result<ViewScores, MetricsError> {
    let expected = width * height;
    let check = |what: &'static str, got: usize| {
        if got == expected {
            Ok(())
        } else {
            Err(MetricsError::SizeMismatch {
                what,
                got,
                expected,
                width,
                height,
            })
        }
    };
    check("the predicted tag", pred_tag.len())?;
    check("the albedo", albedo.len())?;
    check("the target mask", target_mask.len())?;
    check("the target colour", target_colour.len())?;
    // NaN would silently compare as background; refuse it instead.
    if let Some(index) = pred_tag.iter().position(|v| !v.is_finite()) {
        return Err(MetricsError::NonFinite {
            what: "the predicted tag",
            index,
        });
    }
    if let Some(index) = target_mask.iter().position(|v| !v.is_finite()) {
        return Err(MetricsError::NonFinite {
            what: "the target mask",
            index,
        });
    }
    let p: Vec<bool> = pred_tag.iter().map(|&v| v > config.tag_threshold).collect();
    let t: Vec<bool> = target_mask
        .iter()
        .map(|&v| v > config.target_threshold)
        .collect();
    let counts = ss::mask_counts(&p, &t);
    Ok(ViewScores {
        ss: ss::shape_score(&p, &t),
        cs: cs::colour_error(&p, &t, albedo, target_colour),
        nl: nl::noise_level(&p, &t, width, height, config.nl_tolerance_px),
        predicted_pixels: counts.predicted,
        target_pixels: counts.target,
    })
}

/// Means over views and angles (DESIGN.md §6): SS and NL over every view, CS over the views
/// where it is defined (`None` when it is defined in none).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct ViewSummary {
    pub ss: f64,
    pub cs: Option<f64>,
    pub nl: f64,
    pub views: usize,
}

pub fn summarize(views: &[ViewMetrics]) -> Option<ViewSummary> {
    if views.is_empty() {
        return None;
    }
    let n = views.len() as f64;
    let cs: Vec<f64> = views.iter().filter_map(|v| v.cs).collect();
    Some(ViewSummary {
        ss: views.iter().map(|v| v.ss).sum::<f64>() / n,
        cs: (!cs.is_empty()).then(|| cs.iter().sum::<f64>() / cs.len() as f64),
        nl: views.iter().map(|v| v.nl).sum::<f64>() / n,
        views: views.len(),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_shifted_square_with_a_stray_blob() {
        // Target: 20×20 square of colour c. Prediction: the same square shifted 4 px right
        // (tag 0.9) with colour c + 0.1 in green, plus a 3×3 blob far away; tag 0.4 elsewhere
        // in the target (below threshold, so not predicted).
        let (w, h) = (48, 40);
        let c = [0.2f32, 0.4, 0.6];
        let mut tag = vec![0.0f32; w * h];
        let mut albedo = vec![[0.0f32; 3]; w * h];
        let mut mask = vec![0.0f32; w * h];
        let mut colour = vec![[0.0f32; 3]; w * h];
        for y in 5..25 {
            for x in 5..25 {
                mask[y * w + x] = 1.0;
                colour[y * w + x] = c;
                tag[y * w + x] = 0.4;
            }
            for x in 9..29 {
                tag[y * w + x] = 0.9;
                albedo[y * w + x] = [c[0], c[1] + 0.1, c[2]];
            }
        }
        for y in 33..36 {
            for x in 40..43 {
                tag[y * w + x] = 1.0;
            }
        }
        let s = evaluate_view(&tag, &albedo, &mask, &colour, w, h).unwrap();
        let inter = 16.0 * 20.0;
        let pred = 400.0 + 9.0;
        let union = 400.0 + 9.0 + 80.0;
        assert_eq!(s.predicted_pixels, 409);
        assert_eq!(s.target_pixels, 400);
        assert!((s.ss - inter / union).abs() < 1e-12);
        assert!((s.cs.unwrap() - 0.1 / 3.0).abs() < 1e-6);
        // Columns 25, 26 are within 2 px; columns 27, 28 (2 × 20 px) and the blob are stray.
        assert!((s.nl - (40.0 + 9.0) / pred).abs() < 1e-12, "{}", s.nl);
    }

    #[test]
    fn wrong_sizes_and_nan_are_errors() {
        let c = vec![[0.0f32; 3]; 4];
        let err = evaluate_view(&[0.0; 3], &c, &[0.0; 4], &c, 2, 2).unwrap_err();
        assert!(
            err.to_string().contains("predicted tag has 3 pixels"),
            "{err}"
        );
        let err = evaluate_view(&[0.0, f32::NAN, 0.0, 0.0], &c, &[0.0; 4], &c, 2, 2).unwrap_err();
        assert!(err.to_string().contains("non-finite"), "{err}");
    }

    #[test]
    fn summary_means_cs_over_defined_views() {
        let v = |ss, cs, nl| {
            ViewScores {
                ss,
                cs,
                nl,
                predicted_pixels: 1,
                target_pixels: 1,
            }
            .to_view_metrics(0, 40.0, 0.0, "direct")
        };
        let s = summarize(&[v(0.8, Some(0.1), 0.0), v(0.6, None, 0.2)]).unwrap();
        assert!((s.ss - 0.7).abs() < 1e-12 && (s.nl - 0.1).abs() < 1e-12);
        assert_eq!(s.cs, Some(0.1));
        assert!(summarize(&[]).is_none());
    }
}
