//! The print checks of `mia verify`: does the mesh rest on the scene's table, and would it
//! print as one part that stands (tipping with margin), with walls the printer can make and
//! how much overhang needs support (`export::check_stand`, the checks `mia export` applies),
//! on the mesh as `mia export` would print it: with the flat foot it adds to a design that
//! would otherwise tip (`export::with_foot`), so that verify and export agree.

use serde::{Deserialize, Serialize};

/// What `mia verify` reports about printing the mesh.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PrintCheck {
    /// One part that stands (the failures below are empty).
    pub printable: bool,
    /// The mesh's lowest point above the scene's table top, mm (None: the scene has no
    /// table); more than `REST_TOLERANCE_MM` is reported.
    pub table_clearance_mm: Option<f64>,
    pub stand: export::StandReport,
}

/// A mesh whose lowest point is within this of the table top rests on it, mm.
pub const REST_TOLERANCE_MM: f64 = 0.5;

/// Checks `mesh` (scene coordinates) in `scene` against the printer profile `cfg`.
pub fn print_check(
    scene: &scenes::Scene,
    mesh: &scenes::TriangleMesh,
    cfg: &export::StandConfig,
) -> PrintCheck {
    let mut stand = export::check_scene_mesh_as_exported(mesh, cfg);
    let table_clearance_mm = scene.table.as_ref().and_then(|t| {
        let (lo, _) = mesh.bounds()?;
        Some(1000.0 * (lo.y - t.top_center.y) as f64)
    });
    if let Some(c) = table_clearance_mm.filter(|c| c.abs() > REST_TOLERANCE_MM) {
        stand.warnings.push(if c > 0.0 {
            format!("the object floats {c:.1} mm above the table (its lowest point should touch the table top)")
        } else {
            format!("the object reaches {:.1} mm into the table", -c)
        });
    }
    PrintCheck {
        printable: stand.failures.is_empty(),
        table_clearance_mm,
        stand,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use glam::Vec3;

    #[test]
    fn a_floating_pair_of_blocks_is_reported() {
        let scene = crate::demo::default_scene().unwrap();
        let top = scene.table.as_ref().unwrap().top_center.y;
        let block = |x: f32, y0: f32| {
            scenes::TriangleMesh::cuboid(
                Vec3::new(x, y0, 0.03),
                Vec3::new(x + 0.02, y0 + 0.03, 0.05),
                None,
            )
        };
        let on = print_check(&scene, &block(-0.01, top), &Default::default());
        assert!(on.printable && on.stand.warnings.is_empty(), "{on:?}");
        assert!(on.table_clearance_mm.unwrap().abs() < 1e-3);
        let mut two = block(-0.03, top + 0.004);
        let other = block(0.01, top + 0.004);
        let n = two.positions.len() as u32;
        two.positions.extend(&other.positions);
        two.triangles
            .extend(other.triangles.iter().map(|t| t.map(|v| v + n)));
        let r = print_check(&scene, &two, &Default::default());
        assert!(!r.printable && r.stand.parts == 2, "{r:?}");
        assert!((r.table_clearance_mm.unwrap() - 4.0).abs() < 1e-3);
        assert!(r.stand.warnings.iter().any(|w| w.contains("floats 4.0 mm")));
    }
}
