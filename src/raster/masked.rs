//! Row writers with masked stores (AVX2, and AVX-512's where the CPU has them, chosen
//! at run time): a triangle's rows are walked four at a time, each row in chunks of
//! [`WIDE`] lanes (4 for per-pixel Phong; with AVX-512, 16 for the one-light model's
//! and the flat rows: [`WIDE_512`]) whose store is masked to the span, so a span
//! of any length up to a chunk (and an empty one) takes one chunk and no branch on its
//! length. The scalar writers of [`super::span`] spend
//! most of a short span's time on such branches, which the span lengths of a fine mesh
//! (1 to 20 pixels, changing from row to row) make unpredictable.
//!
//! The colours are the same functions of the pixel as in [`super::span`], computed by
//! the same [`Chunk`] code, so both paths give identical images; only the stores differ.
//! The scalar counterparts are the span writers of [`super::span`] (flat, Gouraud) and
//! the one-light Phong span writer of [`crate::optics::one_light`]; the proptests below
//! hold each row type to its counterpart, bit for bit. This file holds only the AVX2
//! path (and the trait its rows implement); the choice between the two is the fill's,
//! once per frame (`masked_rows`: allowed by the renderer and [`available`]).
//!
//! ## Design notes
//! Each step measured with `bench` (Gouraud, sphere 128x64, 1920x1080, one thread, medians
//! of runs interleaved with the build before it):
//! - the masked row writers themselves: 2.52 → 2.30 ms; the triangle set-up inside the
//!   same function, with the rounding instruction for its `⌈x − ½⌉`: 2.30 → 2.21; the
//!   rectangle a triangle touches taken as its walk's bounds rather than tracked per row:
//!   2.20 → 2.08; the spans of a triangle's next four rows computed before the current
//!   four are written (so they do not wait behind those rows' mispredicted branches):
//!   1.90 → 1.65;
//! - the masked depth test: with the steps above, the depth-tested meshes went from the
//!   build before them (8a6a1f9) to the bunny in Gouraud at 1080p 7.2 → 4.9 ms and the
//!   teapot in Phong 2.07 → 1.5 ms (one thread).
//! - rows with an empty span skipped (a branch) instead of written by a masked store
//!   of no lanes: a third of the rows of the drawn faces of a 512x256 sphere at 640x480
//!   are empty (149 505 rows for 115 816 pixels). Callgrind, 5 frames, one thread:
//!   sphere 512x256 489.9 → 477.0 M instructions, bunny 752.3 → 742.1 M, seed 1080p
//!   152.3 → 153.9 M. AMD EPYC (Zen 4) VM, medians of 7 alternating rounds: sphere
//!   512x256 one thread 12.60 → 11.31 ms (per-round ratio 0.92), bunny one thread 4.65
//!   → 4.16 ms (0.895), seed Gouraud 1080p two threads 1.41 → 1.34 ms (0.94); Phong
//!   1080p and the teapot in Phong within noise (0.997 and 1.05, 9 rounds).
//! - on CPUs with AVX-512 (F and VL), the same masked stores and loads by mask
//!   registers (`vmovdqu32`/`vmovups` under `k`; [`avx512`], chosen per triangle by
//!   [`fill_triangle`]): on AMD's Zen 4 AVX2's `vpmaskmovd` store was the hottest
//!   instruction of the textured rows (perf), where a store under a mask register
//!   costs about a plain one. The same lanes are written (a proptest holds the two
//!   store sets to each other bit for bit). AMD EPYC (Zen 4) VM, one thread, 7
//!   alternating rounds of 200 frames, per-round ratios: seed Gouraud 1080p 0.882,
//!   the bunny 640x480 (depth-tested) 0.911, the teapot in Phong 1080p 0.827, the
//!   512x256 sphere 640x480 0.895, textured Gouraud 1080p 0.941 (a scratch build
//!   with the plain stores only).
//! - on CPUs with AVX2 but not AVX-512 (AMD's Zen 2 and 3), a chunk that lies wholly in
//!   its row ([`whole_lanes`], all but a row's last chunk near the image's right edge)
//!   is stored by a plain load, a blend under the span's (or the depth test's) mask and
//!   a plain store, its other lanes written back unchanged; the masked store remains
//!   for the chunks at a row's end. On AMD's Zen 3 (EPYC, family 25 model 1) a
//!   `vpmaskmovd` store of 8 lanes took 6.5 ns in a loop of independent stores, 3.4 ns
//!   at 4 lanes, against 2.2 ns for the load, blend and store (a C loop of each;
//!   the overlapping load after a store, as neighbouring triangles give, 1.0 ns).
//!   The same pixels (35 PNGs, `cmp`). Two threads, 5 alternating rounds, per-round
//!   ratios against the masked stores: the seed in Gouraud at 1920x1080 0.800, textured
//!   (bilinear) 0.944, textured (nearest) 0.919; 7 rounds: the teapot in Phong 0.955,
//!   the seed in Phong 0.978, the bunny at 1080p 1.027, at 640x480 1.066 (5
//!   rounds) and on one thread 0.996; the 512x256 sphere at 640x480 on one thread (its faces go to
//!   [`super::tiny`]'s batches, which store pixel by pixel) 1.013, 1.027 and 1.017.
//! - on CPUs with AVX-512 (AMD's Zen 5, whose vector units are 512 bits wide), the
//!   one-light Phong rows in chunks of 16 lanes ([`WIDE_512`], one 512-bit register;
//!   the fill's `wide_512`), stored under a 16-bit mask. AMD EPYC (Zen 5) VM, one
//!   thread, 1920x1080, 5 alternating rounds, per-round ratios against 4 lanes: the
//!   seed in Phong 0.69; the teapot 0.79 at 8 lanes against 4 and 0.85 at 16 against
//!   8; the bunny (tiny batches) 1.00. The same pixels (36 PNGs, `cmp`). Gouraud at 16
//!   lanes lost (2.9x the time of 8 on the seed); flat rows at 16 took the seed 0.945
//!   of the time of 8 (7 rounds), taken. AVX2 writes a 16-lane chunk as two halves of
//!   8 (for the tests; the fill does not choose 16 lanes there).
//! - Lost: always two masked chunks per row for narrow triangles (1.87 → 2.83 ms, the
//!   colours went through the stack); beginning the next triangle before writing the
//!   current one (1.65 → 2.0 ms as a call, 1.71 inlined); eager plane set-up (no
//!   difference).

