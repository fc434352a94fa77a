//! Pictures to design from: the benchmark set (`mia dataset`) and the built-in demo pairs.
//!
//! The benchmark set is a Mirror-2D-like set of image pairs, one picture for the direct view
//! and one for the mirror view, in five categories:
//!
//! - `latin` and `digit`: glyphs of DejaVu Sans Bold (Debian `fonts-dejavu-core`);
//! - `cjk`: common Han characters of WenQuanYi Zen Hei (Debian `fonts-wqy-zenhei`, a font
//!   collection opened at face index 0);
//! - `emoji`: the colour bitmaps of Noto Color Emoji (Debian `fonts-noto-color-emoji`), read
//!   from its CBDT table as embedded PNG images;
//! - `shape`: disks, rings, stars and regular polygons drawn procedurally.
//!
//! Glyphs and shapes are filled with a solid colour, two tones split along a line, or a linear
//! or radial gradient (sRGB values). Every picture is an RGBA PNG, transparent around the
//! foreground, which fills `fill_fraction` of the canvas along its larger side. The two
//! foregrounds of a pair are at most `width_ratio_limit` (1.5) apart in width, the method's
//! known limit: pairs are redrawn until they are.
//!
//! Fonts are looked up at their Debian paths, or at the paths given in the config, or in the
//! environment variables `MIA_FONT_LATIN`, `MIA_FONT_CJK`, `MIA_FONT_EMOJI` (config first). A
//! default font that is not installed drops its categories with a warning in the manifest; a
//! font the user named that cannot be read is an error.
//!
//! Pair `i` draws from its own ChaCha8 stream seeded by [`pair_seed`]`(seed, i)` (recorded in
//! the manifest), and categories rotate in a fixed order over the available ones, so a set is
//! byte-for-byte deterministic for a seed and independent of the thread count, and the first
//! pairs of a larger set equal a smaller set with the same seed.
//!
//! Files, lowest first:
//! - `error`: [`DatasetError`]; `config`: [`DatasetConfig`], [`Category`], [`FontPaths`].
//! - `fill`: [`Fill`]s and painting a coverage map; `polygon`: the even–odd inside test.
//! - `shapes`: the procedural [`Shape`]s; `fonts`: font lookup and glyph pictures;
//!   `emoji`: colour-bitmap emoji pictures.
//! - `manifest`: [`Manifest`], [`PairEntry`], [`Source`] (`manifest.json`, `manifest.csv`).
//! - `sources`: the fonts a config needs, found or warned about.
//! - `picture`: reading and writing pictures, [`foreground_width`].
//! - `generate`: [`generate`] / [`generate_with`], the set itself.
//! - [`demo`]: the built-in pairs of the tests, benchmarks and `mia demo`.

mod config;
mod emoji;
mod error;
mod fill;
mod fonts;
mod generate;
mod manifest;
mod picture;
mod polygon;
mod shapes;
mod sources;

/// A namespace of its own: callers write `dataset::demo::sun`, `dataset::demo::disk`.
pub mod demo;

pub use config::{Category, DatasetConfig, FontPaths};
pub use error::DatasetError;
pub use fill::Fill;
pub use fonts::{
    DEBIAN_CJK_FONT, DEBIAN_EMOJI_FONT, DEBIAN_LATIN_FONT, ENV_CJK_FONT, ENV_EMOJI_FONT,
    ENV_LATIN_FONT,
};
pub use generate::{generate, generate_with, pair_seed, IMAGE_DIR};
pub use manifest::{Manifest, PairEntry, Source, SourceStatus, MANIFEST_FORMAT};
pub use picture::{foreground_width, load_picture};
pub use shapes::Shape;
