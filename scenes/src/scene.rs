//! The scene description and its TOML loading and validation.
//!
//! Unknown keys, missing fields and wrong types are refused by the TOML parser (with line and
//! column); values that parse but make no physical sense are refused by [`Scene::validate`],
//! which names every bad field (with its line, found in the source text).

use crate::camera::Projection;
use crate::error::{FieldProblem, SceneError};
use crate::geometry::MirrorPlane;
use crate::validate::{find_line, Validator, MAX_DEPTH};
use glam::Vec3;
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};

fn default_reflectance() -> [f32; 3] {
    [0.9, 0.9, 0.9]
}
fn default_black() -> [f32; 3] {
    [0.02, 0.02, 0.02]
}
fn default_image_size() -> [u32; 2] {
    [256, 256]
}
fn default_angles() -> usize {
    5
}
fn default_spp() -> u32 {
    64
}
fn default_max_depth() -> u32 {
    8
}
fn default_thickness() -> f32 {
    0.03
}
fn default_grey() -> [f32; 3] {
    [0.5, 0.5, 0.5]
}

/// The circular mirror (DESIGN.md §3).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Mirror {
    /// Centre of the reflecting disk, metres.
    pub center: Vec3,
    /// Normal pointing towards the viewer; normalised on load.
    pub normal: Vec3,
    /// Radius of the reflecting disk, metres.
    pub radius: f32,
    /// RGB reflectance of the mirror (linear), default 0.9.
    #[serde(default = "default_reflectance")]
    pub reflectance: [f32; 3],
    /// Diffuse colour of the mirror's back side (linear RGB), default near black.
    #[serde(default = "default_black")]
    #[serde(rename = "back_color")]
    pub back_colour: [f32; 3],
    /// Optional diffuse ring around the disk.
    #[serde(default)]
    pub frame: Option<MirrorFrame>,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MirrorFrame {
    /// Width of the ring outside the reflecting disk, metres.
    pub width: f32,
    /// Diffuse colour (linear RGB).
    #[serde(rename = "color")]
    pub colour: [f32; 3],
}

/// The design volume: a cube of side `extent` centred at `center`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ObjectVolume {
    pub center: Vec3,
    /// Side of the cube, metres.
    pub extent: f32,
}

impl ObjectVolume {
    pub fn min(&self) -> Vec3 {
        self.center - Vec3::splat(self.extent * 0.5)
    }
    pub fn max(&self) -> Vec3 {
        self.center + Vec3::splat(self.extent * 0.5)
    }
    pub fn corners(&self) -> [Vec3; 8] {
        let (a, b) = (self.min(), self.max());
        std::array::from_fn(|i| {
            Vec3::new(
                if i & 1 == 0 { a.x } else { b.x },
                if i & 2 == 0 { a.y } else { b.y },
                if i & 4 == 0 { a.z } else { b.z },
            )
        })
    }
}

/// Where the viewer may stand (DESIGN.md §3).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Viewer {
    /// Distance from the camera to the object's centre, metres.
    pub distance: f32,
    /// Elevation range [θ1, θ2] in degrees above the horizontal.
    pub elevation: [f32; 2],
    /// Azimuth range [φ1, φ2] in degrees about +y; 0 is straight in front of the mirror.
    pub azimuth: [f32; 2],
    /// Width in metres that a target image covers at the point its view looks at.
    pub frame: f32,
    #[serde(default)]
    pub projection: Projection,
    /// Image width and height in pixels.
    #[serde(default = "default_image_size")]
    pub image_size: [u32; 2],
    /// Horizontal direction of azimuth 0 (from the object towards the viewer). Default: the
    /// horizontal part of the mirror normal, or +z when the mirror lies flat.
    #[serde(default)]
    pub front: Option<Vec3>,
    /// Default number of sampled viewer angles (K).
    #[serde(default = "default_angles")]
    pub angles: usize,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Room {
    /// Inner corner with the smallest coordinates (the floor is at `min.y`).
    pub min: Vec3,
    pub max: Vec3,
    #[serde(default = "default_grey")]
    #[serde(rename = "floor_color")]
    pub floor_colour: [f32; 3],
    #[serde(default = "default_grey")]
    #[serde(rename = "wall_color")]
    pub wall_colour: [f32; 3],
    #[serde(default = "default_grey")]
    #[serde(rename = "ceiling_color")]
    pub ceiling_colour: [f32; 3],
}

