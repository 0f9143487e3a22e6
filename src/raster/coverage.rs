//! The sample walk: which samples of each pixel row a triangle covers, for
//! multisampling ([`crate::Samples`]: `S` sub-rows per pixel row, sub-row `s` at
//! `y_s = j + (s + ½)/S`, its sample at `x = i + x_s` with `x_s = (π(s) + ½)/S`).
//!
//! The fill rule of [`crate::raster`] at sample positions: sub-row `s` is covered where
//! `y_top ≤ y_s < y_bottom`, and its sample in column `i` where `x_left(y_s) ≤ i + x_s <
//! x_right(y_s)`, i.e. columns `[⌈x_left − x_s⌉, ⌈x_right − x_s⌉)`. The crossings are
//! evaluated from each edge's upper endpoint, `x = x_top + (y_s − y_top)·dx/dy`, exactly
//! as [`super::scan`] does for pixel centres, so two triangles sharing an edge compute
//! bit-identical crossings, and the two sides of a shared edge take complementary
//! columns of the same function: each sample on a shared edge is covered exactly once
//! (property tests in `tests/watertight.rs`). `y_s` and `x_s` are dyadic, so the sample
//! positions themselves are exact.

use super::scan::{plane_setup, sort_by_y};
use super::{Scissor, ScreenVertex, Setup};
use crate::samples::Samples;

/// One triangle's sample walk, `S` samples per pixel: [`SampleWalk::row`] gives each
/// pixel row's per-sub-row column spans. Begun by [`begin_samples`].
#[derive(Debug, Clone, Copy)]
pub struct SampleWalk<const S: usize> {
    order: [usize; 3],
    e: [f32; 4],
    area: f32,
    x0: f32,
    y0: f32,
    x1: f32,
    y1: f32,
    y2: f32,
    s01: f32,
    s02: f32,
    s12: f32,
    /// Sub-row offsets `(s + ½)/S`.
    dy: [f32; S],
    /// Sample x offsets `(π(s) + ½)/S`.
    dx: [f32; S],
    width: f32,
    rows: [usize; 2],
}

/// The sample offsets of `S` samples: `([x_s], [y_s])` within the pixel (the pixel
/// centre for a count [`Samples`] does not have).
pub fn offsets<const S: usize>() -> ([f32; S], [f32; S]) {
    let samples = Samples::try_from(S as u32).unwrap_or_default();
    let pos: [[f32; 2]; S] = std::array::from_fn(|s| {
        if samples.count() as usize == S {
            samples.position(s)
        } else {
            [0.5, 0.5]
        }
    });
    (pos.map(|p| p[0]), pos.map(|p| p[1]))
}

/// [`offsets`], computed once per count (a frame asks for them per triangle).
#[inline(always)]
fn offsets_cached<const S: usize>() -> ([f32; S], [f32; S]) {
    match S {
        4 => cached(&OFFSETS_4),
        8 => cached(&OFFSETS_8),
        16 => cached(&OFFSETS_16),
        _ => offsets::<S>(),
    }
}

static OFFSETS_4: std::sync::OnceLock<[[f32; 16]; 2]> = std::sync::OnceLock::new();
static OFFSETS_8: std::sync::OnceLock<[[f32; 16]; 2]> = std::sync::OnceLock::new();
static OFFSETS_16: std::sync::OnceLock<[[f32; 16]; 2]> = std::sync::OnceLock::new();

/// The first `S` offsets of a table filled once.
#[inline(always)]
fn cached<const S: usize>(table: &std::sync::OnceLock<[[f32; 16]; 2]>) -> ([f32; S], [f32; S]) {
    let t = table.get_or_init(|| {
        let (x, y) = offsets::<S>();
        let mut t = [[0.5; 16]; 2];
        t[0][..S].copy_from_slice(&x);
        t[1][..S].copy_from_slice(&y);
        t
    });
    (std::array::from_fn(|s| t[0][s]), std::array::from_fn(|s| t[1][s]))
}

/// `⌊v⌋` for `v` already clamped to `[−1, 2²⁴]`, without the libm call `floor` is on
/// baseline x86-64.
#[inline(always)]
fn floor_clamped(v: f32) -> i64 {
    ((v + 1.0) as i64) - 1
}

/// Whether the samples of a triangle with extent `[xmin, xmax] × [ymin, ymax]` may touch
/// rows `row0..row1` and columns `0..width` at all (a cheap test before any set-up).
#[inline(always)]
pub fn may_cover(xmin: f32, xmax: f32, ymin: f32, ymax: f32, scissor: Scissor) -> bool {
    xmax > 0.0 && xmin < scissor.width as f32 && ymax > scissor.row0 as f32 && ymin < scissor.row1 as f32
}

