//! Parallel passes over per-face and per-vertex arrays: the two passes of a stable
//! compaction ([`classify`] or [`classify_chunks`], then [`gather`]) and a parallel
//! for-each ([`for_each_indexed`]), in chunks of `CHUNK` (4096) items on the renderer's
//! rayon pool.
//!
//! Design: the first pass counts per chunk, the second lets each chunk write its own
//! part of the output, found from the counts, so the result (and the image) does not
//! depend on the thread count (9f241b3); tested against a sequential filter at every
//! size around the chunk boundaries. The class counts of a chunk are packed 16-bit
//! counters in two registers ([`tally`]): an array of counters would make each item
//! wait for the previous one's store.

/// Items per chunk of [`classify`], [`classify_chunks`] and [`gather`] (and of
/// [`for_each_indexed`]).
pub(crate) const CHUNK: usize = 4096;

/// The first pass of a stable compaction: `f(index, item)` sets each item and returns
/// its class (`< 8`) and whether it is kept. Returns how many items fell in each class;
/// `kept[c]` becomes the number kept in chunk `c`, for [`gather`]. In parallel chunks
/// when `parallel`, like [`for_each_indexed`]. [`classify_chunks`] with [`tally`] per
/// chunk.
pub fn classify<T: Send, F>(parallel: bool, items: &mut [T], kept: &mut Vec<u32>, f: F) -> [u64; 8]
where
    F: Fn(usize, &mut T) -> (u8, bool) + Sync + Send,
{
    classify_chunks(parallel, items, kept, |first, chunk| tally(first, chunk, &f))
}

/// [`classify`] a chunk at a time: `f(first, chunk)` sets the items
/// `first..first + chunk.len()` (one chunk: at most 4096 of them) and returns how many fell
/// in each class and how many are kept, as [`tally`] does. For callers that handle
/// several items at once (SIMD); the counts and outputs must not depend on how the
/// items are split into chunks.
pub fn classify_chunks<T: Send, F>(parallel: bool, items: &mut [T], kept: &mut Vec<u32>, f: F) -> [u64; 8]
where
    F: Fn(usize, &mut [T]) -> ([u64; 8], u32) + Sync + Send,
{
    kept.clear();
    kept.resize(items.len().div_ceil(CHUNK), 0);
    let chunk = |(c, (items, kept)): (usize, (&mut [T], &mut u32))| {
        let (hist, n) = f(c * CHUNK, items);
        *kept = n;
        hist
    };
    let add = |a: [u64; 8], b: [u64; 8]| std::array::from_fn(|i| a[i] + b[i]);
    if parallel && items.len() > CHUNK {
        use rayon::prelude::*;
        items
            .par_chunks_mut(CHUNK)
            .zip(kept.par_iter_mut())
            .enumerate()
            .map(chunk)
            .reduce(|| [0; 8], add)
    } else {
        items
            .chunks_mut(CHUNK)
            .zip(kept.iter_mut())
            .enumerate()
            .map(chunk)
            .fold([0; 8], add)
    }
}

/// One chunk of [`classify`]: `f(first + k, &mut items[k])` for every item, which sets
/// it and returns its class (`< 8`) and whether it is kept. Returns how many items fell
/// in each class, and how many are kept. `items` holds fewer than 2¹⁶ items (a
/// chunk).
#[inline(always)]
pub fn tally<T, F>(first: usize, items: &mut [T], f: F) -> ([u64; 8], u32)
where
    F: Fn(usize, &mut T) -> (u8, bool),
{
    const _: () = assert!(CHUNK < 1 << 16);
    debug_assert!(items.len() < 1 << 16);
    // Eight 16-bit counters packed in two registers (a chunk has fewer than 2¹⁶
    // items): `hist[class] += 1` on an array would make each item wait for the
    // previous one's store.
    let (mut lo, mut hi) = (0u64, 0u64);
    let mut n = 0;
    for (k, item) in items.iter_mut().enumerate() {
        let (class, keep) = f(first + k, item);
        let one = 1u64 << (16 * u32::from(class & 3));
        let upper = u64::from(class & 4 != 0);
        lo += one * (1 - upper);
        hi += one * upper;
        n += u32::from(keep);
    }
    let hist = std::array::from_fn(|i| {
        let word = if i < 4 { lo } else { hi };
        (word >> (16 * (i % 4))) & 0xFFFF
    });
    (hist, n)
}

