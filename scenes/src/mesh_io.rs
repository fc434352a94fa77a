//! Reading triangle meshes from PLY and OBJ files into [`TriangleMesh`].
//!
//! - PLY (ASCII, binary little- or big-endian) through `ply-rs-bw`: positions `x y z` of any
//!   numeric type; vertex colours `red green blue` or `r g b`; faces `vertex_indices` or
//!   `vertex_index`, polygons fan-triangulated.
//! - OBJ through `tobj`, including the `v x y z r g b` vertex-colour extension; all objects and
//!   groups of the file are merged into one mesh.
//!
//! Colour conventions (the mesh stores sRGB-encoded values in [0, 1]):
//! integer colours are sRGB divided by their type's maximum (255 for `uchar`); float colours
//! named `red green blue` are sRGB values in [0, 1] (MeshLab, Open3D); float colours named
//! `r g b` are linear, as Mitsuba 3 reads them and as [`PlyColors::LinearFloat`] writes them,
//! and are encoded to sRGB on reading. OBJ colours are sRGB values, as
//! [`TriangleMesh::write_obj`] writes them.
//!
//! Every error names the file and says what is wrong; the mesh is checked with
//! [`TriangleMesh::validate`] before it is returned.
//!
//! [`PlyColors::LinearFloat`]: crate::mesh::PlyColors::LinearFloat

use crate::mesh::{linear_to_srgb, TriangleMesh};
use crate::print_frame::PrintFrame;
use glam::Vec3;
use ply_rs_bw::parser::Parser;
use ply_rs_bw::ply::{Property, PropertyAccess, PropertyAccessResult};
use std::io::{BufRead, BufReader, Read};
use std::path::{Path, PathBuf};

/// Why a mesh file could not be read.
#[derive(Debug, thiserror::Error)]
pub enum MeshError {
    #[error("{path}: cannot read mesh file")]
    Io {
        path: PathBuf,
        #[source]
        source: std::io::Error,
    },
    #[error("{path}: unknown mesh format (extension `{extension}`); expected .ply, .obj or .3mf")]
    UnknownFormat { path: PathBuf, extension: String },
    #[error("{path}: VRML files are written for printers but not read back; render the .3mf, .ply or .obj export instead")]
    VrmlNotRead { path: PathBuf },
    /// A mesh without a recorded print frame that is far too big for the scene: most likely
    /// millimetres read as metres.
    #[error("{path}: the mesh is {size:.3} units across but the scene's design volume is {extent} m; it looks like millimetres without a recorded unit. Render the design's design.ply, a file written by `mia export` (which records its unit), or use --fit to scale it into the design volume")]
    UnitsUnknown {
        path: PathBuf,
        size: f32,
        extent: f32,
    },
    /// The file is truncated or malformed, or lacks required data.
    #[error("{path}: {message}")]
    Malformed { path: PathBuf, message: String },
    /// The file parsed but the mesh is unusable (index out of range, NaN vertex, empty).
    #[error("{path}: invalid mesh: {message}")]
    Invalid { path: PathBuf, message: String },
}

/// How many leading bytes of a PLY/OBJ file are searched for a recorded print frame.
const FRAME_SEARCH_BYTES: u64 = 4096;

/// Reads a PLY, OBJ or 3MF file (chosen by extension, case-insensitive) and validates it.
///
/// The mesh is returned in scene coordinates. A file written by `mia export` (millimetres,
/// z up) records its [`PrintFrame`] (3MF metadata, a comment line in PLY/OBJ) and is converted
/// back; a PLY/OBJ without that line is taken as scene coordinates, as the design writes
/// them; a 3MF without it is refused (see [`crate::read_3mf`]).
pub fn read_mesh(path: &Path) -> Result<TriangleMesh, MeshError> {
    let extension = path
        .extension()
        .map(|e| e.to_string_lossy().to_ascii_lowercase())
        .unwrap_or_default();
    match extension.as_str() {
        "3mf" => {
            let mesh = crate::mesh_3mf_read::read_3mf(path)?;
            return validated(mesh, path);
        }
        "wrl" | "vrml" => {
            return Err(MeshError::VrmlNotRead {
                path: path.to_path_buf(),
            })
        }
        _ => {}
    }
    let file = std::fs::File::open(path).map_err(|source| MeshError::Io {
        path: path.to_path_buf(),
        source,
    })?;
    let mut reader = BufReader::new(file);
    let mesh = match extension.as_str() {
        "ply" => read_ply_from(&mut reader, path)?,
        "obj" => read_obj_from(&mut reader, path)?,
        _ => {
            return Err(MeshError::UnknownFormat {
                path: path.to_path_buf(),
                extension,
            })
        }
    };
    let mut mesh = mesh;
    if let Some(frame) = recorded_frame(path)? {
        for p in &mut mesh.positions {
            *p = frame.to_scene(*p);
        }
    }
    validated(mesh, path)
}

