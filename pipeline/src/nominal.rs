//! The nominal view, measured on its own: the direct and mirror views at the centre of the
//! scene's viewing range, path traced and scored. This SS is the one comparable with the
//! paper's (which scores its designs at the view they were made for); the mean over sampled
//! angles says how the illusion holds as the viewer moves. Bench records, `mia verify` and
//! the reports show both side by side.

use crate::eval::evaluate_views_only;
use anyhow::Result;
use optimizer::TargetConfig;
use scenes::{centre_angle, Scene, TriangleMesh, ViewKind};
use serde::{Deserialize, Serialize};
use std::path::Path;

/// SS and CS at the nominal view (means over the direct and mirror views, and per view).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct NominalScores {
    pub elevation_deg: f64,
    pub azimuth_deg: f64,
    pub ss: f64,
    pub cs: Option<f64>,
    pub ss_direct: f64,
    pub ss_mirror: f64,
}

/// Renders `mesh` (read from `mesh_path`) at the nominal angle into `out_dir` with
/// `settings` and scores it against the targets.
pub fn render_and_score_nominal(
    scene: &Scene,
    mesh: &TriangleMesh,
    mesh_path: &Path,
    settings: &pathtracer::RenderSettings,
    out_dir: &Path,
    (front, mirror): (&Path, &Path),
    targets: &TargetConfig,
) -> Result<NominalScores> {
    let world = pathtracer::SceneWorld::build(scene, mesh, Some(mesh_path), settings)
        .map_err(|e| anyhow::anyhow!("render of the nominal view: {e}"))?;
    render_and_score_nominal_in(
        &world,
        scene,
        mesh.colours.is_some(),
        settings,
        out_dir,
        (front, mirror),
        targets,
    )
}

/// [`render_and_score_nominal`] in a world already built (`mia verify` renders the
/// sampled angles in the same one); `coloured`: whether the mesh has vertex colours.
pub fn render_and_score_nominal_in(
    world: &pathtracer::SceneWorld,
    scene: &Scene,
    coloured: bool,
    settings: &pathtracer::RenderSettings,
    out_dir: &Path,
    (front, mirror): (&Path, &Path),
    targets: &TargetConfig,
) -> Result<NominalScores> {
    let angle = centre_angle(&scene.viewer);
    world
        .render_scene(
            scene,
            &[angle],
            &[ViewKind::Direct, ViewKind::Mirror],
            settings,
            out_dir,
            false,
        )
        .map_err(|e| anyhow::anyhow!("render of the nominal view: {e}"))?;
    // Only the views: SL and printability are the mesh's, measured once by the caller.
    let ev = evaluate_views_only(out_dir, coloured, (front, mirror), targets)?;
    Ok(NominalScores {
        elevation_deg: f64::from(angle.elevation_deg),
        azimuth_deg: f64::from(angle.azimuth_deg),
        ss: ev.ss,
        cs: ev.cs,
        ss_direct: ev.view_ss("direct"),
        ss_mirror: ev.view_ss("mirror"),
    })
}
