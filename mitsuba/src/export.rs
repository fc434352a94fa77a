//! Export of a scene, a mesh and one camera to a Mitsuba 3 scene file, so that `mitsuba
//! scene.xml` renders the picture our path tracer renders. Conventions measured with Mitsuba
//! 3.9.1 (issue 6): `rectangle` is [−1,1]² in xy facing +z, `disk` the unit disk facing +z,
//! `cube` is [−1,1]³; a perspective sensor's `fov` with `fov_axis="x"` is the full horizontal
//! angle and `look_at` puts image right at forward × up, row 0 on top; an orthographic sensor
//! covers 2 × its to_world scale; all BSDFs are one-sided (`twosided` gives the back its own);
//! PLY float `r,g,b` become the `vertex_color` attribute, used as is (so colours are written
//! linear); rays spawned at a surface start `RayEpsilon` (1500 · 2⁻²⁴) · (1 + max |p|) off
//! it and shadow rays stop `ShadowEpsilon` (10 × that) of their length short (our renderer
//! uses the same, [`pathtracer::RAY_EPSILON`]). The scene graph written here is the
//! specification our renderer must match surface for surface: room walls, table box, mirror
//! disk (conductor front, diffuse back), frame ring, black one-sided emitter rectangles, the
//! object with face normals.

use glam::{Mat4, Vec3};
use scenes::{Camera, Projection, Scene};
use scenes::{PlyColours, TriangleMesh};
use std::fmt::Write as _;
use std::io;
use std::path::{Path, PathBuf};

/// Segments of the tessellated mirror frame ring (Mitsuba has no annulus primitive).
pub const FRAME_SEGMENTS: usize = 256;

/// What the exported scene renders with.
#[derive(Debug, Clone, PartialEq)]
pub struct MitsubaExportOptions {
    pub spp: u32,
    pub seed: u64,
    /// Mitsuba's `max_depth`: path segments, the camera ray counting as the first.
    pub max_depth: u32,
    /// Depth from which Russian roulette starts (Mitsuba's default is 5).
    pub rr_depth: u32,
    /// Linear albedo of a mesh without vertex colours (our renderer's grey).
    pub uncoloured_albedo: [f32; 3],
}

impl Default for MitsubaExportOptions {
    fn default() -> Self {
        MitsubaExportOptions {
            spp: 64,
            seed: 0,
            max_depth: 8,
            rr_depth: 5,
            uncoloured_albedo: [0.5; 3],
        }
    }
}

/// Files written by [`export_scene`].
#[derive(Debug, Clone, PartialEq)]
pub struct MitsubaExport {
    pub scene_xml: PathBuf,
    pub mesh_ply: Option<PathBuf>,
    pub frame_ply: Option<PathBuf>,
}

fn v3(v: Vec3) -> String {
    format!("{:.9}, {:.9}, {:.9}", v.x, v.y, v.z)
}

fn rgb(c: [f32; 3]) -> String {
    format!("{:.9}, {:.9}, {:.9}", c[0], c[1], c[2])
}

/// A to_world matrix mapping the unit primitive's x, y, z axes onto `x`, `y`, `z` and its
/// origin onto `origin`, written row-major as Mitsuba's `<matrix>` wants.
fn matrix(x: Vec3, y: Vec3, z: Vec3, origin: Vec3) -> String {
    let m = Mat4::from_cols(
        x.extend(0.0),
        y.extend(0.0),
        z.extend(0.0),
        origin.extend(1.0),
    );
    let r = m.transpose().to_cols_array();
    let values: Vec<String> = r.iter().map(|x| format!("{x:.9}")).collect();
    format!("<matrix value=\"{}\"/>", values.join(" "))
}

/// A diffuse BSDF that reflects on both sides, as our renderer's Lambertian does (Mitsuba's
/// `diffuse` alone is black from the back).
fn diffuse(c: [f32; 3]) -> String {
    format!(
        "<bsdf type=\"twosided\"><bsdf type=\"diffuse\"><rgb name=\"reflectance\" value=\"{}\"/></bsdf></bsdf>",
        rgb(c)
    )
}

