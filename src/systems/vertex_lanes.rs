//! The per-vertex work of the vertex stage ([`super::normals`]), eight vertices at a
//! time in AVX2 lanes, giving the same bits as the scalar code (the proptests below
//! hold each kernel to it, on coordinates and matrices with zeros, tiny, huge and
//! non-finite values):
//! - [`clip_and_screen`]: the clip position `M·(p, 1)` (glam's `Mat4 * Vec4`: `x_axis·x
//!   + y_axis·y + z_axis·z + w_axis·1`, in that order), its outcode
//!   ([`crate::raster::outcode`]) and, inside the view volume, the screen position of
//!   [`crate::raster::to_screen`];
//! - [`unit_normals`]: `unit(M·n)` by glam's `Mat3 * Vec3` and [`crate::math::unit`]'s
//!   fast path (`v · (1/√|v|²)` where `|v|²` is a normal finite number; the other lanes
//!   take the scalar code);
//! - [`view_positions`]: glam's `Mat4::transform_point3`;
//! - [`one_light_colors`]: the Gouraud vertex colour under one directional light,
//!   [`PhongOneLight::color`] (by its lanes version, compiled here with AVX2). The
//!   512x256 sphere in Gouraud at 640x480: 227.2 → 218.5 M instructions (callgrind,
//!   three frames), 0.986 the time (15 rounds, within the noise).
//!
//! Why: one vertex at a time these were chains of scalar multiplies, compares, square
//! roots and divisions, and on fine meshes the vertex stage is a large part of the
//! frame (issue 16: the 512x256 sphere at 640x480 spent about a third of its time before
//! the fill). Measured on a 2-core AMD EPYC (Zen 4) VM, one thread, `bench` runs
//! alternated in 15 rounds, medians of per-round ratios, the same PNGs (25 scenes and
//! modes, `cmp` of `render --out`): the 512x256 sphere at 640x480 in Gouraud took 0.960
//! the time with the normals in lanes and 0.961 of that with the clip and screen
//! positions too (5.74 → 5.46 ms for the normals alone in a quieter set); the bunny at
//! 640x480 0.981 (normals). Each kernel writes whole groups of eight (a group without a marked vertex
//! is skipped), so unmarked vertices may be written too, with their own values; the
//! screen position is written only where the outcode is 0, as the scalar code does.

use crate::math::unit;
use crate::optics::one_light::PhongOneLight;
use crate::optics::power::Power;
use crate::raster::{outcode, to_screen, ClipVertex};
use glam::{Mat3, Mat4, Vec3, Vec4};

/// One vertex of [`clip_and_screen`], the scalar code.
#[inline(always)]
fn clip_one<const PERSP: bool>(
    m: &Mat4,
    p: Vec3,
    hw: f32,
    hh: f32,
    c: &mut Vec4,
    o: &mut u8,
    s: &mut [f32; 4],
) {
    *c = *m * p.extend(1.0);
    *o = outcode(*c) as u8;
    if *o == 0 {
        let cv = ClipVertex { pos: *c, attrs: [] };
        let q = to_screen::<0, PERSP>(&cv, hw, hh);
        *s = [q.x, q.y, q.z, q.inv_w];
    }
}

