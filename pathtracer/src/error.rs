//! Errors of a render job.

use crate::film::FilmError;
use std::path::PathBuf;

#[derive(Debug, thiserror::Error)]
pub enum RenderError {
    #[error("{path}: invalid mesh: {message}")]
    InvalidMesh { path: PathBuf, message: String },
    #[error("invalid render settings: {0}")]
    InvalidSettings(String),
    #[error("{path}: {message}")]
    Io { path: PathBuf, message: String },
    #[error(transparent)]
    Film(#[from] FilmError),
}