/// A table: a box whose top face is centred at `top_center`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Table {
    pub top_center: Vec3,
    /// Size of the top along x and z, metres.
    pub size: [f32; 2],
    /// Thickness of the top slab, metres.
    #[serde(default = "default_thickness")]
    pub thickness: f32,
    #[serde(rename = "color")]
    pub colour: [f32; 3],
}

/// A one-sided rectangular area light.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Light {
    pub center: Vec3,
    /// Width and height of the rectangle, metres.
    pub size: [f32; 2],
    /// Direction the light emits towards; normalised on load.
    pub normal: Vec3,
    /// Direction of the rectangle's height side (projected to be orthogonal to the normal).
    /// Default +y, or +z for lights facing straight up or down.
    #[serde(default)]
    pub up: Option<Vec3>,
    /// Emitted radiance, linear RGB (W·sr⁻¹·m⁻² per channel).
    pub radiance: [f32; 3],
}

impl Light {
    /// Unit vectors along the width (`u`) and height (`v`) and the normal, with u × v = n.
    pub fn frame(&self) -> (Vec3, Vec3, Vec3) {
        let n = self.normal.normalize();
        let up = self
            .up
            .unwrap_or(if n.y.abs() > 0.99 { Vec3::Z } else { Vec3::Y });
        let u = up.cross(n).normalize();
        let v = n.cross(u);
        (u, v, n)
    }

    pub fn area(&self) -> f32 {
        self.size[0] * self.size[1]
    }

    /// The four corners, counter-clockwise seen from the lit side.
    pub fn corners(&self) -> [Vec3; 4] {
        let (u, v, _) = self.frame();
        let hu = u * self.size[0] * 0.5;
        let hv = v * self.size[1] * 0.5;
        [
            self.center - hu - hv,
            self.center + hu - hv,
            self.center + hu + hv,
            self.center - hu + hv,
        ]
    }
}

/// A constant environment seen by rays that leave the scene.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Environment {
    pub radiance: [f32; 3],
}

/// Defaults for renders of this scene; the command line overrides them.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RenderDefaults {
    /// Samples per pixel.
    #[serde(default = "default_spp")]
    pub spp: u32,
    /// Longest path in segments, the camera ray counting as the first (Mitsuba 3's meaning).
    #[serde(default = "default_max_depth")]
    pub max_depth: u32,
    /// Seed of every random choice of a render.
    #[serde(default)]
    pub seed: u64,
    /// Exposure in stops for PNG previews; absent means automatic.
    #[serde(default)]
    pub exposure: Option<f32>,
}

impl Default for RenderDefaults {
    fn default() -> Self {
        RenderDefaults {
            spp: default_spp(),
            max_depth: default_max_depth(),
            seed: 0,
            exposure: None,
        }
    }
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Scene {
    /// Human-readable name; defaults to the file stem.
    #[serde(default)]
    pub name: Option<String>,
    pub mirror: Mirror,
    pub object: ObjectVolume,
    pub viewer: Viewer,
    #[serde(default)]
    pub room: Option<Room>,
    #[serde(default)]
    pub table: Option<Table>,
    #[serde(default)]
    pub lights: Vec<Light>,
    #[serde(default)]
    pub environment: Option<Environment>,
    #[serde(default)]
    pub render: RenderDefaults,
    /// The file the scene was loaded from (not part of the file format).
    #[serde(skip)]
    pub source: Option<PathBuf>,
}

impl Scene {
    /// Loads, validates and normalises a scene file.
    pub fn load(path: &Path) -> Result<Scene, SceneError> {
        let text = std::fs::read_to_string(path).map_err(|source| SceneError::Io {
            path: path.to_path_buf(),
            source,
        })?;
        let mut scene = Scene::parse(&text, path)?;
        scene.source = Some(path.to_path_buf());
        if scene.name.is_none() {
            scene.name = path.file_stem().map(|s| s.to_string_lossy().into_owned());
        }
        Ok(scene)
    }

