//! Scene description shared by every stage of mia, and the geometry of the mirror setup.
//!
//! One scene file (TOML) is the single source of truth: the optimizer derives its design
//! cameras from it, the path tracer renders it, the Mitsuba export writes it and the metrics
//! know its framing. Conventions (DESIGN.md §3): metres, right-handed, y up, angles in degrees
//! in files and radians nowhere in the public API (every angle field says its unit).
//!
//! Modules are private but `atomic`; this file re-exports their API.
//!
//! - `scene`: the serde types and [`Scene::load`], with validation that names the field.
//! - `geometry`: reflection of points and directions in the mirror plane.
//! - `camera`: a pinhole/orthographic camera with ray generation and projection.
//! - `views`: the direct, mirror and hero views for a viewer angle.
//! - `angles`: the deterministic, stratified set of sampled viewer angles.
//! - `checks`: mirror-size and self-occlusion checks, reported as warnings with numbers.
//! - `mesh`: the triangle mesh every stage exchanges, with PLY/OBJ writers.
//! - `mesh_io`: reading PLY (ASCII/binary) and OBJ meshes, with errors naming the file.
//! - `silhouette`: which pixels of the direct or mirror view see a mesh (the tag AOVs, by
//!   rasterisation).
//! - [`atomic`]: write output files under a temporary name, then rename.

mod angles;
// A namespace: `scenes::atomic::write_bytes` says what kind of write it is.
pub mod atomic;
mod camera;
mod checks;
mod error;
mod geometry;
mod mesh;
mod mesh_io;
mod obj_indices;
mod scene;
mod silhouette;
mod validate;
mod views;

pub use angles::{centre_angle, sample_angles, ViewerAngle};
pub use camera::{Camera, CameraBasis, Projection, Ray};
pub use checks::{check_angle, check_scene, AngleCheck, CheckReport, Warning};
pub use error::{FieldProblem, SceneError};
pub use geometry::{reflect_direction, reflect_point, MirrorPlane};
pub use mesh::{linear_to_srgb, srgb_to_linear, MeshDefect, PlyColours, TriangleMesh};
pub use mesh_io::{read_mesh, read_obj_from, read_ply_from, MeshError};
pub use scene::{
    Environment, Light, Mirror, MirrorFrame, ObjectVolume, RenderDefaults, Room, Scene, Table,
    Viewer,
};
pub use silhouette::mesh_silhouette;
pub use validate::{MAX_DEPTH, MAX_LENGTH_M, MAX_RADIANCE};
pub use views::{viewer_direction, virtual_camera, View, ViewKind, ViewSet};
