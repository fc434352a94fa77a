//! AutoMIA: from two target images to a printable, vertex-coloured mirror-illusion mesh, and
//! the baselines it is compared with (DESIGN.md §3, §4, §8).
//!
//! Pipeline: [`targets`] (images to masks and colours in the view frame) → [`optimize`]
//! (density logits and one colour field, differentiable emission–absorption rendering of the
//! direct and mirror views with the stabilisers [`pac`], [`pwa`], [`ivp`] and SCD in
//! [`schedule`]) → [`marching`] → [`smoothing`] → [`bake`] → outputs ([`design`]).
//!
//! The renderer follows PyTorch3D's split: [`ray_sampler`] decides which rays and which
//! points along them, [`raymarcher`] accumulates emission–absorption and back-propagates it,
//! [`gradients`] sums the per-point gradients into the grid deterministically.

// Grid code indexes several arrays by the same voxel or channel index; index loops say so
// more plainly than zipped iterators.
#![allow(clippy::needless_range_loop)]

pub mod adam;
pub mod bake;
pub mod baselines;
pub mod checkpoint;
pub mod components;
pub mod config;
pub mod decimate;
pub mod design;
pub mod distance;
pub mod error;
pub mod field;
pub mod gradients;
pub mod grid;
pub mod ivp;
pub mod live;
pub mod losses;
pub mod marching;
pub mod mesh_stats;
pub mod npy;
pub mod optimize;
pub mod pac;
pub mod preview;
pub mod pwa;
pub mod ray_sampler;
pub mod raymarcher;
pub mod regularisers;
pub mod render;
pub mod schedule;
pub mod smoothing;
pub mod targets;

pub use config::{DesignConfig, Method, ScdMode, GRID_RANGE};
pub use design::{peak_rss_bytes, run_design, run_design_resumable, DesignSummary, Timings};
pub use error::{DesignError, TargetError};
pub use mesh_stats::MeshStats;
pub use targets::{load_target, load_target_with, Target};
