//! Span writers: the per-pixel loop. One span is a run of pixels on one row; the
//! shader is a type parameter, so each shading mode gets its own loop with the shading
//! inlined and no branch on the mode inside it.

use super::Setup;

/// Turns interpolated attributes into a packed `0x00RRGGBB` pixel. Implementations are
/// small structs built once per triangle.
pub trait PixelShader<const N: usize> {
    /// The colour for attributes `a` (already divided by the interpolated `1/w`).
    fn shade(&self, a: &[f32; N]) -> u32;
}

/// Interpolated colour (Gouraud), clamped per channel to the range of the triangle's
/// vertex colours, so that no rounding on a thin or long triangle can leave it.
#[derive(Debug, Clone, Copy)]
pub struct GouraudShader {
    /// Per-channel lower bound in 8-bit steps: 255 × the smallest vertex value, clamped
    /// to `[0, 255]`.
    pub lo: [f32; 3],
    /// Per-channel upper bound in 8-bit steps: 255 × the largest vertex value, clamped to
    /// `[0, 255]`.
    pub hi: [f32; 3],
}

impl GouraudShader {
    /// Bounds from three vertex colours (in `[0, 1]` units), each channel clamped to
    /// `[0, 1]` and scaled to 8-bit steps once per triangle, not per span.
    #[inline]
    pub fn new(c: [[f32; 3]; 3]) -> Self {
        let mut lo = [0.0; 3];
        let mut hi = [0.0; 3];
        for k in 0..3 {
            lo[k] = c[0][k].min(c[1][k]).min(c[2][k]).max(0.0).min(1.0) * 255.0;
            hi[k] = c[0][k].max(c[1][k]).max(c[2][k]).max(0.0).min(1.0) * 255.0;
        }
        GouraudShader { lo, hi }
    }
}

impl PixelShader<3> for GouraudShader {
    #[inline(always)]
    fn shade(&self, a: &[f32; 3]) -> u32 {
        let q = |k: usize| (clamp(a[k] * 255.0, self.lo[k], self.hi[k]) + 0.5) as u32;
        (q(0) << 16) | (q(1) << 8) | q(2)
    }
}

/// Depth-tests and shades pixels `i0..i1` of row `j`; `color` and `depth` are that row's
/// slices for exactly those columns. `PERSP` divides attributes by the interpolated
/// `1/w`. Returns the number of pixels written. The general span: the shader runs only
/// for pixels that pass the depth test (Phong, where shading dominates). Without
/// `DEPTH` every pixel is shaded and `depth` is not touched (it may be empty).
#[inline(always)]
pub fn shade_span<const N: usize, const PERSP: bool, const DEPTH: bool, S: PixelShader<N>>(
    setup: &Setup<N>,
    j: usize,
    i0: usize,
    color: &mut [u32],
    depth: &mut [f32],
    shader: &S,
) -> u32 {
    let xc = i0 as f32 + 0.5;
    let yc = j as f32 + 0.5;
    let z0 = setup.eval(setup.z, xc, yc);
    let dz = setup.z[1];
    let w0 = setup.eval(setup.inv_w, xc, yc);
    let dw = setup.inv_w[1];
    let a0 = setup.attrs_at(xc, yc);
    let attrs = |kf: f32| {
        let mut a = a0;
        for n in 0..N {
            a[n] += setup.dadx[n] * kf;
        }
        if PERSP {
            let w = 1.0 / (w0 + dw * kf);
            for v in &mut a {
                *v *= w;
            }
        }
        a
    };
    if !DEPTH {
        for (k, c) in color.iter_mut().enumerate() {
            *c = shader.shade(&attrs(k as f32));
        }
        return color.len() as u32;
    }
    let mut written = 0;
    for (k, (c, d)) in color.iter_mut().zip(depth.iter_mut()).enumerate() {
        let kf = k as f32;
        let z = z0 + dz * kf;
        if z < *d {
            *d = z;
            *c = shader.shade(&attrs(kf));
            written += 1;
        }
    }
    written
}

