//! The triangle mesh every stage exchanges: the optimizer writes it, the path tracer renders
//! it, the metrics measure it. Positions are in scene coordinates (metres); colours are
//! per-vertex sRGB-encoded values in [0, 1], as stored in PLY/OBJ files.

use glam::Vec3;
use std::io::{self, Write};
use std::path::Path;

/// What makes a mesh unusable ([`TriangleMesh::validate`]).
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum MeshDefect {
    #[error("the mesh is empty ({vertices} vertices, {triangles} triangles)")]
    Empty { vertices: usize, triangles: usize },
    #[error("vertex {vertex} has a non-finite coordinate {position:?}")]
    NonFiniteVertex { vertex: usize, position: [f32; 3] },
    #[error("face {face} refers to vertex {indices:?} but the mesh has only {vertices} vertices")]
    IndexOutOfRange {
        face: usize,
        indices: [u32; 3],
        vertices: u32,
    },
    #[error("{colours} colours for {vertices} vertices")]
    ColourCount { colours: usize, vertices: usize },
    #[error("vertex {vertex} has a non-finite colour")]
    NonFiniteColour { vertex: usize },
}

#[derive(Debug, Clone, Default, PartialEq)]
pub struct TriangleMesh {
    pub positions: Vec<Vec3>,
    /// Per-vertex colour, sRGB-encoded, in [0, 1]; `None` for an uncoloured mesh.
    pub colours: Option<Vec<[f32; 3]>>,
    /// Counter-clockwise seen from outside (outward normals by the right-hand rule).
    pub triangles: Vec<[u32; 3]>,
}

/// How vertex colours are stored in a written PLY file.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum PlyColours {
    /// `uchar red, green, blue`, sRGB-encoded 0–255: what slicers and viewers expect.
    SrgbUchar,
    /// `float r, g, b`, decoded to linear: what Mitsuba 3 reads as `vertex_color` without
    /// further conversion.
    LinearFloat,
}

/// sRGB transfer function, decoding an encoded value in [0, 1] to linear.
pub fn srgb_to_linear(c: f32) -> f32 {
    if c <= 0.04045 {
        c / 12.92
    } else {
        ((c + 0.055) / 1.055).powf(2.4)
    }
}

/// sRGB transfer function, encoding a linear value in [0, 1].
pub fn linear_to_srgb(c: f32) -> f32 {
    let c = c.clamp(0.0, 1.0);
    if c <= 0.003_130_8 {
        c * 12.92
    } else {
        1.055 * c.powf(1.0 / 2.4) - 0.055
    }
}

impl TriangleMesh {
    pub fn vertex_count(&self) -> usize {
        self.positions.len()
    }

    pub fn triangle_count(&self) -> usize {
        self.triangles.len()
    }

    /// Axis-aligned bounds (min, max); `None` for a mesh without vertices.
    pub fn bounds(&self) -> Option<(Vec3, Vec3)> {
        let first = *self.positions.first()?;
        Some(
            self.positions
                .iter()
                .fold((first, first), |(lo, hi), &p| (lo.min(p), hi.max(p))),
        )
    }

    /// Corner positions of triangle `i`.
    pub fn triangle(&self, i: usize) -> [Vec3; 3] {
        let [a, b, c] = self.triangles[i];
        [
            self.positions[a as usize],
            self.positions[b as usize],
            self.positions[c as usize],
        ]
    }

    /// Unnormalised normal of triangle `i` (its length is twice the area).
    pub fn face_normal(&self, i: usize) -> Vec3 {
        let [a, b, c] = self.triangle(i);
        (b - a).cross(c - a)
    }

    pub fn surface_area(&self) -> f32 {
        (0..self.triangles.len())
            .map(|i| 0.5 * self.face_normal(i).length())
            .sum()
    }

    /// Signed enclosed volume (positive for a closed, outward-oriented mesh), by the
    /// divergence theorem.
    pub fn signed_volume(&self) -> f64 {
        self.triangles
            .iter()
            .map(|t| {
                let [a, b, c] = t.map(|i| self.positions[i as usize].as_dvec3());
                a.dot(b.cross(c)) / 6.0
            })
            .sum()
    }

