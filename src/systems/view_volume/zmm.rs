//! The AVX-512 backend of the view-volume classification ([`super`]): sixteen front
//! faces per step in the registers of AVX-512 F and VL, with the same classes, row
//! ranges and counts as the scalar [`Faces::class`] bit for bit (the proptest below holds
//! it to that on the AVX2 kernel's random meshes). The operations are the AVX2
//! kernel's ([`super::avx2::chunk`]) lane by lane: the same float operations in the same
//! order (no FMA), its blends and `and`s with compare results as mask moves; each
//! step's results are stored by permutations (`store_interleaved`). A step
//! whose face or vertex indices are not all in bounds goes through the AVX2 kernel (and
//! from it the scalar code, which panics like the scalar code), and so does the
//! remainder of fewer than sixteen faces.

use super::{
    avx2, FaceClass, Faces, CLASSES, CUT_FLAG, DEGENERATE, EMPTY, KEEP, KEEP_TINY, OUTSIDE, WALKED_ROWS,
};
use crate::raster::tiny::{self, load_lanes};
use std::arch::x86_64::*;

/// Faces per step.
const LANES: usize = 16;

/// Lanes `0..8` from `lo` and `8..16` from `hi`.
///
/// # Safety
///
/// AVX-512 F.
#[inline(always)]
unsafe fn join(lo: __m256, hi: __m256) -> __m512 {
    unsafe {
        _mm512_castpd_ps(_mm512_insertf64x4::<1>(
            _mm512_castpd256_pd512(_mm256_castps_pd(lo)),
            _mm256_castps_pd(hi),
        ))
    }
}

/// Floats `0..C` of the items of `stride` floats at `p + stride·idx[l]` for sixteen
/// lanes, by [`load_lanes`] on each half (its 16-byte loads, `WIDE` as there).
///
/// # Safety
///
/// AVX2 and AVX-512 F, and every item readable as [`load_lanes`] requires.
#[inline(always)]
unsafe fn load16<const C: usize, const WIDE: bool>(
    p: *const f32,
    stride: usize,
    idx: &[u32; LANES],
) -> [__m512; C] {
    unsafe {
        let (lo, hi) = idx.split_at(8);
        let lo = load_lanes::<C, WIDE>(p, stride, lo.try_into().unwrap_unchecked());
        let hi = load_lanes::<C, WIDE>(p, stride, hi.try_into().unwrap_unchecked());
        let mut out = [_mm512_setzero_ps(); C];
        for c in 0..C {
            out[c] = join(lo[c], hi[c]);
        }
        out
    }
}

/// The vertex indices of the sixteen faces `f16` of the triangles at `tris`, or none
/// when a face index is above `last_tri`; with `inner` (the index of the last but one
/// triangle) the triangles below it are read by 16-byte loads. A function, not a
/// closure: called twice, the closure was left out of line.
///
/// # Safety
///
/// AVX2 and AVX-512 F; `f16` holds 16 faces, `tris` the triangles up to `last_tri`
/// (and `inner` below it).
#[inline(always)]
unsafe fn fetch(
    f16: &[u32],
    tris: *const f32,
    last_tri: __m512i,
    inner: Option<__m512i>,
) -> Option<[__m512i; 3]> {
    const ALL: __mmask16 = 0xFFFF;
    unsafe {
        let f = _mm512_loadu_si512(f16.as_ptr().cast());
        if _mm512_cmple_epu32_mask(f, last_tri) != ALL {
            return None;
        }
        // Every face index is in bounds (above), and with `inner` below it none is the
        // last triangle, so the 16-byte loads read inside `tris`.
        let f16: &[u32; LANES] = f16.try_into().unwrap_unchecked();
        let v = match inner {
            Some(inner) if _mm512_cmple_epu32_mask(f, inner) == ALL => load16::<3, true>(tris, 3, f16),
            _ => load16::<3, false>(tris, 3, f16),
        };
        Some(v.map(|v| _mm512_castps_si512(v)))
    }
}

// `FaceClass` is three `u32`s, class first, with no padding.
const _: () = assert!(std::mem::size_of::<FaceClass>() == 12 && std::mem::offset_of!(FaceClass, rows) == 4);

