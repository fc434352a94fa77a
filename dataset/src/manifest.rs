//! `manifest.json` and `manifest.csv`: what the set holds ([`PairEntry`], [`Source`]) and how
//! it was made, enough to rebuild it.

use crate::config::{Category, DatasetConfig};
use crate::error::{io_err, DatasetError};
use crate::fill::Fill;
use crate::shapes::Shape;
use serde::{Deserialize, Serialize};
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

/// Version of the manifest format.
pub const MANIFEST_FORMAT: u32 = 1;

/// Where a picture comes from.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum Source {
    Glyph {
        font: String,
        face_index: u32,
        character: String,
        codepoint: String,
        #[serde(flatten)]
        fill: Fill,
    },
    Emoji {
        font: String,
        character: String,
        codepoint: String,
    },
    Shape {
        #[serde(flatten)]
        shape: Shape,
        rotation_deg: f32,
        #[serde(flatten)]
        fill: Fill,
    },
}

impl Source {
    /// One line for the CSV manifest.
    pub fn describe(&self) -> String {
        match self {
            Source::Glyph {
                font,
                face_index,
                character,
                codepoint,
                fill,
            } => format!(
                "{font}#{face_index} '{character}' {codepoint} {}",
                fill.describe()
            ),
            Source::Emoji {
                font,
                character,
                codepoint,
            } => format!("{font} '{character}' {codepoint}"),
            Source::Shape {
                shape,
                rotation_deg,
                fill,
            } => {
                let s = match *shape {
                    Shape::Disk => "disk".to_string(),
                    Shape::Ring { inner_ratio } => format!("ring inner {inner_ratio:.2}"),
                    Shape::Star {
                        points,
                        inner_ratio,
                    } => format!("star {points} points inner {inner_ratio:.2}"),
                    Shape::Polygon { sides } => format!("polygon {sides} sides"),
                };
                format!("{s} rotated {rotation_deg:.1}° {}", fill.describe())
            }
        }
    }
}

/// One image pair of the set. Paths are relative to the manifest's folder, with `/`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PairEntry {
    pub id: String,
    pub category: Category,
    /// Picture for the direct view.
    pub front: String,
    /// Picture for the mirror view, as the viewer sees it in the mirror.
    pub mirror: String,
    pub front_source: Source,
    pub mirror_source: Source,
    /// Seed of this pair's random stream.
    pub seed: u64,
    /// Foreground widths, pixels (columns with alpha above one half).
    pub front_width_px: u32,
    pub mirror_width_px: u32,
}

impl PairEntry {
    pub fn front_path(&self, manifest_dir: &Path) -> PathBuf {
        manifest_dir.join(&self.front)
    }
    pub fn mirror_path(&self, manifest_dir: &Path) -> PathBuf {
        manifest_dir.join(&self.mirror)
    }
}

/// Whether a category's source was found.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SourceStatus {
    pub category: Category,
    /// Font file, `None` for the procedural shapes.
    pub path: Option<String>,
    pub available: bool,
}

/// `manifest.json`: everything needed to know what the set holds and to rebuild it.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Manifest {
    pub format: u32,
    pub generator: String,
    pub seed: u64,
    pub count: usize,
    pub config: DatasetConfig,
    pub sources: Vec<SourceStatus>,
    /// Categories skipped because their source is missing, with the reason.
    pub warnings: Vec<String>,
    pub pairs: Vec<PairEntry>,
}

impl Manifest {
    /// Reads a `manifest.json`; errors name the file.
    pub fn load(path: &Path) -> Result<Manifest, DatasetError> {
        let text = std::fs::read_to_string(path).map_err(|e| io_err(path, e))?;
        let m: Manifest = serde_json::from_str(&text)
            .map_err(|e| io_err(path, format!("not a dataset manifest: {e}")))?;
        if m.format != MANIFEST_FORMAT {
            return Err(io_err(
                path,
                format!(
                    "manifest format {} is not the supported {MANIFEST_FORMAT}",
                    m.format
                ),
            ));
        }
        Ok(m)
    }

    /// The CSV form: one line per pair.
    pub fn to_csv(&self) -> String {
        fn q(s: &str) -> String {
            if s.contains([',', '"', '\n']) {
                format!("\"{}\"", s.replace('"', "\"\""))
            } else {
                s.to_string()
            }
        }
        let mut out = String::from(
            "id,category,front,mirror,front_source,mirror_source,seed,front_width_px,mirror_width_px\n",
        );
        for p in &self.pairs {
            let _ = writeln!(
                out,
                "{},{},{},{},{},{},{},{},{}",
                q(&p.id),
                p.category.name(),
                q(&p.front),
                q(&p.mirror),
                q(&p.front_source.describe()),
                q(&p.mirror_source.describe()),
                p.seed,
                p.front_width_px,
                p.mirror_width_px
            );
        }
        out
    }
}
