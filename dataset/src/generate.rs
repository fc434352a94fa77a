//! Drawing the set: one ChaCha8 stream per pair, categories in rotation, pairs redrawn until
//! their widths are within the limit, written in parallel with the manifest.

use crate::config::{Category, DatasetConfig};
use crate::emoji::emoji_picture;
use crate::error::{io_err, DatasetError};
use crate::fill::random_fill;
use crate::fonts::{glyph_picture, LoadedFont, CJK, DIGITS, LATIN};
use crate::manifest::{Manifest, PairEntry, Source, MANIFEST_FORMAT};
use crate::picture::{encode_png, foreground_width};
use crate::shapes::{random_shape, shape_picture};
use crate::sources::Sources;
use image::RgbaImage;
use indicatif::{ProgressBar, ProgressStyle};
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rayon::prelude::*;
use std::path::Path;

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
    use crate::config::FontPaths;
    use crate::fonts::{DEBIAN_CJK_FONT, DEBIAN_EMOJI_FONT, DEBIAN_LATIN_FONT};

    fn installed(path: &str) -> bool {
        Path::new(path).exists()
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
