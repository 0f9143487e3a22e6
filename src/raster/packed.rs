//! Packed chunks: a triangle's covered pixels gathered, row after row, into full chunks
//! of `W` lanes before they are shaded, for shaders whose pixel is dear (a texture
//! lookup). The masked rows of [`super::masked`] shade each row in chunks of their own,
//! so a row of 5 pixels pays for 8 lanes: on the textured seed sphere at 1920x1080 the
//! chunks held 4.2 pixels on average (140 744 chunks for 586 039 pixels a frame). Here
//! a chunk holds pixels of several rows, and only a triangle's last chunk is partial.
//!
//! The walk is the masked writers' ([`begin`], four rows' spans at a time, the rounding
//! instruction) and the colours are the same functions of the pixel: a shader
//! ([`PixelChunks`]) computes each lane's row values `a₀ + ∂a/∂y·(y_c − y₀)` and then
//! `+ ∂a/∂x·(i + ½ − x₀)`, the operations of [`Setup::row_attrs`] and
//! [`super::span::pixel_offsets`] in the same order, so a pixel gets the same bits
//! whichever chunk it falls in. The depth test is the masked writers' as well
//! (`z = z_row + ∂z/∂x·(i + ½ − x₀)`, an ordered `z < depth`, the depth written where it
//! passes), made for each row's chunk before any colour, and the pixels from the first
//! that passed to the last join the pending chunk (a row chunk wholly hidden costs no
//! lanes). A chunk's colours reach the rows run by run (a run: the pixels of one row at
//! consecutive lanes), each by one rotation of the lanes and one masked store under the
//! run's mask, the pixels that passed.
//!
//! ## Design notes
//! Measured on the textured seed sphere (`bench --texture`, 1920x1080) in
//! `systems::fill_textured`'s notes. Lost: storing a chunk's colours pixel by pixel
//! (an index per lane): the compiler no longer vectorized the colour packing feeding
//! those stores, and the frame took more instructions than the masked rows (Gouraud
//! 412.3 → 472.2 M, five frames). Lost too: untextured per-pixel Phong under one light
//! in packed chunks, where a pixel is too cheap for the packing to pay (one thread, five
//! alternating rounds of 200 frames, packed/rows, the same pixels): the seed in Phong at
//! 1920x1080 1.31x the time at 8 lanes and 1.91x at 4, the teapot 1.35x and the bunny
//! 1.28x (8 lanes, 1080p).
//! Lost as well, with AVX-512: the pending pixels in two 512-bit registers (a row's
//! pixels joined by a compression, a lane rotation and a masked move, so that a
//! depth-tested row brings only the pixels that passed) and each full chunk's colours
//! scattered to `(j − row0)·width + i`, with no runs. The same pixels, but on the
//! textured seed at 1920x1080, one thread, 7 alternating rounds, bilinear Gouraud took
//! 1.006x the time and nearest 1.054x: perf put 7.6 % of the fill's samples on the
//! scatter (`vpscatterdd`), about what the runs' rotations and stores had cost.

#[cfg(target_arch = "x86_64")]
use super::masked::{depth_test4, depth_test8, store_lanes4, store_lanes8};
use super::masked::{whole_lanes, Written};
use super::scan::{begin, Scan};
use super::{Scissor, ScreenVertex, Setup};

/// Rows whose spans the walk computes together (as the masked writers do).
const ROWS: usize = 4;

/// The colours of a triangle's pixels at arbitrary places, `W` at a time.
pub trait PixelChunks<const N: usize, const W: usize> {
    /// The colours (`0x00RRGGBB`) of the `W` pixels at columns `i` and rows `j` (lane
    /// by lane) of the triangle with plane equations `setup`: the colour a row chunk
    /// ([`super::masked::RowChunks`]) of row `j[k]` gives pixel `i[k]`. The pixel
    /// centres' offsets from the plane's origin are [`super::lanes::centre_offsets`].
    fn colors_at(&self, setup: &Setup<N>, i: [i32; W], j: [i32; W]) -> [u32; W];
}

