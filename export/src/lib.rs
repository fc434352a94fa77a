//! Print-ready output of mia designs (DESIGN.md §9): the design's scene-coordinate mesh
//! (metres, y up) turned into a file a slicer or a print service opens at the right size and
//! standing on the bed (millimetres, z up, base on z = 0, centred), in full colour (3MF colour
//! groups, VRML 2.0, PLY/OBJ vertex colours) or quantised to a few filaments (CIELAB k-means
//! or the user's palette, triangles split along colour borders, per-triangle painting for
//! PrusaSlicer, Bambu Studio and OrcaSlicer), with the checks that say whether it stands and
//! prints (one part, tipping, walls against the nozzle, overhangs).
//!
//! The file formats themselves (3MF, VRML, the recorded frame) are owned by `scenes`, whose
//! mesh reader converts these exports back to scene coordinates for `mia render`/`verify`.
//!
//! - `lab`: sRGB ↔ CIELAB.
//! - `quantise`: the filament palette (k-means or fixed) and each vertex's filament.
//! - `split`: one filament per triangle, borders split.
//! - `stand`: parts, tipping, walls, overhangs.
//! - `export`: the whole step, and its record in `design.json`.

mod error;
mod export;
mod lab;
mod quantise;
mod split;
mod stand;

pub use error::ExportError;
pub use export::{
    check_scene_mesh, check_scene_mesh_as_exported, export_design, export_mesh,
    record_in_design_json, record_printability, with_foot, ColourMode, ExportConfig, ExportFormat,
    ExportSummary, FilamentSummary, DEFAULT_PRINT_FILE,
};
pub use lab::{delta_e, lab_to_srgb, srgb_to_lab};
pub use quantise::{parse_palette, quantise, PaletteSource, QuantiseConfig, Quantised};
pub use split::{paint, PaintedMesh};
pub use stand::{check_stand, flatten_base, stands, PrinterKind, StandConfig, StandReport};
