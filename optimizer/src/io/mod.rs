//! What a design reads and writes besides the targets: the [`checkpoint`] to resume from,
//! `.npy` grids (`npy`), the preview PNGs (`preview`), `design.json` (`design_json`)
//! and the output folder as a whole (`outputs`, with [`OutputConfig`]).

// A namespace: its `save`, `load`, `read_header` and `FILE_NAME` read best qualified
// (`checkpoint::load`), and `mia design --resume` and the bench call them so.
pub mod checkpoint;
mod design_json;
mod npy;
mod outputs;
mod preview;

pub use design_json::{design_json, DesignRecord, Timings};
pub use outputs::{write_design_json, write_outputs, OutputConfig};
