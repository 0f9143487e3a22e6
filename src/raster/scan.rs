//! Triangle set-up and the scanline walk (see the module doc of [`crate::raster`] for the
//! fill rule and why edges are evaluated per row).
//!
//! ## Design notes
//! - Chosen: the walk computes four rows' edge crossings per step (Gouraud 1080p, one
//!   thread, 3.54 → 3.28 ms), and a triangle's plane equations only once it has a span: a
//!   third of the triangles of a 512x256 sphere at 640x480 (1.66 M of 5 M `raster` calls)
//!   cover no pixel centre, so their set-up was wasted (159.4 against 166.1 M
//!   instructions a frame).

use super::{Scissor, ScreenVertex};

/// Plane equations of a triangle's interpolants, relative to its top vertex `(x0, y0)`:
/// `q(x, y) = q0 + dq/dx·(x − x0) + dq/dy·(y − y0)`.
#[derive(Debug, Clone, Copy)]
pub struct Setup<const N: usize> {
    /// Reference point x (the top vertex).
    pub x0: f32,
    /// Reference point y.
    pub y0: f32,
    /// Depth at the reference point and its gradient.
    pub z: [f32; 3],
    /// `1/w` at the reference point and its gradient.
    pub inv_w: [f32; 3],
    /// Attributes at the reference point.
    pub a0: [f32; N],
    /// ∂a/∂x.
    pub dadx: [f32; N],
    /// ∂a/∂y.
    pub dady: [f32; N],
}

impl<const N: usize> Setup<N> {
    /// The value of a plane `[q0, dq/dx, dq/dy]` at `(x, y)`.
    #[inline(always)]
    pub fn eval(&self, q: [f32; 3], x: f32, y: f32) -> f32 {
        q[0] + q[1] * (x - self.x0) + q[2] * (y - self.y0)
    }

    /// Plane `q` on the centre line of row `j` (`y_c = j + ½`) at `x = x0`, so that its
    /// value at pixel `i` is `row_plane(q, j) + dq/dx·(i + ½ − x0)` (the form every span
    /// writer steps along a row).
    #[inline(always)]
    pub fn row_plane(&self, q: [f32; 3], j: usize) -> f32 {
        q[0] + q[2] * (row_centre(j) - self.y0)
    }

    /// [`Setup::row_plane`] of every attribute.
    #[inline(always)]
    pub fn row_attrs(&self, j: usize) -> [f32; N] {
        let dy = row_centre(j) - self.y0;
        std::array::from_fn(|k| self.a0[k] + self.dady[k] * dy)
    }

    /// All attributes at `(x, y)`.
    #[inline(always)]
    pub fn attrs_at(&self, x: f32, y: f32) -> [f32; N] {
        let (dx, dy) = (x - self.x0, y - self.y0);
        let mut a = self.a0;
        for k in 0..N {
            a[k] += self.dadx[k] * dx + self.dady[k] * dy;
        }
        a
    }
}

/// `j + ½` as f32, for a row index (below 2²⁴, so exact): converted from 32 bits,
/// which is one instruction on x86-64, where a `usize` takes a sign test and a branch.
#[inline(always)]
fn row_centre(j: usize) -> f32 {
    (j as u32) as f32 + 0.5
}

/// [`first_centre`] without a branch, for callers that run it on many independent
/// values (the per-face row range and column test), where the branch on the fraction
/// would be mispredicted half the time.
#[inline(always)]
fn first_centre_branch_free(x: f32) -> i64 {
    let t = x - 0.5;
    let i = t as i64;
    i.saturating_add(i64::from((i as f32) < t))
}

/// The first integer `i` whose centre `i + 0.5` is at or right of `x`: `ceil(x − 0.5)`,
/// saturated to the i64 range (NaN gives 0).
#[inline(always)]
fn first_centre(x: f32) -> i64 {
    // `ceil` without the libm call that baseline x86-64 (no SSE4.1) would make.
    let t = x - 0.5;
    let i = t as i64;
    if (i as f32) < t {
        // Saturating: for `t ≥ 2⁶³` (or +∞) `i` is already `i64::MAX`.
        i.saturating_add(1)
    } else {
        i
    }
}

