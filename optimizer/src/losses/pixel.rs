//! Pixel losses on a batch of rendered rays of one view, with their gradients with respect
//! to each ray's alpha and colour.
//!
//! Shape: `bce·mean(W·BCE(A, T)) + iou·(1 − ΣAT / Σ(A + T − AT)) + w_out·mean((1−T)·f·A)
//! \+ fill·mean(T·(1 − A))`.
//!
//! Colour, over the target foreground: `l1·L1(C, A·t) + cross·(L1(C, A·t) −
//! wrong_factor·mean(min(L1(C, A·m_other), margin)))`, `C` the rendered (premultiplied)
//! colour and `A` its alpha, so a pixel that is not yet opaque is not pushed to a brighter
//! colour to make up for it; `m_other` is the other target's mean foreground colour.

use super::config::{ColourLossConfig, ShapeLossConfig};
use crate::render::Pixel;
use crate::stabilisers::ViewTargets;
use serde::{Deserialize, Serialize};

/// Loss terms (already weighted), summed over the views.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
pub struct LossTerms {
    pub bce: f32,
    pub iou: f32,
    pub outside: f32,
    pub fill: f32,
    pub colour_l1: f32,
    pub cross: f32,
    pub laplacian: f32,
    pub tv: f32,
    pub sparsity: f32,
    pub binarisation: f32,
    pub ivp: f32,
    pub colour_tv: f32,
}

impl LossTerms {
    pub fn total(&self) -> f32 {
        self.bce
            + self.iou
            + self.outside
            + self.fill
            + self.colour_l1
            + self.cross
            + self.laplacian
            + self.tv
            + self.sparsity
            + self.binarisation
            + self.ivp
            + self.colour_tv
    }
}

/// Gradient of the loss with respect to one ray's alpha and colour.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct PixelGrad {
    pub alpha: f32,
    pub colour: [f32; 3],
}

/// Weights of one iteration's pixel losses.
#[derive(Debug, Clone, Copy)]
pub struct PixelLossWeights {
    pub shape: f32,
    pub colour: f32,
    pub outside: f32,
}

