//! The systems: plain functions over the [`hecs::World`], run once per frame in this
//! order by [`crate::render::Renderer`]:
//!
//! 1. [`rotation`]: `rotation ← rotation · R(axis, rate·dt)` for every [`Spin`](crate::components::Spin);
//! 2. [`transform`]: per entity, `clip_from_model`, `view_from_model` and the normal
//!    matrix (inverse transpose), composed in f64; whole entities outside the view are
//!    marked invisible here, before any per-vertex work;
//! 3. [`culling`]: back faces per triangle, tested in model space against the eye
//!    (`N_face · (p − eye) < 0` is front), and the vertices of the front faces marked;
//! 4. [`vertices`]: the normal transformation: clip-space positions, and view-space
//!    normals (and positions, when lighting needs them) for the marked vertices only;
//! 5. [`clipping`]: front faces against the view volume: those wholly outside, or of
//!    zero area on screen, are dropped and counted;
//! 6. [`shading`]: the Phong evaluation per front face (flat) or per marked vertex
//!    (Gouraud); Phong mode defers it to the fill, per pixel;
//! 7. [`fill`]: clipping, set-up and the scanline fill, in bands of rows that threads
//!    own.
//!
//! Culling comes before the per-vertex normal transformation (rather than after it,
//! as the lecture orders them) so that back-facing halves of meshes cost nothing per
//! vertex; the result is the same because the back-face test needs only the model-space
//! face normal and the eye.
//!
//! The systems keep their per-entity results in a [`RenderCache`] component that the
//! renderer adds on first sight and reuses, so steady-state frames do not allocate.

pub mod clipping;
pub mod culling;
pub mod fill;
pub mod rotation;
pub mod shading;
pub mod transform;
pub mod vertices;

use crate::optics::LightRig;
use glam::{DMat4, Mat3, Mat4, Vec3, Vec4};
use std::sync::atomic::{AtomicU32, Ordering::Relaxed};

/// The flag on an entry of [`RenderCache::faces`] that says the triangle must be clipped;
/// the rest of the entry is the triangle's index.
pub const CUT: u32 = 1 << 31;

/// Per-frame state shared by the systems: camera matrices, the light rig in view space
/// and the image size.
#[derive(Debug, Clone)]
pub struct FrameContext {
    /// Image width in pixels.
    pub width: u32,
    /// Image height in pixels.
    pub height: u32,
    /// The camera's `view_from_world`, f64.
    pub view_from_world: DMat4,
    /// The projection `clip_from_view` (depth to `[0, 1]`).
    pub clip_from_view: Mat4,
    /// Whether the projection is perspective.
    pub perspective: bool,
    /// Every light, in view space.
    pub rig: LightRig,
    /// Whether the fill depth-tests. Off when the frame draws one convex mesh with back
    /// faces culled: its front faces cannot overlap, so the test (and clearing the depth
    /// buffer) would change nothing.
    pub depth_test: bool,
    /// Changes whenever the light rig changes (kept by the renderer).
    pub rig_generation: u64,
    /// Whether per-vertex and per-face work may be split across the renderer's
    /// threads.
    pub parallel: bool,
    /// Whether the fill may write rows with masked SIMD stores
    /// ([`crate::raster::masked`]) on a CPU that has them.
    pub masked_rows: bool,
}

/// Vertex marks that threads may set at once: `marks.view()[v] == stamp` when vertex `v`
/// belongs to a front face this frame. Relaxed atomics (plain loads and stores on
/// x86-64), because the faces around one vertex may be handled by different threads.
#[derive(Debug, Default)]
pub struct Marks(Vec<AtomicU32>);

impl Clone for Marks {
    fn clone(&self) -> Self {
        Marks(self.0.iter().map(|m| AtomicU32::new(m.load(Relaxed))).collect())
    }
}

impl Marks {
    /// The number of vertices.
    pub fn len(&self) -> usize {
        self.0.len()
    }

    /// Whether there are no vertices.
    pub fn is_empty(&self) -> bool {
        self.0.is_empty()
    }

    /// `n` vertices, all unmarked (0).
    pub fn reset(&mut self, n: usize) {
        self.0.clear();
        self.0.resize_with(n, || AtomicU32::new(0));
    }

    /// Every vertex back to 0.
    pub fn clear_all(&mut self) {
        for m in &mut self.0 {
            *m.get_mut() = 0;
        }
    }

    /// The marks as plain integers, for the readers after the culling system: the
    /// exclusive borrow guarantees that no thread is setting them meanwhile.
    #[inline]
    pub fn view(&mut self) -> &[u32] {
        let len = self.0.len();
        // SAFETY: `AtomicU32` has the size, alignment and bit validity of `u32`, and
        // `&mut self` excludes every concurrent access for the returned borrow.
        unsafe { std::slice::from_raw_parts(self.0.as_ptr().cast::<u32>(), len) }
    }

