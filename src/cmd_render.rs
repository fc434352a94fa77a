//! `mia render`: physically based verification renders of a mesh in a scene.

use crate::GlobalArgs;
use anyhow::{bail, Context, Result};
use clap::Args;
use pathtracer::{MirrorCoating, RenderSettings};
use scenes::{sample_angles, Scene, ViewKind};
use std::path::PathBuf;

#[derive(Args, Debug)]
pub struct RenderArgs {
    /// Mesh to render: PLY (ASCII or binary, vertex colours as uchar or float) or OBJ
    /// (with the `v x y z r g b` colour form), in scene coordinates (metres); or a print file
    /// from `mia export` (3MF, PLY, OBJ), placed back by the frame it records.
    pub mesh: PathBuf,
    /// Scene file (TOML; default: scenes/desk_mirror.toml, or the built-in copy of it when
    /// that file is not in the working directory).
    #[arg(long)]
    pub scene: Option<PathBuf>,
    /// Output folder for angleNN_VIEW.exr/.png and render.json.
    #[arg(long)]
    pub out: PathBuf,
    /// Number of sampled viewer angles (default: the scene's `viewer.angles`).
    #[arg(long, value_name = "K")]
    pub angles: Option<usize>,
    /// Samples per pixel (default: the scene's `render.spp`).
    #[arg(long, value_name = "N")]
    pub spp: Option<u32>,
    /// Image size, `W` (square) or `WxH` (default: the scene's `viewer.image_size`).
    #[arg(long, value_name = "W[xH]")]
    pub size: Option<String>,
    /// Comma-separated views per angle, from direct, mirror, hero.
    #[arg(long, default_value = "direct,mirror,hero")]
    pub views: String,
    /// Seed of the angle sampling and of every random choice (default: `render.seed`).
    #[arg(long)]
    pub seed: Option<u64>,
    /// Longest path in segments, the camera ray counting as the first (Mitsuba 3's meaning;
    /// default: the scene's `render.max_depth`).
    #[arg(long, value_name = "D")]
    pub max_depth: Option<u32>,
    /// Scale and centre the mesh into the scene's design volume (for foreign meshes).
    #[arg(long)]
    pub fit: bool,
    /// Mirror coating: constant (the scene's reflectance), silver or aluminium (that
    /// reflectance times the metal's Fresnel reflectance).
    #[arg(long, default_value = "constant")]
    pub coating: String,
}

fn parse_size(s: &str) -> Result<[u32; 2]> {
    let parts: Vec<&str> = s.split(['x', 'X']).collect();
    let num = |p: &str| {
        p.trim()
            .parse::<u32>()
            .ok()
            .filter(|&v| (1..=16384).contains(&v))
            .with_context(|| format!("--size `{s}`: `{p}` is not a size in 1..=16384 pixels"))
    };
    match parts.as_slice() {
        [w] => {
            let w = num(w)?;
            Ok([w, w])
        }
        [w, h] => Ok([num(w)?, num(h)?]),
        _ => bail!("--size `{s}`: expected W or WxH, for example 256 or 320x240"),
    }
}

fn parse_views(s: &str) -> Result<Vec<ViewKind>> {
    let mut views = Vec::new();
    for part in s.split(',').filter(|p| !p.trim().is_empty()) {
        let v = ViewKind::parse(part).with_context(|| {
            format!(
                "--views: unknown view `{}` (use direct, mirror, hero)",
                part.trim()
            )
        })?;
        if !views.contains(&v) {
            views.push(v);
        }
    }
    if views.is_empty() {
        bail!("--views: at least one of direct, mirror, hero is needed");
    }
    Ok(views)
}

fn parse_coating(s: &str) -> Result<MirrorCoating> {
    Ok(match s.trim() {
        "constant" => MirrorCoating::Constant,
        "silver" => MirrorCoating::Silver,
        "aluminium" | "aluminum" => MirrorCoating::Aluminium,
        other => bail!("--coating: unknown coating `{other}` (use constant, silver, aluminium)"),
    })
}

pub fn run(global: &GlobalArgs, args: &RenderArgs) -> Result<()> {
    let scene = match &args.scene {
        Some(p) => Scene::load(p)?,
        None => pipeline::demo::default_scene()?,
    };
    let mut settings = RenderSettings::from_scene(&scene);
    if let Some(spp) = args.spp {
        anyhow::ensure!(spp >= 1, "--spp must be at least 1");
        settings.spp = spp;
    }
    if let Some(d) = args.max_depth {
        anyhow::ensure!(d >= 1, "--max-depth must be at least 1");
        settings.max_depth = d;
    }
    if let Some(seed) = args.seed {
        settings.seed = seed;
    }
    if let Some(size) = &args.size {
        settings.size = Some(parse_size(size)?);
    }
    settings.views = parse_views(&args.views)?;
    settings.fit = args.fit;
    settings.mirror_coating = parse_coating(&args.coating)?;
    let k = args.angles.unwrap_or(scene.viewer.angles);
    anyhow::ensure!(k >= 1, "--angles must be at least 1");
    let mesh = scenes::read_scene_mesh(&args.mesh, scene.object.extent, args.fit)?;
    let angles = sample_angles(&scene.viewer, k, settings.seed);
    let summary = pathtracer::render_scene_with_source(
        &scene,
        &mesh,
        Some(&args.mesh),
        &angles,
        &settings.views.clone(),
        &settings,
        &args.out,
        !global.quiet,
    )?;
    for w in &summary.warnings {
        eprintln!("warning: {}: {w}", args.mesh.display());
    }
    if !global.quiet {
        println!(
            "rendered {} views ({} angles × {}) of {} ({} triangles) at {} spp in {:.1} s: \
             {:.2} M samples/s on {} threads; exposure {:+.2} stops{}",
            summary.outputs.len(),
            angles.len(),
            settings.views.len(),
            args.mesh.display(),
            mesh.triangle_count(),
            settings.spp,
            summary.render_seconds,
            summary.samples_per_second / 1e6,
            summary.threads,
            summary.exposure,
            if summary.exposure_automatic {
                " (automatic)"
            } else {
                ""
            }
        );
        println!(
            "wrote {} and the EXR/PNG files beside it",
            summary.render_json.display()
        );
    }
    Ok(())
}
