//! 3MF (3D Manufacturing Format) writing and reading for [`TriangleMesh`].
//!
//! Written by hand on `zip` (the OPC container) and plain XML text rather than through a 3MF
//! crate: `threemf` writes and reads the core mesh only (no Materials extension), and none of
//! the Rust 3MF crates writes the slicers' per-triangle painting attributes (`paint_color`
//! for Bambu Studio and OrcaSlicer, `slic3rpe:mmu_segmentation` for PrusaSlicer), which are
//! vendor attributes outside the specification. The model part is small and fixed:
//!
//! - core 3MF: one mesh object, one build item, the `unit` attribute;
//! - the Materials and Properties extension: one `m:colorgroup`; with per-vertex colours
//!   every triangle names the colours of its three corners (`pid`, `p1`, `p2`, `p3`; `pid` is
//!   repeated on each triangle, as lib3mf applies `p1`–`p3` only with it); with a
//!   [`Painting`] the group is the filament palette and each triangle takes one colour (`p1`);
//! - metadata: `Title`, `Application`, and `mia:export` with the [`PrintFrame`] line, so that
//!   [`crate::read_3mf`] converts the file back to scene coordinates.
//!
//! Reading back is in `mesh_3mf_read`.

use crate::mesh::TriangleMesh;
use crate::print_frame::PrintFrame;
use std::collections::HashMap;
use std::fmt::Write as _;
use std::io::{self, Seek, Write};
use std::path::Path;

/// Namespace of the 3MF core specification.
const CORE_NS: &str = "http://schemas.microsoft.com/3dmanufacturing/core/2015/02";
/// Namespace of the Materials and Properties extension.
const MATERIAL_NS: &str = "http://schemas.microsoft.com/3dmanufacturing/material/2015/02";
/// Namespace PrusaSlicer uses for its attributes (`slic3rpe:mmu_segmentation`).
const SLIC3RPE_NS: &str = "http://schemas.slic3r.org/3mf/2017/06";
/// Namespace of mia's own metadata names.
const MIA_NS: &str = "urn:mia:3mf:2026";
/// Metadata name of the recorded frame.
pub const FRAME_METADATA: &str = "mia:export";

/// Filament painting for multi-material filament printers: one filament per triangle.
#[derive(Debug, Clone, PartialEq)]
pub struct Painting {
    /// Filament colours, sRGB in [0, 1]; filament `k` is the slicer's extruder `k + 1`.
    pub palette: Vec<[f32; 3]>,
    /// Filament index (into `palette`) of each triangle.
    pub filament: Vec<u8>,
}

impl Painting {
    /// Most filaments the slicers' painting encoding holds (PrusaSlicer's 16 states).
    pub const MAX_FILAMENTS: usize = 16;
}

/// What goes into a 3MF file besides the mesh.
#[derive(Debug, Clone)]
pub struct ThreeMfContent<'a> {
    /// The mesh in the file's coordinates (`frame.unit`, z up).
    pub mesh: &'a TriangleMesh,
    pub frame: PrintFrame,
    pub title: &'a str,
    pub painting: Option<&'a Painting>,
    /// Further `mia:NAME` metadata entries (name without the prefix, value).
    pub metadata: &'a [(String, String)],
}

/// The slicers' triangle-selector code of an unsplit triangle painted with `state`
/// (1 = extruder 1, …, 16): PrusaSlicer's `TriangleSelector` serialisation, which Bambu
/// Studio and OrcaSlicer share. Bits, in order: two bits of split count (0: a leaf); then
/// the state in two bits when below 3, else `11` and four bits of `state − 3`. Every four
/// bits form one hex digit (first bit lowest), and the digits are written last first.
pub fn triangle_paint_code(state: u8) -> String {
    let mut bits = vec![false, false];
    if state < 3 {
        bits.extend([state & 1 != 0, state & 2 != 0]);
    } else {
        let n = state - 3;
        bits.extend([true, true]);
        bits.extend((0..4).map(|i| n & (1 << i) != 0));
    }
    let digits: Vec<char> = bits
        .chunks(4)
        .map(|nibble| {
            let v = nibble
                .iter()
                .enumerate()
                .fold(0u32, |acc, (i, &b)| acc | (u32::from(b) << i));
            char::from_digit(v, 16).unwrap().to_ascii_uppercase()
        })
        .collect();
    digits.iter().rev().collect()
}