/// A scene-coordinate mesh is at most this many design volumes across (millimetres read as
/// metres are a thousand).
const MAX_SIZE_IN_VOLUMES: f32 = 30.0;

/// [`read_mesh`] for rendering in a scene whose design volume is `extent` metres across:
/// refuses a mesh that is far too big to be in metres, unless `fit` (the caller scales it
/// into the design volume anyway). Files with a recorded frame are converted before.
pub fn read_scene_mesh(path: &Path, extent: f32, fit: bool) -> Result<TriangleMesh, MeshError> {
    let mesh = read_mesh(path)?;
    if !fit {
        let (lo, hi) = mesh.bounds().expect("a validated mesh has vertices");
        let size = (hi - lo).max_element();
        if size > MAX_SIZE_IN_VOLUMES * extent {
            return Err(MeshError::UnitsUnknown {
                path: path.to_path_buf(),
                size,
                extent,
            });
        }
    }
    Ok(mesh)
}

fn validated(mesh: TriangleMesh, path: &Path) -> Result<TriangleMesh, MeshError> {
    mesh.validate().map_err(|defect| MeshError::Invalid {
        path: path.to_path_buf(),
        message: defect.to_string(),
    })?;
    Ok(mesh)
}

/// The print frame recorded in the first bytes of a PLY/OBJ file, if any.
fn recorded_frame(path: &Path) -> Result<Option<PrintFrame>, MeshError> {
    let io_err = |source| MeshError::Io {
        path: path.to_path_buf(),
        source,
    };
    let mut head = Vec::new();
    std::fs::File::open(path)
        .map_err(io_err)?
        .take(FRAME_SEARCH_BYTES)
        .read_to_end(&mut head)
        .map_err(io_err)?;
    PrintFrame::find_in(&head)
        .transpose()
        .map_err(|e| malformed(path, e.to_string()))
}

/// How a colour property is stored, which decides how it is converted to sRGB in [0, 1].
#[derive(Debug, Clone, Copy, PartialEq)]
enum ColourEncoding {
    /// Integer sRGB divided by this maximum.
    Integer(f32),
    /// Float sRGB in [0, 1].
    SrgbFloat,
    /// Float linear in [0, 1].
    LinearFloat,
}

#[derive(Debug, Default)]
struct PlyVertex {
    p: [f64; 3],
    seen: u8,
    c: [f32; 3],
    c_seen: u8,
    encoding: Option<ColourEncoding>,
}

fn scalar(p: &Property) -> Option<(f64, Option<f32>)> {
    // Returns the value and, for integer types, the type's maximum (for colour scaling).
    Some(match *p {
        Property::Char(v) => (v as f64, Some(i8::MAX as f32)),
        Property::UChar(v) => (v as f64, Some(u8::MAX as f32)),
        Property::Short(v) => (v as f64, Some(i16::MAX as f32)),
        Property::UShort(v) => (v as f64, Some(u16::MAX as f32)),
        Property::Int(v) => (v as f64, Some(i32::MAX as f32)),
        Property::UInt(v) => (v as f64, Some(u32::MAX as f32)),
        Property::Float(v) => (v as f64, None),
        Property::Double(v) => (v, None),
        _ => return None,
    })
}

impl PropertyAccess for PlyVertex {
    fn new() -> Self {
        PlyVertex::default()
    }
    fn set_property(&mut self, key: &str, property: Property) -> PropertyAccessResult {
        let axis = match key {
            "x" => Some(0),
            "y" => Some(1),
            "z" => Some(2),
            _ => None,
        };
        if let Some(axis) = axis {
            return match scalar(&property) {
                Some((v, _)) => {
                    self.p[axis] = v;
                    self.seen |= 1 << axis;
                    PropertyAccessResult::Set
                }
                None => PropertyAccessResult::UnsupportedType,
            };
        }
        let (channel, long_name) = match key {
            "red" => (0, true),
            "green" => (1, true),
            "blue" => (2, true),
            "r" => (0, false),
            "g" => (1, false),
            "b" => (2, false),
            _ => return PropertyAccessResult::Ignored,
        };
        match scalar(&property) {
            Some((v, max)) => {
                let encoding = match (max, long_name) {
                    (Some(m), _) => ColourEncoding::Integer(m),
                    (None, true) => ColourEncoding::SrgbFloat,
                    (None, false) => ColourEncoding::LinearFloat,
                };
                self.encoding = Some(encoding);
                self.c[channel] = v as f32;
                self.c_seen |= 1 << channel;
                PropertyAccessResult::Set
            }
            None => PropertyAccessResult::UnsupportedType,
        }
    }
}

