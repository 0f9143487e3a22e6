//! The view-volume system: classifies the front faces against the view volume, once per
//! frame; it clips nothing. A face is kept, flagged [`CUT`] (it crosses the near or far
//! plane or the guard band: the fill clips it, with [`crate::raster::clip_triangle`], in
//! each band it reaches), or dropped and counted: outside one plane, of zero area on
//! screen, or covering no pixel centre (its extent holds none or, for a face of at most
//! four rows, the fill's own walk of it yields no span). A kept face carries the rows it
//! can touch (`RenderCache::face_rows`), so that a band skips it without reading its
//! vertices.
//!
//! Design: done once here, from the per-vertex outcodes and screen positions of the
//! normal transformation ([`super::normals`]), rather than in each band of the fill, so
//! that the bands only scan and the counts are exact at any thread count; dropping the
//! faces that cover no pixel centre here pays on fine meshes (a third of the triangles
//! of a 512x256 sphere at 640x480 cover none). The clipping itself stays in the fill:
//! only the cut faces need it, and few are. The classes are computed in parallel chunks
//! and compacted stably ([`super::classify_chunks`], [`super::gather`]); where the CPU
//! has AVX2, eight faces at a time by the kernel in `view_volume/avx2.rs`, and where it
//! has AVX-512 F and VL sixteen by the kernel in `view_volume/zmm.rs`, whose
//! specification is the scalar `Faces::class`.
//!
//! The exact test (issue 16): the extent test keeps every face whose bounding box holds
//! a pixel centre, but a third of those of a 512x256 sphere at 640x480 (36 k of 110 k a
//! frame) hold none inside the triangle, and each went through the fill's per-face
//! fetch and walk to write nothing. A kept face of at most four rows (one batch of the
//! walk: nearly every face of a fine mesh) is now walked here, by the walk itself in
//! the scalar code ([`begin_triangle`], [`Walk::next_span`](crate::raster::Walk)) and
//! by the same float operations eight faces at a time in the AVX2 kernel, and dropped
//! as empty when it yields no span; so the fill draws exactly what it drew, and the
//! images are bit-identical. Measured with `examples/stage_profile.rs` under callgrind
//! (5 frames, one thread, Gouraud, 640x480), instructions per input triangle:
//! sphere 512x256: view volume 29.5 → 36.1, fill 264.3 → 195.2, frame 412.7 → 350.2;
//! bunny: view volume 33.2 → 43.1, fill 359.6 → 322.3, frame 520 → 493. `bench`
//! medians of 5 alternated runs of 200 frames against main: sphere 9.96 → 8.19 ms
//! (1.22x), bunny 3.63 → 3.43 ms (1.06x). With more than one sample per pixel a face
//! that covers a sample but no centre is drawn, so the test is off there.
//!
//! Two later steps (issue 16, AMD EPYC Zen 5 VM, `bench --mode gouraud` on the 512x256
//! sphere at 640x480, one thread, `perf` shares of alternating runs): where no vertex
//! of the entity has an outcode set (the whole mesh inside the view volume, checked by
//! one OR over the outcodes a frame), the AVX2 kernel reads none (it had gathered three
//! dwords for every eight faces): the kernel's samples against the rest of the frame
//! 0.258 → 0.234 (three runs each). The compaction ([`super::gather`]) writes every
//! face at the next slot and advances only past a kept one, instead of branching on
//! the class (56.7 k of that sphere's 130.6 k front faces a frame are dropped as empty,
//! irregularly): its share 6.6 → 3.5 % of the frame. Together, 9 alternating rounds of 200 frames: the sphere
//! 0.905 of the time on one thread and 0.924 on two, the bunny at 640x480 0.942 and
//! 0.927 (noisy: the seed at 1080p, little changed, 1.039). The same classes, lists
//! and images.
//!
//! The tiny faces (issue 16): a kept face whose rows and screen x's fit a batch of
//! tiny triangles ([`tiny::fits`]) is classed [`KEEP_TINY`], and its entry in the face
//! list carries the [`TINY`] flag, so that the fill's loop over the faces decides it
//! from the list alone. It had read the face's three screen x's for that, loads that
//! depend on the face's vertex indices, and `perf` put most of the loop's samples just
//! after them. Same machine, `bench --size 640x480 --threads 1`, three alternating
//! runs each: the fill loop's share of the bunny's frame 8.6, 7.8, 7.7 → 4.3, 4.4,
//! 4.9 %, of the 512x256 sphere's 15.8, 11.3 → 10.1, 9.3 %, the view volume's share
//! unchanged (11.6–13.9 % against 11.6–12.5 %). 9 alternating rounds: the bunny 0.938
//! of the time on one thread and 0.964 on two, the sphere 0.957 on one; 7 at 1920x1080
//! on two threads: the 1024x512 sphere 0.868, a bumpy mesh of a million faces with
//! depth 0.960, the bunny 0.988 in Gouraud and in Phong, the seed 0.977 (noisy: the
//! rounds ranged ±15 %). The same images.
//!
//! Sixteen faces a step (issue 16): the AVX2 kernel's operations in AVX-512 registers,
//! its compare results as mask registers (blends and `and`s become mask moves, the
//! slopes masked divisions, the class counts masked adds), the vertex indices and
//! screen positions still by `load_lanes`' 16-byte loads (one per lane and vertex).
//! Same machine, `perf` shares of alternating runs: `bench --obj stanford-bunny.obj
//! --size 640x480 --threads 1`, the kernel 14.1, 14.5 → 11.2, 11.7 % of the frame (two
//! later runs of the new build: 12.2, 12.6 %; about 0.8 of its time against the rest of
//! the frame); the bumpy million-face mesh at 1920x1080 on two threads 11.9, 11.3 →
//! 9.6, 10.1 % of the run's samples, its OBJ load included (the stage waits on memory
//! there). Lost on the way: the screen positions by six 16-lane gathers (13.2 and
//! 12.9 % of the bunny's frame); the fetch of the next step's vertex indices as a
//! closure, which, called twice, was left out of line (2 % of the frame). No gain:
//! the class counts by population counts of the masks (12.3–12.9 % against
//! 12.2–12.8 %). Timings could not show the change: 11 and 21 alternating rounds
//! ranged 0.49 to 1.56 in their per-round ratios on this machine. Then each step's 16
//! results stored by six permutations and three stores ([`FaceClass`] made three
//! `u32`s, `repr(C)`, where a `(u8, [u32; 2])` had been written entry by entry with byte
//! and dword extracts): the kernel 10.95, 11.91, 12.25, 11.86, 11.30 → 11.07, 10.47,
//! 10.80, 10.43, 10.35 % of the bunny's frame (five alternating pairs). The same classes (a
//! proptest against the scalar code, as the AVX2 kernel's) and
//! images (`cmp` of 27 PNG configurations).