/// Whether a column centre `i + 0.5` with `0 ≤ i < width` may lie in `[xmin, xmax)`,
/// the x extent of a triangle. The extent is padded by a few ulp, because an edge
/// evaluated on a row can land that far outside its endpoints; so `false` is exact (no
/// centre can be covered) and `true` only means "maybe".
#[inline(always)]
pub fn has_column_centre(xmin: f32, xmax: f32, width: usize) -> bool {
    let [c0, c1] = column_range(xmin, xmax, width);
    c0 < c1
}

/// The columns `[first, end)` (within `0..width`, empty when `first >= end`) that can
/// hold a covered centre of a triangle with x extent `[xmin, xmax]`: the padded range
/// of [`has_column_centre`], so every column a span of the triangle covers is inside.
#[inline(always)]
pub fn column_range(xmin: f32, xmax: f32, width: usize) -> [i64; 2] {
    let pad = 1e-5 * (1.0 + xmin.abs().max(xmax.abs()));
    [
        first_centre_branch_free(xmin - pad).max(0),
        first_centre_branch_free(xmax + pad).min(width as i64),
    ]
}

/// The rows `[first, end)` whose centres lie in `[ymin, ymax)`, within `0..height`
/// (the rows [`scan_triangle`] walks for a triangle with that y extent).
#[inline(always)]
pub fn row_range(ymin: f32, ymax: f32, height: usize) -> [u32; 2] {
    let r0 = first_centre_branch_free(ymin).clamp(0, height as i64) as u32;
    let r1 = first_centre_branch_free(ymax).clamp(0, height as i64) as u32;
    [r0, r1.max(r0)]
}

/// The scanline walk of one triangle: [`Walk::next_span`] yields its row spans top to
/// bottom, and [`Walk::setup`] its plane equations, computed only when asked for (a
/// tiny triangle often turns out to cover no pixel centre, and then needs none). An
/// explicit iterator rather than a callback, so that the caller's span writer is
/// inlined into the row loop.
#[derive(Debug, Clone, Copy)]
pub struct Walk {
    /// The vertices sorted by y: indices into the triangle.
    order: [usize; 3],
    /// Edges from the top vertex to the middle and to the bottom one.
    e: [f32; 4],
    /// Twice the signed area.
    area: f32,
    x0: f32,
    y0: f32,
    x1: f32,
    y1: f32,
    row: i64,
    row0: i64,
    row1: i64,
    /// Columns that hold every span ([`column_range`]).
    cols: [usize; 2],
    split: i64,
    s02: f32,
    s01: f32,
    s12: f32,
    width: i64,
    /// Spans of the rows `batch_row..batch_row + BATCH` (`[first, end)` columns; empty
    /// where `first >= end`), computed together; `batch_next` is the next to hand out.
    batch: [[i32; BATCH]; 2],
    batch_row: i64,
    batch_next: usize,
}

/// Rows whose edge crossings are computed together (one SIMD lane each).
pub const BATCH: usize = 4;

/// `first_centre(x).clamp(0, width)`, branch-free, for `x` a lane of a batch: `x` is
/// first clamped (by compares, NaN to 0) to `[0, width + ½]`, where `ceil(x − ½)` is
/// already in `[0, width]`, then `ceil` is the truncation plus one where it fell short.
/// Clamping both ends of a span to the row keeps it empty exactly when it was.
#[inline(always)]
fn column<const ROUND: bool>(x: f32, width: f32) -> i32 {
    let t = super::span::clamp(x, 0.0, width + 0.5) - 0.5;
    if ROUND {
        // SAFETY: as below; `ceil(t)` is in `[0, width]`.
        return unsafe { t.ceil().to_int_unchecked::<i32>() };
    }
    // SAFETY: `t` is finite and within `[−½, width]`, and `width < 2³¹`.
    let i = unsafe { t.to_int_unchecked::<i32>() };
    i + i32::from((i as f32) < t)
}