/// The index vectors of [`store_interleaved`]: for output register `q`, the first
/// permutation takes dword `i = 16q + l` from `a` (index `e`) or `b` (`16 + e`), for
/// entry `e = i / 3` and field `i % 3` (0 or 1; field 2 is left for the second), the
/// second keeps those (`l`) and takes field 2 from `c` (`16 + e`).
const fn interleave(q: usize) -> ([i32; 16], [i32; 16]) {
    let (mut first, mut second) = ([0i32; 16], [0i32; 16]);
    let mut l = 0;
    while l < 16 {
        let i = 16 * q + l;
        let e = (i / 3) as i32;
        first[l] = match i % 3 {
            0 => e,
            1 => 16 + e,
            _ => 0,
        };
        second[l] = if i % 3 == 2 { 16 + e } else { l as i32 };
        l += 1;
    }
    (first, second)
}

/// The 16 entries `(a[l], b[l], c[l])` stored in order at `out` (48 `u32`s): two
/// two-source permutations and one store per 16 dwords, where the lane-by-lane writes
/// had taken byte and dword extracts for each entry.
///
/// # Safety
///
/// AVX-512 F; `out` writable for 48 `u32`s.
#[inline(always)]
unsafe fn store_interleaved(out: *mut u32, [a, b, c]: [__m512i; 3]) {
    const PERMS: [([i32; 16], [i32; 16]); 3] = [interleave(0), interleave(1), interleave(2)];
    unsafe {
        for (q, (first, second)) in PERMS.iter().enumerate() {
            let ab = _mm512_permutex2var_epi32(a, _mm512_loadu_si512(first.as_ptr().cast()), b);
            let abc = _mm512_permutex2var_epi32(ab, _mm512_loadu_si512(second.as_ptr().cast()), c);
            _mm512_storeu_si512(out.add(16 * q).cast(), abc);
        }
    }
}

