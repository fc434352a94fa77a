//! The design rests on the table (issue 13, point 4): its lowest point touches the table top.
//!
//! The optimizer never puts material in the outer layers of the design volume (the field's
//! region mask keeps the central 85–95%), so even a volume that sits on the table gives an
//! object that floats a few millimetres above it. Two ways to close the gap were weighed:
//! translating the mesh down moves both silhouettes by the gap (at 64³ on the default scene,
//! 3.5 mm ≈ 8 px of a 256 px view), while a *plinth*, the design's own lowest part extended
//! straight down to the table, adds only a short stem under the shape, partly hidden behind it
//! from views that look down at the object. So the mesh step grows a plinth in the occupancy
//! grid before meshing, in this order of preference:
//!
//! 1. columns that no view sees, of any height: those whose rays from the table towards the
//!    eyes of the direct view and of the mirror view's virtual camera (nominal angle and the
//!    range's corners) all pass through the design; they change no silhouette;
//! 2. else those and every column whose lowest material lies within `rest_band_mm` of the
//!    design's lowest voxel, the band grown (up to `rest_band_max_mm`) until it stands;
//! 3. else the lowest band alone, reported as tipping.
//!
//! "Stands" means the centre of mass of design and plinth lies `rest_margin_mm` inside the
//! footprint's convex hull. Each column is filled from its lowest solid voxel down to the
//! grid's bottom layer, with that voxel's colour. After smoothing, the vertices within a voxel
//! of the grid's bottom are moved down onto the table top, which gives a flat base (the
//! plinth's footprint) on the table, also when the volume stands a little above it.
//!
//! Measured at 64³, path-traced at the nominal view (README, Printing): a hidden plinth left
//! the latin pair's SS as it was (0.9269); visible plinths cost 0.022 (digit, lowest 2.2 mm)
//! and 0.064 (demo, lowest 5.5 mm: the mirror view sees the underside they hang from).
//!
//! Nothing is done (and the reason is reported) when the scene has no table, the volume dips
//! into it, or the table does not reach under the volume.

use super::range::angle_grid;
use crate::grid::GridGeometry;
use glam::{DVec2, Vec3};
use metrics::support::{convex_hull, inside_distance};
use scenes::{Scene, TriangleMesh};
use serde::Serialize;

/// What resting the design on the table did.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct RestReport {
    /// The table top's height, metres (scene y).
    pub table_top_m: f32,
    /// The design volume's bottom above the table top, metres.
    pub volume_gap_m: f32,
    /// The design's lowest solid voxel layer before the plinth (0 is the bottom layer).
    pub lowest_layer: usize,
    /// The footprint band chosen (see [`grow_plinth`]), metres.
    pub band_m: f32,
    /// True when the plinth stands only under columns the views cannot see (inset under the
    /// design, so the silhouettes do not change); false when it needed visible columns.
    pub hidden: bool,
    /// Columns of the plinth (its footprint, in voxels) and the voxels filled.
    pub plinth_columns: usize,
    pub plinth_voxels: usize,
    /// Height of the plinth from the table to the design's former lowest point, metres.
    pub plinth_height_m: f32,
    /// Whether the centre of mass lies the required margin inside the footprint, and how far
    /// inside it lies, metres (negative: outside).
    pub stands: bool,
    pub tipping_margin_m: f32,
    /// Mesh vertices moved down onto the table top.
    pub snapped_vertices: usize,
    /// Lowest mesh point minus the table top after snapping, metres (0 when it rests).
    pub clearance_m: f32,
}

/// Why the design could not be rested on the table.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum RestSkipped {
    NoTable,
    /// The design volume's bottom lies below the table top.
    VolumeInTable,
    /// The table top does not reach under the design volume.
    TableTooSmall,
    /// No voxel is solid: nothing to rest.
    Empty,
}

impl RestSkipped {
    pub fn describe(&self) -> &'static str {
        match self {
            RestSkipped::NoTable => "the scene has no table",
            RestSkipped::VolumeInTable => "the design volume's bottom lies below the table top",
            RestSkipped::TableTooSmall => "the table top does not reach under the design volume",
            RestSkipped::Empty => "the design has no solid voxel",
        }
    }
}