use super::scan::{begin, Scan};
use super::span::Chunk;
use super::{Scissor, ScreenVertex, Setup};
#[cfg(target_arch = "x86_64")]
use std::arch::x86_64::{__m128, __m128i, __m256, __m256i};

/// Lanes per masked chunk (one 256-bit register of `u32`).
pub const WIDE: usize = 8;

/// Lanes per masked chunk of one-light Phong and of flat rows on CPUs with AVX-512
/// ([`avx512`]): one 512-bit register of `u32` (see the module notes). Elsewhere those
/// rows take 4 and [`WIDE`].
pub const WIDE_512: usize = 16;

/// Rows whose spans the walk computes together (one lane each).
const ROWS: usize = 4;

/// The colours of one row of a triangle, for [`fill_triangle`], in chunks of `W` lanes
/// (8, [`WIDE`], where a pixel is cheap; 4 where it is dear and short spans would waste
/// lanes).
pub trait RowChunks<const N: usize, const W: usize> {
    /// The chunk colours of a row.
    type Row: Chunk<W>;

    /// Row `j` of the triangle with plane equations `setup`.
    fn row(&self, setup: &Setup<N>, j: usize) -> Self::Row;
}

/// Whether this CPU runs the masked writers (AVX2; std caches the check).
#[inline]
pub fn available() -> bool {
    #[cfg(target_arch = "x86_64")]
    {
        std::arch::is_x86_feature_detected!("avx2")
    }
    #[cfg(not(target_arch = "x86_64"))]
    {
        false
    }
}

/// What [`fill_triangle`] wrote: the pixel count and a rectangle that holds every pixel
/// written, `[first column, end column, first row, end row]` (all zero when nothing
/// was written).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Written {
    /// Pixels written.
    pub pixels: u64,
    /// `[x0, x1, y0, y1]`, half-open.
    pub rect: [usize; 4],
}

impl Written {
    /// Nothing written (a triangle without pixels).
    pub const NOTHING: Written = Written {
        pixels: 0,
        rect: [0; 4],
    };
}

/// Writes every span of triangle `v` (any winding) inside `scissor` into `color`,
/// which holds rows `scissor.row0..scissor.row1` of `scissor.width` pixels, with the
/// colours of `rows`; with `DEPTH`, each pixel only where its depth
/// `z = z_row + ∂z/∂x·(i + ½ − x0)` is below `depth`'s (which it then replaces), the
/// same test as [`super::span::depth_span`]. The plane equations are set up only once
/// a batch of rows has a span. Returns `None` when `color` (or, with `DEPTH`, `depth`)
/// is too short for the scissor (nothing is written).
///
/// # Safety
///
/// The CPU must support AVX2 ([`available`]).
#[cfg(target_arch = "x86_64")]
#[inline]
pub unsafe fn fill_triangle<const N: usize, const W: usize, const DEPTH: bool, R: RowChunks<N, W>>(
    v: &[ScreenVertex<N>; 3],
    color: &mut [u32],
    depth: &mut [f32],
    scissor: Scissor,
    rows: &R,
) -> Option<Written> {
    // SAFETY: the caller's AVX2, and AVX-512 F and VL where `avx512` found them.
    unsafe {
        if avx512() {
            fill_avx512::<N, W, DEPTH, R>(v, color, depth, scissor, rows)
        } else {
            fill_avx2::<N, W, DEPTH, R>(v, color, depth, scissor, rows)
        }
    }
}

/// Whether this CPU has the AVX-512 masked stores (F and VL: the 256- and 128-bit forms
/// that [`fill_triangle`] uses instead of AVX2's `vpmaskmovd`; std caches the check).
#[inline]
pub fn avx512() -> bool {
    #[cfg(target_arch = "x86_64")]
    {
        std::arch::is_x86_feature_detected!("avx512f") && std::arch::is_x86_feature_detected!("avx512vl")
    }
    #[cfg(not(target_arch = "x86_64"))]
    {
        false
    }
}

/// [`fill_triangle`] with AVX2's masked stores.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
unsafe fn fill_avx2<const N: usize, const W: usize, const DEPTH: bool, R: RowChunks<N, W>>(
    v: &[ScreenVertex<N>; 3],
    color: &mut [u32],
    depth: &mut [f32],
    scissor: Scissor,
    rows: &R,
) -> Option<Written> {
    // SAFETY: AVX2 is enabled here.
    unsafe { fill_rows::<N, W, DEPTH, false, R>(v, color, depth, scissor, rows) }
}

/// [`fill_triangle`] with AVX-512's masked stores (the same lanes written).
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,avx512f,avx512vl")]
unsafe fn fill_avx512<const N: usize, const W: usize, const DEPTH: bool, R: RowChunks<N, W>>(
    v: &[ScreenVertex<N>; 3],
    color: &mut [u32],
    depth: &mut [f32],
    scissor: Scissor,
    rows: &R,
) -> Option<Written> {
    // SAFETY: AVX2, AVX-512 F and VL are enabled here.
    unsafe { fill_rows::<N, W, DEPTH, true, R>(v, color, depth, scissor, rows) }
}

