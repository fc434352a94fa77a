//! The coordinate frame of a file meant for a printer (DESIGN.md §9): millimetres (or metres),
//! z up, the object's base on z = 0 and centred on x and y. Scene coordinates are metres, y up;
//! a [`PrintFrame`] maps one to the other and is recorded in the file it was written with
//! (3MF metadata, a comment line in OBJ/PLY/VRML), so that a reader converts the file back to
//! scene coordinates exactly instead of guessing its units.
//!
//! The recorded line is `mia-export units=mm scene_to_print=m00 m01 m02 m03 m10 … m23`: the
//! unit of the file's coordinates and the 3 × 4 affine matrix (row-major) that takes a scene
//! point (metres) to the file's coordinates.

use glam::{DAffine3, DMat3, DVec3, Vec3};

/// The marker that starts a recorded frame, in every format.
pub const PRINT_FRAME_MARKER: &str = "mia-export";

/// Length unit of a print file's coordinates.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum PrintUnit {
    /// What slicers assume (the default).
    #[default]
    Millimetre,
    Metre,
}

impl PrintUnit {
    /// Metres per unit.
    pub fn metres(self) -> f64 {
        match self {
            PrintUnit::Millimetre => 1e-3,
            PrintUnit::Metre => 1.0,
        }
    }

    /// Short name, as written in the frame line and accepted by `--units`: `mm` or `m`.
    pub fn name(self) -> &'static str {
        match self {
            PrintUnit::Millimetre => "mm",
            PrintUnit::Metre => "m",
        }
    }

    /// The 3MF `unit` attribute's value.
    pub fn three_mf_name(self) -> &'static str {
        match self {
            PrintUnit::Millimetre => "millimeter",
            PrintUnit::Metre => "meter",
        }
    }

    pub fn parse(s: &str) -> Option<PrintUnit> {
        match s {
            "mm" | "millimeter" | "millimetre" => Some(PrintUnit::Millimetre),
            "m" | "meter" | "metre" => Some(PrintUnit::Metre),
            _ => None,
        }
    }
}

/// Why a recorded frame line could not be read.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum FrameError {
    #[error("the `{PRINT_FRAME_MARKER}` line lacks `{0}=`")]
    Missing(&'static str),
    #[error("the `{PRINT_FRAME_MARKER}` line has an unknown unit `{0}` (expected mm or m)")]
    Unit(String),
    #[error("the `{PRINT_FRAME_MARKER}` line's scene_to_print needs 12 finite numbers: {0}")]
    Matrix(String),
    #[error("the `{PRINT_FRAME_MARKER}` line's scene_to_print is not invertible")]
    Singular,
}

/// How scene coordinates map to a print file's coordinates.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PrintFrame {
    pub unit: PrintUnit,
    /// Scene point (metres) → file coordinates (in `unit`).
    pub scene_to_print: DAffine3,
}

impl PrintFrame {
    /// The printer's frame for an object whose base centre in the scene is `base_centre`
    /// (metres): scene +y becomes +z (up), scene +x stays +x, scene +z (towards the viewer)
    /// becomes −y, so the print is right-handed and its front faces the slicer's −y (the
    /// front of the bed); `base_centre` goes to the origin; lengths are in `unit`.
    pub fn standing(unit: PrintUnit, base_centre: Vec3) -> PrintFrame {
        let s = 1.0 / unit.metres();
        // Columns: images of the scene's x, y, z axes.
        let rotation = DMat3::from_cols(
            DVec3::new(s, 0.0, 0.0),
            DVec3::new(0.0, 0.0, s),
            DVec3::new(0.0, -s, 0.0),
        );
        let translation = -(rotation * base_centre.as_dvec3());
        PrintFrame {
            unit,
            scene_to_print: DAffine3::from_mat3_translation(rotation, translation),
        }
    }

    /// A scene point in the file's coordinates.
    pub fn to_print(&self, p: Vec3) -> Vec3 {
        self.scene_to_print.transform_point3(p.as_dvec3()).as_vec3()
    }

    /// A point of the file back in scene coordinates (metres, y up).
    pub fn to_scene(&self, q: Vec3) -> Vec3 {
        self.scene_to_print
            .inverse()
            .transform_point3(q.as_dvec3())
            .as_vec3()
    }

    /// The 12 numbers of the matrix, row-major (each row: three rotation-scale entries, then
    /// the translation).
    pub fn matrix_rows(&self) -> [f64; 12] {
        let m = self.scene_to_print.matrix3;
        let t = self.scene_to_print.translation;
        [
            m.x_axis.x, m.y_axis.x, m.z_axis.x, t.x, m.x_axis.y, m.y_axis.y, m.z_axis.y, t.y,
            m.x_axis.z, m.y_axis.z, m.z_axis.z, t.z,
        ]
    }

