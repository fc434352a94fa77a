//! Metrics of mirror-illusion designs (DESIGN.md §6) and the paper's tables (§7). The crate
//! reads plain buffers and meshes: it needs no renderer. (The benchmark image set is the
//! `dataset` crate.)
//!
//! - [`ss`], [`cs`], [`nl`]: shape score, colour error and noise level of one view; each
//!   module's docs state its formula. [`view::evaluate_view`] computes all three from the
//!   render's AOVs and the target.
//! - [`edt`]: exact Euclidean distance transform (Felzenszwalb–Huttenlocher), used by NL.
//! - [`sl`]: smooth level of a mesh; [`mod@printability`]: components, watertightness, volume,
//!   area, bounding box, thinnest wall. [`topology`]: the edge adjacency both use.
//! - [`stats`]: mean ± 95% confidence interval and the paired t-test (statrs).
//! - [`results`]: the bench record format; [`tables`]: the paper's tables from records.

pub mod cs;
pub mod edt;
pub mod error;
pub mod nl;
pub mod printability;
pub mod results;
pub mod sl;
pub mod ss;
pub mod stats;
pub mod tables;
pub mod topology;
pub mod view;

pub use error::MetricsError;
pub use printability::{printability, printability_with, PrintabilityConfig};
pub use results::{BenchRecord, Printability, ViewMetrics};
pub use sl::{smooth_level, SmoothLevel};
pub use tables::{build_tables, read_results_jsonl, Tables};
pub use view::{
    evaluate_view, evaluate_view_with, summarize, MetricsConfig, ViewScores, ViewSummary,
};
