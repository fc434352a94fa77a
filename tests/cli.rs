//! The command-line tests: the `mia` binary run as a user runs it, one module per command or concern.
//!
//! One test binary instead of one per file: each binary links every dependency again, so
//! the test command built and linked 30 of them; the modules keep their own files.

mod bench_shards_cli;
mod common;
mod dataset_cli;
mod design_cli;
mod disk_full_cli;
mod export_cli;
mod fuzz_corpus;
mod mesh_fidelity_cli;
mod mitsuba_cli;
mod pipeline_cli;
mod reliability_cli;
mod render_cli;
mod report_cli;
mod scene_cli;
mod slurm_cli;
mod view_colours_cli;