/// For every `k` whose `marks[k]` is `stamp`: `clip[k] = m·(positions[k], 1)`, its
/// outcode, and where that is 0 the screen position `[x, y, z, 1/w]` (perspective
/// divide with `perspective`) for an image of half size `hw × hh`. Unmarked vertices
/// may be written too, with their own values. The slices have one length.
#[allow(clippy::too_many_arguments)]
pub(crate) fn clip_and_screen(
    m: &Mat4,
    positions: &[Vec3],
    marks: &[u32],
    stamp: u32,
    (hw, hh): (f32, f32),
    perspective: bool,
    clip: &mut [Vec4],
    outcodes: &mut [u8],
    screen: &mut [[f32; 4]],
) {
    let n = positions
        .len()
        .min(marks.len())
        .min(clip.len())
        .min(outcodes.len())
        .min(screen.len());
    let mut done = 0;
    #[cfg(target_arch = "x86_64")]
    if crate::raster::masked::available() {
        let (p, mk) = (&positions[..n], &marks[..n]);
        let (c, o, s) = (&mut clip[..n], &mut outcodes[..n], &mut screen[..n]);
        // SAFETY: AVX2 is available; the slices are cut to `n`.
        done = unsafe {
            if perspective {
                avx2::clip_and_screen::<true>(m, p, mk, stamp, hw, hh, c, o, s)
            } else {
                avx2::clip_and_screen::<false>(m, p, mk, stamp, hw, hh, c, o, s)
            }
        };
    }
    for k in done..n {
        if marks[k] == stamp {
            let (c, o, s) = (&mut clip[k], &mut outcodes[k], &mut screen[k]);
            if perspective {
                clip_one::<true>(m, positions[k], hw, hh, c, o, s);
            } else {
                clip_one::<false>(m, positions[k], hw, hh, c, o, s);
            }
        }
    }
}

/// The dispatch the marked-item kernels share: the slices cut to one length `n`, the
/// AVX2 kernel `$lanes` (its arguments `$arg`, then the items, the marks, the stamp and
/// the outputs; it returns how many leading items it did) where the CPU has it, then
/// `out[k] = $one` with `$x` the item for every marked `k` it left.
macro_rules! each_marked {
    ($items:expr, $marks:expr, $stamp:expr, $out:expr, $lanes:path [$($arg:expr),*], |$x:ident| $one:expr) => {{
        let (items, marks, stamp, out) = ($items, $marks, $stamp, $out);
        let n = out.len().min(items.len()).min(marks.len());
        #[allow(unused_mut)]
        let mut done = 0;
        #[cfg(target_arch = "x86_64")]
        if crate::raster::masked::available() {
            // SAFETY: AVX2 is available; the slices are cut to `n`.
            done = unsafe { $lanes($($arg,)* &items[..n], &marks[..n], stamp, &mut out[..n]) };
        }
        for k in done..n {
            if marks[k] == stamp {
                let $x = items[k];
                out[k] = $one;
            }
        }
    }};
}

/// `out[k] = m.transform_point3(positions[k])` for every `k` whose `marks[k]` is
/// `stamp` (others may be written too, with their own values). The slices have one
/// length.
pub(crate) fn view_positions(m: &Mat4, positions: &[Vec3], marks: &[u32], stamp: u32, out: &mut [Vec3]) {
    each_marked!(positions, marks, stamp, out, avx2::view_positions[m], |p| m
        .transform_point3(p));
}

/// `out[k] = unit(m * normals[k])` for every `k` whose `marks[k]` is `stamp`. Others may
/// be written too, with that same value (the lanes go eight at a time, and a group of
/// eight with no marked vertex is skipped). The three slices have the same length.
pub(crate) fn unit_normals(m: &Mat3, normals: &[Vec3], marks: &[u32], stamp: u32, out: &mut [Vec3]) {
    each_marked!(normals, marks, stamp, out, avx2::unit_normals[m], |n| unit(
        *m * n
    ));
}

/// `out[k] = one.color(normals[k])` for every `k` whose `marks[k]` is `stamp` (others
/// may be written too, from their own normals: a group of eight with a marked vertex is
/// written whole). The three slices have the same length.
pub(crate) fn one_light_colors<P: Power>(
    one: &PhongOneLight<P>,
    normals: &[Vec3],
    marks: &[u32],
    stamp: u32,
    out: &mut [[f32; 3]],
) {
    each_marked!(normals, marks, stamp, out, avx2::one_light_colors[one], |n| one
        .color(n)
        .to_array());
}

#[cfg(target_arch = "x86_64")]
mod avx2 {
    use crate::math::unit;
    use crate::optics::one_light::PhongOneLight;
    use crate::optics::power::Power;
    use crate::raster::tiny::{load_lanes, transpose4};
    use crate::raster::GUARD_BAND;
    use glam::{Mat3, Mat4, Vec3, Vec4};
    use std::arch::x86_64::*;