/// A one-sided diffuse BSDF, for the back of the mirror inside its `twosided` pair.
fn diffuse_one_sided(c: [f32; 3]) -> String {
    format!(
        "<bsdf type=\"diffuse\"><rgb name=\"reflectance\" value=\"{}\"/></bsdf>",
        rgb(c)
    )
}

/// Where a rectangle stands: centred at `center`, spanning ±`half.0`·u and ±`half.1`·v,
/// facing `n` (u × v = n).
struct Placement {
    center: Vec3,
    u: Vec3,
    v: Vec3,
    n: Vec3,
    half: (f32, f32),
}

/// Writes one `<shape>` element with its children, each on its own line.
fn shape(out: &mut String, kind: &str, id: &str, children: &[&str]) {
    let _ = writeln!(out, "  <shape type=\"{kind}\" id=\"{id}\">");
    for child in children {
        let _ = writeln!(out, "    {child}");
    }
    let _ = writeln!(out, "  </shape>");
}

/// The `to_world` transform of a unit primitive (see [`matrix`]).
fn to_world(x: Vec3, y: Vec3, z: Vec3, origin: Vec3) -> String {
    format!(
        "<transform name=\"to_world\">{}</transform>",
        matrix(x, y, z, origin)
    )
}

/// A PLY file beside the scene file, drawn with face normals (flat, as ours).
fn ply_shape(out: &mut String, id: &str, file: &str, bsdf: &str) {
    let filename = format!("<string name=\"filename\" value=\"{file}\"/>");
    let normals = "<boolean name=\"face_normals\" value=\"true\"/>";
    shape(out, "ply", id, &[&filename, normals, bsdf]);
}

fn rectangle(out: &mut String, id: &str, p: &Placement, body: &str) {
    let transform = to_world(p.u * p.half.0, p.v * p.half.1, p.n, p.center);
    shape(out, "rectangle", id, &[&transform, body]);
}

/// An orthonormal pair (t, b) with t × b = n.
fn tangent_frame(n: Vec3) -> (Vec3, Vec3) {
    let t = n.any_orthonormal_vector();
    let b = n.cross(t);
    (t, b)
}

/// The frame ring of the mirror as a triangle mesh between radius `r` and `r + width`, in the
/// mirror plane, triangles facing the mirror normal.
pub fn frame_ring(center: Vec3, normal: Vec3, r: f32, width: f32) -> TriangleMesh {
    let (t, b) = tangent_frame(normal);
    let mut positions = Vec::with_capacity(2 * FRAME_SEGMENTS);
    for i in 0..FRAME_SEGMENTS {
        let a = i as f32 / FRAME_SEGMENTS as f32 * std::f32::consts::TAU;
        let d = a.cos() * t + a.sin() * b;
        positions.push(center + r * d);
        positions.push(center + (r + width) * d);
    }
    let mut triangles = Vec::with_capacity(2 * FRAME_SEGMENTS);
    for i in 0..FRAME_SEGMENTS as u32 {
        let j = (i + 1) % FRAME_SEGMENTS as u32;
        let (i0, i1, j0, j1) = (2 * i, 2 * i + 1, 2 * j, 2 * j + 1);
        // Counter-clockwise seen from the normal's side (angle grows from t towards b).
        triangles.push([i0, i1, j1]);
        triangles.push([i0, j1, j0]);
    }
    TriangleMesh {
        positions,
        colours: None,
        triangles,
    }
}