    /// Marks vertex `v` with `stamp` (from any thread).
    #[inline(always)]
    pub fn set(&self, v: usize, stamp: u32) {
        self.0[v].store(stamp, Relaxed);
    }
}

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
/// counted in `kept`: `a` and `b` become the two halves of `emit(k)` for every kept `k`
/// (for which `emit` must return `Some`), in order. In parallel when `parallel`: each
/// chunk writes its own part of the outputs, found from the counts, so the result
/// does not depend on the thread count.
pub fn gather<A, B, E>(parallel: bool, n: usize, kept: &[u32], a: &mut Vec<A>, b: &mut Vec<B>, emit: E)
where
    A: Copy + Default + Send,
    B: Copy + Default + Send,
    E: Fn(usize) -> Option<(A, B)> + Sync,
{
    let total: usize = kept.iter().map(|&c| c as usize).sum();
    a.clear();
    a.resize(total, A::default());
    b.clear();
    b.resize(total, B::default());
    fn run<A: Send, B: Send, E: Fn(usize) -> Option<(A, B)> + Sync>(
        chunks: std::ops::Range<usize>,
        n: usize,
        kept: &[u32],
        a: &mut [A],
        b: &mut [B],
        emit: &E,
        parallel: bool,
    ) {
        if !parallel || chunks.len() <= 1 {
            let mut slots = a.iter_mut().zip(b.iter_mut());
            for k in chunks.start * CHUNK..(chunks.end * CHUNK).min(n) {
                if let Some((x, y)) = emit(k) {
                    // `classify` counted exactly the items kept here.
                    if let Some((sa, sb)) = slots.next() {
                        (*sa, *sb) = (x, y);
                    }
                }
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

impl FrameContext {
    /// Half the image width and height: the screen mapping's scale.
    #[inline]
    pub fn half_size(&self) -> (f32, f32) {
        (self.width as f32 * 0.5, self.height as f32 * 0.5)
    }

    /// Whether shading needs the surface position (point lights, or a viewer at a
    /// finite distance).
    #[inline]
    pub fn needs_position(&self) -> bool {
        self.perspective || !self.rig.point.is_empty()
    }
}

/// The renderer's working set for one drawable entity: what the systems computed for it
/// this frame (its matrices, front faces, transformed and shaded vertices, face row
/// ranges), kept so that the next frame reuses the allocations, and the results when
/// nothing changed.
///
/// [`Renderer::render`](crate::Renderer::render) attaches one to every entity that has a
/// [`MeshRef`](crate::MeshRef) and a [`Transform`](crate::Transform) the first time it
/// sees it; this is the only component the renderer adds to a world. It is opaque: its
/// contents are the renderer's. Removing it (or despawning the entity) frees its memory;
/// the next frame rebuilds it.
#[derive(Debug, Clone, Default)]
pub struct RenderCache {
    /// Inside the view this frame (and with finite matrices).
    pub(crate) visible: bool,
    /// `clip_from_model`.
    pub(crate) clip_from_model: Mat4,
    /// `view_from_model`.
    pub(crate) view_from_model: Mat4,
    /// The normal matrix: inverse transpose of the upper 3×3 of `view_from_model`.
    pub(crate) normal_from_model: Mat3,
    /// Model-space eye position (perspective) or view direction (orthographic, `w = 0`).
    pub(crate) eye_model: Vec4,
    /// Front-facing triangle indices; the clipping system sets [`CUT`] on those that
    /// cross the view volume's boundary and must be clipped.
    pub(crate) faces: Vec<u32>,
    /// Per-vertex clip outcodes (valid where marked), see [`crate::raster::outcode`].
    pub(crate) outcodes: Vec<u8>,
    /// Scratch of the culling system: 1 for each front-facing triangle.
    pub(crate) face_front: Vec<u8>,
    /// Scratch of the clipping system: one class and row range per front face.
    pub(crate) face_class: Vec<(u8, [u32; 2])>,
    /// Scratch of the culling and clipping compactions: items kept per chunk.
    pub(crate) kept_per_chunk: Vec<u32>,
    /// Scratch of the clipping system: the next face list.
    pub(crate) faces_next: Vec<u32>,
    /// Scratch of the culling compaction (zero-sized: never allocates).
    pub(crate) no_output: Vec<()>,
    /// The rows `[first, end)` each entry of `faces` can touch (all rows for a cut
    /// face), so that a band skips the faces outside it without reading their vertices.
    pub(crate) face_rows: Vec<[u32; 2]>,
    /// `marks.view()[v] == stamp` when vertex `v` belongs to a front face.
    pub(crate) marks: Marks,
    /// The current frame's mark.
    pub(crate) stamp: u32,
    /// Clip-space vertex positions (valid where marked).
    pub(crate) clip: Vec<Vec4>,
    /// Screen `[x, y, z, 1/w]` of the marked vertices inside the view volume (outcode
    /// 0), computed once per vertex for every face that uses it (valid there only).
    pub(crate) screen: Vec<[f32; 4]>,
    /// View-space unit vertex normals (Phong; valid where marked).
    pub(crate) normal_view: Vec<Vec3>,
    /// View-space vertex positions (when shading needs them; valid where marked).
    pub(crate) pos_view: Vec<Vec3>,
    /// Vertex colours, unclamped (Gouraud; valid where marked).
    pub(crate) vertex_color: Vec<[f32; 3]>,
    /// Packed face colours, parallel to `faces` (flat).
    pub(crate) face_color: Vec<u32>,
    /// What the working set was computed for; when this frame's is the same, the
    /// culling, vertex, clipping and shading systems keep last frame's results.
    pub(crate) key: Option<EntityKey>,
    /// Set by the transform system when `key` matched: nothing to recompute.
    pub(crate) reuse: bool,
    /// This entity's share of the culling and clipping counts, re-added when reused.
    pub(crate) counts: FrameStats,
}

/// Everything the per-entity results depend on: the matrices (which include the camera
/// and the image size), the mesh, the mode, the material and the lights.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct EntityKey {
    /// `clip_from_model`.
    pub clip_from_model: Mat4,
    /// `view_from_model`.
    pub view_from_model: Mat4,
    /// The mesh's [`crate::mesh::Mesh::id`].
    pub mesh: u64,
    /// The shading mode.
    pub mode: crate::components::ShadingMode,
    /// The material.
    pub material: crate::components::Material,
    /// [`FrameContext::rig_generation`].
    pub rig_generation: u64,
    /// The image size.
    pub size: (u32, u32),
}

/// Work counts of one frame.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct FrameStats {
    /// Drawable entities in the world.
    pub entities: u32,
    /// Entities skipped whole: outside the view, or with a non-finite transform.
    pub entities_culled: u32,
    /// Entities skipped because their transform was not finite (counted in
    /// `entities_culled` too).
    pub entities_nonfinite: u32,
    /// Triangles of the entities considered (visible or not).
    pub triangles_in: u64,
    /// Triangles of entities skipped whole.
    pub triangles_skipped: u64,
    /// Triangles dropped as back-facing or edge-on.
    pub triangles_back: u64,
    /// Triangles of zero area in model space (a subset of `triangles_back`).
    pub triangles_degenerate: u64,
    /// Triangles cut by the near/far planes or the guard band.
    pub triangles_clipped: u64,
    /// Front-facing triangles entirely outside the view volume after clipping.
    pub triangles_outside: u64,
    /// Front-facing triangles of zero or non-finite area on screen (dropped before the
    /// fill).
    pub triangles_degenerate_screen: u64,
    /// Front-facing triangles inside the view that cover no pixel centre (dropped
    /// before the fill).
    pub triangles_empty: u64,
    /// Pixels written (passed the depth test).
    pub pixels_written: u64,
    /// Whether the frame used the depth buffer (see [`FrameContext::depth_test`]).
    pub depth_test: bool,
}

impl FrameStats {
    /// Triangles left after culling.
    pub fn triangles_front(&self) -> u64 {
        self.triangles_in - self.triangles_back - self.triangles_skipped
    }

    /// Adds another frame's (or band's) counts.
    pub fn add(&mut self, o: &FrameStats) {
        self.entities += o.entities;
        self.entities_culled += o.entities_culled;
        self.entities_nonfinite += o.entities_nonfinite;
        self.triangles_in += o.triangles_in;
        self.triangles_skipped += o.triangles_skipped;
        self.triangles_back += o.triangles_back;
        self.triangles_degenerate += o.triangles_degenerate;
        self.triangles_clipped += o.triangles_clipped;
        self.triangles_outside += o.triangles_outside;
        self.triangles_degenerate_screen += o.triangles_degenerate_screen;
        self.triangles_empty += o.triangles_empty;
        self.pixels_written += o.pixels_written;
        self.depth_test |= o.depth_test;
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
                        (items[k] >= 2).then_some((k as u32, items[k]))
                    });
                });
                let got: Vec<(u32, u8)> = a.into_iter().zip(b).collect();
                assert_eq!(got, want, "n {n} parallel {parallel}");
            }
        }
    }
}