    /// Parses and validates scene text; `path` is used in messages only.
    pub fn parse(text: &str, path: &Path) -> Result<Scene, SceneError> {
        let mut scene: Scene = toml::from_str(text).map_err(|e| SceneError::Parse {
            path: path.to_path_buf(),
            message: e.to_string().trim_end().to_string(),
        })?;
        let problems = scene.validate();
        if !problems.is_empty() {
            let problems = problems
                .into_iter()
                .map(|(field, message)| FieldProblem {
                    line: find_line(text, &field),
                    field,
                    message,
                })
                .collect();
            return Err(SceneError::Invalid {
                path: path.to_path_buf(),
                problems,
            });
        }
        scene.normalise();
        Ok(scene)
    }

    /// Serialises the scene back to TOML (normalised values).
    pub fn to_toml(&self) -> String {
        toml::to_string_pretty(self).unwrap_or_default()
    }

    fn normalise(&mut self) {
        self.mirror.normal = self.mirror.normal.normalize();
        for light in &mut self.lights {
            light.normal = light.normal.normalize();
        }
        if let Some(front) = self.viewer.front {
            self.viewer.front = Some(Vec3::new(front.x, 0.0, front.z).normalize());
        }
    }

    /// Every problem as (field, message); empty when the scene is sound.
    pub fn validate(&self) -> Vec<(String, String)> {
        let mut v = Validator::default();
        let m = &self.mirror;
        v.vec3("mirror.center", m.center);
        v.direction("mirror.normal", m.normal);
        v.positive("mirror.radius", m.radius);
        v.colour("mirror.reflectance", m.reflectance, true);
        v.colour("mirror.back_color", m.back_colour, true);
        if let Some(f) = &m.frame {
            v.positive("mirror.frame.width", f.width);
            v.colour("mirror.frame.color", f.colour, true);
        }

        let o = &self.object;
        v.vec3("object.center", o.center);
        v.positive("object.extent", o.extent);
        if v.problems.is_empty() {
            // The cube must lie wholly on the viewer's side of the mirror plane.
            let n = m.normal.normalize();
            let gap = (o.center - m.center).dot(n);
            let half_depth = 0.5 * o.extent * (n.x.abs() + n.y.abs() + n.z.abs());
            if gap - half_depth <= 0.0 {
                v.push(
                    "object.center",
                    format!(
                        "the design volume intersects the mirror plane or lies behind it: its \
                         centre is {:.4} m in front of the plane but the cube reaches {:.4} m \
                         towards it (move it forward or make `object.extent` smaller)",
                        gap, half_depth
                    ),
                );
            }
        }

        let w = &self.viewer;
        v.positive("viewer.distance", w.distance);
        v.range("viewer.elevation", w.elevation, -89.9, 89.9);
        v.range("viewer.azimuth", w.azimuth, -180.0, 180.0);
        v.positive("viewer.frame", w.frame);
        for (i, &s) in w.image_size.iter().enumerate() {
            if s == 0 || s > 16384 {
                v.push(
                    "viewer.image_size",
                    format!("entry {} is {}: image sizes must be 1..=16384 pixels", i, s),
                );
            }
        }
        if w.angles == 0 {
            v.push("viewer.angles", "must be at least 1".into());
        }
        if let Some(front) = w.front {
            v.vec3("viewer.front", front);
            if Vec3::new(front.x, 0.0, front.z).length() < 1e-6 {
                v.push(
                    "viewer.front",
                    "must have a horizontal component (it is the direction of azimuth 0)".into(),
                );
            }
        }
        if w.distance.is_finite() && o.extent.is_finite() && w.distance <= o.extent {
            v.push(
                "viewer.distance",
                format!(
                    "{} m puts the camera inside or next to the {} m design volume",
                    w.distance, o.extent
                ),
            );
        }

        if let Some(r) = &self.room {
            v.vec3("room.min", r.min);
            v.vec3("room.max", r.max);
            if (0..3).any(|i| r.min[i] >= r.max[i]) {
                v.push(
                    "room.max",
                    format!(
                        "must exceed room.min on every axis ({:?} vs {:?})",
                        r.max.to_array(),
                        r.min.to_array()
                    ),
                );
            }
            v.colour("room.floor_color", r.floor_colour, true);
            v.colour("room.wall_color", r.wall_colour, true);
            v.colour("room.ceiling_color", r.ceiling_colour, true);
        }
        if let Some(t) = &self.table {
            v.vec3("table.top_center", t.top_center);
            v.positive("table.size", t.size[0]);
            v.positive("table.size", t.size[1]);
            v.positive("table.thickness", t.thickness);
            v.colour("table.color", t.colour, true);
        }
        for (i, l) in self.lights.iter().enumerate() {
            let p = format!("lights[{i}]");
            v.vec3(&format!("{p}.center"), l.center);
            v.positive(&format!("{p}.size"), l.size[0]);
            v.positive(&format!("{p}.size"), l.size[1]);
            v.direction(&format!("{p}.normal"), l.normal);
            if let Some(up) = l.up {
                v.direction(&format!("{p}.up"), up);
                if up.is_finite()
                    && l.normal.is_finite()
                    && up
                        .normalize_or_zero()
                        .cross(l.normal.normalize_or_zero())
                        .length()
                        < 1e-3
                {
                    v.push(
                        &format!("{p}.up"),
                        "must not be parallel to the normal".into(),
                    );
                }
            }
            v.colour(&format!("{p}.radiance"), l.radiance, false);
        }
        if let Some(e) = &self.environment {
            v.colour("environment.radiance", e.radiance, false);
        }
        if self.lights.is_empty() && self.environment.is_none() {
            v.push(
                "lights",
                "the scene has no light: add a [[lights]] entry or an [environment]".into(),
            );
        }
        let r = &self.render;
        if r.spp == 0 {
            v.push("render.spp", "must be at least 1".into());
        }
        if r.max_depth == 0 || r.max_depth > MAX_DEPTH {
            v.push(
                "render.max_depth",
                format!("{} must lie in 1..={MAX_DEPTH}", r.max_depth),
            );
        }
        if let Some(e) = r.exposure {
            if v.finite("render.exposure", e) && e.abs() > 64.0 {
                v.push(
                    "render.exposure",
                    format!("{e} stops: must lie in [−64, 64]"),
                );
            }
        }
        v.problems
    }

