//! A physically based path tracer for mirror-illusion scenes (DESIGN.md §3–§5).
//!
//! It renders any triangle mesh on the table in front of the finite circular mirror of a
//! [`scenes::Scene`], in its lit room, and writes radiance with the AOVs the metrics need
//! (`albedo`, `tag.direct`, `tag.mirror`, depth, normal, variance). The structure follows
//! pbrt-v4 and Mitsuba 3, one concept per file:
//!
//! - [`camera`]: perspective/orthographic camera with a box pixel filter.
//! - [`shape`]: watertight ray–triangle test, rectangles, the mirror disk with its frame.
//! - [`bvh`]: the object mesh in an obvhs compressed wide BVH (CWBVH).
//! - [`material`]: Lambertian diffuse and the smooth conductor (optional metal Fresnel).
//! - [`light`]: one-sided rectangular area lights and a constant environment.
//! - [`world`]: the scene's shapes, materials and lights together.
//! - [`integrator`]: path tracing with next-event estimation, MIS and Russian roulette.
//! - [`sampler`]: per-pixel random streams, independent of the thread count.
//! - [`film`]: AOV accumulation, EXR/PNG output and [`film::read_aovs`].
//! - [`render`]: tiles in parallel.
//!
//! Entry points: [`render_scene`] (all views of all angles, to files) and [`render_camera`]
//! (one camera, in memory).

pub mod bvh;
pub mod camera;
pub mod film;
pub mod integrator;
pub mod light;
pub mod material;
pub mod render;
pub mod sampler;
pub mod shape;
pub mod world;

pub use film::{read_aovs, Aovs, Film, FilmError};
pub use material::MirrorCoating;
pub use world::World;

use glam::Vec3;
use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use integrator::PathParams;
use render::{render_view, ViewParams};
use scenes::{Camera, Scene, TriangleMesh, ViewKind, ViewerAngle};
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};
use std::time::Instant;
use world::WorldOptions;

fn default_views() -> Vec<ViewKind> {
    ViewKind::ALL.to_vec()
}

/// Settings of a render. Defaults: 64 spp, `max_depth` 8, `rr_depth` 5 (Mitsuba 3's), seed 0,
/// the scene's image size, all three views, no fitting, 16-pixel tiles, a constant-reflectance
/// mirror, grey (linear 0.5) for meshes without colours, automatic exposure.
/// [`RenderSettings::from_scene`] takes spp, depth, seed and exposure from the scene file.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct RenderSettings {
    /// Samples per pixel.
    pub spp: u32,
    /// Longest path in segments, the camera ray counting as the first (Mitsuba 3's meaning).
    pub max_depth: u32,
    /// Segments after which Russian roulette may end a path.
    pub rr_depth: u32,
    /// Upper bound of the Russian-roulette continuation probability (Mitsuba: 0.95).
    pub rr_max_probability: f32,
    /// Seed of every random choice; recorded in render.json.
    pub seed: u64,
    /// Image size [width, height] instead of the scene's `viewer.image_size`.
    pub size: Option<[u32; 2]>,
    /// Views rendered per angle (the command's `--views`).
    pub views: Vec<ViewKind>,
    /// Scale and centre the mesh into the design volume before rendering.
    pub fit: bool,
    /// Side of the square tiles that threads take, pixels.
    pub tile_size: u32,
    pub mirror_coating: MirrorCoating,
    /// sRGB colour of a mesh without vertex colours (0.7354 encodes linear 0.5).
    #[serde(rename = "default_object_color")]
    pub default_object_colour: [f32; 3],
    /// Offset of spawned rays, relative to 1 + the largest coordinate of the hit point.
    /// Default: Mitsuba 3's `RayEpsilon` ([`world::RAY_EPSILON`]); a different offset makes
    /// rays leaving concave creases of fine meshes see different geometry than Mitsuba's.
    pub ray_offset: f32,
    /// PNG exposure in stops; `None` chooses it from the first view rendered.
    pub exposure: Option<f32>,
    /// Automatic exposure maps the log-average luminance to this value.
    pub auto_exposure_key: f32,
}

impl Default for RenderSettings {
    fn default() -> Self {
        RenderSettings {
            spp: 64,
            max_depth: 8,
            rr_depth: 5,
            rr_max_probability: 0.95,
            seed: 0,
            size: None,
            views: default_views(),
            fit: false,
            tile_size: 16,
            mirror_coating: MirrorCoating::Constant,
            default_object_colour: [0.7354; 3],
            ray_offset: world::RAY_EPSILON,
            exposure: None,
            auto_exposure_key: 0.18,
        }
    }
}

