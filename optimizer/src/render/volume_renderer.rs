//! The forward/backward pass of one training batch, as PyTorch3D's `VolumeRenderer` joins its
//! ray sampler and raymarcher: the batch's rays are marched in fixed chunks in parallel,
//! each ray's points recorded; given the pixel gradients, each chunk back-propagates its rays
//! into its own gradient buckets, and the buckets are summed into the grid in chunk order.
//! The fixed chunks make the result independent of the thread count.

use super::gradients::{GradBuckets, PointGrad, NO_COLOUR};
use super::ray_sampler::RayBatch;
use super::raymarcher::{backward, forward, MarchSettings, Pixel, Point, Volume};
use crate::grid::GridGeometry;
use crate::losses::PixelGrad;
use rayon::prelude::*;

/// Rays per chunk: the unit of parallel work and of the deterministic summation.
const CHUNK_RAYS: usize = 128;

/// One chunk's forward results: every ray's recorded points (ray `k` ends at `ends[k]`)
/// and pixel.
#[derive(Default)]
struct ChunkRecord {
    points: Vec<Point>,
    ends: Vec<u32>,
    pixels: Vec<Pixel>,
}

/// Renders a [`RayBatch`] and back-propagates its pixel gradients; its buffers are reused
/// from one batch to the next.
#[derive(Default)]
pub struct VolumeRenderer {
    records: Vec<ChunkRecord>,
    /// `(view, first ray, end ray)` of each chunk.
    chunks: Vec<(usize, usize, usize)>,
    pixels: Vec<Pixel>,
    buckets: GradBuckets,
}

impl VolumeRenderer {
    /// A renderer for an `n`³ grid.
    pub fn new(n: usize) -> VolumeRenderer {
        VolumeRenderer {
            buckets: GradBuckets::new(n),
            ..Default::default()
        }
    }

    /// Marches every ray of `batch` through the volume of its view, recording each ray's
    /// points for [`backward`](Self::backward); returns the pixels in batch order.
    ///
    /// `colour_masks`: per view, the target mask whose pixels above 0.5 are the only ones
    /// the colour loss reads (`losses/pixel.rs`); the rays of other pixels march alpha only
    /// (their pixel's and points' colours stay 0; nothing reads them, and their colour
    /// gradient is 0 either way). `None`: every ray marches its volume as given.
    pub fn forward(
        &mut self,
        vols: &[Volume; 2],
        batch: &RayBatch,
        settings: &MarchSettings,
        colour_masks: Option<[&[f32]; 2]>,
    ) -> &[Pixel] {
        self.chunks.clear();
        for v in 0..2 {
            let (s, e) = batch.ranges[v];
            let mut a = s;
            while a < e {
                let b = (a + CHUNK_RAYS).min(e);
                self.chunks.push((v, a, b));
                a = b;
            }
        }
        let nchunks = self.chunks.len();
        if self.records.len() < nchunks {
            self.records.resize_with(nchunks, ChunkRecord::default);
        }
        let alpha_only = vols.map(|vol| Volume {
            colour: None,
            ..vol
        });
        self.records[..nchunks]
            .par_iter_mut()
            .zip(self.chunks.par_iter())
            .for_each(|(rec, &(v, s, e))| {
                rec.points.clear();
                rec.ends.clear();
                rec.pixels.clear();
                for r in s..e {
                    let colour = colour_masks.is_none_or(|m| m[v][batch.pixel[r] as usize] > 0.5);
                    let vol = if colour { &vols[v] } else { &alpha_only[v] };
                    let px = forward(vol, &batch.points[r], settings, Some(&mut rec.points));
                    rec.pixels.push(px);
                    rec.ends.push(rec.points.len() as u32);
                }
            });
        self.pixels.clear();
        let mut points = 0;
        for rec in &self.records[..nchunks] {
            self.pixels.extend_from_slice(&rec.pixels);
            points += rec.points.len();
        }
        crate::phases::record_points(points);
        &self.pixels
    }

    /// Back-propagates the pixel gradients `pgrads` (batch order) of the last
    /// [`forward`](Self::forward) into per-chunk, per-slab buckets of an `n`³ grid. With
    /// `dual` colour fields, the mirror view's colour gradients go to the second field.
    pub fn backward(&mut self, n: usize, pgrads: &[PixelGrad], dual: bool) {
        let nchunks = self.chunks.len();
        self.buckets.prepare(nchunks);
        let slab_shift = self.buckets.slab_shift();
        self.buckets.chunks[..nchunks]
            .par_iter_mut()
            .zip(self.records[..nchunks].par_iter())
            .zip(self.chunks.par_iter())
            .for_each(|((bucket, rec), &(v, s, e))| {
                let field_id = if dual { v as u8 } else { 0 };
                let mut start = 0usize;
                for (k, r) in (s..e).enumerate() {
                    let end = rec.ends[k] as usize;
                    let g = pgrads[r];
                    // A ray without a colour gradient adds nothing to the colour fields:
                    // its points are filed for the density only.
                    let field = if g.colour == [0.0; 3] {
                        NO_COLOUR
                    } else {
                        field_id
                    };
                    if g.alpha != 0.0 || g.colour != [0.0; 3] {
                        backward(&rec.points[start..end], g.alpha, g.colour, |pos, gd, gc| {
                            GradBuckets::file(
                                slab_shift,
                                n,
                                bucket,
                                PointGrad {
                                    pos,
                                    density: gd,
                                    colour: gc,
                                    field,
                                },
                            )
                        });
                    }
                    start = end;
                }
            });
    }

