//! The benchmark set (`mia dataset`): a Mirror-2D-like set of image pairs, one picture for the
//! direct view and one for the mirror view, in five categories:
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
//! Pair `i` draws from its own ChaCha8 stream seeded by `pair_seed(seed, i)` (recorded in the
//! manifest), and categories rotate in a fixed order over the available ones, so a set is
//! byte-for-byte deterministic for a seed and independent of the thread count, and the first
//! pairs of a larger set equal a smaller set with the same seed.

use ab_glyph::{Font, FontVec, GlyphImageFormat, PxScale};
use image::{imageops, ImageBuffer, Rgba, RgbaImage};
use indicatif::{ProgressBar, ProgressStyle};
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

/// Debian paths of the fonts.
pub const DEBIAN_LATIN_FONT: &str = "/usr/share/fonts/truetype/dejavu/DejaVuSans-Bold.ttf";
pub const DEBIAN_CJK_FONT: &str = "/usr/share/fonts/truetype/wqy/wqy-zenhei.ttc";
pub const DEBIAN_EMOJI_FONT: &str = "/usr/share/fonts/truetype/noto/NotoColorEmoji.ttf";
/// Environment variables that override the font paths.
pub const ENV_LATIN_FONT: &str = "MIA_FONT_LATIN";
pub const ENV_CJK_FONT: &str = "MIA_FONT_CJK";
pub const ENV_EMOJI_FONT: &str = "MIA_FONT_EMOJI";
/// Skin-tone modifiers have bitmaps (colour swatches) but are not pictures on their own.
const SKIN_TONE_MODIFIERS: std::ops::RangeInclusive<u32> = 0x1F3FB..=0x1F3FF;
/// Version of the manifest format.
pub const MANIFEST_FORMAT: u32 = 1;

const LATIN: &str = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz";
const DIGITS: &str = "0123456789";
/// Common Han characters (simplified and traditional forms both occur in Zen Hei).
const CJK: &str = "山水火木金土日月人口手心中大小上下天地風雨雲花草竹石田米羊鳥魚馬牛犬虫貝車門\
                   雪電東西南北春夏秋冬光愛夢龍美和平福喜樂家國學書文字語食飛力王玉白黑青紅\
                   星海川林森空音島城寺橋道路雷氷酒茶犬猫";
/// Code point ranges searched for emoji with colour bitmaps (pictographs and symbols).
const EMOJI_RANGES: [(u32, u32); 3] = [(0x1F300, 0x1F5FF), (0x1F680, 0x1F6FF), (0x1F900, 0x1FAFF)];

#[derive(Debug, thiserror::Error)]
pub enum DatasetError {
    #[error("{}: {message}", path.display())]
    Io { path: PathBuf, message: String },
    #[error("font {}: {message}", path.display())]
    Font { path: PathBuf, message: String },
    #[error("invalid dataset config: {0}")]
    Config(String),
    #[error("pair {id}: no two pictures within the width limit {limit}× after {attempts} draws")]
    WidthLimit {
        id: String,
        limit: f32,
        attempts: usize,
    },
}

