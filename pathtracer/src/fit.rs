//! Placing a foreign mesh in a scene: fitting it into the design volume ([`fit_mesh`]) and
//! the warnings about where it sits ([`mesh_warnings`]).

use crate::settings::RenderSettings;
use glam::Vec3;
use scenes::{Scene, TriangleMesh};

/// Uniformly scales and translates a mesh so that its bounding box's longest side equals the
/// design volume's extent and its centre is the volume's centre (for foreign meshes).
pub fn fit_mesh(mesh: &TriangleMesh, volume: &scenes::ObjectVolume) -> TriangleMesh {
    let mut out = mesh.clone();
    if let Some((lo, hi)) = mesh.bounds() {
        let side = (hi - lo).max_element();
        let scale = if side > 0.0 {
            volume.extent / side
        } else {
            1.0
        };
        let mid = 0.5 * (lo + hi);
        for p in &mut out.positions {
            *p = volume.center + (*p - mid) * scale;
        }
    }
    out
}

/// Warnings, with numbers, about a mesh placed in a scene: no vertex colours, no area (every
/// triangle degenerate), vertices on or
/// behind the mirror's plane (inside its rim: the mesh cuts the mirror), vertices outside the
/// room or sunk into the table top.
pub fn mesh_warnings(scene: &Scene, mesh: &TriangleMesh) -> Vec<String> {
    let mut w = Vec::new();
    let n = mesh.vertex_count();
    if mesh.colours.is_none() {
        w.push(format!(
            "the mesh has no vertex colours: it is rendered grey (sRGB {:.3})",
            RenderSettings::default().default_object_colour[0]
        ));
    }
    let degenerate = mesh
        .triangles
        .iter()
        .filter(|t| {
            let p = |k: usize| {
                mesh.positions
                    .get(t[k] as usize)
                    .copied()
                    .unwrap_or(Vec3::ZERO)
            };
            let (ab, ac) = (p(1) - p(0), p(2) - p(0));
            // Zero area: repeated vertices, or collinear ones to within 1e-6 rad.
            ab.cross(ac).length() <= 1e-6 * ab.length_squared().max(ac.length_squared())
        })
        .count();
    if degenerate > 0 && degenerate == mesh.triangles.len() {
        let (lo, hi) = mesh.bounds().unwrap_or((Vec3::ZERO, Vec3::ZERO));
        w.push(format!(
            "the mesh has no area: all {degenerate} of its triangles are degenerate (repeated or \
             collinear vertices; extent {:.3} × {:.3} × {:.3} mm), so it renders nothing",
            (hi.x - lo.x) * 1e3,
            (hi.y - lo.y) * 1e3,
            (hi.z - lo.z) * 1e3
        ));
    }
    let plane = scene.mirror_plane();
    let rim = scene.mirror.radius + scene.mirror.frame.as_ref().map_or(0.0, |f| f.width);
    let (mut cut, mut behind, mut deepest) = (0usize, 0usize, 0.0f32);
    for &p in &mesh.positions {
        let d = plane.signed_distance(p);
        if d <= 0.0 {
            let radial = (p - plane.center - d * plane.normal).length();
            if radial <= rim {
                cut += 1;
            } else {
                behind += 1;
            }
            deepest = deepest.max(-d);
        }
    }
    if cut > 0 {
        w.push(format!(
            "the mesh intersects the mirror: {cut} of {n} vertices lie on or behind the mirror \
             within its {:.1} mm rim (up to {:.2} mm behind the glass)",
            rim * 1e3,
            deepest * 1e3
        ));
    }
    if behind > 0 {
        w.push(format!(
            "{behind} of {n} vertices lie behind the mirror's plane outside its rim (up to {:.2} mm)",
            deepest * 1e3
        ));
    }
    if let Some(room) = &scene.room {
        let mut out = 0usize;
        let mut far = 0.0f32;
        for &p in &mesh.positions {
            let excess = (room.min - p).max(p - room.max).max_element();
            if excess > 0.0 {
                out += 1;
                far = far.max(excess);
            }
        }
        if out > 0 {
            w.push(format!(
                "the mesh leaves the room: {out} of {n} vertices lie outside it, up to {:.1} mm",
                far * 1e3
            ));
        }
    }
    if let Some(t) = &scene.table {
        let half = Vec3::new(0.5 * t.size[0], 0.0, 0.5 * t.size[1]);
        let (lo, hi) = (t.top_center - half, t.top_center + half);
        let below_top = t.top_center.y;
        let bottom = below_top - t.thickness;
        let mut sunk = 0usize;
        let mut depth = 0.0f32;
        for &p in &mesh.positions {
            if p.x > lo.x
                && p.x < hi.x
                && p.z > lo.z
                && p.z < hi.z
                && p.y < below_top
                && p.y > bottom
            {
                sunk += 1;
                depth = depth.max(below_top - p.y);
            }
        }
        if sunk > 0 {
            w.push(format!(
                "{sunk} of {n} vertices lie inside the table top, up to {:.2} mm below its surface",
                depth * 1e3
            ));
        }
    }
    w
}