/// The table top's height under the design volume of `geom`, if it rests there.
pub(crate) fn table_under(scene: &Scene, geom: &GridGeometry) -> Result<f32, RestSkipped> {
    let table = scene.table.as_ref().ok_or(RestSkipped::NoTable)?;
    let top = table.top_center.y;
    // A volume exactly on the table (the default scene) counts as on it, to float rounding.
    if geom.min.y < top - 1e-3 * geom.voxel {
        return Err(RestSkipped::VolumeInTable);
    }
    let side = geom.voxel * geom.n as f32;
    let half = [0.5 * table.size[0], 0.5 * table.size[1]];
    let inside = |lo: f32, c: f32, h: f32| lo >= c - h && lo + side <= c + h;
    if !inside(geom.min.x, table.top_center.x, half[0])
        || !inside(geom.min.z, table.top_center.z, half[1])
    {
        return Err(RestSkipped::TableTooSmall);
    }
    Ok(top)
}

/// How the plinth is chosen (from [`crate::MeshConfig`]'s `rest_*` keys), metres.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PlinthSettings {
    /// Solid above this occupancy counts as the design.
    pub iso: f32,
    /// The smallest footprint band above the design's lowest voxel.
    pub band: f32,
    /// The band grows, a layer at a time, up to this, until the centre of mass lies `margin`
    /// inside the footprint.
    pub max_band: f32,
    pub margin: f32,
}

/// The eyes the design is seen from: the direct camera `C` and the mirror view's virtual
/// camera `R(C)` at the nominal angle and the corners of the scene's viewing range.
fn eyes(scene: &Scene) -> Vec<Vec3> {
    let plane = scene.mirror_plane();
    angle_grid(scene, (3, 3))
        .2
        .iter()
        .flat_map(|a| {
            let c = scene.viewer_position(a);
            [c, plane.reflect_point(c)]
        })
        .collect()
}

/// Whether a plinth column at (x, z) would be hidden from every eye: each ray from its
/// bottom (at the table, `bottom` metres) — the centre and the middle of each side — towards
/// an eye passes through the design's solid before leaving the grid. Rays march in half-voxel
/// steps.
fn hidden(
    geom: &GridGeometry,
    solid: &[bool],
    x: usize,
    z: usize,
    bottom: f32,
    eyes: &[Vec3],
) -> bool {
    let v = geom.voxel;
    let n = geom.n as i64;
    let centre = Vec3::new(
        geom.min.x + (x as f32 + 0.5) * v,
        bottom,
        geom.min.z + (z as f32 + 0.5) * v,
    );
    let side = 0.45 * v;
    let starts = [
        (0.0, 0.0),
        (side, 0.0),
        (-side, 0.0),
        (0.0, side),
        (0.0, -side),
    ]
    .map(|(dx, dz)| centre + Vec3::new(dx, 0.0, dz));
    let top = geom.min.y + geom.n as f32 * v;
    starts.iter().all(|&p| {
        eyes.iter().all(|&e| {
            let d = (e - p).normalize();
            let mut q = p;
            loop {
                q += d * (0.5 * v);
                if q.y > top {
                    return false;
                }
                let u = geom.world_to_grid(q).round();
                let (i, j, k) = (u.x as i64, u.y as i64, u.z as i64);
                if i < 0 || k < 0 || i >= n || k >= n {
                    return false;
                }
                if j >= 0 && j < n && solid[geom.index(i as usize, j as usize, k as usize)] {
                    return true;
                }
            }
        })
    })
}

