//! Lane arithmetic for the packed textured chunks: the few operations every textured
//! pixel makes before and after its texel (attributes along a line, `1/w`, the colour
//! packing), on arrays of `W` lanes, in 8-lane AVX registers where `W` is 8 and the
//! caller has AVX2, the portable loops otherwise. Both give the same bits: each lane
//! computes the same IEEE operations in the same order (a multiply, then an add; no
//! fused multiply-add), so which path ran never shows in a pixel.
//!
//! ## Why not the loops alone
//! Inside the large fill functions ([`super::packed`]), the compiler vectorized these
//! loops over `[[f32; 8]; N]` four lanes at a time with spills, or left nested
//! `array::from_fn` closures out of line and scalar. Callgrind on the textured seed at
//! 1920x1080 (Gouraud, one thread) counted 10 instructions a pixel for the attribute
//! line alone (`a += ∂a/∂x·x`, eight attributes), where one 8-lane multiply and add per
//! attribute is 2 for eight pixels. Not every shader gains: the one-light Phong
//! shader's lanes stay in registers from its attributes on, and these helpers (which
//! read their arrays from memory) made it slower
//! (`systems::fill_textured::TexelShader::LANES_IN_REGISTERS`).

#[cfg(target_arch = "x86_64")]
use std::arch::x86_64::*;

/// Whether the lanes may use AVX2: made only by [`Simd::detect`] (the CPU has it) or
/// [`Simd::PORTABLE`], so that no safe call runs an instruction the CPU lacks.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Simd(bool);

impl Simd {
    /// The portable loops only.
    pub const PORTABLE: Simd = Simd(false);

    /// AVX2 where the CPU has it ([`super::masked::available`]), else portable.
    #[inline]
    pub fn detect() -> Simd {
        Simd(super::masked::available())
    }

    /// Whether AVX2 is used.
    #[inline(always)]
    pub fn avx2(self) -> bool {
        self.0
    }
}

/// `a₀[n] + g[n]·t[k]` for every attribute `n` and lane `k` (an attribute's value along
/// its plane at offsets `t`).
///
/// ```
/// # #[cfg(feature = "internals")] {
/// use phong_raster::raster::lanes::{line, Simd};
/// let a = line::<2, 4>(Simd::PORTABLE, &[1.0, 0.0], &[0.5, 2.0], &[0.0, 1.0, 2.0, 3.0]);
/// assert_eq!(a, [[1.0, 1.5, 2.0, 2.5], [0.0, 2.0, 4.0, 6.0]]);
/// # }
/// ```
#[inline(always)]
pub fn line<const N: usize, const W: usize>(
    simd: Simd,
    a0: &[f32; N],
    g: &[f32; N],
    t: &[f32; W],
) -> [[f32; W]; N] {
    let mut out = [[0.0f32; W]; N];
    #[cfg(target_arch = "x86_64")]
    if W == 8 && simd.0 {
        // SAFETY: AVX2 is available (`simd`); every load and store is of one 8-lane array.
        unsafe {
            let t = _mm256_loadu_ps(t.as_ptr());
            for n in 0..N {
                let v = _mm256_add_ps(_mm256_set1_ps(a0[n]), _mm256_mul_ps(_mm256_set1_ps(g[n]), t));
                _mm256_storeu_ps(out[n].as_mut_ptr(), v);
            }
        }
        return out;
    }
    for n in 0..N {
        for k in 0..W {
            out[n][k] = a0[n] + g[n] * t[k];
        }
    }
    out
}

/// `a[n][k] + g[n]·t[k]` in place (a row's values carried along the row).
#[inline(always)]
pub fn add_scaled<const N: usize, const W: usize>(
    simd: Simd,
    a: &mut [[f32; W]; N],
    g: &[f32; N],
    t: &[f32; W],
) {
    #[cfg(target_arch = "x86_64")]
    if W == 8 && simd.0 {
        // SAFETY: as in `line`.
        unsafe {
            let t = _mm256_loadu_ps(t.as_ptr());
            for n in 0..N {
                let p = a[n].as_mut_ptr();
                let v = _mm256_add_ps(_mm256_loadu_ps(p), _mm256_mul_ps(_mm256_set1_ps(g[n]), t));
                _mm256_storeu_ps(p, v);
            }
        }
        return;
    }
    for n in 0..N {
        for k in 0..W {
            a[n][k] += g[n] * t[k];
        }
    }
}