/// Writes every pixel of triangle `v` inside `scissor` into `color` with the colours
/// of `rows`, as [`super::masked::fill_triangle`] writes them (the same pixels, the same
/// colours, the same depth test with `DEPTH`), the pixels shaded in packed chunks of
/// `W` lanes. Returns `None` when `color` (or, with `DEPTH`, `depth`) is too short for
/// the scissor (nothing is written).
///
/// # Safety
///
/// The CPU must support AVX2 ([`super::masked::available`]).
#[cfg(target_arch = "x86_64")]
#[inline]
pub unsafe fn fill_triangle<const N: usize, const W: usize, const DEPTH: bool, R: PixelChunks<N, W>>(
    v: &[ScreenVertex<N>; 3],
    color: &mut [u32],
    depth: &mut [f32],
    scissor: Scissor,
    rows: &R,
) -> Option<Written> {
    // SAFETY: the caller's AVX2, and AVX-512 F and VL where `avx512` found them.
    unsafe {
        if super::masked::avx512() {
            fill_avx512::<N, W, DEPTH, R>(v, color, depth, scissor, rows)
        } else {
            fill_avx2::<N, W, DEPTH, R>(v, color, depth, scissor, rows)
        }
    }
}

/// [`fill_triangle`] with AVX2's masked loads and stores (depths and colours).
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
unsafe fn fill_avx2<const N: usize, const W: usize, const DEPTH: bool, R: PixelChunks<N, W>>(
    v: &[ScreenVertex<N>; 3],
    color: &mut [u32],
    depth: &mut [f32],
    scissor: Scissor,
    rows: &R,
) -> Option<Written> {
    // SAFETY: AVX2 is enabled here.
    unsafe { fill_packed::<N, W, DEPTH, false, R>(v, color, depth, scissor, rows) }
}

/// [`fill_triangle`] with AVX-512's masked loads and stores (depths and colours).
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,avx512f,avx512vl")]
unsafe fn fill_avx512<const N: usize, const W: usize, const DEPTH: bool, R: PixelChunks<N, W>>(
    v: &[ScreenVertex<N>; 3],
    color: &mut [u32],
    depth: &mut [f32],
    scissor: Scissor,
    rows: &R,
) -> Option<Written> {
    // SAFETY: AVX2, AVX-512 F and VL are enabled here.
    unsafe { fill_packed::<N, W, DEPTH, true, R>(v, color, depth, scissor, rows) }
}

/// A run of a chunk: pixels of one row at consecutive lanes, from lane `lane`, stored
/// from `at` (an index into the band's colour rows) where `mask` (relative to `lane`)
/// has a bit; `whole` when all `W` lanes from `at` lie in the row
/// ([`super::masked::whole_lanes`]: stored by a blend, not by AVX2's masked store).
#[derive(Debug, Clone, Copy, Default)]
#[cfg_attr(not(target_arch = "x86_64"), allow(dead_code))]
struct Run {
    at: usize,
    lane: u32,
    mask: u32,
    whole: bool,
}

/// The pixels waiting to be shaded: the first chunk's columns and rows, lane by lane,
/// the lanes a run carried past it (at most one run crosses: it fills the first), and
/// the runs of the first chunk (each holds a lane, so at most `W`) and of the second (at
/// most one).
///
/// Every write of the lanes is one whole-chunk store (a run's lanes merged into the
/// chunk by a blend), so that the load of a full chunk is forwarded from the last store.
/// Stored at the run's offset instead (a store of `W` lanes at lane `n`), the chunk's
/// load overlapped the stores of two or more runs, which no store can forward: it
/// waited for them to reach the cache, and perf put 12.8 % of the textured Gouraud
/// seed's fill samples (1920x1080) on it.
#[cfg_attr(not(target_arch = "x86_64"), allow(dead_code))]
struct Pending<const W: usize> {
    i: [i32; W],
    j: [i32; W],
    next_i: [i32; W],
    next_j: [i32; W],
    n: usize,
    runs: [Run; 8],
    count: usize,
    spill: Option<Run>,
}

#[cfg(target_arch = "x86_64")]
impl<const W: usize> Pending<W> {
    /// No pixels.
    #[inline(always)]
    fn new() -> Self {
        Pending {
            i: [0; W],
            j: [0; W],
            next_i: [0; W],
            next_j: [0; W],
            n: 0,
            runs: [Run::default(); 8],
            count: 0,
            spill: None,
        }
    }

