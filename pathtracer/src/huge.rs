//! Read-only arrays on transparent huge pages, for the data the traversal reads at random
//! (BVH nodes, triangle corners, per-hit triangle records).
//!
//! A 128³ design's nodes and corners take about 30 MB: with 4 KiB pages that is some 7,500
//! pages, more than a current x86 core's second-level TLB maps (1,500–3,000 entries), so
//! many of the traversal's random loads also miss the TLB and wait for a page walk. On 2 MiB
//! pages the same data takes 15 TLB entries (measured: +2.6–3.9% on the direct view,
//! PERFORMANCE.md "Session 18"). Linux backs an anonymous mapping with huge pages when it
//! is aligned to 2 MiB and marked `MADV_HUGEPAGE` (the `madvise` setting of
//! `/sys/kernel/mm/transparent_hugepage/enabled`, the usual default); elsewhere, or when the
//! kernel declines, the array is an ordinary one with the same contents.
//!
//! Written by hand because no well-kept crate offers an aligned, `madvise`d boxed slice; the
//! one system call is declared here rather than pulling in `libc` for it.

use std::alloc::{alloc, dealloc, handle_alloc_error, Layout};
use std::ops::Deref;
use std::ptr::NonNull;

/// Arrays smaller than this stay on ordinary pages (one huge page would be mostly empty).
const MIN_HUGE_BYTES: usize = 1 << 20;
/// The x86-64 and AArch64 (4 KiB granule) huge page size.
const HUGE_PAGE: usize = 2 << 20;

#[cfg(target_os = "linux")]
mod sys {
    /// `MADV_HUGEPAGE` from `<asm-generic/mman-common.h>`.
    pub const MADV_HUGEPAGE: i32 = 14;
    extern "C" {
        pub fn madvise(addr: *mut core::ffi::c_void, len: usize, advice: i32) -> i32;
    }
}

/// A boxed slice of `Copy` values, on huge pages where the system gives them.
pub struct HugeSlice<T: Copy> {
    ptr: NonNull<T>,
    len: usize,
    /// The allocation's layout, `None` for an empty slice (nothing allocated).
    layout: Option<Layout>,
}

// SAFETY: a HugeSlice owns its values like a Box<[T]>.
unsafe impl<T: Copy + Send> Send for HugeSlice<T> {}
// SAFETY: only shared references are handed out after construction.
unsafe impl<T: Copy + Sync> Sync for HugeSlice<T> {}

impl<T: Copy> HugeSlice<T> {
    /// Copies `values` into a new array (huge-page aligned and advised when it is large).
    pub fn from_slice(values: &[T]) -> Self {
        let len = values.len();
        let bytes = std::mem::size_of_val(values);
        if bytes == 0 {
            return HugeSlice {
                ptr: NonNull::dangling(),
                len,
                layout: None,
            };
        }
        let align = if bytes >= MIN_HUGE_BYTES {
            HUGE_PAGE
        } else {
            std::mem::align_of::<T>()
        };
        // Rounded up to whole huge pages, so the last page is not shared with other data.
        let size = if align == HUGE_PAGE {
            bytes.div_ceil(HUGE_PAGE) * HUGE_PAGE
        } else {
            bytes
        };
        let layout = Layout::from_size_align(size, align).expect("array layout");
        // SAFETY: the layout has a non-zero size.
        let raw = unsafe { alloc(layout) };
        let Some(ptr) = NonNull::new(raw.cast::<T>()) else {
            handle_alloc_error(layout)
        };
        #[cfg(target_os = "linux")]
        if align == HUGE_PAGE {
            // Advice before the first touch, so the pages are faulted in huge. A refusal
            // (no THP in this kernel) leaves ordinary pages: nothing to handle.
            // SAFETY: the range is this allocation, page aligned.
            unsafe {
                sys::madvise(raw.cast(), size, sys::MADV_HUGEPAGE);
            }
        }
        // SAFETY: the allocation holds `len` values of T and does not overlap `values`.
        unsafe { std::ptr::copy_nonoverlapping(values.as_ptr(), ptr.as_ptr(), len) };
        HugeSlice {
            ptr,
            len,
            layout: Some(layout),
        }
    }
}

impl<T: Copy> Deref for HugeSlice<T> {
    type Target = [T];
    #[inline(always)]
    fn deref(&self) -> &[T] {
        // SAFETY: `ptr` holds `len` initialised values (or is dangling with len 0).
        unsafe { std::slice::from_raw_parts(self.ptr.as_ptr(), self.len) }
    }
}

impl<T: Copy> Drop for HugeSlice<T> {
    fn drop(&mut self) {
        if let Some(layout) = self.layout {
            // SAFETY: allocated in `from_slice` with this layout.
            unsafe { dealloc(self.ptr.as_ptr().cast(), layout) };
        }
    }
}

impl<'a, T: Copy> IntoIterator for &'a HugeSlice<T> {
    type Item = &'a T;
    type IntoIter = std::slice::Iter<'a, T>;
    fn into_iter(self) -> Self::IntoIter {
        self.iter()
    }
}

impl<T: Copy> From<Vec<T>> for HugeSlice<T> {
    fn from(v: Vec<T>) -> Self {
        HugeSlice::from_slice(&v)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn holds_the_values_small_large_and_empty() {
        for n in [0usize, 1, 5, 300_000] {
            let v: Vec<[f32; 3]> = (0..n).map(|i| [i as f32, -(i as f32), 0.5]).collect();
            let h = HugeSlice::from(v.clone());
            assert_eq!(&h[..], &v[..]);
            if n * 12 >= MIN_HUGE_BYTES {
                assert_eq!(
                    h.as_ptr() as usize % HUGE_PAGE,
                    0,
                    "large arrays page-aligned"
                );
            }
        }
    }
}
