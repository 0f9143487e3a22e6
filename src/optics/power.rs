//! The specular power `clamp(x, 0, 1)^n` of the one-light model
//! (`one_light`), chosen once per entity: none when `k_s = 0` ([`NoSpecular`]),
//! repeated squaring for an integer exponent ([`IntPower`]), and `powf` otherwise
//! ([`RealPower`], the lecture's [`spec_power`](super::spec_power)).
//!
//! Design: the choice is a type parameter of the shader, so each entity's loop is
//! monomorphized with its power and nothing is dispatched per pixel; an integer
//! exponent by squaring costs `⌈log₂ n⌉` multiplications where `powf` is a call, and
//! `k_s = 0` (a matte surface) skips the power altogether (517b9ab, b12a21f).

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
    /// multiply across all lanes.
    #[inline(always)]
    fn pow_lanes<const L: usize>(self, x: &mut [f32; L]) {
        let mut base = x.map(|v| crate::raster::span::clamp(v, 0.0, 1.0));
        let mut r = [1.0f32; L];
        let mut e = self.0;
        while e > 0 {
            if e & 1 == 1 {
                for (r, b) in r.iter_mut().zip(&base) {
                    *r *= *b;
                }
            }
            for b in base.iter_mut() {
                *b *= *b;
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
