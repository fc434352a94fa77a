//! Errors of the cross-check; each message says what failed and, where it can, how to fix it.

use std::path::PathBuf;

/// Why two images cannot be compared.
#[derive(Debug, thiserror::Error)]
pub enum CompareError {
    #[error("image sizes differ: ours {ours_width}×{ours_height}, reference {reference_width}×{reference_height}")]
    SizeMismatch {
        ours_width: usize,
        ours_height: usize,
        reference_width: usize,
        reference_height: usize,
    },
    /// A mean or variance buffer does not hold width × height pixels.
    #[error("{image}: buffers do not match {width}×{height}")]
    Buffers {
        image: &'static str,
        width: usize,
        height: usize,
    },
    #[error("block size must be at least 1")]
    ZeroBlock,
}

/// Why an export, a Mitsuba run or a comparison failed.
#[derive(Debug, thiserror::Error)]
pub enum MitsubaError {
    #[error("no Python with Mitsuba: run scripts/setup (it creates .venv), or set MIA_PYTHON")]
    NoPython,
    #[error(
        "scripts/mitsuba_render.py not found: run from the repository, or set MIA_MITSUBA_SCRIPT"
    )]
    NoScript,
    #[error("variant `{0}`: use an *_rgb variant (spectral ones change colours)")]
    NotRgbVariant(String),
    #[error("{}: cannot run: {source}", python.display())]
    Spawn {
        python: PathBuf,
        source: std::io::Error,
    },
    #[error("Mitsuba ({variant}) failed on {}: {stderr}", scene_xml.display())]
    Failed {
        variant: String,
        scene_xml: PathBuf,
        stderr: String,
    },
    /// A file that could not be read, parsed or written.
    #[error("{}: {message}", path.display())]
    File { path: PathBuf, message: String },
    #[error("{}: cannot export: {source}", dir.display())]
    Export {
        dir: PathBuf,
        source: std::io::Error,
    },
    #[error("the comparison needs at least 2 Mitsuba seeds to estimate its variance")]
    TooFewSeeds,
    #[error("Mitsuba rendered {mitsuba_width}×{mitsuba_height}, ours {ours_width}×{ours_height}")]
    SizeMismatch {
        mitsuba_width: usize,
        mitsuba_height: usize,
        ours_width: usize,
        ours_height: usize,
    },
    #[error(transparent)]
    Compare(#[from] CompareError),
    #[error(transparent)]
    Film(#[from] pathtracer::FilmError),
    #[error(transparent)]
    Json(#[from] serde_json::Error),
}

impl MitsubaError {
    pub(crate) fn file(path: &std::path::Path, e: impl std::fmt::Display) -> Self {
        MitsubaError::File {
            path: path.to_path_buf(),
            message: e.to_string(),
        }
    }
}