/// The body of [`fill_triangle`], inlined into each of its two instruction sets; `K`
/// picks the AVX-512 stores.
///
/// # Safety
///
/// AVX2, and with `K` AVX-512 F and VL, enabled in the caller.
#[cfg(target_arch = "x86_64")]
#[inline(always)]
unsafe fn fill_rows<const N: usize, const W: usize, const DEPTH: bool, const K: bool, R: RowChunks<N, W>>(
    v: &[ScreenVertex<N>; 3],
    color: &mut [u32],
    depth: &mut [f32],
    scissor: Scissor,
    rows: &R,
) -> Option<Written> {
    let Scan::Rows(mut walk) = begin::<N, true>(v, scissor) else {
        return Some(Written::NOTHING);
    };
    let width = scissor.width;
    let len = (scissor.row1 - scissor.row0) * width;
    if color.len() < len || (DEPTH && depth.len() < len) || walk.end_row() > scissor.row1 {
        return None;
    }
    let (base, zbase) = (color.as_mut_ptr(), depth.as_mut_ptr());
    let end = walk.end_row();
    let mut setup: Option<Setup<N>> = None;
    let mut pixels = 0u64;
    // The spans of the next batch are computed before this batch's rows are written:
    // they do not depend on them, and so do not wait behind the rows' mispredicted
    // branches (on the chunk count) for their own chain of dependent operations.
    let mut next = walk.next_rows::<ROWS, true>();
    while let Some((j0, [b0, b1])) = next {
        next = walk.next_rows::<ROWS, true>();
        let n: [i32; ROWS] = std::array::from_fn(|k| (b1[k] - b0[k]).max(0));
        if n == [0; ROWS] {
            continue;
        }
        let setup = &*setup.get_or_insert_with(|| walk.setup(v));
        // Only the rows up to the triangle's last (rows past it have empty spans).
        for k in 0..ROWS.min(end - j0) {
            // A row whose centre line misses the triangle (a third of the rows of a
            // sub-pixel mesh's drawn faces) costs no colours and no store.
            if n[k] == 0 {
                continue;
            }
            let j = j0 + k;
            let row = rows.row(setup, j);
            // SAFETY: `j < end <= scissor.row1` is a row of the band, inside `color`
            // (and `depth`, with `DEPTH`), as checked above.
            let at = (j - scissor.row0) * width;
            let dst = unsafe { base.add(at) };
            // `b0` is a column in `0..=width`, and only lanes before the span's end
            // (at most `width`) are loaded or stored.
            let (mut p, mut left) = (b0[k] as usize, n[k]);
            if DEPTH {
                let zdst = unsafe { zbase.add(at) };
                let (zr, dz, x0) = (setup.row_plane(setup.z, j), setup.z[1], setup.x0);
                loop {
                    let x = super::span::pixel_offsets::<W>(p, x0);
                    let z = x.map(|x| zr + dz * x);
                    let (d, zd, c) = (dst.wrapping_add(p), zdst.wrapping_add(p), row.colors(p));
                    // SAFETY: AVX2 (and with `K` AVX-512) is enabled in the caller; the
                    // lanes used lie in the row.
                    pixels += u64::from(unsafe {
                        if K {
                            store_depth_tested_k(d, zd, left, c, z)
                        } else {
                            store_depth_tested(d, zd, left, whole_lanes::<W>(p, width), c, z)
                        }
                    });
                    if left <= W as i32 {
                        break;
                    }
                    p += W;
                    left -= W as i32;
                }
            } else {
                loop {
                    let (d, c) = (dst.wrapping_add(p), row.colors(p));
                    // SAFETY: AVX2 (and with `K` AVX-512) is enabled in the caller; the
                    // stored lanes lie in the row.
                    unsafe {
                        if K {
                            store_masked_k(d, left, c)
                        } else {
                            store_masked(d, left, whole_lanes::<W>(p, width), c)
                        }
                    };
                    if left <= W as i32 {
                        break;
                    }
                    p += W;
                    left -= W as i32;
                }
                pixels += n[k] as u64;
            }
        }
    }
    // The walk's bounds: they hold every span (wider than the spans by at most a
    // column or so on each side, which costs the next clear next to nothing).
    let rect = if pixels > 0 { walk.bounds() } else { [0; 4] };
    Some(Written { pixels, rect })
}

/// Depth-tests lanes `0..n` (none for `n ≤ 0`) of depths `z` against `zdst` and, where
/// `z` is smaller (an ordered compare: NaN never passes), stores `z` and the colour of
/// `v`. Returns how many lanes passed. Lanes past `n` are not written: with `whole`
/// (all `W` lanes lie in the caller's row) they are read and stored back unchanged by
/// a plain load, a blend and a plain store, otherwise by AVX2's masked loads and
/// stores, which do not touch them ([`whole_lanes`]). `W` is 8 (one 256-bit register),
/// 4 (128 bits) or 16 (two halves of 8).
///
/// # Safety
///
/// AVX2, and `dst..dst + min(n, W)` and `zdst..zdst + min(n, W)` readable and
/// writable; with `whole`, `dst..dst + W` and `zdst..zdst + W`, which no other thread
/// writes meanwhile.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
#[inline]
unsafe fn store_depth_tested<const W: usize>(
    dst: *mut u32,
    zdst: *mut f32,
    n: i32,
    whole: bool,
    v: [u32; W],
    z: [f32; W],
) -> u32 {
    use std::arch::x86_64::*;
    const { assert!(W == 4 || W == 8 || W == 16) };
    if W == 16 {
        // Two halves of 8 lanes (AVX2 has no wider register); the second half's lanes
        // are `8..n`.
        let half = |k: usize| -> ([u32; 8], [f32; 8]) {
            (
                std::array::from_fn(|l| v[8 * k + l]),
                std::array::from_fn(|l| z[8 * k + l]),
            )
        };
        let ((v0, z0), (v1, z1)) = (half(0), half(1));
        // SAFETY: the caller's, for the lanes `0..min(n, 8)` and `8..min(n, 16)`.
        return unsafe {
            store_depth_tested::<8>(dst, zdst, n, whole, v0, z0)
                + store_depth_tested::<8>(dst.wrapping_add(8), zdst.wrapping_add(8), n - 8, whole, v1, z1)
        };
    }
    // SAFETY (both widths): `v` and `z` are `W` lanes each; masked-off lanes of `zdst`
    // and `dst` are neither read nor written (a masked-off load lane reads as 0, and
    // the span mask removes it from the test), except with `whole`, where all `W` lanes
    // are the caller's to read and write back.
    if W == 8 {
        let span = _mm256_cmpgt_epi32(_mm256_set1_epi32(n), _mm256_setr_epi32(0, 1, 2, 3, 4, 5, 6, 7));
        unsafe {
            let z = _mm256_loadu_ps(z.as_ptr());
            let v = _mm256_loadu_si256(v.as_ptr().cast::<__m256i>());
            let pass = depth_test8(zdst, span, whole, z);
            store_lanes8(dst, pass, whole, v);
            (_mm256_movemask_ps(_mm256_castsi256_ps(pass)) as u32).count_ones()
        }
    } else {
        let span = _mm_cmpgt_epi32(_mm_set1_epi32(n), _mm_setr_epi32(0, 1, 2, 3));
        unsafe {
            let z = _mm_loadu_ps(z.as_ptr());
            let v = _mm_loadu_si128(v.as_ptr().cast::<__m128i>());
            let pass = depth_test4(zdst, span, whole, z);
            store_lanes4(dst, pass, whole, v);
            (_mm_movemask_ps(_mm_castsi128_ps(pass)) as u32).count_ones()
        }
    }
}

