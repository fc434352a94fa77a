//! Glue between parsed arguments and the library crates: each function loads inputs, calls
//! one library entry point and prints what it returns.

use crate::{GlobalArgs, SceneCheckArgs};
use anyhow::Result;
use scenes::{check_scene, sample_angles, Scene, ViewKind};

pub fn scene_check(global: &GlobalArgs, args: &SceneCheckArgs) -> Result<()> {
    let scene = Scene::load(&args.file)?;
    let k = args.angles.unwrap_or(scene.viewer.angles);
    anyhow::ensure!(k >= 1, "--angles must be at least 1");
    let seed = args.seed.unwrap_or(scene.render.seed);
    let angles = sample_angles(&scene.viewer, k, seed);
    let report = check_scene(&scene, &angles);
    if args.json {
        let views: Vec<_> = angles
            .iter()
            .zip(&report.angles)
            .map(|(a, check)| {
                let v = scene.views(a);
                serde_json::json!({
                    "angle": a,
                    "direct": v.direct.camera,
                    "mirror": v.mirror.camera,
                    "hero": v.hero.camera,
                    "check": check,
                })
            })
            .collect();
        let out = serde_json::json!({
            "file": args.file,
            "scene": scene.display_name(),
            "seed": seed,
            "angles": views,
            "warnings": report.warnings,
        });
        println!("{}", serde_json::to_string_pretty(&out)?);
    } else if !global.quiet {
        println!(
            "{}: scene `{}` is valid ({} sampled angles, seed {seed})",
            args.file.display(),
            scene.display_name(),
            k
        );
        println!(
            "{:>3} {:>7} {:>7}  {:<6} {:>24} {:>24} {:>8}",
            "#", "elev°", "azim°", "view", "position (m)", "look at (m)", "fov°"
        );
        for a in &angles {
            let v = scene.views(a);
            for kind in ViewKind::ALL {
                let c = v.get(kind).camera;
                println!(
                    "{:>3} {:>7.2} {:>7.2}  {:<6} {:>24} {:>24} {:>8.3}",
                    a.index,
                    a.elevation_deg,
                    a.azimuth_deg,
                    kind.name(),
                    format!(
                        "({:.3}, {:.3}, {:.3})",
                        c.position.x, c.position.y, c.position.z
                    ),
                    format!(
                        "({:.3}, {:.3}, {:.3})",
                        c.look_at.x, c.look_at.y, c.look_at.z
                    ),
                    c.fov_x_deg
                );
            }
        }
        println!(
            "{:>3} {:>16} {:>10} {:>10} {:>10}",
            "#", "mirror r needed", "outside", "occluded", "separation"
        );
        for c in &report.angles {
            println!(
                "{:>3} {:>13.1} cm {:>9.0}% {:>9.0}% {:>9.1}°",
                c.angle.index,
                100.0 * c.required_mirror_radius,
                100.0 * c.outside_mirror_fraction,
                100.0 * c.occluded_fraction,
                c.separation_deg
            );
        }
    }
    for w in &report.warnings {
        eprintln!("warning: {}", w.message);
    }
    if !args.json && !global.quiet && report.warnings.is_empty() {
        println!("no warnings");
    }
    Ok(())
}