use super::entities::for_each_entity;
use super::{classify_chunks, gather, tally, FrameContext, FrameStats, RenderCache, CUT, TINY};
use crate::components::MeshRef;
use crate::raster::masked;
use crate::raster::scan::BATCH;
use crate::raster::span::{max_by_compare, min_by_compare};
use crate::raster::tiny;
use crate::raster::{begin_triangle, has_column_centre, row_range, Scan, Scissor, ScreenVertex};
use glam::Vec2;
use hecs::World;

#[cfg(target_arch = "x86_64")]
mod avx2;
#[cfg(target_arch = "x86_64")]
mod zmm;

// Classes of a front face, as this system finds them (`KEEP_TINY`: kept, and small
// enough for a batch of tiny triangles, the fill's `TINY` flag).
const KEEP: u8 = 0;
const KEEP_TINY: u8 = 1;
const CUT_FLAG: u8 = 2;
const OUTSIDE: u8 = 3;
const DEGENERATE: u8 = 4;
const EMPTY: u8 = 5;
// The kept classes are the lowest (the compaction keeps `class <= CUT_FLAG`).
const _: () = assert!(
    KEEP < KEEP_TINY
        && KEEP_TINY < CUT_FLAG
        && CUT_FLAG < OUTSIDE
        && OUTSIDE < DEGENERATE
        && DEGENERATE < EMPTY
);
/// The number of classes.
const CLASSES: usize = EMPTY as usize + 1;

