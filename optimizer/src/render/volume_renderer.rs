//! The forward/backward pass of one training batch, as PyTorch3D's `VolumeRenderer` joins its
//! ray sampler and raymarcher: the batch's rays are marched in fixed chunks in parallel,
//! each ray's points recorded; given the pixel gradients, each chunk back-propagates its rays
//! into its own gradient buckets, and the buckets are summed into the grid in chunk order.
//! The fixed chunks make the result independent of the thread count.

use super::gradients::{GradBuckets, PointGrad};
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
    pub fn forward(
        &mut self,
        vols: &[Volume; 2],
        batch: &RayBatch,
        settings: &MarchSettings,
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
        self.records[..nchunks]
            .par_iter_mut()
            .zip(self.chunks.par_iter())
            .for_each(|(rec, &(v, s, e))| {
                rec.points.clear();
                rec.ends.clear();
                rec.pixels.clear();
                for r in s..e {
                    let px = forward(&vols[v], &batch.points[r], settings, Some(&mut rec.points));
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
                                    field: field_id,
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
