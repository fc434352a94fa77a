//! Full-image renders with the design renderer (previews, design-time metrics, PAC scores):
//! every pixel centre, no jitter, rows in parallel.

use super::ray_sampler::{full_image, DesignView};
use super::raymarcher::{forward, MarchSettings, Pixel, Volume};
use rayon::prelude::*;

/// Renders one view: `width × height` pixels, row-major, row 0 at the top.
pub fn render_view(vol: &Volume, view: &DesignView, spacing: f32, s: &MarchSettings) -> Vec<Pixel> {
    let (w, h) = (view.camera.width as usize, view.camera.height as usize);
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
/// absolute colour difference over their intersection (un-premultiplied colour).
pub fn mask_metrics(pixels: &[Pixel], mask: &[f32], colour: &[[f32; 3]]) -> (f32, f32) {
    let (mut inter, mut union) = (0usize, 0usize);
    let mut err = 0.0f64;
    for (i, p) in pixels.iter().enumerate() {
        let a = p.alpha > 0.5;
        let t = mask[i] > 0.5;
        if a && t {
            inter += 1;
            for ch in 0..3 {
                err +=
                    ((p.colour[ch] / p.alpha).clamp(0.0, 1.0) - colour[i][ch]).abs() as f64 / 3.0;
            }
        }
        if a || t {
            union += 1;
        }
    }
    let iou = if union == 0 {
        1.0
    } else {
        inter as f32 / union as f32
    };
    (iou, (err / inter.max(1) as f64) as f32)
}
