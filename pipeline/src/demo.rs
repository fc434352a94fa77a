//! `mia demo`: the whole pipeline on the built-in pair with nothing but the binary — draw the
//! two targets, design on a small grid, path-trace a few angles, evaluate, and write a report.
//! It runs as a one-pair bench (config Full), so its output folder is a bench folder that
//! `mia report` and `mia eval` read like any other.

use crate::bench::{run_suite, BenchOptions};
use crate::suite::{PairSpec, Suite};
use anyhow::{Context, Result};
use scenes::Scene;
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};

/// The default scene, built into the binary so the demo needs no file.
pub const DEFAULT_SCENE_TOML: &str = include_str!("../../scenes/desk_mirror.toml");

/// Settings of the demo run, chosen to finish in a few minutes on two cores.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct DemoConfig {
    /// Design grid (default 64).
    pub grid: u32,
    /// Optimizer iterations (default: the optimizer's own default).
    pub iters: Option<u32>,
    /// Sampled viewer angles (default 3).
    pub angles: usize,
    /// Path-tracer samples per pixel (default 32).
    pub spp: u32,
    /// Path-traced image size (default 160).
    pub render_size: u32,
    /// Size of the drawn targets in pixels (default 256).
    pub target_size: u32,
    pub seed: u64,
}

impl Default for DemoConfig {
    fn default() -> Self {
        DemoConfig {
            grid: 64,
            iters: None,
            angles: 3,
            spp: 32,
            render_size: 160,
            target_size: 256,
            seed: 0,
        }
    }
}

#[derive(Debug, Clone)]
pub struct DemoOutput {
    pub out_dir: PathBuf,
    pub front: PathBuf,
    pub mirror: PathBuf,
    pub design_dir: PathBuf,
    pub render_dir: PathBuf,
    pub tables_md: Option<PathBuf>,
    pub record: metrics::BenchRecord,
    /// The print file (`DESIGN/print/design.3mf`: millimetres, z up, full colour), as
    /// `mia design` writes it.
    pub print: export::ExportSummary,
}

/// The default scene: `scenes/desk_mirror.toml` under `repo` when it exists, else the built-in
/// copy.
pub fn default_scene() -> Result<Scene> {
    let path = Path::new("scenes/desk_mirror.toml");
    if path.exists() {
        return Ok(Scene::load(path)?);
    }
    let mut scene = Scene::parse(DEFAULT_SCENE_TOML, Path::new("<built-in desk_mirror.toml>"))?;
    scene.name = Some("desk_mirror".into());
    Ok(scene)
}

/// Runs the demo into `out_dir` (which must be empty or not exist, unless `overwrite`).
pub fn run_demo(out_dir: &Path, config: &DemoConfig, progress: bool) -> Result<DemoOutput> {
    if out_dir.join("results.jsonl").exists() {
        std::fs::remove_file(out_dir.join("results.jsonl")).with_context(|| {
            format!(
                "{}: cannot replace the previous demo's results",
                out_dir.display()
            )
        })?;
    }
    let targets = out_dir.join("targets");
    std::fs::create_dir_all(&targets)
        .with_context(|| format!("{}: cannot create", targets.display()))?;
    let front = targets.join("front_sun.png");
    let mirror = targets.join("mirror_star.png");
    for (path, img) in [
        (&front, dataset::demo::sun(config.target_size)),
        (&mirror, dataset::demo::gradient_star(config.target_size)),
    ] {
        scenes::atomic::write_via_path(path, |tmp: &Path| -> Result<()> {
            img.save_with_format(tmp, image::ImageFormat::Png)?;
            Ok(())
        })?;
    }
    let scene = default_scene()?;
    let front_abs = std::fs::canonicalize(&front)?;
    let mirror_abs = std::fs::canonicalize(&mirror)?;
    let suite = Suite {
        name: Some("demo".into()),
        scene: PathBuf::from("desk_mirror.toml"),
        grid: config.grid,
        iters: config.iters,
        angles: config.angles,
        spp: config.spp,
        render_size: config.render_size,
        seed: config.seed,
        configs: vec!["Full".into()],
        hero: true,
        allow_parts: false,
        pairs: vec![PairSpec {
            id: "sun-star".into(),
            category: "shape".into(),
            front: front_abs,
            mirror: mirror_abs,
        }],
        dataset: None,
        source: out_dir.join("demo-suite"),
    };
    let problems = suite.validate();
    anyhow::ensure!(
        problems.is_empty(),
        "demo settings: {}",
        problems.join("; ")
    );
    let summary = run_suite(
        &suite,
        &scene,
        &BenchOptions {
            suite: PathBuf::from("<built-in demo>"),
            out_dir: out_dir.to_path_buf(),
            shard: None,
            resume: false,
            progress,
        },
    )?;
    let records = metrics::load_results(&summary.results)?;
    let record = records
        .into_iter()
        .next()
        .context("the demo produced no result")?;
    if let Some(e) = &record.error {
        anyhow::bail!("the demo failed: {e}");
    }
    let design_dir = out_dir.join(&record.design_dir);
    let print = write_print_file(&design_dir)?;
    Ok(DemoOutput {
        out_dir: out_dir.to_path_buf(),
        front,
        mirror,
        print,
        design_dir,
        render_dir: out_dir.join(&record.render_dir),
        tables_md: summary.tables_md,
        record,
    })
}

/// Writes the demo design's print file as `mia design` does (its verdict recorded in
/// design.json); a design that is not printable fails the demo.
fn write_print_file(design_dir: &Path) -> Result<export::ExportSummary> {
    let file = design_dir.join(export::DEFAULT_PRINT_FILE);
    match export::export_design(design_dir, &file, &export::ExportConfig::default()) {
        Ok(s) => {
            export::record_in_design_json(design_dir, &s, None)?;
            export::record_printability(design_dir, &[])?;
            Ok(s)
        }
        Err(export::ExportError::NotPrintable { failures, .. }) => {
            export::record_printability(design_dir, &failures)?;
            anyhow::bail!(
                "the demo's design is not printable:\n  {}",
                failures.join("\n  ")
            )
        }
        Err(e) => Err(e.into()),
    }
}
