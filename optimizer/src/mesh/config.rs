//! The mesh stage's parameters, from iso level to decimation.

use crate::error::ConfigError;
use serde::{Deserialize, Serialize};

/// From the final grid to the printed mesh.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct MeshConfig {
    /// Iso level on the occupancy `sigmoid(t1·logit − b)` (0.5): the design's boundary. The
    /// mesh is extracted at this level or, with `iso_search`, at a lower one that keeps the
    /// designed silhouettes (see `mesh/fit.rs`).
    pub iso: f32,
    /// Try lower extraction levels, every `iso_step` down to `iso_lowest`, and keep the one
    /// whose smoothed mesh best matches the targets at the nominal view (true).
    pub iso_search: bool,
    /// Lowest extraction level the search tries (0.15).
    pub iso_lowest: f32,
    /// Step between tried levels (0.05).
    pub iso_step: f32,
    /// `mia design` warns when a view's mesh IoU and voxel IoU differ by more than this (0.02).
    pub fidelity_tolerance: f32,
    /// Taubin smoothing passes (each a λ and a μ step; 15), λ 0.5, μ −0.53.
    pub taubin_iterations: usize,
    pub taubin_lambda: f32,
    pub taubin_mu: f32,
    /// Colours are sampled this many voxels inside along the normal (0.75), so thin-surface
    /// colours come from the outer solid voxels.
    pub colour_inset: f32,
    /// Colour the surface from the pictures (true): every vertex a design view sees at the
    /// nominal angle takes that picture's colour at its pixel, both views blended by how
    /// squarely each sees it (`mesh/view_colours.rs`); the field's colours fill the rest.
    pub colour_from_views: bool,
    /// How far (in voxels) behind the nearest surface at its pixel a vertex still counts as
    /// seen (1).
    pub colour_depth_tolerance: f32,
    /// Exponent on each view's facing cosine when both see a vertex (1: blend by facing;
    /// large: the better view's colour). 8: at 128³ on five generated pairs it lowered the
    /// path-traced CS of every pair (mean 0.013 → 0.011 nominal, 0.047 → 0.045 over the
    /// range) with no visible seam; 64 gave 0.012 (PERFORMANCE.md, session 7).
    pub colour_view_sharpness: f32,
    /// Viewer angles the colours are taken from: 1, the nominal angle only; k > 1, a k × k
    /// grid over the scene's range (k made odd, so the nominal angle is on it), all weighted
    /// alike, which trades colour at the nominal view for colour over the range (1).
    pub colour_angles: usize,
    /// Colour-edge refinement (`mesh/colour_refine.rs`): up to this many passes (2; 0: off)
    /// split every edge whose vertices' colours differ by more than `colour_refine_threshold`
    /// (0.1) in a channel (sRGB 0–1) and that is longer than `colour_refine_min_px` (1) target
    /// pixels, and colour the new vertices from the pictures. The surface does not move.
    /// With `colour_fill_unseen`, at 128³ on five generated pairs: path-traced CS at the
    /// nominal view 0.0131 → 0.0090, the same SS, +10% triangles (three passes at 0.05 and
    /// half a pixel: 0.0094 without the fill, +93% triangles; PERFORMANCE.md, session 8).
    pub colour_refine_levels: usize,
    pub colour_refine_threshold: f32,
    pub colour_refine_min_px: f32,
    /// Vertices no view sees take the colour of the nearest seen ones instead of the
    /// field's (`view_colours::fill_from_seen`; true), so no seam of the field's mixed colour
    /// shows where a view's sight of the surface ends (alone: CS 0.0131 → 0.0096 on the same
    /// pairs).
    pub colour_fill_unseen: bool,
    /// The robust-range sweep (`mesh/range.rs`): elevations × azimuths over the scene's
    /// ranges (5 × 5; made odd so the nominal view is on the grid), and the IoU both views
    /// must reach for an angle to count as robust (0.9).
    pub range_elevations: usize,
    pub range_azimuths: usize,
    pub range_min_iou: f32,
    /// Print one part (true): before extraction only the largest face-connected part of the
    /// voxels above `iso` is kept, since a floating part cannot be printed in place. PAC keeps
    /// every part that is aligned with the targets, so a glyph of separate strokes can end in
    /// several; `mia design --allow-parts` turns this off and keeps them (multi-part art).
    pub single_part: bool,
    /// With `single_part`, join separate parts to the largest by struts where they cost
    /// fewer pixels outside the pictures than the part brings, instead of dropping them
    /// (true; `mesh/join.rs`). The strut's diameter in millimetres (1.5: printable by
    /// full-colour printers' usual 1 mm minimum wall, with the iso surface's inset), and a
    /// cost per strut voxel in pixels (0.05) so that the shorter of two hidden paths wins.
    pub join_parts: bool,
    pub join_strut_mm: f32,
    pub join_step_cost_px: f32,
    /// Legs for a design that would tip (true; `mesh/legs.rs`): up to `legs_max` (3) struts of
    /// `join_strut_mm` from the design down to its lowest layer, routed where the views do
    /// not see them, until the centre of mass lies `rest_margin_mm` inside the footprint
    /// (the columns solid within `rest_band_mm` of the lowest layer; on the table, with
    /// `legs_to_table`, the table's layer alone).
    pub legs: bool,
    pub legs_max: usize,
    /// With `legs`, when the design volume stands on the scene's table, legs go down to the
    /// table (the grid's bottom layer) and a design that would float above it gets up to
    /// `legs_max` of them, chosen together, instead of the plinth of `rest_floating` (true).
    pub legs_to_table: bool,
    /// Rest the design on the scene's table: the design's lowest part is extended straight
    /// down to the table as a plinth and the mesh's bottom moved onto the table top
    /// (`mesh/rest.rs`). Default false: where no view hides it, the plinth is seen (the demo
    /// pair at 64³: printed-mesh IoU 0.984 / 0.969 → 0.928 / 0.844, path-traced SS
    /// 0.978 → 0.913); the print file stands on the export's flat foot either way.
    pub rest_on_table: bool,
    /// Grow that plinth for a design that would float above the table when legs cannot
    /// carry it there (`legs_to_table` off): its lowest solid layer (of its largest part, at
    /// the iso search's lowest level) is two or more above the table's, beyond what the
    /// voxel snapping (`snap_to_table`) reaches (true). Placed on the table, such a print
    /// would sit lower than designed: the demo pair at 64³ floats 2.0 mm, scores path-traced
    /// SS 0.975 as designed, 0.889 moved down onto the table (where the print stands), 0.933
    /// on its plinth and 0.968 on legs down to the table. Designs that reach the table get no
    /// plinth: where one is not needed to reach the table it cost CJK and emoji pairs 0.04
    /// at 128³.
    pub rest_floating: bool,
    /// Without the plinth, move the mesh's vertices within a voxel of the grid's bottom down
    /// onto the table top when the design volume stands on the table (true): a design whose
    /// region reaches the table (`[field] region_to_floor`) then stands on it at the height
    /// it was designed at, instead of a fraction of a voxel above it (a print placed on the
    /// table would sit lower by that gap: 0.19 mm at 128³ cost 0.007 path-traced SS).
    pub snap_to_table: bool,
    /// The plinth's footprint: the columns solid within this height above the design's lowest
    /// voxel, millimetres (2), grown up to `rest_band_max_mm` (12) until the centre of mass
    /// lies `rest_margin_mm` (1.5; the export requires 1) inside it.
    pub rest_band_mm: f32,
    pub rest_band_max_mm: f32,
    pub rest_margin_mm: f32,
    /// Share of the triangles to keep by decimation, in (0, 1] (1: no decimation).
    pub decimate: f32,
    /// Largest surface deviation decimation may cause, in voxels (0.5).
    pub decimate_max_error: f32,
    /// Weight of a full-scale sRGB colour change against one voxel of deviation (1), so
    /// colour edges survive decimation.
    pub decimate_colour_weight: f32,
}