fn xml_escape(s: &str) -> String {
    let mut out = String::with_capacity(s.len());
    for c in s.chars() {
        match c {
            '&' => out.push_str("&amp;"),
            '<' => out.push_str("&lt;"),
            '>' => out.push_str("&gt;"),
            '"' => out.push_str("&quot;"),
            '\'' => out.push_str("&apos;"),
            _ => out.push(c),
        }
    }
    out
}

fn hex_colour(c: [f32; 3]) -> String {
    let [r, g, b] = c.map(|x| (x.clamp(0.0, 1.0) * 255.0).round() as u8);
    format!("#{r:02X}{g:02X}{b:02X}")
}

/// The `3D/3dmodel.model` document.
pub fn model_xml(content: &ThreeMfContent) -> String {
    let mesh = content.mesh;
    let mut x = String::with_capacity(64 + mesh.positions.len() * 60 + mesh.triangles.len() * 80);
    let _ = write!(
        x,
        "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n<model unit=\"{}\" xml:lang=\"en-US\" \
         xmlns=\"{CORE_NS}\" xmlns:m=\"{MATERIAL_NS}\" xmlns:slic3rpe=\"{SLIC3RPE_NS}\" \
         xmlns:mia=\"{MIA_NS}\">\n",
        content.frame.unit.three_mf_name()
    );
    let meta = |x: &mut String, name: &str, value: &str| {
        let _ = writeln!(
            x,
            " <metadata name=\"{}\">{}</metadata>",
            xml_escape(name),
            xml_escape(value)
        );
    };
    meta(&mut x, "Title", content.title);
    meta(
        &mut x,
        "Application",
        concat!("mia ", env!("CARGO_PKG_VERSION")),
    );
    meta(&mut x, FRAME_METADATA, &content.frame.to_line());
    for (name, value) in content.metadata {
        meta(&mut x, &format!("mia:{name}"), value);
    }
    x.push_str(" <resources>\n");
    // Colour group: the palette, or the distinct vertex colours (8-bit, as 3MF stores them).
    let (group, corner_index): (Vec<String>, Option<Vec<u32>>) =
        match (content.painting, &mesh.colours) {
            (Some(p), _) => (p.palette.iter().map(|&c| hex_colour(c)).collect(), None),
            (None, Some(colours)) => {
                let mut seen: HashMap<String, u32> = HashMap::new();
                let mut group = Vec::new();
                let index = colours
                    .iter()
                    .map(|&c| {
                        let h = hex_colour(c);
                        *seen.entry(h.clone()).or_insert_with(|| {
                            group.push(h);
                            group.len() as u32 - 1
                        })
                    })
                    .collect();
                (group, Some(index))
            }
            (None, None) => (Vec::new(), None),
        };
    let coloured = !group.is_empty();
    if coloured {
        x.push_str("  <m:colorgroup id=\"1\">\n");
        for c in &group {
            let _ = writeln!(x, "   <m:color color=\"{c}\"/>");
        }
        x.push_str("  </m:colorgroup>\n");
        x.push_str("  <object id=\"2\" type=\"model\" pid=\"1\" pindex=\"0\">\n");
    } else {
        x.push_str("  <object id=\"2\" type=\"model\">\n");
    }
    // Millimetres to 0.1 µm; metres to the same absolute precision.
    let decimals = match content.frame.unit {
        crate::PrintUnit::Millimetre => 4,
        crate::PrintUnit::Metre => 7,
    };
    x.push_str("   <mesh>\n    <vertices>\n");
    for p in &mesh.positions {
        let _ = writeln!(
            x,
            "     <vertex x=\"{:.*}\" y=\"{:.*}\" z=\"{:.*}\"/>",
            decimals, p.x, decimals, p.y, decimals, p.z
        );
    }
    x.push_str("    </vertices>\n    <triangles>\n");
    for (i, t) in mesh.triangles.iter().enumerate() {
        let _ = write!(
            x,
            "     <triangle v1=\"{}\" v2=\"{}\" v3=\"{}\"",
            t[0], t[1], t[2]
        );
        if let Some(p) = content.painting {
            let k = p.filament[i];
            let code = triangle_paint_code(k + 1);
            let _ = write!(
                x,
                " pid=\"1\" p1=\"{k}\" paint_color=\"{code}\" slic3rpe:mmu_segmentation=\"{code}\""
            );
        } else if let Some(index) = &corner_index {
            let _ = write!(
                x,
                " pid=\"1\" p1=\"{}\" p2=\"{}\" p3=\"{}\"",
                index[t[0] as usize], index[t[1] as usize], index[t[2] as usize]
            );
        }
        x.push_str("/>\n");
    }
    x.push_str("    </triangles>\n   </mesh>\n  </object>\n </resources>\n");
    x.push_str(" <build>\n  <item objectid=\"2\"/>\n </build>\n</model>\n");
    x
}