#[derive(Debug, Default)]
struct PlyFace {
    indices: Vec<i64>,
    seen: bool,
}

impl PropertyAccess for PlyFace {
    fn new() -> Self {
        PlyFace::default()
    }
    fn set_property(&mut self, key: &str, property: Property) -> PropertyAccessResult {
        if key != "vertex_indices" && key != "vertex_index" {
            return PropertyAccessResult::Ignored;
        }
        self.indices = match property {
            Property::ListChar(v) => v.into_iter().map(i64::from).collect(),
            Property::ListUChar(v) => v.into_iter().map(i64::from).collect(),
            Property::ListShort(v) => v.into_iter().map(i64::from).collect(),
            Property::ListUShort(v) => v.into_iter().map(i64::from).collect(),
            Property::ListInt(v) => v.into_iter().map(i64::from).collect(),
            Property::ListUInt(v) => v.into_iter().map(i64::from).collect(),
            _ => return PropertyAccessResult::UnsupportedType,
        };
        self.seen = true;
        PropertyAccessResult::Set
    }
}

fn malformed(path: &Path, message: impl Into<String>) -> MeshError {
    MeshError::Malformed {
        path: path.to_path_buf(),
        message: message.into(),
    }
}

fn invalid(path: &Path, message: impl Into<String>) -> MeshError {
    MeshError::Invalid {
        path: path.to_path_buf(),
        message: message.into(),
    }
}

/// The PLY parser's message for people: its first line (for example `Line 3: Couldn't parse
/// line.`) and the offending text, without the grammar's internals (`ParseError { location:
/// LineCol … }`) that ply-rs-bw appends on further lines.
fn ply_message(e: &ply_rs_bw::parser::ParseError) -> String {
    let text = e.to_string();
    let mut lines = text.lines();
    let mut out = lines.next().unwrap_or_default().trim().to_string();
    let quoted = lines.map(str::trim).find_map(|l| {
        l.strip_prefix("String: ")
            .or_else(|| l.strip_prefix("Value: "))
    });
    if let Some(q) = quoted {
        let q = q.trim().trim_matches('\'').trim();
        let short: String = q.chars().take(60).collect();
        let more = if q.chars().count() > 60 { "…" } else { "" };
        out.push_str(&format!(" (text: `{short}{more}`)"));
    }
    out
}

