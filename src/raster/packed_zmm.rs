//! Packed chunks of 16 lanes in AVX-512 registers: [`super::packed`]'s pixels of several
//! rows gathered into full chunks before they are shaded, for CPUs with AVX-512 F and
//! VL and shaders that can work on a whole 512-bit register ([`ZmmPixels`]).
//!
//! A triangle's rows are walked as the masked writers walk them (`scan::begin`, four rows'
//! spans at a time, the rounding instruction). Each row is taken 16 columns at a time:
//! with the depth test, `z = z_row + ∂z/∂x·(i + ½ − x₀)` (a multiply, then an add, as
//! every writer computes it) is compared with an ordered `z < depth` under the row's
//! mask and stored where it passes; the columns that passed (all of them without the
//! depth test) are compressed (`vpcompressd`) and rotated into the lanes after the
//! pending ones (`vpermd` under a mask), so the pending chunk holds no holes, and the
//! columns that do not fit start the next chunk from the same rotation. A full chunk
//! (and the last, partial one) is shaded in registers and its colours scattered
//! (`vpscatterdd`) to `(j − row₀)·width + i`: a triangle names each pixel once, so no two
//! lanes of a chunk write the same place.
//!
//! [`fill_paired`] takes the same rows two at a time instead, with no packing: lanes
//! 0–7 hold up to eight columns of a row and lanes 8–15 of the next, each half stored
//! to its row by a masked store. It leaves lanes empty where a row pair is shorter
//! than eight columns, but costs no compression, rotation or scatter: the better
//! trade for a cheap pixel (untextured Phong and Gouraud, `systems::fill`'s notes), not
//! for a textured one (textured Gouraud took 1.072x the time in it, 9 rounds) nor for
//! the cheapest (flat, whose 16-lane masked rows fill a register from one row).
//!
//! The shader gets each lane's column and row and computes its attributes from the
//! plane equations, `a₀ + ∂a/∂y·(y_c − y₀)` then `+ ∂a/∂x·(i + ½ − x₀)`, so a pixel's
//! bits do not depend on the chunk it falls in.
//!
//! ## Design notes
//! Against [`super::packed`]'s 8-lane chunks (AVX2 registers, each chunk's colours
//! stored run by run), the chunk's arithmetic is half the instructions per pixel; the
//! 16-lane masked rows had lost to those chunks (rows of about 6 pixels left most of
//! their lanes empty: `systems::fill_textured`'s notes). Textured Gouraud at
//! 1920x1080 on two threads took 0.81 of the 8-lane chunks' time, flat 0.73 (measured
//! there, the same pixels). What is left: the colour scatter (12 % of the samples of
//! a frame without shading). Lost: runs of masked stores in its place (each run of a
//! row remembered with the chunk, its lanes rotated down, expanded to its columns and
//! stored under them; the same pixels): perf put 3.5 % of a textured Gouraud frame's
//! samples on those stores against 3.7 % on the scatter, and 7 alternating rounds
//! could not tell the two apart (Gouraud 0.998, Phong 0.967).
//!
//! The set-up used to be made lazily inside the loop over row groups, so the compiler
//! broadcast the shader's plane constants (and spilled them) once per group of four
//! rows; perf put 17 % of the textured Gouraud fill's samples there. Made before the
//! loop, once a row group has pixels, and with [`ZmmPixels::triangle`] for what a
//! shader takes once per triangle (the textured shaders' window of texels): textured
//! Gouraud at 1920x1080 on two threads 0.965 of the time, flat 0.90 (5 alternating
//! rounds, Zen 5 VM, noisy; the same pixels).
//!
//! Lost: a triangle's full chunks held (up to 16) and shaded after its walk in one loop,
//! not inside the walk as each fills (so that the shader's constants stay in registers
//! and the chunks' work is not interleaved with the walk's branches): the same pixels;
//! textured Gouraud at 1920x1080 on one thread 0.979 of the time (9 alternating
//! rounds; fastest frames 0.969) and 1.036 (7 rounds), within the noise; kept for a
//! while with the 4×4 texel planes (`texture` notes, measured with it), then dropped.
//!
//! Lost: each untextured Gouraud face's walk start and set-up made one face ahead, before
//! the face before it was filled (the set-up's dependent chain, a division in it, and
//! the walk's start take a fifth of the samples of the seed's Gouraud frame at
//! 1920x1080, one thread, and were to run while the face before wrote its pixels, not
//! after its loop's last, mispredicted branch). The same pixels (27 PNGs, `cmp`); moved
//! between the steps by value, the walk cost memmove calls (17 % of the samples);
//! written in place in two alternating slots, the two steps took 64 % of the samples
//! against the one function's 63 %, and one thread 1.12x the time (7 alternating
//! rounds; two threads 1.00x): no gain, not kept.

