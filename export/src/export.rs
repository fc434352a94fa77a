//! The export step: a design's scene-coordinate mesh → a print file in the printer's frame,
//! with its colours (full or quantised to filaments), checked for standing and printing, and
//! recorded in `design.json` under `print.exports`.

use crate::error::ExportError;
use crate::quantise::{quantise, PaletteSource, QuantiseConfig};
use crate::split::paint;
use crate::stand::{check_stand, flatten_base, stands, StandConfig, StandReport};
use scenes::{Painting, PlyColours, PrintFrame, PrintUnit, ThreeMfContent, TriangleMesh};
use serde::Serialize;
use std::path::{Path, PathBuf};

/// Where `mia design` writes its print file, relative to the design folder.
pub const DEFAULT_PRINT_FILE: &str = "print/design.3mf";

/// Print file formats.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum ExportFormat {
    /// 3MF: core mesh, Materials-extension colour group, filament painting.
    #[serde(rename = "3mf")]
    ThreeMf,
    /// Wavefront OBJ with `v x y z r g b` vertex colours.
    Obj,
    /// Binary PLY with 8-bit sRGB vertex colours.
    Ply,
    /// VRML 2.0 with per-vertex colours.
    Wrl,
}

impl ExportFormat {
    pub fn parse(s: &str) -> Option<ExportFormat> {
        match s.to_ascii_lowercase().as_str() {
            "3mf" => Some(ExportFormat::ThreeMf),
            "obj" => Some(ExportFormat::Obj),
            "ply" => Some(ExportFormat::Ply),
            "wrl" | "vrml" => Some(ExportFormat::Wrl),
            _ => None,
        }
    }

    /// The format a file name's extension names.
    pub fn of_path(path: &Path) -> Result<ExportFormat, ExportError> {
        let extension = path
            .extension()
            .map(|e| e.to_string_lossy().into_owned())
            .unwrap_or_default();
        ExportFormat::parse(&extension).ok_or_else(|| ExportError::Format {
            path: path.to_path_buf(),
            extension,
        })
    }

    pub fn name(self) -> &'static str {
        match self {
            ExportFormat::ThreeMf => "3mf",
            ExportFormat::Obj => "obj",
            ExportFormat::Ply => "ply",
            ExportFormat::Wrl => "wrl",
        }
    }
}

/// Full colour, or a few filaments.
#[derive(Debug, Clone, PartialEq, Default)]
pub enum ColourMode {
    /// The design's vertex colours as they are (full-colour printers).
    #[default]
    Full,
    /// Quantised to filaments (multi-material filament printers).
    Filaments(PaletteSource),
}

/// Everything an export takes.
#[derive(Debug, Clone, PartialEq)]
pub struct ExportConfig {
    pub format: ExportFormat,
    /// Unit of the file's coordinates (default millimetres).
    pub unit: PrintUnit,
    pub colours: ColourMode,
    pub quantise: QuantiseConfig,
    pub stand: StandConfig,
}

impl Default for ExportConfig {
    fn default() -> Self {
        ExportConfig {
            format: ExportFormat::ThreeMf,
            unit: PrintUnit::Millimetre,
            colours: ColourMode::Full,
            quantise: QuantiseConfig::default(),
            stand: StandConfig::default(),
        }
    }
}

/// The filament palette of a quantised export.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct FilamentSummary {
    /// `#RRGGBB` per filament; filament k is extruder k + 1.
    pub palette: Vec<String>,
    /// From k-means (`kmeans`) or the user (`palette`).
    pub source: &'static str,
    pub seed: u64,
    /// Area-weighted mean ΔE (CIELAB 1976) of the vertex colours to their filament.
    pub mean_delta_e: f64,
    /// Area-weighted mean |Δ sRGB| over channels, the mesh-level counterpart of CS.
    pub mean_abs_rgb: f64,
    pub surface_share: Vec<f64>,
    /// Triangles split along filament borders.
    pub split_triangles: usize,
}

/// What an export wrote.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ExportSummary {
    pub path: PathBuf,
    pub format: ExportFormat,
    pub units: &'static str,
    /// The frame line recorded in the file.
    pub frame: String,
    /// Scene (metres, y up) → file coordinates, 3 × 4 row-major.
    pub scene_to_print: [f64; 12],
    pub vertices: usize,
    pub triangles: usize,
    pub filaments: Option<FilamentSummary>,
    pub stand: StandReport,
}

fn hex(c: [f32; 3]) -> String {
    let [r, g, b] = c.map(|x| (x.clamp(0.0, 1.0) * 255.0).round() as u8);
    format!("#{r:02X}{g:02X}{b:02X}")
}

