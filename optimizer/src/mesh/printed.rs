//! The mesh stage as one step: from the final occupancy and colour grids to the printed
//! mesh (the extraction level chosen to keep the silhouettes, cavities filled, iso-surface,
//! Taubin smoothing, colour bake, optional decimation), and the printed mesh's IoU.

use super::bake::bake_colours;
use super::colour_refine::{split_colour_edges, RefinePass, RefineSettings};
use super::components::largest_component;
use super::config::MeshConfig;
use super::decimate::{decimate, DecimateReport, DecimateSettings};
use super::fit::{fit_mesh, legs_floor, mesh_iou, IsoTrial};
use super::join::JoinReport;
use super::legs::LegReport;
use super::mesh_stats::{mesh_stats, MeshStats};
use super::range::{angle_grid, robust_range, RobustRange};
use super::rest::{
    grow_plinth, rest_bottom_on_table, snap_to_table, PlinthSettings, RestReport, RestSkipped,
    TableContact,
};
use super::view_colours::{colour_from_views, ViewColourReport};
use crate::error::DesignError;
use crate::grid::GridGeometry;
use crate::phases::{lap, Phase};
use crate::targets::Target;
use scenes::{mesh_albedo, Scene, TriangleMesh, ViewKind, ViewerAngle};

/// What the mesh is measured against: the scene's views at the nominal angle and the targets
/// at the scene's image size, as `mia eval` loads them.
pub struct MeshTargets<'a> {
    pub scene: &'a Scene,
    pub nominal: ViewerAngle,
    pub targets: [&'a Target; 2],
}

/// The printed mesh and what making it did.
pub struct PrintedMesh {
    pub mesh: TriangleMesh,
    pub stats: MeshStats,
    /// What decimation did, when it ran and kept the surface intact.
    pub decimation: Option<DecimateReport>,
    /// Voxels of enclosed cavities filled before meshing.
    pub filled_cavities: usize,
    /// The extraction level used, the levels tried and what each gave.
    pub iso: f32,
    pub iso_trials: Vec<IsoTrial>,
    /// Voxels above the extraction level emptied because they touch no part of the design.
    pub dropped_voxels: usize,
    /// What `[mesh] single_part` did: parts joined by struts or dropped (`mesh/join.rs`).
    pub parts: JoinReport,
    /// What `[mesh] legs` did, when it ran.
    pub legs: Option<LegReport>,
    /// Where the vertex colours came from, when they came from the pictures.
    pub view_colours: Option<ViewColourReport>,
    /// The colour-edge refinement passes (`mesh/colour_refine.rs`), in order.
    pub colour_refine: Vec<RefinePass>,
    /// How the design was rested on the table (`mesh.rest_on_table`), or why it was not.
    pub rest: Option<RestReport>,
    pub rest_skipped: Option<&'static str>,
    /// How the design meets the table without a plinth (`[mesh] snap_to_table`).
    pub table_contact: Option<TableContact>,
    /// The printed mesh's IoU over the scene's viewing range.
    pub range: RobustRange,
    /// IoU of the printed mesh (after bake and decimation), direct then mirror, at the
    /// nominal angle against [`MeshTargets`].
    pub iou: [f32; 2],
    /// What each view sees of the printed mesh's colours at the nominal angle, at the
    /// targets' size (`scenes::mesh_albedo`, the path tracer's albedo AOV): the previews.
    pub albedo: [Vec<Option<[f32; 3]>>; 2],
    /// CS of [`Self::albedo`] against the targets (DESIGN.md §6, as `mia eval` computes it
    /// on the path-traced albedo), direct then mirror; 0 where no pixel is in both masks.
    pub colour_error: [f32; 2],
}

