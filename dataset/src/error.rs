//! The crate's error type; every message names the file or the setting at fault.

use std::path::{Path, PathBuf};

#[derive(Debug, thiserror::Error)]
pub enum DatasetError {
    #[error("{}: {message}", path.display())]
    Io { path: PathBuf, message: String },
    #[error("font {}: {message}", path.display())]
    Font { path: PathBuf, message: String },
    #[error("invalid dataset config: {0}")]
    Config(String),
    #[error("pair {id}: no two pictures within the width limit {limit}× after {attempts} draws")]
    WidthLimit {
        id: String,
        limit: f32,
        attempts: usize,
    },
}

pub(crate) fn io_err(path: &Path, e: impl std::fmt::Display) -> DatasetError {
    DatasetError::Io {
        path: path.to_path_buf(),
        message: e.to_string(),
    }
}