impl Walk {
    /// The next non-empty span, `(row, first column, end column)` (end exclusive), or
    /// `None` past the last row.
    #[inline(always)]
    pub fn next_span(&mut self) -> Option<(usize, usize, usize)> {
        loop {
            while self.batch_next < BATCH {
                let k = self.batch_next;
                self.batch_next += 1;
                let (i0, i1) = (self.batch[0][k], self.batch[1][k]);
                if i0 < i1 {
                    return Some(((self.batch_row + k as i64) as usize, i0 as usize, i1 as usize));
                }
            }
            if self.row >= self.row1 {
                return None;
            }
            self.next_batch();
        }
    }

    /// The next `B` rows at once: `(first row, [first columns, end columns])`, one lane
    /// per row; a row past the triangle's last one, or one its centre line misses, has
    /// an empty span (`first >= end`). `None` past the last row. An alternative to
    /// [`Walk::next_span`] (the two must not be mixed on one walk) for writers that
    /// handle empty spans without a branch. `ROUND` as in `centre_at`: the same
    /// spans, by the rounding instruction (for code compiled with SSE4.1 or later).
    #[inline(always)]
    pub fn next_rows<const B: usize, const ROUND: bool>(&mut self) -> Option<(usize, [[i32; B]; 2])> {
        if self.row >= self.row1 {
            return None;
        }
        let j0 = self.row;
        self.row += B as i64;
        Some((j0 as usize, self.spans::<B, ROUND>(j0)))
    }

    /// The row after the triangle's last (within the scissor).
    #[inline(always)]
    pub fn end_row(&self) -> usize {
        self.row1 as usize
    }

    /// A rectangle `[first column, end column, first row, end row]` that holds every
    /// span of the walk (its rows, and the padded column range of the triangle).
    #[inline(always)]
    pub fn bounds(&self) -> [usize; 4] {
        [self.cols[0], self.cols[1], self.row0 as usize, self.row1 as usize]
    }

    /// Computes the spans of the next [`BATCH`] rows (rows past the last one come out
    /// empty), for [`Walk::next_span`].
    #[inline(always)]
    fn next_batch(&mut self) {
        let j0 = self.row;
        self.batch = self.spans::<BATCH, false>(j0);
        self.batch_row = j0;
        self.batch_next = 0;
        self.row = j0 + BATCH as i64;
    }

    /// The spans of rows `j0..j0 + B` (`[first columns, end columns]`, empty past the
    /// last row): each row's edge crossings from the edges' upper endpoints, as one
    /// operation per step over all the rows.
    #[inline(always)]
    fn spans<const B: usize, const ROUND: bool>(&self, j0: i64) -> [[i32; B]; 2] {
        let (x0, y0, x1, y1) = (self.x0, self.y0, self.x1, self.y1);
        // Row indices as floats (exact: rows are below 2¹⁶, and the conversion keeps the
        // order of `split` and `row1` against them), so the lanes compare as floats.
        let base = j0 as f32;
        let rows: [f32; B] = std::array::from_fn(|k| base + k as f32);
        // `j + ½` in f32, the same value a row-by-row walk computes.
        let yc: [f32; B] = rows.map(|r| r + 0.5);
        let split = self.split as f32;
        let long: [f32; B] = std::array::from_fn(|k| x0 + (yc[k] - y0) * self.s02);
        let short: [f32; B] = std::array::from_fn(|k| {
            let upper = x0 + (yc[k] - y0) * self.s01;
            let lower = x1 + (yc[k] - y1) * self.s12;
            if rows[k] < split {
                upper
            } else {
                lower
            }
        });
        // Which edge is left: by bit selection, not a branch (the two triangles of a
        // quad usually have opposite orientations, so a branch would be unpredictable).
        let right_long = u32::from(self.area < 0.0).wrapping_neg();
        let pick = |m: u32, a: f32, b: f32| f32::from_bits(super::span::select(m, a.to_bits(), b.to_bits()));
        let xl: [f32; B] = std::array::from_fn(|k| pick(right_long, short[k], long[k]));
        let xr: [f32; B] = std::array::from_fn(|k| pick(right_long, long[k], short[k]));
        let w = self.width as f32;
        let end = self.row1 as f32;
        let first = std::array::from_fn(|k| column::<ROUND>(xl[k], w));
        // Rows past the last one get an empty span (end 0), also by selection.
        let last = std::array::from_fn(|k| {
            let live = u32::from(rows[k] < end).wrapping_neg();
            super::span::select(live, column::<ROUND>(xr[k], w) as u32, 0) as i32
        });
        [first, last]
    }