/// Stores lanes `0..n` of `v` (none for `n ≤ 0`) at `dst`; the others keep their
/// values: with `whole` stored back by a blend, otherwise not touched (and need not be
/// addressable), as in [`store_depth_tested`]. `W` is 8, 4 or 16 (two halves of 8).
///
/// # Safety
///
/// AVX2, and `dst..dst + min(n, W)` writable; with `whole`, `dst..dst + W`, which no
/// other thread writes meanwhile.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
#[inline]
unsafe fn store_masked<const W: usize>(dst: *mut u32, n: i32, whole: bool, v: [u32; W]) {
    use std::arch::x86_64::*;
    const { assert!(W == 4 || W == 8 || W == 16) };
    if W == 16 {
        // Two halves of 8 lanes, as in `store_depth_tested`.
        let (v0, v1): ([u32; 8], [u32; 8]) =
            (std::array::from_fn(|l| v[l]), std::array::from_fn(|l| v[8 + l]));
        // SAFETY: the caller's, for the lanes `0..min(n, 8)` and `8..min(n, 16)`.
        unsafe {
            store_masked::<8>(dst, n, whole, v0);
            store_masked::<8>(dst.wrapping_add(8), n - 8, whole, v1);
        }
        return;
    }
    // SAFETY (both widths): `v` is `W` lanes; masked-off lanes are neither read nor
    // written, except with `whole`, where all `W` lanes are the caller's.
    if W == 8 {
        let mask = _mm256_cmpgt_epi32(_mm256_set1_epi32(n), _mm256_setr_epi32(0, 1, 2, 3, 4, 5, 6, 7));
        unsafe {
            store_lanes8(dst, mask, whole, _mm256_loadu_si256(v.as_ptr().cast::<__m256i>()));
        }
    } else {
        let mask = _mm_cmpgt_epi32(_mm_set1_epi32(n), _mm_setr_epi32(0, 1, 2, 3));
        unsafe {
            store_lanes4(dst, mask, whole, _mm_loadu_si128(v.as_ptr().cast::<__m128i>()));
        }
    }
}

/// Stores the lanes of `v` that `mask` selects (a lane of all ones) at `dst`; the
/// others keep their values. With `whole` by a plain load, a blend and a plain store,
/// which read all 8 lanes and store the unselected ones back unchanged; otherwise by
/// AVX2's masked store, which touches no unselected lane (the module notes: on AMD's
/// Zen 2 and 3 a masked store is a slow microcoded one, so it is kept for the chunks
/// that [`whole_lanes`] leaves out).
///
/// # Safety
///
/// AVX2, and the selected lanes of `dst..dst + 8` writable; with `whole`, all 8, which
/// no other thread writes meanwhile.
#[cfg(target_arch = "x86_64")]
#[inline(always)]
pub(super) unsafe fn store_lanes8(dst: *mut u32, mask: __m256i, whole: bool, v: __m256i) {
    use std::arch::x86_64::*;
    // SAFETY: the caller's.
    unsafe {
        if whole {
            let d = dst.cast::<__m256i>();
            _mm256_storeu_si256(d, _mm256_blendv_epi8(_mm256_loadu_si256(d), v, mask));
        } else {
            _mm256_maskstore_epi32(dst.cast::<i32>(), mask, v);
        }
    }
}

/// [`store_lanes8`] at 4 lanes (128 bits).
///
/// # Safety
///
/// As [`store_lanes8`]'s, for `dst..dst + 4`.
#[cfg(target_arch = "x86_64")]
#[inline(always)]
pub(super) unsafe fn store_lanes4(dst: *mut u32, mask: __m128i, whole: bool, v: __m128i) {
    use std::arch::x86_64::*;
    // SAFETY: the caller's.
    unsafe {
        if whole {
            let d = dst.cast::<__m128i>();
            _mm_storeu_si128(d, _mm_blendv_epi8(_mm_loadu_si128(d), v, mask));
        } else {
            _mm_maskstore_epi32(dst.cast::<i32>(), mask, v);
        }
    }
}

/// The depth test of 8 lanes: where `span` selects a lane (all ones) and its depth in
/// `z` is smaller than the one at `zdst` (an ordered compare: NaN never passes), stores
/// it there; returns the lanes that passed. The unselected lanes are read and stored
/// back unchanged with `whole`, otherwise neither read nor written (a masked-off lane of
/// AVX2's masked load reads as 0, and `span` removes it from the test), as in
/// [`store_lanes8`].
///
/// # Safety
///
/// AVX2, and the lanes of `zdst..zdst + 8` that `span` selects readable and writable;
/// with `whole`, all 8, which no other thread writes meanwhile.
#[cfg(target_arch = "x86_64")]
#[inline(always)]
pub(super) unsafe fn depth_test8(zdst: *mut f32, span: __m256i, whole: bool, z: __m256) -> __m256i {
    use std::arch::x86_64::*;
    // SAFETY: the caller's.
    unsafe {
        let old = if whole {
            _mm256_loadu_ps(zdst.cast_const())
        } else {
            _mm256_maskload_ps(zdst.cast_const(), span)
        };
        let pass = _mm256_and_si256(_mm256_castps_si256(_mm256_cmp_ps::<_CMP_LT_OQ>(z, old)), span);
        if whole {
            _mm256_storeu_ps(zdst, _mm256_blendv_ps(old, z, _mm256_castsi256_ps(pass)));
        } else {
            _mm256_maskstore_ps(zdst, pass, z);
        }
        pass
    }
}

