//! Errors of the design pipeline; each names the file or field and what is wrong.

use std::path::PathBuf;

/// Target loading errors have one owner, `formats::target`.
pub use formats::target::TargetError;

#[derive(Debug, thiserror::Error)]
pub enum DesignError {
    #[error(transparent)]
    Target(#[from] TargetError),
    // Not `#[from]`/`#[source]`: the message already holds the cause, and a source would be
    // printed a second time by the binary's error chain.
    #[error("configuration: {0}")]
    Config(ConfigError),
    #[error("{0}")]
    Json(serde_json::Error),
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

impl From<ConfigError> for DesignError {
    fn from(e: ConfigError) -> Self {
        DesignError::Config(e)
    }
}

impl From<serde_json::Error> for DesignError {
    fn from(e: serde_json::Error) -> Self {
        DesignError::Json(e)
    }
}

impl DesignError {
    pub fn io(path: impl Into<PathBuf>, source: std::io::Error) -> Self {
        DesignError::Io {
            path: path.into(),
            source,
        }
    }
}

/// A configuration the design cannot run with; the message names the field.
#[derive(Debug, thiserror::Error)]
pub enum ConfigError {
    /// The TOML does not parse, or names an unknown key. (No `#[from]`: the message is the
    /// parser's, and a source would repeat it in an error chain.)
    #[error("{}", .0.to_string().trim_end())]
    Toml(toml::de::Error),
    #[error("{field}: non-finite value {value}")]
    NonFinite { field: String, value: f32 },
    #[error("{field}: {value} must lie in [0, 1]")]
    NotUnit { field: &'static str, value: f32 },
    /// Any other range or consistency rule, stated in full.
    #[error("{0}")]
    Rule(String),
}

/// One message for the three "every this many iterations" counts, whichever is zero.
pub(crate) const EVERY_AT_LEAST_ONE: &str =
    "ivp.update_every, pac.every and output.log_every must be at least 1";

pub(crate) const CHECKPOINT_SECONDS: &str =
    "output.checkpoint_every_s must be a finite number of seconds, 0 or more";

impl From<toml::de::Error> for ConfigError {
    fn from(e: toml::de::Error) -> Self {
        ConfigError::Toml(e)
    }
}

impl ConfigError {
    pub(crate) fn rule(message: impl Into<String>) -> ConfigError {
        ConfigError::Rule(message.into())
    }

    /// The first non-finite value of `fields`, named.
    pub(crate) fn finite(fields: &[(&str, f32)]) -> Result<(), ConfigError> {
        match fields.iter().find(|(_, v)| !v.is_finite()) {
            Some(&(field, value)) => Err(ConfigError::NonFinite {
                field: field.to_string(),
                value,
            }),
            None => Ok(()),
        }
    }

    /// `value` must lie in [0, 1].
    pub(crate) fn unit(field: &'static str, value: f32) -> Result<(), ConfigError> {
        if (0.0..=1.0).contains(&value) {
            Ok(())
        } else {
            Err(ConfigError::NotUnit { field, value })
        }
    }
}
