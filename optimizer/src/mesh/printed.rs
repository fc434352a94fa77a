//! The mesh stage as one step: from the final occupancy and colour grids to the printed
//! mesh (cavities filled, iso-surface, Taubin smoothing, colour bake, optional decimation).

use super::bake::bake_colours;
use super::components::fill_cavities;
use super::config::MeshConfig;
use super::decimate::{decimate, DecimateReport, DecimateSettings};
use super::marching::extract_surface;
use super::mesh_stats::{mesh_stats, MeshStats};
use super::smoothing::taubin;
use crate::error::DesignError;
use crate::grid::GridGeometry;
use scenes::TriangleMesh;

/// The printed mesh and what making it did.
pub struct PrintedMesh {
    pub mesh: TriangleMesh,
    pub stats: MeshStats,
    /// What decimation did, when it ran and kept the surface intact.
    pub decimation: Option<DecimateReport>,
    /// Voxels of enclosed cavities filled before meshing.
    pub filled_cavities: usize,
}

/// Fills cavities, extracts the iso-surface, smooths it, bakes the colours and decimates
/// when asked (keeping the full mesh, with a warning, if decimation breaks the surface).
/// `iters` only names the run in the error for an empty design.
pub fn printed_mesh(
    geom: &GridGeometry,
    occupancy: &mut [f32],
    colour: &[[f32; 3]],
    cfg: &MeshConfig,
    iters: usize,
    warnings: &mut Vec<String>,
) -> Result<PrintedMesh, DesignError> {
    let filled_cavities = fill_cavities(geom, occupancy, cfg.iso);
    let mut mesh = extract_surface(geom, occupancy, cfg.iso);
    if mesh.triangles.is_empty() {
        return Err(DesignError::Mesh(format!(
            "the design is empty: no voxel's occupancy exceeds the iso level {} after {} iterations",
            cfg.iso, iters
        )));
    }
    taubin(
        &mut mesh,
        cfg.taubin_iterations,
        cfg.taubin_lambda,
        cfg.taubin_mu,
    );
    bake_colours(&mut mesh, geom, occupancy, colour, cfg.colour_inset);
    mesh.validate().map_err(DesignError::Mesh)?;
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
    Ok(PrintedMesh {
        mesh,
        stats,
        decimation,
        filled_cavities,
    })
}