/// [`depth_test8`] at 4 lanes (128 bits).
///
/// # Safety
///
/// As [`depth_test8`]'s, for `zdst..zdst + 4`.
#[cfg(target_arch = "x86_64")]
#[inline(always)]
pub(super) unsafe fn depth_test4(zdst: *mut f32, span: __m128i, whole: bool, z: __m128) -> __m128i {
    use std::arch::x86_64::*;
    // SAFETY: the caller's.
    unsafe {
        let old = if whole {
            _mm_loadu_ps(zdst.cast_const())
        } else {
            _mm_maskload_ps(zdst.cast_const(), span)
        };
        let pass = _mm_and_si128(_mm_castps_si128(_mm_cmp_ps::<_CMP_LT_OQ>(z, old)), span);
        if whole {
            _mm_storeu_ps(zdst, _mm_blendv_ps(old, z, _mm_castsi128_ps(pass)));
        } else {
            _mm_maskstore_ps(zdst, pass, z);
        }
        pass
    }
}

/// Whether a chunk of `W` lanes from column `p` lies wholly in a row of `width` pixels,
/// so that its masked store may be a plain load, a blend and a plain store (see the
/// module notes: AVX2's masked stores are slow microcoded ones on AMD's Zen 2 and 3).
/// The rows of a band are its thread's alone, so the lanes stored back unchanged race
/// with no other writer.
#[inline(always)]
pub(super) fn whole_lanes<const W: usize>(p: usize, width: usize) -> bool {
    p + W <= width
}

/// The mask of lanes `0..n` of `W` (none for `n ≤ 0`, all for `n ≥ W`).
#[inline(always)]
fn lanes_mask<const W: usize>(n: i32) -> u16 {
    ((1u32 << n.clamp(0, W as i32)) - 1) as u16
}

/// [`store_depth_tested`] with AVX-512's masked loads and stores (`vmovups` under a
/// mask register), which on AMD's Zen 4 cost a plain store where AVX2's `vmaskmovps`
/// and `vpmaskmovd` are slow microcoded ones; the same lanes are tested and written,
/// and masked-off lanes are neither read nor written (nor fault).
///
/// # Safety
///
/// AVX2, AVX-512 F and VL, and the lanes `0..min(n, W)` as in [`store_depth_tested`].
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,avx512f,avx512vl")]
#[inline]
unsafe fn store_depth_tested_k<const W: usize>(
    dst: *mut u32,
    zdst: *mut f32,
    n: i32,
    v: [u32; W],
    z: [f32; W],
) -> u32 {
    use std::arch::x86_64::*;
    const { assert!(W == 4 || W == 8 || W == 16) };
    let span = lanes_mask::<W>(n);
    // SAFETY (every width): `v` and `z` are `W` lanes each; masked-off lanes are
    // neither read nor written.
    if W == 16 {
        unsafe {
            let z = _mm512_loadu_ps(z.as_ptr());
            let old = _mm512_maskz_loadu_ps(span, zdst.cast_const());
            let pass = _mm512_mask_cmp_ps_mask::<_CMP_LT_OQ>(span, z, old);
            _mm512_mask_storeu_ps(zdst, pass, z);
            let v = _mm512_loadu_si512(v.as_ptr().cast());
            _mm512_mask_storeu_epi32(dst.cast::<i32>(), pass, v);
            u32::from(pass).count_ones()
        }
    } else if W == 8 {
        let span = span as u8;
        unsafe {
            let z = _mm256_loadu_ps(z.as_ptr());
            let old = _mm256_maskz_loadu_ps(span, zdst.cast_const());
            let pass = _mm256_mask_cmp_ps_mask::<_CMP_LT_OQ>(span, z, old);
            _mm256_mask_storeu_ps(zdst, pass, z);
            let v = _mm256_loadu_si256(v.as_ptr().cast::<__m256i>());
            _mm256_mask_storeu_epi32(dst.cast::<i32>(), pass, v);
            u32::from(pass).count_ones()
        }
    } else {
        let span = span as u8;
        unsafe {
            let z = _mm_loadu_ps(z.as_ptr());
            let old = _mm_maskz_loadu_ps(span, zdst.cast_const());
            let pass = _mm_mask_cmp_ps_mask::<_CMP_LT_OQ>(span, z, old);
            _mm_mask_storeu_ps(zdst, pass, z);
            let v = _mm_loadu_si128(v.as_ptr().cast::<__m128i>());
            _mm_mask_storeu_epi32(dst.cast::<i32>(), pass, v);
            u32::from(pass).count_ones()
        }
    }
}

/// [`store_masked`] with AVX-512's masked store (see [`store_depth_tested_k`]).
///
/// # Safety
///
/// AVX2, AVX-512 F and VL, and `dst..dst + min(n, W)` writable.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,avx512f,avx512vl")]
#[inline]
unsafe fn store_masked_k<const W: usize>(dst: *mut u32, n: i32, v: [u32; W]) {
    use std::arch::x86_64::*;
    const { assert!(W == 4 || W == 8 || W == 16) };
    let mask = lanes_mask::<W>(n);
    // SAFETY (every width): `v` is `W` lanes; masked-off lanes are neither read nor
    // written.
    if W == 16 {
        unsafe {
            let v = _mm512_loadu_si512(v.as_ptr().cast());
            _mm512_mask_storeu_epi32(dst.cast::<i32>(), mask, v);
        }
    } else if W == 8 {
        let mask = mask as u8;
        unsafe {
            let v = _mm256_loadu_si256(v.as_ptr().cast::<__m256i>());
            _mm256_mask_storeu_epi32(dst.cast::<i32>(), mask, v);
        }
    } else {
        let mask = mask as u8;
        unsafe {
            let v = _mm_loadu_si128(v.as_ptr().cast::<__m128i>());
            _mm_mask_storeu_epi32(dst.cast::<i32>(), mask, v);
        }
    }
}

#[cfg(all(test, target_arch = "x86_64"))]
pub(crate) mod tests {
    use super::*;
    use crate::math::unit;
    use crate::optics::one_light::{PhongOneLight, LANES};
    use crate::optics::power::{IntPower, NoSpecular, Power, RealPower};
    use crate::optics::{DirectionalLight, LightRig, Material};
    use crate::raster::span::{flat_span, gouraud_span, GouraudChunk, GouraudShader, Solid};
    use crate::raster::test_floats::{float64_in, float_in};
    use crate::raster::{scan_triangle, Scissor};
    use glam::Vec3;
    use proptest::prelude::*;

