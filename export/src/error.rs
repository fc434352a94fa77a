//! Why an export failed.

use std::path::PathBuf;

#[derive(Debug, thiserror::Error)]
pub enum ExportError {
    #[error(transparent)]
    Mesh(#[from] scenes::MeshError),
    #[error("{path}: cannot write: {source}")]
    Write {
        path: PathBuf,
        #[source]
        source: std::io::Error,
    },
    #[error("{path}: cannot update design.json: {message}")]
    DesignJson { path: PathBuf, message: String },
    #[error("{path}: `{extension}` is not an export format; expected 3mf, obj, ply or wrl")]
    Format { path: PathBuf, extension: String },
    #[error("--palette: {0}")]
    Palette(String),
    #[error("the mesh has no vertex colours to quantise into filaments")]
    NoColours,
    #[error("{path}: not printable as it is:\n  {}", failures.join("\n  "))]
    NotPrintable {
        path: PathBuf,
        failures: Vec<String>,
    },
}