/// [`Faces::chunk`](super::Faces) with AVX-512, sixteen faces per step, giving the
/// same classes and rows as [`Faces::class`] bit for bit; see [`super::avx2::chunk`]
/// for why each operation gives the scalar number.
///
/// # Safety
///
/// The CPU must support AVX2 and AVX-512 F and VL, and [`avx2::fits`] must hold.
#[target_feature(enable = "avx2,avx512f,avx512vl")]
pub(super) unsafe fn chunk(input: &Faces<'_>, first: usize, out: &mut [FaceClass]) -> ([u64; 8], u32) {
    let faces = &input.faces[first..first + out.len()];
    let tris = input.tris.as_ptr().cast::<f32>();
    let codes = input.outcodes.as_ptr().cast::<i32>();
    let xs = input.screen.as_ptr().cast::<f32>();
    let last_tri = _mm512_set1_epi32((input.tris.len() - 1) as i32);
    // The faces below the last triangle, whose vertex indices may be read 16 bytes wide.
    let wide = input.tris.len() >= 2;
    let inner_tri = _mm512_set1_epi32(input.tris.len().saturating_sub(2) as i32);
    let last_vertex = _mm512_set1_epi32((input.outcodes.len().min(input.screen.len()) - 1) as i32);
    let last_dword = _mm512_set1_epi32((input.outcodes.len() - 4) as i32);
    let byte = _mm512_set1_epi32(0xFF);
    let zero_i = _mm512_setzero_si512();
    let (zero, half, one) = (_mm512_setzero_ps(), _mm512_set1_ps(0.5), _mm512_set1_ps(1.0));
    let infinity = _mm512_set1_ps(f32::INFINITY);
    let pad_scale = _mm512_set1_ps(1e-5);
    let aa_pad = _mm512_set1_ps(input.pad);
    let (w, h) = (
        _mm512_set1_ps(input.width as f32),
        _mm512_set1_ps(input.height as f32),
    );
    let all_rows_end = _mm512_set1_epi32(input.height as i32);
    let exact = input.pad == 0.0;
    let walked_rows = _mm512_set1_ps(WALKED_ROWS as f32);
    let (tiny_rows, tiny_extent) = (
        _mm512_set1_ps(tiny::ROWS as f32),
        _mm512_set1_ps((tiny::COLS - 1) as f32),
    );
    let col_end = _mm512_set1_ps(input.width as f32 + 0.5);
    // `⌈t⌉` (`vrndscaleps` towards +∞, as `vroundps` up).
    let ceil = |t: __m512| _mm512_roundscale_ps::<{ _MM_FROUND_TO_POS_INF | _MM_FROUND_NO_EXC }>(t);
    let column = |x: __m512| {
        ceil(_mm512_sub_ps(
            _mm512_min_ps(_mm512_max_ps(x, zero), col_end),
            half,
        ))
    };
    let lt = |a: __m512, b: __m512| _mm512_cmp_ps_mask::<_CMP_LT_OQ>(a, b);
    let gt = |a: __m512, b: __m512| _mm512_cmp_ps_mask::<_CMP_GT_OQ>(a, b);
    // The AVX2 kernel's `walk_has_span`, its masks as mask registers.
    let walk_has_span = |x: [__m512; 3], y: [__m512; 3], r0: __m512, r1: __m512| -> __mmask16 {
        let cas = |a: (__m512, __m512), b: (__m512, __m512)| {
            let swap = lt(b.1, a.1);
            (
                (
                    _mm512_mask_blend_ps(swap, a.0, b.0),
                    _mm512_mask_blend_ps(swap, a.1, b.1),
                ),
                (
                    _mm512_mask_blend_ps(swap, b.0, a.0),
                    _mm512_mask_blend_ps(swap, b.1, a.1),
                ),
            )
        };
        let (a, b) = cas((x[0], y[0]), (x[1], y[1]));
        let (b, c) = cas(b, (x[2], y[2]));
        let (a, b) = cas(a, b);
        let ((x0, y0), (x1, y1), (x2, y2)) = (a, b, c);
        let (e1x, e1y) = (_mm512_sub_ps(x1, x0), _mm512_sub_ps(y1, y0));
        let (e2x, e2y) = (_mm512_sub_ps(x2, x0), _mm512_sub_ps(y2, y0));
        let area = _mm512_sub_ps(_mm512_mul_ps(e1x, e2y), _mm512_mul_ps(e2x, e1y));
        let abs_area = _mm512_abs_ps(area);
        let proper = gt(abs_area, zero) & lt(abs_area, infinity);
        // `dy > 0 ? dx / dy : 0`.
        let slope = |dx: __m512, dy: __m512| _mm512_maskz_div_ps(gt(dy, zero), dx, dy);
        let s02 = slope(e2x, e2y);
        let s01 = slope(e1x, e1y);
        let s12 = slope(_mm512_sub_ps(x2, x1), _mm512_sub_ps(y2, y1));
        let split = ceil(_mm512_sub_ps(y1, half));
        let right_long = lt(area, zero);
        let mut any: __mmask16 = 0;
        let tallest = _mm512_sub_ps(r1, r0);
        for k in 0..WALKED_ROWS {
            let k = _mm512_set1_ps(k as f32);
            if lt(k, tallest) == 0 {
                break;
            }
            let rows = _mm512_add_ps(r0, k);
            let yc = _mm512_add_ps(rows, half);
            let long = _mm512_add_ps(x0, _mm512_mul_ps(_mm512_sub_ps(yc, y0), s02));
            let upper = _mm512_add_ps(x0, _mm512_mul_ps(_mm512_sub_ps(yc, y0), s01));
            let lower = _mm512_add_ps(x1, _mm512_mul_ps(_mm512_sub_ps(yc, y1), s12));
            let short = _mm512_mask_blend_ps(lt(rows, split), lower, upper);
            let xl = _mm512_mask_blend_ps(right_long, long, short);
            let xr = _mm512_mask_blend_ps(right_long, short, long);
            let first = column(xl);
            // Rows from `r1` on have the empty span `[first, 0)`.
            let last = _mm512_maskz_mov_ps(lt(rows, r1), column(xr));
            any |= lt(first, last);
        }
        proper & any
    };
    let class = |c: u8| _mm512_set1_epi32(i32::from(c));
    // Per class, its count in each lane (the AVX2 kernel's counting, as masked adds).
    let mut counts = [zero_i; CLASSES];
    let lane_one = _mm512_set1_epi32(1);
    let mut hist = [0u64; 8];
    let all: __mmask16 = 0xFFFF;
    let fetch_step = |f16: &[u32]| {
        // SAFETY: AVX2 and AVX-512 F are enabled here; `fetch` checks the indices.
        unsafe { fetch(f16, tris, last_tri, wide.then_some(inner_tri)) }
    };
    let steps = faces.len() / LANES;
    let mut next = faces.get(..LANES).and_then(fetch_step);
    for (k, out16) in out.chunks_exact_mut(LANES).enumerate() {
        let this = next;
        next = faces
            .get(LANES * k + LANES..LANES * k + 2 * LANES)
            .and_then(fetch_step);
        let Some(v) = this.filter(|v| v.iter().all(|&v| _mm512_cmple_epu32_mask(v, last_vertex) == all))
        else {
            // SAFETY: AVX2 is enabled here and `fits` holds.
            let (h, _) = unsafe { avx2::chunk(input, first + LANES * k, out16) };
            hist.iter_mut().zip(h).for_each(|(a, b)| *a += b);
            continue;
        };
        // The outcode of vertex `v` from the dword at byte `d = min(v, len − 4)`.
        let code = |v: __m512i| {
            let d = _mm512_min_epu32(v, last_dword);
            let shift = _mm512_slli_epi32::<3>(_mm512_sub_epi32(v, d));
            // SAFETY: bytes `d..d + 4` are inside `outcodes` (`v < len`, `len ≥ 4`).
            let dword = unsafe { _mm512_i32gather_epi32::<1>(d, codes.cast()) };
            _mm512_and_si512(_mm512_srlv_epi32(dword, shift), byte)
        };
        let c = if input.clips { v.map(code) } else { [zero_i; 3] };
        let none_all = _mm512_cmpeq_epi32_mask(_mm512_and_si512(_mm512_and_si512(c[0], c[1]), c[2]), zero_i);
        let none_any = _mm512_cmpeq_epi32_mask(_mm512_or_si512(_mm512_or_si512(c[0], c[1]), c[2]), zero_i);
        // SAFETY: every vertex index is below `screen.len()` (above).
        let (x, y) = unsafe {
            let mut x = [zero; 3];
            let mut y = [zero; 3];
            for j in 0..3 {
                let mut at = [0u32; LANES];
                _mm512_storeu_si512(at.as_mut_ptr().cast(), v[j]);
                [x[j], y[j]] = load16::<2, false>(xs, 4, &at);
            }
            (x, y)
        };
        let (ax, ay) = (_mm512_sub_ps(x[1], x[0]), _mm512_sub_ps(y[1], y[0]));
        let (bx, by) = (_mm512_sub_ps(x[2], x[0]), _mm512_sub_ps(y[2], y[0]));
        let area = _mm512_sub_ps(_mm512_mul_ps(ax, by), _mm512_mul_ps(ay, bx));
        let abs_area = _mm512_abs_ps(area);
        let proper = gt(abs_area, zero) & lt(abs_area, infinity);
        let min3 = |p: [__m512; 3]| _mm512_min_ps(p[2], _mm512_min_ps(p[1], p[0]));
        let max3 = |p: [__m512; 3]| _mm512_max_ps(p[2], _mm512_max_ps(p[1], p[0]));
        let (lo_x, hi_x, lo_y, hi_y) = (
            _mm512_sub_ps(min3(x), aa_pad),
            _mm512_add_ps(max3(x), aa_pad),
            _mm512_sub_ps(min3(y), aa_pad),
            _mm512_add_ps(max3(y), aa_pad),
        );
        let centre =
            |t: __m512, n: __m512| _mm512_min_ps(_mm512_max_ps(ceil(_mm512_sub_ps(t, half)), zero), n);
        let r0 = centre(lo_y, h);
        let r1 = _mm512_max_ps(centre(hi_y, h), r0);
        let m = _mm512_max_ps(_mm512_abs_ps(lo_x), _mm512_abs_ps(hi_x));
        let pad = _mm512_mul_ps(pad_scale, _mm512_add_ps(one, m));
        let col0 = centre(_mm512_sub_ps(lo_x, pad), w);
        let col1 = centre(_mm512_add_ps(hi_x, pad), w);
        let covers = gt(r1, r0) & lt(col0, col1);
        // KEEP is 0: EMPTY where no centre is covered.
        let geometric = _mm512_maskz_mov_epi32(!covers, class(EMPTY));
        let geometric = _mm512_mask_blend_epi32(proper, class(DEGENERATE), geometric);
        let cls = _mm512_mask_blend_epi32(none_any, class(CUT_FLAG), geometric);
        let mut cls = _mm512_mask_blend_epi32(none_all, class(OUTSIDE), cls);
        if exact {
            let small = _mm512_cmp_ps_mask::<_CMP_LE_OQ>(_mm512_sub_ps(r1, r0), walked_rows);
            let candidates = _mm512_cmpeq_epi32_mask(cls, class(KEEP)) & small;
            if candidates != 0 {
                let spans = walk_has_span(x, y, r0, r1);
                cls = _mm512_mask_mov_epi32(cls, candidates & !spans, class(EMPTY));
            }
        }
        let keep = _mm512_cmpeq_epi32_mask(cls, class(KEEP));
        let rows0 = _mm512_maskz_cvttps_epi32(keep, r0);
        let rows1 = _mm512_mask_cvttps_epi32(all_rows_end, keep, r1);
        let fits = _mm512_cmp_ps_mask::<_CMP_LE_OQ>(_mm512_sub_ps(r1, r0), tiny_rows)
            & lt(_mm512_sub_ps(max3(x), min3(x)), tiny_extent);
        let cls = _mm512_mask_mov_epi32(cls, keep & fits, class(KEEP_TINY));
        for (n, count) in counts.iter_mut().enumerate() {
            *count = _mm512_mask_add_epi32(
                *count,
                _mm512_cmpeq_epi32_mask(cls, class(n as u8)),
                *count,
                lane_one,
            );
        }
        // SAFETY: `out16` is 16 `FaceClass`es, 48 writable `u32`s (`repr(C)`, no padding).
        unsafe { store_interleaved(out16.as_mut_ptr().cast(), [cls, rows0, rows1]) };
    }
    for (n, count) in counts.iter().enumerate() {
        hist[n] += u64::from(_mm512_reduce_add_epi32(*count) as u32);
    }
    let rest = LANES * steps;
    // SAFETY: AVX2 is enabled here and `fits` holds.
    let (h, _) = unsafe { avx2::chunk(input, first + rest, &mut out[rest..]) };
    hist.iter_mut().zip(h).for_each(|(a, b)| *a += b);
    // Kept: the classes KEEP, KEEP_TINY and CUT_FLAG.
    let kept = hist[usize::from(KEEP)] + hist[usize::from(KEEP_TINY)] + hist[usize::from(CUT_FLAG)];
    (hist, kept as u32)
}

