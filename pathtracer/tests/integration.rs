//! The path tracer's integration tests, one module per concern.
//!
//! One test binary instead of one per file: each binary links every dependency again, so
//! the test command built and linked 30 of them; the modules keep their own files.

mod hero_sampling;
mod physics;
mod scene_world;
mod silhouette;
