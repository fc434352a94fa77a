//! Rendering one camera into a [`Film`]: the image is cut into square tiles that rayon renders
//! in parallel; each pixel draws its samples from its own stream, so the result does not
//! depend on the thread count or the tile order.

use crate::camera::CameraSampler;
use crate::film::{Aovs, Film};
use crate::integrator::{trace_path, PathParams};
use crate::sampler::PixelSampler;
use crate::world::World;
use glam::Vec3;
use indicatif::ProgressBar;
use rayon::prelude::*;
use scenes::Camera;
use std::time::Instant;

/// What the tile loop needs from the settings.
#[derive(Debug, Clone, Copy)]
pub struct ViewParams {
    pub spp: u32,
    pub seed: u64,
    /// Identifies the view among all views of a render (its random streams).
    pub stream: u64,
    pub tile_size: u32,
    pub path: PathParams,
}

/// Final values of one pixel.
#[derive(Debug, Clone, Copy, Default)]
struct PixelOut {
    rgb: [f32; 3],
    albedo: [f32; 3],
    tag_direct: f32,
    tag_mirror: f32,
    depth: f32,
    normal: [f32; 3],
    variance: [f32; 3],
}

fn render_pixel(world: &World, cam: &CameraSampler, x: u32, y: u32, p: &ViewParams) -> PixelOut {
    let pixel = y as u64 * cam.camera.width as u64 + x as u64;
    let mut sampler = PixelSampler::new(p.seed, p.stream, pixel);
    // Accumulate in f64: sums of squares over many samples lose precision in f32.
    let mut sum = [0.0f64; 3];
    let mut sum_sq = [0.0f64; 3];
    let mut albedo = [0.0f64; 3];
    let mut normal = [0.0f64; 3];
    let (mut n_direct, mut n_mirror, mut n_hit) = (0u32, 0u32, 0u32);
    let mut depth = 0.0f64;
    for _ in 0..p.spp {
        let (o, d) = cam.pixel_ray(x, y, sampler.next_2d());
        let s = trace_path(world, o, d, &mut sampler, &p.path);
        // A non-finite sample would poison the pixel; it can only come from a degenerate
        // configuration, and counts as black.
        let l = if s.radiance.is_finite() {
            s.radiance
        } else {
            Vec3::ZERO
        };
        for k in 0..3 {
            sum[k] += l[k] as f64;
            sum_sq[k] += (l[k] as f64) * (l[k] as f64);
        }
        if s.tag_direct || s.tag_mirror {
            n_direct += s.tag_direct as u32;
            n_mirror += s.tag_mirror as u32;
            for (a, x) in albedo.iter_mut().zip(s.albedo) {
                *a += x as f64;
            }
        }
        if let Some(t) = s.depth {
            n_hit += 1;
            depth += t as f64;
            for (a, x) in normal.iter_mut().zip(s.normal.to_array()) {
                *a += x as f64;
            }
        }
    }
    let n = p.spp as f64;
    let tagged = (n_direct + n_mirror) as f64;
    let mean = sum.map(|s| s / n);
    PixelOut {
        rgb: mean.map(|m| m as f32),
        albedo: albedo.map(|a| {
            if tagged > 0.0 {
                (a / tagged) as f32
            } else {
                0.0
            }
        }),
        tag_direct: (n_direct as f64 / n) as f32,
        tag_mirror: (n_mirror as f64 / n) as f32,
        depth: if n_hit > 0 {
            (depth / n_hit as f64) as f32
        } else {
            0.0
        },
        normal: normal.map(|v| {
            if n_hit > 0 {
                (v / n_hit as f64) as f32
            } else {
                0.0
            }
        }),
        variance: std::array::from_fn(|k| {
            if p.spp < 2 {
                0.0
            } else {
                // Unbiased sample variance, divided by n: the variance of the mean.
                let var = (sum_sq[k] - n * mean[k] * mean[k]) / (n - 1.0);
                (var.max(0.0) / n) as f32
            }
        }),
    }
}

/// Renders `camera` with every AOV. `progress` advances by the number of samples done.
pub fn render_view(
    world: &World,
    camera: &Camera,
    params: &ViewParams,
    progress: Option<&ProgressBar>,
) -> Film {
    let start = Instant::now();
    let cam = CameraSampler::new(camera);
    let (w, h) = (camera.width, camera.height);
    let ts = params.tile_size.max(1);
    let tiles: Vec<(u32, u32)> = (0..h.div_ceil(ts))
        .flat_map(|ty| (0..w.div_ceil(ts)).map(move |tx| (tx * ts, ty * ts)))
        .collect();
    let done: Vec<Vec<PixelOut>> = tiles
        .par_iter()
        .map(|&(x0, y0)| {
            let (x1, y1) = ((x0 + ts).min(w), (y0 + ts).min(h));
            let mut out = Vec::with_capacity(((x1 - x0) * (y1 - y0)) as usize);
            for y in y0..y1 {
                for x in x0..x1 {
                    out.push(render_pixel(world, &cam, x, y, params));
                }
            }
            if let Some(pb) = progress {
                pb.inc(out.len() as u64 * params.spp as u64);
            }
            out
        })
        .collect();
    let mut aovs = Aovs::new(w as usize, h as usize);
    for (&(x0, y0), pixels) in tiles.iter().zip(&done) {
        let x1 = (x0 + ts).min(w);
        for (k, px) in pixels.iter().enumerate() {
            let x = x0 + k as u32 % (x1 - x0);
            let y = y0 + k as u32 / (x1 - x0);
            let i = (y * w + x) as usize;
            aovs.rgb[i] = px.rgb;
            aovs.albedo[i] = px.albedo;
            aovs.tag_direct[i] = px.tag_direct;
            aovs.tag_mirror[i] = px.tag_mirror;
            aovs.depth[i] = px.depth;
            aovs.normal[i] = px.normal;
            aovs.variance[i] = px.variance;
        }
    }
    Film {
        aovs,
        spp: params.spp,
        seconds: start.elapsed().as_secs_f64(),
    }
}
