//! The pipeline's integration tests, one module per concern.
//!
//! One test binary instead of one per file: each binary links every dependency again, so
//! the test command built and linked 30 of them; the modules keep their own files.

mod fast_verify;
mod verify_pictures;
