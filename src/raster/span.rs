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

/// One colour for the whole triangle (flat shading).
#[derive(Debug, Clone, Copy)]
pub struct ConstantShader(pub u32);

impl PixelShader<0> for ConstantShader {
    #[inline(always)]
    fn shade(&self, _: &[f32; 0]) -> u32 {
        self.0
    }
}

/// Interpolated colour (Gouraud), clamped per channel to the range of the triangle's
/// vertex colours, so that no rounding on a thin or long triangle can leave it.
#[derive(Debug, Clone, Copy)]
pub struct GouraudShader {
    /// Per-channel lower bound (the smallest vertex value, ≥ 0).
    pub lo: [f32; 3],
    /// Per-channel upper bound (the largest vertex value, ≤ 1).
    pub hi: [f32; 3],
}

impl GouraudShader {
    /// Bounds from three vertex colours, each channel clamped to `[0, 1]`.
    #[inline]
    pub fn new(c: [[f32; 3]; 3]) -> Self {
        let mut lo = [0.0; 3];
        let mut hi = [0.0; 3];
        for k in 0..3 {
            lo[k] = c[0][k].min(c[1][k]).min(c[2][k]).max(0.0).min(1.0);
            hi[k] = c[0][k].max(c[1][k]).max(c[2][k]).max(0.0).min(1.0);
        }
        GouraudShader { lo, hi }
    }
}

impl PixelShader<3> for GouraudShader {
    #[inline(always)]
    fn shade(&self, a: &[f32; 3]) -> u32 {
        let q = |k: usize| (a[k].max(self.lo[k]).min(self.hi[k]) * 255.0 + 0.5) as u32;
        (q(0) << 16) | (q(1) << 8) | q(2)
    }
}

/// Depth-tests and shades pixels `i0..i1` of row `j`; `color` and `depth` are that row's
/// slices for exactly those columns. `PERSP` divides attributes by the interpolated
/// `1/w`. Returns the number of pixels written.
#[inline(always)]
pub fn shade_span<const N: usize, const PERSP: bool, S: PixelShader<N>>(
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
    let mut written = 0;
    for (k, (c, d)) in color.iter_mut().zip(depth.iter_mut()).enumerate() {
        let kf = k as f32;
        let z = z0 + dz * kf;
        if z < *d {
            *d = z;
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
            *c = shader.shade(&a);
            written += 1;
        }
    }
    written
}
