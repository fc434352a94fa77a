//! The report stage's settings, with documented defaults; loads from TOML (`[report]` keys are
//! the field names).

use crate::error::ReportError;
use metrics::MetricsConfig;
use serde::{Deserialize, Serialize};
use std::path::Path;

/// Settings of `write_report_with`. Every field has a default (see `Default`), so an empty
/// TOML file is valid.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct ReportConfig {
    /// Longest side, in pixels, of the gallery thumbnails; larger images get a thumbnail and
    /// keep their full-size copy for the lightbox. Default 320 (256 px renders are shown as
    /// they are).
    pub thumb_px: u32,
    /// The metrics' thresholds (one owner, `metrics::MetricsConfig`; TOML section
    /// `[metrics]`): a predicted mask pixel is set where the path tracer's `tag.direct` /
    /// `tag.mirror` AOV exceeds `metrics.tag_threshold` (DESIGN.md §6 uses 0.5). Default 0.5.
    pub metrics: MetricsConfig,
    /// A pixel is foreground where its alpha exceeds this, for images with a transparent
    /// pixel (as the optimizer's targets). Default 0.5.
    pub target_alpha_threshold: f32,
    /// For opaque targets: foreground where the pixel's distance from the border's
    /// (background) colour, max over RGB in [0, 1], exceeds this. Default 0.1, as the
    /// optimizer's `targets.background_tolerance`.
    pub background_tolerance: f32,
    /// The same for renders without EXR AOVs (the PNG fallback of the error maps): the lit
    /// room behind the object varies more than a target's flat background. Default 0.25.
    pub render_background_tolerance: f32,
    /// Colour error (mean |albedo − target| over RGB) shown as the brightest colour of the
    /// colour error maps; larger errors saturate. Default 0.25.
    pub colour_error_full_scale: f32,
    /// Number of equal-width elevation bins of the SS-over-elevation curve. Default 6.
    pub elevation_bins: usize,
    /// Thinnest wall, millimetres, below which a design is flagged as not printable. Full
    /// colour binder-jetting and PolyJet services ask for about 1 mm. Default 1.0.
    pub min_wall_mm: f64,
    /// Regression tolerances of the nightly history (see `history::detect_regressions`).
    pub regression: RegressionConfig,
    /// SVG plot size in pixels (width, height). Default 640 × 400.
    pub plot_size: (u32, u32),
}

impl Default for ReportConfig {
    fn default() -> Self {
        ReportConfig {
            thumb_px: 320,
            metrics: MetricsConfig::default(),
            target_alpha_threshold: 0.5,
            background_tolerance: 0.1,
            render_background_tolerance: 0.25,
            colour_error_full_scale: 0.25,
            elevation_bins: 6,
            min_wall_mm: 1.0,
            regression: RegressionConfig::default(),
            plot_size: (640, 400),
        }
    }
}

/// A setting out of its range, in words (the first problem found).
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("{0}")]
pub struct ConfigError(pub String);

/// Smallest change of each metric that counts as a regression even when the confidence
/// intervals are narrower (deterministic runs give CI 0 with one pair).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct RegressionConfig {
    /// Absolute tolerance of SS (IoU). Default 0.01.
    pub ss: f64,
    /// Absolute tolerance of CS. Default 0.005.
    pub cs: f64,
    /// Absolute tolerance of NL. Default 0.01.
    pub nl: f64,
    /// Absolute tolerance of SL. Default 0.005.
    pub sl: f64,
    /// Relative tolerance of the design time (0.25 = 25% slower). Wall time depends on the
    /// machine's load, so it gets a wide margin. Default 0.25.
    pub time_rel: f64,
    /// Smallest design-time change that counts, seconds: a second-long design's time moves
    /// by its own size with the load (0.23 → 0.53 s seen between two runs). Default 5.
    pub time_abs_s: f64,
}

impl Default for RegressionConfig {
    fn default() -> Self {
        RegressionConfig {
            ss: 0.01,
            cs: 0.005,
            nl: 0.01,
            sl: 0.005,
            time_rel: 0.25,
            time_abs_s: 5.0,
        }
    }
}

impl ReportConfig {
    /// Loads a TOML file; errors name the file and the offending key.
    pub fn load(path: &Path) -> Result<Self, ReportError> {
        let text = std::fs::read_to_string(path).map_err(|e| ReportError::io(path, e))?;
        let config: ReportConfig = toml::from_str(&text).map_err(|e| ReportError::Invalid {
            path: path.to_path_buf(),
            message: e.to_string(),
        })?;
        config.validate().map_err(|e| ReportError::Invalid {
            path: path.to_path_buf(),
            message: e.0,
        })?;
        Ok(config)
    }

    /// Checks ranges; returns the first problem in words.
    pub fn validate(&self) -> Result<(), ConfigError> {
        let bad = |message: String| Err(ConfigError(message));
        if self.thumb_px < 16 {
            return bad(format!("thumb_px = {} is below 16 pixels", self.thumb_px));
        }
        for (name, v) in [
            ("metrics.tag_threshold", self.metrics.tag_threshold),
            ("target_alpha_threshold", self.target_alpha_threshold),
            ("background_tolerance", self.background_tolerance),
            (
                "render_background_tolerance",
                self.render_background_tolerance,
            ),
        ] {
            if v.is_nan() || v <= 0.0 || v >= 1.0 {
                return bad(format!("{name} = {v} must lie strictly between 0 and 1"));
            }
        }
        if self.colour_error_full_scale.is_nan() || self.colour_error_full_scale <= 0.0 {
            return bad(format!(
                "colour_error_full_scale = {} must be > 0",
                self.colour_error_full_scale
            ));
        }
        if self.elevation_bins == 0 {
            return bad("elevation_bins must be at least 1".into());
        }
        if self.min_wall_mm.is_nan() || self.min_wall_mm < 0.0 {
            return bad(format!("min_wall_mm = {} must be >= 0", self.min_wall_mm));
        }
        if self.plot_size.0 < 200 || self.plot_size.1 < 150 {
            return bad(format!(
                "plot_size = {:?} is too small (at least 200 × 150)",
                self.plot_size
            ));
        }
        let r = &self.regression;
        for (name, v) in [
            ("regression.ss", r.ss),
            ("regression.cs", r.cs),
            ("regression.nl", r.nl),
            ("regression.sl", r.sl),
            ("regression.time_rel", r.time_rel),
            ("regression.time_abs_s", r.time_abs_s),
        ] {
            if v.is_nan() || v < 0.0 {
                return bad(format!("{name} = {v} must be >= 0"));
            }
        }
        Ok(())
    }
}