/// Writes `out_dir/scene.xml` (plus `mesh.ply` and `frame.ply` where needed) for one camera.
pub fn export_scene(
    scene: &Scene,
    mesh: Option<&TriangleMesh>,
    camera: &Camera,
    options: &MitsubaExportOptions,
    out_dir: &Path,
) -> io::Result<MitsubaExport> {
    std::fs::create_dir_all(out_dir)?;
    let mut xml = String::new();
    let _ = writeln!(xml, "<?xml version=\"1.0\" encoding=\"utf-8\"?>");
    let _ = writeln!(
        xml,
        "<!-- Exported by mia from scene `{}`; render with an *_rgb variant. -->",
        xml_escape(&scene.display_name())
    );
    let _ = writeln!(xml, "<scene version=\"3.0.0\">");
    let _ = writeln!(
        xml,
        "  <integrator type=\"path\">\n    <integer name=\"max_depth\" value=\"{}\"/>\n    <integer name=\"rr_depth\" value=\"{}\"/>\n  </integrator>",
        options.max_depth, options.rr_depth
    );
    write_sensor(&mut xml, camera, options);

    if let Some(room) = &scene.room {
        let (lo, hi) = (room.min, room.max);
        let c = 0.5 * (lo + hi);
        let h = 0.5 * (hi - lo);
        // Six inward-facing walls, one at each end of each axis `a`. With (p, q) the next two
        // axes in cyclic order, e_p × e_q = e_a: the low wall faces +e_a with (u, v) =
        // (e_p, e_q), the high wall faces −e_a with (u, v) = (e_q, e_p).
        const AXES: [Vec3; 3] = [Vec3::X, Vec3::Y, Vec3::Z];
        let walls = [
            ("floor", 1, false, room.floor_colour),
            ("ceiling", 1, true, room.ceiling_colour),
            ("wall_xmin", 0, false, room.wall_colour),
            ("wall_xmax", 0, true, room.wall_colour),
            ("wall_zmin", 2, false, room.wall_colour),
            ("wall_zmax", 2, true, room.wall_colour),
        ];
        for (id, a, high, colour) in walls {
            let (p, q) = ((a + 1) % 3, (a + 2) % 3);
            let ((iu, iv), n) = if high {
                ((q, p), -AXES[a])
            } else {
                ((p, q), AXES[a])
            };
            let (u, v) = (AXES[iu], AXES[iv]);
            let mut center = c;
            center[a] = if high { hi[a] } else { lo[a] };
            debug_assert!((u.cross(v) - n).length() < 1e-6);
            let placement = Placement {
                center,
                u,
                v,
                n,
                half: (h[iu], h[iv]),
            };
            rectangle(&mut xml, id, &placement, &diffuse(colour));
        }
    }
    if let Some(table) = &scene.table {
        let half = Vec3::new(
            table.size[0] * 0.5,
            table.thickness * 0.5,
            table.size[1] * 0.5,
        );
        let center = table.top_center - Vec3::new(0.0, half.y, 0.0);
        let transform = to_world(Vec3::X * half.x, Vec3::Y * half.y, Vec3::Z * half.z, center);
        shape(
            &mut xml,
            "cube",
            "table",
            &[&transform, &diffuse(table.colour)],
        );
    }

    // Mirror: conductor on the front, diffuse on the back.
    let m = &scene.mirror;
    let n = m.normal.normalize();
    let (t, b) = tangent_frame(n);
    let bsdf = format!(
        "<bsdf type=\"twosided\">\n      <bsdf type=\"conductor\"><string name=\"material\" value=\"none\"/><rgb name=\"specular_reflectance\" value=\"{}\"/></bsdf>\n      {}\n    </bsdf>",
        rgb(m.reflectance),
        diffuse_one_sided(m.back_colour)
    );
    let transform = to_world(t * m.radius, b * m.radius, n, m.center);
    shape(&mut xml, "disk", "mirror", &[&transform, &bsdf]);
    let mut frame_ply = None;
    if let Some(frame) = &m.frame {
        let ring = frame_ring(m.center, n, m.radius, frame.width);
        let path = out_dir.join("frame.ply");
        ring.write_ply(&path, PlyColours::LinearFloat)?;
        ply_shape(
            &mut xml,
            "mirror_frame",
            "frame.ply",
            &diffuse(frame.colour),
        );
        frame_ply = Some(path);
    }

    for (i, light) in scene.lights.iter().enumerate() {
        let (u, v, n) = light.frame();
        let body = format!(
            "<emitter type=\"area\"><rgb name=\"radiance\" value=\"{}\"/></emitter>\n    {}",
            rgb(light.radiance),
            diffuse([0.0; 3])
        );
        let p = Placement {
            center: light.center,
            u,
            v,
            n,
            half: (light.size[0] * 0.5, light.size[1] * 0.5),
        };
        rectangle(&mut xml, &format!("light{i}"), &p, &body);
    }
    if let Some(env) = &scene.environment {
        let _ = writeln!(
            xml,
            "  <emitter type=\"constant\"><rgb name=\"radiance\" value=\"{}\"/></emitter>",
            rgb(env.radiance)
        );
    }

    let mut mesh_ply = None;
    if let Some(mesh) = mesh {
        let path = out_dir.join("mesh.ply");
        mesh.write_ply(&path, PlyColours::LinearFloat)?;
        let bsdf = if mesh.colours.is_some() {
            "<bsdf type=\"twosided\"><bsdf type=\"diffuse\"><texture type=\"mesh_attribute\" name=\"reflectance\"><string name=\"name\" value=\"vertex_color\"/></texture></bsdf></bsdf>".to_string()
        } else {
            diffuse(options.uncoloured_albedo)
        };
        ply_shape(&mut xml, "object", "mesh.ply", &bsdf);
        mesh_ply = Some(path);
    }
    let _ = writeln!(xml, "</scene>");
    let scene_xml = out_dir.join("scene.xml");
    scenes::atomic::write_bytes(&scene_xml, xml.as_bytes())?;
    Ok(MitsubaExport {
        scene_xml,
        mesh_ply,
        frame_ply,
    })
}

