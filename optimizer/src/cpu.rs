//! Run-time choice of the x86-64-v3 (AVX2 + FMA) code path for the per-voxel loops, as the
//! path tracer does for its tiles. The loops are written once, `#[inline(always)]`, and
//! compiled twice: for the baseline target and inside a `#[target_feature]` wrapper that
//! runs when the CPU has the features (8-wide instead of 4-wide vectors). Rust never
//! contracts `a·b + c` into an FMA, and the loops have no reductions, so both paths give
//! the same bits.

/// Whether this CPU runs x86-64-v3 code (the check is cached by `std`).
#[inline]
pub fn has_v3() -> bool {
    #[cfg(target_arch = "x86_64")]
    {
        std::is_x86_feature_detected!("avx2") && std::is_x86_feature_detected!("fma")
    }
    #[cfg(not(target_arch = "x86_64"))]
    {
        false
    }
}