/// Adds the losses of one view's rays (`pixels[r]` rendered at `pixel_index[r]`) to `terms`
/// and writes their gradients to `grads`.
#[allow(clippy::too_many_arguments)]
pub fn pixel_losses(
    t: &ViewTargets,
    pixel_index: &[u32],
    pixels: &[Pixel],
    shape: &ShapeLossConfig,
    colour: &ColourLossConfig,
    w: PixelLossWeights,
    terms: &mut LossTerms,
    grads: &mut [PixelGrad],
) {
    let b = pixels.len().max(1) as f32;
    let (mut inter, mut union) = (0.0f64, 0.0f64);
    let mut nfg = 0.0f32;
    for (r, p) in pixels.iter().enumerate() {
        let m = t.mask[pixel_index[r] as usize];
        let a = p.alpha as f64;
        inter += a * m as f64;
        union += a + m as f64 - a * m as f64;
        nfg += m;
    }
    let (inter, union) = (inter as f32, (union as f32).max(1e-6));
    let nfg = nfg.max(1.0);
    let lo = shape.eps;
    let hi = 1.0 - shape.eps;
    for (r, p) in pixels.iter().enumerate() {
        let i = pixel_index[r] as usize;
        let m = t.mask[i];
        let a = p.alpha;
        let mut g = 0.0f32;
        if w.shape > 0.0 {
            // Weighted BCE, the clamp's flat parts having zero gradient.
            let ac = a.clamp(lo, hi);
            let wb = t.bce_weight[i] * shape.bce * w.shape / b;
            terms.bce += wb * -(m * ac.ln() + (1.0 - m) * (1.0 - ac).ln());
            if a > lo && a < hi {
                g += wb * (ac - m) / (ac * (1.0 - ac));
            }
            // Soft IoU: d(1 − I/U)/da = −(m·U − I·(1 − m)) / U².
            g += -shape.iou * w.shape * (m * union - inter * (1.0 - m)) / (union * union);
            let wo = w.outside * w.shape / b;
            terms.outside += wo * (1.0 - m) * t.far_weight[i] * a;
            g += wo * (1.0 - m) * t.far_weight[i];
            let wf = shape.fill * w.shape / b;
            terms.fill += wf * m * (1.0 - a);
            g -= wf * m;
        }
        let mut gc = [0.0f32; 3];
        if w.colour > 0.0 && m > 0.5 {
            let target = t.colour[i];
            let k_l1 = (colour.l1 + colour.cross) * w.colour / (3.0 * nfg);
            let mut l1 = 0.0;
            let mut wrong = 0.0;
            for ch in 0..3 {
                let d = p.colour[ch] - a * target[ch];
                l1 += d.abs();
                gc[ch] += k_l1 * d.signum();
                g -= k_l1 * d.signum() * target[ch];
                wrong += (p.colour[ch] - a * t.other_mean[ch]).abs() / 3.0;
            }
            terms.colour_l1 += colour.l1 * w.colour * l1 / (3.0 * nfg);
            let margin = colour.wrong_margin;
            let k_wrong = colour.cross * colour.wrong_factor * w.colour / nfg;
            terms.cross += colour.cross * w.colour * l1 / (3.0 * nfg) - k_wrong * wrong.min(margin);
            if wrong < margin {
                for ch in 0..3 {
                    let sgn = (p.colour[ch] - a * t.other_mean[ch]).signum();
                    gc[ch] -= k_wrong * sgn / 3.0;
                    g += k_wrong * sgn * t.other_mean[ch] / 3.0;
                }
            }
        }
        grads[r] = PixelGrad {
            alpha: g,
            colour: gc,
        };
    }
    if w.shape > 0.0 {
        terms.iou += shape.iou * w.shape * (1.0 - inter / union);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn targets() -> ViewTargets {
        let n = 6usize;
        let mask: Vec<f32> = (0..n * n)
            .map(|i| ((i % n) >= 2 && (i % n) < 5) as u8 as f32)
            .collect();
        ViewTargets {
            width: n as u32,
            height: n as u32,
            colour: (0..n * n)
                .map(|i| [0.1 * (i % 7) as f32, 0.5, 0.9])
                .collect(),
            distance: (0..n * n).map(|i| (i % 3) as f32).collect(),
            far_weight: (0..n * n).map(|i| 1.0 + 0.2 * (i % 5) as f32).collect(),
            bce_weight: (0..n * n).map(|i| 1.0 + 0.1 * (i % 4) as f32).collect(),
            far_max: 3.0,
            other_mean: [0.4, 0.45, 0.2],
            mask,
        }
    }

    #[test]
    fn gradients_match_finite_differences() {
        let t = targets();
        let idx: Vec<u32> = (0..36).step_by(2).map(|i| i as u32).collect();
        let mut px: Vec<Pixel> = idx
            .iter()
            .map(|&i| Pixel {
                alpha: 0.05 + 0.9 * ((i * 37) % 11) as f32 / 11.0,
                colour: [0.3 + 0.01 * i as f32, 0.2, 0.77],
            })
            .collect();
        let (s, c) = (ShapeLossConfig::default(), ColourLossConfig::default());
        let w = PixelLossWeights {
            shape: 1.0,
            colour: 0.7,
            outside: 2.0,
        };
        let eval = |px: &[Pixel]| {
            let mut terms = LossTerms::default();
            let mut g = vec![PixelGrad::default(); px.len()];
            pixel_losses(&t, &idx, px, &s, &c, w, &mut terms, &mut g);
            (terms.total() as f64, g)
        };
        let (_, g) = eval(&px);
        let h = 1e-3f32;
        for r in 0..px.len() {
            px[r].alpha += h;
            let lp = eval(&px).0;
            px[r].alpha -= 2.0 * h;
            let lm = eval(&px).0;
            px[r].alpha += h;
            let fd = ((lp - lm) / (2.0 * h as f64)) as f32;
            assert!(
                (fd - g[r].alpha).abs() < 1e-3 + 1e-2 * fd.abs(),
                "alpha {r}: {fd} vs {}",
                g[r].alpha
            );
            px[r].colour[0] += h;
            let lp = eval(&px).0;
            px[r].colour[0] -= 2.0 * h;
            let lm = eval(&px).0;
            px[r].colour[0] += h;
            let fd = ((lp - lm) / (2.0 * h as f64)) as f32;
            assert!(
                (fd - g[r].colour[0]).abs() < 1e-3 + 1e-2 * fd.abs(),
                "colour {r}: {fd} vs {}",
                g[r].colour[0]
            );
        }
    }
}