impl Default for MeshConfig {
    fn default() -> Self {
        MeshConfig {
            iso: 0.5,
            iso_search: true,
            iso_lowest: 0.15,
            iso_step: 0.05,
            fidelity_tolerance: 0.02,
            taubin_iterations: 15,
            taubin_lambda: 0.5,
            taubin_mu: -0.53,
            colour_inset: 0.75,
            colour_from_views: true,
            colour_depth_tolerance: 1.0,
            colour_view_sharpness: 8.0,
            colour_angles: 1,
            colour_refine_levels: 2,
            colour_fill_unseen: true,
            colour_refine_threshold: 0.1,
            colour_refine_min_px: 1.0,
            range_elevations: 5,
            range_azimuths: 5,
            range_min_iou: 0.9,
            single_part: true,
            join_parts: true,
            join_strut_mm: 1.5,
            join_step_cost_px: 0.05,
            legs: true,
            legs_max: 3,
            legs_to_table: true,
            rest_on_table: false,
            rest_floating: true,
            snap_to_table: true,
            rest_band_mm: 2.0,
            rest_band_max_mm: 12.0,
            rest_margin_mm: 1.5,
            decimate: 1.0,
            decimate_max_error: 0.5,
            decimate_colour_weight: 1.0,
        }
    }
}

