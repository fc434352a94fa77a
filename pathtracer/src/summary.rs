//! What a render job did: [`RenderSummary`], which is also `render.json` (the summary
//! serialised; readers: `pipeline::eval`, the reports, the tests).

use crate::material::MirrorCoating;
use crate::sampling::{SampleCounts, Sampling};
use crate::settings::RenderSettings;
use scenes::{Camera, ViewKind, ViewerAngle};
use serde::{Serialize, Serializer};
use std::path::{Path, PathBuf};

/// Files written for one view of one angle. In render.json the files are named without
/// their folder (they lie beside it).
#[derive(Debug, Clone, Serialize)]
pub struct ViewOutput {
    pub angle: usize,
    pub view: ViewKind,
    #[serde(serialize_with = "file_name")]
    pub exr: PathBuf,
    /// The sRGB preview; `None` (null) for a metrics-only render (adaptive sampling with
    /// `radiance_min_spp` 0 traces no radiance, so there is no picture).
    #[serde(serialize_with = "file_name_option")]
    pub png: Option<PathBuf>,
    pub camera: Camera,
    pub seconds: f64,
    /// Samples this view took (path and geometry samples, means per pixel).
    pub samples: SampleCounts,
}

fn file_name<S: Serializer>(path: &Path, s: S) -> Result<S::Ok, S::Error> {
    path.file_name()
        .map(|f| f.to_string_lossy().into_owned())
        .serialize(s)
}

fn file_name_option<S: Serializer>(path: &Option<PathBuf>, s: S) -> Result<S::Ok, S::Error> {
    match path {
        Some(p) => file_name(p, s),
        None => s.serialize_none(),
    }
}

/// A path as JSON text; invalid UTF-8 becomes U+FFFD (serde's own `Path` serialisation
/// fails on it, and a render must not fail for its file name).
fn lossy<S: Serializer>(path: &Path, s: S) -> Result<S::Ok, S::Error> {
    s.serialize_str(&path.to_string_lossy())
}

fn lossy_option<S: Serializer>(path: &Option<PathBuf>, s: S) -> Result<S::Ok, S::Error> {
    match path {
        Some(p) => s.serialize_some(&p.to_string_lossy()),
        None => s.serialize_none(),
    }
}

/// render.json's `exposure`: how the exposure was chosen, in words.
fn exposure_words<S: Serializer>(automatic: &bool, s: S) -> Result<S::Ok, S::Error> {
    s.serialize_str(if *automatic {
        "automatic (log-average luminance of the first view mapped to the key)"
    } else {
        "scene or settings"
    })
}

/// render.json's `sampling`: the sampling, in words.
fn sampling_words<S: Serializer>(sampling: &Sampling, s: S) -> Result<S::Ok, S::Error> {
    s.serialize_str(&match sampling {
        Sampling::Fixed => "fixed: spp path samples in every pixel for every AOV".to_string(),
        Sampling::Adaptive(a) => {
            let mut words = format!(
                "adaptive: tags/albedo/depth/normal from camera rays in stratified batches of \
                 {} until a pixel's samples agree (at most {}); radiance path traced from {} \
                 spp in batches of {} until the luminance's standard error is {} of its value \
                 (floored at {} of the image mean), at most spp",
                a.geometry_batch,
                a.geometry_max_spp,
                a.radiance_min_spp,
                a.radiance_batch,
                a.noise_target,
                a.noise_floor
            );
            if let Some(e) = a.hero_noise_target {
                words += &format!("; the hero view to {e} of its value");
            }
            words
        }
    })
}

/// What [`crate::render_scene`] did; serialised, it is `render.json` (field order = the
/// file's order; renamed fields keep the file's keys).
#[derive(Debug, Clone, Serialize)]
pub struct RenderSummary {
    /// The scene file, when the scene was loaded from one (informative: a path that is not
    /// UTF-8 is written with U+FFFD for its invalid bytes; no reader opens it).
    #[serde(serialize_with = "lossy_option")]
    pub scene: Option<PathBuf>,
    pub scene_name: String,
    /// The mesh file (`<mesh>` when the caller gave none), written as `scene` is.
    #[serde(serialize_with = "lossy")]
    pub mesh: PathBuf,
    pub mesh_triangles: usize,
    /// Whether the mesh was fitted into the design volume.
    pub fit: bool,
    pub angles: Vec<ViewerAngle>,
    pub views: Vec<ViewKind>,
    pub spp: u32,
    pub seed: u64,
    pub max_depth: u32,
    pub rr_depth: u32,
    /// Image size [width, height] of the first view (None when nothing was rendered).
    pub size: Option<[u32; 2]>,
    pub mirror_coating: MirrorCoating,
    /// PNG exposure in stops.
    #[serde(rename = "exposure_stops")]
    pub exposure: f32,
    /// Whether the exposure was chosen automatically (written as words under `exposure`).
    #[serde(rename = "exposure", serialize_with = "exposure_words")]
    pub exposure_automatic: bool,
    pub auto_exposure_key: f32,
    pub outputs: Vec<ViewOutput>,
    pub build_seconds: f64,
    pub render_seconds: f64,
    /// How the samples were spent, in words (the parameters are under `settings.sampling`).
    #[serde(serialize_with = "sampling_words")]
    pub sampling: Sampling,
    /// Path samples taken (radiance; with fixed sampling also every AOV).
    pub samples: u64,
    /// Camera samples of the adaptive geometry pass (0 with fixed sampling).
    pub geometry_samples: u64,
    /// Path samples per second of render time.
    pub samples_per_second: f64,
    pub threads: usize,
    /// Warnings about the mesh (no colours, intersects the mirror, leaves the room).
    pub warnings: Vec<String>,
    pub settings: RenderSettings,
    /// Where render.json was written (not part of it).
    #[serde(skip)]
    pub render_json: PathBuf,
}
