//! `mia verify`: render any mesh (ours or another tool's) in the scene, measure it against the
//! two targets, and say per view and angle whether the illusion holds and, where it does not,
//! the likely reason from the scene's geometry checks.

use crate::eval::{evaluate, Evaluation};
use crate::nominal::{render_and_score_nominal_in, NominalScores};
use anyhow::Result;
use scenes::{check_scene, sample_angles, Scene, ViewKind};
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};

/// Thresholds of the verdict.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct VerdictConfig {
    /// SS at or above this is "good" (default 0.9).
    pub good_ss: f64,
    /// SS below this is "poor", and fails the verification (default 0.75).
    pub poor_ss: f64,
    /// NL above this is called out as stray geometry (default 0.1).
    pub noisy_nl: f64,
    /// CS above this is called out as wrong colours (default 0.1).
    pub wrong_cs: f64,
}

impl Default for VerdictConfig {
    fn default() -> Self {
        VerdictConfig {
            good_ss: 0.9,
            poor_ss: 0.75,
            noisy_nl: 0.1,
            wrong_cs: 0.1,
        }
    }
}

impl VerdictConfig {
    /// Every threshold must be a number in [0, 1] (the metrics' range; NaN compares false
    /// with everything, so it would pass any view). The first bad one, named.
    pub fn validate(&self) -> Result<()> {
        for (name, v) in [
            ("good_ss", self.good_ss),
            ("poor_ss (--min-ss)", self.poor_ss),
            ("noisy_nl", self.noisy_nl),
            ("wrong_cs", self.wrong_cs),
        ] {
            anyhow::ensure!(
                (0.0..=1.0).contains(&v),
                "verdict threshold {name} must be a number in [0, 1], not {v}"
            );
        }
        Ok(())
    }
}

#[derive(Debug, Clone)]
pub struct VerifyOptions {
    pub scene: Scene,
    pub angles: usize,
    pub spp: u32,
    pub size: Option<[u32; 2]>,
    pub seed: u64,
    pub fit: bool,
    pub out_dir: PathBuf,
    pub verdict: VerdictConfig,
    pub progress: bool,
    /// How the renders spend their samples; `spp` is the most a pixel takes with
    /// [`pathtracer::Sampling::Adaptive`] (the command's default, [`fast_sampling`]).
    pub sampling: pathtracer::Sampling,
    /// The printer profile of the print checks.
    pub print: export::StandConfig,
}

/// The hero pictures' noise target in `mia verify` (relative standard error of a pixel's
/// luminance): the picture people look at. At 0.1 the demo design's hero views take about 18
/// path samples per pixel (measured, PERFORMANCE.md).
pub const HERO_NOISE_TARGET: f32 = 0.1;

/// The direct and mirror pictures' noise target in `mia verify`. Their metrics come from the
/// geometry pass, so the pictures only show what was scored (the silhouette, its colours and
/// shading) and the hero view is the one to look at: at 0.5 the demo design's direct and
/// mirror views take about 4.4 path samples per pixel instead of 7.7 at
/// [`pathtracer::AdaptiveSampling`]'s default 0.25, a fifth less CPU for the whole command
/// with every metric bit-identical (PERFORMANCE.md, "Session 8").
pub const PICTURE_NOISE_TARGET: f32 = 0.5;

/// `mia verify`'s default adaptive sampling: [`pathtracer::AdaptiveSampling`]'s defaults
/// (metrics from the geometry pass) with the direct and mirror pictures to
/// [`PICTURE_NOISE_TARGET`] and the hero view to [`HERO_NOISE_TARGET`].
pub fn verify_adaptive() -> pathtracer::AdaptiveSampling {
    pathtracer::AdaptiveSampling {
        noise_target: PICTURE_NOISE_TARGET,
        hero_noise_target: Some(HERO_NOISE_TARGET),
        ..Default::default()
    }
}

/// `mia verify`'s default sampling: the metrics' tags and albedo from camera rays until each
/// pixel's samples agree, the pictures adaptively ([`verify_adaptive`]). The nominal view's
/// extra renders, which are only scored, trace no radiance.
pub fn fast_sampling() -> pathtracer::Sampling {
    pathtracer::Sampling::Adaptive(verify_adaptive())
}

/// How verify rendered, for verify.json.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct RenderFacts {
    /// The sampling, in words and as parameters.
    pub sampling: String,
    pub settings: pathtracer::Sampling,
    /// Most samples per pixel.
    pub spp: u32,
    /// Path samples and geometry (camera-ray) samples taken by the sampled angles' renders.
    pub samples: u64,
    pub geometry_samples: u64,
    /// Wall time of those renders, and of the nominal view's render and scoring, seconds.
    pub render_seconds: f64,
    pub nominal_render_seconds: f64,
}

#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct Verdict {
    pub view: String,
    pub angle_index: usize,
    pub elevation_deg: f64,
    pub azimuth_deg: f64,
    pub ss: f64,
    /// good, fair or poor.
    pub grade: String,
    pub message: String,
}

