//! The fill's multisampled triangles: the per-triangle fill that [`super::fill`] uses
//! when its band has a [`Multisample`] storage, choosing the sample count and the
//! storage once per triangle (a match on two small enums, into monomorphized writers of
//! [`crate::raster::multisample`]), and the colour rows of the general per-pixel shader
//! ([`ShaderRows`]), which the single-sample fill runs through its span writer.

use super::fill::Band;
use super::{FrameStats, RenderCache};
use crate::framebuffer::Rect;
use crate::raster::masked::{RowChunks, Written};
use crate::raster::multisample::{fill_coverage, fill_samples, Multisample, Storage};
use crate::raster::span::Chunk;
use crate::raster::{PixelShader, ScreenVertex, Setup};
use crate::samples::Samples;

/// Fills screen triangle `s` into the multisampled storage of `band` with the colours
/// of `rows` (nothing when the band has none).
#[inline(always)]
pub(super) fn fill<const N: usize, const W: usize, R: RowChunks<N, W>>(
    s: &[ScreenVertex<N>; 3],
    band: &mut Band<'_>,
    stats: &mut FrameStats,
    rows: &R,
) {
    let Band {
        scissor, touched, aa, ..
    } = band;
    let Some(Multisample { samples, storage }) = aa else {
        return;
    };
    let scissor = *scissor;
    let w: Written = match (samples, storage) {
        (Samples::X1, _) => return,
        (Samples::X4, Storage::Coverage(c)) => fill_coverage::<N, W, 4, R>(s, c, scissor, rows),
        (Samples::X8, Storage::Coverage(c)) => fill_coverage::<N, W, 8, R>(s, c, scissor, rows),
        (Samples::X16, Storage::Coverage(c)) => fill_coverage::<N, W, 16, R>(s, c, scissor, rows),
        (Samples::X4, Storage::Samples(t)) => fill_samples::<N, W, 4, R>(s, t, scissor, rows),
        (Samples::X8, Storage::Samples(t)) => fill_samples::<N, W, 8, R>(s, t, scissor, rows),
        (Samples::X16, Storage::Samples(t)) => fill_samples::<N, W, 16, R>(s, t, scissor, rows),
    };
    stats.pixels_written += w.pixels;
    let [x0, x1, y0, y1] = w.rect;
    if y0 < y1 {
        *touched = touched.union(Rect { x0, y0, x1, y1 });
    }
}

/// Whether the multisampled pass of `band` may pass over face `tri` of `prep` (`cut`:
/// flagged for clipping) before any set-up: the coverage storage's pass touches only
/// the marked pixels, and no marked tile lies under the face's bounding box. Never for
/// the per-sample storage or a cut face.
#[inline(always)]
pub(super) fn passes_over(band: &Band<'_>, prep: &RenderCache, tri: [u32; 3], cut: bool) -> bool {
    match &band.aa {
        Some(Multisample {
            storage: Storage::Coverage(c),
            ..
        }) if !cut => {
            let [a, b, d] = tri.map(|k| prep.screen[k as usize]);
            !c.marks_near([a[0], a[1], b[0], b[1], d[0], d[1]], band.scissor)
        }
        _ => false,
    }
}

/// The rows of a general [`PixelShader`] (any lights, perspective-correct with
/// `PERSP`) as colour chunks of one pixel: the colour of pixel `i` of row `j` computed
/// exactly as [`crate::raster::shade_span`] computes it.
#[derive(Debug, Clone, Copy)]
pub(super) struct ShaderRows<'a, const PERSP: bool, S>(pub &'a S);

/// One row of [`ShaderRows`].
#[derive(Debug, Clone, Copy)]
pub(super) struct ShaderRow<'a, const N: usize, const PERSP: bool, S> {
    ar: [f32; N],
    dadx: [f32; N],
    wr: f32,
    dw: f32,
    x0: f32,
    shader: &'a S,
}

impl<'a, const N: usize, const PERSP: bool, S: PixelShader<N>> RowChunks<N, 1> for ShaderRows<'a, PERSP, S> {
    type Row = ShaderRow<'a, N, PERSP, S>;
    #[inline(always)]
    fn row(&self, setup: &Setup<N>, j: usize) -> Self::Row {
        ShaderRow {
            ar: setup.row_attrs(j),
            dadx: setup.dadx,
            wr: setup.row_plane(setup.inv_w, j),
            dw: setup.inv_w[1],
            x0: setup.x0,
            shader: self.0,
        }
    }
}

impl<const N: usize, const PERSP: bool, S: PixelShader<N>> Chunk<1> for ShaderRow<'_, N, PERSP, S> {
    #[inline(always)]
    fn colors(&self, i: usize) -> [u32; 1] {
        // The arithmetic of `shade_span`, in its order.
        let x = (i as f32 + 0.5) - self.x0;
        let mut a = self.ar;
        for n in 0..N {
            a[n] += self.dadx[n] * x;
        }
        if PERSP {
            let w = 1.0 / (self.wr + self.dw * x);
            for v in &mut a {
                *v *= w;
            }
        }
        [self.shader.shade(&a)]
    }
}
