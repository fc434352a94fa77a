//! The records a benchmark writes, one JSON line per (pair, config) in `results.jsonl`, and
//! that tables and reports read. Field names are the file format: change them only together
//! with every reader.

use serde::{Deserialize, Serialize};

/// Printability of one mesh (DESIGN.md §6), reported beside the four metrics.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct Printability {
    /// Connected components (by shared vertices).
    pub components: usize,
    /// Every edge is shared by exactly two faces.
    pub watertight: bool,
    /// Edges shared by more than two faces.
    pub non_manifold_edges: usize,
    /// Edges used by one face only.
    pub boundary_edges: usize,
    /// Enclosed volume, cm³.
    pub volume_cm3: f64,
    /// Surface area, cm².
    pub area_cm2: f64,
    /// Axis-aligned bounding box, metres: [min, max].
    pub bbox_min: [f64; 3],
    pub bbox_max: [f64; 3],
    /// Estimate of the thinnest wall, millimetres (see the printability module).
    pub thinnest_wall_mm: f64,
    pub vertices: usize,
    pub triangles: usize,
}

/// The metrics of one view at one sampled angle.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ViewMetrics {
    pub angle_index: usize,
    pub elevation_deg: f64,
    pub azimuth_deg: f64,
    /// `direct` or `mirror`.
    pub view: String,
    /// Shape score (IoU), ↑.
    pub ss: f64,
    /// Colour error over P ∩ T, ↓; `None` when P ∩ T is empty.
    pub cs: Option<f64>,
    /// Noise level, ↓.
    pub nl: f64,
    /// Pixels in the predicted and the target mask.
    pub predicted_pixels: usize,
    pub target_pixels: usize,
}

/// One (pair, config) result of a benchmark run.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct BenchRecord {
    /// Suite name (the suite file's stem).
    pub suite: String,
    /// Identifier of the image pair, unique within the suite.
    pub pair_id: String,
    /// Category of the pair (latin, digit, cjk, emoji, shape, ...).
    pub category: String,
    /// Config label as in the paper's tables: `Full`, `-PAC`, `-PWA`, `-IVP`, `-SCD`, `SA`,
    /// `SAR`, `automia-dual`.
    pub config: String,
    /// Optimizer method: `automia`, `automia-dual`, `sar` or `sa`.
    pub method: String,
    pub grid: u32,
    pub iters: u32,
    pub seed: u64,
    /// Target images (paths as given in the suite or dataset manifest).
    pub front: String,
    pub mirror: String,
    /// Means over views and angles (DESIGN.md §6); `cs` is `None` for methods without colour.
    pub ss: f64,
    pub cs: Option<f64>,
    pub nl: f64,
    pub sl: f64,
    /// The same SS/CS computed by the optimizer's own renderer at design time.
    pub design_ss: Option<f64>,
    pub design_cs: Option<f64>,
    /// Wall time of the design, seconds, and its peak resident memory, bytes.
    pub time_s: f64,
    pub peak_rss_bytes: u64,
    pub printability: Printability,
    /// Per view and sampled angle.
    pub views: Vec<ViewMetrics>,
    /// Folders of this result, relative to the bench folder: `design.json`,
    /// `preview_*.png`, `design.ply` in the first; `render.json` and the renders in the second.
    pub design_dir: String,
    pub render_dir: String,
    /// Set when the run failed; the metrics are then meaningless and tables skip the record.
    #[serde(default)]
    pub error: Option<String>,
}