/// Grows the plinth in `occupancy` (and `colour`): the columns solid (above `iso`) within a
/// band above the lowest solid layer are filled (occupancy 1) from their lowest solid voxel
/// down to the bottom layer, with that voxel's colour. The band starts at `band` and grows
/// until the centre of mass of the design and plinth (uniform density) lies `margin` inside
/// the footprint's convex hull (the support polygon on the table); when no band up to
/// `max_band` makes it stand, the smallest is kept and the report says it tips.
pub fn grow_plinth(
    geom: &GridGeometry,
    occupancy: &mut [f32],
    colour: &mut [[f32; 3]],
    scene: &Scene,
    set: &PlinthSettings,
) -> Result<RestReport, RestSkipped> {
    let top = table_under(scene, geom)?;
    let (n, iso, v) = (geom.n, set.iso, geom.voxel);
    let solid = |i: usize| occupancy[i] > iso;
    // Each column's lowest solid layer, and the design's centre of mass in x, z (voxels).
    let mut first = vec![usize::MAX; n * n];
    let (mut mass, mut moment) = (0.0f64, DVec2::ZERO);
    for z in 0..n {
        for y in 0..n {
            for x in 0..n {
                if solid(geom.index(x, y, z)) {
                    first[z * n + x] = first[z * n + x].min(y);
                    mass += 1.0;
                    moment += DVec2::new(x as f64, z as f64);
                }
            }
        }
    }
    let lowest = first
        .iter()
        .copied()
        .min()
        .filter(|&y| y < n)
        .ok_or(RestSkipped::Empty)?;
    let layers = |m: f32| ((m / v).ceil() as usize).max(1);
    let (min_layers, max_layers) = (layers(set.band), layers(set.max_band.max(set.band)));
    // The footprint of a band of `l` layers: its columns, the centre of mass with the plinth
    // under them, and how far inside the footprint's hull (cell corners) that lies, voxels.
    let footprint = |l: usize, allowed: &[bool]| {
        let cols: Vec<usize> = (0..n * n)
            .filter(|&c| first[c] < lowest + l && allowed[c])
            .collect();
        let (mut m, mut mo) = (mass, moment);
        let mut corners = Vec::with_capacity(4 * cols.len());
        for &c in &cols {
            let p = DVec2::new((c % n) as f64, (c / n) as f64);
            m += first[c] as f64;
            mo += p * first[c] as f64;
            for d in [(-0.5, -0.5), (0.5, -0.5), (0.5, 0.5), (-0.5, 0.5)] {
                corners.push(p + DVec2::new(d.0, d.1));
            }
        }
        let inside = inside_distance(&convex_hull(corners), mo / m);
        (cols, inside)
    };
    // Columns the views cannot see (under the design, inset from its rim) first, as tall as
    // needed: they leave the silhouettes as designed and only cost material. When they
    // cannot carry the design, every column of the lowest band, grown up to `max_band`.
    let solid_set: Vec<bool> = occupancy.iter().map(|&o| o > iso).collect();
    let eyes = eyes(scene);
    let under: Vec<bool> = (0..n * n)
        .map(|c| first[c] < n && hidden(geom, &solid_set, c % n, c / n, top, &eyes))
        .collect();
    let all = vec![true; n * n];
    let need = (set.margin / v) as f64;
    // A band's columns: hidden ones of any height, then (growing) the band's own.
    let mut chosen = None;
    for l in min_layers..=n {
        let (cols, inside) = footprint(l, &under);
        if !cols.is_empty() && inside >= need {
            chosen = Some((l, cols, inside, true, true));
            break;
        }
    }
    if chosen.is_none() {
        for l in min_layers..=max_layers {
            let with_band: Vec<bool> = (0..n * n)
                .map(|c| under[c] || first[c] < lowest + l)
                .collect();
            let (cols, inside) = footprint(n, &with_band);
            if !cols.is_empty() && inside >= need {
                chosen = Some((l, cols, inside, true, false));
                break;
            }
        }
    }
    let (band_layers, cols, inside, stands, is_hidden) = chosen.unwrap_or_else(|| {
        let (cols, inside) = footprint(min_layers, &all);
        (min_layers, cols, inside, false, false)
    });
    let mut voxels = 0;
    for &c in &cols {
        let (x, z, y0) = (c % n, c / n, first[c]);
        let col = colour[geom.index(x, y0, z)];
        for y in 0..y0 {
            let i = geom.index(x, y, z);
            occupancy[i] = 1.0;
            colour[i] = col;
            voxels += 1;
        }
    }
    let gap = (geom.min.y - top).max(0.0);
    Ok(RestReport {
        table_top_m: top,
        volume_gap_m: gap,
        lowest_layer: lowest,
        band_m: band_layers as f32 * v,
        plinth_columns: cols.len(),
        hidden: is_hidden,
        plinth_voxels: voxels,
        plinth_height_m: gap + lowest as f32 * v,
        stands,
        tipping_margin_m: inside as f32 * v,
        snapped_vertices: 0,
        clearance_m: 0.0,
    })
}

/// Moves the vertices within one voxel of the grid's bottom face down onto the table top
/// (straight down, so the surface keeps its topology and orientation) and records the
/// lowest point's clearance above the table.
pub fn snap_to_table(mesh: &mut TriangleMesh, geom: &GridGeometry, report: &mut RestReport) {
    let contact = snap_onto(mesh, geom, report.table_top_m);
    report.snapped_vertices = contact.snapped_vertices;
    report.clearance_m = contact.clearance_m;
}

