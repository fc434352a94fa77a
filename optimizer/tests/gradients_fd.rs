//! Finite-difference checks of the whole backward pass — logits and colours through the
//! density mapping, the emission–absorption renderer of both views (the mirror view's rays
//! reflected) and every pixel loss — in both projections.

// Index loops over voxels and channels read plainer than zipped iterators here.
#![allow(clippy::needless_range_loop)]

use crate::common;

use optimizer::losses::{pixel_losses, LossTerms, PixelGrad, PixelLossWeights};
use optimizer::render::{backward, forward, MarchSettings, Volume};
use optimizer::render::{design_views, sample_batch, RayBatch};
use optimizer::render::{GradBuckets, PointGrad};
use optimizer::DesignConfig;
use optimizer::{BlockGrid, DensityParams, DesignField};
use scenes::{Projection, ViewerAngle};

const P: DensityParams = DensityParams {
    t1: 1.3,
    t2: 0.6,
    b: 0.2,
};

fn setup(projection: Projection) -> (common::Owned, DesignField, RayBatch) {
    let cfg = DesignConfig {
        grid: 12,
        ..Default::default()
    };
    let o = common::problem_for(common::scene(projection), cfg, &|g| common::cube(g, 3, 9));
    let mut field = DesignField::new(o.geom, &o.cfg.field, 1);
    // Varied logits and colours, so every code path has non-trivial values.
    for i in 0..o.geom.len() {
        let h = ((i * 2654435761) % 1000) as f32 / 1000.0;
        field.logits[i] = -1.0 + 3.0 * h;
        field.colours[0][i] = [h, 1.0 - h, 0.5 * h + 0.2];
    }
    let angle = ViewerAngle::new(0, 40.0, 4.0);
    let views = design_views(&o.scene, &angle, o.w, o.h);
    let mut batch = RayBatch::default();
    sample_batch(&views, &o.geom, o.spacing, 64, true, 3, 0, &mut batch);
    (o, field, batch)
}

/// The loss of the batch, and (with `grads`) its gradient w.r.t. logits and colours.
fn loss(
    o: &common::Owned,
    field: &DesignField,
    batch: &RayBatch,
    grads: Option<(&mut Vec<f32>, &mut Vec<[f32; 3]>)>,
) -> f64 {
    let geom = o.geom;
    let (mut occ, mut dens) = (Vec::new(), Vec::new());
    field.evaluate(P, &mut occ, &mut dens);
    let mut blocks = BlockGrid::default();
    blocks.build(&geom, &dens, 4);
    let vol = Volume {
        geom: &geom,
        density: &dens,
        colour: Some(&field.colours[0]),
        blocks: &blocks,
    };
    // No early termination or skipping: both are thresholds, not smooth.
    let s = MarchSettings {
        termination: 0.0,
        skip: 0.0,
    };
    let mut records: Vec<Vec<optimizer::render::Point>> = Vec::new();
    let pixels: Vec<_> = batch
        .points
        .iter()
        .map(|p| {
            let mut rec = Vec::new();
            let px = forward(&vol, p, &s, Some(&mut rec));
            records.push(rec);
            px
        })
        .collect();
    let mut terms = LossTerms::default();
    let mut pg = vec![PixelGrad::default(); batch.len()];
    let w = PixelLossWeights {
        shape: 1.0,
        colour: 0.8,
        outside: 2.0,
    };
    for v in 0..2 {
        let (a, b) = batch.ranges[v];
        pixel_losses(
            &o.targets[v],
            &batch.pixel[a..b],
            &pixels[a..b],
            &o.cfg.shape_loss,
            &o.cfg.colour_loss,
            w,
            &mut terms,
            &mut pg[a..b],
        );
    }
    if let Some((gl, gc)) = grads {
        let mut buckets = GradBuckets::new(geom.n);
        buckets.prepare(1);
        for (r, rec) in records.iter().enumerate() {
            backward(rec, pg[r].alpha, pg[r].colour, |pos, d, c| {
                GradBuckets::file(
                    buckets.slab_shift(),
                    geom.n,
                    &mut buckets.chunks[0],
                    PointGrad {
                        pos,
                        density: d,
                        colour: c,
                        field: 0,
                    },
                )
            });
        }
        let mut gd = vec![0.0f32; geom.len()];
        let mut gcol = vec![vec![[0.0f32; 3]; geom.len()]];
        buckets.scatter(&geom, 1, &mut gd, &mut gcol, true, true);
        *gl = (0..geom.len())
            .map(|i| {
                if field.region[i] {
                    gd[i] * P.t2 * P.t1 * occ[i] * (1.0 - occ[i])
                } else {
                    0.0
                }
            })
            .collect();
        *gc = gcol.remove(0);
    }
    terms.total() as f64
}

fn check(projection: Projection) {
    let (o, mut field, batch) = setup(projection);
    let (mut gl, mut gc) = (Vec::new(), Vec::new());
    loss(&o, &field, &batch, Some((&mut gl, &mut gc)));
    // The loss is accumulated in f32 (as in training): h = 1e-2 keeps the quotient's
    // rounding (about 1e-7 / h) below the tolerance's absolute floor.
    let h = 1e-2f32;
    let floor = 3e-5f32;
    let mut order: Vec<usize> = (0..gl.len()).collect();
    order.sort_by(|&a, &b| gl[b].abs().total_cmp(&gl[a].abs()));
    for &i in order.iter().take(12) {
        field.logits[i] += h;
        let lp = loss(&o, &field, &batch, None);
        field.logits[i] -= 2.0 * h;
        let lm = loss(&o, &field, &batch, None);
        field.logits[i] += h;
        let fd = ((lp - lm) / (2.0 * h as f64)) as f32;
        assert!(
            (fd - gl[i]).abs() < 0.03 * gl[i].abs().max(fd.abs()) + floor,
            "{projection}: logit {i}: fd {fd} vs analytic {}",
            gl[i]
        );
    }
    let big = |c: [f32; 3]| c.iter().fold(0.0f32, |m, v| m.max(v.abs()));
    order.sort_by(|&a, &b| big(gc[b]).total_cmp(&big(gc[a])));
    assert!(
        big(gc[order[11]]) > 10.0 * floor,
        "colour gradients are large enough to check"
    );
    for &i in order.iter().take(12) {
        for ch in 0..3 {
            field.colours[0][i][ch] += h;
            let lp = loss(&o, &field, &batch, None);
            field.colours[0][i][ch] -= 2.0 * h;
            let lm = loss(&o, &field, &batch, None);
            field.colours[0][i][ch] += h;
            let fd = ((lp - lm) / (2.0 * h as f64)) as f32;
            assert!(
                (fd - gc[i][ch]).abs() < 0.03 * gc[i][ch].abs().max(fd.abs()) + floor,
                "{projection}: colour {i}/{ch}: fd {fd} vs analytic {}",
                gc[i][ch]
            );
        }
    }
    assert!(
        gl.iter().filter(|g| g.abs() > 1e-6).count() > 50,
        "the batch reaches many voxels"
    );
}

#[test]
fn backward_pass_matches_finite_differences_perspective() {
    check(Projection::Perspective);
}

#[test]
fn backward_pass_matches_finite_differences_orthographic() {
    check(Projection::Orthographic);
}