    /// Checks indices, finiteness and colour count; the error says what is wrong.
    pub fn validate(&self) -> Result<(), MeshDefect> {
        if self.positions.is_empty() || self.triangles.is_empty() {
            return Err(MeshDefect::Empty {
                vertices: self.positions.len(),
                triangles: self.triangles.len(),
            });
        }
        if let Some(i) = self.positions.iter().position(|p| !p.is_finite()) {
            return Err(MeshDefect::NonFiniteVertex {
                vertex: i,
                position: self.positions[i].to_array(),
            });
        }
        let n = self.positions.len() as u32;
        if let Some((i, t)) = self
            .triangles
            .iter()
            .enumerate()
            .find(|(_, t)| t.iter().any(|&v| v >= n))
        {
            return Err(MeshDefect::IndexOutOfRange {
                face: i,
                indices: *t,
                vertices: n,
            });
        }
        if let Some(colours) = &self.colours {
            if colours.len() != self.positions.len() {
                return Err(MeshDefect::ColourCount {
                    colours: colours.len(),
                    vertices: self.positions.len(),
                });
            }
            if let Some(i) = colours
                .iter()
                .position(|c| !c.iter().all(|x| x.is_finite()))
            {
                return Err(MeshDefect::NonFiniteColour { vertex: i });
            }
        }
        Ok(())
    }

    /// Writes a binary little-endian PLY with float positions, optional vertex colours and
    /// `uint` vertex indices. Written directly rather than through a PLY crate's generic
    /// property maps: the layout is fixed, and streaming it keeps memory flat for big meshes.
    pub fn write_ply(&self, path: &Path, colours: PlyColours) -> io::Result<()> {
        crate::atomic::write_with(path, |w| self.write_ply_to(w, colours))
    }

    pub fn write_ply_to(&self, w: &mut dyn Write, colours: PlyColours) -> io::Result<()> {
        self.write_ply_annotated_to(w, colours, &[])
    }

    /// [`TriangleMesh::write_ply_to`] with further header `comment` lines (one per entry).
    pub fn write_ply_annotated_to(
        &self,
        w: &mut dyn Write,
        colours: PlyColours,
        comments: &[String],
    ) -> io::Result<()> {
        let mut header = String::from("ply\nformat binary_little_endian 1.0\ncomment mia\n");
        for c in comments {
            header.push_str(&format!("comment {c}\n"));
        }
        header.push_str(&format!("element vertex {}\n", self.positions.len()));
        header.push_str("property float x\nproperty float y\nproperty float z\n");
        if self.colours.is_some() {
            match colours {
                PlyColours::SrgbUchar => header
                    .push_str("property uchar red\nproperty uchar green\nproperty uchar blue\n"),
                PlyColours::LinearFloat => {
                    header.push_str("property float r\nproperty float g\nproperty float b\n")
                }
            }
        }
        header.push_str(&format!("element face {}\n", self.triangles.len()));
        header.push_str("property list uchar uint vertex_indices\nend_header\n");
        w.write_all(header.as_bytes())?;
        for (i, p) in self.positions.iter().enumerate() {
            for x in p.to_array() {
                w.write_all(&x.to_le_bytes())?;
            }
            if let Some(c) = &self.colours {
                match colours {
                    PlyColours::SrgbUchar => {
                        w.write_all(&c[i].map(|x| (x.clamp(0.0, 1.0) * 255.0).round() as u8))?
                    }
                    PlyColours::LinearFloat => {
                        for x in c[i] {
                            w.write_all(&srgb_to_linear(x.clamp(0.0, 1.0)).to_le_bytes())?;
                        }
                    }
                }
            }
        }
        for t in &self.triangles {
            w.write_all(&[3u8])?;
            for v in t {
                w.write_all(&v.to_le_bytes())?;
            }
        }
        Ok(())
    }

    /// Writes a Wavefront OBJ with the common `v x y z r g b` vertex-colour extension.
    pub fn write_obj(&self, path: &Path) -> io::Result<()> {
        crate::atomic::write_with(path, |w| self.write_obj_to(w))
    }

    pub fn write_obj_to(&self, w: &mut dyn Write) -> io::Result<()> {
        self.write_obj_annotated_to(w, &[])
    }

