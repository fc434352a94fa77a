//! Glyph pictures (`latin`, `digit`, `cjk`): font lookup (config, environment, Debian path),
//! loading with ab_glyph, and a glyph scaled to fill the canvas.

use crate::config::DatasetConfig;
use crate::error::DatasetError;
use crate::fill::{paint, Fill};
use ab_glyph::{Font, FontVec, PxScale};
use image::RgbaImage;
use std::path::{Path, PathBuf};

/// Debian paths of the fonts.
pub const DEBIAN_LATIN_FONT: &str = "/usr/share/fonts/truetype/dejavu/DejaVuSans-Bold.ttf";
pub const DEBIAN_CJK_FONT: &str = "/usr/share/fonts/truetype/wqy/wqy-zenhei.ttc";
pub const DEBIAN_EMOJI_FONT: &str = "/usr/share/fonts/truetype/noto/NotoColorEmoji.ttf";
/// Environment variables that override the font paths.
pub const ENV_LATIN_FONT: &str = "MIA_FONT_LATIN";
pub const ENV_CJK_FONT: &str = "MIA_FONT_CJK";
pub const ENV_EMOJI_FONT: &str = "MIA_FONT_EMOJI";

pub(crate) const LATIN: &str = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz";
pub(crate) const DIGITS: &str = "0123456789";
/// Common Han characters (simplified and traditional forms both occur in Zen Hei).
pub(crate) const CJK: &str =
    "山水火木金土日月人口手心中大小上下天地風雨雲花草竹石田米羊鳥魚馬牛犬虫貝車門\
                   雪電東西南北春夏秋冬光愛夢龍美和平福喜樂家國學書文字語食飛力王玉白黑青紅\
                   星海川林森空音島城寺橋道路雷氷酒茶犬猫";

/// A loaded font and the characters it can draw for a category.
pub(crate) struct LoadedFont {
    pub(crate) font: FontVec,
    /// File name as recorded in the manifest.
    pub(crate) path: String,
    pub(crate) face_index: u32,
    pub(crate) chars: Vec<char>,
}

/// Which path to use: the config's, else the environment's, else Debian's. `explicit` is true
/// when the user named the path (then a failure is an error, not a warning).
pub(crate) fn resolve(config: &Option<PathBuf>, env: &str, default: &str) -> (PathBuf, bool) {
    if let Some(p) = config {
        return (p.clone(), true);
    }
    match std::env::var_os(env) {
        Some(v) if !v.is_empty() => (PathBuf::from(v), true),
        _ => (PathBuf::from(default), false),
    }
}

pub(crate) fn load_font(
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

pub(crate) fn outline_chars(set: &'static str) -> impl Fn(&FontVec) -> Vec<char> {
    move |f: &FontVec| {
        set.chars()
            .filter(|&c| {
                let id = f.glyph_id(c);
                id.0 != 0 && f.outline(id).is_some()
            })
            .collect()
    }
}

pub(crate) fn glyph_picture(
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

#[cfg(test)]
mod tests {
    use super::*;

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
}