#[cfg(target_arch = "x86_64")]
use std::arch::x86_64::*;

#[cfg(target_arch = "x86_64")]
use super::masked::Written;
#[cfg(target_arch = "x86_64")]
use super::scan::{groups, Groups, Start};
#[cfg(target_arch = "x86_64")]
use super::{Scissor, ScreenVertex, Setup};

/// Rows whose spans the walk computes together (as the masked writers do).
#[cfg(target_arch = "x86_64")]
const ROWS: usize = 4;

/// The colours of a triangle's pixels at arbitrary places, 16 at a time, in AVX-512
/// registers.
#[cfg(target_arch = "x86_64")]
pub trait ZmmPixels<const N: usize> {
    /// What the shader takes from a triangle once, before its first chunk (`()` where
    /// it takes nothing).
    type Triangle;

    /// The [`ZmmPixels::Triangle`] of the triangle with corners `v` (called once a
    /// triangle has pixels to shade).
    ///
    /// # Safety
    ///
    /// As for [`ZmmPixels::colors`].
    unsafe fn triangle(&self, v: &[ScreenVertex<N>; 3]) -> Self::Triangle;

    /// The colours (`0x00RRGGBB`) of the 16 pixels at columns `i` and rows `j` (lane by
    /// lane) of the triangle `tri` with plane equations `setup`; only the lanes of
    /// `live` are written (the others hold other pixels of the triangle, or column and
    /// row 0).
    ///
    /// # Safety
    ///
    /// AVX2, AVX-512 F and VL enabled in the caller (the implementations are inlined
    /// into [`fill_triangle`]).
    unsafe fn colors(
        &self,
        tri: &Self::Triangle,
        setup: &Setup<N>,
        i: __m512i,
        j: __m512i,
        live: u16,
    ) -> __m512i;
}

/// The attributes of `setup` at the pixels of columns `i` and rows `j`, lane by lane:
/// `a₀ + ∂a/∂y·(y_c − y₀)`, then `+ ∂a/∂x·(i + ½ − x₀)` (each a multiply, then an
/// add, as [`Setup::row_attrs`] and the row chunks compute them, so the same bits).
/// Returns them with the pixels' offsets `y_c − y₀` and `x_c − x₀`.
///
/// # Safety
///
/// AVX-512 F enabled in the caller.
#[cfg(target_arch = "x86_64")]
#[inline(always)]
pub unsafe fn attributes<const N: usize>(
    setup: &Setup<N>,
    i: __m512i,
    j: __m512i,
) -> ([__m512; N], __m512, __m512) {
    // SAFETY: the caller's AVX-512 F.
    unsafe {
        let half = _mm512_set1_ps(0.5);
        let dy = _mm512_sub_ps(
            _mm512_add_ps(_mm512_cvtepi32_ps(j), half),
            _mm512_set1_ps(setup.y0),
        );
        let x = _mm512_sub_ps(
            _mm512_add_ps(_mm512_cvtepi32_ps(i), half),
            _mm512_set1_ps(setup.x0),
        );
        let mut a = [_mm512_setzero_ps(); N];
        for (n, a) in a.iter_mut().enumerate() {
            let row = _mm512_add_ps(
                _mm512_set1_ps(setup.a0[n]),
                _mm512_mul_ps(_mm512_set1_ps(setup.dady[n]), dy),
            );
            *a = _mm512_add_ps(row, _mm512_mul_ps(_mm512_set1_ps(setup.dadx[n]), x));
        }
        (a, dy, x)
    }
}

