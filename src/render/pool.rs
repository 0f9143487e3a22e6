//! The renderer's threads: a rayon pool of its own when it draws on more than one
//! thread, which the calling thread may join (`RendererBuilder::join_calling_thread`).
//!
//! Design: one entry into the pool per frame, for the per-vertex systems and the fill
//! together (03127e7), and, for the commands, the caller's thread as one of the pool's
//! threads, so that a frame starts and ends without handing work to a thread that must
//! wake up: 1.28 → 1.23 ms for Gouraud at 1080p on two threads (README's step figures).

use super::RenderError;
use std::sync::Arc;

/// The number of threads `0` stands for: one per available core.
pub(super) fn default_threads() -> usize {
    std::thread::available_parallelism().map_or(1, |n| n.get())
}

/// A pool of `threads` threads named `phong-raster-{i}`, or none for one thread (the
/// work then runs on the caller's thread). With `on_this_thread`, the calling thread
/// becomes one of them (rayon's `use_current_thread`; ignored when it already belongs
/// to a pool). Fails only when the threads cannot be started.
pub(super) fn thread_pool(
    threads: usize,
    on_this_thread: bool,
) -> Result<Option<Arc<rayon::ThreadPool>>, RenderError> {
    if threads <= 1 {
        return Ok(None);
    }
    let builder = || {
        rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .thread_name(|i| format!("phong-raster-{i}"))
    };
    let joined = if on_this_thread {
        builder().use_current_thread().build().ok()
    } else {
        None
    };
    let pool = match joined {
        Some(pool) => pool,
        None => builder()
            .build()
            .map_err(|e| RenderError::Threads(e.to_string()))?,
    };
    Ok(Some(Arc::new(pool)))
}
