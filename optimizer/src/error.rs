//! Errors of the design pipeline; each names the file or field and what is wrong.

use std::path::PathBuf;

/// Target loading errors have one owner, `formats::target`.
pub use formats::target::TargetError;

#[derive(Debug, thiserror::Error)]
pub enum DesignError {
    #[error(transparent)]
    Target(#[from] TargetError),
    #[error("{0}")]
    Config(String),
    #[error("{path}: {source}")]
    Io {
        path: PathBuf,
        #[source]
        source: std::io::Error,
    },
    #[error("resume from {path}: {message}")]
    Resume { path: PathBuf, message: String },
    #[error("{0}")]
    Mesh(String),
}

impl DesignError {
    pub fn io(path: impl Into<PathBuf>, source: std::io::Error) -> Self {
        DesignError::Io {
            path: path.into(),
            source,
        }
    }
}
