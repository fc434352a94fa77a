//! Errors of the design pipeline; each names the file or field and what is wrong.

use std::path::PathBuf;

#[derive(Debug, thiserror::Error)]
pub enum TargetError {
    #[error("{path}: cannot read image: {source}")]
    Io {
        path: PathBuf,
        #[source]
        source: std::io::Error,
    },
    #[error("{path}: not a readable PNG/JPEG/WebP image (corrupt or unsupported): {message}")]
    Decode { path: PathBuf, message: String },
    #[error("{path}: the image is {width}×{height} pixels; it needs at least one pixel")]
    Size {
        path: PathBuf,
        width: u32,
        height: u32,
    },
    #[error("{path}: the foreground is empty ({how}); draw the shape on a plain background or use transparency")]
    Empty { path: PathBuf, how: String },
    #[error("{path}: the foreground fills {:.1}% of the image ({how}); nothing is left to carve — use a plain background or transparency", fraction * 100.0)]
    Full {
        path: PathBuf,
        fraction: f32,
        how: String,
    },
    #[error("{path}: the foreground covers no pixel at {width}×{height} once fitted into the view frame (it is too thin or too small)")]
    TooSmall {
        path: PathBuf,
        width: u32,
        height: u32,
    },
}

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