impl RenderSettings {
    /// The defaults, with spp, max_depth, seed and exposure from the scene's `[render]`.
    pub fn from_scene(scene: &Scene) -> Self {
        RenderSettings {
            spp: scene.render.spp,
            max_depth: scene.render.max_depth,
            seed: scene.render.seed,
            exposure: scene.render.exposure,
            ..Default::default()
        }
    }

    /// Problems with the settings, in words (empty when usable).
    pub fn validate(&self) -> Vec<String> {
        let mut p = Vec::new();
        if self.spp == 0 {
            p.push("spp must be at least 1".to_string());
        }
        if self.max_depth == 0 {
            p.push("max_depth must be at least 1".to_string());
        }
        if let Some([w, h]) = self.size {
            if w == 0 || h == 0 || w > 16384 || h > 16384 {
                p.push(format!("size {w}x{h}: width and height must be 1..=16384"));
            }
        }
        if self.tile_size == 0 {
            p.push("tile_size must be at least 1".to_string());
        }
        if !(self.rr_max_probability > 0.0 && self.rr_max_probability <= 1.0) {
            p.push(format!(
                "rr_max_probability {} must lie in (0, 1]",
                self.rr_max_probability
            ));
        }
        if !(self.ray_offset.is_finite() && self.ray_offset >= 0.0) {
            p.push(format!(
                "ray_offset {} must be a finite non-negative number",
                self.ray_offset
            ));
        }
        if self.exposure.is_some_and(|e| !e.is_finite()) {
            p.push("exposure must be finite".to_string());
        }
        p
    }

    fn world_options(&self) -> WorldOptions {
        WorldOptions {
            mirror_coating: self.mirror_coating,
            default_object_colour: self.default_object_colour,
            ray_offset: self.ray_offset,
        }
    }

    fn view_params(&self, stream: u64) -> ViewParams {
        ViewParams {
            spp: self.spp,
            seed: self.seed,
            stream,
            tile_size: self.tile_size,
            path: PathParams {
                max_depth: self.max_depth,
                rr_depth: self.rr_depth,
                rr_max_probability: self.rr_max_probability,
            },
        }
    }

    /// The scene's camera for a view, resized to `size` when set (the horizontal field of
    /// view or orthographic width is kept).
    pub fn camera(&self, scene: &Scene, kind: ViewKind, angle: &ViewerAngle) -> Camera {
        let mut c = scene.camera(kind, angle);
        if let Some([w, h]) = self.size {
            c.width = w;
            c.height = h;
        }
        c
    }
}

