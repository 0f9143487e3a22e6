//! The AVX2 backend of the view-volume classification ([`super`]): eight front faces
//! per step, with the same classes, row ranges and counts as the scalar
//! [`Faces::class`] bit for bit (the proptest below holds it to that on random meshes:
//! slivers, ties of `⌈x − ½⌉`, huge and non-finite coordinates, stale screen positions
//! behind set outcodes). Chosen at run time by [`Faces::chunk`](super::Faces) when the
//! CPU has AVX2 ([`crate::raster::masked::available`], the masked row writers' check)
//! and [`fits`] holds; the scalar code is the fallback and the specification.
//!
//! Design: the vertex indices and screen positions read by 16-byte loads and
//! transposes ([`load_lanes`]; gathers where a face index is out of bounds, and for
//! the one-byte outcodes), the triangles of the next step fetched before this step's
//! work (which would wait on them otherwise), the same float operations as the scalar
//! code in the same order. The loads in place of the gathers (AMD Zen 4 VM, one
//! thread, 15 alternating rounds, per-round ratios): the 512x256 sphere at 640x480
//! 0.951 the time, the Phong field of `lod_field_moving.toml` 0.946. The outcodes by
//! eight byte loads and inserts instead of their dword gather: no clear change (the
//! sphere 0.976 and 1.018 the time in two sets of rounds, the bunny 0.931), not kept. One
//! face at a time the classification was the largest serial cost of a fine mesh: with
//! this kernel the 512x256 sphere at 640x480 went from 11.4 to 9.7 ms a frame (15 %,
//! one thread), the 128x64 sphere at 1080p from 1.97 to 1.87 ms (328541a).
//!
//! With one sample per pixel the kept faces of at most [`WALKED_ROWS`] rows are walked
//! too (`Faces::walk_has_span`): sorted by y with three compare-and-swaps, the edge
//! slopes divided, the crossings and columns of each row up to the tallest lane's last
//! computed as `raster::scan`'s `begin` and `Walk::spans` compute them, and the faces
//! whose walk yields no span made EMPTY (see the parent module for the figures).

use super::{FaceClass, Faces, CLASSES, CUT_FLAG, DEGENERATE, EMPTY, KEEP, KEEP_TINY, OUTSIDE, WALKED_ROWS};
use crate::raster::tiny::{self, load_lanes};

/// Whether [`chunk`] can take these arrays: its gathers take signed 32-bit offsets
/// (`3·triangle + 2` into the triangles where a face index is out of bounds, `vertex`
/// into the outcodes; the vertex indices are compared as 32-bit lanes, hence the bound
/// on the screen positions), it reads an outcode as the dword that holds it within the
/// array (at least 4 of them), and the image size must be exact in f32.
pub(super) fn fits(input: &Faces<'_>) -> bool {
    let (t, o, s) = (input.tris.len(), input.outcodes.len(), input.screen.len());
    (1..=i32::MAX as usize / 3).contains(&t)
        && (4..=i32::MAX as usize).contains(&o)
        && (4..=1 << 30).contains(&s)
        && input.width <= 1 << 24
        && input.height <= 1 << 24
}