/// The perspective factor `w = 1/(1/w)` at the pixels with offsets `dy = y_c − y₀` and
/// `x = x_c − x₀` ([`attributes`]): `1/w` is `q₀ + ∂q/∂y·dy`, then `+ ∂q/∂x·x` (as
/// [`Setup::row_plane`] and the row chunks compute it), and its reciprocal an IEEE
/// division, so the same bits as theirs.
///
/// # Safety
///
/// AVX-512 F enabled in the caller.
#[cfg(target_arch = "x86_64")]
#[inline(always)]
pub unsafe fn perspective<const N: usize>(setup: &Setup<N>, dy: __m512, x: __m512) -> __m512 {
    // SAFETY: the caller's AVX-512 F.
    unsafe {
        let q = setup.inv_w;
        let row = _mm512_add_ps(_mm512_set1_ps(q[0]), _mm512_mul_ps(_mm512_set1_ps(q[2]), dy));
        let w = _mm512_add_ps(row, _mm512_mul_ps(_mm512_set1_ps(q[1]), x));
        _mm512_div_ps(_mm512_set1_ps(1.0), w)
    }
}

/// The colours `0x00RRGGBB` of channels `c`, each `round(255·clamp(c, 0, 1))` by the
/// operations of [`super::span::clamp`] and [`super::span::to_byte`] (x86's `max` and
/// `min` select as their comparisons do: NaN becomes 0), so the same bits.
///
/// # Safety
///
/// AVX-512 F enabled in the caller.
#[cfg(target_arch = "x86_64")]
#[inline(always)]
pub unsafe fn pack_rgb(c: [__m512; 3]) -> __m512i {
    // SAFETY: the caller's AVX-512 F.
    unsafe {
        let (zero, one) = (_mm512_setzero_ps(), _mm512_set1_ps(1.0));
        let mut steps = c;
        // A loop, not a closure, so that it is compiled with the caller's instruction set.
        for v in &mut steps {
            *v = _mm512_mul_ps(_mm512_min_ps(_mm512_max_ps(*v, zero), one), _mm512_set1_ps(255.0));
        }
        pack_steps(steps)
    }
}

/// The colours `0x00RRGGBB` of channels `c` in 8-bit steps, already within `[0, 255]`:
/// each rounded as [`super::span::to_byte`] rounds it (`2²³ + 2²²` added, the low byte of
/// the bits kept), so the same bits.
///
/// # Safety
///
/// AVX-512 F enabled in the caller.
#[cfg(target_arch = "x86_64")]
#[inline(always)]
pub unsafe fn pack_steps(c: [__m512; 3]) -> __m512i {
    // SAFETY: the caller's AVX-512 F.
    unsafe {
        let mut rgb = _mm512_setzero_si512();
        for v in c {
            let v = _mm512_add_ps(v, _mm512_set1_ps(12_582_912.0));
            let b = _mm512_and_si512(_mm512_castps_si512(v), _mm512_set1_epi32(0xFF));
            rgb = _mm512_or_si512(_mm512_slli_epi32::<8>(rgb), b);
        }
        rgb
    }
}

/// Whether this CPU runs [`fill_triangle`] (AVX2, AVX-512 F and VL, and POPCNT).
#[inline]
pub fn available() -> bool {
    #[cfg(target_arch = "x86_64")]
    {
        super::masked::available() && super::masked::avx512() && std::arch::is_x86_feature_detected!("popcnt")
    }
    #[cfg(not(target_arch = "x86_64"))]
    {
        false
    }
}

/// The row groups of triangle `v` for the writers here: `None` inside when it has no
/// pixel to write, `None` outside when `color` (or, with `DEPTH`, `depth`) is too short
/// for the scissor.
#[cfg(target_arch = "x86_64")]
#[inline(always)]
fn start<const N: usize, const DEPTH: bool>(
    v: &[ScreenVertex<N>; 3],
    color: &[u32],
    depth: &[f32],
    scissor: Scissor,
) -> Option<Option<Groups<ROWS>>> {
    let len = if DEPTH {
        color.len().min(depth.len())
    } else {
        color.len()
    };
    match groups::<N, ROWS>(v, scissor, len) {
        Start::Empty => Some(None),
        Start::Short => None,
        Start::Rows(groups) => Some(Some(groups)),
    }
}