#[derive(Debug, thiserror::Error)]
pub enum RenderError {
    #[error("{path}: invalid mesh: {message}")]
    InvalidMesh { path: PathBuf, message: String },
    #[error("invalid render settings: {0}")]
    InvalidSettings(String),
    #[error("{path}: {message}")]
    Io { path: PathBuf, message: String },
    #[error(transparent)]
    Film(#[from] FilmError),
}

/// Files written for one view of one angle.
#[derive(Debug, Clone, Serialize)]
pub struct ViewOutput {
    pub angle: usize,
    pub view: ViewKind,
    pub exr: PathBuf,
    pub png: PathBuf,
    pub camera: Camera,
    pub seconds: f64,
}

/// What [`render_scene`] did.
#[derive(Debug, Clone, Serialize)]
pub struct RenderSummary {
    pub outputs: Vec<ViewOutput>,
    /// PNG exposure in stops, and whether it was chosen automatically.
    pub exposure: f32,
    pub exposure_automatic: bool,
    pub build_seconds: f64,
    pub render_seconds: f64,
    pub samples: u64,
    pub samples_per_second: f64,
    pub threads: usize,
    /// Warnings about the mesh (no colours, intersects the mirror, leaves the room).
    pub warnings: Vec<String>,
    pub render_json: PathBuf,
}

/// Uniformly scales and translates a mesh so that its bounding box's longest side equals the
/// design volume's extent and its centre is the volume's centre (for foreign meshes).
pub fn fit_mesh(mesh: &TriangleMesh, volume: &scenes::ObjectVolume) -> TriangleMesh {
    let mut out = mesh.clone();
    if let Some((lo, hi)) = mesh.bounds() {
        let side = (hi - lo).max_element();
        let scale = if side > 0.0 {
            volume.extent / side
        } else {
            1.0
        };
        let mid = 0.5 * (lo + hi);
        for p in &mut out.positions {
            *p = volume.center + (*p - mid) * scale;
        }
    }
    out
}

/// Warnings, with numbers, about a mesh placed in a scene: no vertex colours, vertices on or
/// behind the mirror's plane (inside its rim: the mesh cuts the mirror), vertices outside the
/// room or sunk into the table top.
pub fn mesh_warnings(scene: &Scene, mesh: &TriangleMesh) -> Vec<String> {
    let mut w = Vec::new();
    let n = mesh.vertex_count();
    if mesh.colours.is_none() {
        w.push(format!(
            "the mesh has no vertex colours: it is rendered grey (sRGB {:.3})",
            RenderSettings::default().default_object_colour[0]
        ));
    }
    let plane = scene.mirror_plane();
    let rim = scene.mirror.radius + scene.mirror.frame.as_ref().map_or(0.0, |f| f.width);
    let (mut cut, mut behind, mut deepest) = (0usize, 0usize, 0.0f32);
    for &p in &mesh.positions {
        let d = plane.signed_distance(p);
        if d <= 0.0 {
            let radial = (p - plane.center - d * plane.normal).length();
            if radial <= rim {
                cut += 1;
            } else {
                behind += 1;
            }
            deepest = deepest.max(-d);
        }
    }
    if cut > 0 {
        w.push(format!(
            "the mesh intersects the mirror: {cut} of {n} vertices lie on or behind the mirror \
             within its {:.1} mm rim (up to {:.2} mm behind the glass)",
            rim * 1e3,
            deepest * 1e3
        ));
    }
    if behind > 0 {
        w.push(format!(
            "{behind} of {n} vertices lie behind the mirror's plane outside its rim (up to {:.2} mm)",
            deepest * 1e3
        ));
    }
    if let Some(room) = &scene.room {
        let mut out = 0usize;
        let mut far = 0.0f32;
        for &p in &mesh.positions {
            let excess = (room.min - p).max(p - room.max).max_element();
            if excess > 0.0 {
                out += 1;
                far = far.max(excess);
            }
        }
        if out > 0 {
            w.push(format!(
                "the mesh leaves the room: {out} of {n} vertices lie outside it, up to {:.1} mm",
                far * 1e3
            ));
        }
    }
    if let Some(t) = &scene.table {
        let half = Vec3::new(0.5 * t.size[0], 0.0, 0.5 * t.size[1]);
        let (lo, hi) = (t.top_center - half, t.top_center + half);
        let below_top = t.top_center.y;
        let bottom = below_top - t.thickness;
        let mut sunk = 0usize;
        let mut depth = 0.0f32;
        for &p in &mesh.positions {
            if p.x > lo.x
                && p.x < hi.x
                && p.z > lo.z
                && p.z < hi.z
                && p.y < below_top
                && p.y > bottom
            {
                sunk += 1;
                depth = depth.max(below_top - p.y);
            }
        }
        if sunk > 0 {
            w.push(format!(
                "{sunk} of {n} vertices lie inside the table top, up to {:.2} mm below its surface",
                depth * 1e3
            ));
        }
    }
    w
}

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
    let mesh_name = mesh_path.map_or_else(|| PathBuf::from("<mesh>"), Path::to_path_buf);
    let problems = settings.validate();
    if !problems.is_empty() {
        return Err(RenderError::InvalidSettings(problems.join("; ")));
    }
    mesh.validate()
        .map_err(|message| RenderError::InvalidMesh {
            path: mesh_name.clone(),
            message,
        })?;
    let fitted;
    let mesh = if settings.fit {
        fitted = fit_mesh(mesh, &scene.object);
        &fitted
    } else {
        mesh
    };
    let warnings = mesh_warnings(scene, mesh);
    std::fs::create_dir_all(out_dir).map_err(|e| RenderError::Io {
        path: out_dir.to_path_buf(),
        message: format!("cannot create the output folder: {e}"),
    })?;

    let t_build = Instant::now();
    let world = build_world(scene, mesh, settings);
    let build_seconds = t_build.elapsed().as_secs_f64();