fn io_err(path: &Path, e: impl std::fmt::Display) -> DatasetError {
    DatasetError::Io {
        path: path.to_path_buf(),
        message: e.to_string(),
    }
}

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

    fn validate(&self) -> Result<(), DatasetError> {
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

/// A fill of a glyph or shape. Colours are sRGB bytes.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(tag = "fill", rename_all = "snake_case")]
pub enum Fill {
    Solid {
        #[serde(rename = "color")]
        colour: [u8; 3],
    },
    /// `a` on one side of a line through the centre at `angle_deg`, `b` on the other.
    TwoTone {
        a: [u8; 3],
        b: [u8; 3],
        angle_deg: f32,
    },
    /// From `a` to `b` across the foreground along `angle_deg`.
    Linear {
        a: [u8; 3],
        b: [u8; 3],
        angle_deg: f32,
    },
    /// From `inner` at the centre to `outer` at the foreground's rim.
    Radial { inner: [u8; 3], outer: [u8; 3] },
}

#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(tag = "shape", rename_all = "snake_case")]
pub enum Shape {
    Disk,
    Ring { inner_ratio: f32 },
    Star { points: u32, inner_ratio: f32 },
    Polygon { sides: u32 },
}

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

fn hex(c: [u8; 3]) -> String {
    format!("#{:02x}{:02x}{:02x}", c[0], c[1], c[2])
}

impl Fill {
    pub fn describe(&self) -> String {
        match *self {
            Fill::Solid { colour } => format!("solid {}", hex(colour)),
            Fill::TwoTone { a, b, angle_deg } => {
                format!("two-tone {}/{} at {angle_deg:.0}°", hex(a), hex(b))
            }
            Fill::Linear { a, b, angle_deg } => {
                format!("linear {}→{} at {angle_deg:.0}°", hex(a), hex(b))
            }
            Fill::Radial { inner, outer } => format!("radial {}→{}", hex(inner), hex(outer)),
        }
    }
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

/// Seed of pair `index` (SplitMix64 of the set seed and the index), so each pair has an
/// independent stream whatever the count and the thread order.
pub fn pair_seed(seed: u64, index: usize) -> u64 {
    let mut z = seed
        ^ (index as u64)
            .wrapping_add(1)
            .wrapping_mul(0x9E37_79B9_7F4A_7C15);
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

/// A loaded font and the characters it can draw for a category.
struct LoadedFont {
    font: FontVec,
    /// File name as recorded in the manifest.
    path: String,
    face_index: u32,
    chars: Vec<char>,
}

struct Sources {
    latin: Option<LoadedFont>,
    cjk: Option<LoadedFont>,
    emoji: Option<LoadedFont>,
    status: Vec<SourceStatus>,
    warnings: Vec<String>,
}

/// Which path to use: the config's, else the environment's, else Debian's. `explicit` is true
/// when the user named the path (then a failure is an error, not a warning).
fn resolve(config: &Option<PathBuf>, env: &str, default: &str) -> (PathBuf, bool) {
    if let Some(p) = config {
        return (p.clone(), true);
    }
    match std::env::var_os(env) {
        Some(v) if !v.is_empty() => (PathBuf::from(v), true),
        _ => (PathBuf::from(default), false),
    }
}

fn load_font(
    path: &Path,
    index: u32,
    explicit: bool,
    what: &str,
    package: &str,
    select: impl Fn(&FontVec) -> Vec<char>,
    warnings: &mut Vec<String>,
) -> Result<Option<LoadedFont>, DatasetError> {
    if !explicit && !path.exists() {
        warnings.push(format!(
            "{what} skipped: font {} not found (install the Debian package {package}, or set \
             its path)",
            path.display()
        ));
        return Ok(None);
    }
    let data = std::fs::read(path).map_err(|e| DatasetError::Font {
        path: path.to_path_buf(),
        message: format!("cannot read: {e}"),
    })?;
    let font = FontVec::try_from_vec_and_index(data, index).map_err(|e| DatasetError::Font {
        path: path.to_path_buf(),
        message: format!("not a font (face index {index}): {e}"),
    })?;
    let chars = select(&font);
    if chars.is_empty() {
        return Err(DatasetError::Font {
            path: path.to_path_buf(),
            message: format!("has none of the characters the {what} needs"),
        });
    }
    Ok(Some(LoadedFont {
        font,
        path: path.display().to_string(),
        face_index: index,
        chars,
    }))
}

fn outline_chars(set: &'static str) -> impl Fn(&FontVec) -> Vec<char> {
    move |f: &FontVec| {
        set.chars()
            .filter(|&c| {
                let id = f.glyph_id(c);
                id.0 != 0 && f.outline(id).is_some()
            })
            .collect()
    }
}

fn emoji_chars(f: &FontVec) -> Vec<char> {
    let mut chars: Vec<char> = f
        .codepoint_ids()
        .filter(|&(id, c)| {
            let u = c as u32;
            EMOJI_RANGES.iter().any(|&(lo, hi)| (lo..=hi).contains(&u))
                && !SKIN_TONE_MODIFIERS.contains(&u)
                && matches!(
                    f.glyph_raster_image2(id, u16::MAX).map(|i| i.format),
                    Some(GlyphImageFormat::Png)
                )
        })
        .map(|(_, c)| c)
        .collect();
    chars.sort_unstable();
    chars.dedup();
    chars
}

impl Sources {
    fn load(config: &DatasetConfig) -> Result<Sources, DatasetError> {
        let wants = |c: Category| config.categories.contains(&c);
        let mut warnings = Vec::new();
        let mut status = Vec::new();
        let mut latin = None;
        if wants(Category::Latin) || wants(Category::Digit) {
            let (path, explicit) = resolve(&config.fonts.latin, ENV_LATIN_FONT, DEBIAN_LATIN_FONT);
            const LATIN_AND_DIGITS: &str =
                "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789";
            latin = load_font(
                &path,
                0,
                explicit,
                "latin and digit categories",
                "fonts-dejavu-core",
                outline_chars(LATIN_AND_DIGITS),
                &mut warnings,
            )?;
            for c in [Category::Latin, Category::Digit] {
                if wants(c) {
                    status.push(SourceStatus {
                        category: c,
                        path: Some(path.display().to_string()),
                        available: latin.is_some(),
                    });
                }
            }
        }
        let mut cjk = None;
        if wants(Category::Cjk) {
            let (path, explicit) = resolve(&config.fonts.cjk, ENV_CJK_FONT, DEBIAN_CJK_FONT);
            cjk = load_font(
                &path,
                config.fonts.cjk_index,
                explicit,
                "cjk category",
                "fonts-wqy-zenhei",
                outline_chars(CJK),
                &mut warnings,
            )?;
            status.push(SourceStatus {
                category: Category::Cjk,
                path: Some(path.display().to_string()),
                available: cjk.is_some(),
            });
        }
        let mut emoji = None;
        if wants(Category::Emoji) {
            let (path, explicit) = resolve(&config.fonts.emoji, ENV_EMOJI_FONT, DEBIAN_EMOJI_FONT);
            emoji = load_font(
                &path,
                0,
                explicit,
                "emoji category",
                "fonts-noto-color-emoji",
                emoji_chars,
                &mut warnings,
            )?;
            status.push(SourceStatus {
                category: Category::Emoji,
                path: Some(path.display().to_string()),
                available: emoji.is_some(),
            });
        }
        if wants(Category::Shape) {
            status.push(SourceStatus {
                category: Category::Shape,
                path: None,
                available: true,
            });
        }
        Ok(Sources {
            latin,
            cjk,
            emoji,
            status,
            warnings,
        })
    }

    fn available(&self, config: &DatasetConfig) -> Vec<Category> {
        config
            .categories
            .iter()
            .copied()
            .filter(|&c| match c {
                Category::Latin | Category::Digit => self.latin.is_some(),
                Category::Cjk => self.cjk.is_some(),
                Category::Emoji => self.emoji.is_some(),
                Category::Shape => true,
            })
            .collect()
    }
}

fn random_colour(rng: &mut ChaCha8Rng) -> [u8; 3] {
    // Saturated, mid-to-bright colours: visible on the print and distinct from each other.
    let h = rng.random_range(0.0f32..360.0);
    let s = rng.random_range(0.55f32..1.0);
    let v = rng.random_range(0.45f32..0.95);
    hsv_to_rgb(h, s, v)
}

fn hsv_to_rgb(h: f32, s: f32, v: f32) -> [u8; 3] {
    let c = v * s;
    let hp = (h / 60.0).rem_euclid(6.0);
    let x = c * (1.0 - (hp % 2.0 - 1.0).abs());
    let (r, g, b) = match hp as u32 {
        0 => (c, x, 0.0),
        1 => (x, c, 0.0),
        2 => (0.0, c, x),
        3 => (0.0, x, c),
        4 => (x, 0.0, c),
        _ => (c, 0.0, x),
    };
    let m = v - c;
    [r, g, b].map(|u| ((u + m) * 255.0).round().clamp(0.0, 255.0) as u8)
}

fn random_fill(rng: &mut ChaCha8Rng) -> Fill {
    let a = random_colour(rng);
    let mut b = random_colour(rng);
    // Keep the two colours of a fill apart, or a gradient reads as solid.
    for _ in 0..8 {
        let d: i32 = a
            .iter()
            .zip(&b)
            .map(|(x, y)| (*x as i32 - *y as i32).abs())
            .sum();
        if d > 120 {
            break;
        }
        b = random_colour(rng);
    }
    let angle_deg = rng.random_range(0.0f32..180.0);
    match rng.random_range(0..4u32) {
        0 => Fill::Solid { colour: a },
        1 => Fill::TwoTone { a, b, angle_deg },
        2 => Fill::Linear { a, b, angle_deg },
        _ => Fill::Radial { inner: a, outer: b },
    }
}

/// The fill's colour at `p`, the position relative to the image centre in units of the
/// foreground's half extent (so the foreground spans about [−1, 1]).
fn fill_at(fill: &Fill, p: [f32; 2]) -> [u8; 3] {
    let dir = |deg: f32| {
        let r = deg.to_radians();
        [r.cos(), r.sin()]
    };
    let mix = |a: [u8; 3], b: [u8; 3], t: f32| {
        let t = t.clamp(0.0, 1.0);
        [0, 1, 2].map(|i| (a[i] as f32 + (b[i] as f32 - a[i] as f32) * t).round() as u8)
    };
    match *fill {
        Fill::Solid { colour } => colour,
        Fill::TwoTone { a, b, angle_deg } => {
            let d = dir(angle_deg);
            if p[0] * d[0] + p[1] * d[1] < 0.0 {
                a
            } else {
                b
            }
        }
        Fill::Linear { a, b, angle_deg } => {
            let d = dir(angle_deg);
            mix(a, b, 0.5 * (p[0] * d[0] + p[1] * d[1]) + 0.5)
        }
        Fill::Radial { inner, outer } => mix(inner, outer, (p[0] * p[0] + p[1] * p[1]).sqrt()),
    }
}

/// Colours a coverage map with a fill into an RGBA image (transparent where uncovered).
fn paint(coverage: &[f32], size: u32, fill: &Fill, half_extent: f32) -> RgbaImage {
    let c = size as f32 / 2.0;
    RgbaImage::from_fn(size, size, |x, y| {
        let a = coverage[(y * size + x) as usize].clamp(0.0, 1.0);
        if a <= 0.0 {
            return Rgba([0, 0, 0, 0]);
        }
        let p = [
            (x as f32 + 0.5 - c) / half_extent,
            (y as f32 + 0.5 - c) / half_extent,
        ];
        let [r, g, b] = fill_at(fill, p);
        Rgba([r, g, b, (a * 255.0).round() as u8])
    })
}

fn glyph_picture(
    font: &LoadedFont,
    ch: char,
    fill: Fill,
    config: &DatasetConfig,
) -> Option<RgbaImage> {
    let size = config.image_size;
    let target = config.fill_fraction * size as f32;
    let id = font.font.glyph_id(ch);
    // Measure at a reference scale, then scale so the larger side of the ink fits the target.
    const REFERENCE_PX: f32 = 100.0;
    let probe = font
        .font
        .outline_glyph(id.with_scale(PxScale::from(REFERENCE_PX)))?;
    let b = probe.px_bounds();
    let extent = b.width().max(b.height());
    if extent <= 0.0 {
        return None;
    }
    let scale = REFERENCE_PX * target / extent;
    let glyph = font
        .font
        .outline_glyph(id.with_scale(PxScale::from(scale)))?;
    let b = glyph.px_bounds();
    let ox = ((size as f32 - b.width()) / 2.0).round() as i64;
    let oy = ((size as f32 - b.height()) / 2.0).round() as i64;
    let mut coverage = vec![0.0f32; (size * size) as usize];
    glyph.draw(|x, y, c| {
        let (px, py) = (x as i64 + ox, y as i64 + oy);
        if px >= 0 && py >= 0 && px < size as i64 && py < size as i64 {
            coverage[(py as u32 * size + px as u32) as usize] = c;
        }
    });
    Some(paint(&coverage, size, &fill, target / 2.0))
}

fn emoji_picture(font: &LoadedFont, ch: char, config: &DatasetConfig) -> Option<RgbaImage> {
    let size = config.image_size;
    let img = font
        .font
        .glyph_raster_image2(font.font.glyph_id(ch), u16::MAX)?;
    let decoded = image::load_from_memory_with_format(img.data, image::ImageFormat::Png)
        .ok()?
        .to_rgba8();
    // Crop to the visible pixels so the foreground, not the bitmap's padding, fills the target.
    let (w, h) = decoded.dimensions();
    let (mut x0, mut y0, mut x1, mut y1) = (w, h, 0, 0);
    for (x, y, p) in decoded.enumerate_pixels() {
        if p[3] > 0 {
            (x0, y0, x1, y1) = (x0.min(x), y0.min(y), x1.max(x + 1), y1.max(y + 1));
        }
    }
    if x1 <= x0 || y1 <= y0 {
        return None;
    }
    let cropped = imageops::crop_imm(&decoded, x0, y0, x1 - x0, y1 - y0).to_image();
    let target = config.fill_fraction * size as f32;
    let s = target / (x1 - x0).max(y1 - y0) as f32;
    let nw = (((x1 - x0) as f32 * s).round() as u32).clamp(1, size);
    let nh = (((y1 - y0) as f32 * s).round() as u32).clamp(1, size);
    // Resample premultiplied, or transparent black pixels darken the rim.
    let premul: ImageBuffer<Rgba<f32>, Vec<f32>> =
        ImageBuffer::from_fn(cropped.width(), cropped.height(), |x, y| {
            let p = cropped.get_pixel(x, y).0.map(|v| v as f32 / 255.0);
            Rgba([p[0] * p[3], p[1] * p[3], p[2] * p[3], p[3]])
        });
    let resized = imageops::resize(&premul, nw, nh, imageops::FilterType::CatmullRom);
    let mut out = RgbaImage::new(size, size);
    let (ox, oy) = ((size - nw) / 2, (size - nh) / 2);
    for (x, y, p) in resized.enumerate_pixels() {
        let a = p[3].clamp(0.0, 1.0);
        if a <= 0.0 {
            continue;
        }
        let un = |v: f32| ((v / a).clamp(0.0, 1.0) * 255.0).round() as u8;
        out.put_pixel(
            x + ox,
            y + oy,
            Rgba([un(p[0]), un(p[1]), un(p[2]), (a * 255.0).round() as u8]),
        );
    }
    Some(out)
}

/// Vertices of a shape's outline in the unit disk, before rotation; `None` for round shapes.
fn shape_polygon(shape: &Shape) -> Option<Vec<[f32; 2]>> {
    use std::f32::consts::TAU;
    match *shape {
        Shape::Disk | Shape::Ring { .. } => None,
        Shape::Polygon { sides } => Some(
            (0..sides)
                .map(|k| {
                    let t = TAU * k as f32 / sides as f32;
                    [t.sin(), -t.cos()]
                })
                .collect(),
        ),
        Shape::Star {
            points,
            inner_ratio,
        } => Some(
            (0..2 * points)
                .map(|k| {
                    let t = TAU * k as f32 / (2 * points) as f32;
                    let r = if k % 2 == 0 { 1.0 } else { inner_ratio };
                    [r * t.sin(), -r * t.cos()]
                })
                .collect(),
        ),
    }
}

/// Even–odd point-in-polygon test.
fn inside_polygon(poly: &[[f32; 2]], p: [f32; 2]) -> bool {
    let mut inside = false;
    let mut j = poly.len() - 1;
    for i in 0..poly.len() {
        let (a, b) = (poly[i], poly[j]);
        if (a[1] > p[1]) != (b[1] > p[1])
            && p[0] < (b[0] - a[0]) * (p[1] - a[1]) / (b[1] - a[1]) + a[0]
        {
            inside = !inside;
        }
        j = i;
    }
    inside
}

fn shape_picture(
    shape: &Shape,
    rotation_deg: f32,
    fill: Fill,
    config: &DatasetConfig,
) -> RgbaImage {
    let size = config.image_size;
    let radius = config.fill_fraction * size as f32 / 2.0;
    let centre = size as f32 / 2.0;
    let (sin, cos) = rotation_deg.to_radians().sin_cos();
    let poly = shape_polygon(shape);
    let ss = config.supersample;
    let inside = |q: [f32; 2]| -> bool {
        let r2 = q[0] * q[0] + q[1] * q[1];
        match (shape, &poly) {
            (Shape::Disk, _) => r2 <= 1.0,
            (Shape::Ring { inner_ratio }, _) => r2 <= 1.0 && r2 >= inner_ratio * inner_ratio,
            (_, Some(poly)) => inside_polygon(poly, q),
            (_, None) => false,
        }
    };
    let coverage: Vec<f32> = (0..size * size)
        .into_par_iter()
        .map(|i| {
            let (x, y) = ((i % size) as f32, (i / size) as f32);
            let mut hits = 0u32;
            for sy in 0..ss {
                for sx in 0..ss {
                    let px = x + (sx as f32 + 0.5) / ss as f32 - centre;
                    let py = y + (sy as f32 + 0.5) / ss as f32 - centre;
                    // Into the shape's frame: rotate back and scale to the unit disk.
                    let q = [
                        (cos * px + sin * py) / radius,
                        (-sin * px + cos * py) / radius,
                    ];
                    hits += inside(q) as u32;
                }
            }
            hits as f32 / (ss * ss) as f32
        })
        .collect();
    paint(&coverage, size, &fill, radius)
}

fn random_shape(rng: &mut ChaCha8Rng) -> Shape {
    match rng.random_range(0..4u32) {
        0 => Shape::Disk,
        1 => Shape::Ring {
            inner_ratio: rng.random_range(0.4f32..0.7),
        },
        2 => Shape::Star {
            points: rng.random_range(5..=8u32),
            inner_ratio: rng.random_range(0.4f32..0.6),
        },
        _ => Shape::Polygon {
            sides: rng.random_range(3..=8u32),
        },
    }
}

fn file_name(path: &str) -> String {
    Path::new(path)
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_else(|| path.to_string())
}

/// Draws one picture of a category.
fn draw(
    category: Category,
    sources: &Sources,
    config: &DatasetConfig,
    rng: &mut ChaCha8Rng,
) -> Option<(RgbaImage, Source)> {
    let pick_char = |font: &LoadedFont, set: &str, rng: &mut ChaCha8Rng| -> char {
        let chars: Vec<char> = font
            .chars
            .iter()
            .copied()
            .filter(|c| set.contains(*c))
            .collect();
        chars[rng.random_range(0..chars.len())]
    };
    let glyph = |font: &LoadedFont, set: &str, rng: &mut ChaCha8Rng| {
        let ch = pick_char(font, set, rng);
        let fill = random_fill(rng);
        let img = glyph_picture(font, ch, fill, config)?;
        Some((
            img,
            Source::Glyph {
                font: file_name(&font.path),
                face_index: font.face_index,
                character: ch.to_string(),
                codepoint: format!("U+{:04X}", ch as u32),
                fill,
            },
        ))
    };
    match category {
        Category::Latin => glyph(sources.latin.as_ref()?, LATIN, rng),
        Category::Digit => glyph(sources.latin.as_ref()?, DIGITS, rng),
        Category::Cjk => glyph(sources.cjk.as_ref()?, CJK, rng),
        Category::Emoji => {
            let font = sources.emoji.as_ref()?;
            let ch = font.chars[rng.random_range(0..font.chars.len())];
            let img = emoji_picture(font, ch, config)?;
            Some((
                img,
                Source::Emoji {
                    font: file_name(&font.path),
                    character: ch.to_string(),
                    codepoint: format!("U+{:04X}", ch as u32),
                },
            ))
        }
        Category::Shape => {
            let shape = random_shape(rng);
            let rotation_deg = rng.random_range(0.0f32..360.0);
            let fill = random_fill(rng);
            Some((
                shape_picture(&shape, rotation_deg, fill, config),
                Source::Shape {
                    shape,
                    rotation_deg,
                    fill,
                },
            ))
        }
    }
}

/// Foreground width in pixels: the span of columns holding a pixel with alpha above one half.
pub fn foreground_width(img: &RgbaImage) -> u32 {
    let mut lo = u32::MAX;
    let mut hi = 0;
    for (x, _, p) in img.enumerate_pixels() {
        if p[3] > 127 {
            lo = lo.min(x);
            hi = hi.max(x + 1);
        }
    }
    hi.saturating_sub(lo)
}

/// Reads a picture of the set (any format the image crate reads) as RGBA; errors name the file.
pub fn load_picture(path: &Path) -> Result<RgbaImage, DatasetError> {
    let img = image::open(path).map_err(|e| io_err(path, format!("cannot decode: {e}")))?;
    Ok(img.to_rgba8())
}

fn encode_png(img: &RgbaImage, path: &Path) -> Result<(), DatasetError> {
    let mut bytes = Vec::new();
    img.write_to(
        &mut std::io::Cursor::new(&mut bytes),
        image::ImageFormat::Png,
    )
    .map_err(|e| io_err(path, format!("cannot encode PNG: {e}")))?;
    scenes::atomic::write_bytes(path, &bytes).map_err(|e| io_err(path, e))
}

/// Folder of the images inside the output folder.
pub const IMAGE_DIR: &str = "images";

/// Writes `count` pairs into `out_dir` with the default config, and `manifest.json` /
/// `manifest.csv`. Missing default fonts skip their categories with a warning in
/// [`Manifest::warnings`].
pub fn generate(out_dir: &Path, count: usize, seed: u64) -> Result<Manifest, DatasetError> {
    generate_with(out_dir, count, seed, &DatasetConfig::default(), false)
}

/// [`generate`] with a config; `progress` shows a progress bar on stderr.
pub fn generate_with(
    out_dir: &Path,
    count: usize,
    seed: u64,
    config: &DatasetConfig,
    progress: bool,
) -> Result<Manifest, DatasetError> {
    config.validate()?;
    if count == 0 {
        return Err(DatasetError::Config("count must be at least 1".into()));
    }
    if out_dir.is_file() {
        return Err(io_err(out_dir, "exists and is a file, not a folder"));
    }
    let sources = Sources::load(config)?;
    let categories = sources.available(config);
    if categories.is_empty() {
        return Err(DatasetError::Config(format!(
            "no category has a source: {}",
            sources.warnings.join("; ")
        )));
    }
    std::fs::create_dir_all(out_dir.join(IMAGE_DIR)).map_err(|e| io_err(out_dir, e))?;
    let bar = if progress {
        let b = ProgressBar::new(count as u64);
        b.set_style(
            ProgressStyle::with_template("dataset {bar:40} {pos}/{len} pairs, eta {eta}")
                .unwrap_or_else(|_| ProgressStyle::default_bar()),
        );
        b
    } else {
        ProgressBar::hidden()
    };
    let pairs: Result<Vec<PairEntry>, DatasetError> = (0..count)
        .into_par_iter()
        .map(|i| {
            let category = categories[i % categories.len()];
            let pseed = pair_seed(seed, i);
            let mut rng = ChaCha8Rng::seed_from_u64(pseed);
            let id = format!("{i:04}-{}", category.name());
            let limit = config.width_ratio_limit;
            for _ in 0..config.max_attempts {
                let Some((front, front_source)) = draw(category, &sources, config, &mut rng) else {
                    continue;
                };
                let Some((mirror, mirror_source)) = draw(category, &sources, config, &mut rng)
                else {
                    continue;
                };
                let (wf, wm) = (foreground_width(&front), foreground_width(&mirror));
                if wf == 0 || wm == 0 || wf.max(wm) as f32 > limit * wf.min(wm) as f32 {
                    continue;
                }
                let front_rel = format!("{IMAGE_DIR}/{id}_front.png");
                let mirror_rel = format!("{IMAGE_DIR}/{id}_mirror.png");
                encode_png(&front, &out_dir.join(&front_rel))?;
                encode_png(&mirror, &out_dir.join(&mirror_rel))?;
                bar.inc(1);
                return Ok(PairEntry {
                    id,
                    category,
                    front: front_rel,
                    mirror: mirror_rel,
                    front_source,
                    mirror_source,
                    seed: pseed,
                    front_width_px: wf,
                    mirror_width_px: wm,
                });
            }
            Err(DatasetError::WidthLimit {
                id,
                limit,
                attempts: config.max_attempts,
            })
        })
        .collect();
    bar.finish_and_clear();
    let manifest = Manifest {
        format: MANIFEST_FORMAT,
        generator: format!("mia dataset {}", env!("CARGO_PKG_VERSION")),
        seed,
        count,
        config: config.clone(),
        sources: sources.status.clone(),
        warnings: sources.warnings.clone(),
        pairs: pairs?,
    };
    let json_path = out_dir.join("manifest.json");
    let json = serde_json::to_string_pretty(&manifest).map_err(|e| io_err(&json_path, e))?;
    scenes::atomic::write_bytes(&json_path, json.as_bytes()).map_err(|e| io_err(&json_path, e))?;
    let csv_path = out_dir.join("manifest.csv");
    scenes::atomic::write_bytes(&csv_path, manifest.to_csv().as_bytes())
        .map_err(|e| io_err(&csv_path, e))?;
    Ok(manifest)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn installed(path: &str) -> bool {
        Path::new(path).exists()
    }

    #[test]
    fn shapes_cover_their_analytic_area() {
        let config = DatasetConfig {
            image_size: 128,
            ..DatasetConfig::default()
        };
        let fill = Fill::Solid {
            colour: [200, 10, 10],
        };
        let r = config.fill_fraction * 128.0 / 2.0;
        let area = |img: &RgbaImage| -> f32 { img.pixels().map(|p| p[3] as f32 / 255.0).sum() };
        let disk = shape_picture(&Shape::Disk, 0.0, fill, &config);
        let expect = std::f32::consts::PI * r * r;
        assert!((area(&disk) - expect).abs() / expect < 0.01);
        let ring = shape_picture(&Shape::Ring { inner_ratio: 0.5 }, 0.0, fill, &config);
        assert!((area(&ring) - 0.75 * expect).abs() / expect < 0.01);
        // A square (4-gon) inscribed in the circle has area 2 r².
        let square = shape_picture(&Shape::Polygon { sides: 4 }, 45.0, fill, &config);
        assert!((area(&square) - 2.0 * r * r).abs() / (2.0 * r * r) < 0.01);
        // Axis-aligned after a 45° turn: its width is r√2.
        let w = foreground_width(&square) as f32;
        assert!((w - r * 2f32.sqrt()).abs() <= 2.0, "{w}");
        assert_eq!(*disk.get_pixel(0, 0), Rgba([0, 0, 0, 0]));
    }

    #[test]
    fn fills_hit_their_colours() {
        let (a, b) = ([255, 0, 0], [0, 0, 255]);
        let lin = Fill::Linear {
            a,
            b,
            angle_deg: 0.0,
        };
        assert_eq!(fill_at(&lin, [-1.0, 0.0]), a);
        assert_eq!(fill_at(&lin, [1.0, 0.0]), b);
        assert_eq!(fill_at(&lin, [0.0, 0.7]), [128, 0, 128]);
        let two = Fill::TwoTone {
            a,
            b,
            angle_deg: 90.0,
        };
        assert_eq!(fill_at(&two, [0.0, -0.5]), a);
        assert_eq!(fill_at(&two, [0.0, 0.5]), b);
        assert_eq!(hsv_to_rgb(120.0, 1.0, 1.0), [0, 255, 0]);
    }

    #[test]
    fn pair_seeds_differ() {
        let s: std::collections::BTreeSet<u64> = (0..1000).map(|i| pair_seed(3, i)).collect();
        assert_eq!(s.len(), 1000);
        assert_ne!(pair_seed(3, 0), pair_seed(4, 0));
    }

    #[test]
    fn set_is_deterministic_complete_and_within_the_width_limit() {
        let a = tempfile::tempdir().unwrap();
        let b = tempfile::tempdir().unwrap();
        let config = DatasetConfig {
            image_size: 128,
            ..DatasetConfig::default()
        };
        let m = generate_with(a.path(), 10, 42, &config, false).unwrap();
        let m2 = generate_with(b.path(), 10, 42, &config, false).unwrap();
        assert_eq!(m, m2);
        assert_eq!(m.pairs.len(), 10);
        for p in &m.pairs {
            for rel in [&p.front, &p.mirror] {
                let bytes_a = std::fs::read(a.path().join(rel)).unwrap();
                assert_eq!(bytes_a, std::fs::read(b.path().join(rel)).unwrap(), "{rel}");
                let img = image::load_from_memory(&bytes_a).unwrap().to_rgba8();
                assert_eq!(img.dimensions(), (128, 128));
                assert!(foreground_width(&img) > 0);
                // Transparent background at the corners.
                assert_eq!(img.get_pixel(0, 0)[3], 0, "{rel}");
            }
            let (lo, hi) = (
                p.front_width_px.min(p.mirror_width_px) as f32,
                p.front_width_px.max(p.mirror_width_px) as f32,
            );
            assert!(hi <= 1.5 * lo, "{}: {lo} vs {hi}", p.id);
        }
        let expected: Vec<(Category, &str)> = vec![
            (Category::Latin, DEBIAN_LATIN_FONT),
            (Category::Digit, DEBIAN_LATIN_FONT),
            (Category::Cjk, DEBIAN_CJK_FONT),
            (Category::Emoji, DEBIAN_EMOJI_FONT),
        ];
        for (cat, font) in expected {
            let present = m.pairs.iter().any(|p| p.category == cat);
            if std::env::var_os("MIA_FONT_LATIN").is_none()
                && std::env::var_os("MIA_FONT_CJK").is_none()
                && std::env::var_os("MIA_FONT_EMOJI").is_none()
            {
                assert_eq!(present, installed(font), "{cat:?} with {font}");
                if !installed(font) {
                    assert!(
                        m.warnings.iter().any(|w| w.contains(font)),
                        "{:?}",
                        m.warnings
                    );
                }
            }
        }
        assert!(m.pairs.iter().any(|p| p.category == Category::Shape));
        let loaded = Manifest::load(&a.path().join("manifest.json")).unwrap();
        assert_eq!(loaded.pairs.len(), 10);
        let csv = std::fs::read_to_string(a.path().join("manifest.csv")).unwrap();
        assert_eq!(csv.lines().count(), 11);
        // A smaller set with the same seed is a prefix of the larger one.
        let c = tempfile::tempdir().unwrap();
        let small = generate_with(c.path(), 3, 42, &config, false).unwrap();
        assert_eq!(small.pairs[..], m.pairs[..3]);
    }

    #[test]
    fn missing_default_font_is_a_warning_and_named_font_an_error() {
        let dir = tempfile::tempdir().unwrap();
        let config = DatasetConfig {
            image_size: 64,
            categories: vec![Category::Cjk, Category::Shape],
            fonts: FontPaths {
                cjk: Some(dir.path().join("nope.ttc")),
                ..FontPaths::default()
            },
            ..DatasetConfig::default()
        };
        let err = generate_with(&dir.path().join("out"), 2, 0, &config, false).unwrap_err();
        assert!(err.to_string().contains("nope.ttc"), "{err}");
        let not_font = dir.path().join("bad.ttf");
        std::fs::write(&not_font, b"not a font").unwrap();
        let config = DatasetConfig {
            fonts: FontPaths {
                cjk: Some(not_font),
                ..FontPaths::default()
            },
            ..config
        };
        let err = generate_with(&dir.path().join("out"), 2, 0, &config, false).unwrap_err();
        assert!(err.to_string().contains("bad.ttf") && err.to_string().contains("not a font"));
        // An unset default that is absent (simulated via a config with only shapes) works.
        let only_shapes = DatasetConfig {
            image_size: 64,
            categories: vec![Category::Shape],
            ..DatasetConfig::default()
        };
        let m = generate_with(&dir.path().join("shapes"), 2, 0, &only_shapes, false).unwrap();
        assert!(m.pairs.iter().all(|p| p.category == Category::Shape));
    }

    #[test]
    fn absent_default_font_gives_a_warning_naming_it_and_its_package() {
        let mut warnings = Vec::new();
        let path = Path::new("/nonexistent/fonts/Missing.ttf");
        let font = load_font(
            path,
            0,
            false,
            "cjk category",
            "fonts-wqy-zenhei",
            outline_chars(CJK),
            &mut warnings,
        )
        .unwrap();
        assert!(font.is_none());
        assert_eq!(warnings.len(), 1);
        assert!(
            warnings[0].contains("Missing.ttf") && warnings[0].contains("fonts-wqy-zenhei"),
            "{warnings:?}"
        );
    }

    #[test]
    fn bad_config_is_refused() {
        let dir = tempfile::tempdir().unwrap();
        let config = DatasetConfig {
            width_ratio_limit: 0.5,
            ..DatasetConfig::default()
        };
        let err = generate_with(dir.path(), 1, 0, &config, false).unwrap_err();
        assert!(err.to_string().contains("width_ratio_limit"), "{err}");
        let err = generate(dir.path(), 0, 0).unwrap_err();
        assert!(err.to_string().contains("count"), "{err}");
        let toml_path = dir.path().join("d.toml");
        std::fs::write(&toml_path, "image_size = 64\nbogus = 1\n").unwrap();
        let err = DatasetConfig::load(&toml_path).unwrap_err().to_string();
        assert!(err.contains("d.toml") && err.contains("bogus"), "{err}");
    }
}