const CONTENT_TYPES: &str = "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n<Types xmlns=\"http://schemas.openxmlformats.org/package/2006/content-types\">\n <Default Extension=\"rels\" ContentType=\"application/vnd.openxmlformats-package.relationships+xml\"/>\n <Default Extension=\"model\" ContentType=\"application/vnd.ms-package.3dmanufacturing-3dmodel+xml\"/>\n</Types>\n";
pub(crate) const RELS: &str = "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n<Relationships xmlns=\"http://schemas.openxmlformats.org/package/2006/relationships\">\n <Relationship Target=\"/3D/3dmodel.model\" Id=\"rel0\" Type=\"http://schemas.microsoft.com/3dmanufacturing/2013/01/3dmodel\"/>\n</Relationships>\n";

/// Writes the 3MF package to `w`.
pub fn write_3mf_to<W: Write + Seek>(w: W, content: &ThreeMfContent) -> io::Result<()> {
    let mut zip = zip::ZipWriter::new(w);
    let options = zip::write::SimpleFileOptions::default()
        .compression_method(zip::CompressionMethod::Deflated);
    for (name, body) in [
        ("[Content_Types].xml", CONTENT_TYPES.to_string()),
        ("_rels/.rels", RELS.to_string()),
        ("3D/3dmodel.model", model_xml(content)),
    ] {
        zip.start_file(name, options).map_err(io::Error::other)?;
        zip.write_all(body.as_bytes())?;
    }
    zip.finish().map_err(io::Error::other)?;
    Ok(())
}