    /// Adds the gradients of the last [`backward`](Self::backward) to `density` (when
    /// `with_density`) and to the colour fields (when `with_colour`), in chunk order.
    pub fn scatter(
        &self,
        geom: &GridGeometry,
        density: &mut [f32],
        colours: &mut [Vec<[f32; 3]>],
        with_density: bool,
        with_colour: bool,
    ) {
        let chunks = self.chunks.len();
        self.buckets
            .scatter(geom, chunks, density, colours, with_density, with_colour);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::field::BlockGrid;
    use crate::render::{design_views, sample_batch};
    use scenes::Scene;
    use std::path::Path;

    /// Marching only the rays the colour loss reads with colour changes nothing the
    /// optimizer uses: the same alpha for every ray, the same colour where the mask is set,
    /// and the same density and colour gradients bit for bit, when the pixel gradients carry
    /// colour only inside the mask (as the colour loss's do).
    #[test]
    fn rays_outside_the_colour_mask_march_alpha_only_with_the_same_gradients() {
        let scene = Scene::parse(
            include_str!("../../../scenes/desk_mirror.toml"),
            Path::new("desk_mirror.toml"),
        )
        .unwrap();
        let n = 24;
        let geom = GridGeometry::new(&scene, n);
        let (w, h) = (48u32, 48u32);
        let views = design_views(&scene, &scenes::centre_angle(&scene.viewer), w, h);
        // A fuzzy ball, coloured by position, two colour fields.
        let c = 0.5 * (n as f32 - 1.0);
        let density: Vec<f32> = (0..geom.len())
            .map(|i| {
                let [x, y, z] = [i % n, (i / n) % n, i / (n * n)].map(|v| v as f32 - c);
                (0.9 - (x * x + y * y + z * z).sqrt() / (0.45 * n as f32)).clamp(0.0, 0.6)
            })
            .collect();
        let colours: Vec<Vec<[f32; 3]>> = (0..2)
            .map(|f| {
                (0..geom.len())
                    .map(|i| [(i % 7) as f32 / 7.0, f as f32, (i % 5) as f32 / 5.0])
                    .collect()
            })
            .collect();
        let mut blocks = BlockGrid::default();
        blocks.build(&geom, &density, 4);
        let vols = [0, 1].map(|v| Volume {
            geom: &geom,
            density: &density,
            colour: Some(colours[v].as_slice()),
            blocks: &blocks,
        });
        // The left half of each image is "inside the target".
        let mask: Vec<f32> = (0..(w * h) as usize)
            .map(|k| {
                if k % w as usize * 2 < w as usize {
                    1.0
                } else {
                    0.0
                }
            })
            .collect();
        let mut batch = RayBatch::default();
        sample_batch(&views, &geom, geom.voxel * 0.8, 400, true, 3, 5, &mut batch);
        let settings = MarchSettings {
            termination: 1e-3,
            skip: 1e-4,
        };
        let run = |masks: Option<[&[f32]; 2]>| {
            let mut r = VolumeRenderer::new(n);
            let pixels = r.forward(&vols, &batch, &settings, masks).to_vec();
            let grads: Vec<PixelGrad> = (0..batch.len())
                .map(|k| {
                    let inside = mask[batch.pixel[k] as usize] > 0.5;
                    PixelGrad {
                        alpha: 0.3 - pixels[k].alpha,
                        colour: if inside {
                            [0.2, -0.1, 0.05].map(|g| g * (1.0 + pixels[k].colour[0]))
                        } else {
                            [0.0; 3]
                        },
                    }
                })
                .collect();
            r.backward(n, &grads, true);
            let mut gd = vec![0.0f32; geom.len()];
            let mut gc = vec![vec![[0.0f32; 3]; geom.len()]; 2];
            r.scatter(&geom, &mut gd, &mut gc, true, true);
            (pixels, gd, gc)
        };
        let (all_px, all_gd, all_gc) = run(None);
        let (px, gd, gc) = run(Some([&mask, &mask]));
        let mut outside = 0;
        for (k, (a, b)) in all_px.iter().zip(&px).enumerate() {
            assert_eq!(a.alpha.to_bits(), b.alpha.to_bits(), "ray {k}");
            if mask[batch.pixel[k] as usize] > 0.5 {
                assert_eq!(a.colour, b.colour, "ray {k}");
            } else {
                assert_eq!(b.colour, [0.0; 3]);
                outside += (a.colour != [0.0; 3]) as usize;
            }
        }
        assert!(outside > 50, "{outside} rays outside the mask saw colour");
        assert!(gd == all_gd, "density gradients");
        assert!(gc == all_gc, "colour gradients");
        assert!(gd.iter().filter(|&&g| g != 0.0).count() > 500);
        assert!(gc[1].iter().filter(|&&g| g != [0.0; 3]).count() > 100);
    }
}