    /// The plane equations of the attributes of `v`, the triangle this walk was begun
    /// for, relative to its top vertex.
    #[inline(always)]
    pub fn setup<const N: usize>(&self, v: &[ScreenVertex<N>; 3]) -> Setup<N> {
        plane_setup(v, self.order, self.e, self.area)
    }
}

/// The plane equations of the attributes of `v`, relative to its top vertex
/// `v[order[0]]`: `order` sorts `v` by y ([`sort_by_y`]), `e` holds the edges from the
/// top vertex to the middle and bottom ones (`[e1x, e1y, e2x, e2y]`) and `area` is
/// `e1x·e2y − e2x·e1y`. Shared by the pixel walk and the sample walk
/// ([`super::coverage`]), so that both shade a pixel with the same numbers.
#[inline(always)]
pub(crate) fn plane_setup<const N: usize>(
    v: &[ScreenVertex<N>; 3],
    order: [usize; 3],
    e: [f32; 4],
    area: f32,
) -> Setup<N> {
    {
        let (a, b, c) = (&v[order[0]], &v[order[1]], &v[order[2]]);
        let [e1x, e1y, e2x, e2y] = e;
        let inv_area = 1.0 / area;
        let plane = |q0: f32, q1: f32, q2: f32| -> [f32; 3] {
            let (d1, d2) = (q1 - q0, q2 - q0);
            [
                q0,
                (d1 * e2y - d2 * e1y) * inv_area,
                (d2 * e1x - d1 * e2x) * inv_area,
            ]
        };
        let mut setup = Setup {
            x0: a.x,
            y0: a.y,
            z: plane(a.z, b.z, c.z),
            inv_w: plane(a.inv_w, b.inv_w, c.inv_w),
            a0: a.attrs,
            dadx: [0.0; N],
            dady: [0.0; N],
        };
        for k in 0..N {
            let p = plane(a.attrs[k], b.attrs[k], c.attrs[k]);
            setup.dadx[k] = p[1];
            setup.dady[k] = p[2];
        }
        setup
    }
}

/// What [`begin_triangle`] found.
#[derive(Debug, Clone, Copy)]
pub enum Scan {
    /// Zero or non-finite area: nothing to draw, and not a triangle.
    Degenerate,
    /// A triangle that covers no pixel centre inside the scissor.
    Empty,
    /// A triangle with rows to walk.
    Rows(Walk),
}

/// Begins the walk of triangle `v` (any winding) inside `scissor`: sorts it by y and
/// finds its rows and edge slopes, or [`Scan::Empty`] before any of that when no pixel
/// centre lies between its extremes (most triangles of a very fine mesh).
#[inline(always)]
pub fn begin_triangle<const N: usize>(v: &[ScreenVertex<N>; 3], scissor: Scissor) -> Scan {
    begin::<N, false>(v, scissor)
}

/// `ceil(x − ½)` like [`first_centre`], by the rounding instruction when `ROUND` (for
/// callers compiled with SSE4.1 or later, where `ceil` is one instruction and not a
/// libm call): the same value for every input.
#[inline(always)]
fn centre_at<const ROUND: bool>(x: f32) -> i64 {
    if ROUND {
        (x - 0.5).ceil() as i64
    } else {
        first_centre(x)
    }
}