/// Reads a PLY stream; `path` is used in messages only.
pub fn read_ply_from<R: BufRead>(source: R, path: &Path) -> Result<TriangleMesh, MeshError> {
    let mut reader = ply_rs_bw::parser::Reader::new(source);
    let vertex_parser = Parser::<PlyVertex>::new();
    let face_parser = Parser::<PlyFace>::new();
    let header = vertex_parser
        .read_header(&mut reader)
        .map_err(|e| malformed(path, format!("malformed PLY header: {}", ply_message(&e))))?;
    let mut vertices: Option<Vec<PlyVertex>> = None;
    let mut faces: Option<Vec<PlyFace>> = None;
    for element in header.elements.values() {
        // An element without properties takes no bytes: a huge count of them would be read
        // (and stored) forever (fuzz input fuzz/artifacts/ply/timeout-5349eb4b…).
        if element.count > 0 && element.properties.is_empty() {
            return Err(malformed(
                path,
                format!(
                    "PLY element `{}` declares {} entries but no properties",
                    element.name, element.count
                ),
            ));
        }
        let what = |e: ply_rs_bw::parser::ParseError| {
            malformed(
                path,
                format!(
                    "truncated or malformed PLY data in element `{}` ({} declared): {}",
                    element.name,
                    element.count,
                    ply_message(&e)
                ),
            )
        };
        match element.name.as_str() {
            "vertex" => {
                vertices = Some(
                    vertex_parser
                        .read_payload_for_element(&mut reader, element, &header)
                        .map_err(what)?,
                )
            }
            "face" => {
                faces = Some(
                    face_parser
                        .read_payload_for_element(&mut reader, element, &header)
                        .map_err(what)?,
                )
            }
            _ => {
                // Other elements (edges, materials) are read and dropped, so that the ones
                // after them are found at the right offset.
                Parser::<ply_rs_bw::ply::DefaultElement>::new()
                    .read_payload_for_element(&mut reader, element, &header)
                    .map_err(what)?;
            }
        }
    }
    let vertices = vertices.ok_or_else(|| malformed(path, "PLY file has no `vertex` element"))?;
    let faces = faces.ok_or_else(|| malformed(path, "PLY file has no `face` element"))?;

    let mut positions = Vec::with_capacity(vertices.len());
    let first_encoding = vertices.first().and_then(|v| v.encoding);
    let mut colours = first_encoding.map(|_| Vec::with_capacity(vertices.len()));
    for (i, v) in vertices.iter().enumerate() {
        if v.seen != 0b111 {
            return Err(malformed(
                path,
                format!("vertex {i} lacks one of the properties x, y, z"),
            ));
        }
        positions.push(Vec3::new(v.p[0] as f32, v.p[1] as f32, v.p[2] as f32));
        if let (Some(colours), Some(encoding)) = (&mut colours, first_encoding) {
            if v.c_seen != 0b111 {
                return Err(malformed(
                    path,
                    format!("vertex {i} has only some of its colour channels"),
                ));
            }
            colours.push(v.c.map(|x| match encoding {
                ColourEncoding::Integer(max) => x / max,
                ColourEncoding::SrgbFloat => x,
                ColourEncoding::LinearFloat => linear_to_srgb(x),
            }));
        }
    }
    let n = positions.len() as i64;
    let mut triangles = Vec::with_capacity(faces.len());
    for (i, f) in faces.iter().enumerate() {
        if !f.seen {
            return Err(malformed(
                path,
                format!("face {i} has no `vertex_indices` or `vertex_index` list"),
            ));
        }
        if f.indices.len() < 3 {
            return Err(invalid(
                path,
                format!(
                    "face {i} has {} vertices; at least 3 are needed",
                    f.indices.len()
                ),
            ));
        }
        if let Some(&bad) = f.indices.iter().find(|&&x| x < 0 || x >= n) {
            return Err(invalid(
                path,
                format!("face {i} refers to vertex {bad} but the file has only {n} vertices"),
            ));
        }
        // Fan triangulation keeps the polygon's winding.
        for k in 1..f.indices.len() - 1 {
            triangles.push([
                f.indices[0] as u32,
                f.indices[k] as u32,
                f.indices[k + 1] as u32,
            ]);
        }
    }
    Ok(TriangleMesh {
        positions,
        colours,
        triangles,
    })
}