/// Capacity for `n` items in `v` (one allocation the first time; none after).
fn for_every_face<T>(v: &mut Vec<T>, n: usize) {
    v.reserve(n.saturating_sub(v.len()));
}

/// The most rows a kept face may have for [`Faces::class`] to walk it ([`BATCH`]: the
/// walk's first batch of rows holds all of them).
const WALKED_ROWS: u32 = BATCH as u32;

/// For every visible entity, drops from `RenderCache::faces` the front faces that
/// cannot draw: entirely outside one plane of the view volume (near, far or the guard
/// band), of zero area on screen, or covering no pixel centre; counts them, and flags
/// with [`CUT`] the faces that the fill will have to clip. Works from the per-vertex
/// outcodes and screen positions of the normal transformation.
pub fn run(world: &mut World, ctx: &FrameContext, stats: &mut FrameStats) {
    let (width, height) = (ctx.width as usize, ctx.height as usize);
    let counts = for_each_entity::<(&MeshRef, &mut RenderCache), _>(world, ctx.parallel, |(mesh, prep)| {
        if !prep.visible || prep.reuse {
            return FrameStats::default();
        }
        let tris = mesh.0.triangles();
        let RenderCache {
            faces,
            face_class,
            face_rows,
            screen,
            outcodes,
            kept_per_chunk,
            faces_next,
            ..
        } = prep;
        // Room for every face of the mesh, once: the front faces of a turning model
        // vary in number, and a new largest count would otherwise grow these in a
        // steady view (tests/no_alloc.rs).
        for_every_face(face_class, tris.len());
        for_every_face(faces_next, tris.len());
        for_every_face(face_rows, tris.len());
        // Classify in parallel (pure per face), then compact, in parallel too.
        face_class.resize(faces.len(), FaceClass::default());
        let input = Faces {
            faces,
            tris,
            outcodes,
            screen,
            width,
            height,
            pad: sample_pad(ctx.samples),
            clips: any_outcode(outcodes),
        };
        // The CPU's vector extensions, detected once.
        let simd = Simd::detect();
        let hist = classify_chunks(ctx.parallel, face_class, kept_per_chunk, |first, out| {
            input.chunk(first, out, simd)
        });
        // A stable compaction of the kept faces, in parallel like the classes.
        let (face_class, faces_ro) = (&*face_class, &*faces);
        gather(
            ctx.parallel,
            faces_ro.len(),
            kept_per_chunk,
            faces_next,
            face_rows,
            |k| {
                // Kept: KEEP, KEEP_TINY and CUT_FLAG (the TINY and CUT bits set for
                // the last two).
                let FaceClass { class, rows } = face_class[k];
                // (A class is below `CLASSES`: the cast is exact.)
                let flag = class as u8;
                let bits = match flag {
                    KEEP_TINY => TINY,
                    CUT_FLAG => CUT,
                    _ => 0,
                };
                (flag <= CUT_FLAG, faces_ro[k] | bits, rows)
            },
        );
        std::mem::swap(faces, faces_next);
        let counts = FrameStats {
            triangles_clipped: hist[usize::from(CUT_FLAG)],
            triangles_outside: hist[usize::from(OUTSIDE)],
            triangles_degenerate_screen: hist[usize::from(DEGENERATE)],
            triangles_empty: hist[usize::from(EMPTY)],
            ..FrameStats::default()
        };
        prep.counts.add(&counts);
        counts
    });
    stats.add(&counts);
}