fn write_sensor(xml: &mut String, camera: &Camera, options: &MitsubaExportOptions) {
    let lookat = format!(
        "<lookat origin=\"{}\" target=\"{}\" up=\"{}\"/>",
        v3(camera.position),
        v3(camera.look_at),
        v3(camera.up)
    );
    let (kind, params, transform) = match camera.projection {
        Projection::Perspective => (
            "perspective",
            format!(
                "<float name=\"fov\" value=\"{:.9}\"/>\n    <string name=\"fov_axis\" value=\"x\"/>\n    <float name=\"near_clip\" value=\"0.001\"/>\n    <float name=\"far_clip\" value=\"100000\"/>",
                camera.fov_x_deg
            ),
            lookat,
        ),
        // The orthographic sensor sees [−1, 1] horizontally before to_world's scale.
        Projection::Orthographic => (
            "orthographic",
            "<float name=\"near_clip\" value=\"0.001\"/>\n    <float name=\"far_clip\" value=\"100000\"/>".to_string(),
            format!(
                "<scale x=\"{w:.9}\" y=\"{w:.9}\" z=\"1\"/>{lookat}",
                w = camera.ortho_width * 0.5
            ),
        ),
    };
    // Mitsuba applies the elements of a transform in document order: the scale (written
    // first) acts in camera space, then the look-at places the camera.
    let _ = writeln!(
        xml,
        "  <sensor type=\"{kind}\">\n    {params}\n    <transform name=\"to_world\">{transform}</transform>\n    <sampler type=\"independent\"><integer name=\"sample_count\" value=\"{}\"/><integer name=\"seed\" value=\"{}\"/></sampler>\n    <film type=\"hdrfilm\">\n      <integer name=\"width\" value=\"{}\"/>\n      <integer name=\"height\" value=\"{}\"/>\n      <rfilter type=\"box\"/>\n      <string name=\"pixel_format\" value=\"rgb\"/>\n      <string name=\"component_format\" value=\"float32\"/>\n    </film>\n  </sensor>",
        options.spp, options.seed, camera.width, camera.height
    );
}

fn xml_escape(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
        .replace('"', "&quot;")
}