/// `1 / (w[k] + g·t[k])`: the reciprocal of `1/w` interpolated along a row (an IEEE
/// division, as the scalar `1.0 / x`).
#[inline(always)]
pub fn reciprocal_line<const W: usize>(simd: Simd, w: &[f32; W], g: f32, t: &[f32; W]) -> [f32; W] {
    let mut out = [0.0f32; W];
    #[cfg(target_arch = "x86_64")]
    if W == 8 && simd.0 {
        // SAFETY: as in `line`.
        unsafe {
            let d = _mm256_add_ps(
                _mm256_loadu_ps(w.as_ptr()),
                _mm256_mul_ps(_mm256_set1_ps(g), _mm256_loadu_ps(t.as_ptr())),
            );
            _mm256_storeu_ps(out.as_mut_ptr(), _mm256_div_ps(_mm256_set1_ps(1.0), d));
        }
        return out;
    }
    for k in 0..W {
        out[k] = 1.0 / (w[k] + g * t[k]);
    }
    out
}

/// `a[n][k]·q[k]` in place.
#[inline(always)]
pub fn scale<const N: usize, const W: usize>(simd: Simd, a: &mut [[f32; W]; N], q: &[f32; W]) {
    #[cfg(target_arch = "x86_64")]
    if W == 8 && simd.0 {
        // SAFETY: as in `line`.
        unsafe {
            let q = _mm256_loadu_ps(q.as_ptr());
            for n in 0..N {
                let p = a[n].as_mut_ptr();
                _mm256_storeu_ps(p, _mm256_mul_ps(_mm256_loadu_ps(p), q));
            }
        }
        return;
    }
    for ch in a.iter_mut() {
        for k in 0..W {
            ch[k] *= q[k];
        }
    }
}

/// `(c[k] + ½) − c₀` for integer columns or rows `c` (pixel centres' offsets from the
/// plane's origin `c₀`; `c` must be below 2²⁴ in magnitude to be exact, as every row
/// and column of an image is).
#[inline(always)]
pub fn centre_offsets<const W: usize>(simd: Simd, c: &[i32; W], c0: f32) -> [f32; W] {
    let mut out = [0.0f32; W];
    #[cfg(target_arch = "x86_64")]
    if W == 8 && simd.0 {
        // SAFETY: as in `line`.
        unsafe {
            let c = _mm256_cvtepi32_ps(_mm256_loadu_si256(c.as_ptr().cast::<__m256i>()));
            let v = _mm256_sub_ps(_mm256_add_ps(c, _mm256_set1_ps(0.5)), _mm256_set1_ps(c0));
            _mm256_storeu_ps(out.as_mut_ptr(), v);
        }
        return out;
    }
    for k in 0..W {
        out[k] = (c[k] as f32 + 0.5) - c0;
    }
    out
}

/// `t[c][k]·m[c][k] + s[c][k]` for the three channels (a texel modulated by the
/// lighting's multiplier and offset).
#[inline(always)]
pub fn modulate<const W: usize>(
    simd: Simd,
    t: &[[f32; W]; 3],
    m: &[[f32; W]; 3],
    s: &[[f32; W]; 3],
) -> [[f32; W]; 3] {
    let mut out = [[0.0f32; W]; 3];
    #[cfg(target_arch = "x86_64")]
    if W == 8 && simd.0 {
        // SAFETY: as in `line`.
        unsafe {
            for c in 0..3 {
                let v = _mm256_add_ps(
                    _mm256_mul_ps(_mm256_loadu_ps(t[c].as_ptr()), _mm256_loadu_ps(m[c].as_ptr())),
                    _mm256_loadu_ps(s[c].as_ptr()),
                );
                _mm256_storeu_ps(out[c].as_mut_ptr(), v);
            }
        }
        return out;
    }
    for c in 0..3 {
        for k in 0..W {
            out[c][k] = t[c][k] * m[c][k] + s[c][k];
        }
    }
    out
}

/// The pixels `0x00RRGGBB` of unclamped colours `c`: each channel clamped to `[0, 1]`
/// (NaN to 0, as [`super::span::clamp`]), times 255, rounded half to even
/// ([`super::span::to_byte`]).
#[inline(always)]
pub fn pack_rgb<const W: usize>(simd: Simd, c: &[[f32; W]; 3]) -> [u32; W] {
    let mut out = [0u32; W];
    #[cfg(target_arch = "x86_64")]
    if W == 8 && simd.0 {
        // SAFETY: as in `line`.
        unsafe {
            let rgb = _mm256_or_si256(
                _mm256_or_si256(
                    _mm256_slli_epi32::<16>(byte8(&c[0])),
                    _mm256_slli_epi32::<8>(byte8(&c[1])),
                ),
                byte8(&c[2]),
            );
            _mm256_storeu_si256(out.as_mut_ptr().cast::<__m256i>(), rgb);
        }
        return out;
    }
    use super::span::{clamp, to_byte};
    let q = |ch: usize, k: usize| to_byte(clamp(c[ch][k], 0.0, 1.0) * 255.0);
    for k in 0..W {
        out[k] = (q(0, k) << 16) | (q(1, k) << 8) | q(2, k);
    }
    out
}

