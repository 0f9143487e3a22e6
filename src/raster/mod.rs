//! Scan conversion over plain slices: clipping, triangle set-up, the scanline walk and
//! the span writers. Nothing here knows of the ECS or of lighting; shading arrives as a
//! [`PixelShader`] chosen once per triangle and monomorphized, so the per-pixel loop has
//! no dynamic dispatch and allocates nothing.
//!
//! Conventions (screen space): x grows to the right, y downwards, row 0 is the top; the
//! centre of pixel `(i, j)` is `(i + 0.5, j + 0.5)`; depth `z` is in `[0, 1]`, smaller
//! is nearer.
//!
//! Design: a scanline walk with edges evaluated directly per row from their *upper*
//! endpoint (`x = x_top + (y − y_top)·dx/dy`) rather than stepped incrementally, so two
//! triangles sharing an edge compute bit-identical crossings and the fill rule below is
//! exact in floating point, with no fixed-point snapping. Attributes are evaluated from
//! plane equations: once per row, `a_row = a₀ + ∂a/∂y·(y_c − y₀)`, then at pixel `i`
//! `a_row + ∂a/∂x·(i + ½ − x₀)`: one multiply-add per attribute, a value that depends on
//! the pixel alone (not on where its span starts), and no accumulated drift over long
//! spans. The span writers work in fixed-width chunks of lanes inside the span, with no
//! scalar tail loop (see [`span::write_span`] and [`span::depth_span`]).
//!
//! Fill rule (top-left): a pixel is covered when its centre is inside the triangle, or on
//! a left edge, or on a horizontal top edge; centres on right or bottom edges belong to
//! the neighbour. So rows with `y_top ≤ y_c < y_bottom` and columns with
//! `x_left ≤ x_c < x_right` are filled.

pub mod clip;
pub mod coverage;
pub mod lanes;
pub mod masked;
pub mod multisample;
pub mod packed;
pub mod packed_zmm;
pub mod scan;
pub mod span;
pub mod tiny;

/// Float strategies for the raster module's property tests.
#[cfg(test)]
pub(crate) mod test_floats {
    use proptest::prelude::*;

    /// `lo..hi` in 2²⁴ even steps, drawn from integers. proptest 1.12's own `f32` range
    /// sampler can fail a debug assertion inside it on some seeds (`self.low − result <
    /// initial.step`, seen once in CI on `0.2f32..3.0`-like ranges), which failed a
    /// test for no fault of the code under it.
    pub(crate) fn float_in(lo: f32, hi: f32) -> impl Strategy<Value = f32> + Clone {
        (0u32..1 << 24).prop_map(move |k| lo + (hi - lo) * (k as f32 / (1u32 << 24) as f32))
    }

    /// [`float_in`] for `f64`, in 2⁵³ steps.
    pub(crate) fn float64_in(lo: f64, hi: f64) -> impl Strategy<Value = f64> + Clone {
        (0u64..1 << 53).prop_map(move |k| lo + (hi - lo) * (k as f64 / (1u64 << 53) as f64))
    }
}

// The whole set is public with `internals` (property tests and benches reach it there).
#[cfg_attr(not(feature = "internals"), allow(unused_imports))]
pub use clip::{
    clip_to_screen_xy, clip_triangle, outcode, to_screen, ClipPolygon, ClipVertex, Clipped, GUARD_BAND,
};
#[cfg_attr(not(feature = "internals"), allow(unused_imports))]
pub use scan::{begin_triangle, has_column_centre, row_range, scan_triangle, Scan, Setup, Walk};
#[cfg_attr(not(feature = "internals"), allow(unused_imports))]
pub use span::{
    depth_span, flat_span, gouraud_span, shade_span, write_span, Chunk, GouraudChunk, GouraudShader,
    PixelShader, Solid, CHUNK,
};

/// A vertex after projection: screen position, depth, `1/w` and `N` attributes (already
/// multiplied by `1/w` under perspective, so they interpolate linearly on screen).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ScreenVertex<const N: usize> {
    /// Screen x in pixels.
    pub x: f32,
    /// Screen y in pixels (downwards).
    pub y: f32,
    /// Depth in `[0, 1]`.
    pub z: f32,
    /// `1/w` of the clip-space position (1 for an orthographic camera).
    pub inv_w: f32,
    /// Attributes (colour, normal, position…), premultiplied by `inv_w`.
    pub attrs: [f32; N],
}

/// The rows and columns a fill may touch: columns `0..width`, rows `row0..row1`.
/// A thread that owns a band of rows passes its band here.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Scissor {
    /// Image width in pixels.
    pub width: usize,
    /// First row (inclusive).
    pub row0: usize,
    /// Last row (exclusive).
    pub row1: usize,
}