    let jobs: Vec<(ViewerAngle, ViewKind, Camera)> = angles
        .iter()
        .flat_map(|a| views.iter().map(move |&v| (*a, v)))
        .map(|(a, v)| (a, v, settings.camera(scene, v, &a)))
        .collect();
    let samples: u64 = jobs
        .iter()
        .map(|(_, _, c)| c.width as u64 * c.height as u64 * settings.spp as u64)
        .sum();
    let pb = if progress {
        ProgressBar::new(samples)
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
            &world,
            camera,
            &settings.view_params(stream_id(angle, *kind)),
            Some(&pb),
        );
        let stops =
            *exposure.get_or_insert_with(|| film.aovs.auto_exposure(settings.auto_exposure_key));
        let stem = format!("angle{:02}_{}", angle.index, kind);
        let exr = out_dir.join(format!("{stem}.exr"));
        let png = out_dir.join(format!("{stem}.png"));
        film.aovs.write_exr(&exr)?;
        film.aovs.write_png(&png, stops)?;
        outputs.push(ViewOutput {
            angle: angle.index,
            view: *kind,
            exr,
            png,
            camera: *camera,
            seconds: film.seconds,
        });
    }
    pb.finish_and_clear();
    let render_seconds = t_render.elapsed().as_secs_f64();
    let exposure_value = exposure.unwrap_or(0.0);
    let summary = RenderSummary {
        outputs,
        exposure: exposure_value,
        exposure_automatic: settings.exposure.is_none(),
        build_seconds,
        render_seconds,
        samples,
        samples_per_second: samples as f64 / render_seconds.max(1e-9),
        threads: rayon::current_num_threads(),
        warnings,
        render_json: out_dir.join("render.json"),
    };
    let json = serde_json::json!({
        "scene": scene.source,
        "scene_name": scene.display_name(),
        "mesh": mesh_name,
        "mesh_triangles": mesh.triangle_count(),
        "fit": settings.fit,
        "angles": angles,
        "views": views,
        "spp": settings.spp,
        "seed": settings.seed,
        "max_depth": settings.max_depth,
        "rr_depth": settings.rr_depth,
        "size": jobs.first().map(|(_, _, c)| [c.width, c.height]),
        "mirror_coating": settings.mirror_coating,
        "exposure_stops": exposure_value,
        "exposure": if settings.exposure.is_some() { "scene or settings" } else { "automatic (log-average luminance of the first view mapped to the key)" },
        "auto_exposure_key": settings.auto_exposure_key,
        "outputs": summary.outputs.iter().map(|o| serde_json::json!({
            "angle": o.angle,
            "view": o.view,
            "exr": o.exr.file_name().map(|f| f.to_string_lossy().into_owned()),
            "png": o.png.file_name().map(|f| f.to_string_lossy().into_owned()),
            "camera": o.camera,
            "seconds": o.seconds,
        })).collect::<Vec<_>>(),
        "build_seconds": build_seconds,
        "render_seconds": render_seconds,
        "samples": samples,
        "samples_per_second": summary.samples_per_second,
        "threads": summary.threads,
        "warnings": summary.warnings,
        "settings": settings,
    });
    let text = serde_json::to_string_pretty(&json).expect("JSON values serialise");
    scenes::atomic::write_bytes(&summary.render_json, text.as_bytes()).map_err(|e| {
        RenderError::Io {
            path: summary.render_json.clone(),
            message: e.to_string(),
        }
    })?;
    Ok(summary)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn settings_load_partially_with_documented_defaults() {
        let s: RenderSettings =
            serde_json::from_str(r#"{"spp": 16, "views": ["mirror"], "mirror_coating": "silver"}"#)
                .unwrap();
        assert_eq!(s.spp, 16);
        assert_eq!(s.views, vec![ViewKind::Mirror]);
        assert_eq!(s.mirror_coating, MirrorCoating::Silver);
        assert_eq!(s.max_depth, 8);
        assert_eq!(s.rr_depth, 5);
        assert!(serde_json::from_str::<RenderSettings>(r#"{"sp": 1}"#).is_err());
        assert!(RenderSettings::default().validate().is_empty());
        let bad = RenderSettings {
            size: Some([0, 10]),
            max_depth: 0,
            ..Default::default()
        };
        assert_eq!(bad.validate().len(), 2);
    }

    #[test]
    fn scene_defaults_carry_over() {
        let mut scene = Scene::parse(
            include_str!("../../scenes/desk_mirror.toml"),
            Path::new("desk.toml"),
        )
        .unwrap();
        scene.render.spp = 3;
        scene.render.exposure = Some(-1.0);
        let s = RenderSettings::from_scene(&scene);
        assert_eq!((s.spp, s.exposure), (3, Some(-1.0)));
        let angle = scenes::sample_angles(&scene.viewer, 1, 0)[0];
        let c = RenderSettings {
            size: Some([64, 32]),
            ..s
        }
        .camera(&scene, ViewKind::Direct, &angle);
        let base = scene.direct_camera(&angle);
        assert_eq!((c.width, c.height), (64, 32));
        assert_eq!(c.fov_x_deg, base.fov_x_deg);
    }
}