/// [`Faces::chunk`](super::Faces) with AVX2, eight faces per step (the remainder one at a time),
/// giving the same classes and rows as [`Faces::class`] bit for bit. The vertex
/// indices and screen positions are loaded ([`load_lanes`]) and the outcodes
/// gathered, each index checked before it is used (a step with a bad one goes through [`Faces::class`], which panics
/// like the scalar code); the outcodes stay one byte per vertex. The same float
/// operations as the scalar code, in the
/// same order (no FMA), so the area and the extremes are the same numbers:
/// `min_by_compare(a, b)` is `vminps(b, a)` (`b < a ? b : a`, NaN included), and
/// for finite `x` the scalar `first_centre_branch_free(x)` (`⌈x − ½⌉` saturated to
/// i64) clamped to `[0, n]` equals `⌈x − ½⌉` (`vroundps` up) clamped to `[0, n]` in
/// f32, as the clamp is monotonic and `n ≤ 2²⁴` is exact. A face whose area is
/// finite and non-zero has finite vertices (an infinite or NaN coordinate makes
/// the area infinite or NaN), and the rows of the others are not used.
///
/// # Safety
///
/// The CPU must support AVX2, and [`fits`] must hold.
#[target_feature(enable = "avx2")]
pub(super) unsafe fn chunk(input: &Faces<'_>, first: usize, out: &mut [FaceClass]) -> ([u64; 8], u32) {
    use std::arch::x86_64::*;
    let faces = &input.faces[first..first + out.len()];
    let tris = input.tris.as_ptr().cast::<i32>();
    let codes = input.outcodes.as_ptr().cast::<i32>();
    let xs = input.screen.as_ptr().cast::<f32>();
    let last_tri = _mm256_set1_epi32((input.tris.len() - 1) as i32);
    // The faces below the last triangle, whose vertex indices may be read 16 bytes
    // wide (with one triangle, none: `inner_tri` is unused).
    let wide = input.tris.len() >= 2;
    let inner_tri = _mm256_set1_epi32(input.tris.len().saturating_sub(2) as i32);
    let last_vertex = _mm256_set1_epi32((input.outcodes.len().min(input.screen.len()) - 1) as i32);
    let last_dword = _mm256_set1_epi32((input.outcodes.len() - 4) as i32);
    let byte = _mm256_set1_epi32(0xFF);
    let zero_i = _mm256_setzero_si256();
    let (zero, half, one) = (_mm256_setzero_ps(), _mm256_set1_ps(0.5), _mm256_set1_ps(1.0));
    let magnitude = _mm256_castsi256_ps(_mm256_set1_epi32(i32::MAX));
    let infinity = _mm256_set1_ps(f32::INFINITY);
    let pad_scale = _mm256_set1_ps(1e-5);
    // The extent padding of `Faces::pad` (0 with one sample: `x ∓ 0` is `x`).
    let aa_pad = _mm256_set1_ps(input.pad);
    let (w, h) = (
        _mm256_set1_ps(input.width as f32),
        _mm256_set1_ps(input.height as f32),
    );
    let all_rows_end = _mm256_set1_epi32(input.height as i32);
    // `Faces::class`'s walk of the small kept faces, with one sample per pixel.
    let exact = input.pad == 0.0;
    let walked_rows = _mm256_set1_ps(WALKED_ROWS as f32);
    let (tiny_rows, tiny_extent) = (
        _mm256_set1_ps(tiny::ROWS as f32),
        _mm256_set1_ps((tiny::COLS - 1) as f32),
    );
    let col_end = _mm256_set1_ps(input.width as f32 + 0.5);
    // `column::<true>` of the walk (`raster::scan`): `⌈clamp(x, 0, width + ½) − ½⌉`,
    // the clamp by compares (`v > 0 ? v : 0`, then `v < hi ? v : hi`).
    let column = |x: __m256| {
        _mm256_ceil_ps(_mm256_sub_ps(
            _mm256_min_ps(_mm256_max_ps(x, zero), col_end),
            half,
        ))
    };
    // The lanes whose walk (`begin_triangle`, then the spans of the rows
    // `r0..r0 + WALKED_ROWS`, those from `r1` on empty) yields a span: the same
    // float operations as `scan::begin` and `Walk::spans`, in the same order.
    let walk_has_span = |x: [__m256; 3], y: [__m256; 3], r0: __m256, r1: __m256| {
        // `sort_by_y`: three compare-and-swaps (`b.y < a.y` swaps; ties keep order).
        let cas = |a: (__m256, __m256), b: (__m256, __m256)| {
            let swap = _mm256_cmp_ps::<_CMP_LT_OQ>(b.1, a.1);
            (
                (_mm256_blendv_ps(a.0, b.0, swap), _mm256_blendv_ps(a.1, b.1, swap)),
                (_mm256_blendv_ps(b.0, a.0, swap), _mm256_blendv_ps(b.1, a.1, swap)),
            )
        };
        let (a, b) = cas((x[0], y[0]), (x[1], y[1]));
        let (b, c) = cas(b, (x[2], y[2]));
        let (a, b) = cas(a, b);
        let ((x0, y0), (x1, y1), (x2, y2)) = (a, b, c);
        let (e1x, e1y) = (_mm256_sub_ps(x1, x0), _mm256_sub_ps(y1, y0));
        let (e2x, e2y) = (_mm256_sub_ps(x2, x0), _mm256_sub_ps(y2, y0));
        let area = _mm256_sub_ps(_mm256_mul_ps(e1x, e2y), _mm256_mul_ps(e2x, e1y));
        let abs_area = _mm256_and_ps(area, magnitude);
        let proper = _mm256_and_ps(
            _mm256_cmp_ps::<_CMP_GT_OQ>(abs_area, zero),
            _mm256_cmp_ps::<_CMP_LT_OQ>(abs_area, infinity),
        );
        // `dy > 0 ? dx / dy : 0`.
        let slope = |dx: __m256, dy: __m256| {
            _mm256_and_ps(_mm256_div_ps(dx, dy), _mm256_cmp_ps::<_CMP_GT_OQ>(dy, zero))
        };
        let s02 = slope(e2x, e2y);
        let s01 = slope(e1x, e1y);
        let s12 = slope(_mm256_sub_ps(x2, x1), _mm256_sub_ps(y2, y1));
        // `centre_at(y1)`: the first row of the lower edge.
        let split = _mm256_ceil_ps(_mm256_sub_ps(y1, half));
        let right_long = _mm256_cmp_ps::<_CMP_LT_OQ>(area, zero);
        let mut any = _mm256_setzero_ps();
        // Rows past every lane's last add nothing: the loop stops at the tallest face.
        let tallest = _mm256_sub_ps(r1, r0);
        for k in 0..WALKED_ROWS {
            let k = _mm256_set1_ps(k as f32);
            if _mm256_movemask_ps(_mm256_cmp_ps::<_CMP_LT_OQ>(k, tallest)) == 0 {
                break;
            }
            let rows = _mm256_add_ps(r0, k);
            let yc = _mm256_add_ps(rows, half);
            let long = _mm256_add_ps(x0, _mm256_mul_ps(_mm256_sub_ps(yc, y0), s02));
            let upper = _mm256_add_ps(x0, _mm256_mul_ps(_mm256_sub_ps(yc, y0), s01));
            let lower = _mm256_add_ps(x1, _mm256_mul_ps(_mm256_sub_ps(yc, y1), s12));
            let short = _mm256_blendv_ps(lower, upper, _mm256_cmp_ps::<_CMP_LT_OQ>(rows, split));
            let xl = _mm256_blendv_ps(long, short, right_long);
            let xr = _mm256_blendv_ps(short, long, right_long);
            let first = column(xl);
            // Rows from `r1` on have the empty span `[first, 0)`.
            let last = _mm256_and_ps(column(xr), _mm256_cmp_ps::<_CMP_LT_OQ>(rows, r1));
            any = _mm256_or_ps(any, _mm256_cmp_ps::<_CMP_LT_OQ>(first, last));
        }
        _mm256_and_ps(proper, any)
    };
    let class = |c: u8| _mm256_set1_epi32(i32::from(c));
    let mut counts = [_mm256_setzero_si256(); CLASSES];
    let mut extra = [0u64; 8];
    // Unsigned `v ≤ last` ⇔ `max(v, last) = last`.
    let within = |v: __m256i, last: __m256i| _mm256_cmpeq_epi32(_mm256_max_epu32(v, last), last);
    // The vertex indices of eight faces (`f8`; none past the end), with the lanes
    // whose triangle index is in bounds (the others are not read, and are 0).
    let fetch = |f8: Option<&[u32]>| {
        let Some(f8) = f8 else {
            return ([zero_i; 3], zero_i);
        };
        // SAFETY: `f8` is 8 readable `u32`.
        let f = unsafe { _mm256_loadu_si256(f8.as_ptr().cast()) };
        let ok = within(f, last_tri);
        let f3 = _mm256_add_epi32(_mm256_add_epi32(f, f), f);
        // SAFETY: `3f + j` (`j < 3`) is inside `tris` in the lanes where `f <
        // tris.len()` (the others are not read), and fits in an i32 (`fits`).
        let v: [__m256i; 3] = unsafe {
            if _mm256_movemask_epi8(ok) == -1 {
                // Every lane in bounds: loads, not gathers (see `load_lanes`).
                let f8: &[u32; 8] = f8.try_into().unwrap_unchecked();
                if wide && _mm256_movemask_epi8(within(f, inner_tri)) == -1 {
                    // None is the last triangle: 16-byte loads read inside `tris`.
                    load_lanes::<3, true>(tris.cast(), 3, f8).map(|v| _mm256_castps_si256(v))
                } else {
                    load_lanes::<3, false>(tris.cast(), 3, f8).map(|v| _mm256_castps_si256(v))
                }
            } else {
                [
                    _mm256_mask_i32gather_epi32::<4>(zero_i, tris, f3, ok),
                    _mm256_mask_i32gather_epi32::<4>(zero_i, tris.add(1), f3, ok),
                    _mm256_mask_i32gather_epi32::<4>(zero_i, tris.add(2), f3, ok),
                ]
            }
        };
        (v, ok)
    };
    let steps = faces.len() / 8;
    // The triangles of the next step are gathered before this step's work, which
    // waits on them otherwise.
    let mut next = fetch(faces.get(..8));
    for (k, out8) in out.chunks_exact_mut(8).enumerate() {
        let (v, ok) = next;
        next = fetch(faces.get(8 * k + 8..8 * k + 16));
        let ok = _mm256_and_si256(
            ok,
            _mm256_and_si256(
                within(v[0], last_vertex),
                _mm256_and_si256(within(v[1], last_vertex), within(v[2], last_vertex)),
            ),
        );
        if _mm256_movemask_epi8(ok) != -1 {
            let (hist, _) = input.chunk_scalar(first + 8 * k, out8);
            extra.iter_mut().zip(hist).for_each(|(a, b)| *a += b);
            continue;
        }
        // The outcode of vertex `v` from the dword at byte `d = min(v, len − 4)`,
        // inside the array: byte `v − d` of it.
        let code = |v: __m256i| {
            let d = _mm256_min_epu32(v, last_dword);
            let shift = _mm256_slli_epi32::<3>(_mm256_sub_epi32(v, d));
            // SAFETY: bytes `d..d + 4` are inside `outcodes` (`v < len`, `len ≥ 4`).
            let dword = unsafe { _mm256_i32gather_epi32::<1>(codes, d) };
            _mm256_and_si256(_mm256_srlv_epi32(dword, shift), byte)
        };
        // Every outcode is 0 where none of the array's is (`Faces::clips`).
        let c = if input.clips { v.map(code) } else { [zero_i; 3] };
        let none_all = _mm256_cmpeq_epi32(_mm256_and_si256(_mm256_and_si256(c[0], c[1]), c[2]), zero_i);
        let none_any = _mm256_cmpeq_epi32(_mm256_or_si256(_mm256_or_si256(c[0], c[1]), c[2]), zero_i);
        // SAFETY: every `v < screen.len()` (`ok`): vertex `v`'s `[x, y, z, 1/w]` is
        // inside `screen`.
        let (x, y) = unsafe {
            let mut x = [zero; 3];
            let mut y = [zero; 3];
            for j in 0..3 {
                let mut at = [0u32; 8];
                _mm256_storeu_si256(at.as_mut_ptr().cast(), v[j]);
                [x[j], y[j]] = load_lanes::<2, false>(xs, 4, &at);
            }
            (x, y)
        };
        // `(p₁ − p₀) ⊥· (p₂ − p₀) = a.x·b.y − a.y·b.x`, multiplied then subtracted.
        let (ax, ay) = (_mm256_sub_ps(x[1], x[0]), _mm256_sub_ps(y[1], y[0]));
        let (bx, by) = (_mm256_sub_ps(x[2], x[0]), _mm256_sub_ps(y[2], y[0]));
        let area = _mm256_sub_ps(_mm256_mul_ps(ax, by), _mm256_mul_ps(ay, bx));
        let abs_area = _mm256_and_ps(area, magnitude);
        let proper = _mm256_and_ps(
            _mm256_cmp_ps::<_CMP_GT_OQ>(abs_area, zero),
            _mm256_cmp_ps::<_CMP_LT_OQ>(abs_area, infinity),
        );
        // `min(min(a, b), c)` by compare: `vminps(c, vminps(b, a))`.
        let min3 = |p: [__m256; 3]| _mm256_min_ps(p[2], _mm256_min_ps(p[1], p[0]));
        let max3 = |p: [__m256; 3]| _mm256_max_ps(p[2], _mm256_max_ps(p[1], p[0]));
        let (lo_x, hi_x, lo_y, hi_y) = (
            _mm256_sub_ps(min3(x), aa_pad),
            _mm256_add_ps(max3(x), aa_pad),
            _mm256_sub_ps(min3(y), aa_pad),
            _mm256_add_ps(max3(y), aa_pad),
        );
        // `⌈t − ½⌉` clamped to `[0, n]`.
        let centre = |t: __m256, n: __m256| {
            _mm256_min_ps(_mm256_max_ps(_mm256_ceil_ps(_mm256_sub_ps(t, half)), zero), n)
        };
        let r0 = centre(lo_y, h);
        let r1 = _mm256_max_ps(centre(hi_y, h), r0);
        // `has_column_centre`: the extent padded by `10⁻⁵·(1 + max(|x₀|, |x₁|))`.
        let m = _mm256_max_ps(_mm256_and_ps(lo_x, magnitude), _mm256_and_ps(hi_x, magnitude));
        let pad = _mm256_mul_ps(pad_scale, _mm256_add_ps(one, m));
        let col0 = centre(_mm256_sub_ps(lo_x, pad), w);
        let col1 = centre(_mm256_add_ps(hi_x, pad), w);
        let covers = _mm256_and_ps(
            _mm256_cmp_ps::<_CMP_GT_OQ>(r1, r0),
            _mm256_cmp_ps::<_CMP_LT_OQ>(col0, col1),
        );
        // KEEP is 0: EMPTY where no centre is covered.
        let geometric = _mm256_andnot_si256(_mm256_castps_si256(covers), class(EMPTY));
        let geometric = _mm256_blendv_epi8(class(DEGENERATE), geometric, _mm256_castps_si256(proper));
        let cls = _mm256_blendv_epi8(class(CUT_FLAG), geometric, none_any);
        let mut cls = _mm256_blendv_epi8(class(OUTSIDE), cls, none_all);
        if exact {
            // The kept faces of at most `WALKED_ROWS` rows whose walk yields no span
            // become EMPTY (`Faces::walk_has_span`).
            let small = _mm256_cmp_ps::<_CMP_LE_OQ>(_mm256_sub_ps(r1, r0), walked_rows);
            let candidates = _mm256_and_si256(_mm256_cmpeq_epi32(cls, zero_i), _mm256_castps_si256(small));
            if _mm256_movemask_epi8(candidates) != 0 {
                let spans = walk_has_span(x, y, r0, r1);
                let drop = _mm256_andnot_si256(_mm256_castps_si256(spans), candidates);
                cls = _mm256_blendv_epi8(cls, class(EMPTY), drop);
            }
        }
        let keep = _mm256_cmpeq_epi32(cls, zero_i);
        let rows0 = _mm256_and_si256(_mm256_cvttps_epi32(r0), keep);
        let rows1 = _mm256_blendv_epi8(all_rows_end, _mm256_cvttps_epi32(r1), keep);
        // `tiny::fits`: at most `tiny::ROWS` rows and an x extent under `COLS − 1`
        // (the kept faces' coordinates are finite, so any order of the extremes
        // gives the same extent).
        let fits = _mm256_and_ps(
            _mm256_cmp_ps::<_CMP_LE_OQ>(_mm256_sub_ps(r1, r0), tiny_rows),
            _mm256_cmp_ps::<_CMP_LT_OQ>(_mm256_sub_ps(max3(x), min3(x)), tiny_extent),
        );
        let cls = _mm256_blendv_epi8(
            cls,
            class(KEEP_TINY),
            _mm256_and_si256(keep, _mm256_castps_si256(fits)),
        );
        for (n, count) in counts.iter_mut().enumerate() {
            *count = _mm256_sub_epi32(*count, _mm256_cmpeq_epi32(cls, class(n as u8)));
        }
        let (mut c8, mut a8, mut b8) = ([0u32; 8], [0u32; 8], [0u32; 8]);
        // SAFETY: each array is 32 writable bytes.
        unsafe {
            _mm256_storeu_si256(c8.as_mut_ptr().cast(), cls);
            _mm256_storeu_si256(a8.as_mut_ptr().cast(), rows0);
            _mm256_storeu_si256(b8.as_mut_ptr().cast(), rows1);
        }
        for (i, o) in out8.iter_mut().enumerate() {
            *o = FaceClass {
                class: c8[i],
                rows: [a8[i], b8[i]],
            };
        }
    }
    let mut hist = extra;
    for (n, count) in counts.iter().enumerate() {
        let mut lanes = [0u32; 8];
        // SAFETY: `lanes` is 32 writable bytes.
        unsafe { _mm256_storeu_si256(lanes.as_mut_ptr().cast(), *count) };
        hist[n] += lanes.iter().map(|&l| u64::from(l)).sum::<u64>();
    }
    let rest = 8 * steps;
    let (hist_rest, _) = input.chunk_scalar(first + rest, &mut out[rest..]);
    hist.iter_mut().zip(hist_rest).for_each(|(a, b)| *a += b);
    // Kept: the classes KEEP, KEEP_TINY and CUT_FLAG.
    let kept = hist[usize::from(KEEP)] + hist[usize::from(KEEP_TINY)] + hist[usize::from(CUT_FLAG)];
    (hist, kept as u32)
}