/// The printer's frame for `mesh` (scene coordinates): the base centre is the centre of the
/// bounding box in x and z at its lowest y.
pub fn frame_for(mesh: &TriangleMesh, unit: PrintUnit) -> PrintFrame {
    let (lo, hi) = mesh.bounds().expect("a validated mesh has vertices");
    let c = 0.5 * (lo + hi);
    PrintFrame::standing(unit, glam::Vec3::new(c.x, lo.y, c.z))
}

fn to_frame(mesh: &TriangleMesh, frame: &PrintFrame) -> TriangleMesh {
    TriangleMesh {
        positions: mesh.positions.iter().map(|&p| frame.to_print(p)).collect(),
        colours: mesh.colours.clone(),
        triangles: mesh.triangles.clone(),
    }
}

/// The stand checks of a scene-coordinate mesh as it would be printed (millimetres, z up, on
/// the bed), without writing a file or adding a foot.
pub fn check_scene_mesh(mesh: &TriangleMesh, cfg: &StandConfig) -> StandReport {
    check_stand(
        &to_frame(mesh, &frame_for(mesh, PrintUnit::Millimetre)),
        cfg,
    )
}

/// The mesh as `mia export` prints it: when it would tip over and `max_base_mm` allows, it
/// gets a flat foot (`flatten_base`, in steps of `base_step_mm` up to the first that makes
/// it stand), made in the scene along +y, keeping the lowest point where the design rests on
/// the table, so that the file, its recorded frame and the verifier all see the same object.
/// Returns the mesh (borrowed when unchanged) and the foot's thickness, mm (0: none; also 0
/// when no foot up to the limit makes it stand, and the mesh is returned as designed).
pub fn with_foot<'m>(
    mesh: &'m TriangleMesh,
    st: &StandConfig,
) -> (std::borrow::Cow<'m, TriangleMesh>, f64) {
    use std::borrow::Cow;
    let in_mm = |m: &TriangleMesh| to_frame(m, &frame_for(m, PrintUnit::Millimetre));
    if st.max_base_mm <= 0.0 || st.base_step_mm <= 0.0 || stands(&in_mm(mesh), st) {
        return (Cow::Borrowed(mesh), 0.0);
    }
    let steps = (st.max_base_mm / st.base_step_mm).floor() as usize;
    for k in 1..=steps {
        let base_mm = k as f64 * st.base_step_mm;
        let flat = flatten_base(mesh, glam::Vec3::Y, (base_mm * 1e-3) as f32);
        if stands(&in_mm(&flat), st) {
            return (Cow::Owned(flat), base_mm);
        }
    }
    (Cow::Borrowed(mesh), 0.0)
}

/// The stand checks of a scene-coordinate mesh as `mia export` would print it (with the foot
/// of [`with_foot`] when it needs one, recorded in `base_flattened_mm`), without writing a
/// file.
pub fn check_scene_mesh_as_exported(mesh: &TriangleMesh, cfg: &StandConfig) -> StandReport {
    let (footed, base_mm) = with_foot(mesh, cfg);
    let mut report = check_scene_mesh(&footed, cfg);
    note_foot(&mut report, base_mm, cfg);
    report
}

/// Records the foot in `stand`, and says in its tipping message that no foot helped.
fn note_foot(stand: &mut StandReport, base_mm: f64, st: &StandConfig) {
    stand.base_flattened_mm = base_mm;
    if !stand.stands && st.max_base_mm > 0.0 {
        let note = format!("(no flat base up to {} mm makes it stand)", st.max_base_mm);
        for f in stand.failures.iter_mut().chain(stand.warnings.iter_mut()) {
            if f.contains("tips over") {
                f.push(' ');
                f.push_str(&note);
            }
        }
    }
}

