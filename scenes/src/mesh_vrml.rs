//! VRML 2.0 (VRML97) writing: one `IndexedFaceSet` with per-vertex colours, the form that
//! full-colour powder and jet printers and print services still take. Written as text by
//! hand: the subset is a few lines, and no maintained Rust crate writes VRML.
//!
//! The [`PrintFrame`] line goes into a `#` comment and a `WorldInfo` node, so the units are
//! never in doubt (VRML itself assumes metres; print services ask for the unit on upload).

use crate::mesh::TriangleMesh;
use crate::print_frame::PrintFrame;
use std::io::{self, Write};
use std::path::Path;

/// Writes `mesh` (in the file's coordinates) as VRML 2.0 text.
pub fn write_vrml_to(
    w: &mut dyn Write,
    mesh: &TriangleMesh,
    frame: &PrintFrame,
    title: &str,
) -> io::Result<()> {
    let line = frame.to_line();
    let quoted = |s: &str| s.replace('\\', "\\\\").replace('"', "\\\"");
    writeln!(w, "#VRML V2.0 utf8")?;
    writeln!(w, "# {line}")?;
    writeln!(
        w,
        "WorldInfo {{\n  title \"{}\"\n  info [ \"{}\" \"units: {}\" ]\n}}",
        quoted(title),
        quoted(&line),
        frame.unit.name()
    )?;
    writeln!(w, "Shape {{")?;
    writeln!(
        w,
        "  appearance Appearance {{ material Material {{ diffuseColor 0.8 0.8 0.8 }} }}"
    )?;
    writeln!(w, "  geometry IndexedFaceSet {{")?;
    writeln!(w, "    solid TRUE\n    ccw TRUE\n    convex TRUE")?;
    writeln!(w, "    coord Coordinate {{ point [")?;
    for p in &mesh.positions {
        writeln!(w, "      {:.4} {:.4} {:.4},", p.x, p.y, p.z)?;
    }
    writeln!(w, "    ] }}")?;
    if let Some(colours) = &mesh.colours {
        writeln!(w, "    colorPerVertex TRUE")?;
        writeln!(w, "    color Color {{ color [")?;
        for c in colours {
            let c = c.map(|x| x.clamp(0.0, 1.0));
            writeln!(w, "      {:.4} {:.4} {:.4},", c[0], c[1], c[2])?;
        }
        writeln!(w, "    ] }}")?;
    }
    writeln!(w, "    coordIndex [")?;
    for t in &mesh.triangles {
        writeln!(w, "      {}, {}, {}, -1,", t[0], t[1], t[2])?;
    }
    writeln!(w, "    ]\n  }}\n}}")?;
    Ok(())
}

/// Writes a VRML 2.0 file atomically.
pub fn write_vrml(
    path: &Path,
    mesh: &TriangleMesh,
    frame: &PrintFrame,
    title: &str,
) -> io::Result<()> {
    crate::atomic::write_with(path, |w| write_vrml_to(w, mesh, frame, title))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::print_frame::PrintUnit;
    use glam::Vec3;

    #[test]
    fn vrml_has_header_colours_and_faces() {
        let m = TriangleMesh::cuboid(Vec3::ZERO, Vec3::splat(10.0), Some([1.0, 0.5, 0.0]));
        let frame = PrintFrame::standing(PrintUnit::Millimetre, Vec3::new(0.0, 0.75, 0.0));
        let mut buf = Vec::new();
        write_vrml_to(&mut buf, &m, &frame, "a \"cube\"").unwrap();
        let text = String::from_utf8(buf).unwrap();
        assert!(text.starts_with("#VRML V2.0 utf8\n"));
        assert!(text.contains("title \"a \\\"cube\\\"\""));
        assert_eq!(text.matches(", -1,").count(), 12);
        assert_eq!(text.matches("1.0000 0.5000 0.0000,").count(), 8);
        let back = PrintFrame::find_in(text.as_bytes()).unwrap().unwrap();
        assert_eq!(back.unit, PrintUnit::Millimetre);
    }
}