    /// Appends the `len` pixels from column `p` of row `j` (at `at` in the band, whose
    /// rows are `width` pixels) to be stored where `mask` has a bit, `len` at most `W`
    /// and `mask` below `1 << len`:
    /// lane `k` from `n` to `n + len` takes column `p + k − n` (past `W`, lane `k − W`
    /// of the next chunk).
    ///
    /// # Safety
    ///
    /// AVX2 enabled in the caller.
    #[inline(always)]
    unsafe fn push(&mut self, p: i32, j: i32, at: usize, width: usize, len: usize, mask: u32) {
        let n0 = self.n as i32;
        // SAFETY: the caller's AVX2; each access is one whole array of `W` lanes.
        unsafe {
            merge::<W>(&mut self.i, &mut self.next_i, p - n0, n0, n0 + len as i32, true);
            merge::<W>(&mut self.j, &mut self.next_j, j, n0, n0 + len as i32, false);
        }
        // The lanes left in the first chunk (past them, the rotated chunk wraps).
        let first = W - self.n;
        self.runs[self.count] = Run {
            at,
            lane: n0 as u32,
            mask: mask & ((1 << first) - 1),
            whole: whole_lanes::<W>(p as usize, width),
        };
        self.count += 1;
        if len > first {
            self.spill = Some(Run {
                at: at + first,
                lane: 0,
                mask: mask >> first,
                whole: whole_lanes::<W>(p as usize + first, width),
            });
        }
        self.n += len;
    }

    /// The first chunk: columns and rows.
    #[inline(always)]
    fn chunk(&self) -> ([i32; W], [i32; W]) {
        (self.i, self.j)
    }

    /// Drops the first chunk (after a full one was shaded): the lanes carried past it
    /// come first.
    #[inline(always)]
    fn advance(&mut self) {
        self.i = self.next_i;
        self.j = self.next_j;
        self.n -= W;
        self.count = 0;
        if let Some(run) = self.spill.take() {
            self.runs[0] = run;
            self.count = 1;
        }
    }

    /// Makes the lanes past the last pixel repeat it (shaded, not stored), before the
    /// last, partial chunk (`n` from 1 to `W − 1`) is shaded.
    #[inline(always)]
    fn pad(&mut self) {
        let last = self.n - 1;
        let (li, lj) = (self.i[last], self.j[last]);
        for l in self.n..W {
            self.i[l] = li;
            self.j[l] = lj;
        }
    }
}

/// Lanes `lo..hi` of `cur` set to `base + k` (`step`) or `base` (lane `k`), the others
/// kept, by one load, one blend and one store; `next` set whole to what lanes `W..2W`
/// would take (`base + W + k` or `base`).
///
/// # Safety
///
/// AVX2 enabled in the caller; `W` is 4 or 8.
#[cfg(target_arch = "x86_64")]
#[inline(always)]
unsafe fn merge<const W: usize>(
    cur: &mut [i32; W],
    next: &mut [i32; W],
    base: i32,
    lo: i32,
    hi: i32,
    step: bool,
) {
    use std::arch::x86_64::*;
    // SAFETY: the caller's AVX2; `cur` and `next` are `W` lanes each.
    unsafe {
        if W == 8 {
            let k = _mm256_setr_epi32(0, 1, 2, 3, 4, 5, 6, 7);
            let inside = _mm256_andnot_si256(
                _mm256_cmpgt_epi32(_mm256_set1_epi32(lo), k),
                _mm256_cmpgt_epi32(_mm256_set1_epi32(hi), k),
            );
            let v = if step {
                _mm256_add_epi32(_mm256_set1_epi32(base), k)
            } else {
                _mm256_set1_epi32(base)
            };
            let c = cur.as_mut_ptr().cast::<__m256i>();
            _mm256_storeu_si256(c, _mm256_blendv_epi8(_mm256_loadu_si256(c), v, inside));
            let w = if step {
                _mm256_add_epi32(v, _mm256_set1_epi32(8))
            } else {
                v
            };
            _mm256_storeu_si256(next.as_mut_ptr().cast::<__m256i>(), w);
        } else {
            let k = _mm_setr_epi32(0, 1, 2, 3);
            let inside = _mm_andnot_si128(
                _mm_cmpgt_epi32(_mm_set1_epi32(lo), k),
                _mm_cmpgt_epi32(_mm_set1_epi32(hi), k),
            );
            let v = if step {
                _mm_add_epi32(_mm_set1_epi32(base), k)
            } else {
                _mm_set1_epi32(base)
            };
            let c = cur.as_mut_ptr().cast::<__m128i>();
            _mm_storeu_si128(c, _mm_blendv_epi8(_mm_loadu_si128(c), v, inside));
            let w = if step {
                _mm_add_epi32(v, _mm_set1_epi32(4))
            } else {
                v
            };
            _mm_storeu_si128(next.as_mut_ptr().cast::<__m128i>(), w);
        }
    }
}