/// Writes a 3MF file atomically.
pub fn write_3mf(path: &Path, content: &ThreeMfContent) -> io::Result<()> {
    let mut buf = io::Cursor::new(Vec::new());
    write_3mf_to(&mut buf, content)?;
    crate::atomic::write_bytes(path, buf.get_ref())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::mesh_3mf_read::read_3mf;
    use crate::print_frame::PrintUnit;
    use glam::Vec3;

    #[test]
    fn paint_codes_match_prusaslicer() {
        // As PrusaSlicer writes them: extruder 1 "4", 2 "8", 3 "0C", 4 "1C", 16 "DC".
        assert_eq!(triangle_paint_code(1), "4");
        assert_eq!(triangle_paint_code(2), "8");
        assert_eq!(triangle_paint_code(3), "0C");
        assert_eq!(triangle_paint_code(4), "1C");
        assert_eq!(triangle_paint_code(16), "DC");
    }

    fn sample() -> (TriangleMesh, PrintFrame) {
        let mut m = TriangleMesh::cuboid(
            Vec3::new(-0.01, 0.755, 0.03),
            Vec3::new(0.01, 0.785, 0.05),
            None,
        );
        m.colours = Some(
            (0..8)
                .map(|i| [(i * 30) as f32 / 255.0, 0.5, 1.0 - i as f32 / 8.0])
                .collect(),
        );
        let frame = PrintFrame::standing(PrintUnit::Millimetre, Vec3::new(0.0, 0.755, 0.04));
        (m, frame)
    }

    fn to_print(m: &TriangleMesh, f: &PrintFrame) -> TriangleMesh {
        let mut p = m.clone();
        p.positions = m.positions.iter().map(|&x| f.to_print(x)).collect();
        p
    }

    #[test]
    fn round_trip_to_scene_coordinates_with_colours() {
        let dir = tempfile::tempdir().unwrap();
        let (m, frame) = sample();
        let print = to_print(&m, &frame);
        let (lo, hi) = print.bounds().unwrap();
        assert!(lo.z.abs() < 1e-3 && (hi.z - 30.0).abs() < 1e-3, "{lo} {hi}");
        let path = dir.path().join("m.3mf");
        let content = ThreeMfContent {
            mesh: &print,
            frame,
            title: "test & <cube>",
            painting: None,
            metadata: &[("source".into(), "design.ply".into())],
        };
        write_3mf(&path, &content).unwrap();
        let back = read_3mf(&path).unwrap();
        assert_eq!(back.triangles.len(), m.triangles.len());
        let mc = m.colours.as_ref().unwrap();
        let bc = back.colours.as_ref().unwrap();
        for (ta, tb) in m.triangles.iter().zip(&back.triangles) {
            for k in 0..3 {
                let (a, b) = (ta[k] as usize, tb[k] as usize);
                assert!((m.positions[a] - back.positions[b]).length() < 1e-6);
                for c in 0..3 {
                    assert!((mc[a][c] - bc[b][c]).abs() < 0.5 / 255.0 + 1e-6);
                }
            }
        }
        // Vertex colours are per vertex here, so no vertex was split.
        assert_eq!(back.positions.len(), 8);
        assert!((back.signed_volume() / m.signed_volume() - 1.0).abs() < 1e-4);
    }

    #[test]
    fn painting_gives_one_colour_per_triangle() {
        let dir = tempfile::tempdir().unwrap();
        let (m, frame) = sample();
        let print = to_print(&m, &frame);
        let painting = Painting {
            palette: vec![[1.0, 0.0, 0.0], [0.0, 0.0, 1.0]],
            filament: (0..12).map(|i| (i % 2) as u8).collect(),
        };
        let content = ThreeMfContent {
            mesh: &print,
            frame,
            title: "painted",
            painting: Some(&painting),
            metadata: &[],
        };
        let xml = model_xml(&content);
        assert_eq!(xml.matches("slic3rpe:mmu_segmentation=\"8\"").count(), 6);
        assert_eq!(xml.matches("paint_color=\"4\"").count(), 6);
        let path = dir.path().join("p.3mf");
        write_3mf(&path, &content).unwrap();
        let back = read_3mf(&path).unwrap();
        let c = back.colours.unwrap();
        for (i, t) in back.triangles.iter().enumerate() {
            for k in 0..3 {
                assert_eq!(c[t[k] as usize], painting.palette[i % 2]);
            }
        }
    }

    #[test]
    fn foreign_or_broken_files_are_refused() {
        let dir = tempfile::tempdir().unwrap();
        let (m, frame) = sample();
        let print = to_print(&m, &frame);
        let content = ThreeMfContent {
            mesh: &print,
            frame,
            title: "t",
            painting: None,
            metadata: &[],
        };
        // Without the frame metadata.
        let xml = model_xml(&content);
        let stripped: String = xml
            .lines()
            .filter(|l| !l.contains(FRAME_METADATA))
            .collect::<Vec<_>>()
            .join("\n");
        let path = dir.path().join("foreign.3mf");
        let mut zip = zip::ZipWriter::new(std::fs::File::create(&path).unwrap());
        let o = zip::write::SimpleFileOptions::default();
        zip.start_file("_rels/.rels", o).unwrap();
        zip.write_all(RELS.as_bytes()).unwrap();
        zip.start_file("3D/3dmodel.model", o).unwrap();
        zip.write_all(stripped.as_bytes()).unwrap();
        zip.finish().unwrap();
        let e = read_3mf(&path).unwrap_err().to_string();
        assert!(e.contains("foreign.3mf") && e.contains("mia:export"), "{e}");

        let path = dir.path().join("junk.3mf");
        std::fs::write(&path, b"not a zip").unwrap();
        let e = read_3mf(&path).unwrap_err().to_string();
        assert!(e.contains("junk.3mf") && e.contains("ZIP"), "{e}");
    }
}
