//! `mia verify`: path-trace any mesh in the scene and judge the illusion per view and angle.

use crate::GlobalArgs;
use anyhow::{Context, Result};
use clap::Args;
use std::path::PathBuf;

#[derive(clap::ValueEnum, Clone, Copy, Debug, PartialEq, Eq)]
pub enum SamplingArg {
    Adaptive,
    Fixed,
}

#[derive(Args, Debug)]
pub struct VerifyArgs {
    /// Mesh to verify (PLY or OBJ, with vertex colours), in scene coordinates; any tool's; or
    /// a print file from `mia export` (3MF with colours or filaments, PLY, OBJ), placed back
    /// by the frame it records, so what will be printed is what is verified.
    pub mesh: PathBuf,
    /// Target seen directly.
    #[arg(long)]
    pub front: PathBuf,
    /// Target as seen in the mirror.
    #[arg(long)]
    pub mirror: PathBuf,
    /// Scene file (default: scenes/desk_mirror.toml, or the built-in copy of it).
    #[arg(long)]
    pub scene: Option<PathBuf>,
    /// Output folder for renders, metrics.json and verify.json.
    #[arg(long, default_value = "verify-out")]
    pub out: PathBuf,
    /// Sampled viewer angles (default: the scene's `viewer.angles`).
    #[arg(long, value_name = "K")]
    pub angles: Option<usize>,
    /// Samples per pixel: with adaptive sampling the most a pixel takes (default 32).
    #[arg(long, default_value_t = 32)]
    pub spp: u32,
    /// adaptive (default): the metrics' tags and albedo from camera rays until each pixel's
    /// samples agree, the pictures path traced to --noise-target; fixed: --spp path samples
    /// in every pixel for everything (the old, slower way).
    #[arg(long, value_enum, default_value_t = SamplingArg::Adaptive)]
    pub sampling: SamplingArg,
    /// Relative standard error of a direct or mirror picture pixel's luminance at which
    /// adaptive sampling stops (default 0.5; their metrics do not depend on it).
    #[arg(long, value_name = "E")]
    pub noise_target: Option<f32>,
    /// The same for the hero pictures (object and mirror together), which people look at
    /// (default 0.1).
    #[arg(long, value_name = "E")]
    pub hero_noise_target: Option<f32>,
    /// Square render size in pixels (default: the scene's image size).
    #[arg(long, value_name = "W")]
    pub size: Option<u32>,
    /// Seed of the angle sampling and the renders (default: the scene's `render.seed`).
    #[arg(long)]
    pub seed: Option<u64>,
    /// Scale and centre a foreign mesh into the design volume first.
    #[arg(long)]
    pub fit: bool,
    /// SS below which a view fails the verification.
    #[arg(long, default_value_t = 0.75)]
    pub min_ss: f64,
    /// Printer kind of the print checks: fdm (default), powder or jet.
    #[arg(long, default_value = "fdm", value_name = "KIND")]
    pub printer: String,
    /// Nozzle diameter of the wall check, mm (FDM).
    #[arg(long, default_value_t = 0.4, value_name = "MM")]
    pub nozzle: f64,
    /// Print verify.json instead of the verdicts.
    #[arg(long)]
    pub json: bool,
}