/// The body of [`fill_triangle`], inlined into each instruction set (`K`: AVX-512's
/// masked loads and stores).
///
/// # Safety
///
/// AVX2, and with `K` AVX-512 F and VL, enabled in the caller.
#[cfg(target_arch = "x86_64")]
#[inline(always)]
unsafe fn fill_packed<
    const N: usize,
    const W: usize,
    const DEPTH: bool,
    const K: bool,
    R: PixelChunks<N, W>,
>(
    v: &[ScreenVertex<N>; 3],
    color: &mut [u32],
    depth: &mut [f32],
    scissor: Scissor,
    rows: &R,
) -> Option<Written> {
    const { assert!(W == 4 || W == 8) };
    let Scan::Rows(mut walk) = begin::<N, true>(v, scissor) else {
        return Some(Written::NOTHING);
    };
    let width = scissor.width;
    let len = (scissor.row1 - scissor.row0) * width;
    if color.len() < len || (DEPTH && depth.len() < len) || walk.end_row() > scissor.row1 {
        return None;
    }
    let end = walk.end_row();
    let (base, zbase) = (color.as_mut_ptr(), depth.as_mut_ptr());
    let mut setup: Option<Setup<N>> = None;
    let mut pixels = 0u64;
    let mut pending = Pending::<W>::new();
    let mut next = walk.next_rows::<ROWS, true>();
    while let Some((j0, [b0, b1])) = next {
        next = walk.next_rows::<ROWS, true>();
        let n: [i32; ROWS] = std::array::from_fn(|k| (b1[k] - b0[k]).max(0));
        if n == [0; ROWS] {
            continue;
        }
        let setup = &*setup.get_or_insert_with(|| walk.setup(v));
        for k in 0..ROWS.min(end - j0) {
            if n[k] == 0 {
                continue;
            }
            let j = j0 + k;
            let row = (j - scissor.row0) * width;
            let (mut p, mut left) = (b0[k], n[k]);
            let (zr, dz, x0) = if DEPTH {
                (setup.row_plane(setup.z, j), setup.z[1], setup.x0)
            } else {
                (0.0, 0.0, 0.0)
            };
            loop {
                let at = row + p as usize;
                if DEPTH {
                    let x = super::span::pixel_offsets::<W>(p as usize, x0);
                    let z = x.map(|x| zr + dz * x);
                    // SAFETY: AVX2 (and with `K` AVX-512) is enabled in the caller; the
                    // lanes used lie in the row (`p + left <= width`).
                    let whole = whole_lanes::<W>(p as usize, width);
                    let pass = unsafe { depth_pass::<W, K>(zbase.wrapping_add(at), left, whole, z) };
                    if pass != 0 {
                        // From the first pixel that passed to the last.
                        let (lo, hi) = (pass.trailing_zeros(), 32 - pass.leading_zeros());
                        let l = lo as usize;
                        // SAFETY: the caller's AVX2.
                        unsafe {
                            pending.push(
                                p + lo as i32,
                                j as i32,
                                at + l,
                                width,
                                (hi - lo) as usize,
                                pass >> lo,
                            )
                        };
                        pixels += u64::from(pass.count_ones());
                    }
                } else {
                    let take = (left as usize).min(W);
                    // SAFETY: the caller's AVX2.
                    unsafe { pending.push(p, j as i32, at, width, take, (1 << take) - 1) };
                    pixels += take as u64;
                }
                if pending.n >= W {
                    // SAFETY: AVX2 (and with `K` AVX-512) is enabled in the caller;
                    // every run's lanes lie in its row of `color`.
                    unsafe { flush::<N, W, K, R>(rows, setup, &pending, base) };
                    pending.advance();
                }
                if left <= W as i32 {
                    break;
                }
                p += W as i32;
                left -= W as i32;
            }
        }
    }
    if let (Some(setup), true) = (&setup, pending.n > 0) {
        pending.pad();
        // SAFETY: as above.
        unsafe { flush::<N, W, K, R>(rows, setup, &pending, base) };
    }
    let rect = if pixels > 0 { walk.bounds() } else { [0; 4] };
    Some(Written { pixels, rect })
}