/// Chooses the extraction level (after growing the plinth that rests the design on the
/// table, `mesh/rest.rs`) ([`fit_mesh`]: cavities filled, iso-surface, Taubin
/// smoothing), bakes the colours and decimates when asked (keeping the full mesh, with a
/// warning, if decimation breaks the surface), then measures the printed mesh's IoU.
/// `iters` only names the run in the error for an empty design.
pub fn printed_mesh(
    geom: &GridGeometry,
    occupancy: &mut Vec<f32>,
    colour: &[[f32; 3]],
    cfg: &MeshConfig,
    against: &MeshTargets,
    iters: usize,
    warnings: &mut Vec<String>,
) -> Result<PrintedMesh, DesignError> {
    let t0 = std::time::Instant::now();
    let mut rested_colour = Vec::new();
    // A design whose lowest solid layer is two or more above the grid's bottom (the table's,
    // when the volume stands on one) would float: `rest_floating` gives it the plinth.
    // The lowest level the iso search may choose decides whether any mesh reaches the table.
    let reach_level = if cfg.iso_search {
        cfg.iso_lowest.min(cfg.iso)
    } else {
        cfg.iso
    };
    // With `single_part`, only the largest part is sure to be printed (specks elsewhere
    // are dropped, and do not hold the design up).
    let floats = || {
        let solid: Vec<bool> = occupancy.iter().map(|&o| o > reach_level).collect();
        let kept = if cfg.single_part {
            largest_component(geom, &solid)
        } else {
            solid
        };
        kept.iter()
            .enumerate()
            .filter(|(_, &k)| k)
            .map(|(i, _)| geom.coords(i)[1])
            .min()
            // Layer 1's surface lies within the voxel that `snap_to_table` moves down.
            .is_some_and(|lowest| lowest > 1)
    };
    // Legs down to the table carry a floating design where they can be routed.
    let legs_carry = legs_floor(cfg, against.scene, geom).is_some();
    let (mut rest, rest_skipped) = if cfg.rest_on_table
        || (cfg.rest_floating && !legs_carry && floats())
    {
        rested_colour = colour.to_vec();
        let set = PlinthSettings {
            iso: cfg.iso,
            band: cfg.rest_band_mm * 1e-3,
            max_band: cfg.rest_band_max_mm * 1e-3,
            margin: cfg.rest_margin_mm * 1e-3,
        };
        match grow_plinth(geom, occupancy, &mut rested_colour, against.scene, &set) {
            Ok(r) => {
                if !r.stands {
                    warnings.push(format!(
                        "the design tips over on its plinth: its centre of mass is {:.1} mm inside the footprint of its lowest {:.0} mm, {} mm is required (mesh.rest_band_max_mm)",
                        1e3 * r.tipping_margin_m,
                        cfg.rest_band_max_mm,
                        cfg.rest_margin_mm
                    ));
                }
                (Some(r), None)
            }
            Err(why) => {
                // A scene without a table (the paper's) has nothing to rest on; an empty
                // design fails below.
                if !matches!(why, RestSkipped::NoTable | RestSkipped::Empty) {
                    warnings.push(format!(
                        "the design does not rest on the table: {}",
                        why.describe()
                    ));
                }
                (None, Some(why.describe()))
            }
        }
    } else {
        (None, None)
    };
    let colour = if rest.is_some() {
        &rested_colour[..]
    } else {
        colour
    };
    lap(Phase::MeshRest, t0);
    let fitted = fit_mesh(
        geom,
        occupancy,
        cfg,
        against.scene,
        &against.nominal,
        against.targets,
    );
    // `fit_mesh` records its own phases (parts, then levels); what follows up to the colour
    // bake counts to the fit.
    let t0 = std::time::Instant::now();
    let mut mesh = fitted.mesh;
    let parts = &fitted.parts;
    if parts.joined > 0 {
        warnings.push(format!(
            "joined {} separate part(s) to the largest by struts of {} voxels (about {:.0} pixels outside the pictures), so the print is one piece (`--allow-parts` keeps the parts apart)",
            parts.joined, parts.strut_voxels, parts.strut_cost_px
        ));
    }
    if parts.dropped > 0 {
        warnings.push(format!(
            "dropped {} separate part(s) of {} voxels that no strut paid for, so the print is one piece (`--allow-parts` keeps them)",
            parts.dropped, parts.dropped_voxels
        ));
    }
    if let Some(l) = fitted.legs.as_ref().filter(|l| l.legs > 0) {
        let mm = |voxels: f64| 1e3 * voxels.abs() * f64::from(geom.voxel);
        let before = if l.inside_before.is_finite() {
            format!(
                "would tip (its centre of mass {:.1} mm {} its footprint's edge)",
                mm(l.inside_before),
                if l.inside_before < 0.0 {
                    "outside"
                } else {
                    "inside"
                }
            )
        } else {
            "touches the table nowhere (it would float above it)".to_string()
        };
        let after = if l.stands {
            "now stands".to_string()
        } else if l.inside_after > 0.0 {
            format!(
                "stands with its centre of mass {:.1} mm inside its footprint, less than the {} mm `rest_margin_mm` asks",
                mm(l.inside_after),
                cfg.rest_margin_mm
            )
        } else {
            "still tips".to_string()
        };
        warnings.push(format!(
            "the design {before}: {} leg(s) of {} voxels added down to {} (about {:.0} pixels outside the pictures); it {after} ([mesh] legs)",
            l.legs,
            l.leg_voxels,
            if legs_carry { "the table" } else { "its lowest layer" },
            l.cost_px,
        ));
    }
    if mesh.triangles.is_empty() {
        return Err(DesignError::Mesh(format!(
            "the design is empty: no voxel's occupancy exceeds the iso level {} after {} iterations",
            cfg.iso, iters
        )));
    }
    let mut table_contact = None;
    if let Some(r) = &mut rest {
        snap_to_table(&mut mesh, geom, r);
    } else if cfg.snap_to_table {
        table_contact = rest_bottom_on_table(&mut mesh, geom, against.scene);
        if let Some(c) = table_contact.filter(|c| c.clearance_m > 0.5 * geom.voxel) {
            warnings.push(format!(
                "the design floats {:.1} mm above the table: placed on it, the print sits that much lower than designed and both pictures move (`--rest-on-table` grows a plinth)",
                1e3 * c.clearance_m
            ));
        }
    }
    let t0 = lap(Phase::MeshFit, t0);
    bake_colours(&mut mesh, geom, occupancy, colour, cfg.colour_inset);
    let mut colour_refine = Vec::new();
    let view_colours = cfg.colour_from_views.then(|| {
        let angles = if cfg.colour_angles <= 1 {
            vec![against.nominal]
        } else {
            angle_grid(against.scene, (cfg.colour_angles, cfg.colour_angles)).2
        };
        let recolour = |mesh: &mut TriangleMesh| {
            colour_from_views(
                mesh,
                against.scene,
                &angles,
                against.targets,
                cfg.colour_depth_tolerance * geom.voxel,
                cfg.colour_view_sharpness,
                cfg.colour_fill_unseen,
            )
        };
        let mut report = recolour(&mut mesh);
        let settings = RefineSettings {
            threshold: cfg.colour_refine_threshold,
            min_edge: cfg.colour_refine_min_px * metres_per_pixel(geom, against),
        };
        for _ in 0..cfg.colour_refine_levels {
            let (pass, added) = split_colour_edges(&mut mesh, &settings);
            colour_refine.push(pass);
            if added.is_empty() {
                break;
            }
            report = recolour(&mut mesh);
        }
        report
    });
    let t0 = lap(Phase::MeshColour, t0);
    mesh.validate()
        .map_err(|defect| DesignError::Mesh(defect.to_string()))?;
    let mut stats = mesh_stats(&mesh);
    let mut decimation = None;
    if cfg.decimate < 1.0 {
        let full = mesh.clone();
        let report = decimate(
            &mut mesh,
            &DecimateSettings {
                keep: cfg.decimate,
                max_error: cfg.decimate_max_error * geom.voxel,
                colour_weight: cfg.decimate_colour_weight * geom.voxel,
            },
        );
        let after = mesh_stats(&mesh);
        let kept_shape = after.watertight == stats.watertight
            && after.oriented == stats.oriented
            && after.components <= stats.components;
        if kept_shape && mesh.validate().is_ok() {
            stats = after;
            decimation = Some(report);
        } else {
            warnings.push(format!(
                "decimation to {} of {} triangles broke the surface (watertight {}, oriented {}, {} components); the full mesh is written",
                report.triangles_after, report.triangles_before, after.watertight, after.oriented, after.components
            ));
            mesh = full;
        }
    }
    if stats.components > 1 {
        warnings.push(format!(
            "the mesh has {} connected components",
            stats.components
        ));
    }
    let t0 = lap(Phase::MeshCheck, t0);
    let range = robust_range(
        against.scene,
        &mesh,
        against.targets,
        (cfg.range_elevations, cfg.range_azimuths),
        cfg.range_min_iou,
    );
    // The sweep's centre is the nominal view of the scene's ranges: measured once.
    let iou = range
        .iou_at(&against.nominal)
        .unwrap_or_else(|| mesh_iou(against.scene, &mesh, &against.nominal, against.targets));
    let albedo = [ViewKind::Direct, ViewKind::Mirror].map(|kind| {
        let t = against.targets[(kind == ViewKind::Mirror) as usize];
        mesh_albedo(
            against.scene,
            &mesh,
            &against.nominal,
            kind,
            t.width,
            t.height,
        )
    });
    let colour_error = [0, 1].map(|v| albedo_colour_error(&albedo[v], against.targets[v]));
    lap(Phase::MeshRange, t0);
    Ok(PrintedMesh {
        mesh,
        stats,
        decimation,
        filled_cavities: fitted.filled_cavity_voxels,
        iso: fitted.iso,
        iso_trials: fitted.trials,
        dropped_voxels: fitted.dropped_voxels,
        parts: fitted.parts,
        legs: fitted.legs,
        view_colours,
        colour_refine,
        rest,
        rest_skipped,
        table_contact,
        range,
        iou,
        albedo,
        colour_error,
    })
}

/// CS of a view's albedo against its target, over the pixels both cover.
fn albedo_colour_error(albedo: &[Option<[f32; 3]>], target: &Target) -> f32 {
    let seen: Vec<bool> = albedo.iter().map(Option::is_some).collect();
    let colours: Vec<[f32; 3]> = albedo.iter().map(|a| a.unwrap_or([0.0; 3])).collect();
    let mask = metrics::mask_above(&target.mask, 0.5);
    metrics::colour_error(&seen, &mask, &colours, &target.colour).unwrap_or(0.0) as f32
}

/// The finer of the two design views' pixel footprints at the design cube's centre, metres.
fn metres_per_pixel(geom: &GridGeometry, against: &MeshTargets) -> f32 {
    let [a, b] = against.targets;
    let direct = crate::render::design_views(against.scene, &against.nominal, a.width, a.height)[0];
    let mirror = crate::render::design_views(against.scene, &against.nominal, b.width, b.height)[1];
    let px = super::join::pixels_per_voxel(geom, &direct)
        .max(super::join::pixels_per_voxel(geom, &mirror))
        .sqrt();
    geom.voxel / px
}