/// Exports `mesh` (scene coordinates) to `out`. Nothing is written when the print fails a
/// check that the configuration does not waive (parts, tipping).
pub fn export_mesh(
    mesh: &TriangleMesh,
    out: &Path,
    title: &str,
    cfg: &ExportConfig,
) -> Result<ExportSummary, ExportError> {
    mesh.validate().map_err(|d| scenes::MeshError::Invalid {
        path: out.to_path_buf(),
        message: d.to_string(),
    })?;
    let st = &cfg.stand;
    let (mesh, base_mm) = with_foot(mesh, st);
    let mesh = mesh.as_ref();
    let in_mm = |m: &TriangleMesh| to_frame(m, &frame_for(m, PrintUnit::Millimetre));
    let frame = frame_for(mesh, cfg.unit);
    let print = to_frame(mesh, &frame);
    // The checks work in millimetres whatever the file's unit.
    let mm = if cfg.unit == PrintUnit::Millimetre {
        print.clone()
    } else {
        in_mm(mesh)
    };
    let mut stand = check_stand(&mm, st);
    note_foot(&mut stand, base_mm, st);
    if !stand.failures.is_empty() {
        return Err(ExportError::NotPrintable {
            path: out.to_path_buf(),
            failures: stand.failures.clone(),
        });
    }
    let (file_mesh, painting, filaments) = match &cfg.colours {
        ColourMode::Full => (print, None, None),
        ColourMode::Filaments(source) => {
            let q = quantise(&print, source, &cfg.quantise)?;
            let painted = paint(&print, &q.labels, &q.palette);
            let summary = FilamentSummary {
                palette: q.palette.iter().map(|&c| hex(c)).collect(),
                source: match source {
                    PaletteSource::KMeans(_) => "kmeans",
                    PaletteSource::Fixed(_) => "palette",
                },
                seed: cfg.quantise.seed,
                mean_delta_e: q.mean_delta_e,
                mean_abs_rgb: q.mean_abs_rgb,
                surface_share: q.surface_share.clone(),
                split_triangles: painted.split_triangles,
            };
            match cfg.format {
                // 3MF keeps the shared vertices (watertight) and paints triangles.
                ExportFormat::ThreeMf => {
                    (painted.mesh.clone(), Some(painted.painting), Some(summary))
                }
                // The others hold colours per vertex: split vertices along the borders.
                _ => (painted.printed_colours(), None, Some(summary)),
            }
        }
    };
    write_file(
        out,
        &file_mesh,
        &frame,
        title,
        painting.as_ref(),
        cfg.format,
    )?;
    Ok(ExportSummary {
        path: out.to_path_buf(),
        format: cfg.format,
        units: cfg.unit.name(),
        frame: frame.to_line(),
        scene_to_print: frame.matrix_rows(),
        vertices: file_mesh.vertex_count(),
        triangles: file_mesh.triangle_count(),
        filaments,
        stand,
    })
}

fn write_file(
    out: &Path,
    mesh: &TriangleMesh,
    frame: &PrintFrame,
    title: &str,
    painting: Option<&Painting>,
    format: ExportFormat,
) -> Result<(), ExportError> {
    let line = vec![frame.to_line()];
    let result = match format {
        ExportFormat::ThreeMf => scenes::write_3mf(
            out,
            &ThreeMfContent {
                mesh,
                frame: *frame,
                title,
                painting,
                metadata: &[],
            },
        ),
        ExportFormat::Obj => {
            scenes::atomic::write_with(out, |w| mesh.write_obj_annotated_to(w, &line))
        }
        ExportFormat::Ply => scenes::atomic::write_with(out, |w| {
            mesh.write_ply_annotated_to(w, PlyColours::SrgbUchar, &line)
        }),
        ExportFormat::Wrl => scenes::write_vrml(out, mesh, frame, title),
    };
    result.map_err(|source| ExportError::Write {
        path: out.to_path_buf(),
        source,
    })
}

/// Exports the design in `design_dir` (its `design.ply`) to `out`.
pub fn export_design(
    design_dir: &Path,
    out: &Path,
    cfg: &ExportConfig,
) -> Result<ExportSummary, ExportError> {
    let mesh = scenes::read_mesh(&design_dir.join("design.ply"))?;
    let title = design_dir
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_else(|| "mia design".to_string());
    export_mesh(&mesh, out, &title, cfg)
}

/// Records `summary` in `design_dir/design.json` under `print.exports.<file name>`, with the
/// path relative to the design folder where it lies inside it, and `verification` (the
/// path-traced scores of the design and of the export) under its `verify` key.
pub fn record_in_design_json(
    design_dir: &Path,
    summary: &ExportSummary,
    verification: Option<serde_json::Value>,
) -> Result<(), ExportError> {
    let key = summary
        .path
        .strip_prefix(design_dir)
        .unwrap_or(&summary.path)
        .display()
        .to_string();
    let mut value = serde_json::to_value(summary).map_err(|e| ExportError::DesignJson {
        path: design_dir.join("design.json"),
        message: e.to_string(),
    })?;
    value["path"] = serde_json::Value::String(key.clone());
    if let Some(v) = verification {
        value["verify"] = v;
    }
    edit_print_record(design_dir, |print| {
        print
            .entry("exports")
            .or_insert_with(|| serde_json::json!({}))
            .as_object_mut()
            .ok_or_else(|| "`print.exports` is not an object".to_string())?
            .insert(key, value);
        Ok(())
    })
}