    /// Gouraud rows (perspective-correct with `PERSP`), for the tests here and in
    /// [`crate::raster::tiny`].
    pub(crate) struct Gouraud<const PERSP: bool>(pub(crate) GouraudShader);

    impl<const PERSP: bool> RowChunks<3, WIDE> for Gouraud<PERSP> {
        type Row = GouraudChunk<PERSP>;
        fn row(&self, setup: &Setup<3>, j: usize) -> Self::Row {
            GouraudChunk::new(setup, j, &self.0)
        }
    }

    /// Rows of one colour.
    pub(crate) struct Flat(pub(crate) u32);

    impl RowChunks<0, WIDE> for Flat {
        type Row = Solid;
        fn row(&self, _: &Setup<0>, _: usize) -> Solid {
            Solid(self.0)
        }
    }

    /// What a pixel holds before anything is written to it.
    pub(crate) const SENTINEL: u32 = 0xDEAD_BEEF;

    /// A band's buffers: colour rows of `SENTINEL`, and depths from `z` (empty without
    /// a depth test).
    pub(crate) fn buffers(s: Scissor, z: Option<&[f32]>) -> (Vec<u32>, Vec<f32>) {
        let len = (s.row1 - s.row0) * s.width;
        let depth = z.map_or(Vec::new(), |z| (0..len).map(|k| z[k % z.len()]).collect());
        (vec![SENTINEL; len], depth)
    }

    /// The triangle through the span writers (the renderer's fallback): the buffers and
    /// the pixel count.
    fn by_spans(
        v: &[ScreenVertex<3>; 3],
        s: Scissor,
        shader: &GouraudShader,
        z: Option<&[f32]>,
    ) -> (Vec<u32>, Vec<f32>, u64) {
        let (mut color, mut depth) = buffers(s, z);
        let mut n = 0;
        scan_triangle(v, s, |setup, j, i0, i1| {
            let at = (j - s.row0) * s.width;
            let row = &mut color[at..at + s.width];
            n += u64::from(if z.is_some() {
                gouraud_span::<false, true>(setup, j, [i0, i1], row, &mut depth[at..at + s.width], shader)
            } else {
                gouraud_span::<false, false>(setup, j, [i0, i1], row, &mut [], shader)
            });
        });
        (color, depth, n)
    }

