//! The last line against a panic inside a loader (ours or a dependency's):
//! it becomes an error about the file instead of exit 101 mid-batch. Every
//! known cause is checked before the code that would panic; this is not the
//! plan, only the net under it.

use std::panic::{AssertUnwindSafe, catch_unwind};

/// What every message of a caught panic says.
pub(crate) const INTERNAL_ERROR: &str = "an internal error, please report it";

thread_local! {
    /// Panics caught on this thread: the fuzz entries compare it before and
    /// after a load (a message can be forged by the input; this cannot).
    static CAUGHT: std::cell::Cell<u64> = const { std::cell::Cell::new(0) };
}

/// Counts a caught panic (also for the image decoders' own net).
pub(crate) fn note_caught() {
    CAUGHT.with(|c| c.set(c.get() + 1));
}

/// Panics caught so far on this thread.
pub(crate) fn caught() -> u64 {
    CAUGHT.with(|c| c.get())
}

/// Runs `load`; a panic becomes `error(message)`.
pub(crate) fn guard<T, E>(load: impl FnOnce() -> Result<T, E>, error: impl FnOnce(String) -> E) -> Result<T, E> {
    // The loaders build fresh values and share nothing mutable, so nothing
    // half-updated outlives the unwind.
    match catch_unwind(AssertUnwindSafe(load)) {
        Ok(result) => result,
        Err(payload) => {
            note_caught();
            let what = payload
                .downcast_ref::<&str>()
                .map(|s| s.to_string())
                .or_else(|| payload.downcast_ref::<String>().cloned())
                .unwrap_or_default();
            Err(error(format!("the loader failed on this file ({INTERNAL_ERROR}): {what}")))
        }
    }
}
