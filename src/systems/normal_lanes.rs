//! The view-space unit normals of the vertex stage ([`super::normals`]), eight vertices
//! at a time in AVX2 lanes: `unit(M·n)` by the same float operations in the same order
//! as glam's scalar `Mat3 * Vec3` and [`crate::math::unit`]'s fast path
//! (`v · (1/√|v|²)` where `|v|²` is a normal finite number), so the same bits; the
//! lanes whose `|M·n|²` is zero, subnormal, infinite or NaN take the scalar code (the
//! proptest below holds the two to each other on such normals and matrices).
//!
//! Why: one vertex at a time this was a chain of scalar multiplies, a square root and
//! a division per vertex, and on fine meshes the vertex stage is a large part of the
//! frame (issue 16: the 512x256 sphere at 640x480 spends about a third of its time
//! before the fill).

use crate::math::unit;
use glam::{Mat3, Vec3};

/// `out[k] = unit(m * normals[k])` for every `k` whose `marks[k]` is `stamp`. Others may
/// be written too, with that same value (the lanes go eight at a time, and a group of
/// eight with no marked vertex is skipped). The three slices have the same length.
pub(crate) fn unit_normals(m: &Mat3, normals: &[Vec3], marks: &[u32], stamp: u32, out: &mut [Vec3]) {
    let n = out.len().min(normals.len()).min(marks.len());
    let mut done = 0;
    #[cfg(target_arch = "x86_64")]
    if crate::raster::masked::available() {
        // SAFETY: AVX2 is available; the slices are cut to `n`.
        done = unsafe { avx2::unit_normals(m, &normals[..n], &marks[..n], stamp, &mut out[..n]) };
    }
    for k in done..n {
        if marks[k] == stamp {
            out[k] = unit(*m * normals[k]);
        }
    }
}

#[cfg(target_arch = "x86_64")]
mod avx2 {
    use crate::math::unit;
    use crate::raster::tiny::load_lanes;
    use glam::{Mat3, Vec3};
    use std::arch::x86_64::*;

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
        let stamps = _mm256_set1_epi32(stamp as i32);
        let (smallest, largest) = (s(f32::MIN_POSITIVE), s(f32::MAX));
        let one = s(1.0);
        const IDX: [u32; 8] = [0, 1, 2, 3, 4, 5, 6, 7];
        for g in 0..groups {
            let k = 8 * g;
            // SAFETY (the block): items `k..k + 8` are inside the three slices.
            unsafe {
                let mk = _mm256_loadu_si256(marks.as_ptr().add(k).cast());
                if _mm256_movemask_epi8(_mm256_cmpeq_epi32(mk, stamps)) == 0 {
                    continue;
                }
                let [nx, ny, nz] = load_lanes::<3>(normals.as_ptr().add(k).cast(), 3, &IDX);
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
            let w = _mm256_setzero_ps();
            let (t0, t1) = (_mm256_unpacklo_ps(x, y), _mm256_unpackhi_ps(x, y));
            let (t2, t3) = (_mm256_unpacklo_ps(z, w), _mm256_unpackhi_ps(z, w));
            let i0 = _mm256_shuffle_ps::<0b01_00_01_00>(t0, t2);
            let i1 = _mm256_shuffle_ps::<0b11_10_11_10>(t0, t2);
            let i2 = _mm256_shuffle_ps::<0b01_00_01_00>(t1, t3);
            let i3 = _mm256_shuffle_ps::<0b11_10_11_10>(t1, t3);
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

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(400))]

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
                let bits = |v: Vec3| v.to_array().map(f32::to_bits);
                if marked[k] {
                    prop_assert_eq!(bits(out[k]), bits(want), "vertex {} of {}", k, n);
                } else {
                    prop_assert!(bits(out[k]) == bits(old) || bits(out[k]) == bits(want));
                }
            }
        }
    }
}
