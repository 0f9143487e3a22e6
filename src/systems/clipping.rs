//! The view-volume system: front faces against the view volume, once per frame.

use super::{classify_chunks, gather, tally, FrameContext, FrameStats, RenderCache, CUT};
use crate::components::MeshRef;
use crate::raster::masked;
use crate::raster::span::{max_by_compare, min_by_compare};
use crate::raster::{has_column_centre, row_range};
use glam::Vec2;
use hecs::World;

// Classes of a front face, as the clipping system finds them.
const KEEP: u8 = 0;
const CUT_FLAG: u8 = 1;
const OUTSIDE: u8 = 2;
const DEGENERATE: u8 = 3;
const EMPTY: u8 = 4;

/// For every visible entity, drops from [`RenderCache::faces`] the front faces that cannot
/// draw: entirely outside one plane of the view volume (near, far or the guard band),
/// of zero area on screen, or covering no pixel centre; counts them, and flags with [`CUT`] the faces that the
/// fill will have to clip. Works from the per-vertex outcodes of the vertex system. Done once here rather than in each band of the fill, so the bands
/// only scan and the counts are exact at any thread count.
pub fn run(world: &mut World, ctx: &FrameContext, stats: &mut FrameStats) {
    let (width, height) = (ctx.width as usize, ctx.height as usize);
    for (mesh, prep) in world.query_mut::<(&MeshRef, &mut RenderCache)>() {
        if !prep.visible || prep.reuse {
            continue;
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
        // Classify in parallel (pure per face), then compact, in parallel too.
        face_class.resize(faces.len(), (KEEP, [0, 0]));
        let input = Faces {
            faces,
            tris,
            outcodes,
            screen,
            width,
            height,
        };
        // The masked row writers' check: AVX2, detected once.
        let simd = masked::available();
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
                let (flag, rows) = face_class[k];
                match flag {
                    KEEP => Some((faces_ro[k], rows)),
                    CUT_FLAG => Some((faces_ro[k] | CUT, rows)),
                    _ => None,
                }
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
        stats.add(&counts);
        prep.counts.add(&counts);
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
}

impl Faces<'_> {
    /// The class of front face `k` and the rows it can touch (all rows unless
    /// [`KEEP`]): [`OUTSIDE`] when its three outcodes share a plane (`c₀ & c₁ & c₂ ≠
    /// 0`), [`CUT_FLAG`] when one is set; else, from the screen positions, [`DEGENERATE`]
    /// when the signed area `(p₁ − p₀) ⊥· (p₂ − p₀)` is zero or not finite, [`EMPTY`]
    /// when its extent holds no row centre or no column centre, [`KEEP`] with its
    /// [`row_range`] otherwise. The specification of [`Faces::chunk_avx2`].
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
            // Inside the view volume: the vertex system computed the screen positions.
            let [p0, p1, p2] = tri.map(|v| {
                let s = self.screen[v as usize];
                Vec2::new(s[0], s[1])
            });
            let area = (p1 - p0).perp_dot(p2 - p0);
            // Compare-based extremes (NaN makes the area NaN: degenerate below).
            let (min, max) = (min_by_compare, max_by_compare);
            let lo = Vec2::new(min(min(p0.x, p1.x), p2.x), min(min(p0.y, p1.y), p2.y));
            let hi = Vec2::new(max(max(p0.x, p1.x), p2.x), max(max(p0.y, p1.y), p2.y));
            let r = row_range(lo.y, hi.y, height);
            if !(area.abs() > 0.0 && area.is_finite()) {
                (DEGENERATE, all_rows)
            } else if r[0] >= r[1] || !has_column_centre(lo.x, hi.x, width) {
                // Covers no pixel centre (most triangles of a mesh finer than the
                // pixels): nothing for any band to do.
                (EMPTY, all_rows)
            } else {
                (KEEP, r)
            }
        }
    }

    /// Classifies faces `first..first + out.len()` into `out` (see [`Faces::class`]):
    /// the chunk function of [`classify_chunks`]. With `simd` (which says the CPU has
    /// AVX2), eight faces at a time by [`Faces::chunk_avx2`].
    #[inline]
    fn chunk(&self, first: usize, out: &mut [(u8, [u32; 2])], simd: bool) -> ([u64; 8], u32) {
        #[cfg(target_arch = "x86_64")]
        if simd && self.fits_avx2() {
            // SAFETY: `simd` says that the CPU has AVX2.
            return unsafe { self.chunk_avx2(first, out) };
        }
        let _ = simd;
        self.chunk_scalar(first, out)
    }

    /// [`Faces::chunk`], one face at a time.
    fn chunk_scalar(&self, first: usize, out: &mut [(u8, [u32; 2])]) -> ([u64; 8], u32) {
        tally(first, out, |k, item| {
            *item = self.class(k);
            (item.0, matches!(item.0, KEEP | CUT_FLAG))
        })
    }

    /// Whether [`Faces::chunk_avx2`] can take these arrays: its gathers take signed
    /// 32-bit offsets (`3·triangle + 2` into the triangles, `2·vertex + 1` into the
    /// screen positions in units of 8 bytes, `vertex` into the outcodes), it reads an
    /// outcode as the dword that holds it within the array (at least 4 of them), and the
    /// image size must be exact in f32.
    #[cfg(target_arch = "x86_64")]
    fn fits_avx2(&self) -> bool {
        let (t, o, s) = (self.tris.len(), self.outcodes.len(), self.screen.len());
        (1..=i32::MAX as usize / 3).contains(&t)
            && (4..=i32::MAX as usize).contains(&o)
            && (4..=1 << 30).contains(&s)
            && self.width <= 1 << 24
            && self.height <= 1 << 24
    }

    /// [`Faces::chunk`] with AVX2, eight faces per step (the remainder one at a time),
    /// giving the same classes and rows as [`Faces::class`] bit for bit. The vertex
    /// indices, outcodes and screen positions are gathered, each index checked before
    /// it is used (a step with a bad one goes through [`Faces::class`], which panics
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
    /// The CPU must support AVX2, and [`Faces::fits_avx2`] must hold.
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2")]
    unsafe fn chunk_avx2(&self, first: usize, out: &mut [(u8, [u32; 2])]) -> ([u64; 8], u32) {
        use std::arch::x86_64::*;
        let faces = &self.faces[first..first + out.len()];
        let tris = self.tris.as_ptr().cast::<i32>();
        let codes = self.outcodes.as_ptr().cast::<i32>();
        let xs = self.screen.as_ptr().cast::<f32>();
        // SAFETY: `screen` is not empty (`fits_avx2`): its first `y` is in bounds.
        let ys = unsafe { xs.add(1) };
        let last_tri = _mm256_set1_epi32((self.tris.len() - 1) as i32);
        let last_vertex = _mm256_set1_epi32((self.outcodes.len().min(self.screen.len()) - 1) as i32);
        let last_dword = _mm256_set1_epi32((self.outcodes.len() - 4) as i32);
        let byte = _mm256_set1_epi32(0xFF);
        let zero_i = _mm256_setzero_si256();
        let (zero, half, one) = (_mm256_setzero_ps(), _mm256_set1_ps(0.5), _mm256_set1_ps(1.0));
        let magnitude = _mm256_castsi256_ps(_mm256_set1_epi32(i32::MAX));
        let infinity = _mm256_set1_ps(f32::INFINITY);
        let pad_scale = _mm256_set1_ps(1e-5);
        let (w, h) = (
            _mm256_set1_ps(self.width as f32),
            _mm256_set1_ps(self.height as f32),
        );
        let all_rows_end = _mm256_set1_epi32(self.height as i32);
        let class = |c: u8| _mm256_set1_epi32(i32::from(c));
        let mut counts = [_mm256_setzero_si256(); 5];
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
            // tris.len()` (the others are not read), and fits in an i32 (`fits_avx2`).
            let v: [__m256i; 3] = unsafe {
                [
                    _mm256_mask_i32gather_epi32::<4>(zero_i, tris, f3, ok),
                    _mm256_mask_i32gather_epi32::<4>(zero_i, tris.add(1), f3, ok),
                    _mm256_mask_i32gather_epi32::<4>(zero_i, tris.add(2), f3, ok),
                ]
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
                let (hist, _) = self.chunk_scalar(first + 8 * k, out8);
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
            let c = v.map(code);
            let none_all = _mm256_cmpeq_epi32(_mm256_and_si256(_mm256_and_si256(c[0], c[1]), c[2]), zero_i);
            let none_any = _mm256_cmpeq_epi32(_mm256_or_si256(_mm256_or_si256(c[0], c[1]), c[2]), zero_i);
            // SAFETY: `2v` (in 8 bytes, `v < screen.len() ≤ 2³⁰`) is the byte offset
            // `16v` of vertex `v`'s `[x, y, z, 1/w]`, inside `screen`.
            let (x, y) = unsafe {
                let v2 = v.map(|v| _mm256_add_epi32(v, v));
                (
                    v2.map(|o| _mm256_i32gather_ps::<8>(xs, o)),
                    v2.map(|o| _mm256_i32gather_ps::<8>(ys, o)),
                )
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
            let (lo_x, hi_x, lo_y, hi_y) = (min3(x), max3(x), min3(y), max3(y));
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
            let cls = _mm256_blendv_epi8(class(OUTSIDE), cls, none_all);
            let keep = _mm256_cmpeq_epi32(cls, zero_i);
            let rows0 = _mm256_and_si256(_mm256_cvttps_epi32(r0), keep);
            let rows1 = _mm256_blendv_epi8(all_rows_end, _mm256_cvttps_epi32(r1), keep);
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
                *o = (c8[i] as u8, [a8[i], b8[i]]);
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
        let (hist_rest, _) = self.chunk_scalar(first + rest, &mut out[rest..]);
        hist.iter_mut().zip(hist_rest).for_each(|(a, b)| *a += b);
        // Kept: the classes KEEP and CUT_FLAG.
        let kept = hist[usize::from(KEEP)] + hist[usize::from(CUT_FLAG)];
        (hist, kept as u32)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::systems::CHUNK;
    #[cfg(target_arch = "x86_64")]
    use proptest::prelude::*;

    /// Image width and height, outcodes, screen positions, triangles, front faces and
    /// the first face to classify.
    #[cfg(target_arch = "x86_64")]
    type Case = (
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
    #[cfg(target_arch = "x86_64")]
    fn coordinate(n: usize) -> impl Strategy<Value = f32> {
        let n = n as f32;
        prop_oneof![
            4 => -3.0 * n..4.0 * n,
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
    #[cfg(target_arch = "x86_64")]
    fn mesh() -> impl Strategy<Value = Case> {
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

    #[cfg(target_arch = "x86_64")]
    proptest! {
        #![proptest_config(ProptestConfig::with_cases(4000))]

        /// The AVX2 kernel gives exactly the scalar classes, row ranges, histogram and
        /// kept count, for any count of faces (not only multiples of 8) from any first
        /// face.
        #[test]
        fn avx2_kernel_equals_the_scalar_classification(
            (width, height, outcodes, screen, tris, faces, first) in mesh()
        ) {
            prop_assume!(masked::available());
            let first = first.min(faces.len());
            let input = Faces { faces: &faces, tris: &tris, outcodes: &outcodes, screen: &screen, width, height };
            prop_assume!(input.fits_avx2());
            let n = faces.len() - first;
            let mut want = vec![(9, [7, 7]); n];
            let want_counts = input.chunk_scalar(first, &mut want);
            let mut got = vec![(9, [7, 7]); n];
            // SAFETY: AVX2 is available, and the arrays fit (assumed above).
            let got_counts = unsafe { input.chunk_avx2(first, &mut got) };
            for (k, (g, w)) in got.iter().zip(&want).enumerate() {
                let [a, b, c] = tris[faces[first + k] as usize];
                prop_assert_eq!(g, w, "face {}: {:?} {:?} {:?}", first + k,
                    (outcodes[a as usize], screen[a as usize]),
                    (outcodes[b as usize], screen[b as usize]),
                    (outcodes[c as usize], screen[c as usize]));
            }
            prop_assert_eq!(got_counts, want_counts);
        }
    }

    /// Through `classify_chunks` over several chunks, in parallel: the same classes and
    /// counts with and without the kernel, and an index out of bounds panics in both.
    #[test]
    fn chunked_classification_is_the_same_with_and_without_avx2() {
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
        };
        let pool = rayon::ThreadPoolBuilder::new().num_threads(2).build().unwrap();
        let run = |simd: bool| {
            let (mut out, mut kept) = (vec![(0, [0, 0]); faces.len()], vec![]);
            let hist = pool.install(|| {
                classify_chunks(true, &mut out, &mut kept, |first, out| {
                    input.chunk(first, out, simd)
                })
            });
            (out, kept, hist)
        };
        let (want, want_kept, want_hist) = run(false);
        assert!(want_hist[..5].iter().all(|&n| n > 0), "{want_hist:?}");
        let (got, got_kept, got_hist) = run(masked::available());
        for (k, (g, w)) in got.iter().zip(&want).enumerate() {
            assert_eq!(g, w, "face {k}");
        }
        assert_eq!((got_kept, got_hist), (want_kept, want_hist));
        // A vertex index past the outcodes panics on either path.
        let bad = [[0, 1, nv]];
        let faces = [0u32; 9];
        for simd in [false, true] {
            let input = Faces {
                faces: &faces,
                tris: &bad,
                ..input
            };
            let mut out = [(0, [0, 0]); 9];
            let caught =
                std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| input.chunk(0, &mut out, simd)));
            assert!(caught.is_err(), "simd {simd}");
        }
    }
}
