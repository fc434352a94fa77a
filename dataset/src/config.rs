//! The set's parameters ([`DatasetConfig`], loadable from TOML) and its [`Category`]s.

use crate::error::{io_err, DatasetError};
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};

#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Category {
    Latin,
    Digit,
    Cjk,
    Emoji,
    Shape,
}

impl Category {
    pub const ALL: [Category; 5] = [
        Category::Latin,
        Category::Digit,
        Category::Cjk,
        Category::Emoji,
        Category::Shape,
    ];

    pub fn name(self) -> &'static str {
        match self {
            Category::Latin => "latin",
            Category::Digit => "digit",
            Category::Cjk => "cjk",
            Category::Emoji => "emoji",
            Category::Shape => "shape",
        }
    }
}

/// Font paths; `None` means the Debian path (or the environment variable when set).
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct FontPaths {
    pub latin: Option<PathBuf>,
    pub cjk: Option<PathBuf>,
    /// Face index in the CJK font collection (default 0: WenQuanYi Zen Hei).
    pub cjk_index: u32,
    pub emoji: Option<PathBuf>,
}

/// Parameters of the benchmark set, with documented defaults (loadable from TOML).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct DatasetConfig {
    /// Width and height of every image, pixels (default 256).
    pub image_size: u32,
    /// The foreground's larger side as a fraction of the image side (default 0.8).
    pub fill_fraction: f32,
    /// Largest allowed ratio of the two foreground widths of a pair (default 1.5).
    pub width_ratio_limit: f32,
    /// Redraws of a pair before giving up on the width limit (default 64).
    pub max_attempts: usize,
    /// Supersamples per pixel side when drawing shapes (default 4: 16 samples a pixel).
    pub supersample: u32,
    /// Categories to draw from, in rotation order (default: all five).
    pub categories: Vec<Category>,
    pub fonts: FontPaths,
}

impl Default for DatasetConfig {
    fn default() -> Self {
        DatasetConfig {
            image_size: 256,
            fill_fraction: 0.8,
            width_ratio_limit: 1.5,
            max_attempts: 64,
            supersample: 4,
            categories: Category::ALL.to_vec(),
            fonts: FontPaths::default(),
        }
    }
}

impl DatasetConfig {
    pub fn load(path: &Path) -> Result<Self, DatasetError> {
        let text = std::fs::read_to_string(path).map_err(|e| io_err(path, e))?;
        toml::from_str(&text).map_err(|e| io_err(path, format!("not a dataset config: {e}")))
    }

    pub(crate) fn validate(&self) -> Result<(), DatasetError> {
        let bad = |m: String| Err(DatasetError::Config(m));
        if !(16..=4096).contains(&self.image_size) {
            return bad(format!("image_size {} is outside 16–4096", self.image_size));
        }
        if !(self.fill_fraction > 0.1 && self.fill_fraction <= 1.0) {
            return bad(format!(
                "fill_fraction {} is outside (0.1, 1]",
                self.fill_fraction
            ));
        }
        if !(self.width_ratio_limit >= 1.0 && self.width_ratio_limit.is_finite()) {
            return bad(format!(
                "width_ratio_limit {} must be at least 1",
                self.width_ratio_limit
            ));
        }
        if self.max_attempts == 0 || !(1..=16).contains(&self.supersample) {
            return bad("max_attempts must be ≥ 1 and supersample in 1–16".into());
        }
        if self.categories.is_empty() {
            return bad("categories is empty".into());
        }
        Ok(())
    }
}