    /// [`TriangleMesh::write_obj_to`] with further `#` comment lines at the top.
    pub fn write_obj_annotated_to(&self, w: &mut dyn Write, comments: &[String]) -> io::Result<()> {
        writeln!(
            w,
            "# mia mesh: {} vertices, {} triangles",
            self.positions.len(),
            self.triangles.len()
        )?;
        for c in comments {
            writeln!(w, "# {c}")?;
        }
        for (i, p) in self.positions.iter().enumerate() {
            match &self.colours {
                Some(c) => writeln!(
                    w,
                    "v {} {} {} {:.4} {:.4} {:.4}",
                    p.x, p.y, p.z, c[i][0], c[i][1], c[i][2]
                )?,
                None => writeln!(w, "v {} {} {}", p.x, p.y, p.z)?,
            }
        }
        for t in &self.triangles {
            writeln!(w, "f {} {} {}", t[0] + 1, t[1] + 1, t[2] + 1)?;
        }
        Ok(())
    }

    /// An axis-aligned box as 12 outward-facing triangles (for tests and fixtures).
    pub fn cuboid(min: Vec3, max: Vec3, colour: Option<[f32; 3]>) -> TriangleMesh {
        let positions: Vec<Vec3> = (0..8)
            .map(|i| {
                Vec3::new(
                    if i & 1 == 0 { min.x } else { max.x },
                    if i & 2 == 0 { min.y } else { max.y },
                    if i & 4 == 0 { min.z } else { max.z },
                )
            })
            .collect();
        // Faces as quads (counter-clockwise from outside), split into two triangles each.
        let quads = [
            [0, 4, 6, 2], // -x
            [1, 3, 7, 5], // +x
            [0, 1, 5, 4], // -y
            [2, 6, 7, 3], // +y
            [0, 2, 3, 1], // -z
            [4, 5, 7, 6], // +z
        ];
        let triangles = quads
            .iter()
            .flat_map(|q| [[q[0], q[1], q[2]], [q[0], q[2], q[3]]])
            .collect();
        TriangleMesh {
            colours: colour.map(|c| vec![c; positions.len()]),
            positions,
            triangles,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn cuboid_is_closed_and_outward() {
        let m = TriangleMesh::cuboid(Vec3::ZERO, Vec3::new(1.0, 2.0, 3.0), None);
        assert!((m.signed_volume() - 6.0).abs() < 1e-9);
        assert!((m.surface_area() - 22.0).abs() < 1e-5);
        m.validate().unwrap();
    }

    #[test]
    fn validate_names_the_problem() {
        let mut m = TriangleMesh::cuboid(Vec3::ZERO, Vec3::ONE, Some([1.0, 0.0, 0.0]));
        m.triangles[3][1] = 99;
        assert!(m.validate().unwrap_err().to_string().contains("face 3"));
        let mut m = TriangleMesh::cuboid(Vec3::ZERO, Vec3::ONE, None);
        m.positions[2].y = f32::NAN;
        assert!(m.validate().unwrap_err().to_string().contains("vertex 2"));
        assert!(TriangleMesh::default()
            .validate()
            .unwrap_err()
            .to_string()
            .contains("empty"));
    }

    #[test]
    fn ply_layout_has_expected_size() {
        let m = TriangleMesh::cuboid(Vec3::ZERO, Vec3::ONE, Some([0.5, 0.25, 1.0]));
        let mut buf = Vec::new();
        m.write_ply_to(&mut buf, PlyColours::SrgbUchar).unwrap();
        let header_end = buf.windows(11).position(|w| w == b"end_header\n").unwrap() + 11;
        assert_eq!(buf.len() - header_end, 8 * (12 + 3) + 12 * 13);
        let mut obj = Vec::new();
        m.write_obj_to(&mut obj).unwrap();
        let text = String::from_utf8(obj).unwrap();
        assert!(text.contains("v 0 0 0 0.5000 0.2500 1.0000"));
        assert_eq!(text.lines().filter(|l| l.starts_with("f ")).count(), 12);
    }

    #[test]
    fn srgb_round_trip() {
        for i in 0..=20 {
            let x = i as f32 / 20.0;
            assert!((linear_to_srgb(srgb_to_linear(x)) - x).abs() < 1e-5);
        }
    }
}