/// The second pass of a stable compaction of the items `0..n` that [`classify`]
/// counted in `kept`: `a` and `b` become the values of `emit(k) = (keep, a, b)` for every
/// `k` that `emit` keeps (and `classify` counted as kept), in order. Every item's values
/// are written at the next slot, which only a kept one advances, so the loop does not
/// branch on whether an item is kept: the kept and dropped faces of a fine mesh
/// alternate unpredictably, and the branch had been mispredicted (perf put about a
/// fifth of this loop's samples on it). In parallel when `parallel`: each
/// chunk writes its own part of the outputs, found from the counts, so the result
/// does not depend on the thread count.
pub fn gather<A, B, E>(parallel: bool, n: usize, kept: &[u32], a: &mut Vec<A>, b: &mut Vec<B>, emit: E)
where
    A: Copy + Default + Send,
    B: Copy + Default + Send,
    E: Fn(usize) -> (bool, A, B) + Sync,
{
    let total: usize = kept.iter().map(|&c| c as usize).sum();
    a.clear();
    a.resize(total, A::default());
    b.clear();
    b.resize(total, B::default());
    fn run<A: Send, B: Send, E: Fn(usize) -> (bool, A, B) + Sync>(
        chunks: std::ops::Range<usize>,
        n: usize,
        kept: &[u32],
        a: &mut [A],
        b: &mut [B],
        emit: &E,
        parallel: bool,
    ) {
        if !parallel || chunks.len() <= 1 {
            let (mut at, len) = (0, a.len().min(b.len()));
            for k in chunks.start * CHUNK..(chunks.end * CHUNK).min(n) {
                let (keep, x, y) = emit(k);
                // `classify` counted exactly the items kept here, so only the items
                // after the last kept one find no slot.
                if at < len {
                    (a[at], b[at]) = (x, y);
                }
                at += usize::from(keep);
            }
            return;
        }
        let mid = chunks.start + chunks.len() / 2;
        let left: usize = kept[chunks.start..mid].iter().map(|&c| c as usize).sum();
        let ((a0, a1), (b0, b1)) = (a.split_at_mut(left), b.split_at_mut(left));
        rayon::join(
            || run(chunks.start..mid, n, kept, a0, b0, emit, true),
            || run(mid..chunks.end, n, kept, a1, b1, emit, true),
        );
    }
    run(0..kept.len(), n, kept, a, b, &emit, parallel);
}

/// Runs `f(index, item)` over `items`, on the caller's thread or, when `parallel`, in
/// chunks on the current rayon pool (the renderer's: systems run inside its
/// `install`). Chunks are large, so short arrays stay on one thread.
pub fn for_each_indexed<T: Send, F>(parallel: bool, items: &mut [T], f: F)
where
    F: Fn(usize, &mut T) + Sync + Send,
{
    if parallel && items.len() > CHUNK {
        use rayon::prelude::*;
        items.par_chunks_mut(CHUNK).enumerate().for_each(|(c, chunk)| {
            for (k, item) in chunk.iter_mut().enumerate() {
                f(c * CHUNK + k, item);
            }
        });
    } else {
        for (k, item) in items.iter_mut().enumerate() {
            f(k, item);
        }
    }
}

/// Runs `f(range, chunk)` over `items` in chunks of [`CHUNK`], `range` being the
/// chunk's indices in `items` (to cut the arrays that run alongside it): on the caller's
/// thread in one call, or, when `parallel` and there is more than one chunk, chunk by
/// chunk on the current rayon pool. For kernels that take whole slices (the vertex
/// lanes), where [`for_each_indexed`] would call them item by item.
pub fn for_each_chunk<T: Send, F>(parallel: bool, items: &mut [T], f: F)
where
    F: Fn(std::ops::Range<usize>, &mut [T]) + Sync + Send,
{
    if parallel && items.len() > CHUNK {
        use rayon::prelude::*;
        items
            .par_chunks_mut(CHUNK)
            .enumerate()
            .for_each(|(c, chunk)| f(c * CHUNK..c * CHUNK + chunk.len(), chunk));
    } else {
        let n = items.len();
        f(0..n, items);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The parallel compaction keeps exactly the selected items, in order, with the
    /// same counts as a sequential filter, at every size around the chunk boundaries.
    #[test]
    fn parallel_compaction_matches_a_sequential_filter() {
        let pool = rayon::ThreadPoolBuilder::new().num_threads(2).build().unwrap();
        for n in [0, 1, 7, CHUNK - 1, CHUNK, CHUNK + 1, 3 * CHUNK + 17, 10 * CHUNK] {
            let class_of = |k: usize| ((k * 2_654_435_761) >> 7) as u8 % 5;
            let want: Vec<(u32, u8)> = (0..n)
                .filter(|&k| class_of(k) >= 2)
                .map(|k| (k as u32, class_of(k)))
                .collect();
            let mut want_hist = [0u64; 8];
            for k in 0..n {
                want_hist[class_of(k) as usize] += 1;
            }
            for parallel in [false, true] {
                let mut items = vec![0u8; n];
                let (mut kept, mut a, mut b) = (vec![], vec![], vec![]);
                pool.install(|| {
                    let hist = classify(parallel, &mut items, &mut kept, |k, item| {
                        *item = class_of(k);
                        (*item, *item >= 2)
                    });
                    assert_eq!(hist, want_hist, "n {n} parallel {parallel}");
                    gather(parallel, n, &kept, &mut a, &mut b, |k| {
                        (items[k] >= 2, k as u32, items[k])
                    });
                });
                let got: Vec<(u32, u8)> = a.into_iter().zip(b).collect();
                assert_eq!(got, want, "n {n} parallel {parallel}");
            }
        }
    }
}
