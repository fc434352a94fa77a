//! Full-image renders with the design renderer (previews, design-time metrics, PAC scores):
//! every pixel centre, no jitter, rows in parallel.

use super::ray_sampler::{full_image, DesignView};
use super::raymarcher::{forward, MarchSettings, Pixel, Volume};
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