/// `⌈x⌉` clamped to `[0, width]` (NaN to 0), for `x` a crossing minus a sample offset:
/// clamped first (by compares), then truncated and raised where it fell short, without
/// the libm call `ceil` is on baseline x86-64.
#[inline(always)]
fn column(x: f32, width: f32) -> i32 {
    let t = super::span::clamp(x, 0.0, width);
    // SAFETY: `t` is finite and within `[0, width]`, and `width < 2³¹`.
    let i = unsafe { t.to_int_unchecked::<i32>() };
    i + i32::from((i as f32) < t)
}

/// Begins the sample walk of triangle `v` (any winding) inside `scissor`, or `None` when
/// it is degenerate (zero or non-finite area) or its extent misses the scissor.
#[inline(always)]
pub fn begin_samples<const N: usize, const S: usize>(
    v: &[ScreenVertex<N>; 3],
    scissor: Scissor,
) -> Option<SampleWalk<S>> {
    let o = sort_by_y(v);
    let (a, b, c) = (&v[o[0]], &v[o[1]], &v[o[2]]);
    let (x0, y0, x1, y1, x2, y2) = (a.x, a.y, b.x, b.y, c.x, c.y);
    let (e1x, e1y, e2x, e2y) = (x1 - x0, y1 - y0, x2 - x0, y2 - y0);
    let area = e1x * e2y - e2x * e1y;
    if !(area.abs() > 0.0 && area.is_finite()) {
        return None;
    }
    let width = scissor.width as f32;
    let (xmin, xmax) = (x0.min(x1).min(x2), x0.max(x1).max(x2));
    if !(xmax > 0.0 && xmin < width) {
        return None;
    }
    // Rows `[⌊y0⌋, ⌊y2⌋ + 1)`: every row with a sub-row in `[y0, y2)` (and perhaps one
    // without, whose spans come out empty); clamped as floats before the conversion.
    let clamp_row = |y: f32| floor_clamped(super::span::clamp(y, -1.0, scissor.row1 as f32 + 1.0));
    let r0 = clamp_row(y0).max(scissor.row0 as i64);
    let r1 = (clamp_row(y2) + 1).min(scissor.row1 as i64);
    if r0 >= r1 {
        return None;
    }
    let slope = |dx: f32, dy: f32| if dy > 0.0 { dx / dy } else { 0.0 };
    let (dx, dy) = offsets_cached::<S>();
    Some(SampleWalk {
        order: o,
        e: [e1x, e1y, e2x, e2y],
        area,
        x0,
        y0,
        x1,
        y1,
        y2,
        s01: slope(e1x, e1y),
        s02: slope(e2x, e2y),
        s12: slope(x2 - x1, y2 - y1),
        dy,
        dx,
        width,
        rows: [r0 as usize, r1 as usize],
    })
}

impl<const S: usize> SampleWalk<S> {
    /// The pixel rows `[first, end)` to walk (within the scissor).
    #[inline(always)]
    pub fn rows(&self) -> [usize; 2] {
        self.rows
    }

    /// The sample x offsets `x_s`.
    #[inline(always)]
    pub fn x_offsets(&self) -> &[f32; S] {
        &self.dx
    }

    /// The sub-row y offsets.
    #[inline(always)]
    pub fn y_offsets(&self) -> &[f32; S] {
        &self.dy
    }

    /// The covered columns of each sub-row of pixel row `j`: `[first, end)` per sample
    /// (empty where `first >= end`), within `0..width`. Plain loops over the lanes, the
    /// left and right edges picked by bit selection (no branch per lane), so that the
    /// sub-rows are computed together in SIMD registers.
    #[inline(always)]
    pub fn row(&self, j: usize) -> [[i32; S]; 2] {
        let base = (j as u32) as f32;
        let (x0, y0, x1, y1, y2) = (self.x0, self.y0, self.x1, self.y1, self.y2);
        let right_long = u32::from(self.area < 0.0).wrapping_neg();
        let w = self.width;
        let mut first = [0i32; S];
        let mut end = [0i32; S];
        for s in 0..S {
            let y = base + self.dy[s];
            let long = x0 + (y - y0) * self.s02;
            let upper = x0 + (y - y0) * self.s01;
            let lower = x1 + (y - y1) * self.s12;
            let short = if y < y1 { upper } else { lower };
            let pick =
                |m: u32, a: f32, b: f32| f32::from_bits(super::span::select(m, a.to_bits(), b.to_bits()));
            let xl = pick(right_long, short, long);
            let xr = pick(right_long, long, short);
            let live = u32::from(y0 <= y && y < y2).wrapping_neg();
            first[s] = column(xl - self.dx[s], w);
            end[s] = super::span::select(live, column(xr - self.dx[s], w) as u32, 0) as i32;
        }
        [first, end]
    }