/// A front face's class ([`KEEP`] to [`EMPTY`]) and the rows `[first, end)` it can
/// touch (all rows unless kept), as the classification writes them for the
/// compaction: three `u32`s in this order (`repr(C)`), which the AVX-512 kernel stores
/// sixteen at a time by three vector stores.
#[repr(C)]
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub(crate) struct FaceClass {
    /// The class.
    pub(crate) class: u32,
    /// The rows.
    pub(crate) rows: [u32; 2],
}

/// The classification kernel the CPU can run.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Simd {
    /// The scalar [`Faces::class`].
    None,
    /// [`avx2::chunk`] (the masked row writers' check, [`masked::available`]).
    Avx2,
    /// [`zmm::chunk`] ([`masked::avx512`]: AVX-512 F and VL, with AVX2).
    Avx512,
}

impl Simd {
    /// The widest kernel this CPU runs (std caches the checks).
    fn detect() -> Self {
        if !masked::available() {
            Simd::None
        } else if masked::avx512() {
            Simd::Avx512
        } else {
            Simd::Avx2
        }
    }
}

/// What the classification of one entity's front faces reads.
#[derive(Debug, Clone, Copy)]
struct Faces<'a> {
    /// The front faces: triangle indices.
    faces: &'a [u32],
    /// The mesh's triangles: vertex indices.
    tris: &'a [[u32; 3]],
    /// Per-vertex outcodes.
    outcodes: &'a [u8],
    /// Per-vertex screen `[x, y, z, 1/w]`, valid where the outcode is 0.
    screen: &'a [[f32; 4]],
    width: usize,
    height: usize,
    /// How far the extent is widened on every side before the row and column tests:
    /// 0 with one sample per pixel, ½ with more ([`sample_pad`]).
    pad: f32,
    /// Whether any of `outcodes` is non-zero ([`any_outcode`]); where none is, the
    /// AVX2 kernel does not read them.
    clips: bool,
}

/// Whether any vertex of `outcodes` lies outside a plane of the view volume. An OR of
/// the bytes (vectorized: about 16 vertices an operation), once per entity and frame,
/// which spares the classification its three outcode gathers for every eight faces when
/// the whole mesh is inside (the seed, a framed model). The outcodes of the vertices
/// no front face uses are last frame's, so this may say yes for a mesh that is inside
/// now; it never says no for one that is not.
fn any_outcode(outcodes: &[u8]) -> bool {
    outcodes.iter().fold(0, |a, &c| a | c) != 0
}

/// The extent padding of [`Faces::pad`]: a face with a covered sample has one within ½
/// pixel of a row and column centre (samples lie strictly inside their pixel), so the
/// extent widened by ½ holds a centre of every row and column where it covers a sample.
/// 0 for one sample, which leaves the classification bit for bit as it is without it.
pub(crate) fn sample_pad(samples: crate::Samples) -> f32 {
    if samples == crate::Samples::X1 {
        0.0
    } else {
        0.5
    }
}