#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct VerifyReport {
    /// Over the sampled angles (the verdicts judge each of them).
    pub evaluation: Evaluation,
    /// At the nominal view alone: the score comparable with the paper's.
    pub nominal: NominalScores,
    pub verdicts: Vec<Verdict>,
    /// True when no view at any angle is poor.
    pub pass: bool,
    /// Whether it rests on the table and prints (one part, stands, walls, overhang).
    pub print: crate::print_check::PrintCheck,
    pub warnings: Vec<String>,
    /// How the renders were made (absent in reports written before it was recorded).
    #[serde(default)]
    pub render: Option<RenderFacts>,
    /// Wall time of each step (absent in reports written before it was recorded).
    #[serde(default)]
    pub timings_s: Option<VerifyTimings>,
}

/// Wall seconds of each step of `verify`, in order. SL runs on a thread of its own beside the
/// world build and the renders (without `--fit`), so its time shows only as the part of
/// `evaluate` spent waiting for it.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct VerifyTimings {
    /// Reading (and with `--fit`, fitting) the mesh.
    pub read_mesh: f64,
    /// The world's BVH build and the print checks beside it, the longer of the two.
    pub world: f64,
    /// The sampled angles' renders (every view).
    pub renders: f64,
    /// Scoring those renders, and the mesh's SL and printability (waited for, or with
    /// `--fit` measured then).
    pub evaluate: f64,
    /// Rendering and scoring the nominal view (`render.nominal_render_seconds`, repeated
    /// here so that the steps add up).
    pub nominal: f64,
    /// The whole of `verify` before its JSON is written.
    pub total: f64,
}