/// Writes every pixel of triangle `v` inside `scissor` into `color` with the colours
/// of `rows`: the pixels and the depth test (with `DEPTH`) of
/// [`super::masked::fill_triangle`], the pixels shaded in packed chunks of 16 lanes.
/// Returns `None` when `color` (or, with `DEPTH`, `depth`) is too short for the scissor
/// (nothing is written).
///
/// # Safety
///
/// The CPU must support what [`available`] asks for.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,avx512f,avx512vl,popcnt")]
pub unsafe fn fill_triangle<const N: usize, const DEPTH: bool, R: ZmmPixels<N>>(
    v: &[ScreenVertex<N>; 3],
    color: &mut [u32],
    depth: &mut [f32],
    scissor: Scissor,
    rows: &R,
) -> Option<Written> {
    let Some(mut groups) = start::<N, DEPTH>(v, color, depth, scissor)? else {
        return Some(Written::NOTHING);
    };
    let (width, end) = (scissor.width, groups.end);
    let (base, zbase) = (color.as_mut_ptr(), depth.as_mut_ptr());
    // The set-up once the triangle has a row group with pixels (many have none), made
    // before the loop, so that what the shader derives from it once per triangle (its
    // broadcasts) is not made again for every group of rows.
    let setup = &groups.setup(v);
    // SAFETY: this function's instruction sets.
    let tri = unsafe { rows.triangle(v) };
    let tri = &tri;
    let mut pixels = 0u64;
    let iota = _mm512_setr_epi32(0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 13, 14, 15);
    // The pending chunk: columns and rows of lanes 0..n.
    let (mut ci, mut cj) = (_mm512_setzero_si512(), _mm512_setzero_si512());
    let mut n = 0u32;
    let places = Places {
        row0: scissor.row0 as i32,
        width: width as i32,
    };
    while let Some((j0, b0, count)) = groups.next() {
        for k in 0..ROWS.min(end - j0) {
            if count[k] == 0 {
                continue;
            }
            let j = j0 + k;
            let row = (j - scissor.row0) * width;
            let (mut p, mut left) = (b0[k], count[k]);
            let (zr, dz, x0) = if DEPTH {
                (setup.row_plane(setup.z, j), setup.z[1], setup.x0)
            } else {
                (0.0, 0.0, 0.0)
            };
            loop {
                let take = left.min(16);
                let span = ((1u32 << take) - 1) as u16;
                let cols = _mm512_add_epi32(_mm512_set1_epi32(p), iota);
                let mask = if DEPTH {
                    let x = _mm512_sub_ps(
                        _mm512_add_ps(_mm512_cvtepi32_ps(cols), _mm512_set1_ps(0.5)),
                        _mm512_set1_ps(x0),
                    );
                    let z = _mm512_add_ps(_mm512_set1_ps(zr), _mm512_mul_ps(_mm512_set1_ps(dz), x));
                    let zdst = zbase.wrapping_add(row + p as usize);
                    // SAFETY: the lanes under `span` lie in the row (`p + take <= width`,
                    // inside the checked length); masked-off lanes are neither read nor
                    // written.
                    unsafe {
                        let old = _mm512_maskz_loadu_ps(span, zdst.cast_const());
                        let pass = _mm512_mask_cmp_ps_mask::<_CMP_LT_OQ>(span, z, old);
                        _mm512_mask_storeu_ps(zdst, pass, z);
                        pass
                    }
                } else {
                    span
                };
                if mask != 0 {
                    let c = mask.count_ones();
                    let packed = _mm512_maskz_compress_epi32(mask, cols);
                    // Lane l takes packed[(l − n) mod 16]: lanes n..n + c of this chunk,
                    // and those past 16 start the next.
                    let turn = _mm512_sub_epi32(iota, _mm512_set1_epi32(n as i32));
                    let into = (((1u32 << c) - 1) << n) as u16;
                    ci = _mm512_mask_permutexvar_epi32(ci, into, turn, packed);
                    cj = _mm512_mask_mov_epi32(cj, into, _mm512_set1_epi32(j as i32));
                    n += c;
                    pixels += u64::from(c);
                    if n >= 16 {
                        // SAFETY: AVX-512 F here; every lane's place is a pixel of the
                        // triangle inside the checked rows.
                        unsafe { flush(rows, tri, setup, ci, cj, 0xFFFF, places, base) };
                        ci = _mm512_permutexvar_epi32(turn, packed);
                        cj = _mm512_set1_epi32(j as i32);
                        n -= 16;
                    }
                }
                if left <= 16 {
                    break;
                }
                p += 16;
                left -= 16;
            }
        }
    }
    if n > 0 {
        // SAFETY: as above; lanes from n on are not written.
        unsafe { flush(rows, tri, setup, ci, cj, ((1u32 << n) - 1) as u16, places, base) };
    }
    let rect = if pixels > 0 { groups.bounds() } else { [0; 4] };
    Some(Written { pixels, rect })
}

