//! Errors of report writing and history handling: each names the file and what is wrong.

use std::path::PathBuf;

#[derive(Debug, thiserror::Error)]
pub enum ReportError {
    #[error("{path}: {source}")]
    Io {
        path: PathBuf,
        #[source]
        source: std::io::Error,
    },
    /// A line of a JSON-lines file (results.jsonl, history) that does not parse.
    #[error("{path}:{line}: {message}")]
    Parse {
        path: PathBuf,
        line: usize,
        message: String,
    },
    /// A file that parses but cannot be used (for example a bench folder without records).
    #[error("{path}: {message}")]
    Invalid { path: PathBuf, message: String },
    #[error("{path}: cannot encode or decode image: {message}")]
    Image { path: PathBuf, message: String },
    #[error(transparent)]
    Metrics(#[from] metrics::MetricsError),
    #[error("plot `{name}`: {message}")]
    Plot { name: String, message: String },
}

impl ReportError {
    pub(crate) fn io(path: impl Into<PathBuf>, source: std::io::Error) -> Self {
        ReportError::Io {
            path: path.into(),
            source,
        }
    }
}
