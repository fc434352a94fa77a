//! Errors of the metrics crate. Messages name the input and say what is wrong.

use std::path::PathBuf;

#[derive(Debug, thiserror::Error)]
pub enum MetricsError {
    #[error("{what} has {got} pixels but the view is {width}×{height} ({expected} pixels)")]
    SizeMismatch {
        what: &'static str,
        got: usize,
        expected: usize,
        width: usize,
        height: usize,
    },
    #[error("{what} has a non-finite value at pixel {index}")]
    NonFinite { what: &'static str, index: usize },
    #[error("the mesh is invalid: {0}")]
    InvalidMesh(String),
    #[error("{}: {message}", path.display())]
    File { path: PathBuf, message: String },
    #[error("{}: {source}", path.display())]
    Io {
        path: PathBuf,
        #[source]
        source: std::io::Error,
    },
    #[error("cannot encode a record as JSON: {0}")]
    Json(#[from] serde_json::Error),
}
