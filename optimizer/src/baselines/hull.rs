//! The visual hull (`hull`): the two silhouettes' extrusions — A along the direct view
//! intersected with B along the mirror view — at the nominal viewer angle, reduced to its
//! largest component: the largest noise-free shape, the reference row of the tables (not the
//! paper's SA baseline, `sa.rs`, which carves this hull from deformed silhouettes). And
//! colours by projection, used by `hull`, `sa` and `sar` (which optimise no colour) so that
//! their renders look like the targets; their CS is not reported.

use crate::grid::GridGeometry;
use crate::mesh::largest_component;
use crate::render::DesignView;
use crate::targets::Target;
use glam::Vec3;
use rayon::prelude::*;

fn pixel_of(view: &DesignView, p: Vec3) -> Option<usize> {
    let (px, py) = view.project(p)?;
    let (w, h) = (view.camera().width as f32, view.camera().height as f32);
    if px < 0.0 || py < 0.0 || px >= w || py >= h {
        return None;
    }
    Some(py as usize * view.camera().width as usize + px as usize)
}

/// Voxels of `region` whose centre projects into `mask` in `view`: the view's cone.
pub(super) fn cone(
    geom: &GridGeometry,
    region: &[bool],
    view: &DesignView,
    mask: &[f32],
) -> Vec<bool> {
    (0..geom.len())
        .into_par_iter()
        .map(|i| {
            if !region[i] {
                return false;
            }
            let [x, y, z] = geom.coords(i);
            let p = geom.grid_to_world(Vec3::new(x as f32, y as f32, z as f32));
            pixel_of(view, p).is_some_and(|k| mask[k] > 0.5)
        })
        .collect()
}

/// Voxels (inside `region`) whose centre projects into both targets' masks (the two views'
/// cones intersected); the largest 26-connected component of them.
pub fn visual_hull(
    geom: &GridGeometry,
    region: &[bool],
    views: &[DesignView; 2],
    targets: [&Target; 2],
) -> Vec<bool> {
    let [a, b] = [0, 1].map(|v| cone(geom, region, &views[v], &targets[v].mask));
    let hull: Vec<bool> = a.iter().zip(&b).map(|(&a, &b)| a && b).collect();
    largest_component(geom, &hull)
}

/// Occupied voxels passed between `p` and the view's camera, marching half a voxel a step.
fn depth_towards_camera(
    geom: &GridGeometry,
    solid: &[bool],
    view: &DesignView,
    p: Vec3,
) -> Option<u32> {
    let (px, py) = view.project(p)?;
    let dir = view.ray(px, py).dir;
    let step = 0.5 * geom.voxel;
    let mut q = p - dir * step * 2.0;
    let mut count = 0u32;
    let n = geom.n as f32;
    loop {
        let u = geom.world_to_grid(q);
        if u.min_element() < -0.5 || u.max_element() > n - 0.5 {
            return Some(count);
        }
        let c = u.round().clamp(Vec3::ZERO, Vec3::splat(n - 1.0));
        if solid[geom.index(c.x as usize, c.y as usize, c.z as usize)] {
            count += 1;
        }
        q -= dir * step;
    }
}

/// Colour of every solid voxel from the view that sees it less occluded (the target's colour
/// at its projection); ties average both. Empty voxels keep `fallback`.
pub fn projection_colours(
    geom: &GridGeometry,
    solid: &[bool],
    views: &[DesignView; 2],
    targets: [&Target; 2],
    fallback: [f32; 3],
) -> Vec<[f32; 3]> {
    (0..geom.len())
        .into_par_iter()
        .map(|i| {
            if !solid[i] {
                return fallback;
            }
            let [x, y, z] = geom.coords(i);
            let p = geom.grid_to_world(Vec3::new(x as f32, y as f32, z as f32));
            let mut best = [(0u32, fallback); 2];
            let mut found = 0;
            for v in 0..2 {
                if let (Some(k), Some(d)) = (
                    pixel_of(&views[v], p),
                    depth_towards_camera(geom, solid, &views[v], p),
                ) {
                    if targets[v].mask[k] > 0.5 {
                        best[found] = (d, targets[v].colour[k]);
                        found += 1;
                    }
                }
            }
            let [(da, ca), (db, cb)] = best;
            match found {
                0 => fallback,
                1 => ca,
                _ if da < db => ca,
                _ if db < da => cb,
                _ => [0, 1, 2].map(|k| 0.5 * (ca[k] + cb[k])),
            }
        })
        .collect()
}
