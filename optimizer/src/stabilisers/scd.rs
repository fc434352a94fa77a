//! SCD: staged shape/colour decoupling. The run is split by its progress into a shape stage
//! (density only, shape loss only), a joint stage (both, the colour loss weighted by λ) and a
//! colour stage (colours only, density frozen): the paper's three stages, or the released
//! code's two (shape, then colour). Off: one joint stage with every loss from the start.

use crate::error::ConfigError;
use serde::{Deserialize, Serialize};

#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum ScdMode {
    /// Shape, joint (colour weighted by `joint_colour_weight`), colour: the paper.
    #[default]
    ThreeStage,
    /// Shape only, then colour only with density frozen: the released code.
    TwoStage,
}

/// SCD: staged shape/colour decoupling.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct ScdConfig {
    /// Off: one joint stage, every loss and every parameter from the first iteration.
    pub enabled: bool,
    pub mode: ScdMode,
    /// Share of the iterations at which the shape stage ends (three-stage 0.5; the two-stage
    /// form uses `two_stage_shape_end`, 0.6 as the released code).
    pub shape_end: f32,
    /// Share at which the joint stage ends (0.7).
    pub joint_end: f32,
    pub two_stage_shape_end: f32,
    /// Colour loss weight λ in the joint stage (0.5).
    pub joint_colour_weight: f32,
    /// Colour learning rate multiplier in the colour-only stage (2, as the released code).
    pub colour_stage_lr_factor: f32,
}

impl Default for ScdConfig {
    fn default() -> Self {
        ScdConfig {
            enabled: true,
            mode: ScdMode::ThreeStage,
            shape_end: 0.5,
            joint_end: 0.7,
            two_stage_shape_end: 0.6,
            joint_colour_weight: 0.5,
            colour_stage_lr_factor: 2.0,
        }
    }
}

impl ScdConfig {
    pub fn validate(&self) -> Result<(), ConfigError> {
        ConfigError::finite(&[
            ("scd.shape_end", self.shape_end),
            ("scd.joint_end", self.joint_end),
            ("scd.two_stage_shape_end", self.two_stage_shape_end),
            ("scd.joint_colour_weight", self.joint_colour_weight),
            ("scd.colour_stage_lr_factor", self.colour_stage_lr_factor),
        ])?;
        if self.shape_end > self.joint_end {
            return Err(ConfigError::rule(
                "scd.shape_end: must not exceed scd.joint_end",
            ));
        }
        Ok(())
    }

    /// What the iteration at share `s` of the run optimises; `colour_allowed` is false for a
    /// method that optimises no colour (then one joint stage, shape only).
    pub fn plan(&self, s: f32, colour_allowed: bool) -> StagePlan {
        let plan = |stage: Stage, shape: f32, colour: f32, lr: f32| StagePlan {
            stage,
            move_density: stage != Stage::Colour,
            move_colour: stage != Stage::Shape && colour_allowed,
            shape_weight: shape,
            colour_weight: if colour_allowed { colour } else { 0.0 },
            colour_lr_factor: lr,
        };
        let scd = self;
        if !scd.enabled || !colour_allowed {
            return plan(Stage::Joint, 1.0, 1.0, 1.0);
        }
        match scd.mode {
            ScdMode::ThreeStage => {
                if s < scd.shape_end {
                    plan(Stage::Shape, 1.0, 0.0, 1.0)
                } else if s < scd.joint_end {
                    plan(Stage::Joint, 1.0, scd.joint_colour_weight, 1.0)
                } else {
                    plan(Stage::Colour, 0.0, 1.0, scd.colour_stage_lr_factor)
                }
            }
            ScdMode::TwoStage => {
                if s < scd.two_stage_shape_end {
                    plan(Stage::Shape, 1.0, 0.0, 1.0)
                } else {
                    plan(Stage::Colour, 0.0, 1.0, scd.colour_stage_lr_factor)
                }
            }
        }
    }
}

/// SCD's stages: which losses count and which parameters move.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Stage {
    Shape,
    Joint,
    Colour,
}

impl Stage {
    pub fn name(self) -> &'static str {
        match self {
            Stage::Shape => "shape",
            Stage::Joint => "joint",
            Stage::Colour => "colour",
        }
    }
}

/// What one iteration optimises.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StagePlan {
    pub stage: Stage,
    pub move_density: bool,
    pub move_colour: bool,
    /// Weight of the shape loss.
    pub shape_weight: f32,
    /// Weight of the colour losses.
    pub colour_weight: f32,
    /// Colour learning rate relative to the logits'.
    pub colour_lr_factor: f32,
}