/// Renders `mesh_path` and judges it.
pub fn verify(
    mesh_path: &Path,
    front: &Path,
    mirror: &Path,
    opts: &VerifyOptions,
) -> Result<VerifyReport> {
    opts.verdict.validate()?;
    let t_start = std::time::Instant::now();
    let since = |t: &mut std::time::Instant| {
        let seconds = t.elapsed().as_secs_f64();
        *t = std::time::Instant::now();
        seconds
    };
    let mut t_step = t_start;
    let scene = &opts.scene;
    let mesh = scenes::read_scene_mesh(mesh_path, scene.object.extent, opts.fit)?;
    let read_mesh = since(&mut t_step);
    let angles = sample_angles(&scene.viewer, opts.angles, opts.seed);
    let mut settings = pathtracer::RenderSettings::from_scene(scene);
    settings.spp = opts.spp;
    settings.seed = opts.seed;
    settings.size = opts.size;
    settings.fit = opts.fit;
    settings.sampling = opts.sampling;
    let render_dir = opts.out_dir.join("renders");
    let sl = metrics::SlConfig::for_extent(f64::from(scene.object.extent));
    // SL and the printability checks need the mesh alone: measured on a thread of their own
    // from the start, they fill the core the serial BVH build and print checks leave idle
    // instead of running after the renders. (After --fit the renders show the fitted mesh,
    // which exists only later.) The mesh they measure is the one just read: without --fit
    // the renders show it as the file has it.
    let mesh = std::sync::Arc::new(mesh);
    let early_metrics = (!opts.fit).then(|| {
        let (mesh, path) = (std::sync::Arc::clone(&mesh), mesh_path.to_path_buf());
        std::thread::spawn(move || crate::eval::metrics_of_mesh(&mesh, &path, &sl))
    });
    // One world for the sampled angles and the nominal view. Its BVH build is serial, so
    // the print checks (serial too, and the mesh's alone) run beside it on the other core.
    let (world, print) = std::thread::scope(|s| {
        let print = s.spawn(|| crate::print_check::print_check(scene, &mesh, &opts.print));
        let world = pathtracer::SceneWorld::build(scene, &mesh, Some(mesh_path), &settings);
        let print = print
            .join()
            .unwrap_or_else(|panic| std::panic::resume_unwind(panic));
        (world, print)
    });
    let world = world.map_err(|e| anyhow::anyhow!("{e}"))?;
    let world_seconds = since(&mut t_step);
    let summary = world
        .render_scene(
            scene,
            &angles,
            &[ViewKind::Direct, ViewKind::Mirror, ViewKind::Hero],
            &settings,
            &render_dir,
            opts.progress,
        )
        .map_err(|e| anyhow::anyhow!("{e}"))?;
    let renders_seconds = since(&mut t_step);
    let evaluation = match early_metrics {
        Some(thread) => {
            let mesh_metrics = thread
                .join()
                .unwrap_or_else(|panic| std::panic::resume_unwind(panic))?;
            crate::eval::evaluate_rendered(
                &render_dir,
                mesh_metrics,
                front,
                mirror,
                &Default::default(),
                None,
            )?
        }
        None => {
            let fitted = pathtracer::fit_mesh(&mesh, &scene.object);
            let p = opts.out_dir.join("fitted.ply");
            fitted.write_ply(&p, scenes::PlyColours::SrgbUchar)?;
            evaluate(
                &render_dir,
                &p,
                front,
                mirror,
                &Default::default(),
                None,
                &sl,
            )?
        }
    };
    let evaluate_seconds = since(&mut t_step);
    // The nominal view is only scored: with adaptive sampling it needs no radiance.
    let mut nominal_settings = settings.clone();
    if let pathtracer::Sampling::Adaptive(a) = &mut nominal_settings.sampling {
        a.radiance_min_spp = 0;
    }
    let nominal = render_and_score_nominal_in(
        &world,
        scene,
        mesh.colours.is_some(),
        &nominal_settings,
        &opts.out_dir.join("nominal"),
        (front, mirror),
        &Default::default(),
    )?;
    let nominal_render_seconds = since(&mut t_step);
    let checks = check_scene(scene, &angles);
    // The lowest sampled elevation from which the reflection is unobstructed and inside the
    // mirror, to say where the illusion starts to hold.
    let clear_from = checks
        .angles
        .iter()
        .filter(|c| c.occluded_fraction == 0.0 && c.outside_mirror_fraction == 0.0)
        .map(|c| c.angle.elevation_deg)
        .fold(f32::INFINITY, f32::min);
    let v = &opts.verdict;
    let mut verdicts = Vec::new();
    for m in &evaluation.views {
        let grade = if m.ss >= v.good_ss {
            "good"
        } else if m.ss >= v.poor_ss {
            "fair"
        } else {
            "poor"
        };
        let mut reasons: Vec<String> = Vec::new();
        if let Some(c) = checks
            .angles
            .iter()
            .find(|c| c.angle.index == m.angle_index)
        {
            if m.view == "mirror" && c.occluded_fraction > 0.0 {
                let below = if clear_from.is_finite() {
                    format!(" below {clear_from:.0}°")
                } else {
                    String::new()
                };
                reasons.push(format!(
                    "the object hides its own reflection{below} ({:.0}% of the design volume's reflection is blocked here)",
                    100.0 * c.occluded_fraction
                ));
            }
            if m.view == "mirror" && c.outside_mirror_fraction > 0.0 {
                reasons.push(format!(
                    "{:.0}% of the reflection falls outside the mirror (it needs a radius of {:.1} cm)",
                    100.0 * c.outside_mirror_fraction,
                    100.0 * c.required_mirror_radius
                ));
            }
        }
        if m.nl > v.noisy_nl {
            reasons.push(format!(
                "stray geometry: {:.0}% of the silhouette lies off the target (NL {:.2})",
                100.0 * m.nl,
                m.nl
            ));
        }
        if let Some(cs) = m.cs {
            if cs > v.wrong_cs {
                reasons.push(format!(
                    "colours differ from the target by {cs:.2} on average"
                ));
            }
        }
        if grade != "good" && reasons.is_empty() {
            reasons.push(if m.predicted_pixels < m.target_pixels {
                "the silhouette is smaller than the target (missing parts)".to_string()
            } else {
                "the silhouette does not match the target's shape".to_string()
            });
        }
        let mut message = format!(
            "{} view: SS {:.2} at Θ = {:.0}°, φ = {:.0}°: {grade}",
            m.view, m.ss, m.elevation_deg, m.azimuth_deg
        );
        if !reasons.is_empty() {
            message.push_str(": ");
            message.push_str(&reasons.join("; "));
        }
        verdicts.push(Verdict {
            view: m.view.clone(),
            angle_index: m.angle_index,
            elevation_deg: m.elevation_deg,
            azimuth_deg: m.azimuth_deg,
            ss: m.ss,
            grade: grade.to_string(),
            message,
        });
    }
    let pass = verdicts.iter().all(|v| v.grade != "poor");
    let mut warnings = summary.warnings.clone();
    warnings.extend(checks.warnings.iter().map(|w| w.message.clone()));
    let timings_s = Some(VerifyTimings {
        read_mesh,
        world: world_seconds,
        renders: renders_seconds,
        evaluate: evaluate_seconds,
        nominal: nominal_render_seconds,
        total: t_start.elapsed().as_secs_f64(),
    });
    let report = VerifyReport {
        evaluation,
        nominal,
        verdicts,
        pass,
        print,
        warnings,
        render: Some(RenderFacts {
            sampling: serde_json::to_value(&summary)?["sampling"]
                .as_str()
                .unwrap_or_default()
                .to_string(),
            settings: settings.sampling,
            spp: settings.spp,
            samples: summary.samples,
            geometry_samples: summary.geometry_samples,
            render_seconds: summary.render_seconds,
            nominal_render_seconds,
        }),
        timings_s,
    };
    crate::write_json_atomic(&opts.out_dir.join("verify.json"), &report)?;
    crate::write_json_atomic(&opts.out_dir.join("metrics.json"), &report.evaluation)?;
    Ok(report)
}
