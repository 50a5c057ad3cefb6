//! Memory held by steps whose inputs grow (issue 18: a run's peak memory must not grow with
//! what it reads whole). Measured per thread by a counting allocator: bytes live at the peak
//! of a call, above what was live when it began.

use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;

struct Tracking;

thread_local! {
    static LIVE: Cell<isize> = const { Cell::new(0) };
    static PEAK: Cell<isize> = const { Cell::new(0) };
}

unsafe impl GlobalAlloc for Tracking {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        // `try_with`: the thread-locals may be gone while a thread is torn down.
        let _ = LIVE.try_with(|l| {
            let now = l.get() + layout.size() as isize;
            l.set(now);
            let _ = PEAK.try_with(|p| p.set(p.get().max(now)));
        });
        // SAFETY: forwarded unchanged to the system allocator.
        unsafe { System.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        let _ = LIVE.try_with(|l| l.set(l.get() - layout.size() as isize));
        // SAFETY: forwarded unchanged to the system allocator.
        unsafe { System.dealloc(ptr, layout) }
    }
}

#[global_allocator]
static GLOBAL: Tracking = Tracking;

/// Bytes allocated on this thread at the peak of `f`, above those live before it.
fn peak_of<T>(f: impl FnOnce() -> T) -> (T, usize) {
    let base = LIVE.with(Cell::get);
    PEAK.with(|p| p.set(base));
    let out = f();
    (out, (PEAK.with(Cell::get) - base).max(0) as usize)
}

#[test]
fn hashing_the_binary_for_run_json_holds_no_copy_of_it() {
    // run.json's binary_sha256 hashes the running executable: a release binary with debug
    // information is ~55 MB, which reading it whole added to every run's peak memory.
    let exe = std::env::current_exe().unwrap();
    let size = std::fs::metadata(&exe).unwrap().len() as usize;
    assert!(
        size > 4 << 20,
        "the test binary is {size} bytes: too small to tell hashing in blocks from reading it whole"
    );
    let (sha, peak) = peak_of(rflysat::report::provenance::binary_sha256);
    let sha = sha.expect("the test binary reads");
    assert_eq!(sha.len(), 64);
    assert!(
        peak < 1 << 20,
        "hashing a {size}-byte binary held {peak} bytes at its peak"
    );
}