/// Shades the first chunk of `pending` with `rows` and stores each of its runs into the
/// colour rows at `base`: the chunk's lanes rotated so that the run's first lane comes
/// first, then one masked store. A function, not a closure, so that it is compiled with
/// its caller's instruction set.
///
/// # Safety
///
/// AVX2, with `K` AVX-512 F and VL, and each run's stored lanes inside the rows.
#[cfg(target_arch = "x86_64")]
#[inline(always)]
unsafe fn flush<const N: usize, const W: usize, const K: bool, R: PixelChunks<N, W>>(
    rows: &R,
    setup: &Setup<N>,
    pending: &Pending<W>,
    base: *mut u32,
) {
    use std::arch::x86_64::*;
    let (i, j) = pending.chunk();
    let c = rows.colors_at(setup, i, j);
    // SAFETY: the caller's instruction sets; masked-off lanes are neither read nor
    // written.
    unsafe {
        if W == 8 {
            let c = _mm256_loadu_si256(c.as_ptr().cast::<__m256i>());
            let lanes = _mm256_setr_epi32(0, 1, 2, 3, 4, 5, 6, 7);
            let bits = _mm256_setr_epi32(1, 2, 4, 8, 16, 32, 64, 128);
            for run in &pending.runs[..pending.count] {
                let turn = _mm256_and_si256(
                    _mm256_add_epi32(lanes, _mm256_set1_epi32(run.lane as i32)),
                    _mm256_set1_epi32(7),
                );
                let v = _mm256_permutevar8x32_epi32(c, turn);
                let dst = base.wrapping_add(run.at).cast::<i32>();
                if K {
                    _mm256_mask_storeu_epi32(dst, run.mask as u8, v);
                } else {
                    let m = _mm256_set1_epi32(run.mask as i32);
                    let m = _mm256_cmpeq_epi32(_mm256_and_si256(m, bits), bits);
                    store_lanes8(dst.cast::<u32>(), m, run.whole, v);
                }
            }
        } else {
            let c = _mm_castsi128_ps(_mm_loadu_si128(c.as_ptr().cast::<__m128i>()));
            let lanes = _mm_setr_epi32(0, 1, 2, 3);
            let bits = _mm_setr_epi32(1, 2, 4, 8);
            for run in &pending.runs[..pending.count] {
                let turn = _mm_and_si128(
                    _mm_add_epi32(lanes, _mm_set1_epi32(run.lane as i32)),
                    _mm_set1_epi32(3),
                );
                let v = _mm_castps_si128(_mm_permutevar_ps(c, turn));
                let dst = base.wrapping_add(run.at).cast::<i32>();
                if K {
                    _mm_mask_storeu_epi32(dst, run.mask as u8, v);
                } else {
                    let m = _mm_set1_epi32(run.mask as i32);
                    let m = _mm_cmpeq_epi32(_mm_and_si128(m, bits), bits);
                    store_lanes4(dst.cast::<u32>(), m, run.whole, v);
                }
            }
        }
    }
}

