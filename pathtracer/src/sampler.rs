//! Per-pixel random streams (the pbrt-v4 / Mitsuba 3 `Sampler`, independent flavour).
//!
//! Every pixel gets its own PCG32 stream seeded from (render seed, view stream, pixel index)
//! through a 64-bit mix, so a pixel's samples never depend on which thread renders it or in
//! which order tiles run: the image is bit-identical for any thread count.

/// PCG32 (O'Neill 2014, XSH-RR output): small state, fast, good statistical quality.
#[derive(Debug, Clone)]
pub struct PixelSampler {
    state: u64,
    inc: u64,
}

const PCG_MULT: u64 = 6_364_136_223_846_793_005;

/// SplitMix64 finaliser: decorrelates nearby seeds (neighbouring pixels, views).
pub fn mix64(mut z: u64) -> u64 {
    z = z.wrapping_add(0x9E37_79B9_7F4A_7C15);
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

impl PixelSampler {
    /// The stream of pixel `pixel` of view `stream` in a render seeded with `seed`.
    pub fn new(seed: u64, stream: u64, pixel: u64) -> Self {
        let s = mix64(seed ^ mix64(stream ^ mix64(pixel)));
        // The increment selects one of 2^63 sequences; it must be odd.
        let inc = (mix64(s ^ 0xA5A5_A5A5_5A5A_5A5A) << 1) | 1;
        let mut p = PixelSampler { state: 0, inc };
        p.next_u32();
        p.state = p.state.wrapping_add(s);
        p.next_u32();
        p
    }

    #[inline]
    pub fn next_u32(&mut self) -> u32 {
        let old = self.state;
        self.state = old.wrapping_mul(PCG_MULT).wrapping_add(self.inc);
        let xorshifted = (((old >> 18) ^ old) >> 27) as u32;
        let rot = (old >> 59) as u32;
        xorshifted.rotate_right(rot)
    }

    /// Uniform in [0, 1): 24 random mantissa bits, so 1.0 is never returned.
    #[inline]
    pub fn next_1d(&mut self) -> f32 {
        (self.next_u32() >> 8) as f32 * (1.0 / (1u32 << 24) as f32)
    }

    #[inline]
    pub fn next_2d(&mut self) -> [f32; 2] {
        [self.next_1d(), self.next_1d()]
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn streams_are_reproducible_and_distinct() {
        let mut a = PixelSampler::new(7, 1, 42);
        let mut b = PixelSampler::new(7, 1, 42);
        let mut c = PixelSampler::new(7, 1, 43);
        let va: Vec<u32> = (0..16).map(|_| a.next_u32()).collect();
        let vb: Vec<u32> = (0..16).map(|_| b.next_u32()).collect();
        let vc: Vec<u32> = (0..16).map(|_| c.next_u32()).collect();
        assert_eq!(va, vb);
        assert_ne!(va, vc);
    }

    #[test]
    fn uniform_mean_and_variance() {
        // Mean 1/2 and variance 1/12 of U[0,1): with n = 200k the standard error of the mean
        // is sqrt(1/12/n) ≈ 6.5e-4; 5 standard errors bound it.
        let mut s = PixelSampler::new(1, 2, 3);
        let n = 200_000;
        let (mut sum, mut sq) = (0.0f64, 0.0f64);
        for _ in 0..n {
            let x = s.next_1d() as f64;
            assert!((0.0..1.0).contains(&x));
            sum += x;
            sq += x * x;
        }
        let mean = sum / n as f64;
        let var = sq / n as f64 - mean * mean;
        let se = (1.0f64 / 12.0 / n as f64).sqrt();
        assert!((mean - 0.5).abs() < 5.0 * se, "{mean}");
        assert!((var - 1.0 / 12.0).abs() < 0.002, "{var}");
    }
}
