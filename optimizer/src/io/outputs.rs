//! The design's output folder: the mesh (`design.ply`, `design.obj`), the grids
//! (`density.npy`, `color.npy`), the previews and `design.json`; and [`OutputConfig`], how
//! often the run logs and checkpoints.

use super::npy::write_npy;
use super::preview::{preview_image, write_png};
use crate::error::{ConfigError, DesignError, CHECKPOINT_SECONDS, EVERY_AT_LEAST_ONE};
use crate::grid::GridGeometry;
use crate::render::Pixel;
use crate::targets::Target;
use scenes::{PlyColours, TriangleMesh, ViewKind};
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct OutputConfig {
    /// Loss log entry every this many iterations (10).
    pub log_every: usize,
    /// Checkpoint every this many iterations (200; 0: only at the end). A 128³ checkpoint
    /// holds about 100 MB (logits, colours and Adam moments).
    pub checkpoint_every: usize,
    /// Also checkpoint when this many seconds of wall time have passed since the last one
    /// (30; 0: by iterations only), so a run killed early at a small grid (where 200
    /// iterations are most of the run) still leaves something to `--resume`. The interval
    /// is at least 20 times the last checkpoint's write time, so large grids write less often.
    pub checkpoint_every_s: f64,
    /// Stop after this many iterations in this session, leaving a checkpoint to resume from
    /// (0: run to the end). Splits long runs into slices.
    pub stop_after: usize,
}

impl Default for OutputConfig {
    fn default() -> Self {
        OutputConfig {
            log_every: 10,
            checkpoint_every: 200,
            checkpoint_every_s: 30.0,
            stop_after: 0,
        }
    }
}

impl OutputConfig {
    pub fn validate(&self) -> Result<(), ConfigError> {
        if self.log_every == 0 {
            return Err(ConfigError::rule(EVERY_AT_LEAST_ONE));
        }
        if !(self.checkpoint_every_s.is_finite() && self.checkpoint_every_s >= 0.0) {
            return Err(ConfigError::rule(CHECKPOINT_SECONDS));
        }
        Ok(())
    }
}

fn io(p: PathBuf, r: std::io::Result<()>) -> Result<(), DesignError> {
    r.map_err(|e| DesignError::io(p, e))
}

/// Writes the mesh, the grids and the previews (`renders`: what the direct and mirror views
/// see of the printed mesh, beside `targets`) into `out_dir`.
pub fn write_outputs(
    out_dir: &Path,
    mesh: &TriangleMesh,
    geom: &GridGeometry,
    occupancy: &[f32],
    colour: &[[f32; 3]],
    renders: &[Vec<Pixel>; 2],
    targets: [&Target; 2],
) -> Result<(), DesignError> {
    let ply = out_dir.join("design.ply");
    io(ply.clone(), mesh.write_ply(&ply, PlyColours::SrgbUchar))?;
    let obj = out_dir.join("design.obj");
    io(obj.clone(), mesh.write_obj(&obj))?;
    let n = geom.n;
    let dpath = out_dir.join("density.npy");
    io(dpath.clone(), write_npy(&dpath, &[n, n, n], occupancy))?;
    let cpath = out_dir.join("color.npy");
    io(
        cpath.clone(),
        write_npy(&cpath, &[n, n, n, 3], colour.as_flattened()),
    )?;
    for (v, kind) in [ViewKind::Direct, ViewKind::Mirror].into_iter().enumerate() {
        let p = out_dir.join(format!("preview_{}.png", kind.name()));
        io(
            p.clone(),
            write_png(&p, &preview_image(&renders[v], targets[v])),
        )?;
    }
    Ok(())
}

/// Writes `design.json` (atomically).
pub fn write_design_json(out_dir: &Path, json: &serde_json::Value) -> Result<(), DesignError> {
    let jpath = out_dir.join("design.json");
    let text = serde_json::to_string_pretty(json)?;
    io(
        jpath.clone(),
        scenes::atomic::write_bytes(&jpath, text.as_bytes()),
    )
}