/// The indices of `v` sorted by y (three compare-and-swaps; ties keep their order).
#[inline(always)]
pub(crate) fn sort_by_y<const N: usize>(v: &[ScreenVertex<N>; 3]) -> [usize; 3] {
    let mut o = [0usize, 1, 2];
    if v[o[1]].y < v[o[0]].y {
        o.swap(0, 1);
    }
    if v[o[2]].y < v[o[1]].y {
        o.swap(1, 2);
    }
    if v[o[1]].y < v[o[0]].y {
        o.swap(0, 1);
    }
    o
}

/// [`begin_triangle`], with [`centre_at`]`::<ROUND>` for the rows.
#[inline(always)]
pub(crate) fn begin<const N: usize, const ROUND: bool>(v: &[ScreenVertex<N>; 3], scissor: Scissor) -> Scan {
    let o = sort_by_y(v);
    let (a, b, c) = (&v[o[0]], &v[o[1]], &v[o[2]]);
    let (x0, y0, x1, y1, x2, y2) = (a.x, a.y, b.x, b.y, c.x, c.y);
    let (e1x, e1y, e2x, e2y) = (x1 - x0, y1 - y0, x2 - x0, y2 - y0);
    // Twice the signed area; > 0 when b lies right of the long edge a→c.
    let area = e1x * e2y - e2x * e1y;
    if !(area.abs() > 0.0 && area.is_finite()) {
        return Scan::Degenerate;
    }
    let row0 = centre_at::<ROUND>(y0).max(scissor.row0 as i64);
    let row1 = centre_at::<ROUND>(y2).min(scissor.row1 as i64);
    let (xmin, xmax) = (x0.min(x1).min(x2), x0.max(x1).max(x2));
    let cols = column_range(xmin, xmax, scissor.width);
    if row0 >= row1 || cols[0] >= cols[1] {
        return Scan::Empty;
    }
    // Edge slopes dx/dy, each from its upper endpoint.
    let slope = |dx: f32, dy: f32| if dy > 0.0 { dx / dy } else { 0.0 };
    Scan::Rows(Walk {
        order: o,
        e: [e1x, e1y, e2x, e2y],
        area,
        x0,
        y0,
        x1,
        y1,
        row: row0,
        row0,
        row1,
        cols: [cols[0] as usize, cols[1] as usize],
        split: centre_at::<ROUND>(y1),
        s02: slope(e2x, e2y),
        s01: slope(e1x, e1y),
        s12: slope(x2 - x1, y2 - y1),
        width: scissor.width as i64,
        batch: [[0; BATCH]; 2],
        batch_row: row0,
        batch_next: BATCH,
    })
}

/// Walks the pixel centres covered by triangle `v` inside `scissor`, calling
/// `span(setup, row, first_column, end_column)` once per non-empty row span (columns
/// `first..end`, end exclusive). Returns `false` (and calls nothing) for a degenerate
/// triangle: zero or non-finite area. The winding does not matter. (The renderer runs
/// the same walk through [`begin_triangle`] and [`Walk::next_span`].)
#[inline]
pub fn scan_triangle<const N: usize, F>(v: &[ScreenVertex<N>; 3], scissor: Scissor, mut span: F) -> bool
where
    F: FnMut(&Setup<N>, usize, usize, usize),
{
    match begin_triangle(v, scissor) {
        Scan::Degenerate => false,
        Scan::Empty => true,
        Scan::Rows(mut walk) => {
            if let Some(first) = walk.next_span() {
                let setup = walk.setup(v);
                let mut next = Some(first);
                while let Some((j, i0, i1)) = next {
                    span(&setup, j, i0, i1);
                    next = walk.next_span();
                }
            }
            true
        }
    }
}

/// A triangle's groups of `B` rows, as the 16-lane writers walk them ([`groups`]): the
/// walk, the group it has computed ahead and the row past the triangle's last.
pub(crate) struct Groups<const B: usize> {
    walk: Walk,
    next: Option<(usize, [[i32; B]; 2])>,
    /// The row past the triangle's last.
    pub end: usize,
}