/// One channel of [`pack_rgb`] in AVX2 registers: `max(v, 0)` gives 0 for NaN and for
/// `v ≤ 0` (its second operand), `min(v, 1)` gives `v` below 1 (`clamp`'s two
/// compares), then `to_byte`'s rounding. A function, not a closure, so that it takes
/// its caller's instruction set when inlined.
///
/// # Safety
///
/// AVX2 enabled in the caller; `ch` at least 8 lanes.
#[cfg(target_arch = "x86_64")]
#[inline(always)]
unsafe fn byte8<const W: usize>(ch: &[f32; W]) -> __m256i {
    // SAFETY: the caller's AVX2 and 8 lanes.
    unsafe {
        let v = _mm256_min_ps(
            _mm256_max_ps(_mm256_loadu_ps(ch.as_ptr()), _mm256_setzero_ps()),
            _mm256_set1_ps(1.0),
        );
        let v = _mm256_add_ps(
            _mm256_mul_ps(v, _mm256_set1_ps(255.0)),
            _mm256_set1_ps(12_582_912.0),
        );
        _mm256_and_si256(_mm256_castps_si256(v), _mm256_set1_epi32(0xFF))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::raster::test_floats::float_in;
    use proptest::prelude::*;

    const P: Simd = Simd::PORTABLE;

    fn bits<const W: usize, const N: usize>(a: &[[f32; W]; N]) -> Vec<u32> {
        a.iter().flatten().map(|v| v.to_bits()).collect()
    }

    /// Any float at all, NaN and infinities included, and values about 0 and 1.
    fn value() -> impl Strategy<Value = f32> {
        prop_oneof![
            any::<f32>(),
            float_in(-2.0, 2.0),
            Just(f32::NAN),
            Just(-0.0),
            Just(1.0),
            Just(0.5 / 255.0),
        ]
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(2000))]

        /// The AVX path gives every operation's bits as the portable loops give them.
        #[test]
        fn avx_lanes_give_the_portable_bits(
            a0 in prop::array::uniform3(value()),
            g in prop::array::uniform3(value()),
            t in prop::array::uniform8(value()),
            m in prop::array::uniform8(value()),
            c in prop::array::uniform8(-20_000_000i32..20_000_000),
            c0 in value(),
        ) {
            let a = Simd::detect();
            prop_assume!(a.avx2());
            prop_assert_eq!(bits(&line::<3, 8>(a, &a0, &g, &t)), bits(&line::<3, 8>(P, &a0, &g, &t)));
            let (mut x, mut y) = ([t, m, t], [t, m, t]);
            add_scaled(a, &mut x, &g, &m);
            add_scaled(P, &mut y, &g, &m);
            prop_assert_eq!(bits(&x), bits(&y));
            scale(a, &mut x, &t);
            scale(P, &mut y, &t);
            prop_assert_eq!(bits(&x), bits(&y));
            prop_assert_eq!(
                bits(&[reciprocal_line(a, &t, g[0], &m)]),
                bits(&[reciprocal_line(P, &t, g[0], &m)])
            );
            prop_assert_eq!(bits(&[centre_offsets(a, &c, c0)]), bits(&[centre_offsets(P, &c, c0)]));
            let (p, q, r) = ([t, m, t], [m, t, m], [m, m, t]);
            prop_assert_eq!(bits(&modulate(a, &p, &q, &r)), bits(&modulate(P, &p, &q, &r)));
            prop_assert_eq!(pack_rgb(a, &p), pack_rgb(P, &p));
        }
    }

    #[test]
    fn pack_rgb_clamps_and_rounds() {
        let c = [
            [-1.0, 0.0, f32::NAN, 2.0],
            [0.5, 1.0, 0.25, 0.0],
            [1.0 / 255.0, 0.0, 0.0, 0.0],
        ];
        assert_eq!(
            pack_rgb::<4>(P, &c),
            [0x0000_8001, 0x0000_ff00, 0x0000_4000, 0x00ff_0000]
        );
    }
}
