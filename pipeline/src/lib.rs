//! The jobs of mia that use every stage: `eval` (renders + targets + mesh → metrics),
//! `verify` (render + eval of any mesh, with a verdict), `bench` (suites of pairs × configs →
//! results.jsonl → the paper's tables), `nominal` (the path-traced scores at the nominal
//! view, shown beside the range's) and `demo` (the whole pipeline on a built-in pair).
//! This crate is the only one besides the binary that depends on every other crate.

pub mod bench;
pub mod demo;
pub mod eval;
pub mod nightly;
pub mod nominal;
pub mod print_verify;
pub mod shards;
pub mod slurm;
pub mod suite;
pub mod verify;

/// The source tree this build was made from: `git rev-parse HEAD` with `-dirty` when tracked
/// files had local changes, empty outside git (see `build.rs`). Recorded in every bench
/// record so that merge can refuse records of different builds.
pub const BUILD_COMMIT: &str = env!("MIA_BUILD_COMMIT");

use indicatif::{ProgressBar, ProgressStyle};
use std::path::Path;

/// Serialises `value` as pretty JSON to `path`, atomically.
pub fn write_json_atomic<T: serde::Serialize>(path: &Path, value: &T) -> anyhow::Result<()> {
    let text = serde_json::to_string_pretty(value)?;
    scenes::atomic::write_bytes(path, text.as_bytes())
        .map_err(|e| anyhow::anyhow!("{}: cannot write: {e}", path.display()))
}

/// A progress bar on stderr, hidden when `show` is false.
pub fn progress_bar(show: bool, len: u64, what: &str) -> ProgressBar {
    if !show {
        return ProgressBar::hidden();
    }
    let bar = ProgressBar::new(len);
    bar.set_style(
        ProgressStyle::with_template(&format!(
            "{what} {{bar:30}} {{pos}}/{{len}} {{msg}} [{{elapsed_precise}}, ETA {{eta}}]"
        ))
        .unwrap_or_else(|_| ProgressStyle::default_bar()),
    );
    bar
}