    pub fn mirror_plane(&self) -> MirrorPlane {
        MirrorPlane {
            center: self.mirror.center,
            normal: self.mirror.normal.normalize(),
            radius: self.mirror.radius,
        }
    }

    /// Horizontal unit direction of azimuth 0, from the object towards the viewer.
    pub fn front_axis(&self) -> Vec3 {
        if let Some(f) = self.viewer.front {
            return Vec3::new(f.x, 0.0, f.z).normalize();
        }
        let n = self.mirror.normal;
        let h = Vec3::new(n.x, 0.0, n.z);
        if h.length() > 1e-4 {
            h.normalize()
        } else {
            Vec3::Z
        }
    }

    /// A short name for messages and reports.
    pub fn display_name(&self) -> String {
        self.name.clone().unwrap_or_else(|| "scene".into())
    }
}

#[cfg(test)]
mod load_tests {
    use super::*;

    #[test]
    fn default_scene_loads_and_normalises() {
        let mut text = include_str!("../desk_mirror.toml").to_string();
        text = text.replace("normal = [0.0, 0.0, 1.0]", "normal = [0.0, 0.0, 3.0]");
        let s = Scene::parse(&text, Path::new("x.toml")).unwrap();
        assert!((s.mirror.normal.length() - 1.0).abs() < 1e-6);
        assert_eq!(s.lights.len(), 2);
        let round = Scene::parse(&s.to_toml(), Path::new("y.toml")).unwrap();
        assert_eq!(round.mirror, s.mirror);
        assert_eq!(round.viewer, s.viewer);
    }

    #[test]
    fn every_problem_is_listed() {
        let text = include_str!("../desk_mirror.toml")
            .replace("radius = 0.10", "radius = -1.0")
            .replace("extent = 0.07", "extent = inf");
        let err = Scene::parse(&text, Path::new("bad.toml")).unwrap_err();
        let fields = err.fields();
        assert!(fields.contains(&"mirror.radius".to_string()), "{fields:?}");
        assert!(fields.contains(&"object.extent".to_string()), "{fields:?}");
        assert!(err.to_string().contains("bad.toml:"));
    }

    #[test]
    fn light_frame_is_right_handed() {
        let s = Scene::parse(include_str!("../desk_mirror.toml"), Path::new("x")).unwrap();
        for l in &s.lights {
            let (u, v, n) = l.frame();
            assert!((u.cross(v) - n).length() < 1e-6);
            let c = l.corners();
            let area = (c[1] - c[0]).cross(c[3] - c[0]).length();
            assert!((area - l.area()).abs() < 1e-5);
        }
    }
}