/// Records the print verdict of `mia design` in `design_dir/design.json`: `print.printable`
/// and, when false, `print.failures` (the checks it failed, in words) and no print file.
pub fn record_printability(design_dir: &Path, failures: &[String]) -> Result<(), ExportError> {
    edit_print_record(design_dir, |print| {
        print.insert(
            "printable".into(),
            serde_json::Value::Bool(failures.is_empty()),
        );
        if failures.is_empty() {
            print.remove("failures");
        } else {
            print.insert("failures".into(), serde_json::json!(failures));
        }
        Ok(())
    })
}

/// Reads `design_dir/design.json`, lets `edit` change its `print` object (made when
/// missing) and writes it back atomically.
fn edit_print_record(
    design_dir: &Path,
    edit: impl FnOnce(&mut serde_json::Map<String, serde_json::Value>) -> Result<(), String>,
) -> Result<(), ExportError> {
    let path = design_dir.join("design.json");
    let fail = |message: String| ExportError::DesignJson {
        path: path.clone(),
        message,
    };
    let text = std::fs::read_to_string(&path).map_err(|e| fail(e.to_string()))?;
    let mut json: serde_json::Value =
        serde_json::from_str(&text).map_err(|e| fail(format!("not JSON: {e}")))?;
    let root = json
        .as_object_mut()
        .ok_or_else(|| fail("not a JSON object".into()))?;
    let print = root
        .entry("print")
        .or_insert_with(|| serde_json::json!({"exports": {}}))
        .as_object_mut()
        .ok_or_else(|| fail("`print` is not an object".into()))?;
    edit(print).map_err(fail)?;
    let text = serde_json::to_string_pretty(&json).map_err(|e| fail(e.to_string()))?;
    scenes::atomic::write_bytes(&path, text.as_bytes()).map_err(|e| fail(e.to_string()))
}

#[cfg(test)]
mod tests {
    use super::*;
    use glam::Vec3;

    /// A coloured block floating in the scene as a design does: 2 × 3 × 2 cm, y up.
    fn design() -> TriangleMesh {
        let mut m = TriangleMesh::cuboid(
            Vec3::new(-0.01, 0.755, 0.035),
            Vec3::new(0.01, 0.785, 0.055),
            None,
        );
        m.colours = Some(
            m.positions
                .iter()
                .map(|p| {
                    if p.x < 0.0 {
                        [0.9, 0.1, 0.1]
                    } else {
                        [0.1, 0.1, 0.9]
                    }
                })
                .collect(),
        );
        m
    }

    #[test]
    fn every_format_is_millimetres_z_up_on_the_bed_and_reads_back() {
        let dir = tempfile::tempdir().unwrap();
        let m = design();
        for format in ["3mf", "obj", "ply", "wrl"] {
            let cfg = ExportConfig {
                format: ExportFormat::parse(format).unwrap(),
                ..Default::default()
            };
            let out = dir.path().join(format!("d.{format}"));
            let s = export_mesh(&m, &out, "block", &cfg).unwrap();
            let size = s.stand.size_mm;
            assert!((size[0] - 20.0).abs() < 1e-3 && (size[1] - 20.0).abs() < 1e-3);
            assert!(
                (size[2] - 30.0).abs() < 1e-3,
                "30 mm tall along z: {size:?}"
            );
            assert!(s.stand.stands && s.stand.parts == 1);
            if format == "wrl" {
                assert!(scenes::read_mesh(&out).is_err());
                continue;
            }
            let back = scenes::read_mesh(&out).unwrap();
            let (lo, hi) = back.bounds().unwrap();
            let (elo, ehi) = m.bounds().unwrap();
            assert!(
                (lo - elo).length() < 1e-6 && (hi - ehi).length() < 1e-6,
                "{format}"
            );
            assert!((back.signed_volume() / m.signed_volume() - 1.0).abs() < 1e-4);
        }
    }

    #[test]
    fn filaments_paint_two_colours_and_verify_what_is_printed() {
        let dir = tempfile::tempdir().unwrap();
        let m = design();
        let cfg = ExportConfig {
            colours: ColourMode::Filaments(PaletteSource::KMeans(2)),
            ..Default::default()
        };
        let out = dir.path().join("k2.3mf");
        let s = export_mesh(&m, &out, "block", &cfg).unwrap();
        let f = s.filaments.unwrap();
        assert_eq!(f.palette.len(), 2);
        assert!(
            f.split_triangles > 0,
            "the block's colour border crosses triangles"
        );
        assert!(
            f.mean_delta_e < 1.0,
            "two colours, two filaments: {}",
            f.mean_delta_e
        );
        let back = scenes::read_mesh(&out).unwrap();
        // The read-back mesh shows the filament colours only, flat per triangle.
        let colours = back.colours.unwrap();
        let mut distinct: Vec<[u8; 3]> = colours
            .iter()
            .map(|c| c.map(|x| (x * 255.0).round() as u8))
            .collect();
        distinct.sort();
        distinct.dedup();
        assert_eq!(distinct.len(), 2);
    }