/// Depth-tests lanes `0..n` (none for `n ≤ 0`) of depths `z` against `zdst`; where `z`
/// is smaller (an ordered compare: NaN never passes) it stores `z`. Returns the mask of
/// the lanes that passed. Lanes past `n` are not written: without `K` and with `whole`
/// they are read and stored back unchanged (a plain load, a blend and a plain store,
/// [`super::masked::whole_lanes`]), otherwise neither read nor written. The test of
/// [`super::masked`]'s depth-tested stores, without the colour.
///
/// # Safety
///
/// AVX2, with `K` AVX-512 F and VL, and `zdst..zdst + min(n, W)` readable and writable;
/// with `whole`, `zdst..zdst + W`, which no other thread writes meanwhile.
#[cfg(target_arch = "x86_64")]
#[inline(always)]
unsafe fn depth_pass<const W: usize, const K: bool>(zdst: *mut f32, n: i32, whole: bool, z: [f32; W]) -> u32 {
    use std::arch::x86_64::*;
    // SAFETY (every branch): `z` is `W` lanes; masked-off lanes are neither read nor
    // written (a masked-off AVX2 load lane reads as 0, and the span mask removes it from
    // the test), except with `whole`, where all `W` lanes are the caller's to read and
    // write back.
    unsafe {
        if K {
            let span = ((1u32 << n.clamp(0, W as i32)) - 1) as u8;
            if W == 8 {
                let z = _mm256_loadu_ps(z.as_ptr());
                let old = _mm256_maskz_loadu_ps(span, zdst.cast_const());
                let pass = _mm256_mask_cmp_ps_mask::<_CMP_LT_OQ>(span, z, old);
                _mm256_mask_storeu_ps(zdst, pass, z);
                u32::from(pass)
            } else {
                let z = _mm_loadu_ps(z.as_ptr());
                let old = _mm_maskz_loadu_ps(span, zdst.cast_const());
                let pass = _mm_mask_cmp_ps_mask::<_CMP_LT_OQ>(span, z, old);
                _mm_mask_storeu_ps(zdst, pass, z);
                u32::from(pass)
            }
        } else if W == 8 {
            let span = _mm256_cmpgt_epi32(_mm256_set1_epi32(n), _mm256_setr_epi32(0, 1, 2, 3, 4, 5, 6, 7));
            let pass = depth_test8(zdst, span, whole, _mm256_loadu_ps(z.as_ptr()));
            _mm256_movemask_ps(_mm256_castsi256_ps(pass)) as u32
        } else {
            let span = _mm_cmpgt_epi32(_mm_set1_epi32(n), _mm_setr_epi32(0, 1, 2, 3));
            let pass = depth_test4(zdst, span, whole, _mm_loadu_ps(z.as_ptr()));
            _mm_movemask_ps(_mm_castsi128_ps(pass)) as u32
        }
    }
}

#[cfg(all(test, target_arch = "x86_64"))]
pub(crate) mod tests {
    use super::*;
    use crate::raster::lanes::{centre_offsets, Simd};
    use crate::raster::masked::{self, RowChunks};
    use crate::raster::span::{pixel_offsets, Chunk};
    use crate::raster::test_floats::{float64_in, float_in};
    use proptest::prelude::*;

    /// A shader whose colour is a mix of the bits of every interpolated attribute, so
    /// that any difference in the numbers shows: as rows ([`RowChunks`], the masked
    /// writers' interface) and as packed chunks ([`PixelChunks`]), each computing the
    /// row values its own way.
    #[derive(Clone, Copy)]
    pub(in crate::raster) struct Probe;

    pub(in crate::raster) fn mix<const N: usize, const W: usize>(a: [[f32; W]; N]) -> [u32; W] {
        std::array::from_fn(|k| {
            let h = a.iter().fold(0x811c_9dc5u32, |h, c| {
                (h ^ c[k].to_bits()).wrapping_mul(0x0100_0193)
            });
            h & 0x00ff_ffff
        })
    }

    #[derive(Clone, Copy)]
    pub(in crate::raster) struct ProbeRow<const N: usize> {
        ar: [f32; N],
        d: [f32; N],
        x0: f32,
    }

    impl<const N: usize, const W: usize> Chunk<W> for ProbeRow<N> {
        fn colors(&self, p: usize) -> [u32; W] {
            let x = pixel_offsets::<W>(p, self.x0);
            mix::<N, W>(std::array::from_fn(|n| {
                std::array::from_fn(|k| self.ar[n] + self.d[n] * x[k])
            }))
        }
    }

    impl<const N: usize, const W: usize> RowChunks<N, W> for Probe {
        type Row = ProbeRow<N>;
        fn row(&self, setup: &Setup<N>, j: usize) -> ProbeRow<N> {
            ProbeRow {
                ar: setup.row_attrs(j),
                d: setup.dadx,
                x0: setup.x0,
            }
        }
    }

    impl<const N: usize, const W: usize> PixelChunks<N, W> for Probe {
        fn colors_at(&self, setup: &Setup<N>, i: [i32; W], j: [i32; W]) -> [u32; W] {
            let (dy, x) = (
                centre_offsets(Simd::PORTABLE, &j, setup.y0),
                centre_offsets(Simd::PORTABLE, &i, setup.x0),
            );
            mix::<N, W>(std::array::from_fn(|n| {
                std::array::from_fn(|k| (setup.a0[n] + setup.dady[n] * dy[k]) + setup.dadx[n] * x[k])
            }))
        }
    }