impl MeshConfig {
    pub fn validate(&self) -> Result<(), ConfigError> {
        ConfigError::finite(&[
            ("mesh.iso", self.iso),
            ("mesh.iso_lowest", self.iso_lowest),
            ("mesh.iso_step", self.iso_step),
            ("mesh.fidelity_tolerance", self.fidelity_tolerance),
            ("mesh.taubin_lambda", self.taubin_lambda),
            ("mesh.taubin_mu", self.taubin_mu),
            ("mesh.colour_inset", self.colour_inset),
            ("mesh.colour_depth_tolerance", self.colour_depth_tolerance),
            ("mesh.colour_view_sharpness", self.colour_view_sharpness),
            ("mesh.range_min_iou", self.range_min_iou),
            ("mesh.colour_refine_threshold", self.colour_refine_threshold),
            ("mesh.colour_refine_min_px", self.colour_refine_min_px),
            ("mesh.join_strut_mm", self.join_strut_mm),
            ("mesh.join_step_cost_px", self.join_step_cost_px),
            ("mesh.rest_band_mm", self.rest_band_mm),
            ("mesh.rest_band_max_mm", self.rest_band_max_mm),
            ("mesh.rest_margin_mm", self.rest_margin_mm),
            ("mesh.decimate", self.decimate),
            ("mesh.decimate_max_error", self.decimate_max_error),
            ("mesh.decimate_colour_weight", self.decimate_colour_weight),
        ])?;
        ConfigError::unit("mesh.iso", self.iso)?;
        ConfigError::unit("mesh.iso_lowest", self.iso_lowest)?;
        ConfigError::unit("mesh.fidelity_tolerance", self.fidelity_tolerance)?;
        ConfigError::unit("mesh.range_min_iou", self.range_min_iou)?;
        if self.range_elevations * self.range_azimuths > 441 {
            return Err(ConfigError::rule(format!(
                "mesh.range_elevations × mesh.range_azimuths: {} × {} angles is more than the sweep allows (441)",
                self.range_elevations, self.range_azimuths
            )));
        }
        if self.colour_refine_levels > 4
            || self.colour_refine_threshold < 0.0
            || self.colour_refine_min_px < 0.0
        {
            return Err(ConfigError::rule(format!(
                "mesh.colour_refine_levels {} must be at most 4 (each pass can split every edge), mesh.colour_refine_threshold {} and mesh.colour_refine_min_px {} not negative",
                self.colour_refine_levels, self.colour_refine_threshold, self.colour_refine_min_px
            )));
        }
        if self.iso_search && !(self.iso_step > 0.0 && self.iso_step <= 0.5) {
            return Err(ConfigError::rule(format!(
                "mesh.iso_step: {} must lie in (0, 0.5] when mesh.iso_search is on",
                self.iso_step
            )));
        }
        if (self.rest_on_table || self.rest_floating)
            && !(self.rest_band_mm > 0.0
                && self.rest_band_max_mm >= self.rest_band_mm
                && self.rest_margin_mm >= 0.0)
        {
            return Err(ConfigError::rule(format!(
                "mesh.rest_band_mm {} must be positive, mesh.rest_band_max_mm {} at least as large and mesh.rest_margin_mm {} not negative when mesh.rest_on_table or mesh.rest_floating is on",
                self.rest_band_mm, self.rest_band_max_mm, self.rest_margin_mm
            )));
        }
        if !(self.decimate > 0.0 && self.decimate <= 1.0) {
            return Err(ConfigError::rule(format!(
                "mesh.decimate: {} must lie in (0, 1] (the share of triangles to keep)",
                self.decimate
            )));
        }
        if (self.join_parts || self.legs)
            && !(self.join_strut_mm > 0.0 && self.join_step_cost_px >= 0.0)
        {
            return Err(ConfigError::rule(format!(
                "mesh.join_strut_mm {} must be positive and mesh.join_step_cost_px {} not negative when mesh.join_parts or mesh.legs is on",
                self.join_strut_mm, self.join_step_cost_px
            )));
        }
        if self.colour_depth_tolerance < 0.0 || self.colour_view_sharpness < 1.0 {
            return Err(ConfigError::rule(
                "mesh.colour_depth_tolerance must not be negative and mesh.colour_view_sharpness must be at least 1",
            ));
        }
        if self.colour_angles > 9 {
            return Err(ConfigError::rule(format!(
                "mesh.colour_angles: {} is more than the 9 × 9 grid allowed",
                self.colour_angles
            )));
        }
        if self.decimate_max_error < 0.0 || self.decimate_colour_weight < 0.0 {
            return Err(ConfigError::rule(
                "mesh.decimate_max_error and mesh.decimate_colour_weight must not be negative",
            ));
        }
        Ok(())
    }
}
