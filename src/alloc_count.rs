//! A counting global allocator, for tests that pin "allocates nothing".
//!
//! [`Counting`] forwards every call to the system allocator and counts the allocations
//! (`alloc`, `alloc_zeroed`, `realloc`) of the calling thread; [`allocations`] reads the count,
//! and [`live_bytes`] and [`peak_bytes`] the bytes the thread holds now and at most.
//! A binary that wants the count installs it itself:
//!
//! ```
//! use decochain::alloc_count::{allocations, Counting};
//!
//! #[global_allocator]
//! static GLOBAL: Counting = Counting;
//!
//! fn main() {
//!     let before = allocations();
//!     let v = std::hint::black_box(vec![1u8; 16]);
//!     assert_eq!(allocations(), before + 1);
//!     drop(v);
//! }
//! ```
//!
//! Without that, [`allocations`] stays 0. The count is per thread, so tests running in
//! parallel do not see each other's allocations.

use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;

thread_local! {
    static ALLOCATIONS: Cell<u64> = const { Cell::new(0) };
    /// Bytes allocated minus bytes freed by this thread (negative when it frees memory another
    /// thread allocated).
    static LIVE: Cell<i64> = const { Cell::new(0) };
    /// The largest value of `LIVE` since the last [`reset_peak`].
    static PEAK: Cell<i64> = const { Cell::new(0) };
}

fn count() {
    let _ = ALLOCATIONS.try_with(|c| c.set(c.get() + 1));
}

fn grow(bytes: i64) {
    let _ = LIVE.try_with(|live| {
        let now = live.get() + bytes;
        live.set(now);
        let _ = PEAK.try_with(|peak| peak.set(peak.get().max(now)));
    });
}

/// The system allocator, counting allocations of the calling thread.
pub struct Counting;

// SAFETY: every call is forwarded unchanged to the system allocator.
unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        count();
        grow(layout.size() as i64);
        // SAFETY: the caller's contract is passed on unchanged.
        unsafe { System.alloc(layout) }
    }
    unsafe fn alloc_zeroed(&self, layout: Layout) -> *mut u8 {
        count();
        grow(layout.size() as i64);
        // SAFETY: as above.
        unsafe { System.alloc_zeroed(layout) }
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        count();
        grow(new_size as i64 - layout.size() as i64);
        // SAFETY: as above.
        unsafe { System.realloc(ptr, layout, new_size) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        grow(-(layout.size() as i64));
        // SAFETY: as above.
        unsafe { System.dealloc(ptr, layout) }
    }
}

/// Allocations made so far by the calling thread (0 unless [`Counting`] is the global
/// allocator).
pub fn allocations() -> u64 {
    ALLOCATIONS.with(|c| c.get())
}

/// Bytes allocated minus bytes freed by the calling thread (0 unless [`Counting`] is the
/// global allocator).
pub fn live_bytes() -> i64 {
    LIVE.with(|c| c.get())
}

/// The largest [`live_bytes`] of the calling thread since its last [`reset_peak`].
pub fn peak_bytes() -> i64 {
    PEAK.with(|c| c.get())
}

/// Starts a new peak at the bytes held now.
pub fn reset_peak() {
    PEAK.with(|c| c.set(live_bytes()));
}
