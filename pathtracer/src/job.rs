//! The render job: the world built once, every view of every angle rendered to EXR and PNG,
//! and [`RenderSummary`] written as `render.json`; plus the one-camera entry points.

use crate::error::RenderError;
use crate::film::Film;
use crate::fit::{fit_mesh, mesh_warnings};
use crate::render::render_view;
use crate::settings::RenderSettings;
use crate::summary::{RenderSummary, ViewOutput};
use crate::world::{World, WorldOptions};
use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use scenes::{Camera, Scene, TriangleMesh, ViewKind, ViewerAngle};
use std::path::{Path, PathBuf};
use std::time::Instant;

/// Renders one camera into an in-memory film (random stream 0). Builds the world each call:
/// to render many cameras of one mesh, build a [`World`] once and call [`render_world`].
pub fn render_camera(
    scene: &Scene,
    mesh: &TriangleMesh,
    camera: &Camera,
    settings: &RenderSettings,
) -> Film {
    let world = World::new(scene, mesh, &settings.world_options());
    render_world(&world, camera, settings, 0)
}

/// Builds the renderable world of a scene and mesh with the settings' options.
pub fn build_world(scene: &Scene, mesh: &TriangleMesh, settings: &RenderSettings) -> World {
    World::new(scene, mesh, &settings.world_options())
}

/// Renders one camera of a built world; `stream` selects the random streams (views that
/// must be independent need different streams).
pub fn render_world(
    world: &World,
    camera: &Camera,
    settings: &RenderSettings,
    stream: u64,
) -> Film {
    render_view(world, camera, &settings.view_params(stream), None)
}

fn stream_id(angle: &ViewerAngle, kind: ViewKind) -> u64 {
    let k = ViewKind::ALL.iter().position(|&v| v == kind).unwrap_or(0) as u64;
    angle.index as u64 * ViewKind::ALL.len() as u64 + k
}

/// Renders every view in `views` for every angle into `out_dir`: `angle{i:02}_{view}.exr`
/// (all AOVs), `angle{i:02}_{view}.png` (sRGB preview) and `render.json`. `views` takes
/// precedence over `settings.views`. The mesh is fitted first when `settings.fit` is set.
pub fn render_scene(
    scene: &Scene,
    mesh: &TriangleMesh,
    angles: &[ViewerAngle],
    views: &[ViewKind],
    settings: &RenderSettings,
    out_dir: &Path,
    progress: bool,
) -> Result<RenderSummary, RenderError> {
    render_scene_with_source(
        scene, mesh, None, angles, views, settings, out_dir, progress,
    )
}

/// [`render_scene`], recording the mesh's file in render.json and in messages.
#[allow(clippy::too_many_arguments)]
pub fn render_scene_with_source(
    scene: &Scene,
    mesh: &TriangleMesh,
    mesh_path: Option<&Path>,
    angles: &[ViewerAngle],
    views: &[ViewKind],
    settings: &RenderSettings,
    out_dir: &Path,
    progress: bool,
) -> Result<RenderSummary, RenderError> {
    let world = SceneWorld::build(scene, mesh, mesh_path, settings)?;
    world.render_scene(scene, angles, views, settings, out_dir, progress)
}

/// A scene's world for one mesh, checked and built once (the mesh fitted first when the
/// settings say so), for several [`SceneWorld::render_scene`] calls: `mia verify` renders
/// the sampled angles and then the nominal view of the same world, and its BVH build is
/// the longest serial step of the command.
pub struct SceneWorld {
    world: World,
    options: WorldOptions,
    fit: bool,
    mesh_name: PathBuf,
    mesh_triangles: usize,
    warnings: Vec<String>,
    build_seconds: f64,
}

/// The settings' problems, all of them, as one error.
fn check_settings(settings: &RenderSettings) -> Result<(), RenderError> {
    let problems = settings.validate();
    if problems.is_empty() {
        Ok(())
    } else {
        Err(RenderError::InvalidSettings(problems.join("; ")))
    }
}

impl SceneWorld {
    /// Validates the settings and the mesh (errors name `mesh_path`), fits the mesh when
    /// `settings.fit` is set, and builds the world.
    pub fn build(
        scene: &Scene,
        mesh: &TriangleMesh,
        mesh_path: Option<&Path>,
        settings: &RenderSettings,
    ) -> Result<SceneWorld, RenderError> {
        let mesh_name = mesh_path.map_or_else(|| PathBuf::from("<mesh>"), Path::to_path_buf);
        check_settings(settings)?;
        mesh.validate().map_err(|defect| RenderError::InvalidMesh {
            path: mesh_name.clone(),
            message: defect.to_string(),
        })?;
        let fitted;
        let mesh = if settings.fit {
            fitted = fit_mesh(mesh, &scene.object);
            &fitted
        } else {
            mesh
        };
        let t_build = Instant::now();
        let world = build_world(scene, mesh, settings);
        Ok(SceneWorld {
            world,
            options: settings.world_options(),
            fit: settings.fit,
            mesh_name,
            mesh_triangles: mesh.triangle_count(),
            warnings: mesh_warnings(scene, mesh),
            build_seconds: t_build.elapsed().as_secs_f64(),
        })
    }

