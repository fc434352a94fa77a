//! Errors from loading a scene file: each names the file, the field and what is wrong.

use std::path::PathBuf;

/// One problem found in a scene file.
#[derive(Debug, Clone, PartialEq)]
pub struct FieldProblem {
    /// Dotted path of the field, for example `mirror.radius`.
    pub field: String,
    /// 1-based line in the file where the field stands, when it could be found.
    pub line: Option<usize>,
    /// What is wrong, in words.
    pub message: String,
}

#[derive(Debug, thiserror::Error)]
pub enum SceneError {
    #[error("{path}: cannot read scene file")]
    Io {
        path: PathBuf,
        #[source]
        source: std::io::Error,
    },
    /// TOML syntax errors, unknown keys, missing fields and wrong types, as the TOML parser
    /// reports them (with line and column).
    #[error("{path}: {message}")]
    Parse { path: PathBuf, message: String },
    /// Values that parse but make no physical sense.
    #[error("{}", format_invalid(path, problems))]
    Invalid {
        path: PathBuf,
        problems: Vec<FieldProblem>,
    },
}

fn format_invalid(path: &std::path::Path, problems: &[FieldProblem]) -> String {
    let mut out = String::new();
    for (i, p) in problems.iter().enumerate() {
        if i > 0 {
            out.push('\n');
        }
        match p.line {
            Some(line) => out.push_str(&format!(
                "{}:{}: field `{}`: {}",
                path.display(),
                line,
                p.field,
                p.message
            )),
            None => out.push_str(&format!(
                "{}: field `{}`: {}",
                path.display(),
                p.field,
                p.message
            )),
        }
    }
    out
}

impl SceneError {
    /// The fields named by this error (empty for I/O errors).
    pub fn fields(&self) -> Vec<String> {
        match self {
            SceneError::Invalid { problems, .. } => {
                problems.iter().map(|p| p.field.clone()).collect()
            }
            _ => Vec::new(),
        }
    }
}
