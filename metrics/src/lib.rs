//! Metrics of mirror-illusion designs (DESIGN.md §6) and the paper's tables (§7). The crate reads plain buffers and meshes: it needs no renderer. It is the one
//! owner of the mask metrics (IoU, colour error) and of the results record; every other crate
//! calls these.
//!
//! Modules are private; this file is the table of contents and re-exports their API.
//! - `ss`, `cs`, `nl`: shape score ([`shape_score`], [`mask_counts`], [`mask_above`]), colour
//!   error ([`colour_error`], [`colour_difference`]) and noise level ([`noise_level`]) of one
//!   view; each module's docs state its formula.
//! - `view`: [`evaluate_view`] computes all three from the render's AOVs and the target;
//!   [`MetricsConfig`] holds their thresholds.
//! - `edt`: exact Euclidean distance transform (Felzenszwalb–Huttenlocher), used by NL.
//! - `sl`: smooth level of a mesh; `printability`: components, watertightness, volume,
//!   area, bounding box, thinnest wall. `topology`: the edge adjacency both use.
//! - `stats`: [`MeanCi`], mean ± 95% confidence interval and the paired t-test (statrs).
//! - `results`: the results record ([`BenchRecord`]) and its file `results.jsonl`: read,
//!   load, append, merge.
//! - `tables`: the paper's tables from records (`pairing`: the same-pairs rule; `setup`: the
//!   setup a table comes from); `markdown`: their Markdown form.
//!
//! The benchmark image set is the `dataset` crate.

mod cs;
mod edt;
mod error;
mod markdown;
mod nl;
mod pairing;
mod printability;
mod results;
mod setup;
mod sl;
mod ss;
mod stats;
pub mod support;
mod tables;
mod topology;
mod validity;
mod view;

pub use cs::{colour_difference, colour_error};
pub use edt::{distance_transform, squared_distance_transform};
pub use error::MetricsError;
pub use nl::{noise_level, noise_level_from_distances, DEFAULT_TOLERANCE_PX};
pub use pairing::{LeftOut, PairSet};
pub use printability::{
    printability, printability_of, printability_with, thinnest_wall_m, wall_thickness_samples,
    PrintabilityConfig,
};
pub use results::{
    append_result, finished, join_loaded, join_results, last_per_job, load_results, merge_results,
    put_result, read_results_jsonl, write_results, BenchRecord, Printability, ViewMetrics,
};
pub use setup::{RunSetup, TableSetup};
pub use sl::{smooth_level, smooth_level_of, SlConfig, SmoothLevel, SL_RADIUS_FRACTION};
pub use ss::{mask_above, mask_counts, shape_score, MaskCounts};
pub use stats::{holm, mean_ci, mean_ci_level, mean_sd, paired_t_test, MeanCi, CONFIDENCE};
pub use tables::{
    build_tables, normalize_config, paper_row, record_config, CategoryTable, PValues, PaperRow,
    TableRow, Tables, ABLATION_CONFIGS, MAIN_CONFIGS, REFERENCE_CONFIG,
};
pub use topology::{Edge, Topology};
pub use validity::{checked, out_of_range, MAX_RSS_BYTES, MAX_TIME_S};
pub use view::{
    evaluate_view, evaluate_view_with, summarize, MetricsConfig, ViewScores, ViewSummary,
};