/// Reads an OBJ stream (materials are not loaded); `path` is used in messages only.
pub fn read_obj_from<R: BufRead>(source: &mut R, path: &Path) -> Result<TriangleMesh, MeshError> {
    let mut bytes = Vec::new();
    source.read_to_end(&mut bytes).map_err(|e| MeshError::Io {
        path: path.to_path_buf(),
        source: e,
    })?;
    if let Some(problem) = crate::obj_indices::bad_face_index(&String::from_utf8_lossy(&bytes)) {
        return Err(malformed(path, format!("malformed OBJ file: {problem}")));
    }
    let source = &mut bytes.as_slice();
    let options = tobj::LoadOptions {
        triangulate: true,
        ignore_points: true,
        ignore_lines: true,
        ..Default::default()
    };
    let (models, _) = tobj::load_obj_buf(source, &options, |_| {
        Err(tobj::LoadError::MaterialParseError)
    })
    .map_err(|e| malformed(path, format!("malformed OBJ file: {e}")))?;
    let mut mesh = TriangleMesh::default();
    let any_colour = models.iter().any(|m| !m.mesh.vertex_color.is_empty());
    let mut colours = Vec::new();
    for model in &models {
        let m = &model.mesh;
        let offset = mesh.positions.len() as u32;
        let count = m.positions.len() / 3;
        mesh.positions.extend(
            m.positions
                .chunks_exact(3)
                .map(|p| Vec3::new(p[0], p[1], p[2])),
        );
        if any_colour {
            if m.vertex_color.len() != m.positions.len() {
                return Err(malformed(
                    path,
                    format!(
                        "object `{}` mixes vertices with and without colours",
                        model.name
                    ),
                ));
            }
            colours.extend(m.vertex_color.chunks_exact(3).map(|c| [c[0], c[1], c[2]]));
        }
        if m.indices.len() % 3 != 0 {
            return Err(malformed(
                path,
                format!("object `{}` has an incomplete face", model.name),
            ));
        }
        for t in m.indices.chunks_exact(3) {
            if let Some(&bad) = t.iter().find(|&&x| x as usize >= count) {
                return Err(invalid(
                    path,
                    format!("a face refers to vertex {bad} beyond the {count} vertices"),
                ));
            }
            mesh.triangles
                .push([t[0] + offset, t[1] + offset, t[2] + offset]);
        }
    }
    if any_colour {
        mesh.colours = Some(colours);
    }
    Ok(mesh)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::mesh::PlyColours;

    fn sample_mesh() -> TriangleMesh {
        let mut m = TriangleMesh::cuboid(
            Vec3::new(-0.01, 0.7, 0.02),
            Vec3::new(0.03, 0.75, 0.05),
            Some([0.2, 0.4, 0.6]),
        );
        // Distinct colours per vertex, on the uchar grid so 8-bit storage is exact.
        m.colours = Some(
            (0..m.positions.len())
                .map(|i| {
                    [
                        (i * 30) as f32 / 255.0,
                        (255 - i * 20) as f32 / 255.0,
                        128.0 / 255.0,
                    ]
                })
                .collect(),
        );
        m
    }

    /// Same triangles (as corner positions, in order) and same corner colours.
    fn assert_same_geometry(a: &TriangleMesh, b: &TriangleMesh, colour_tol: f32) {
        assert_eq!(a.triangle_count(), b.triangle_count());
        for i in 0..a.triangle_count() {
            let (ta, tb) = (a.triangle(i), b.triangle(i));
            for k in 0..3 {
                assert!((ta[k] - tb[k]).length() < 1e-6, "triangle {i} corner {k}");
                if let (Some(ca), Some(cb)) = (&a.colours, &b.colours) {
                    let (ca, cb) = (
                        ca[a.triangles[i][k] as usize],
                        cb[b.triangles[i][k] as usize],
                    );
                    for c in 0..3 {
                        assert!((ca[c] - cb[c]).abs() <= colour_tol, "{ca:?} vs {cb:?}");
                    }
                }
            }
        }
        assert_eq!(a.colours.is_some(), b.colours.is_some());
    }

    #[test]
    fn ply_round_trip_uchar_and_float() {
        let dir = tempfile::tempdir().unwrap();
        let m = sample_mesh();
        let p = dir.path().join("m.ply");
        m.write_ply(&p, PlyColours::SrgbUchar).unwrap();
        let back = read_mesh(&p).unwrap();
        assert_eq!(back.positions, m.positions);
        assert_eq!(back.triangles, m.triangles);
        assert_same_geometry(&m, &back, 1e-6);

        let p = dir.path().join("lin.PLY");
        m.write_ply(&p, PlyColours::LinearFloat).unwrap();
        let back = read_mesh(&p).unwrap();
        assert_same_geometry(&m, &back, 1e-5);
    }

    #[test]
    fn obj_round_trip_with_and_without_colours() {
        let dir = tempfile::tempdir().unwrap();
        let m = sample_mesh();
        let p = dir.path().join("m.obj");
        m.write_obj(&p).unwrap();
        let back = read_mesh(&p).unwrap();
        // OBJ colours are written with 4 decimals.
        assert_same_geometry(&m, &back, 6e-5);

        let mut plain = m.clone();
        plain.colours = None;
        plain.write_obj(&p).unwrap();
        let back = read_mesh(&p).unwrap();
        assert!(back.colours.is_none());
        assert_same_geometry(&plain, &back, 0.0);
    }

    #[test]
    fn ascii_and_big_endian_ply_with_polygons() {
        let ascii = "ply\nformat ascii 1.0\nelement vertex 4\nproperty double x\nproperty double y\n\
                     property double z\nproperty float red\nproperty float green\nproperty float blue\n\
                     element face 1\nproperty list uchar int vertex_index\nend_header\n\
                     0 0 0 1 0 0\n1 0 0 0 1 0\n1 1 0 0 0 1\n0 1 0 0.5 0.5 0.5\n4 0 1 2 3\n";
        let m = read_ply_from(ascii.as_bytes(), Path::new("a.ply")).unwrap();
        assert_eq!(m.triangles, vec![[0, 1, 2], [0, 2, 3]]);
        assert_eq!(m.colours.as_ref().unwrap()[3], [0.5, 0.5, 0.5]);

        let mut be = b"ply\nformat binary_big_endian 1.0\nelement vertex 3\nproperty float x\n\
property float y\nproperty float z\nelement face 1\nproperty list uchar uint vertex_indices\nend_header\n"
            .to_vec();
        for v in [[0.0f32, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 2.0, 0.0]] {
            for x in v {
                be.extend_from_slice(&x.to_be_bytes());
            }
        }
        be.push(3);
        for i in [0u32, 1, 2] {
            be.extend_from_slice(&i.to_be_bytes());
        }
        let m = read_ply_from(&be[..], Path::new("b.ply")).unwrap();
        assert_eq!(m.positions[2], Vec3::new(0.0, 2.0, 0.0));
        assert!(m.colours.is_none());
        assert_eq!(m.triangles, vec![[0, 1, 2]]);
    }

    fn err_of(name: &str, bytes: &[u8]) -> String {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join(name);
        std::fs::write(&p, bytes).unwrap();
        let e = read_mesh(&p).unwrap_err().to_string();
        assert!(e.contains(name), "message must name the file: {e}");
        e
    }

    #[test]
    fn bad_files_are_refused_with_reasons() {
        let m = sample_mesh();
        let mut buf = Vec::new();
        m.write_ply_to(&mut buf, PlyColours::SrgbUchar).unwrap();
        let e = err_of("cut.ply", &buf[..buf.len() - 7]);
        assert!(e.contains("truncated"), "{e}");
        let e = err_of(
            "junk.ply",
            b"ply\nformat ascii 1.0\nelement vertex x\nend_header\n",
        );
        assert!(e.contains("header"), "{e}");

        let header = "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\n\
                      property float z\nelement face 1\nproperty list uchar int vertex_indices\nend_header\n";
        let e = err_of(
            "range.ply",
            format!("{header}0 0 0\n1 0 0\n0 1 0\n3 0 1 7\n").as_bytes(),
        );
        assert!(e.contains("vertex 7"), "{e}");
        let mut nan = sample_mesh();
        nan.positions[1].x = f32::NAN;
        let mut buf = Vec::new();
        nan.write_ply_to(&mut buf, PlyColours::SrgbUchar).unwrap();
        let e = err_of("nan.ply", &buf);
        assert!(e.contains("vertex 1") && e.contains("non-finite"), "{e}");
        let empty = "ply\nformat ascii 1.0\nelement vertex 0\nproperty float x\nproperty float y\n\
                     property float z\nelement face 0\nproperty list uchar int vertex_indices\nend_header\n";
        let e = err_of("empty.ply", empty.as_bytes());
        assert!(e.contains("empty"), "{e}");

        let e = err_of("bad.obj", b"v 0 0 0\nv 1 0\nv 0 1 0\nf 1 2 3\n");
        assert!(e.contains("malformed OBJ"), "{e}");
        let e = err_of("range.obj", b"v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 9\n");
        assert!(e.contains("face index 9 names no `v`"), "{e}");
        let e = err_of("nan.obj", b"v 0 0 0\nv NaN 0 0\nv 0 1 0\nf 1 2 3\n");
        assert!(e.contains("non-finite"), "{e}");
        let e = err_of("empty.obj", b"# nothing\n");
        assert!(e.contains("empty"), "{e}");
        let e = err_of("m.stl", b"solid");
        assert!(e.contains("unknown mesh format"), "{e}");
        let e = err_of("m.wrl", b"#VRML V2.0 utf8\n");
        assert!(e.contains("VRML"), "{e}");
    }

    #[test]
    fn millimetres_without_a_frame_are_refused_for_a_scene() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("mm.obj");
        TriangleMesh::cuboid(Vec3::ZERO, Vec3::splat(60.0), None)
            .write_obj(&p)
            .unwrap();
        let e = read_scene_mesh(&p, 0.07, false).unwrap_err().to_string();
        assert!(e.contains("mm.obj") && e.contains("millimetres"), "{e}");
        read_scene_mesh(&p, 0.07, true).unwrap();
        let p = dir.path().join("m.obj");
        TriangleMesh::cuboid(Vec3::ZERO, Vec3::splat(0.06), None)
            .write_obj(&p)
            .unwrap();
        read_scene_mesh(&p, 0.07, false).unwrap();
    }
}