    fn vertex<const N: usize>(x: f32, y: f32, z: f32, c: [f32; N]) -> ScreenVertex<N> {
        ScreenVertex {
            x,
            y,
            z,
            inv_w: 1.0,
            attrs: c,
        }
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(3000))]

        /// Any triangle (slivers, both windings, partly or wholly outside a band of an
        /// odd-sized image, spans longer than a chunk), with and without a depth test
        /// against random depths: the masked writers write the same pixels with the
        /// same colours (and depths) as the span writers, count them alike, touch
        /// nothing else, and report a rectangle that holds every pixel written.
        #[test]
        fn masked_rows_equal_the_span_writers(
            p in prop::collection::vec((float_in(-30.0, 90.0), float_in(-30.0, 70.0), float_in(0.0, 1.0)), 3),
            c in prop::collection::vec((float_in(0.0, 300.0), float_in(-20.0, 255.0), float_in(0.0, 255.0)), 3),
            (w, h) in (1usize..70, 1usize..50),
            band in (float64_in(0.0, 1.0), float64_in(0.0, 1.0)),
            z in prop::collection::vec(float_in(0.0, 1.0), 1..40),
            depth_test in any::<bool>(),
            level in any::<bool>(),
        ) {
            prop_assume!(available());
            // A level triangle at the depth of some pixels: a tie, which fails the test.
            let depth_of = |k: usize| if level { z[0] } else { p[k].2 };
            let v: [ScreenVertex<3>; 3] =
                std::array::from_fn(|k| vertex(p[k].0, p[k].1, depth_of(k), [c[k].0, c[k].1, c[k].2]));
            let (a, b) = ((band.0 * h as f64) as usize, (band.1 * h as f64) as usize);
            let s = Scissor { width: w, row0: a.min(b), row1: a.max(b).max(a.min(b) + 1).min(h) };
            prop_assume!(s.row0 < s.row1);
            let z = depth_test.then_some(&z[..]);
            let shader = GouraudShader::new(v.map(|v| v.attrs));
            let (expected, expected_depth, count) = by_spans(&v, s, &shader, z);
            let (mut color, mut depth) = buffers(s, z);
            // SAFETY: AVX2 is available (assumed above).
            let written = unsafe {
                if depth_test {
                    fill_triangle::<3, WIDE, true, _>(&v, &mut color, &mut depth, s, &Gouraud::<false>(shader))
                } else {
                    fill_triangle::<3, WIDE, false, _>(&v, &mut color, &mut depth, s, &Gouraud::<false>(shader))
                }
            }
            .unwrap();
            prop_assert_eq!(&color, &expected);
            prop_assert_eq!(
                depth.iter().map(|d| d.to_bits()).collect::<Vec<_>>(),
                expected_depth.iter().map(|d| d.to_bits()).collect::<Vec<_>>()
            );
            prop_assert_eq!(written.pixels, count);
            let [x0, x1, y0, y1] = written.rect;
            for (k, &px) in color.iter().enumerate() {
                let (i, j) = (k % w, s.row0 + k / w);
                if px != SENTINEL {
                    prop_assert!(
                        (x0..x1).contains(&i) && (y0..y1).contains(&j),
                        "pixel ({}, {}) outside {:?}", i, j, written.rect
                    );
                }
            }
            // Flat: one colour, the same pixels (and depths).
            let flat: [ScreenVertex<0>; 3] = std::array::from_fn(|k| vertex(v[k].x, v[k].y, v[k].z, []));
            let (mut spans, mut spans_depth) = buffers(s, z);
            scan_triangle(&flat, s, |setup, j, i0, i1| {
                let at = (j - s.row0) * w;
                let row = &mut spans[at..at + w];
                if depth_test {
                    flat_span::<true>(setup, j, [i0, i1], row, &mut spans_depth[at..at + w], 7);
                } else {
                    flat_span::<false>(setup, j, [i0, i1], row, &mut [], 7);
                }
            });
            let spans = (&spans[..], &spans_depth[..]);
            flat_rows_equal::<WIDE>(&flat, s, z, spans, count)?;
            // Flat at the AVX-512 width (16 lanes; two halves of 8 without AVX-512).
            flat_rows_equal::<WIDE_512>(&flat, s, z, spans, count)?;
        }
    }

    /// Flat rows of any width (the masked writers' 4, 8 and 16).
    struct FlatAny(u32);

    /// Flat triangle `flat` (colour 7) through the masked writers at `W` lanes,
    /// depth-tested against `z` where given: the colours, depths and count must be the
    /// span writers' (`spans`: colours and depths; `count`).
    fn flat_rows_equal<const W: usize>(
        flat: &[ScreenVertex<0>; 3],
        s: Scissor,
        z: Option<&[f32]>,
        spans: (&[u32], &[f32]),
        count: u64,
    ) -> Result<(), TestCaseError> {
        let (mut color, mut depth) = buffers(s, z);
        // SAFETY: the caller checked that AVX2 is available.
        let written = unsafe {
            if z.is_some() {
                fill_triangle::<0, W, true, _>(flat, &mut color, &mut depth, s, &FlatAny(7))
            } else {
                fill_triangle::<0, W, false, _>(flat, &mut color, &mut depth, s, &FlatAny(7))
            }
        }
        .unwrap();
        prop_assert_eq!(written.pixels, count);
        prop_assert_eq!(&color[..], spans.0);
        prop_assert_eq!(
            depth.iter().map(|d| d.to_bits()).collect::<Vec<_>>(),
            spans.1.iter().map(|d| d.to_bits()).collect::<Vec<_>>()
        );
        Ok(())
    }

    impl<const W: usize> RowChunks<0, W> for FlatAny {
        type Row = Solid;
        fn row(&self, _: &Setup<0>, _: usize) -> Solid {
            Solid(self.0)
        }
    }

    /// The triangle through both store sets (AVX2's and AVX-512's), at rows of `W`
    /// lanes: the buffers must be equal, bit for bit, with the same count and rectangle.
    fn both_store_sets_agree<const N: usize, const W: usize, const DEPTH: bool, R: RowChunks<N, W>>(
        v: &[ScreenVertex<N>; 3],
        s: Scissor,
        rows: &R,
        z: Option<&[f32]>,
    ) -> Result<(), TestCaseError> {
        let (mut c2, mut d2) = buffers(s, z);
        let (mut c5, mut d5) = buffers(s, z);
        // SAFETY: the caller checked AVX2 and AVX-512 F and VL.
        let (w2, w5) = unsafe {
            (
                fill_avx2::<N, W, DEPTH, R>(v, &mut c2, &mut d2, s, rows).unwrap(),
                fill_avx512::<N, W, DEPTH, R>(v, &mut c5, &mut d5, s, rows).unwrap(),
            )
        };
        prop_assert_eq!(&c5, &c2);
        prop_assert_eq!(
            d5.iter().map(|d| d.to_bits()).collect::<Vec<_>>(),
            d2.iter().map(|d| d.to_bits()).collect::<Vec<_>>()
        );
        prop_assert_eq!(w5, w2);
        Ok(())
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(2000))]

        /// Any triangle, as in [`masked_rows_equal_the_span_writers`]: the AVX-512 masked
        /// stores write what AVX2's write, at 8 lanes (Gouraud), 4 and 16 (flat rows at
        /// the other widths; AVX2 writes 16 lanes as two halves of 8), with and without
        /// the depth test. Skipped (passes) on a CPU without AVX-512 F and VL, where the
        /// renderer never takes them.
        #[test]
        fn the_avx512_stores_write_what_the_avx2_stores_write(
            p in prop::collection::vec((float_in(-30.0, 90.0), float_in(-30.0, 70.0), float_in(0.0, 1.0)), 3),
            c in prop::collection::vec((float_in(0.0, 300.0), float_in(-20.0, 255.0), float_in(0.0, 255.0)), 3),
            (w, h) in (1usize..70, 1usize..50),
            rows in (0usize..50, 1usize..50),
            z in prop::collection::vec(float_in(0.0, 1.0), 1..40),
        ) {
            // Skipped (every case passes untested) on a CPU without AVX-512 F and VL:
            // there is only one store set to compare. An assumption would reject every
            // case, which proptest counts as a failure.
            if !(available() && avx512()) {
                return Ok(());
            }
            let v: [ScreenVertex<3>; 3] =
                std::array::from_fn(|k| vertex(p[k].0, p[k].1, p[k].2, [c[k].0, c[k].1, c[k].2]));
            let row0 = rows.0.min(h - 1);
            let s = Scissor { width: w, row0, row1: (row0 + rows.1).min(h) };
            let shader = Gouraud::<false>(GouraudShader::new(v.map(|v| v.attrs)));
            both_store_sets_agree::<3, WIDE, false, _>(&v, s, &shader, None)?;
            both_store_sets_agree::<3, WIDE, true, _>(&v, s, &shader, Some(&z))?;
            let flat: [ScreenVertex<0>; 3] = std::array::from_fn(|k| vertex(v[k].x, v[k].y, v[k].z, []));
            both_store_sets_agree::<0, 4, false, _>(&flat, s, &FlatAny(7), None)?;
            both_store_sets_agree::<0, 4, true, _>(&flat, s, &FlatAny(7), Some(&z))?;
            both_store_sets_agree::<0, WIDE_512, false, _>(&flat, s, &FlatAny(7), None)?;
            both_store_sets_agree::<0, WIDE_512, true, _>(&flat, s, &FlatAny(7), Some(&z))?;
        }
    }

    /// Per-pixel Phong under one light (chunks of `W` lanes) through the masked writers
    /// and through its scalar span writer, [`PhongOneLight::span`], on the same
    /// triangle: the buffers, the count and the rectangle as in
    /// [`masked_rows_equal_the_span_writers`].
    fn phong_rows_equal_the_span_writer<const W: usize, P: Power>(
        v: &[ScreenVertex<3>; 3],
        s: Scissor,
        shader: &PhongOneLight<P>,
        z: Option<&[f32]>,
    ) -> Result<(), TestCaseError> {
        let (mut expected, mut expected_depth) = buffers(s, z);
        let mut count = 0u64;
        scan_triangle(v, s, |setup, j, i0, i1| {
            let at = (j - s.row0) * s.width;
            let row = &mut expected[at..at + s.width];
            count += u64::from(if z.is_some() {
                shader.span::<true>(setup, j, [i0, i1], row, &mut expected_depth[at..at + s.width])
            } else {
                shader.span::<false>(setup, j, [i0, i1], row, &mut [])
            });
        });
        let (mut color, mut depth) = buffers(s, z);
        // SAFETY: the caller checked that AVX2 is available.
        let written = unsafe {
            if z.is_some() {
                fill_triangle::<3, W, true, _>(v, &mut color, &mut depth, s, shader)
            } else {
                fill_triangle::<3, W, false, _>(v, &mut color, &mut depth, s, shader)
            }
        }
        .unwrap();
        prop_assert_eq!(&color, &expected);
        prop_assert_eq!(
            depth.iter().map(|d| d.to_bits()).collect::<Vec<_>>(),
            expected_depth.iter().map(|d| d.to_bits()).collect::<Vec<_>>()
        );
        prop_assert_eq!(written.pixels, count);
        let [x0, x1, y0, y1] = written.rect;
        for (k, &px) in color.iter().enumerate() {
            let (i, j) = (k % s.width, s.row0 + k / s.width);
            if px != SENTINEL {
                prop_assert!((x0..x1).contains(&i) && (y0..y1).contains(&j));
            }
        }
        Ok(())
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(2000))]

        /// The per-pixel Phong writer (the masked writers with the one-light rows, in
        /// chunks of 4 lanes and of 16, the AVX-512 width: AVX-512's stores where the CPU
        /// has them, else AVX2's in two halves) against the scalar Phong span writer,
        /// with every specular power, with and without a depth test: the same pixels,
        /// colours and depths bit for bit (both compute a pixel's colour by the same
        /// [`Chunk`] code; only the stores differ).
        /// Triangles as above; normals at the corners of any length and direction (the
        /// rows renormalize them), any light direction and material.
        #[test]
        fn masked_phong_rows_equal_the_phong_span_writer(
            p in prop::collection::vec((float_in(-30.0, 90.0), float_in(-30.0, 70.0), float_in(0.0, 1.0)), 3),
            n in prop::collection::vec((float_in(-1.0, 1.0), float_in(-1.0, 1.0), float_in(-1.0, 1.0)), 3),
            (w, h) in (1usize..70, 1usize..50),
            band in (float64_in(0.0, 1.0), float64_in(0.0, 1.0)),
            z in prop::collection::vec(float_in(0.0, 1.0), 1..40),
            depth_test in any::<bool>(),
            l in (float_in(-1.0, 1.0), float_in(-1.0, 1.0), float_in(0.05, 1.0)),
            (kd, ks, int_shininess, real_shininess) in (float_in(0.0, 1.0), float_in(0.0, 1.0), 0u32..=1024, float_in(0.0, 200.0)),
        ) {
            prop_assume!(available());
            let v: [ScreenVertex<3>; 3] =
                std::array::from_fn(|k| vertex(p[k].0, p[k].1, p[k].2, [n[k].0, n[k].1, n[k].2]));
            let (a, b) = ((band.0 * h as f64) as usize, (band.1 * h as f64) as usize);
            let s = Scissor { width: w, row0: a.min(b), row1: a.max(b).max(a.min(b) + 1).min(h) };
            prop_assume!(s.row0 < s.row1);
            let z = depth_test.then_some(&z[..]);
            let m = Material { kd, ks, ..Material::default() };
            let rig = LightRig {
                ambient: Vec3::new(0.2, 0.3, 0.4),
                directional: vec![DirectionalLight {
                    to_light: unit(Vec3::from(l)),
                    radiance: Vec3::new(1.0, 0.9, 1.2),
                }],
                point: vec![],
                eye: None,
            };
            let (int, real) = (IntPower(int_shininess), RealPower(real_shininess));
            let none = PhongOneLight::new(&m, &rig, NoSpecular);
            let (int, real) = (PhongOneLight::new(&m, &rig, int), PhongOneLight::new(&m, &rig, real));
            phong_rows_equal_the_span_writer::<LANES, _>(&v, s, &none, z)?;
            phong_rows_equal_the_span_writer::<LANES, _>(&v, s, &int, z)?;
            phong_rows_equal_the_span_writer::<LANES, _>(&v, s, &real, z)?;
            phong_rows_equal_the_span_writer::<WIDE_512, _>(&v, s, &none, z)?;
            phong_rows_equal_the_span_writer::<WIDE_512, _>(&v, s, &int, z)?;
            phong_rows_equal_the_span_writer::<WIDE_512, _>(&v, s, &real, z)?;
        }
    }

    #[test]
    fn a_band_too_short_for_its_scissor_is_refused() {
        if !available() {
            return;
        }
        let v = [
            vertex(0.0, 0.0, 0.5, [0.0; 3]),
            vertex(8.0, 0.0, 0.5, [0.0; 3]),
            vertex(0.0, 8.0, 0.5, [0.0; 3]),
        ];
        let s = Scissor {
            width: 8,
            row0: 0,
            row1: 8,
        };
        let shader = Gouraud::<false>(GouraudShader::new([[0.0; 3]; 3]));
        let (mut short, mut full) = (vec![0u32; 8 * 7], vec![0u32; 64]);
        let mut short_depth = vec![1.0f32; 8 * 7];
        // SAFETY: AVX2 is available.
        unsafe {
            assert_eq!(
                fill_triangle::<3, WIDE, false, _>(&v, &mut short, &mut [], s, &shader),
                None
            );
            assert_eq!(
                fill_triangle::<3, WIDE, true, _>(&v, &mut full, &mut short_depth, s, &shader),
                None
            );
        }
        assert!(short.iter().all(|&c| c == 0) && full.iter().all(|&c| c == 0));
    }
}