    const IDX: [u32; 8] = [0, 1, 2, 3, 4, 5, 6, 7];

    /// Items `k..k + 8` of `items` as lanes ([`load_lanes`]: plain 16-byte loads unless
    /// item `k + 7` is the last).
    ///
    /// # Safety
    ///
    /// AVX2, and `k + 8 ≤ items.len()`.
    #[inline(always)]
    unsafe fn eight(items: &[Vec3], k: usize) -> [__m256; 3] {
        unsafe {
            let p = items.as_ptr().add(k).cast();
            if k + 8 < items.len() {
                load_lanes::<3, true>(p, 3, &IDX)
            } else {
                load_lanes::<3, false>(p, 3, &IDX)
            }
        }
    }

    /// The first item of every group of eight among the first `groups` (items `8g` to
    /// `8g + 8`) with a mark equal to `stamp`, in order: the loop every kernel here runs
    /// (the others are left as they were, with whatever their outputs held).
    ///
    /// # Safety
    ///
    /// AVX2 enabled in the caller, which the iterator's `next` (inlined) runs in; `marks`
    /// holds at least `8·groups` items (fewer are never read: the groups stop there).
    #[inline(always)]
    unsafe fn marked_groups(marks: &[u32], stamp: u32, groups: usize) -> MarkedGroups<'_> {
        MarkedGroups {
            marks,
            // SAFETY: the caller's AVX2.
            stamp: unsafe { _mm256_set1_epi32(stamp as i32) },
            k: 0,
            end: 8 * groups.min(marks.len() / 8),
        }
    }

    /// See [`marked_groups`].
    struct MarkedGroups<'a> {
        marks: &'a [u32],
        stamp: __m256i,
        k: usize,
        end: usize,
    }

    impl Iterator for MarkedGroups<'_> {
        type Item = usize;

        #[inline(always)]
        fn next(&mut self) -> Option<usize> {
            while self.k < self.end {
                let k = self.k;
                self.k += 8;
                // SAFETY: AVX2 (`marked_groups`' contract); `k + 8 <= end <= marks.len()`.
                if unsafe { marked(self.marks, k, self.stamp) } != 0 {
                    return Some(k);
                }
            }
            None
        }
    }

    /// The lanes of `marks[k..k + 8]` equal to `stamp`, as bits.
    ///
    /// # Safety
    ///
    /// AVX2, and `marks[k..k + 8]` in bounds.
    #[inline(always)]
    unsafe fn marked(marks: &[u32], k: usize, stamp: __m256i) -> i32 {
        unsafe {
            let mk = _mm256_loadu_si256(marks.as_ptr().add(k).cast());
            _mm256_movemask_ps(_mm256_castsi256_ps(_mm256_cmpeq_epi32(mk, stamp)))
        }
    }

    /// Row `i` of `m·(x, y, z, w)` in lanes for the column components `c`:
    /// `((c₀·x + c₁·y) + c₂·z) + c₃·w`.
    #[inline(always)]
    unsafe fn row(c: [__m256; 4], x: __m256, y: __m256, z: __m256, w: __m256) -> __m256 {
        unsafe {
            let (mul, add) = (_mm256_mul_ps, _mm256_add_ps);
            add(add(add(mul(c[0], x), mul(c[1], y)), mul(c[2], z)), mul(c[3], w))
        }
    }

    /// The groups of eight of [`super::clip_and_screen`]; returns how many vertices it
    /// covered (a multiple of eight), the rest is the caller's.
    ///
    /// # Safety
    ///
    /// AVX2, and the slices of one length.
    #[target_feature(enable = "avx2")]
    #[allow(clippy::too_many_arguments)]
    pub(super) unsafe fn clip_and_screen<const PERSP: bool>(
        m: &Mat4,
        positions: &[Vec3],
        marks: &[u32],
        stamp: u32,
        hw: f32,
        hh: f32,
        clip: &mut [Vec4],
        outcodes: &mut [u8],
        screen: &mut [[f32; 4]],
    ) -> usize {
        let groups = positions.len() / 8;
        let s = _mm256_set1_ps;
        let cols = [m.x_axis, m.y_axis, m.z_axis, m.w_axis];
        let r = |i: usize| [s(cols[0][i]), s(cols[1][i]), s(cols[2][i]), s(cols[3][i])];
        let (mx, my, mz, mw) = (r(0), r(1), r(2), r(3));
        let (one, zero, band) = (s(1.0), s(0.0), s(GUARD_BAND));
        let (hw, hh) = (s(hw), s(hh));
        // SAFETY: AVX2 is enabled here; the groups are inside `marks`.
        for k in unsafe { marked_groups(marks, stamp, groups) } {
            // SAFETY (the block): items `k..k + 8` are inside every slice.
            unsafe {
                let [px, py, pz] = eight(positions, k);
                let cx = row(mx, px, py, pz, one);
                let cy = row(my, px, py, pz, one);
                let cz = row(mz, px, py, pz, one);
                let cw = row(mw, px, py, pz, one);
                // `outcode`: bit `j` where `!(d_j ≥ 0)` for `[z, w − z, g + x, g − x,
                // g + y, g − y]`, `g = GUARD_BAND·w`.
                let gb = _mm256_mul_ps(band, cw);
                let d = [
                    cz,
                    _mm256_sub_ps(cw, cz),
                    _mm256_add_ps(gb, cx),
                    _mm256_sub_ps(gb, cx),
                    _mm256_add_ps(gb, cy),
                    _mm256_sub_ps(gb, cy),
                ];
                let mut code = _mm256_setzero_si256();
                for (j, dj) in d.iter().enumerate() {
                    let out = _mm256_castps_si256(_mm256_cmp_ps::<_CMP_NGE_UQ>(*dj, zero));
                    code = _mm256_or_si256(code, _mm256_and_si256(out, _mm256_set1_epi32(1 << j)));
                }
                // `to_screen`: `p = c·(1/w)` with `PERSP`, then `((p.x + 1)·W/2,
                // (1 − p.y)·H/2, p.z, 1/w)`.
                let (iw, qx, qy, qz) = if PERSP {
                    let iw = _mm256_div_ps(one, cw);
                    (
                        iw,
                        _mm256_mul_ps(cx, iw),
                        _mm256_mul_ps(cy, iw),
                        _mm256_mul_ps(cz, iw),
                    )
                } else {
                    (one, cx, cy, cz)
                };
                let sx = _mm256_mul_ps(_mm256_add_ps(qx, one), hw);
                let sy = _mm256_mul_ps(_mm256_sub_ps(one, qy), hh);
                let [c0, c1, c2, c3] = transpose4(cx, cy, cz, cw);
                let [s0, s1, s2, s3] = transpose4(sx, sy, qz, iw);
                let mut codes = [0u32; 8];
                _mm256_storeu_si256(codes.as_mut_ptr().cast(), code);
                // The clip positions whole (items 0 1, 2 3, 4 5, 6 7), the outcodes,
                // and the screen positions of the lanes inside.
                let cp = clip.as_mut_ptr().add(k).cast::<f32>();
                _mm256_storeu_ps(cp, _mm256_permute2f128_ps::<0x20>(c0, c1));
                _mm256_storeu_ps(cp.add(8), _mm256_permute2f128_ps::<0x20>(c2, c3));
                _mm256_storeu_ps(cp.add(16), _mm256_permute2f128_ps::<0x31>(c0, c1));
                _mm256_storeu_ps(cp.add(24), _mm256_permute2f128_ps::<0x31>(c2, c3));
                for (o, &c) in outcodes[k..k + 8].iter_mut().zip(&codes) {
                    *o = c as u8;
                }
                let sp = screen.as_mut_ptr().add(k).cast::<f32>();
                for (l, q) in [s0, s1, s2, s3].into_iter().enumerate() {
                    if codes[l] == 0 {
                        _mm_storeu_ps(sp.add(4 * l), _mm256_castps256_ps128(q));
                    }
                    if codes[l + 4] == 0 {
                        _mm_storeu_ps(sp.add(4 * (l + 4)), _mm256_extractf128_ps::<1>(q));
                    }
                }
            }
        }
        8 * groups
    }

    /// The groups of eight of [`super::view_positions`]; returns how many vertices it
    /// covered (a multiple of eight), the rest is the caller's.
    ///
    /// # Safety
    ///
    /// AVX2, and the three slices of one length.
    #[target_feature(enable = "avx2")]
    pub(super) unsafe fn view_positions(
        m: &Mat4,
        positions: &[Vec3],
        marks: &[u32],
        stamp: u32,
        out: &mut [Vec3],
    ) -> usize {
        let groups = out.len() / 8;
        let s = _mm256_set1_ps;
        let cols = [m.x_axis, m.y_axis, m.z_axis, m.w_axis];
        let r = |i: usize| [s(cols[0][i]), s(cols[1][i]), s(cols[2][i]), s(cols[3][i])];
        let (mx, my, mz) = (r(0), r(1), r(2));
        // SAFETY: AVX2 is enabled here; the groups are inside `marks`.
        for k in unsafe { marked_groups(marks, stamp, groups) } {
            // SAFETY (the block): items `k..k + 8` are inside the three slices.
            unsafe {
                let [px, py, pz] = eight(positions, k);
                // `res = x_axis·x; res = y_axis·y + res; res = z_axis·z + res;
                // res = w_axis + res`.
                let row3 = |c: [__m256; 4]| {
                    let (mul, add) = (_mm256_mul_ps, _mm256_add_ps);
                    add(c[3], add(mul(c[2], pz), add(mul(c[1], py), mul(c[0], px))))
                };
                store_lanes(out.as_mut_ptr().add(k).cast(), row3(mx), row3(my), row3(mz));
            }
        }
        8 * groups
    }

    /// The groups of eight of [`super::unit_normals`]; returns how many vertices it
    /// covered (a multiple of eight), the rest is the caller's.
    ///
    /// # Safety
    ///
    /// AVX2, and the three slices of one length.
    #[target_feature(enable = "avx2")]
    pub(super) unsafe fn unit_normals(
        m: &Mat3,
        normals: &[Vec3],
        marks: &[u32],
        stamp: u32,
        out: &mut [Vec3],
    ) -> usize {
        let groups = out.len() / 8;
        let s = _mm256_set1_ps;
        let (a, b, c) = (m.x_axis, m.y_axis, m.z_axis);
        let (ax, ay, az) = (s(a.x), s(a.y), s(a.z));
        let (bx, by, bz) = (s(b.x), s(b.y), s(b.z));
        let (cx, cy, cz) = (s(c.x), s(c.y), s(c.z));
        let (smallest, largest) = (s(f32::MIN_POSITIVE), s(f32::MAX));
        let one = s(1.0);
        // SAFETY: AVX2 is enabled here; the groups are inside `marks`.
        for k in unsafe { marked_groups(marks, stamp, groups) } {
            // SAFETY (the block): items `k..k + 8` are inside the three slices.
            unsafe {
                let [nx, ny, nz] = eight(normals, k);
                // `res = x_axis·n.x; res = res + y_axis·n.y; res = res + z_axis·n.z`.
                let mul = _mm256_mul_ps;
                let add = _mm256_add_ps;
                let tx = add(add(mul(ax, nx), mul(bx, ny)), mul(cx, nz));
                let ty = add(add(mul(ay, nx), mul(by, ny)), mul(cy, nz));
                let tz = add(add(mul(az, nx), mul(bz, ny)), mul(cz, nz));
                // `(x·x + y·y) + z·z`, normal and finite (so not NaN either).
                let len2 = add(add(mul(tx, tx), mul(ty, ty)), mul(tz, tz));
                let fast = _mm256_and_ps(
                    _mm256_cmp_ps::<_CMP_GE_OQ>(len2, smallest),
                    _mm256_cmp_ps::<_CMP_LE_OQ>(len2, largest),
                );
                let r = _mm256_div_ps(one, _mm256_sqrt_ps(len2));
                let (x, y, z) = (mul(tx, r), mul(ty, r), mul(tz, r));
                store_lanes(out.as_mut_ptr().add(k).cast(), x, y, z);
                let slow = !_mm256_movemask_ps(fast) & 0xFF;
                if slow != 0 {
                    for l in 0..8 {
                        if slow & (1 << l) != 0 {
                            out[k + l] = unit(*m * normals[k + l]);
                        }
                    }
                }
            }
        }
        8 * groups
    }

    /// [`super::one_light_colors`] for the groups of eight; returns how many vertices
    /// it took (the rest are the caller's). The lanes are
    /// [`PhongOneLight::colors_lanes`]' array loops, which AVX2 here makes 8-lane
    /// operations.
    #[target_feature(enable = "avx2")]
    pub(super) unsafe fn one_light_colors<P: Power>(
        one: &PhongOneLight<P>,
        normals: &[Vec3],
        marks: &[u32],
        stamp: u32,
        out: &mut [[f32; 3]],
    ) -> usize {
        let groups = out.len() / 8;
        // SAFETY: AVX2 is enabled here; the groups are inside `marks`.
        for k in unsafe { marked_groups(marks, stamp, groups) } {
            // SAFETY (the block): items `k..k + 8` are inside the three slices.
            unsafe {
                let mut n = [[0.0f32; 8]; 3];
                for (lanes, v) in n.iter_mut().zip(eight(normals, k)) {
                    _mm256_storeu_ps(lanes.as_mut_ptr(), v);
                }
                let [r, gr, b] = one.colors_lanes::<8>(n).map(|c| _mm256_loadu_ps(c.as_ptr()));
                store_lanes(out.as_mut_ptr().add(k).cast(), r, gr, b);
            }
        }
        8 * groups
    }

    /// Lanes `x, y, z` as eight `[x, y, z]` items at `p`: a 4×4 transpose per half,
    /// then 16-byte stores in order (each one's fourth float is overwritten by the
    /// next item), the last item 12 bytes.
    ///
    /// # Safety
    ///
    /// AVX2, and `p` writable for 24 floats.
    #[inline(always)]
    unsafe fn store_lanes(p: *mut f32, x: __m256, y: __m256, z: __m256) {
        unsafe {
            let [i0, i1, i2, i3] = transpose4(x, y, z, _mm256_setzero_ps());
            let lo = _mm256_castps256_ps128;
            let hi = _mm256_extractf128_ps::<1>;
            _mm_storeu_ps(p, lo(i0));
            _mm_storeu_ps(p.add(3), lo(i1));
            _mm_storeu_ps(p.add(6), lo(i2));
            _mm_storeu_ps(p.add(9), lo(i3));
            _mm_storeu_ps(p.add(12), hi(i0));
            _mm_storeu_ps(p.add(15), hi(i1));
            _mm_storeu_ps(p.add(18), hi(i2));
            let last = hi(i3);
            _mm_storel_pd(p.add(21).cast(), _mm_castps_pd(last));
            _mm_store_ss(p.add(23), _mm_movehl_ps(last, last));
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::raster::test_floats::float_in;
    use proptest::prelude::*;

    /// A component: ordinary, tiny (subnormal squares), huge (infinite squares), zero,
    /// or not finite.
    fn component() -> impl Strategy<Value = f32> {
        prop_oneof![
            6 => float_in(-2.0, 2.0),
            1 => prop::sample::select(vec![
                0.0, -0.0, 1e-20, -1e-20, 1e-30, 3e19, -3e19, 1e30, f32::MAX, f32::MIN_POSITIVE,
                f32::INFINITY, f32::NEG_INFINITY, f32::NAN,
            ]),
        ]
    }

    fn vec3() -> impl Strategy<Value = Vec3> {
        (component(), component(), component()).prop_map(|(x, y, z)| Vec3::new(x, y, z))
    }

    /// A matrix of such components, or a camera-like one (perspective or orthographic
    /// projection times a rotation and a translation), so that vertices land inside the
    /// view as well as outside.
    fn mat4() -> impl Strategy<Value = Mat4> {
        prop_oneof![
            1 => (vec3(), vec3(), vec3(), vec3(), vec3()).prop_map(|(a, b, c, d, w)| Mat4::from_cols(
                a.extend(w.x), b.extend(w.y), c.extend(w.z), d.extend(1.0))),
            2 => (float_in(0.2, 2.5), float_in(-3.0, 3.0), float_in(-8.0, -1.0), any::<bool>()).prop_map(
                |(fov, turn, z, persp)| {
                    // Depth `0 ≤ z ≤ w` from 0.5 to 50 units in front (−z).
                    let (near, far) = (0.5f32, 50.0f32);
                    let proj = if persp {
                        let f = 1.0 / (fov / 2.0).tan();
                        let (a, b) = (far / (near - far), near * far / (near - far));
                        Mat4::from_cols_array(&[f / 1.5, 0.0, 0.0, 0.0, 0.0, f, 0.0, 0.0, 0.0, 0.0, a, -1.0, 0.0, 0.0, b, 0.0])
                    } else {
                        let d = 1.0 / (near - far);
                        Mat4::from_cols_array(&[0.5, 0.0, 0.0, 0.0, 0.0, 1.0 / 1.5, 0.0, 0.0, 0.0, 0.0, d, 0.0, 0.0, 0.0, near * d, 1.0])
                    };
                    proj * Mat4::from_translation(Vec3::new(0.0, 0.0, z)) * Mat4::from_rotation_y(turn)
                }),
        ]
    }

    /// The bits of a float, every NaN as one: which NaN an operation gives depends on
    /// its operands' order, which the compiler may swap (x86 returns the first NaN
    /// operand), and no pixel depends on it.
    fn bits(x: f32) -> u32 {
        if x.is_nan() {
            f32::NAN.to_bits()
        } else {
            x.to_bits()
        }
    }

    fn bits4(v: [f32; 4]) -> [u32; 4] {
        v.map(bits)
    }

    fn bits3(v: Vec3) -> [u32; 3] {
        v.to_array().map(bits)
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(400))]

        /// Every marked vertex gets the scalar clip position and outcode bit for bit,
        /// and its screen position where the outcode is 0; a screen position behind a
        /// set outcode, or of an unmarked vertex that is not written, keeps its old value.
        #[test]
        fn lanes_give_the_scalar_clip_and_screen_positions(
            m in mat4(),
            positions in prop::collection::vec(vec3(), 0..40),
            marked in prop::collection::vec(any::<bool>(), 40),
            perspective in any::<bool>(),
            half in (float_in(0.5, 2000.0), float_in(0.5, 2000.0)),
        ) {
            let n = positions.len();
            let marks: Vec<u32> = (0..n).map(|k| if marked[k] { 7 } else { 6 }).collect();
            let old_s = [1.5, -2.5, 3.25, 9.0];
            let (mut clip, mut codes, mut screen) = (vec![Vec4::splat(-7.0); n], vec![200u8; n], vec![old_s; n]);
            clip_and_screen(&m, &positions, &marks, 7, half, perspective, &mut clip, &mut codes, &mut screen);
            for k in 0..n {
                let (mut c, mut o, mut sc) = (Vec4::splat(-7.0), 200u8, old_s);
                if perspective {
                    clip_one::<true>(&m, positions[k], half.0, half.1, &mut c, &mut o, &mut sc);
                } else {
                    clip_one::<false>(&m, positions[k], half.0, half.1, &mut c, &mut o, &mut sc);
                }
                let written = codes[k] != 200;
                prop_assert!(written || !marked[k], "marked vertex {} not written", k);
                if written {
                    prop_assert_eq!(bits4(clip[k].to_array()), bits4(c.to_array()), "clip {}", k);
                    prop_assert_eq!(codes[k], o, "outcode {}", k);
                    prop_assert_eq!(bits4(screen[k]), bits4(sc), "screen {}", k);
                } else {
                    prop_assert_eq!(bits4(screen[k]), bits4(old_s));
                }
            }
        }

        /// Every marked vertex gets `m.transform_point3(p)` bit for bit; an unmarked one
        /// keeps its old value or gets that same value.
        #[test]
        fn lanes_give_the_scalar_view_positions(
            m in mat4(),
            positions in prop::collection::vec(vec3(), 0..40),
            marked in prop::collection::vec(any::<bool>(), 40),
        ) {
            let n = positions.len();
            let marks: Vec<u32> = (0..n).map(|k| if marked[k] { 7 } else { 6 }).collect();
            let old = Vec3::new(123.0, -4.0, 5.5);
            let mut out = vec![old; n];
            view_positions(&m, &positions, &marks, 7, &mut out);
            for k in 0..n {
                let want = m.transform_point3(positions[k]);
                if marked[k] {
                    prop_assert_eq!(bits3(out[k]), bits3(want), "vertex {} of {}", k, n);
                } else {
                    prop_assert!(bits3(out[k]) == bits3(old) || bits3(out[k]) == bits3(want));
                }
            }
        }

        /// Every marked vertex gets the scalar `unit(m * n)` bit for bit, and an unmarked
        /// one keeps its old value or gets that same value.
        #[test]
        fn lanes_give_the_scalar_unit_normals(
            cols in (vec3(), vec3(), vec3()),
            normals in prop::collection::vec(vec3(), 0..40),
            marked in prop::collection::vec(any::<bool>(), 40),
        ) {
            let m = Mat3::from_cols(cols.0, cols.1, cols.2);
            let n = normals.len();
            let marks: Vec<u32> = (0..n).map(|k| if marked[k] { 7 } else { 6 }).collect();
            let old = Vec3::new(123.0, -4.0, 5.5);
            let mut out = vec![old; n];
            unit_normals(&m, &normals, &marks, 7, &mut out);
            for k in 0..n {
                let want = unit(m * normals[k]);
                if marked[k] {
                    prop_assert_eq!(bits3(out[k]), bits3(want), "vertex {} of {}", k, n);
                } else {
                    prop_assert!(bits3(out[k]) == bits3(old) || bits3(out[k]) == bits3(want));
                }
            }
        }

        /// Every marked vertex gets the scalar one-light colour bit for bit, with each
        /// power `with_one_light!` picks; an unmarked one keeps its old value or gets its
        /// own colour.
        #[test]
        fn lanes_give_the_scalar_one_light_colours(
            normals in prop::collection::vec(vec3().prop_map(unit), 0..40),
            marked in prop::collection::vec(any::<bool>(), 40),
            l in vec3().prop_map(unit),
            ks in prop_oneof![Just(0.0f32), float_in(0.0, 1.0)],
            shininess in prop_oneof![(0u32..64).prop_map(|n| n as f32), float_in(0.0, 300.0)],
        ) {
            use crate::optics::one_light::with_one_light;
            use crate::optics::{DirectionalLight, LightRig, Material};
            let material = Material { ks, shininess, ..Material::default() };
            let rig = LightRig {
                ambient: Vec3::new(0.2, 0.3, 0.4),
                directional: vec![DirectionalLight { to_light: l, radiance: Vec3::ONE }],
                point: vec![],
                eye: None,
            };
            let n = normals.len();
            let marks: Vec<u32> = (0..n).map(|k| if marked[k] { 7 } else { 6 }).collect();
            let old = [123.0, -4.0, 5.5];
            with_one_light!(&material, &rig, |one| {
                let mut out = vec![old; n];
                one_light_colors(one, &normals, &marks, 7, &mut out);
                for k in 0..n {
                    let want = bits3(one.color(normals[k]));
                    let got = bits3(Vec3::from(out[k]));
                    if marked[k] {
                        prop_assert_eq!(got, want, "vertex {} of {}", k, n);
                    } else {
                        prop_assert!(got == bits3(Vec3::from(old)) || got == want);
                    }
                }
            });
        }
    }
}
