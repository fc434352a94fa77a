//! The sources of the categories a config asks for: the fonts found (or the warnings about
//! those missing) and the categories that can be drawn.

use crate::config::{Category, DatasetConfig};
use crate::emoji::emoji_chars;
use crate::error::DatasetError;
use crate::fonts::{
    load_font, outline_chars, resolve, LoadedFont, CJK, DEBIAN_CJK_FONT, DEBIAN_EMOJI_FONT,
    DEBIAN_LATIN_FONT, ENV_CJK_FONT, ENV_EMOJI_FONT, ENV_LATIN_FONT,
};
use crate::manifest::SourceStatus;

pub(crate) struct Sources {
    pub(crate) latin: Option<LoadedFont>,
    pub(crate) cjk: Option<LoadedFont>,
    pub(crate) emoji: Option<LoadedFont>,
    pub(crate) status: Vec<SourceStatus>,
    pub(crate) warnings: Vec<String>,
}

impl Sources {
    pub(crate) fn load(config: &DatasetConfig) -> Result<Sources, DatasetError> {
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

    pub(crate) fn available(&self, config: &DatasetConfig) -> Vec<Category> {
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