#[cfg(test)]
pub(super) mod tests {
    use super::*;
    use crate::raster::masked;
    use crate::raster::test_floats::float_in;
    use proptest::prelude::*;

    /// Image width and height, outcodes, screen positions, triangles, front faces and
    /// the first face to classify.
    pub(in crate::systems::view_volume) type Case = (
        usize,
        usize,
        Vec<u8>,
        Vec<[f32; 4]>,
        Vec<[u32; 3]>,
        Vec<u32>,
        usize,
    );

    /// A screen coordinate: anywhere around an image of size `n` (off-screen too), on
    /// a quarter-pixel grid (centres, edges and ties of `⌈x − ½⌉`), a few ulp from a
    /// centre, huge, or not finite.
    fn coordinate(n: usize) -> impl Strategy<Value = f32> {
        let n = n as f32;
        prop_oneof![
            4 => float_in(-3.0 * n, 4.0 * n),
            4 => (-40i32..(4 * n as i32 + 40)).prop_map(|q| q as f32 * 0.25),
            2 => ((-8i32..(n as i32 + 8)), -3i32..=3).prop_map(|(i, ulp)| {
                let c = i as f32 + 0.5;
                f32::from_bits(c.to_bits().wrapping_add_signed(ulp))
            }),
            1 => prop::sample::select(vec![
                0.0, -0.0, 0.5, -0.5, n, n - 0.5, n + 0.5, 1e-40, -1e-40, 1e7, -1e7, 3e9, -3e9,
                1e30, -1e30, f32::MAX, f32::MIN, f32::INFINITY, f32::NEG_INFINITY, f32::NAN,
            ]),
        ]
    }