    pub(in crate::raster) const SENTINEL: u32 = 0xDEAD_BEEF;

    type Buffers = (Vec<u32>, Vec<u32>, masked::Written);

    /// The triangle through the masked rows and through packed chunks (`K`: AVX-512's
    /// stores), each into fresh buffers: colours, depth bits and what was written.
    fn both<const W: usize, const DEPTH: bool, const K: bool>(
        v: &[ScreenVertex<3>; 3],
        s: Scissor,
        z: &[f32],
    ) -> (Buffers, Buffers) {
        let run = |packed: bool| {
            let (mut color, mut depth) = masked::tests::buffers(s, DEPTH.then_some(z));
            // SAFETY: the caller checked AVX2 (and with `K` AVX-512 F and VL).
            let w = unsafe {
                if !packed {
                    masked::fill_triangle::<3, W, DEPTH, _>(v, &mut color, &mut depth, s, &Probe)
                } else if K {
                    fill_avx512::<3, W, DEPTH, _>(v, &mut color, &mut depth, s, &Probe)
                } else {
                    fill_avx2::<3, W, DEPTH, _>(v, &mut color, &mut depth, s, &Probe)
                }
            }
            .unwrap();
            (color, depth.iter().map(|d| d.to_bits()).collect(), w)
        };
        (run(false), run(true))
    }

    /// A triangle of the packed fills' proptests (slivers, both windings, partly or
    /// wholly outside a band of an odd-sized image, spans longer than a chunk, its
    /// corners at one depth or three), its band, and the depths the band holds.
    pub(crate) fn triangle_case() -> impl Strategy<Value = ([ScreenVertex<3>; 3], Scissor, Vec<f32>)> {
        (
            prop::collection::vec(
                (float_in(-30.0, 90.0), float_in(-30.0, 70.0), float_in(0.0, 1.0)),
                3,
            ),
            prop::collection::vec(
                (float_in(-5.0, 5.0), float_in(-300.0, 300.0), float_in(0.0, 1.0)),
                3,
            ),
            (1usize..70, 1usize..50),
            (float64_in(0.0, 1.0), float64_in(0.0, 1.0)),
            prop::collection::vec(float_in(0.0, 1.0), 1..40),
            any::<bool>(),
        )
            .prop_map(|(p, c, (w, h), band, z, level)| {
                let v: [ScreenVertex<3>; 3] = std::array::from_fn(|k| ScreenVertex {
                    x: p[k].0,
                    y: p[k].1,
                    z: if level { z[0] } else { p[k].2 },
                    inv_w: 1.0,
                    attrs: [c[k].0, c[k].1, c[k].2],
                });
                let (a, b) = ((band.0 * h as f64) as usize, (band.1 * h as f64) as usize);
                let s = Scissor {
                    width: w,
                    row0: a.min(b),
                    row1: a.max(b).max(a.min(b) + 1).min(h),
                };
                (v, s, z)
            })
            .prop_filter("a band with rows", |(_, s, _)| s.row0 < s.row1)
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(2000))]

        /// Any triangle (slivers, both windings, partly or wholly outside a band of an
        /// odd-sized image, spans longer than a chunk), with and without a depth test
        /// against random depths (ties included), at 8 and 4 lanes, with AVX2's stores
        /// and (where the CPU has them) AVX-512's: packed chunks write the pixels, colours
        /// and depths the masked rows write, bit for bit, and count them alike.
        #[test]
        fn packed_chunks_write_what_the_masked_rows_write((v, s, z) in triangle_case()) {
            prop_assume!(masked::available());
            let cases = [
                both::<8, false, false>(&v, s, &z),
                both::<8, true, false>(&v, s, &z),
                both::<4, false, false>(&v, s, &z),
                both::<4, true, false>(&v, s, &z),
            ];
            let wide = if masked::avx512() {
                vec![
                    both::<8, false, true>(&v, s, &z),
                    both::<8, true, true>(&v, s, &z),
                    both::<4, false, true>(&v, s, &z),
                    both::<4, true, true>(&v, s, &z),
                ]
            } else {
                Vec::new()
            };
            for (rows, packed) in cases.iter().chain(&wide) {
                prop_assert_eq!(&packed.0, &rows.0);
                prop_assert_eq!(&packed.1, &rows.1);
                prop_assert_eq!(packed.2, rows.2);
            }
        }
    }
}
