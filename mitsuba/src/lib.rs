//! The Mitsuba 3 cross-check of the path tracer (`mia mitsuba`): the same scene, mesh and
//! camera rendered by Mitsuba and by ours, compared with statistics instead of by eye.
//!
//! - `export`: the scene as a Mitsuba scene file ([`export_scene`]); its module docs list the
//!   Mitsuba conventions our renderer matches surface for surface.
//! - `runner`: runs Mitsuba through `scripts/mitsuba_render.py` in the project's venv
//!   ([`MitsubaRunner`]), compares views ([`compare_view`], [`compare_views`]) and times both
//!   renderers ([`speed_compare`]).
//! - `compare`: the block z-score test of two noisy renders ([`compare_images`]).
//! - `error`: [`MitsubaError`], [`CompareError`].

mod compare;
mod error;
mod export;
mod runner;

pub use compare::{
    auto_exposure, compare_images, side_by_side, ChannelStats, CompareConfig, CompareResult,
    NoisyImage,
};
pub use error::{CompareError, MitsubaError};
pub use export::{export_scene, frame_ring, MitsubaExport, MitsubaExportOptions, FRAME_SEGMENTS};
pub use runner::{
    compare_view, compare_views, read_rgb_exr, speed_compare, uncoloured_linear, CompareSettings,
    MitsubaInfo, MitsubaRunner, SpeedRun, ViewComparison,
};
