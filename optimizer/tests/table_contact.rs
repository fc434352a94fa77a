//! A design in a volume that stands on the scene's table stands on the table too: its region
//! reaches the table (`[field] region_to_floor`) and its lowest vertices are moved onto the
//! table top (`[mesh] snap_to_table`), so a print placed on the table is where it was
//! designed. With the region's lower margin kept, it would float: legs down to the table
//! (`[mesh] legs_to_table`) or else a plinth (`rest_floating`) carry it, and with neither
//! `mia design` says by how much it floats.

use crate::common;

use optimizer::{run_design, DesignConfig};
use std::path::Path;

fn scene() -> scenes::Scene {
    let mut s = common::scene(scenes::Projection::Perspective);
    s.source = Some(common::scene_path());
    s
}

fn lowest_point(dir: &Path) -> f32 {
    let mesh = scenes::read_mesh(&dir.join("design.ply")).unwrap();
    mesh.positions
        .iter()
        .map(|p| p.y)
        .fold(f32::INFINITY, f32::min)
}

#[test]
fn the_design_stands_on_the_table_it_was_designed_on() {
    let tmp = tempfile::tempdir().unwrap();
    // Two squares: their bottom edges are the design's, which reaches the table. (Pictures
    // whose ink ends in points, like the demo's disk and star, may design an object whose
    // lowest point stays above the table: then the design floats and says so.)
    let square = |name: &str, rgb: [u8; 3]| {
        let img = image::RgbImage::from_fn(128, 128, |x, y| {
            if (16..112).contains(&x) && (16..112).contains(&y) {
                image::Rgb(rgb)
            } else {
                image::Rgb([255, 255, 255])
            }
        });
        let path = tmp.path().join(name);
        img.save(&path).unwrap();
        path
    };
    let (a, b) = (
        square("a.png", [200, 40, 40]),
        square("b.png", [40, 40, 200]),
    );
    let sc = scene();
    let top = sc
        .table
        .as_ref()
        .expect("the test scene has a table")
        .top_center
        .y;
    let cfg = DesignConfig {
        grid: 32,
        iters: 120,
        seed: 4,
        ..Default::default()
    };
    let on = tmp.path().join("on");
    let s = run_design(&sc, &a, &b, &cfg, &on, false).unwrap();
    assert!(
        (lowest_point(&on) - top).abs() < 1e-6,
        "{}",
        lowest_point(&on)
    );
    let j: serde_json::Value =
        serde_json::from_slice(&std::fs::read(on.join("design.json")).unwrap()).unwrap();
    let contact = &j["mesh"]["table_contact"];
    assert_eq!(contact["clearance_m"], 0.0, "{contact}");
    assert!(
        contact["snapped_vertices"].as_u64().unwrap() > 0,
        "{contact}"
    );
    assert!(
        !s.warnings.iter().any(|w| w.contains("floats")),
        "{:?}",
        s.warnings
    );

    // The region's lower margin kept (at 64³ its two lowest layers), no legs to the table
    // and no plinth: the
    // design floats above the table by more than the voxel snapping reaches, and says so.
    let mut margin = cfg.clone();
    margin.grid = 64;
    margin.iters = 60;
    margin.field.region_to_floor = false;
    margin.mesh.rest_floating = false;
    margin.mesh.legs_to_table = false;
    let off = tmp.path().join("off");
    let s = run_design(&sc, &a, &b, &margin, &off, false).unwrap();
    let gap = lowest_point(&off) - top;
    let voxel = 0.07 / 64.0;
    assert!(gap > voxel, "gap {gap}");
    assert!(
        s.warnings.iter().any(|w| w.contains("floats")),
        "{:?}",
        s.warnings
    );

    // By default (`legs_to_table`), the same floating design gets legs down to the table
    // and stands on it.
    margin.mesh.rest_floating = true;
    margin.mesh.legs_to_table = true;
    let legs = tmp.path().join("legs");
    let s = run_design(&sc, &a, &b, &margin, &legs, false).unwrap();
    assert!(
        (lowest_point(&legs) - top).abs() < 1e-6,
        "{}",
        lowest_point(&legs)
    );
    assert!(
        !s.warnings.iter().any(|w| w.contains("floats")),
        "{:?}",
        s.warnings
    );
    let j: serde_json::Value =
        serde_json::from_slice(&std::fs::read(legs.join("design.json")).unwrap()).unwrap();
    assert!(
        j["mesh"]["legs"]["legs"].as_u64().unwrap() > 0,
        "{}",
        j["mesh"]["legs"]
    );
    assert!(
        j["mesh"]["rest_on_table"].is_null(),
        "{}",
        j["mesh"]["rest_on_table"]
    );

    // Without legs to the table, the plinth for floating designs carries it.
    margin.mesh.legs_to_table = false;
    let plinth = tmp.path().join("plinth");
    let s = run_design(&sc, &a, &b, &margin, &plinth, false).unwrap();
    assert!(
        (lowest_point(&plinth) - top).abs() < 1e-6,
        "{}",
        lowest_point(&plinth)
    );
    assert!(
        !s.warnings.iter().any(|w| w.contains("floats")),
        "{:?}",
        s.warnings
    );
    let j: serde_json::Value =
        serde_json::from_slice(&std::fs::read(plinth.join("design.json")).unwrap()).unwrap();
    assert!(
        j["mesh"]["rest_on_table"]["plinth_voxels"]
            .as_u64()
            .unwrap()
            > 0,
        "{}",
        j["mesh"]["rest_on_table"]
    );
}
