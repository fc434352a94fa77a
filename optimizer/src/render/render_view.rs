//! Full-image renders with the design renderer (previews, design-time metrics, PAC scores):
//! every pixel centre, no jitter, rows in parallel.

use super::ray_sampler::{full_image, ray_points, DesignView};
use super::raymarcher::{forward, MarchSettings, Pixel, Volume};
use crate::grid::GridGeometry;
use glam::Vec3;
use rayon::prelude::*;

/// Renders one view: `width × height` pixels, row-major, row 0 at the top.
pub fn render_view(vol: &Volume, view: &DesignView, spacing: f32, s: &MarchSettings) -> Vec<Pixel> {
    let (w, h) = (view.camera().width as usize, view.camera().height as usize);
    let mut out = vec![Pixel::default(); w * h];
    out.par_chunks_mut(w).enumerate().for_each(|(y, row)| {
        let rays = full_image(view, vol.geom, spacing, y as u32);
        for (p, pts) in row.iter_mut().zip(&rays) {
            *p = forward(vol, pts, s, None);
        }
    });
    out
}

/// The alpha [`render_view`] gives a volume whose density is zero outside the voxels
/// `lo ..= hi` (per axis), marching only the pixels whose rays can reach those voxels'
/// trilinear stencils; every other pixel is 0, as in the full render, and the marched ones
/// are the same rays and bits. PAC scores hundreds of small components a pass: marching the
/// whole image for each of them was most of its time.
pub fn render_alpha_in_box(
    vol: &Volume,
    view: &DesignView,
    spacing: f32,
    s: &MarchSettings,
    lo: [usize; 3],
    hi: [usize; 3],
) -> Vec<f32> {
    let (w, h) = (view.camera().width as usize, view.camera().height as usize);
    let mut out = vec![0.0f32; w * h];
    let (x0, x1, y0, y1) = box_pixels(view, vol.geom, lo, hi, w, h);
    out.par_chunks_mut(w)
        .enumerate()
        .skip(y0)
        .take(y1.saturating_sub(y0))
        .for_each(|(y, row)| {
            for (x, a) in row.iter_mut().enumerate().take(x1).skip(x0) {
                let ray = view.ray(x as f32 + 0.5, y as f32 + 0.5);
                *a = forward(vol, &ray_points(vol.geom, &ray, spacing, 0.5), s, None).alpha;
            }
        });
    out
}

/// Pixel columns `x0..x1` and rows `y0..y1` holding every pixel centre whose ray can meet
/// the voxels `lo ..= hi`: the projection of their box grown by two voxels (a trilinear
/// stencil reaches one voxel out) and one pixel; the whole image when a corner does not
/// project.
fn box_pixels(
    view: &DesignView,
    geom: &GridGeometry,
    lo: [usize; 3],
    hi: [usize; 3],
    w: usize,
    h: usize,
) -> (usize, usize, usize, usize) {
    let (mut px0, mut px1, mut py0, mut py1) = (
        f32::INFINITY,
        f32::NEG_INFINITY,
        f32::INFINITY,
        f32::NEG_INFINITY,
    );
    for k in 0..8 {
        let corner = |a: usize| {
            if k >> a & 1 == 0 {
                lo[a] as f32 - 2.0
            } else {
                hi[a] as f32 + 3.0
            }
        };
        let p = geom.min + Vec3::new(corner(0), corner(1), corner(2)) * geom.voxel;
        match view.project(p) {
            Some((x, y)) if x.is_finite() && y.is_finite() => {
                px0 = px0.min(x);
                px1 = px1.max(x);
                py0 = py0.min(y);
                py1 = py1.max(y);
            }
            _ => return (0, w, 0, h),
        }
    }
    let clamp = |v: f32, n: usize| v.clamp(0.0, n as f32) as usize;
    (
        clamp(px0.floor() - 1.0, w),
        clamp(px1.ceil() + 1.0, w),
        clamp(py0.floor() - 1.0, h),
        clamp(py1.ceil() + 1.0, h),
    )
}

/// IoU of the rendered mask (alpha > 0.5) with a target mask, and the mean over RGB of the
/// absolute colour difference over their intersection (un-premultiplied colour): the
/// metrics crate's SS and CS, so design-time and path-traced numbers follow one rule. CS is
/// 0 (not "none") when the masks do not overlap, as `design.json` has always reported it.
pub fn mask_metrics(pixels: &[Pixel], mask: &[f32], colour: &[[f32; 3]]) -> (f32, f32) {
    let predicted: Vec<bool> = pixels.iter().map(|p| p.alpha > 0.5).collect();
    let target = metrics::mask_above(mask, 0.5);
    let albedo: Vec<[f32; 3]> = pixels
        .iter()
        .map(|p| p.colour.map(|c| (c / p.alpha).clamp(0.0, 1.0)))
        .collect();
    let iou = metrics::shape_score(&predicted, &target) as f32;
    let cs = metrics::colour_error(&predicted, &target, &albedo, colour).unwrap_or(0.0) as f32;
    (iou, cs)
}