/// What [`groups`] finds.
pub(crate) enum Start<const B: usize> {
    /// No pixel to write: the triangle covers no pixel centre of the scissor.
    Empty,
    /// A buffer shorter than the scissor needs (`len` pixels), or rows past it.
    Short,
    /// The groups of rows, the first of them with pixels.
    Rows(Groups<B>),
}

/// Begins the walk of `v` inside `scissor` for a writer whose colour (and depth)
/// buffers hold `len` pixels each: checks them against the scissor and skips the
/// groups of `B` rows without pixels, so that a writer makes its set-up
/// ([`Groups::setup`]) once, before its loop, and only for a triangle with pixels.
#[inline(always)]
pub(crate) fn groups<const N: usize, const B: usize>(
    v: &[ScreenVertex<N>; 3],
    scissor: Scissor,
    len: usize,
) -> Start<B> {
    let Scan::Rows(mut walk) = begin::<N, true>(v, scissor) else {
        return Start::Empty;
    };
    if len < (scissor.row1 - scissor.row0) * scissor.width || walk.end_row() > scissor.row1 {
        return Start::Short;
    }
    loop {
        let (j0, [b0, b1]) = match walk.next_rows::<B, true>() {
            None => return Start::Empty,
            Some(group) => group,
        };
        if (0..B).any(|k| b1[k] > b0[k]) {
            let end = walk.end_row();
            return Start::Rows(Groups {
                walk,
                next: Some((j0, [b0, b1])),
                end,
            });
        }
    }
}

impl<const B: usize> Groups<B> {
    /// The plane equations of `v`, the triangle walked ([`Walk::setup`]).
    #[inline(always)]
    pub fn setup<const N: usize>(&self, v: &[ScreenVertex<N>; 3]) -> Setup<N> {
        self.walk.setup(v)
    }

    /// The next group with pixels: `(first row, first columns, pixel counts)`, one lane
    /// per row (0 for a row past the triangle's last or one its centre line misses).
    /// The group after it is computed first: its spans do not depend on this group's
    /// pixels, and so do not wait behind the writer's mispredicted branches.
    #[inline(always)]
    pub fn next(&mut self) -> Option<(usize, [i32; B], [i32; B])> {
        loop {
            let (j0, [b0, b1]) = self.next?;
            self.next = self.walk.next_rows::<B, true>();
            let count: [i32; B] = std::array::from_fn(|k| (b1[k] - b0[k]).max(0));
            if count != [0; B] {
                return Some((j0, b0, count));
            }
        }
    }

    /// [`Walk::bounds`].
    #[inline(always)]
    pub fn bounds(&self) -> [usize; 4] {
        self.walk.bounds()
    }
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

    fn covered(t: [ScreenVertex<0>; 3], w: usize, h: usize) -> Vec<u8> {
        let mut count = vec![0u8; w * h];
        scan_triangle(
            &t,
            Scissor {
                width: w,
                row0: 0,
                row1: h,
            },
            |_, j, i0, i1| {
                for c in &mut count[j * w + i0..j * w + i1] {
                    *c += 1;
                }
            },
        );
        count
    }

    #[test]
    fn square_of_two_triangles_is_covered_once() {
        // Square with corners on pixel edges: 4x4 pixels exactly.
        let (a, b, c, d) = (v(1.0, 1.0), v(5.0, 1.0), v(5.0, 5.0), v(1.0, 5.0));
        let t1 = covered([a, b, c], 8, 8);
        let t2 = covered([a, c, d], 8, 8);
        let sum: Vec<u8> = t1.iter().zip(&t2).map(|(x, y)| x + y).collect();
        for j in 0..8 {
            for i in 0..8 {
                let inside = (1..5).contains(&i) && (1..5).contains(&j);
                assert_eq!(sum[j * 8 + i], inside as u8, "pixel {i},{j}");
            }
        }
    }

