//! The per-entity loop of the per-vertex and per-face systems ([`super::back_faces`],
//! [`super::normals`], [`super::view_volume`], [`super::shading`]), spread across
//! threads when a frame has more than one entity to work on.
//!
//! Each system splits one entity's work into chunks of [`CHUNK`](super::CHUNK) vertices
//! or faces for the threads, which leaves a scene of many small meshes on one thread:
//! `assets/scenes/field.toml` (1000 spheres of 960 triangles, none above one chunk) ran
//! 1.17x faster on two threads than on one (table below), its per-vertex systems all
//! on the main thread. Here the entities themselves go to the threads, in hecs batches
//! taken from a shared iterator (about [`BATCHES_PER_THREAD`] a thread), and a large
//! entity still splits its own work as before (nested parallelism). What a system
//! writes is its entity's own
//! [`RenderCache`](super::RenderCache); the counts are sums of integers, the same in any
//! order, so the frame is the same at every thread count.
//!
//! Measured (AMD EPYC Zen 5 VM, `bench --scene-file F --size 1920x1080`, alternating
//! rounds, medians, ms, against the loop in entity order on one thread):
//!
//! | scene | 1 thread | 2 threads | 1 → 2 |
//! |---|---|---|---|
//! | `field.toml`, before | 43.6 | 37.1 | 1.17x |
//! | `field.toml`, after | 42.8 | 24.3 | 1.76x |
//!
//! (3 rounds; another 5 at 2 threads: 37.8 → 26.0 ms.) `lod_field.toml` (1000 entities
//! whose levels of detail leave little work each): 6.04 → 6.21 ms on two threads, 9
//! rounds, per-round ratio 1.012 (0.963–1.050: noise), and 10.00 → 10.05 ms on one.
//! The bunny (one entity, the loop in order) 1.955 → 1.940 ms. One entity a batch
//! took the lock 4000 times a frame in `lod_field`; [`BATCHES_PER_THREAD`] batches a
//! thread instead measured the same within noise (1.039 against 1.048, 5 rounds).
//! The same 36 PNGs (`cmp`), and `tests/determinism.rs` holds two entities to the
//! same image at 2, 3, 4 and 7 threads.

use super::FrameStats;
use hecs::{Query, World};
use std::sync::Mutex;

/// Runs `body` on every entity that `Q` matches and returns the sum of the counts it
/// returns. With `parallel` and more than one such entity, the threads of the current
/// rayon pool take the entities batch by batch from a shared iterator; otherwise they
/// run in order on this thread. No allocation either way: hecs' batched iterator is on
/// the stack behind a mutex, and the workers are started by nested `rayon::join`s (rayon's
/// `par_bridge` allocates a flag per thread on every call: 4 allocations a frame).
pub(crate) fn for_each_entity<Q, F>(world: &mut World, parallel: bool, body: F) -> FrameStats
where
    Q: Query,
    for<'a> Q::Item<'a>: Send,
    F: for<'a> Fn(Q::Item<'a>) -> FrameStats + Sync,
{
    let n = world.query_mut::<Q>().into_iter().len();
    if !parallel || n < 2 {
        return world
            .query_mut::<Q>()
            .into_iter()
            .fold(FrameStats::default(), |s, item| sum(s, body(item)));
    }
    let threads = rayon::current_num_threads();
    let batch = (n / (threads * BATCHES_PER_THREAD)).clamp(1, u32::MAX as usize) as u32;
    let entities = Mutex::new(world.query_mut::<Q>().into_iter_batched(batch));
    workers(threads, &entities, &body)
}

/// How many batches of entities a thread takes on average: enough that the threads
/// finish together whatever the entities cost, few enough that the lock is cheap.
const BATCHES_PER_THREAD: usize = 16;

/// `a + b`, count by count.
fn sum(mut a: FrameStats, b: FrameStats) -> FrameStats {
    a.add(&b);
    a
}

/// `n` workers (`n ≥ 1`) draining `entities`, by nested joins; the sum of their counts.
fn workers<I, T, F>(n: usize, entities: &Mutex<I>, body: &F) -> FrameStats
where
    I: Iterator + Send,
    I::Item: IntoIterator<Item = T>,
    F: Fn(T) -> FrameStats + Sync,
{
    if n <= 1 {
        let mut total = FrameStats::default();
        loop {
            // The lock is held only to take the next batch (a poisoned lock means a
            // worker panicked, which the join propagates; the others stop).
            let Some(batch) = entities.lock().ok().and_then(|mut it| it.next()) else {
                return total;
            };
            for item in batch {
                total = sum(total, body(item));
            }
        }
    }
    let half = n / 2;
    let (a, b) = rayon::join(
        || workers(half, entities, body),
        || workers(n - half, entities, body),
    );
    sum(a, b)
}
