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
//! - `mesh_io`: reading PLY (ASCII/binary), OBJ and 3MF meshes, with errors naming the file;
//!   print exports are converted back to scene coordinates by their recorded frame.
//! - `print_frame`: the printer's frame (millimetres, z up, base on z = 0) and its record.
//! - `mesh_3mf`: 3MF with colour groups and filament painting, written and read.
//! - `mesh_vrml`: VRML 2.0 with per-vertex colours, written.
//! - `silhouette`: which pixels of the direct or mirror view see a mesh (the tag AOVs, by
//!   rasterisation).
//! - `albedo`: the colour a view sees of a coloured mesh at each pixel (the albedo AOV, by
//!   rasterisation with a depth buffer).
//! - `visibility`: which vertices of a mesh a view sees, and through which pixel (a depth
//!   buffer), for colouring the surface from the pictures.
//! - [`atomic`]: write output files under a temporary name, then rename.

mod albedo;
mod angles;
// A namespace: `scenes::atomic::write_bytes` says what kind of write it is.
pub mod atomic;
mod camera;
mod checks;
mod error;
mod geometry;
mod mesh;
mod mesh_3mf;
mod mesh_3mf_read;
mod mesh_io;
mod mesh_vrml;
mod obj_indices;
mod print_frame;
mod scene;
mod silhouette;
mod validate;
mod views;
mod visibility;

pub use albedo::mesh_albedo;
pub use angles::{centre_angle, sample_angles, ViewerAngle};
pub use camera::{Camera, CameraBasis, PreparedCamera, Projection, Ray};
pub use checks::{check_angle, check_scene, AngleCheck, CheckReport, Warning};
pub use error::{FieldProblem, SceneError};
pub use geometry::{reflect_direction, reflect_point, MirrorPlane};
pub use mesh::{linear_to_srgb, srgb_to_linear, MeshDefect, PlyColours, TriangleMesh};
pub use mesh_3mf::{
    model_xml, triangle_paint_code, write_3mf, write_3mf_to, Painting, ThreeMfContent,
    FRAME_METADATA,
};
pub use mesh_3mf_read::read_3mf;
pub use mesh_io::{read_mesh, read_obj_from, read_ply_from, read_scene_mesh, MeshError};
pub use mesh_vrml::{write_vrml, write_vrml_to};
pub use print_frame::{FrameError, PrintFrame, PrintUnit, PRINT_FRAME_MARKER};
pub use scene::{
    Environment, Light, Mirror, MirrorFrame, ObjectVolume, RenderDefaults, Room, Scene, Table,
    Viewer,
};
pub use silhouette::mesh_silhouette;
pub use validate::{MAX_DEPTH, MAX_LENGTH_M, MAX_RADIANCE};
pub use views::{viewer_direction, virtual_camera, View, ViewKind, ViewSet};
pub use visibility::{vertex_visibility, SeenVertex};