impl Faces<'_> {
    /// The class of front face `k` and the rows it can touch (all rows unless
    /// [`KEEP`]): [`OUTSIDE`] when its three outcodes share a plane (`c₀ & c₁ & c₂ ≠
    /// 0`), [`CUT_FLAG`] when one is set; else, from the screen positions, [`DEGENERATE`]
    /// when the signed area `(p₁ − p₀) ⊥· (p₂ − p₀)` is zero or not finite, [`EMPTY`]
    /// when its extent (widened by [`Faces::pad`]) holds no row centre or no column
    /// centre, or when, with no padding and at most [`WALKED_ROWS`] rows, the fill's walk
    /// of it yields no span ([`Faces::walk_has_span`]), [`KEEP`] with its [`row_range`]
    /// otherwise, or [`KEEP_TINY`] where those rows and its screen x's fit a batch of
    /// tiny triangles ([`tiny::fits`]). The specification of [`avx2::chunk`].
    #[inline(always)]
    fn class(&self, k: usize) -> (u8, [u32; 2]) {
        let (width, height) = (self.width, self.height);
        let all_rows = [0, height as u32];
        let tri = self.tris[self.faces[k] as usize];
        let [c0, c1, c2] = tri.map(|v| self.outcodes[v as usize]);
        if c0 & c1 & c2 != 0 {
            (OUTSIDE, all_rows)
        } else if c0 | c1 | c2 != 0 {
            (CUT_FLAG, all_rows)
        } else {
            // Inside the view volume: the normal transformation computed the screen positions.
            let [p0, p1, p2] = tri.map(|v| {
                let s = self.screen[v as usize];
                Vec2::new(s[0], s[1])
            });
            let area = (p1 - p0).perp_dot(p2 - p0);
            // Compare-based extremes (NaN makes the area NaN: degenerate below).
            let (min, max) = (min_by_compare, max_by_compare);
            let lo = Vec2::new(min(min(p0.x, p1.x), p2.x), min(min(p0.y, p1.y), p2.y));
            let hi = Vec2::new(max(max(p0.x, p1.x), p2.x), max(max(p0.y, p1.y), p2.y));
            let (lo, hi) = (lo - Vec2::splat(self.pad), hi + Vec2::splat(self.pad));
            let r = row_range(lo.y, hi.y, height);
            if !(area.abs() > 0.0 && area.is_finite()) {
                (DEGENERATE, all_rows)
            } else if r[0] >= r[1] || !has_column_centre(lo.x, hi.x, width) {
                // Covers no pixel centre (most triangles of a mesh finer than the
                // pixels): nothing for any band to do.
                (EMPTY, all_rows)
            } else if self.pad == 0.0 && r[1] - r[0] <= WALKED_ROWS && !self.walk_has_span([p0, p1, p2]) {
                // Its extent holds a pixel centre, but the triangle none.
                (EMPTY, all_rows)
            } else if tiny::fits(r, [p0.x, p1.x, p2.x]) {
                (KEEP_TINY, r)
            } else {
                (KEEP, r)
            }
        }
    }

    /// Whether the fill's walk of the screen triangle `p` ([`begin_triangle`] over the
    /// whole image, then [`Walk::next_span`](crate::raster::Walk::next_span)) yields a
    /// span: the exact test of [`Faces::class`] for a face of at most [`WALKED_ROWS`]
    /// rows, which the walk covers in one batch of rows.
    #[inline(always)]
    fn walk_has_span(&self, p: [Vec2; 3]) -> bool {
        let v = p.map(|p| ScreenVertex {
            x: p.x,
            y: p.y,
            z: 0.0,
            inv_w: 1.0,
            attrs: [],
        });
        let scissor = Scissor {
            width: self.width,
            row0: 0,
            row1: self.height,
        };
        match begin_triangle(&v, scissor) {
            Scan::Rows(mut walk) => walk.next_span().is_some(),
            Scan::Degenerate | Scan::Empty => false,
        }
    }

    /// Classifies faces `first..first + out.len()` into `out` (see [`Faces::class`]):
    /// the chunk function of [`classify_chunks`]. Sixteen faces at a time by
    /// [`zmm::chunk`] where `simd` says the CPU has AVX-512, eight by [`avx2::chunk`]
    /// where it has AVX2.
    #[inline]
    fn chunk(&self, first: usize, out: &mut [FaceClass], simd: Simd) -> ([u64; 8], u32) {
        #[cfg(target_arch = "x86_64")]
        if simd != Simd::None && avx2::fits(self) {
            // SAFETY: `simd` says that the CPU has AVX2 (and AVX-512 F and VL for
            // `Avx512`), and the arrays fit.
            return unsafe {
                if simd == Simd::Avx512 {
                    zmm::chunk(self, first, out)
                } else {
                    avx2::chunk(self, first, out)
                }
            };
        }
        let _ = simd;
        self.chunk_scalar(first, out)
    }

    /// [`Faces::chunk`], one face at a time.
    fn chunk_scalar(&self, first: usize, out: &mut [FaceClass]) -> ([u64; 8], u32) {
        tally(first, out, |k, item| {
            let (class, rows) = self.class(k);
            *item = FaceClass {
                class: u32::from(class),
                rows,
            };
            (class, class <= CUT_FLAG)
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::systems::{CHUNK, FACE_INDEX};

    /// After a frame, the face list's flags are what the fill asks of them: [`TINY`]
    /// exactly on the uncut faces whose rows and screen x's fit a batch
    /// ([`tiny::fits`], the test the fill made itself before the flag), [`CUT`] on the
    /// faces to clip, never both; on one and two threads, in perspective with faces
    /// cut by the near plane, and on a sphere whose faces are mostly too large for batches.
    #[test]
    fn the_face_list_flags_the_faces_that_fit_a_batch() {
        use crate::components::Camera;
        use crate::framebuffer::Framebuffer;
        use crate::render::Renderer;
        let views = [
            (256, 128, None, 1),
            (256, 128, None, 2),
            (
                512,
                256,
                Some(
                    Camera::perspective(150f32.to_radians())
                        .look_at(glam::DVec3::new(0.0, 0.0, 1.08), glam::DVec3::ZERO),
                ),
                1,
            ),
            (16, 8, None, 2),
        ];
        for (slices, stacks, camera, threads) in views {
            let (mut world, sphere) = crate::scene::seed(slices, stacks, &Default::default()).unwrap();
            if let Some(c) = camera {
                for cam in world.query_mut::<&mut Camera>() {
                    *cam = c;
                }
            }
            let mut fb = Framebuffer::new(320, 240).unwrap();
            let mut renderer = Renderer::builder().threads(threads).build().unwrap();
            renderer.render(&mut world, &mut fb).unwrap();
            let prep = world.get::<&RenderCache>(sphere).unwrap();
            let mesh = world.get::<&crate::components::MeshRef>(sphere).unwrap();
            let (mut tiny_faces, mut cut_faces) = (0, 0);
            for (&f, &rows) in prep.faces.iter().zip(&prep.face_rows) {
                let (cut, tiny_flag) = (f & CUT != 0, f & TINY != 0);
                let tri = mesh.0.triangles()[(f & FACE_INDEX) as usize];
                let fits = !cut && tiny::fits(rows, tri.map(|v| prep.screen[v as usize][0]));
                assert_eq!(tiny_flag, fits, "{slices}x{stacks} face {}", f & FACE_INDEX);
                tiny_faces += usize::from(tiny_flag);
                cut_faces += usize::from(cut);
            }
            match (slices, camera.is_some()) {
                (16, _) => assert!(
                    tiny_faces < prep.faces.len() / 4,
                    "{tiny_faces} of {}",
                    prep.faces.len()
                ),
                (_, true) => assert!(tiny_faces > 0 && cut_faces > 0, "{tiny_faces} {cut_faces}"),
                _ => assert!(
                    tiny_faces > prep.faces.len() / 2,
                    "{tiny_faces} of {}",
                    prep.faces.len()
                ),
            }
        }
    }

    /// Through `classify_chunks` over several chunks, in parallel: the same classes and
    /// counts with and without the kernel, and an index out of bounds panics in both.
    #[test]
    fn chunked_classification_is_the_same_with_and_without_simd() {
        let (width, height) = (640, 480);
        let mut r = 12345u64;
        let mut next = move || {
            r = r
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            (r >> 33) as u32
        };
        // A jittered grid of vertices on a quarter-pixel lattice, some outside the view;
        // triangles over neighbouring indices, so mostly small, as in a fine mesh.
        let nv = 5000;
        let screen: Vec<[f32; 4]> = (0..nv)
            .map(|v| {
                let x = (v % 100) as f32 * 7.0 - 20.0 + (next() % 16) as f32 * 0.25;
                let y = (v / 100) as f32 * 10.0 - 20.0 + (next() % 16) as f32 * 0.25;
                [x, y, 0.5, 1.0]
            })
            .collect();
        let outcodes: Vec<u8> = (0..nv)
            .map(|_| if next() % 8 == 0 { next() as u8 % 64 } else { 0 })
            .collect();
        let tris: Vec<[u32; 3]> = (0..3 * CHUNK as u32)
            .map(|_| {
                let a = next() % nv;
                [a, (a + next() % 3) % nv, (a + 100 + next() % 2) % nv]
            })
            .collect();
        let faces: Vec<u32> = (0..2 * CHUNK as u32 + 13)
            .map(|_| next() % tris.len() as u32)
            .collect();
        let input = Faces {
            faces: &faces,
            tris: &tris,
            outcodes: &outcodes,
            screen: &screen,
            width,
            height,
            pad: 0.0,
            clips: any_outcode(&outcodes),
        };
        let pool = rayon::ThreadPoolBuilder::new().num_threads(2).build().unwrap();
        let run = |simd: Simd| {
            let (mut out, mut kept) = (vec![FaceClass::default(); faces.len()], vec![]);
            let hist = pool.install(|| {
                classify_chunks(true, &mut out, &mut kept, |first, out| {
                    input.chunk(first, out, simd)
                })
            });
            (out, kept, hist)
        };
        let (want, want_kept, want_hist) = run(Simd::None);
        assert!(want_hist[..CLASSES].iter().all(|&n| n > 0), "{want_hist:?}");
        // Some faces are empty by the walk alone: their extent holds a pixel centre.
        let walked = (0..faces.len())
            .filter(|&k| {
                let [a, b, c] = tris[faces[k] as usize].map(|v| screen[v as usize]);
                let (lo, hi) = (a[1].min(b[1]).min(c[1]), a[1].max(b[1]).max(c[1]));
                let (left, right) = (a[0].min(b[0]).min(c[0]), a[0].max(b[0]).max(c[0]));
                let r = row_range(lo, hi, height);
                want[k].class == u32::from(EMPTY) && r[0] < r[1] && has_column_centre(left, right, width)
            })
            .count();
        assert!(walked > 0);
        // Every kernel this CPU runs.
        let kernels: Vec<Simd> = [Simd::None, Simd::Avx2, Simd::Avx512]
            .into_iter()
            .filter(|&s| match s {
                Simd::None => true,
                Simd::Avx2 => masked::available(),
                Simd::Avx512 => masked::available() && masked::avx512(),
            })
            .collect();
        for &simd in &kernels[1..] {
            let (got, got_kept, got_hist) = run(simd);
            for (k, (g, w)) in got.iter().zip(&want).enumerate() {
                assert_eq!(g, w, "{simd:?}: face {k}");
            }
            assert_eq!((&got_kept, got_hist), (&want_kept, want_hist), "{simd:?}");
        }
        // A vertex index past the outcodes panics on every path (a step of sixteen
        // faces for the AVX-512 kernel, and its remainder).
        let bad = [[0, 1, nv]];
        let faces = [0u32; 19];
        for &simd in &kernels {
            let input = Faces {
                faces: &faces,
                tris: &bad,
                ..input
            };
            for n in [3, 9, 16, 19] {
                let mut out = vec![FaceClass::default(); n];
                let caught =
                    std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| input.chunk(0, &mut out, simd)));
                assert!(caught.is_err(), "{simd:?}, {n} faces");
            }
        }
    }
}