/// [`fill_triangle`]'s pixels in chunks of two rows: lanes 0–7 hold up to eight
/// columns of a row and lanes 8–15 as many of the next, with no packing; a row longer
/// than eight columns takes one chunk per eight. Each chunk is shaded in registers and
/// its halves stored to their rows under their masks (two masked stores, no scatter).
/// The same pixels, colours, depths and counts as [`fill_triangle`]; for shaders whose
/// pixel is cheap enough that packing does not pay (the module notes).
///
/// # Safety
///
/// The CPU must support what [`available`] asks for.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,avx512f,avx512vl,popcnt")]
pub unsafe fn fill_paired<const N: usize, const DEPTH: bool, R: ZmmPixels<N>>(
    v: &[ScreenVertex<N>; 3],
    color: &mut [u32],
    depth: &mut [f32],
    scissor: Scissor,
    rows: &R,
) -> Option<Written> {
    let Some(mut groups) = start::<N, DEPTH>(v, color, depth, scissor)? else {
        return Some(Written::NOTHING);
    };
    let width = scissor.width;
    let (base, zbase) = (color.as_mut_ptr(), depth.as_mut_ptr());
    // The set-up before the loop, as in `fill_triangle`.
    let setup = &groups.setup(v);
    // SAFETY: this function's instruction sets.
    let tri = unsafe { rows.triangle(v) };
    let tri = &tri;
    let mut pixels = 0u64;
    let half = _mm512_setr_epi32(0, 1, 2, 3, 4, 5, 6, 7, 0, 1, 2, 3, 4, 5, 6, 7);
    // The lanes of a chunk's second row.
    const UPPER: u16 = 0xFF00;
    while let Some((j0, b0, count)) = groups.next() {
        for pair in 0..ROWS / 2 {
            let (ka, kb) = (2 * pair, 2 * pair + 1);
            let (mut la, mut lb) = (count[ka], count[kb]);
            if la == 0 && lb == 0 {
                continue;
            }
            let (ja, jb) = (j0 + ka, j0 + kb);
            // An empty second row may lie past the scissor: its places are then only
            // formed (wrapping), never read or written (its lanes are masked off).
            let (ra, rb) = ((ja - scissor.row0) * width, (jb - scissor.row0) * width);
            let (mut pa, mut pb) = (b0[ka], b0[kb]);
            let j =
                _mm512_mask_blend_epi32(UPPER, _mm512_set1_epi32(ja as i32), _mm512_set1_epi32(jb as i32));
            let zr = if DEPTH {
                let za = setup.row_plane(setup.z, ja);
                let zb = if lb > 0 { setup.row_plane(setup.z, jb) } else { za };
                _mm512_mask_blend_ps(UPPER, _mm512_set1_ps(za), _mm512_set1_ps(zb))
            } else {
                _mm512_setzero_ps()
            };
            loop {
                let (ta, tb) = (la.clamp(0, 8) as u32, lb.clamp(0, 8) as u32);
                let (ma, mb) = (((1u32 << ta) - 1) as u8, ((1u32 << tb) - 1) as u8);
                let span = u16::from(ma) | (u16::from(mb) << 8);
                let cols = _mm512_add_epi32(
                    _mm512_mask_blend_epi32(UPPER, _mm512_set1_epi32(pa), _mm512_set1_epi32(pb)),
                    half,
                );
                let (at_a, at_b) = (ra.wrapping_add(pa as usize), rb.wrapping_add(pb as usize));
                let mask = if DEPTH {
                    let x = _mm512_sub_ps(
                        _mm512_add_ps(_mm512_cvtepi32_ps(cols), _mm512_set1_ps(0.5)),
                        _mm512_set1_ps(setup.x0),
                    );
                    let z = _mm512_add_ps(zr, _mm512_mul_ps(_mm512_set1_ps(setup.z[1]), x));
                    let (za, zb) = (zbase.wrapping_add(at_a), zbase.wrapping_add(at_b));
                    // SAFETY: the lanes under each half's mask lie in its row (inside the
                    // checked length); masked-off lanes are neither read nor written.
                    unsafe {
                        let lo = _mm256_maskz_loadu_ps(ma, za.cast_const());
                        let hi = _mm256_maskz_loadu_ps(mb, zb.cast_const());
                        let old = _mm512_castpd_ps(_mm512_insertf64x4::<1>(
                            _mm512_castpd256_pd512(_mm256_castps_pd(lo)),
                            _mm256_castps_pd(hi),
                        ));
                        let pass = _mm512_mask_cmp_ps_mask::<_CMP_LT_OQ>(span, z, old);
                        _mm256_mask_storeu_ps(za, pass as u8, _mm512_castps512_ps256(z));
                        _mm256_mask_storeu_ps(
                            zb,
                            (pass >> 8) as u8,
                            _mm256_castpd_ps(_mm512_extractf64x4_pd::<1>(_mm512_castps_pd(z))),
                        );
                        pass
                    }
                } else {
                    span
                };
                if mask != 0 {
                    pixels += u64::from(mask.count_ones());
                    // SAFETY: this function's instruction sets; the stores as the depth's.
                    unsafe {
                        let c = rows.colors(tri, setup, cols, j, mask);
                        let (ca, cb) = (base.wrapping_add(at_a), base.wrapping_add(at_b));
                        _mm256_mask_storeu_epi32(ca.cast(), mask as u8, _mm512_castsi512_si256(c));
                        _mm256_mask_storeu_epi32(
                            cb.cast(),
                            (mask >> 8) as u8,
                            _mm512_extracti64x4_epi64::<1>(c),
                        );
                    }
                }
                if la <= 8 && lb <= 8 {
                    break;
                }
                (pa, pb, la, lb) = (pa + 8, pb + 8, la - 8, lb - 8);
            }
        }
    }
    let rect = if pixels > 0 { groups.bounds() } else { [0; 4] };
    Some(Written { pixels, rect })
}