    /// The frame as one line (without a comment prefix).
    pub fn to_line(&self) -> String {
        let numbers: Vec<String> = self.matrix_rows().iter().map(|x| format!("{x}")).collect();
        format!(
            "{PRINT_FRAME_MARKER} units={} scene_to_print={}",
            self.unit.name(),
            numbers.join(",")
        )
    }

    /// Parses a line written by [`PrintFrame::to_line`] (anything before the marker, such as
    /// a comment prefix, is skipped).
    pub fn parse_line(line: &str) -> Result<PrintFrame, FrameError> {
        let rest = match line.find(PRINT_FRAME_MARKER) {
            Some(i) => &line[i + PRINT_FRAME_MARKER.len()..],
            None => line,
        };
        let field = |key: &'static str| -> Result<&str, FrameError> {
            rest.split_whitespace()
                .find_map(|w| w.strip_prefix(key).and_then(|v| v.strip_prefix('=')))
                .ok_or(FrameError::Missing(key))
        };
        let unit_name = field("units")?;
        let unit = PrintUnit::parse(unit_name).ok_or_else(|| FrameError::Unit(unit_name.into()))?;
        let text = field("scene_to_print")?;
        let numbers: Vec<f64> = text
            .split(',')
            .map(|x| x.trim().parse::<f64>())
            .collect::<Result<_, _>>()
            .map_err(|_| FrameError::Matrix(text.into()))?;
        if numbers.len() != 12 || numbers.iter().any(|x| !x.is_finite()) {
            return Err(FrameError::Matrix(text.into()));
        }
        let r = |i: usize| DVec3::new(numbers[i], numbers[i + 4], numbers[i + 8]);
        let matrix3 = DMat3::from_cols(r(0), r(1), r(2));
        if matrix3.determinant().abs() < 1e-12 {
            return Err(FrameError::Singular);
        }
        Ok(PrintFrame {
            unit,
            scene_to_print: DAffine3::from_mat3_translation(matrix3, r(3)),
        })
    }

    /// Finds and parses the frame line in the first bytes of a text or binary file (a PLY
    /// header, an OBJ or VRML comment); `None` when there is no marker.
    pub fn find_in(head: &[u8]) -> Option<Result<PrintFrame, FrameError>> {
        let text = String::from_utf8_lossy(head);
        let line = text.lines().find(|l| {
            let l = l.trim_start();
            let body = l
                .strip_prefix('#')
                .or_else(|| l.strip_prefix("comment"))
                .unwrap_or("");
            body.trim_start().starts_with(PRINT_FRAME_MARKER)
        })?;
        Some(PrintFrame::parse_line(line))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn standing_frame_is_z_up_millimetres_and_round_trips() {
        let base = Vec3::new(0.01, 0.75, 0.045);
        let f = PrintFrame::standing(PrintUnit::Millimetre, base);
        assert!((f.to_print(base)).length() < 1e-4);
        // 1 cm up in the scene is 10 mm along +z; 1 cm towards the viewer is −10 mm along y.
        let up = f.to_print(base + Vec3::new(0.0, 0.01, 0.0));
        assert!((up - Vec3::new(0.0, 0.0, 10.0)).length() < 1e-4, "{up}");
        let front = f.to_print(base + Vec3::new(0.0, 0.0, 0.01));
        assert!(
            (front - Vec3::new(0.0, -10.0, 0.0)).length() < 1e-4,
            "{front}"
        );
        assert!(
            f.scene_to_print.matrix3.determinant() > 0.0,
            "keeps handedness"
        );
        let p = Vec3::new(0.03, 0.8, 0.02);
        assert!((f.to_scene(f.to_print(p)) - p).length() < 1e-6);

        let line = format!("comment {}", f.to_line());
        let back = PrintFrame::find_in(format!("ply\n{line}\nend_header\n").as_bytes())
            .unwrap()
            .unwrap();
        assert_eq!(back.unit, PrintUnit::Millimetre);
        assert!((back.to_scene(f.to_print(p)) - p).length() < 1e-6);
    }

    #[test]
    fn bad_frame_lines_are_refused() {
        assert_eq!(
            PrintFrame::parse_line("mia-export scene_to_print=1").unwrap_err(),
            FrameError::Missing("units")
        );
        assert!(matches!(
            PrintFrame::parse_line("mia-export units=inch scene_to_print=1"),
            Err(FrameError::Unit(_))
        ));
        assert!(matches!(
            PrintFrame::parse_line("mia-export units=mm scene_to_print=1,2,3"),
            Err(FrameError::Matrix(_))
        ));
        assert_eq!(
            PrintFrame::parse_line("mia-export units=mm scene_to_print=0,0,0,0,0,0,0,0,0,0,0,0")
                .unwrap_err(),
            FrameError::Singular
        );
        assert!(PrintFrame::find_in(b"# mia mesh: 8 vertices\nv 0 0 0\n").is_none());
    }
}