#[cfg(test)]
mod tests {
    use super::super::avx2::tests::mesh;
    use super::*;
    use crate::raster::masked;
    use proptest::prelude::*;

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(4000))]

        /// The AVX-512 kernel gives exactly the scalar classes, row ranges, histogram
        /// and kept count, for any count of faces from any first face, with one sample
        /// per pixel and with more, with outcodes and without.
        #[test]
        fn zmm_kernel_equals_the_scalar_classification(
            (width, height, outcodes, screen, tris, faces, first) in mesh(),
            samples in any::<bool>(),
        ) {
            // (Without AVX-512 there is nothing to test; an assumption would reject
            // every case, which proptest reports as a failure.)
            if !masked::avx512() {
                return Ok(());
            }
            let first = first.min(faces.len());
            let pad = if samples { 0.5 } else { 0.0 };
            for outcodes in [outcodes.clone(), vec![0; outcodes.len()]] {
                let clips = super::super::any_outcode(&outcodes);
                let input = Faces { faces: &faces, tris: &tris, outcodes: &outcodes, screen: &screen, width, height, pad, clips };
                prop_assume!(avx2::fits(&input));
                let n = faces.len() - first;
                let mut want = vec![FaceClass { class: 9, rows: [7, 7] }; n];
                let want_counts = input.chunk_scalar(first, &mut want);
                let mut got = vec![FaceClass { class: 9, rows: [7, 7] }; n];
                // SAFETY: AVX2 and AVX-512 F and VL are available, and the arrays fit.
                let got_counts = unsafe { chunk(&input, first, &mut got) };
                for (k, (g, w)) in got.iter().zip(&want).enumerate() {
                    prop_assert_eq!(g, w, "face {} (clips {})", first + k, clips);
                }
                prop_assert_eq!(got_counts, want_counts);
            }
        }
    }
}