/// Where a pixel lies in the band's colour rows: `(j − row0)·width + i`.
#[cfg(target_arch = "x86_64")]
#[derive(Debug, Clone, Copy)]
struct Places {
    row0: i32,
    width: i32,
}

/// Shades the chunk of columns `i` and rows `j` with `rows` and scatters the lanes of
/// `mask` into the colour rows at `base`. A function, not a closure, so that it is
/// compiled with its caller's instruction set.
///
/// # Safety
///
/// AVX2, AVX-512 F and VL enabled in the caller; each lane of `mask` names a distinct
/// pixel inside the rows.
#[cfg(target_arch = "x86_64")]
#[inline(always)]
#[allow(clippy::too_many_arguments)]
unsafe fn flush<const N: usize, R: ZmmPixels<N>>(
    rows: &R,
    tri: &R::Triangle,
    setup: &Setup<N>,
    i: __m512i,
    j: __m512i,
    mask: u16,
    places: Places,
    base: *mut u32,
) {
    // SAFETY: the caller's instruction sets and places.
    unsafe {
        let c = rows.colors(tri, setup, i, j, mask);
        let at = _mm512_add_epi32(
            _mm512_mullo_epi32(
                _mm512_sub_epi32(j, _mm512_set1_epi32(places.row0)),
                _mm512_set1_epi32(places.width),
            ),
            i,
        );
        _mm512_mask_i32scatter_epi32::<4>(base.cast(), mask, at, c);
    }
}

#[cfg(all(test, target_arch = "x86_64"))]
mod tests {
    use super::*;
    use crate::raster::lanes::{centre_offsets, Simd};
    use crate::raster::masked;
    use crate::raster::packed::tests::{mix, triangle_case, Probe, SENTINEL};
    use proptest::prelude::*;

    impl<const N: usize> ZmmPixels<N> for Probe {
        type Triangle = ();