    #[test]
    fn parts_and_tipping_fail_unless_allowed() {
        let dir = tempfile::tempdir().unwrap();
        let mut m = design();
        let other = TriangleMesh::cuboid(
            Vec3::new(0.03, 0.755, 0.035),
            Vec3::new(0.04, 0.765, 0.045),
            Some([0.5; 3]),
        );
        let n = m.positions.len() as u32;
        m.positions.extend(&other.positions);
        m.colours.as_mut().unwrap().extend(other.colours.unwrap());
        m.triangles
            .extend(other.triangles.iter().map(|t| t.map(|v| v + n)));
        let out = dir.path().join("two.3mf");
        let e = export_mesh(&m, &out, "two", &ExportConfig::default()).unwrap_err();
        assert!(e.to_string().contains("2 separate parts"), "{e}");
        assert!(!out.exists(), "nothing written on failure");
        let mut cfg = ExportConfig::default();
        cfg.stand.allow_parts = true;
        export_mesh(&m, &out, "two", &cfg).unwrap();
    }

    /// A 16-sided prism lying on one of its edges (scene coordinates, y up), 20 mm across:
    /// it touches the bed along a line, so it tips without a foot and stands with one.
    fn lying_prism() -> TriangleMesh {
        let (r, sides, x0, x1) = (0.01f32, 16, -0.02f32, 0.02f32);
        let centre = Vec3::new(0.0, 0.76 + r, 0.045);
        let ring = |x: f32, k: usize| {
            let a = k as f32 / sides as f32 * std::f32::consts::TAU;
            Vec3::new(x, centre.y - r * a.cos(), centre.z + r * a.sin())
        };
        let mut positions: Vec<Vec3> = (0..sides).map(|k| ring(x0, k)).collect();
        positions.extend((0..sides).map(|k| ring(x1, k)));
        positions.push(Vec3::new(x0, centre.y, centre.z));
        positions.push(Vec3::new(x1, centre.y, centre.z));
        let (c0, c1) = (2 * sides as u32, 2 * sides as u32 + 1);
        let mut triangles = Vec::new();
        for k in 0..sides as u32 {
            let j = (k + 1) % sides as u32;
            let n = sides as u32;
            triangles.push([k, j, n + j]);
            triangles.push([k, n + j, n + k]);
            triangles.push([c0, j, k]);
            triangles.push([c1, n + k, n + j]);
        }
        let mut m = TriangleMesh {
            positions,
            colours: None,
            triangles,
        };
        if m.signed_volume() < 0.0 {
            for t in &mut m.triangles {
                t.swap(1, 2);
            }
        }
        m
    }

    #[test]
    fn verify_and_export_see_the_same_foot() {
        let m = lying_prism();
        m.validate().unwrap();
        let st = StandConfig::default();
        let bare = check_scene_mesh(&m, &st);
        assert!(!bare.stands, "a prism on an edge tips: {bare:?}");
        let as_exported = check_scene_mesh_as_exported(&m, &st);
        assert!(as_exported.stands, "{as_exported:?}");
        assert!(as_exported.base_flattened_mm > 0.0 && as_exported.base_flattened_mm <= 1.0);
        let dir = tempfile::tempdir().unwrap();
        let s = export_mesh(
            &m,
            &dir.path().join("p.3mf"),
            "prism",
            &ExportConfig::default(),
        )
        .unwrap();
        assert_eq!(s.stand.base_flattened_mm, as_exported.base_flattened_mm);
        assert_eq!(s.stand.tipping_margin_mm, as_exported.tipping_margin_mm);
        assert_eq!(s.stand.support_area_mm2, as_exported.support_area_mm2);
        // No foot allowed: the same report as the bare mesh, with the reason.
        let no_foot = StandConfig {
            max_base_mm: 0.0,
            ..st
        };
        let r = check_scene_mesh_as_exported(&m, &no_foot);
        assert!(!r.stands && r.base_flattened_mm == 0.0);
        assert_eq!(r.tipping_margin_mm, bare.tipping_margin_mm);
    }
}
