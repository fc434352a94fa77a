//! The density step's per-voxel work in one sweep over the live rows: the grid regularisers'
//! gradient, IVP's penalty, the chain rule to the logits and Adam on the logits, one x-run
//! at a time, with the run's occupancy gradient and logit gradient in a row-sized buffer
//! that stays in L1 cache. As separate passes these read and wrote the occupancy gradient
//! and the logit gradient through memory four times per iteration; the passes were
//! bandwidth-bound (PERFORMANCE.md, "Optimizer speed"). The arithmetic per voxel and its
//! order are those of the separate passes, so the results are the same bit for bit (tested
//! below) and, as every row is independent, the same for any thread count.

use crate::adam::AdamStep;
use crate::field::DensityParams;
use crate::live::LiveSet;
use crate::losses::{add_sums, DensityRegulariser};
use crate::stabilisers::IvpPenalty;
use rayon::prelude::*;

/// The density parameters and Adam's state the sweep updates in place.
pub struct LogitState<'a> {
    pub logits: &'a mut [f32],
    pub m: &'a mut [f32],
    pub v: &'a mut [f32],
}

/// What the sweep reads.
pub struct SweepInputs<'a> {
    pub n: usize,
    /// Occupancy of this iteration's mapping.
    pub occ: &'a [f32],
    /// The pixel losses' gradient with respect to the density (the backward scatter's).
    pub grad_density: &'a [f32],
    pub params: DensityParams,
    pub reg: &'a DensityRegulariser<'a>,
    pub ivp: Option<IvpPenalty<'a>>,
    pub adam: AdamStep,
    /// Voxels whose logits never move (outside the design region).
    pub frozen: &'a [bool],
    pub live: &'a LiveSet,
}

/// Sums for the loss log: the regularisers' four (unweighted) and IVP's.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct SweepSums {
    pub reg: [f32; 4],
    pub ivp: f32,
}

/// Runs the sweep; with `values`, also returns the loss sums (per-row partial sums added in
/// row order), otherwise `None`.
pub fn density_sweep(inp: &SweepInputs, state: LogitState, values: bool) -> Option<SweepSums> {
    let n = inp.n;
    let rows = state
        .logits
        .par_chunks_mut(n)
        .zip(state.m.par_chunks_mut(n).zip(state.v.par_chunks_mut(n)))
        .enumerate();
    // Two row buffers per worker: the occupancy gradient, then the logit gradient.
    let init = || vec![0.0f32; 2 * n];
    if values {
        let partial: Vec<([f32; 4], f32)> = rows
            .map_init(init, |buf, (row, (p, (m, v)))| {
                let mut sums = ([0.0f32; 4], 0.0f32);
                sweep_row(inp, row, p, m, v, buf, Some(&mut sums));
                sums
            })
            .collect();
        let reg: Vec<[f32; 4]> = partial.iter().map(|s| s.0).collect();
        Some(SweepSums {
            reg: add_sums(&reg),
            ivp: inp
                .ivp
                .map(|pen| pen.value(partial.iter().map(|s| s.1)))
                .unwrap_or(0.0),
        })
    } else {
        rows.for_each_init(init, |buf, (row, (p, (m, v)))| {
            sweep_row(inp, row, p, m, v, buf, None);
        });
        None
    }
}

/// One grid row: every live run's regulariser and IVP gradient, chain rule and Adam step.
fn sweep_row(
    inp: &SweepInputs,
    row: usize,
    p: &mut [f32],
    m: &mut [f32],
    v: &mut [f32],
    buf: &mut [f32],
    mut sums: Option<&mut ([f32; 4], f32)>,
) {
    let n = inp.n;
    let (go, gl) = buf.split_at_mut(n);
    let (t1, t2) = (inp.params.t1, inp.params.t2);
    let base = row * n;
    let occ = &inp.occ[base..base + n];
    let gd = &inp.grad_density[base..base + n];
    let frozen = &inp.frozen[base..base + n];
    for &(x0, x1) in inp.live.runs(row % n, row / n) {
        let (x0, x1) = (x0 as usize, x1 as usize);
        go[x0..x1].fill(0.0);
        inp.reg
            .run(row, x0, x1, go, sums.as_deref_mut().map(|s| &mut s.0));
        if let Some(pen) = &inp.ivp {
            let mut unused = 0.0;
            let loss = match sums.as_deref_mut() {
                Some(s) => &mut s.1,
                None => &mut unused,
            };
            pen.run(n, inp.occ, row, x0, x1, go, loss);
        }
        let run = (&occ[x0..x1], &gd[x0..x1], &go[x0..x1]);
        let run_gl = &mut gl[x0..x1];
        #[cfg(target_arch = "x86_64")]
        if crate::cpu::has_v3() {
            // SAFETY: the features chain_rule_v3 is compiled for were detected.
            unsafe { chain_rule_v3(run.0, run.1, run.2, run_gl, t1, t2) };
        } else {
            chain_rule(run.0, run.1, run.2, run_gl, t1, t2);
        }
        #[cfg(not(target_arch = "x86_64"))]
        chain_rule(run.0, run.1, run.2, run_gl, t1, t2);
        inp.adam.run(
            &mut p[x0..x1],
            &mut m[x0..x1],
            &mut v[x0..x1],
            &gl[x0..x1],
            Some(&frozen[x0..x1]),
        );
    }
}