    /// [`render_scene`] of this world; `scene` must be the one it was built from (it gives
    /// the cameras). The settings may differ from the build's in anything but what the world
    /// holds (mirror coating, default colour, ray offset, fit: refused with a message).
    /// render.json's `build_seconds` is the world's one build, shared by its renders.
    pub fn render_scene(
        &self,
        scene: &Scene,
        angles: &[ViewerAngle],
        views: &[ViewKind],
        settings: &RenderSettings,
        out_dir: &Path,
        progress: bool,
    ) -> Result<RenderSummary, RenderError> {
        check_settings(settings)?;
        if settings.world_options() != self.options || settings.fit != self.fit {
            return Err(RenderError::InvalidSettings(
                "the world was built with another mirror coating, object colour, ray offset or fit"
                    .to_string(),
            ));
        }
        self.render_views(scene, angles, views, settings, out_dir, progress)
    }

    #[allow(clippy::too_many_arguments)]
    fn render_views(
        &self,
        scene: &Scene,
        angles: &[ViewerAngle],
        views: &[ViewKind],
        settings: &RenderSettings,
        out_dir: &Path,
        progress: bool,
    ) -> Result<RenderSummary, RenderError> {
        let world = &self.world;
        let build_seconds = self.build_seconds;
        let warnings = self.warnings.clone();
        std::fs::create_dir_all(out_dir).map_err(|e| RenderError::Io {
            path: out_dir.to_path_buf(),
            message: format!("cannot create the output folder: {e}"),
        })?;

        let jobs: Vec<(ViewerAngle, ViewKind, Camera)> = angles
            .iter()
            .flat_map(|a| views.iter().map(move |&v| (*a, v)))
            .map(|(a, v)| (a, v, settings.camera(scene, v, &a)))
            .collect();
        let samples_max: u64 = jobs
            .iter()
            .map(|(_, _, c)| c.width as u64 * c.height as u64 * settings.spp as u64)
            .sum();
        let pb = if progress {
            ProgressBar::new(samples_max)
        } else {
            ProgressBar::hidden()
        };
        if progress {
            pb.set_draw_target(ProgressDrawTarget::stderr());
            pb.set_style(
                ProgressStyle::with_template(
                    "{msg:>22} [{bar:30}] {percent:>3}% {human_pos}/{human_len} samples, ETA {eta}",
                )
                .expect("valid template")
                .progress_chars("=> "),
            );
        }

        let t_render = Instant::now();
        let mut exposure = settings.exposure;
        let mut outputs = Vec::new();
        for (i, (angle, kind, camera)) in jobs.iter().enumerate() {
            pb.set_message(format!(
                "view {}/{} angle{:02} {}",
                i + 1,
                jobs.len(),
                angle.index,
                kind
            ));
            let film = render_view(
                world,
                camera,
                &settings.view_params_for(*kind, stream_id(angle, *kind)),
                Some(&pb),
            );
            let stem = format!("angle{:02}_{}", angle.index, kind);
            let exr = out_dir.join(format!("{stem}.exr"));
            film.aovs.write_exr(&exr)?;
            // A render without radiance (metrics only) has no picture to show.
            let png = if film.counts.paths > 0 {
                let stops = *exposure
                    .get_or_insert_with(|| film.aovs.auto_exposure(settings.auto_exposure_key));
                let png = out_dir.join(format!("{stem}.png"));
                film.aovs.write_png(&png, stops)?;
                Some(png)
            } else {
                None
            };
            outputs.push(ViewOutput {
                angle: angle.index,
                view: *kind,
                exr,
                png,
                camera: *camera,
                seconds: film.seconds,
                samples: film.counts,
            });
        }
        pb.finish_and_clear();
        let render_seconds = t_render.elapsed().as_secs_f64();
        let samples: u64 = outputs.iter().map(|o| o.samples.paths).sum();
        let geometry_samples: u64 = outputs.iter().map(|o| o.samples.geometry).sum();
        let summary = RenderSummary {
            scene: scene.source.clone(),
            scene_name: scene.display_name(),
            mesh: self.mesh_name.clone(),
            mesh_triangles: self.mesh_triangles,
            fit: settings.fit,
            angles: angles.to_vec(),
            views: views.to_vec(),
            spp: settings.spp,
            seed: settings.seed,
            max_depth: settings.max_depth,
            rr_depth: settings.rr_depth,
            size: jobs.first().map(|(_, _, c)| [c.width, c.height]),
            mirror_coating: settings.mirror_coating,
            exposure: exposure.unwrap_or(0.0),
            exposure_automatic: settings.exposure.is_none(),
            auto_exposure_key: settings.auto_exposure_key,
            outputs,
            build_seconds,
            render_seconds,
            sampling: settings.sampling,
            samples,
            geometry_samples,
            samples_per_second: samples as f64 / render_seconds.max(1e-9),
            threads: rayon::current_num_threads(),
            warnings,
            settings: settings.clone(),
            render_json: out_dir.join("render.json"),
        };
        // Through a JSON value, so the keys come out in serde_json's map order, as render.json's
        // always have.
        let unserialisable = |e: serde_json::Error| RenderError::Io {
            path: summary.render_json.clone(),
            message: format!("cannot write the render summary: {e}"),
        };
        let json = serde_json::to_value(&summary).map_err(unserialisable)?;
        let text = serde_json::to_string_pretty(&json).map_err(unserialisable)?;
        scenes::atomic::write_bytes(&summary.render_json, text.as_bytes()).map_err(|e| {
            RenderError::Io {
                path: summary.render_json.clone(),
                message: e.to_string(),
            }
        })?;
        Ok(summary)
    }
}
