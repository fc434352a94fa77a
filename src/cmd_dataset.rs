//! `mia dataset`: writes the Mirror-2D-like benchmark set of image pairs (the dataset crate).

use crate::GlobalArgs;
use anyhow::{Context, Result};
use clap::Args;
use dataset::DatasetConfig;
use std::path::PathBuf;

#[derive(Args, Debug)]
pub struct DatasetArgs {
    /// Output folder: images/, manifest.json and manifest.csv are written into it.
    #[arg(long, value_name = "DIR")]
    pub out: PathBuf,
    /// Number of image pairs.
    #[arg(long, value_name = "N", default_value_t = 100)]
    pub count: usize,
    /// Seed of the set (each pair's own seed is derived from it and recorded).
    #[arg(long, value_name = "S", default_value_t = 0)]
    pub seed: u64,
    /// Dataset config (TOML, every field of dataset::DatasetConfig; defaults apply).
    #[arg(long, value_name = "FILE")]
    pub config: Option<PathBuf>,
    /// Image width and height in pixels (overrides the config).
    #[arg(long, value_name = "PX")]
    pub size: Option<u32>,
    /// Font for Latin letters and digits (default: $MIA_FONT_LATIN, else DejaVu Sans Bold).
    #[arg(long, value_name = "FILE")]
    pub latin_font: Option<PathBuf>,
    /// Font for CJK characters (default: $MIA_FONT_CJK, else WenQuanYi Zen Hei).
    #[arg(long, value_name = "FILE")]
    pub cjk_font: Option<PathBuf>,
    /// Colour emoji font with PNG bitmaps (default: $MIA_FONT_EMOJI, else Noto Color Emoji).
    #[arg(long, value_name = "FILE")]
    pub emoji_font: Option<PathBuf>,
}

pub fn run(global: &GlobalArgs, args: &DatasetArgs) -> Result<()> {
    let mut config = match &args.config {
        Some(path) => DatasetConfig::load(path)?,
        None => DatasetConfig::default(),
    };
    if let Some(size) = args.size {
        config.image_size = size;
    }
    for (flag, slot) in [
        (&args.latin_font, &mut config.fonts.latin),
        (&args.cjk_font, &mut config.fonts.cjk),
        (&args.emoji_font, &mut config.fonts.emoji),
    ] {
        if flag.is_some() {
            slot.clone_from(flag);
        }
    }
    let manifest = dataset::generate_with(&args.out, args.count, args.seed, &config, !global.quiet)
        .with_context(|| format!("cannot write the dataset into {}", args.out.display()))?;
    for w in &manifest.warnings {
        eprintln!("warning: {w}");
    }
    if !global.quiet {
        let mut per: std::collections::BTreeMap<&str, usize> = Default::default();
        for p in &manifest.pairs {
            *per.entry(p.category.name()).or_default() += 1;
        }
        let counts: Vec<String> = per.iter().map(|(c, n)| format!("{c} {n}")).collect();
        println!(
            "{} pairs ({}) written to {} (seed {}); manifest: {}",
            manifest.pairs.len(),
            counts.join(", "),
            args.out.display(),
            args.seed,
            args.out.join("manifest.json").display()
        );
    }
    Ok(())
}