    /// Vertices with outcodes and screen positions (stale garbage where the outcode is
    /// set, as for the renderer), triangles over them (repeated vertices, both windings,
    /// slivers from nearly collinear points), and front faces over the triangles.
    pub(in crate::systems::view_volume) fn mesh() -> impl Strategy<Value = Case> {
        prop_oneof![3 => (1usize..120, 1usize..90), 1 => Just((1920usize, 1080usize))]
            .prop_flat_map(|(w, h)| {
                let vertex = (
                    coordinate(w),
                    coordinate(h),
                    prop_oneof![3 => Just(0u8), 1 => 0u8..64],
                );
                (
                    Just(w),
                    Just(h),
                    prop::collection::vec(vertex, 4..40),
                    any::<u64>(),
                )
            })
            .prop_flat_map(|(w, h, base, seed)| {
                // Slivers: points near the midpoint of two others.
                let mut verts = base.clone();
                let mut r = seed;
                let mut next = move |m: usize| {
                    r = r
                        .wrapping_mul(6364136223846793005)
                        .wrapping_add(1442695040888963407);
                    ((r >> 33) as usize) % m
                };
                for _ in 0..base.len() / 2 {
                    let (a, b) = (base[next(base.len())], base[next(base.len())]);
                    let ulp = next(7) as i32 - 3;
                    let y = 0.5 * (a.1 + b.1);
                    verts.push((
                        0.5 * (a.0 + b.0),
                        f32::from_bits(y.to_bits().wrapping_add_signed(ulp)),
                        0,
                    ));
                }
                let nv = verts.len() as u32;
                let tri = prop_oneof![
                    4 => [0..nv, 0..nv, 0..nv],
                    1 => (0..nv, 0..nv).prop_map(|(a, b)| [a, b, a]),
                ];
                (Just(w), Just(h), Just(verts), prop::collection::vec(tri, 1..40))
            })
            .prop_flat_map(|(w, h, verts, mut tris)| {
                // Both windings of every triangle.
                let reversed: Vec<[u32; 3]> = tris.iter().map(|&[a, b, c]| [a, c, b]).collect();
                tris.extend(reversed);
                let nt = tris.len() as u32;
                let outcodes = verts.iter().map(|v| v.2).collect::<Vec<_>>();
                let screen = verts.iter().map(|v| [v.0, v.1, 0.5, 1.0]).collect::<Vec<_>>();
                (
                    Just(w),
                    Just(h),
                    Just(outcodes),
                    Just(screen),
                    Just(tris),
                    prop::collection::vec(0..nt, 0..75),
                    0usize..20,
                )
            })
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(4000))]

        /// The AVX2 kernel gives exactly the scalar classes, row ranges, histogram and
        /// kept count, for any count of faces (not only multiples of 8) from any first
        /// face, with one sample per pixel and with more (the extent padded).
        #[test]
        fn avx2_kernel_equals_the_scalar_classification(
            (width, height, outcodes, screen, tris, faces, first) in mesh(),
            samples in any::<bool>(),
        ) {
            prop_assume!(masked::available());
            let first = first.min(faces.len());
            // Padded for samples or not.
            let pad = if samples { 0.5 } else { 0.0 };
            // The case's outcodes, and none set (the kernel then reads none).
            for outcodes in [outcodes.clone(), vec![0; outcodes.len()]] {
                let clips = super::super::any_outcode(&outcodes);
                let input = Faces { faces: &faces, tris: &tris, outcodes: &outcodes, screen: &screen, width, height, pad, clips };
                prop_assume!(fits(&input));
                let n = faces.len() - first;
                let mut want = vec![FaceClass { class: 9, rows: [7, 7] }; n];
                let want_counts = input.chunk_scalar(first, &mut want);
                let mut got = vec![FaceClass { class: 9, rows: [7, 7] }; n];
                // SAFETY: AVX2 is available, and the arrays fit (assumed above).
                let got_counts = unsafe { chunk(&input, first, &mut got) };
                for (k, (g, w)) in got.iter().zip(&want).enumerate() {
                    let [a, b, c] = tris[faces[first + k] as usize];
                    prop_assert_eq!(g, w, "face {} (clips {}): {:?} {:?} {:?}", first + k, clips,
                        (outcodes[a as usize], screen[a as usize]),
                        (outcodes[b as usize], screen[b as usize]),
                        (outcodes[c as usize], screen[c as usize]));
                }
                prop_assert_eq!(got_counts, want_counts);
            }
        }
    }
}
