//! The optimizer's integration tests, one module per concern.
//!
//! One test binary instead of one per file: each binary links every dependency again, so
//! the test command built and linked 30 of them; the modules keep their own files.

mod colour_stage_skip;
mod common;
mod end_to_end;
mod gradients_fd;
mod mesh_fidelity;
mod sa_baseline;
mod stabilisers;
mod stabilisers_paper;
mod table_contact;
