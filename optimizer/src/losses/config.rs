//! The pixel losses' parameters: the shape loss and the colour losses.

use crate::error::ConfigError;
use serde::{Deserialize, Serialize};

/// The shape loss `bce·BCE(weighted) + iou·softIoU + w_out·outside + fill·fill`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct ShapeLossConfig {
    pub bce: f32,
    pub iou: f32,
    /// Weight of the far-weighted outside term at the start (default 1) …
    pub outside_start: f32,
    /// … ramping linearly to this (default 4) over the last `outside_ramp` share (0.2).
    pub outside_end: f32,
    pub outside_ramp: f32,
    pub fill: f32,
    /// Pixel edge emphasis of the BCE: weight `1 + edge_gain·exp(−d_edge / edge_scale)`,
    /// `d_edge` the distance in pixels to the target's boundary (defaults 1 and 2 px).
    pub edge_gain: f32,
    pub edge_scale: f32,
    /// Alpha clamp of the BCE's logarithms (default 1e-4).
    pub eps: f32,
}

impl Default for ShapeLossConfig {
    fn default() -> Self {
        ShapeLossConfig {
            bce: 1.0,
            iou: 0.2,
            outside_start: 1.0,
            outside_end: 4.0,
            outside_ramp: 0.2,
            fill: 0.3,
            edge_gain: 1.0,
            edge_scale: 2.0,
            eps: 1e-4,
        }
    }
}

impl ShapeLossConfig {
    pub fn validate(&self) -> Result<(), ConfigError> {
        ConfigError::finite(&[
            ("shape_loss.bce", self.bce),
            ("shape_loss.iou", self.iou),
            ("shape_loss.outside_start", self.outside_start),
            ("shape_loss.outside_end", self.outside_end),
            ("shape_loss.outside_ramp", self.outside_ramp),
            ("shape_loss.fill", self.fill),
            ("shape_loss.edge_gain", self.edge_gain),
            ("shape_loss.edge_scale", self.edge_scale),
            ("shape_loss.eps", self.eps),
        ])
    }
}

/// The colour losses.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct ColourLossConfig {
    /// L1 to the target colour on the target foreground (default 1).
    pub l1: f32,
    /// Weight of the cross term `mutual − wrong_factor·wrong` (default 0.1): `mutual` is the
    /// L1 to the view's own target, `wrong` the (hinged) L1 distance to the other view's mean
    /// foreground colour, which penalises the other picture's colours showing up.
    pub cross: f32,
    /// (default 0.5)
    pub wrong_factor: f32,
    /// The `wrong` distance counts at most this much (default 0.25), so the term only pushes
    /// a colour away from the other picture's until it is clearly different.
    pub wrong_margin: f32,
    /// Colour total variation over occupied neighbouring voxels (default 0.1).
    pub tv: f32,
}

impl Default for ColourLossConfig {
    fn default() -> Self {
        ColourLossConfig {
            l1: 1.0,
            cross: 0.1,
            wrong_factor: 0.5,
            wrong_margin: 0.25,
            tv: 0.1,
        }
    }
}

impl ColourLossConfig {
    pub fn validate(&self) -> Result<(), ConfigError> {
        ConfigError::finite(&[
            ("colour_loss.l1", self.l1),
            ("colour_loss.cross", self.cross),
            ("colour_loss.wrong_factor", self.wrong_factor),
            ("colour_loss.wrong_margin", self.wrong_margin),
            ("colour_loss.tv", self.tv),
        ])
    }
}