pub fn run(global: &GlobalArgs, args: &VerifyArgs) -> Result<()> {
    let scene = match &args.scene {
        Some(p) => scenes::Scene::load(p)?,
        None => pipeline::demo::default_scene()?,
    };
    for p in [&args.front, &args.mirror, &args.mesh] {
        anyhow::ensure!(p.exists(), "{}: no such file", p.display());
    }
    let verdict = pipeline::verify::VerdictConfig {
        poor_ss: args.min_ss,
        ..Default::default()
    };
    let sampling = match args.sampling {
        SamplingArg::Fixed => {
            anyhow::ensure!(
                args.noise_target.is_none() && args.hero_noise_target.is_none(),
                "--noise-target and --hero-noise-target need --sampling adaptive"
            );
            pathtracer::Sampling::Fixed
        }
        SamplingArg::Adaptive => {
            let mut a = pipeline::verify::verify_adaptive();
            if let Some(e) = args.noise_target {
                anyhow::ensure!(
                    e.is_finite() && e > 0.0,
                    "--noise-target must be a positive number, not {e}"
                );
                a.noise_target = e;
            }
            if let Some(e) = args.hero_noise_target {
                anyhow::ensure!(
                    e.is_finite() && e > 0.0,
                    "--hero-noise-target must be a positive number, not {e}"
                );
                a.hero_noise_target = Some(e);
            }
            pathtracer::Sampling::Adaptive(a)
        }
    };
    let print = export::StandConfig {
        printer: export::PrinterKind::parse(&args.printer).with_context(|| {
            format!("--printer `{}`: expected fdm, powder or jet", args.printer)
        })?,
        nozzle_mm: args.nozzle,
        ..Default::default()
    };
    anyhow::ensure!(
        args.nozzle > 0.0 && args.nozzle.is_finite(),
        "--nozzle must be a positive number of millimetres"
    );
    let opts = pipeline::verify::VerifyOptions {
        sampling,
        print,
        angles: args.angles.unwrap_or(scene.viewer.angles),
        spp: args.spp,
        size: args.size.map(|s| [s, s]),
        seed: args.seed.unwrap_or(scene.render.seed),
        fit: args.fit,
        out_dir: args.out.clone(),
        verdict,
        progress: !global.quiet,
        scene,
    };
    anyhow::ensure!(opts.angles >= 1, "--angles must be at least 1");
    let opts_angles = opts.angles;
    let report = pipeline::verify::verify(&args.mesh, &args.front, &args.mirror, &opts)?;
    for w in &report.warnings {
        eprintln!("warning: {w}");
    }
    if args.json {
        println!("{}", serde_json::to_string_pretty(&report)?);
    } else if !global.quiet {
        for v in &report.verdicts {
            println!("{}", v.message);
        }
        print!("{}", report.evaluation.table());
        let n = &report.nominal;
        println!(
            "SS at the nominal view (Θ = {:.1}°, φ = {:.1}°): {:.3} (direct {:.3}, mirror {:.3}); over the {} sampled angles: {:.3}",
            n.elevation_deg,
            n.azimuth_deg,
            n.ss,
            n.ss_direct,
            n.ss_mirror,
            opts_angles,
            report.evaluation.ss
        );
        print_checks(&report.print);
        println!(
            "verdict: {} (renders and verify.json in {})",
            if report.pass { "PASS" } else { "FAIL" },
            args.out.display()
        );
    }
    anyhow::ensure!(
        report.pass,
        "the illusion fails at some sampled angles (SS below {})",
        args.min_ss
    );
    Ok(())
}

/// The print checks in a few lines.
fn print_checks(p: &pipeline::print_check::PrintCheck) {
    let st = &p.stand;
    let rest = p
        .table_clearance_mm
        .map_or("no table in the scene".to_string(), |c| {
            if c.abs() <= pipeline::print_check::REST_TOLERANCE_MM {
                "rests on the table".to_string()
            } else {
                format!("{c:.1} mm above the table")
            }
        });
    let foot = if st.base_flattened_mm > 0.0 {
        format!(
            " on a {:.1} mm flat foot (as `mia export` prints it)",
            st.base_flattened_mm
        )
    } else {
        String::new()
    };
    println!(
        "print: {} part(s), {}{foot} (centre of mass {:.1} mm inside the {:.0} mm² support, {:.1} mm required), {rest}; thinnest wall {:.2} mm (minimum {:.2}); overhang beyond {}° {:.0} mm² ({:.0}%)",
        st.parts,
        if st.stands { "stands" } else { "tips over" },
        st.tipping_margin_mm,
        st.support_area_mm2,
        export::StandConfig::default().tipping_margin_mm,
        st.thinnest_wall_mm,
        st.min_wall_mm,
        export::StandConfig::default().overhang_deg,
        st.overhang_area_mm2,
        100.0 * st.overhang_share
    );
    for f in &st.failures {
        println!("not printable: {f}");
    }
    for w in &st.warnings {
        println!("print warning: {w}");
    }
}