        unsafe fn triangle(&self, _: &[ScreenVertex<N>; 3]) {}

        unsafe fn colors(&self, _: &(), setup: &Setup<N>, i: __m512i, j: __m512i, _: u16) -> __m512i {
            let (mut ci, mut cj) = ([0i32; 16], [0i32; 16]);
            // SAFETY: the caller's AVX-512 F; the stores and the load are of 16 lanes.
            unsafe {
                _mm512_storeu_si512(ci.as_mut_ptr().cast(), i);
                _mm512_storeu_si512(cj.as_mut_ptr().cast(), j);
                let (dy, x) = (
                    centre_offsets(Simd::PORTABLE, &cj, setup.y0),
                    centre_offsets(Simd::PORTABLE, &ci, setup.x0),
                );
                let c = mix::<N, 16>(std::array::from_fn(|n| {
                    std::array::from_fn(|k| (setup.a0[n] + setup.dady[n] * dy[k]) + setup.dadx[n] * x[k])
                }));
                _mm512_loadu_si512(c.as_ptr().cast())
            }
        }
    }

    type Buffers = (Vec<u32>, Vec<u32>, masked::Written);

    /// The triangle through the masked rows (8 lanes), 16-lane packed chunks and
    /// chunks of two rows, each into fresh buffers: colours, depth bits and what was
    /// written.
    fn both<const DEPTH: bool>(
        v: &[ScreenVertex<3>; 3],
        s: Scissor,
        z: &[f32],
    ) -> (Buffers, Buffers, Buffers) {
        let run = |writer: u8| {
            let (mut color, mut depth) = masked::tests::buffers(s, DEPTH.then_some(z));
            // SAFETY: the caller checked `available`.
            let w = unsafe {
                match writer {
                    0 => masked::fill_triangle::<3, 8, DEPTH, _>(v, &mut color, &mut depth, s, &Probe),
                    1 => fill_triangle::<3, DEPTH, _>(v, &mut color, &mut depth, s, &Probe),
                    _ => fill_paired::<3, DEPTH, _>(v, &mut color, &mut depth, s, &Probe),
                }
            }
            .unwrap();
            (color, depth.iter().map(|d| d.to_bits()).collect(), w)
        };
        (run(0), run(1), run(2))
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(3000))]

        /// Any triangle (slivers, both windings, partly or wholly outside a band of an
        /// odd-sized image, spans longer than a chunk), with and without a depth test
        /// against random depths (ties included): 16-lane packed chunks write the
        /// pixels, colours and depths the masked rows write, bit for bit, and count
        /// them alike.
        #[test]
        fn zmm_chunks_write_what_the_masked_rows_write((v, s, z) in triangle_case()) {
            prop_assume!(available());
            for (rows, packed, paired) in [both::<false>(&v, s, &z), both::<true>(&v, s, &z)] {
                for chunks in [packed, paired] {
                    prop_assert_eq!(&chunks.0, &rows.0);
                    prop_assert_eq!(&chunks.1, &rows.1);
                    prop_assert_eq!(chunks.2, rows.2);
                }
            }
        }

        /// A short color buffer is refused, nothing written.
        #[test]
        fn short_buffers_are_refused(w in 1usize..40, h in 2usize..30) {
            prop_assume!(available());
            let v: [ScreenVertex<3>; 3] = [(0.0, 0.0), (w as f32, 0.0), (0.0, h as f32)].map(|(x, y)| ScreenVertex {
                x,
                y,
                z: 0.5,
                inv_w: 1.0,
                attrs: [0.0; 3],
            });
            let s = Scissor { width: w, row0: 0, row1: h };
            let mut color = vec![SENTINEL; w * h - 1];
            let mut depth = vec![1.0f32; w * h];
            // SAFETY: `available` checked.
            let out = unsafe { fill_triangle::<3, true, _>(&v, &mut color, &mut depth, s, &Probe) };
            prop_assert!(out.is_none());
            // SAFETY: as above.
            let out = unsafe { fill_paired::<3, true, _>(&v, &mut color, &mut depth, s, &Probe) };
            prop_assert!(out.is_none());
            prop_assert!(color.iter().all(|&c| c == SENTINEL));
            prop_assert!(depth.iter().all(|&d| d == 1.0));
        }
    }
}
