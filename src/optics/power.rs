//! The specular power `clamp(x, 0, 1)^n` of the one-light model
//! (`one_light`), chosen once per entity: none when `k_s = 0` ([`NoSpecular`]),
//! repeated squaring for an integer exponent ([`IntPower`], or [`ConstPower`] for the
//! default material's), and `powf` otherwise
//! ([`RealPower`], the lecture's [`spec_power`](super::spec_power)).
//!
//! Design: the choice is a type parameter of the shader, so each entity's loop is
//! monomorphized with its power and nothing is dispatched per pixel; an integer
//! exponent by squaring costs `⌈log₂ n⌉` multiplications where `powf` is a call, and
//! `k_s = 0` (a matte surface) skips the power altogether (517b9ab, b12a21f).
//! Lost: the one-light model's 16-lane power (`PhongOneLight::parts_zmm`) squared in
//! its zmm register instead of through a 16-float array and [`Power::pow_lanes`] (the
//! same bits, a proptest): per-pixel Phong at 1920x1080, 7 alternating rounds, one
//! thread 1.034x the time (fastest frames 1.012x), textured on two 1.02x; `perf` put
//! the 16-lane fill at the same share (65.8, 72.4, 67.6 % against 65.5, 68.4,
//! 68.6 %, runs disturbed by a build): no gain, not kept.

/// `clamp(x, 0, 1)^n`, the specular power, chosen once per entity.
pub trait Power: Copy {
    /// The power of `x` clamped to `[0, 1]` (NaN counts as 0).
    fn pow(self, x: f32) -> f32;

    /// [`Power::pow`] of each lane, in place.
    #[inline(always)]
    fn pow_lanes<const L: usize>(self, x: &mut [f32; L]) {
        for v in x.iter_mut() {
            *v = self.pow(*v);
        }
    }
}

/// An integer exponent by repeated squaring: `⌈log₂ n⌉` multiplications instead of a
/// `powf` call, within a few ulp of it.
#[derive(Debug, Clone, Copy)]
pub struct IntPower(pub u32);

impl Power for IntPower {
    /// The exponent's bits drive the loop, the same for every lane, so each step is one
    /// multiply across all lanes. The same products as [`IntPower::pow`] (so the same
    /// bits), less the two it wastes: the first factor is taken as it is (`1·b` is `b`),
    /// and there is no squaring after the exponent's top bit. For `n = 4` that is two
    /// multiplications where the loop of `pow` takes four: per-pixel Phong on the seed
    /// at 1920x1080, two threads, 5 alternating rounds, 0.974 of the time.
    #[inline(always)]
    fn pow_lanes<const L: usize>(self, x: &mut [f32; L]) {
        let mut e = self.0;
        if e == 0 {
            *x = [1.0; L];
            return;
        }
        let mut base = x.map(|v| crate::raster::span::clamp(v, 0.0, 1.0));
        while e & 1 == 0 {
            for b in base.iter_mut() {
                *b *= *b;
            }
            e >>= 1;
        }
        let mut r = base;
        e >>= 1;
        while e > 0 {
            for b in base.iter_mut() {
                *b *= *b;
            }
            if e & 1 == 1 {
                for (r, b) in r.iter_mut().zip(&base) {
                    *r *= *b;
                }
            }
            e >>= 1;
        }
        *x = r;
    }

    #[inline(always)]
    fn pow(self, x: f32) -> f32 {
        let mut base = crate::raster::span::clamp(x, 0.0, 1.0);
        let mut e = self.0;
        let mut r = 1.0f32;
        while e > 0 {
            if e & 1 == 1 {
                r *= base;
            }
            base *= base;
            e >>= 1;
        }
        r
    }
}

/// [`IntPower`] with the exponent a constant, so that the loop of its
/// [`Power::pow_lanes`] unrolls and no branch is left per pixel: the same bits.
/// `with_one_light!` uses it for [`Material::default`](crate::optics::Material)'s exponent (the
/// lecture's `n = 4`) and [`IntPower`] for the others, as one more instantiation of each
/// fill costs code (about 3 % of the binary's text).
///
/// Measured on the seed's per-pixel Phong at 1920x1080, two threads, 5 alternating
/// rounds: 0.947 of the time with the old loop (0.974 for the new loop without
/// the constant); the teapot 0.930.
#[derive(Debug, Clone, Copy)]
pub struct ConstPower<const N: u32>;

impl<const N: u32> Power for ConstPower<N> {
    #[inline(always)]
    fn pow_lanes<const L: usize>(self, x: &mut [f32; L]) {
        IntPower(N).pow_lanes(x)
    }

    #[inline(always)]
    fn pow(self, x: f32) -> f32 {
        IntPower(N).pow(x)
    }
}

/// No specular term at all (`k_s = 0`): the power is never computed.
#[derive(Debug, Clone, Copy)]
pub struct NoSpecular;

impl Power for NoSpecular {
    #[inline(always)]
    fn pow(self, _: f32) -> f32 {
        0.0
    }
}

/// Any real exponent, through `powf`.
#[derive(Debug, Clone, Copy)]
pub struct RealPower(pub f32);

impl Power for RealPower {
    #[inline(always)]
    fn pow(self, x: f32) -> f32 {
        super::spec_power(x, self.0)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Bases that cover the clamp (below 0, above 1, NaN, infinities), subnormal
    /// results and the interior.
    const XS: [f32; 16] = [
        -1.0,
        -0.0,
        0.0,
        1e-30,
        1e-3,
        0.1,
        0.3,
        0.5,
        0.6875,
        0.9,
        0.999_999,
        1.0,
        1.5,
        f32::NAN,
        f32::INFINITY,
        f32::NEG_INFINITY,
    ];

    #[test]
    fn the_lanes_are_the_scalar_power_bit_for_bit() {
        for n in 0..=1024 {
            let mut lanes = XS;
            IntPower(n).pow_lanes(&mut lanes);
            for (x, got) in XS.iter().zip(lanes) {
                let want = IntPower(n).pow(*x);
                assert_eq!(got.to_bits(), want.to_bits(), "{x}^{n}");
            }
        }
    }

    #[test]
    fn the_constant_exponent_is_the_integer_one() {
        fn same<const N: u32>() {
            let (mut c, mut i) = (XS, XS);
            ConstPower::<N>.pow_lanes(&mut c);
            IntPower(N).pow_lanes(&mut i);
            assert_eq!(c.map(f32::to_bits), i.map(f32::to_bits), "n = {N}");
            for x in XS {
                assert_eq!(ConstPower::<N>.pow(x).to_bits(), IntPower(N).pow(x).to_bits());
            }
        }
        same::<0>();
        same::<1>();
        same::<4>();
        same::<7>();
        same::<1024>();
    }

    #[test]
    fn small_exponents_are_the_products() {
        let x = 0.8f32;
        assert_eq!(IntPower(1).pow(x), x);
        assert_eq!(IntPower(4).pow(x), (x * x) * (x * x));
        assert_eq!(IntPower(5).pow(x), x * ((x * x) * (x * x)));
        assert_eq!(IntPower(0).pow(f32::NAN), 1.0);
        let mut l = [x, 2.0, -3.0, f32::NAN];
        IntPower(3).pow_lanes(&mut l);
        assert_eq!(l, [x * (x * x), 1.0, 0.0, 0.0]);
    }
}