    #[test]
    fn centres_on_edges_follow_top_left() {
        // Triangle with vertices on pixel centres: (0.5,0.5) (4.5,0.5) (0.5,4.5).
        let t = covered([v(0.5, 0.5), v(4.5, 0.5), v(0.5, 4.5)], 6, 6);
        // Top edge (y = 0.5) included, left edge (x = 0.5) included, hypotenuse excluded.
        let row = |j: usize| t[j * 6..j * 6 + 6].to_vec();
        assert_eq!(row(0), vec![1, 1, 1, 1, 0, 0]);
        assert_eq!(row(1), vec![1, 1, 1, 0, 0, 0]);
        assert_eq!(row(3), vec![1, 0, 0, 0, 0, 0]);
        assert_eq!(row(4), vec![0; 6]);
    }

    #[test]
    fn first_centre_is_ceil_of_x_minus_half() {
        for x in [
            -3.7f32, -1.0, -0.5, -0.2, 0.0, 0.3, 0.5, 0.50001, 1.0, 2.5, 1e7, -1e7, 3e9, 4194303.5,
            4194304.5, -4194302.5, 1234.4999, 1234.5, 1234.5001, -1234.5, 8388607.0,
        ] {
            assert_eq!(first_centre(x), (x - 0.5).ceil() as i64, "{x}");
            assert_eq!(first_centre_branch_free(x), first_centre(x), "{x}");
        }
        assert_eq!(first_centre(f32::NAN), 0);
        assert_eq!(first_centre(f32::INFINITY), i64::MAX);
        assert_eq!(first_centre_branch_free(f32::NAN), 0);
        assert_eq!(first_centre_branch_free(f32::INFINITY), i64::MAX);
        assert_eq!(first_centre_branch_free(f32::NEG_INFINITY), i64::MIN);
    }

    #[test]
    fn degenerate_triangles_cover_nothing() {
        for t in [
            [v(1.0, 1.0), v(1.0, 1.0), v(3.0, 3.0)],
            [v(0.0, 0.0), v(2.0, 2.0), v(4.0, 4.0)],
            [v(0.0, 0.0), v(f32::NAN, 2.0), v(4.0, 4.0)],
            [v(0.0, 0.0), v(f32::INFINITY, 2.0), v(4.0, 4.0)],
        ] {
            let mut called = false;
            let ok = scan_triangle(
                &t,
                Scissor {
                    width: 8,
                    row0: 0,
                    row1: 8,
                },
                |_, _, _, _| called = true,
            );
            assert!(!ok && !called);
        }
    }

    #[test]
    fn winding_does_not_matter() {
        let (a, b, c) = (v(0.3, 0.2), v(7.1, 2.9), v(2.2, 6.6));
        assert_eq!(covered([a, b, c], 8, 8), covered([a, c, b], 8, 8));
        assert_eq!(covered([a, b, c], 8, 8), covered([c, b, a], 8, 8));
    }

    #[test]
    fn plane_equations_reproduce_vertex_values() {
        let mk = |x: f32, y: f32, q: f32| ScreenVertex {
            x,
            y,
            z: q,
            inv_w: 1.0,
            attrs: [q, -q],
        };
        let t = [mk(1.0, 1.0, 0.25), mk(9.0, 3.0, 0.5), mk(4.0, 8.0, 1.0)];
        let mut s = None;
        scan_triangle(
            &t,
            Scissor {
                width: 16,
                row0: 0,
                row1: 16,
            },
            |setup, _, _, _| s = Some(*setup),
        );
        let s = s.unwrap();
        for p in &t {
            assert!((s.eval(s.z, p.x, p.y) - p.z).abs() < 1e-6);
            let a = s.attrs_at(p.x, p.y);
            assert!((a[0] - p.attrs[0]).abs() < 1e-6 && (a[1] - p.attrs[1]).abs() < 1e-6);
        }
    }

    #[test]
    fn scissor_limits_rows_and_columns() {
        let t = [v(-100.0, -100.0), v(100.0, -100.0), v(0.0, 100.0)];
        let mut rows = vec![];
        scan_triangle(
            &t,
            Scissor {
                width: 4,
                row0: 2,
                row1: 5,
            },
            |_, j, i0, i1| {
                assert!(i1 <= 4 && i0 < i1);
                rows.push(j);
            },
        );
        assert_eq!(rows, vec![2, 3, 4]);
    }
}