/// One colour for a whole span (flat shading). With `DEPTH` the pixels are depth-tested
/// (branch-free, so the loop vectorizes); without it every pixel is written and the
/// depth buffer is not touched (`depth` may then be empty).
#[inline(always)]
pub fn flat_span<const DEPTH: bool>(
    setup: &Setup<0>,
    j: usize,
    i0: usize,
    color: &mut [u32],
    depth: &mut [f32],
    value: u32,
) -> u32 {
    if !DEPTH {
        color.fill(value);
        return color.len() as u32;
    }
    let (xc, yc) = (i0 as f32 + 0.5, j as f32 + 0.5);
    let z0 = setup.eval(setup.z, xc, yc);
    let dz = setup.z[1];
    let mut written = 0;
    for (k, (c, d)) in (0i32..).zip(color.iter_mut().zip(depth.iter_mut())) {
        let z = z0 + dz * k as f32;
        let pass = z < *d;
        *d = if pass { z } else { *d };
        *c = if pass { value } else { *c };
        written += pass as u32;
    }
    written
}

/// Gouraud span: colour interpolated linearly (orthographic) or perspective-correct
/// (`PERSP`), clamped to the triangle's vertex-colour range, rounded to 8 bits. Branch
/// free per pixel: the colour is computed for every pixel and selected by the depth test,
/// which lets the compiler vectorize the loop.
#[inline(always)]
pub fn gouraud_span<const PERSP: bool, const DEPTH: bool>(
    setup: &Setup<3>,
    j: usize,
    i0: usize,
    color: &mut [u32],
    depth: &mut [f32],
    shader: &GouraudShader,
) -> u32 {
    let (xc, yc) = (i0 as f32 + 0.5, j as f32 + 0.5);
    let z0 = setup.eval(setup.z, xc, yc);
    let dz = setup.z[1];
    let w0 = setup.eval(setup.inv_w, xc, yc);
    let dw = setup.inv_w[1];
    let a0 = setup.attrs_at(xc, yc);
    let d = setup.dadx;
    // Attributes scaled to 8-bit steps per span (the bounds already are, per triangle).
    let (lo, hi) = (shader.lo, shader.hi);
    let (a0, d) = (a0.map(|v| v * 255.0), d.map(|v| v * 255.0));
    let px = |kf: f32| -> u32 {
        let mut a = [a0[0] + d[0] * kf, a0[1] + d[1] * kf, a0[2] + d[2] * kf];
        if PERSP {
            let w = 1.0 / (w0 + dw * kf);
            for v in &mut a {
                *v *= w;
            }
        }
        let q = |k: usize| to_byte(clamp(a[k], lo[k], hi[k]));
        (q(0) << 16) | (q(1) << 8) | q(2)
    };
    // An i32 induction variable: its conversion to f32 vectorizes, a float counter
    // (a loop-carried add) or a usize one does not.
    if !DEPTH {
        for (k, c) in (0i32..).zip(color.iter_mut()) {
            *c = px(k as f32);
        }
        return color.len() as u32;
    }
    let mut written = 0;
    for (k, (c, dd)) in (0i32..).zip(color.iter_mut().zip(depth.iter_mut())) {
        let kf = k as f32;
        let z = z0 + dz * kf;
        let pass = z < *dd;
        let v = px(kf);
        *dd = if pass { z } else { *dd };
        *c = if pass { v } else { *c };
        written += pass as u32;
    }
    written
}

/// `v` clamped to `[lo, hi]`, NaN to `lo`: plain compares, which map to single
/// `maxss`/`minss` (and vectorize), unlike `f32::max`'s NaN handling.
#[inline(always)]
pub fn clamp(v: f32, lo: f32, hi: f32) -> f32 {
    let v = if v > lo { v } else { lo };
    if v < hi {
        v
    } else {
        hi
    }
}

/// `round(v)` for `v` in `[0, 255]`, as an integer, without a float-to-int conversion:
/// adding `1.5·2²³` puts the rounded value in the low mantissa bits (round half to
/// even, which differs from `floor(v + 0.5)` only at exact ties). Branch-free and
/// vectorizable on plain SSE2, unlike `as u32`, which must saturate.
#[inline(always)]
pub fn to_byte(v: f32) -> u32 {
    (v + 12_582_912.0).to_bits() & 0xFF
}