/// The chain rule to the logits over a run: ρ = clip(o·t2), o = sigmoid(t1·l − b), so
/// `gl = (∂L/∂ρ·t2 where ρ is not clipped + ∂L/∂o)·t1·o·(1 − o)`.
#[inline(always)]
fn chain_rule(occ: &[f32], gd: &[f32], go: &[f32], gl: &mut [f32], t1: f32, t2: f32) {
    let len = gl.len();
    let (occ, gd, go) = (&occ[..len], &gd[..len], &go[..len]);
    for x in 0..len {
        let o = occ[x];
        let through_density = if o * t2 < 1.0 { gd[x] * t2 } else { 0.0 };
        gl[x] = (through_density + go[x]) * t1 * o * (1.0 - o);
    }
}

/// [`chain_rule`] compiled for x86-64-v3 (`crate::cpu`): 8 lanes, the same bits.
///
/// # Safety
/// The CPU must have AVX2 and FMA ([`crate::cpu::has_v3`]).
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
unsafe fn chain_rule_v3(occ: &[f32], gd: &[f32], go: &[f32], gl: &mut [f32], t1: f32, t2: f32) {
    chain_rule(occ, gd, go, gl, t1, t2)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::adam::{Adam, AdamConfig};
    use crate::field::BlockGrid;
    use crate::grid::GridGeometry;
    use crate::losses::{density_regularisers, RegWeights};
    use crate::stabilisers::{interior_mask, ivp_loss, IvpConfig};
    use glam::Vec3;

    /// The fused sweep against the separate passes it replaces (regularisers, IVP, chain
    /// rule, Adam), on a partial live set with several runs per row: the same logits and
    /// moments bit for bit, the same loss sums, on 1 and 3 threads.
    #[test]
    fn the_sweep_equals_the_separate_passes_bit_for_bit() {
        let n = 32;
        let geom = GridGeometry {
            n,
            min: Vec3::ZERO,
            voxel: 1.0,
        };
        let len = geom.len();
        // A solid ball (so IVP has an interior) with noise, plus a far speck.
        let occ: Vec<f32> = (0..len)
            .map(|i| {
                let c = geom.coords(i);
                let d = c
                    .iter()
                    .map(|&v| (v as f32 - 9.5).powi(2))
                    .sum::<f32>()
                    .sqrt();
                let noise = ((i * 7919) % 101) as f32 / 101.0;
                let speck = c == [30, 3, 12];
                if d < 6.0 || speck {
                    0.55 + 0.44 * noise
                } else {
                    0.02 * noise
                }
            })
            .collect();
        let dens: Vec<f32> = occ.iter().map(|&o| (o * 0.8).clamp(0.0, 1.0)).collect();
        let mut blocks = BlockGrid::default();
        blocks.build(&geom, &dens, 4);
        let mut live = LiveSet::default();
        live.build(n, &blocks, 0.1);
        assert!(live.voxels() < len && live.runs(3, 12).len() >= 2);
        let ivp_cfg = IvpConfig::default();
        let mut interior = Vec::new();
        interior_mask(&geom, &occ, &ivp_cfg, &mut interior);
        let count = interior.iter().filter(|&&b| b).count();
        assert!(count > 0);
        let gd: Vec<f32> = (0..len)
            .map(|i| ((i * 104_729) % 211) as f32 / 211.0 - 0.5)
            .collect();
        let frozen: Vec<bool> = (0..len).map(|i| i % 11 == 0).collect();
        let w = RegWeights {
            laplacian: 0.05,
            tv: 0.01,
            sparsity: 0.01,
            binarisation: 0.02,
            tv_eps: 1e-3,
        };
        let params = DensityParams {
            t1: 1.7,
            t2: 1.3,
            b: 0.2,
        };
        let cfg = AdamConfig::default();
        let logits0: Vec<f32> = (0..len).map(|i| ((i % 13) as f32 - 6.0) * 0.3).collect();
        let mut adam0 = Adam::new(len);
        adam0
            .m
            .iter_mut()
            .enumerate()
            .for_each(|(i, m)| *m = (i % 7) as f32 * 1e-3);
        adam0
            .v
            .iter_mut()
            .enumerate()
            .for_each(|(i, v)| *v = (i % 5) as f32 * 1e-6);
        adam0.steps = 3;

        for values in [true, false] {
            // The separate passes.
            let (mut logits_a, mut adam_a) = (logits0.clone(), adam0.clone());
            let mut grad_occ = vec![0.0f32; len];
            let mut residual = Vec::new();
            let rv = density_regularisers(
                &geom,
                &occ,
                &interior,
                w,
                &live,
                &mut residual,
                &mut grad_occ,
                values,
            );
            let ivp = ivp_loss(n, &occ, &interior, count, &ivp_cfg, &live, &mut grad_occ);
            let mut g = gd.clone();
            for z in 0..n {
                for y in 0..n {
                    for &(x0, x1) in live.runs(y, z) {
                        for x in x0 as usize..x1 as usize {
                            let i = geom.index(x, y, z);
                            let o = occ[i];
                            let through = if o * params.t2 < 1.0 {
                                g[i] * params.t2
                            } else {
                                0.0
                            };
                            g[i] = (through + grad_occ[i]) * params.t1 * o * (1.0 - o);
                        }
                    }
                }
            }
            adam_a.step_live(
                &cfg,
                0.05,
                &mut logits_a,
                &g,
                1,
                &live,
                Some(&frozen),
                (-30.0, 30.0),
            );

            for threads in [1, 3] {
                let pool = rayon::ThreadPoolBuilder::new()
                    .num_threads(threads)
                    .build()
                    .unwrap();
                let (mut logits_b, mut adam_b) = (logits0.clone(), adam0.clone());
                let mut res = vec![0.0f32; len];
                crate::losses::laplacian_residuals(&geom, &occ, &live, &mut res);
                let reg = DensityRegulariser::new(&geom, &occ, &interior, w, &res);
                let step = adam_b.begin_step(&cfg, 0.05, (-30.0, 30.0));
                let inp = SweepInputs {
                    n,
                    occ: &occ,
                    grad_density: &gd,
                    params,
                    reg: &reg,
                    ivp: IvpPenalty::new(&interior, count, &ivp_cfg),
                    adam: step,
                    frozen: &frozen,
                    live: &live,
                };
                let sums = pool.install(|| {
                    density_sweep(
                        &inp,
                        LogitState {
                            logits: &mut logits_b,
                            m: &mut adam_b.m,
                            v: &mut adam_b.v,
                        },
                        values,
                    )
                });
                let bits = |v: &[f32]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
                assert_eq!(bits(&logits_a), bits(&logits_b), "{values} {threads}");
                assert_eq!(bits(&adam_a.m), bits(&adam_b.m));
                assert_eq!(bits(&adam_a.v), bits(&adam_b.v));
                assert_eq!(adam_a.steps, adam_b.steps);
                assert_ne!(logits_b, logits0);
                match sums {
                    Some(s) => {
                        let v = DensityRegulariser::values(&geom, w, s.reg);
                        assert_eq!(v.laplacian.to_bits(), rv.laplacian.to_bits());
                        assert_eq!(v.tv.to_bits(), rv.tv.to_bits());
                        assert_eq!(v.sparsity.to_bits(), rv.sparsity.to_bits());
                        assert_eq!(v.binarisation.to_bits(), rv.binarisation.to_bits());
                        assert_eq!(s.ivp.to_bits(), ivp.to_bits());
                        assert!(s.ivp > 0.0 && v.tv > 0.0);
                    }
                    None => assert!(!values),
                }
            }
        }
    }
}
