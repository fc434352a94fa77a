//! A physically based path tracer for mirror-illusion scenes (DESIGN.md §3–§5).
//!
//! It renders any triangle mesh on the table in front of the finite circular mirror of a
//! [`scenes::Scene`], in its lit room, and writes radiance with the AOVs the metrics need
//! (`albedo`, `tag.direct`, `tag.mirror`, depth, normal, variance). The structure follows
//! pbrt-v4 and Mitsuba 3, one concept per file (the Mitsuba cross-check is the `mitsuba`
//! crate):
//!
//! - `camera`: perspective/orthographic camera with a box pixel filter.
//! - `shape`: watertight ray–triangle test, rectangles, the mirror disk with its frame;
//!   `rect_pack`: the light rectangles and the mirror disk four per SIMD pass.
//! - `bvh`: the object mesh in an obvhs compressed wide BVH (CWBVH); `huge`: its arrays on
//!   transparent huge pages.
//! - `material`: Lambertian diffuse and the smooth conductor ([`MirrorCoating`]).
//! - `light`: one-sided rectangular area lights and a constant environment.
//! - `world`: the scene's shapes, materials and lights together ([`World`]).
//! - `integrator`: path tracing with next-event estimation, MIS and Russian roulette.
//! - `sampler`: per-pixel random streams, independent of the thread count.
//! - `film`: AOV accumulation, EXR/PNG output and [`read_aovs`].
//! - `render`: tiles in parallel; `adaptive`: the two-pass adaptive sampling of a view;
//!   `primary`: the geometry AOVs of a camera ray alone; `sampling`: [`Sampling`].
//! - `settings`: [`RenderSettings`]; `error`: [`RenderError`].
//! - `fit`: [`fit_mesh`] and [`mesh_warnings`] for a mesh placed in a scene.
//! - `stats`: [`count_rays`], the rays a render casts by kind (for rays per second).
//! - `summary`: [`RenderSummary`], which serialised is `render.json`.
//! - `job`: [`render_scene`] (all views of all angles, to files; [`SceneWorld`] to render
//!   several such jobs in one world build) and [`render_camera`] / [`render_world`] (one
//!   camera, in memory).

mod adaptive;
mod bvh;
mod camera;
mod error;
mod fit;
mod huge;
mod integrator;
mod job;
mod light;
mod material;
mod primary;
mod rect_pack;
mod render;
mod sampler;
mod sampling;
mod settings;
mod shape;
mod stats;
mod summary;
mod world;

/// A namespace of its own: the AOV buffers and files (`film::read_aovs`, `film::Aovs`).
pub mod film;

pub use error::RenderError;
pub use film::{read_aovs, Aovs, Film, FilmError};
pub use fit::{fit_mesh, mesh_warnings};
pub use job::{
    build_world, render_camera, render_scene, render_scene_with_source, render_world, SceneWorld,
};
pub use material::MirrorCoating;
pub use sampling::{AdaptiveSampling, SampleCounts, Sampling};
pub use settings::RenderSettings;
pub use stats::{count_rays, RayCounts};
pub use summary::{RenderSummary, ViewOutput};
pub use world::{World, RAY_EPSILON};