    /// The plane equations of `v`, the triangle this walk was begun for: the same
    /// numbers as [`super::Walk::setup`], so a pixel is shaded alike with or without
    /// samples.
    #[inline(always)]
    pub fn setup<const N: usize>(&self, v: &[ScreenVertex<N>; 3]) -> Setup<N> {
        plane_setup(v, self.order, self.e, self.area)
    }
}

/// The spans of row `j` folded into what a writer needs: the outer span `[min first,
/// max end)` of the sub-rows that have one, and the inner span `[max first, min end)`
/// (every sample covered; `[max end, max end)` when that is empty, so the edge pixels
/// are always `[outer₀, inner₀) ∪ [inner₁, outer₁)`). `None` when no sub-row
/// has a span.
#[inline(always)]
pub fn fold_spans<const S: usize>([first, end]: &[[i32; S]; 2]) -> Option<([i32; 2], [i32; 2])> {
    let (mut o0, mut o1, mut i0, mut i1) = (i32::MAX, i32::MIN, i32::MIN, i32::MAX);
    for s in 0..S {
        let live = first[s] < end[s];
        o0 = if live { o0.min(first[s]) } else { o0 };
        o1 = if live { o1.max(end[s]) } else { o1 };
        i0 = i0.max(first[s]);
        i1 = i1.min(if live { end[s] } else { i32::MIN });
    }
    if o0 >= o1 {
        return None;
    }
    let inner = if i0 < i1 { [i0, i1] } else { [o1, o1] };
    Some(([o0, o1], inner))
}

/// The samples of column `i` that the spans cover, as a mask (bit `s` for sub-row `s`).
#[inline(always)]
pub fn sample_mask<const S: usize>([first, end]: &[[i32; S]; 2], i: i32) -> u32 {
    let mut m = 0;
    for s in 0..S {
        m |= u32::from(first[s] <= i && i < end[s]) << s;
    }
    m
}

#[cfg(test)]
mod tests {
    use super::*;

    fn v(x: f32, y: f32) -> ScreenVertex<0> {
        ScreenVertex {
            x,
            y,
            z: 0.5,
            inv_w: 1.0,
            attrs: [],
        }
    }

    /// The samples a triangle covers in a `w × h` image, counted per sample.
    fn covered<const S: usize>(t: [ScreenVertex<0>; 3], w: usize, h: usize) -> Vec<u8> {
        let mut n = vec![0u8; w * h * S];
        let scissor = Scissor {
            width: w,
            row0: 0,
            row1: h,
        };
        if let Some(walk) = begin_samples::<0, S>(&t, scissor) {
            let [r0, r1] = walk.rows();
            for j in r0..r1 {
                let spans = walk.row(j);
                for s in 0..S {
                    for i in spans[0][s].max(0)..spans[1][s] {
                        n[(j * w + i as usize) * S + s] += 1;
                    }
                }
            }
        }
        n
    }

    /// Two triangles sharing a diagonal: no sample covered twice, and about the quad's
    /// area in samples.
    #[test]
    fn samples_inside_a_square_of_two_triangles_are_covered_once() {
        let (a, b, c, d) = (v(0.25, 0.75), v(5.5, 0.5), v(6.0, 5.25), v(0.5, 4.0));
        let (t1, t2) = (covered::<16>([a, b, c], 8, 8), covered::<16>([a, c, d], 8, 8));
        let total: usize = t1.iter().zip(&t2).map(|(x, y)| usize::from(x + y)).sum();
        assert!(t1.iter().zip(&t2).all(|(x, y)| x + y <= 1));
        // The quad's area is 21.3125 pixels: 16 samples a pixel, give or take an edge.
        assert!((total as f32 / 16.0 - 21.3125).abs() < 1.0, "{total}");
    }

    #[test]
    fn a_sub_pixel_triangle_between_centres_still_covers_samples() {
        // No pixel centre inside, but samples of pixel (2, 2).
        let t = covered::<16>([v(2.05, 2.05), v(2.45, 2.1), v(2.1, 2.45)], 4, 4);
        assert!(t.contains(&1));
        assert!(t.iter().all(|&c| c <= 1));
    }

    #[test]
    fn folded_spans() {
        let spans = [[2, 3, 1, 2], [6, 5, 7, 6]];
        assert_eq!(fold_spans::<4>(&spans), Some(([1, 7], [3, 5])));
        assert_eq!(sample_mask::<4>(&spans, 2), 0b1101);
        // An empty sub-row: the inner span is empty, the outer one the others'.
        let spans = [[2, 3, 0, 2], [6, 5, 0, 6]];
        let (o, i) = fold_spans::<4>(&spans).unwrap();
        assert_eq!((o, i), ([2, 6], [6, 6]));
        assert_eq!(fold_spans::<4>(&[[0; 4], [0; 4]]), None);
    }
}