/// How a design without a plinth meets the table (`[mesh] snap_to_table`).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct TableContact {
    pub table_top_m: f32,
    /// Mesh vertices moved down onto the table top (those within a voxel of the grid's bottom).
    pub snapped_vertices: usize,
    /// Lowest mesh point minus the table top after snapping, metres (0 when it rests).
    pub clearance_m: f32,
}

/// As [`snap_to_table`], for a design whose region reaches the table
/// (`[field] region_to_floor`): its lowest part, where it reaches the grid's bottom layer,
/// is moved onto the table top so the design stands there at the height it was designed
/// at. `None` when the volume does not stand on a table.
pub fn rest_bottom_on_table(
    mesh: &mut TriangleMesh,
    geom: &GridGeometry,
    scene: &Scene,
) -> Option<TableContact> {
    let top = table_under(scene, geom).ok()?;
    Some(snap_onto(mesh, geom, top))
}

fn snap_onto(mesh: &mut TriangleMesh, geom: &GridGeometry, top: f32) -> TableContact {
    let limit = geom.min.y + geom.voxel;
    let mut snapped = 0;
    for p in &mut mesh.positions {
        if p.y < limit {
            p.y = top;
            snapped += 1;
        }
    }
    let low = mesh
        .positions
        .iter()
        .map(|p| p.y)
        .fold(f32::INFINITY, f32::min);
    TableContact {
        table_top_m: top,
        snapped_vertices: snapped,
        clearance_m: low - top,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::mesh::marching::extract_surface;
    use glam::Vec3;

    const SET: PlinthSettings = PlinthSettings {
        iso: 0.5,
        band: 0.001,
        max_band: 0.02,
        margin: 0.001,
    };

    fn scene_with_gap(gap: f32) -> Scene {
        let text = include_str!("../../../scenes/desk_mirror.toml");
        let mut s = Scene::parse(text, std::path::Path::new("desk_mirror.toml")).unwrap();
        let top = s.table.as_ref().unwrap().top_center.y;
        s.object.center.y = top + gap + 0.5 * s.object.extent;
        s
    }

    /// A 16³ grid with a bar (x 6..10, z 6..10) from layer 5 up to 12 and a wider slab on top.
    fn bar(geom: &GridGeometry) -> (Vec<f32>, Vec<[f32; 3]>) {
        let mut occ = vec![0.0f32; geom.len()];
        let mut col = vec![[0.5f32; 3]; geom.len()];
        for y in 5..14 {
            for z in 6..10 {
                let xs = if y >= 12 { 2..14 } else { 6..10 };
                for x in xs {
                    occ[geom.index(x, y, z)] = 0.9;
                    col[geom.index(x, y, z)] = if y == 5 { [1.0, 0.0, 0.0] } else { [0.0; 3] };
                }
            }
        }
        (occ, col)
    }

    #[test]
    fn the_lowest_part_grows_down_to_the_table_and_the_mesh_rests_on_it() {
        for gap in [0.0, 0.004] {
            let scene = scene_with_gap(gap);
            let geom = GridGeometry::new(&scene, 16);
            let (mut occ, mut col) = bar(&geom);
            let mut r = grow_plinth(&geom, &mut occ, &mut col, &scene, &SET).unwrap();
            assert!(r.stands, "the bar stands on its own footprint: {r:?}");
            assert_eq!(r.lowest_layer, 5);
            assert_eq!(r.plinth_columns, 16, "the bar's 4 × 4 footprint");
            assert_eq!(r.plinth_voxels, 16 * 5);
            // Only under the footprint, with the lowest voxel's colour.
            assert_eq!(occ[geom.index(7, 0, 7)], 1.0);
            assert_eq!(col[geom.index(7, 0, 7)], [1.0, 0.0, 0.0]);
            assert_eq!(occ[geom.index(3, 0, 7)], 0.0, "not under the slab");
            let mut mesh = extract_surface(&geom, &occ, 0.5);
            let before = mesh.positions.iter().map(|p| p.y).fold(f32::MAX, f32::min);
            assert!(
                before >= r.table_top_m + gap - 1e-6,
                "marching cubes stays inside the grid"
            );
            snap_to_table(&mut mesh, &geom, &mut r);
            assert!(r.snapped_vertices > 0);
            assert_eq!(r.clearance_m, 0.0, "gap {gap}");
            assert!((r.plinth_height_m - (gap + 5.0 * geom.voxel)).abs() < 1e-6);
            assert_eq!(metrics::Topology::new(&mesh).components(), 1);
            assert_eq!(metrics::Topology::new(&mesh).boundary_edges(), 0);
            assert!(mesh.signed_volume() > 0.0, "still oriented outwards");
        }
    }

    #[test]
    fn the_footprint_grows_until_the_centre_of_mass_is_over_it() {
        let scene = scene_with_gap(0.0);
        let geom = GridGeometry::new(&scene, 32);
        // A heavy block (x 4..28, y 10..20) whose underside slopes: its lowest voxel, at
        // x = 4, is a corner far from the centre of mass at x = 16.
        let mut occ = vec![0.0f32; geom.len()];
        let mut col = vec![[0.5f32; 3]; geom.len()];
        for z in 12..20 {
            for x in 4..28 {
                for y in (4 + (x - 4) / 2)..20 {
                    occ[geom.index(x, y, z)] = 0.9;
                }
            }
        }
        let mut small = occ.clone();
        let fixed = PlinthSettings {
            max_band: SET.band,
            ..SET
        };
        let r0 = grow_plinth(&geom, &mut small, &mut col.clone(), &scene, &fixed).unwrap();
        assert!(!r0.stands && r0.tipping_margin_m < 0.0, "{r0:?}");
        let r = grow_plinth(&geom, &mut occ, &mut col, &scene, &SET).unwrap();
        assert!(r.stands && r.tipping_margin_m >= SET.margin, "{r:?}");
        assert!(r.band_m > r0.band_m && r.plinth_columns > r0.plinth_columns);
        assert!(r.band_m <= SET.max_band + geom.voxel);
        // Still only under the design: nothing beyond its x range.
        assert!((0..geom.n).all(|y| occ[geom.index(2, y, 15)] == 0.0));
    }

    #[test]
    fn under_a_wide_slab_the_plinth_is_inset_where_no_view_sees_it() {
        let scene = scene_with_gap(0.0);
        let geom = GridGeometry::new(&scene, 32);
        let mut occ = vec![0.0f32; geom.len()];
        for z in 4..28 {
            for y in 3..9 {
                for x in 4..28 {
                    occ[geom.index(x, y, z)] = 0.9;
                }
            }
        }
        let mut col = vec![[0.5f32; 3]; geom.len()];
        let r = grow_plinth(&geom, &mut occ, &mut col, &scene, &SET).unwrap();
        assert!(r.stands && r.hidden, "{r:?}");
        assert!(
            r.plinth_columns > 0 && r.plinth_columns < 24 * 24 * 6 / 10,
            "inset: {r:?}"
        );
        // The slab's rim has no plinth under it; its middle has.
        assert_eq!(occ[geom.index(4, 0, 16)], 0.0);
        assert_eq!(occ[geom.index(16, 0, 27)], 0.0);
        assert_eq!(occ[geom.index(16, 0, 16)], 1.0);
    }

    #[test]
    fn no_table_or_a_volume_inside_it_is_reported_not_guessed() {
        let mut scene = scene_with_gap(0.0);
        let geom = GridGeometry::new(&scene, 16);
        let (mut occ, mut col) = bar(&geom);
        let low = scene_with_gap(-0.01);
        let g2 = GridGeometry::new(&low, 16);
        assert_eq!(
            grow_plinth(&g2, &mut occ.clone(), &mut col.clone(), &low, &SET),
            Err(RestSkipped::VolumeInTable)
        );
        scene.table = None;
        assert_eq!(
            grow_plinth(&geom, &mut occ, &mut col, &scene, &SET),
            Err(RestSkipped::NoTable)
        );
        let empty = GridGeometry {
            n: 16,
            min: Vec3::new(-0.035, 0.75, 0.01),
            voxel: 0.07 / 16.0,
        };
        let (mut z, mut c) = (vec![0.0; empty.len()], vec![[0.0; 3]; empty.len()]);
        assert_eq!(
            grow_plinth(&empty, &mut z, &mut c, &scene_with_gap(0.0), &SET),
            Err(RestSkipped::Empty)
        );
    }
}
