//! formats: the file formats that several mia stages read or write, each with one owner here
//! so the copies cannot drift (DESIGN.md §2). The crate sits beside `scenes` at the bottom of
//! the workspace: the path tracer, the optimizer, the metrics and the reports all call it.
//!
//! - [`aov`]: the AOV EXR layout of DESIGN.md §5 (channel names, the in-memory [`Aovs`],
//!   write, full and partial read).
//! - [`target`]: target images to a foreground mask and colours in the view frame (decoding,
//!   segmentation by alpha or border colour, aspect-preserving resampling).

// Both modules are public namespaces: their channel-name constants and helper types are used
// as `formats::aov::…` and `formats::target::…`; the main types are re-exported below.
pub mod aov;
pub mod target;

pub use aov::{read_aovs, read_tag_albedo, AovError, Aovs, TagAlbedo};
pub use target::{
    border_colour, load_target, load_target_with, ForegroundRule, SegmentConfig, Target,
    TargetError,
};
