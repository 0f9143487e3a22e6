//! Span writers: the per-pixel loop. One span is a run of pixels on one row; the
//! shader is a type parameter, so each shading mode gets its own loop with the shading
//! inlined and no branch on the mode inside it.
//!
//! ## Design notes
//! - Chosen: the span loops are branch-free and vectorize on baseline x86-64 (no
//!   `target-cpu`): a span is filled in chunks of 4 lanes (8 on Gouraud spans of 16 pixels
//!   or more) inside it, and its last 1–3 pixels by three single stores, with no scalar
//!   tail loop; the colours of a chunk come from an always-inlined trait ([`Chunk`]).
//!   Gouraud 1080p on one thread 3.79 → 3.45 ms for the 4-lane chunks, 1.33 → 1.22 ms
//!   (32x16 sphere) for the 8 lanes; the trait instead of closures took Gouraud 1080p from
//!   39.7 to 33.4 M instructions a frame (3.24 → 2.83 ms).
//! - Lost: chunks that reach past the span (masked afterwards) made depth-tested frames
//!   up to 1.8× slower, as a load waited on a neighbouring span's partly overlapping
//!   store: nothing outside the span is read or written now. 8 lanes everywhere (4.23
//!   against 3.69 ms), chunks aligned to 4 columns (3.67 against 3.42 ms).

use super::Setup;

/// Turns interpolated attributes into a packed `0x00RRGGBB` pixel. Implementations are
/// small structs built once per triangle.
pub trait PixelShader<const N: usize> {
    /// The colour for attributes `a` (already divided by the interpolated `1/w`).
    fn shade(&self, a: &[f32; N]) -> u32;
}

/// A triangle's Gouraud colour bounds: [`gouraud_span`] clamps the interpolated colour
/// per channel to the range of the vertex colours, so that no rounding on a thin or
/// long triangle can leave it.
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
    /// Bounds from three vertex colours in 8-bit steps (`[0, 1]` colours × 255), each
    /// channel clamped to `[0, 255]`.
    #[inline]
    pub fn new(c: [[f32; 3]; 3]) -> Self {
        let mut lo = [0.0; 3];
        let mut hi = [0.0; 3];
        // Compare-based (a NaN, which `clamp` maps to 0, needs no extra care here).
        let (min, max) = (min_by_compare, max_by_compare);
        for k in 0..3 {
            lo[k] = clamp(min(min(c[0][k], c[1][k]), c[2][k]), 0.0, 255.0);
            hi[k] = clamp(max(max(c[0][k], c[1][k]), c[2][k]), 0.0, 255.0);
        }
        GouraudShader { lo, hi }
    }
}

/// How many pixels the span writers handle together: a fixed-width block of lanes,
/// each an array the compiler maps to one SSE register. A span is covered by whole
/// chunks inside it and its last 1–3 pixels by three single stores whose offsets
/// depend on the count, not by a scalar tail loop whose trip count changes from row to
/// row (see [`write_span`] and [`depth_span`]).
pub const CHUNK: usize = 4;

/// Depth-tests and writes columns `i0..i1` of a row (`color` and `depth`: the whole
/// row): `chunk` gives the colours of pixels `p..p + C` (`C = 4`), and the depth of
/// pixel `i` is `zr + dz·(i + ½ − x0)`. Whole chunks from `i0` cover the span but its
/// last `r = n mod 4` pixels, which take one more chunk of colours and are tested one
/// by one at offsets `0`, `r/2` and `r − 1` (every pixel for `r ≤ 3`; a pixel tested
/// twice fails the second time, its depth being equal). Nothing outside the span is
/// read or written, so no load waits on a neighbouring span's partly overlapping store.
/// Returns the pixels written.
#[inline(always)]
pub fn depth_span<K: Chunk<4>>(
    color: &mut [u32],
    depth: &mut [f32],
    [i0, i1]: [usize; 2],
    chunk: &K,
    [zr, dz, x0]: [f32; 3],
) -> u32 {
    const C: usize = 4;
    debug_assert!(i0 < i1 && i1 <= color.len() && depth.len() == color.len());
    let z_at = |p: usize, l: usize| zr + dz * (((p + l) as f32 + 0.5) - x0);
    let mut written = 0;
    let mut p = i0;
    // One call of `chunk` in the loop (it is inlined, and may be large).
    loop {
        let v = chunk.colors(p);
        if p + C <= i1 {
            let dst: &mut [u32; C] = (&mut color[p..p + C]).try_into().unwrap();
            let dd: &mut [f32; C] = (&mut depth[p..p + C]).try_into().unwrap();
            for l in 0..C {
                let z = z_at(p, l);
                let pass = ((z < dd[l]) as u32).wrapping_neg();
                dd[l] = f32::from_bits(select(pass, z.to_bits(), dd[l].to_bits()));
                dst[l] = select(pass, v[l], dst[l]);
                written += pass & 1;
            }
            p += C;
            if p == i1 {
                break;
            }
        } else {
            let r = i1 - p;
            for k in [0, r / 2, r - 1] {
                let (z, i) = (z_at(p, k), p + k);
                let pass = z < depth[i];
                depth[i] = if pass { z } else { depth[i] };
                color[i] = if pass { v[k] } else { color[i] };
                written += u32::from(pass);
            }
            break;
        }
    }
    written
}

/// Writes columns `i0..i1` of a row without reading it (no depth test): `chunk` gives
/// the colours of pixels `p..p + C`. Spans of at least `C` pixels are written in whole
/// chunks inside the span, the last one moved left to end at `i1` (it rewrites a few
/// pixels with the values they already have); a shorter span (`C = 4`: 1 to 3 pixels)
/// takes one chunk and stores its lanes `0`, `n/2` and `n − 1`, which are every pixel
/// for those lengths, with no branch on the length. Never reading the row avoids
/// waiting on the neighbouring span's stores (store-to-load forwarding fails on
/// partial overlaps).
#[inline(always)]
pub fn write_span<const C: usize, K: Chunk<C>>(color: &mut [u32], [i0, i1]: [usize; 2], chunk: &K) {
    let n = i1 - i0;
    debug_assert!(n > 0 && i1 <= color.len() && (n >= C || C == 4));
    let mut from = i0;
    loop {
        let p = if n >= C { from.min(i1 - C) } else { i0 };
        let v = chunk.colors(p);
        if n >= C {
            let dst: &mut [u32; C] = (&mut color[p..p + C]).try_into().unwrap();
            *dst = v;
            from = p + C;
            if from >= i1 {
                break;
            }
        } else {
            let (h, last) = (n / 2, n - 1);
            color[i0] = v[0];
            color[i0 + h] = v[h];
            color[i0 + last] = v[last];
            break;
        }
    }
}

/// The colours of `C` consecutive pixels of a row, for [`write_span`]: a trait with an
/// always-inlined method rather than a closure, so that the chunk's arithmetic is
/// inlined into the span loop whatever its size.
pub trait Chunk<const C: usize> {
    /// The colours of pixels `p..p + C`.
    fn colors(&self, p: usize) -> [u32; C];
}

/// One colour everywhere (flat shading).
#[derive(Debug, Clone, Copy)]
pub struct Solid(pub u32);

impl<const C: usize> Chunk<C> for Solid {
    #[inline(always)]
    fn colors(&self, _: usize) -> [u32; C] {
        [self.0; C]
    }
}

/// Lane indices `0, 1, …` (as integers, converted exactly to floats per lane).
const LANE_INDEX: [i32; 16] = [0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 13, 14, 15];

/// `i + ½ − x0` for the pixels `i = p..p + C`: each lane from its own column (an
/// integer converted exactly), so a pixel's value never depends on where its chunk
/// starts.
#[inline(always)]
pub fn pixel_offsets<const C: usize>(p: usize, x0: f32) -> [f32; C] {
    let p = p as i32;
    std::array::from_fn(|l| ((p + LANE_INDEX[l]) as f32 + 0.5) - x0)
}

/// `x` where `ok`, else `+0.0`: a mask on the bits, so a loop of it over lanes stays
/// SIMD. Written `if ok { x } else { 0.0 }`, with a square root or a division in `x`,
/// the compiler may branch around that work lane by lane instead (per-pixel Phong in
/// perspective took 1.41 times as long so, `optics::rig_lanes`).
///
/// ```
/// use phong_raster::raster::span::keep;
/// assert_eq!(keep(2.5, true), 2.5);
/// assert_eq!(keep(f32::NAN, false).to_bits(), 0.0f32.to_bits());
/// ```
#[inline(always)]
pub fn keep(x: f32, ok: bool) -> f32 {
    f32::from_bits(x.to_bits() & 0u32.wrapping_sub(u32::from(ok)))
}

/// `new` where `mask` is set, `old` elsewhere: bitwise, so it is one SIMD select.
#[inline(always)]
pub fn select(mask: u32, new: u32, old: u32) -> u32 {
    (new & mask) | (old & !mask)
}

/// Depth-tests and shades pixels `i0..i1` of row `j` with any [`PixelShader`];
/// `color` and `depth` are that whole row (`depth` empty without `DEPTH`). `PERSP`
/// divides attributes by the interpolated `1/w`. Returns the number of pixels written.
/// The general span (any number of lights, any attributes): one pixel at a time, and
/// the shader runs only for pixels that pass the depth test. A pixel's attributes are
/// `a(y_c) + ∂a/∂x·(i + ½ − x₀)`, a function of the pixel alone, whatever the span.
#[inline(always)]
pub fn shade_span<const N: usize, const PERSP: bool, const DEPTH: bool, S: PixelShader<N>>(
    setup: &Setup<N>,
    j: usize,
    [i0, i1]: [usize; 2],
    color: &mut [u32],
    depth: &mut [f32],
    shader: &S,
) -> u32 {
    let (zr, wr) = (setup.row_plane(setup.z, j), setup.row_plane(setup.inv_w, j));
    let ar = setup.row_attrs(j);
    let attrs = |x: f32| {
        let mut a = ar;
        for n in 0..N {
            a[n] += setup.dadx[n] * x;
        }
        if PERSP {
            let w = 1.0 / (wr + setup.inv_w[1] * x);
            for v in &mut a {
                *v *= w;
            }
        }
        a
    };
    let mut written = 0;
    for i in i0..i1 {
        let x = (i as f32 + 0.5) - setup.x0;
        if DEPTH {
            let z = zr + setup.z[1] * x;
            if !(z < depth[i]) {
                continue;
            }
            depth[i] = z;
        }
        color[i] = shader.shade(&attrs(x));
        written += 1;
    }
    written
}

/// One colour for a whole span (flat shading), pixels `i0..i1` of row `j`; `color` and
/// `depth` are the whole row. With `DEPTH` the pixels are depth-tested (branch-free, by
/// selection); without it every pixel is written and the depth buffer is not touched
/// (`depth` may then be empty). Returns the pixels written.
#[inline(always)]
pub fn flat_span<const DEPTH: bool>(
    setup: &Setup<0>,
    j: usize,
    span: [usize; 2],
    color: &mut [u32],
    depth: &mut [f32],
    value: u32,
) -> u32 {
    if !DEPTH {
        write_span::<CHUNK, _>(color, span, &Solid(value));
        return (span[1] - span[0]) as u32;
    }
    let zr = setup.row_plane(setup.z, j);
    depth_span(color, depth, span, &Solid(value), [zr, setup.z[1], setup.x0])
}

/// Gouraud span, pixels `i0..i1` of row `j` (`color`, `depth`: the whole row): colour
/// interpolated linearly (orthographic) or perspective-correct (`PERSP`), clamped to the
/// triangle's vertex-colour range, rounded to 8 bits. The set-up's attributes are in
/// 8-bit steps (vertex colours × 255). Branch free per pixel: the colours of a chunk's
/// lanes are computed together (SIMD) and, with `DEPTH`, selected by the depth test.
#[inline(always)]
pub fn gouraud_span<const PERSP: bool, const DEPTH: bool>(
    setup: &Setup<3>,
    j: usize,
    span: [usize; 2],
    color: &mut [u32],
    depth: &mut [f32],
    shader: &GouraudShader,
) -> u32 {
    let chunk = GouraudChunk::<PERSP>::new(setup, j, shader);
    if DEPTH {
        let rows = &chunk.rows;
        return depth_span(color, depth, span, &chunk, [rows.zr, rows.dz, rows.x0]);
    }
    // Long spans (big triangles) in wider chunks: fewer per-chunk steps per pixel.
    if span[1] - span[0] >= 4 * CHUNK {
        write_span::<{ 2 * CHUNK }, _>(color, span, &chunk);
    } else {
        write_span::<CHUNK, _>(color, span, &chunk);
    }
    (span[1] - span[0]) as u32
}

/// One row's Gouraud planes: colour `ar + d·x`, depth `zr + dz·x`, `1/w` `wr + dw·x`,
/// with `x = i + ½ − x0` for pixel `i`.
#[derive(Debug, Clone, Copy)]
struct RowPlanes {
    ar: [f32; 3],
    d: [f32; 3],
    zr: f32,
    dz: f32,
    wr: f32,
    dw: f32,
    x0: f32,
}

/// A row's Gouraud colours (perspective-correct with `PERSP`), for [`write_span`],
/// [`depth_span`] and the masked row writers.
#[derive(Debug, Clone, Copy)]
pub struct GouraudChunk<const PERSP: bool> {
    rows: RowPlanes,
    shader: GouraudShader,
}

impl<const PERSP: bool> GouraudChunk<PERSP> {
    /// Row `j` of the triangle with planes `setup` and colour bounds `shader`.
    #[inline(always)]
    pub fn new(setup: &Setup<3>, j: usize, shader: &GouraudShader) -> Self {
        let rows = RowPlanes {
            ar: setup.row_attrs(j),
            d: setup.dadx,
            zr: setup.row_plane(setup.z, j),
            dz: setup.z[1],
            wr: setup.row_plane(setup.inv_w, j),
            dw: setup.inv_w[1],
            x0: setup.x0,
        };
        GouraudChunk {
            rows,
            shader: *shader,
        }
    }
}

impl<const C: usize, const PERSP: bool> Chunk<C> for GouraudChunk<PERSP> {
    #[inline(always)]
    fn colors(&self, p: usize) -> [u32; C] {
        gouraud_chunk::<C, PERSP>(&self.rows, &self.shader, p)
    }
}

/// The Gouraud colours of pixels `p..p + C` of a row (structure of arrays: each line is
/// one operation on all lanes).
#[inline(always)]
fn gouraud_chunk<const C: usize, const PERSP: bool>(
    rows: &RowPlanes,
    shader: &GouraudShader,
    p: usize,
) -> [u32; C] {
    let RowPlanes {
        ar, d, wr, dw, x0, ..
    } = *rows;
    let (clo, chi) = (shader.lo, shader.hi);
    let x = pixel_offsets::<C>(p, x0);
    let mut a: [[f32; C]; 3] = std::array::from_fn(|k| std::array::from_fn(|l| ar[k] + d[k] * x[l]));
    if PERSP {
        let w: [f32; C] = std::array::from_fn(|l| 1.0 / (wr + dw * x[l]));
        for ch in &mut a {
            for l in 0..C {
                ch[l] *= w[l];
            }
        }
    }
    let q: [[u32; C]; 3] =
        std::array::from_fn(|k| std::array::from_fn(|l| to_byte(clamp(a[k][l], clo[k], chi[k]))));
    std::array::from_fn(|l| (q[0][l] << 16) | (q[1][l] << 8) | q[2][l])
}

/// The smaller of `a` and `b` by one compare (`b` when `b < a`, else `a`, whatever a NaN
/// does): a single `minss`, where `f32::min` spends more on NaN.
#[inline(always)]
pub fn min_by_compare(a: f32, b: f32) -> f32 {
    if b < a {
        b
    } else {
        a
    }
}

/// The larger of `a` and `b` by one compare (see [`min_by_compare`]).
#[inline(always)]
pub fn max_by_compare(a: f32, b: f32) -> f32 {
    if b > a {
        b
    } else {
        a
    }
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

#[cfg(test)]
mod tests {
    use super::*;

    /// A plane set-up: depth `z = 0.25 + 0.01·x`, colour channels rising along x.
    fn setup() -> Setup<3> {
        Setup {
            x0: 0.0,
            y0: 0.0,
            z: [0.25, 0.01, 0.0],
            inv_w: [1.0, 0.0, 0.0],
            a0: [10.0, 20.0, 30.0],
            dadx: [3.0, 2.0, 1.0],
            dady: [0.0; 3],
        }
    }

    const SENTINEL: u32 = 0xDEAD_BEEF;

    /// Every span of every row width from 1 to 13, and of widths 31 and 40 (narrower and
    /// wider than a chunk, ending at the row's right end, and long enough for the wide
    /// chunks): exactly the span's pixels are written, with the value of their own
    /// column, and the count returned is the span's length.
    #[test]
    fn spans_write_exactly_their_pixels_at_every_width() {
        let s0 = Setup::<0> {
            x0: 0.0,
            y0: 0.0,
            z: [0.25, 0.01, 0.0],
            inv_w: [1.0, 0.0, 0.0],
            a0: [],
            dadx: [],
            dady: [],
        };
        let s3 = setup();
        let shader = GouraudShader::new([[0.0; 3], [255.0; 3], [128.0; 3]]);
        let expect_gouraud = |i: usize| {
            let a = s3.a0.map(|a| a);
            let x = i as f32 + 0.5;
            let q = |k: usize| to_byte(clamp(a[k] + s3.dadx[k] * x, 0.0, 255.0));
            (q(0) << 16) | (q(1) << 8) | q(2)
        };
        for width in (1..=13usize).chain([31, 40]) {
            for i0 in 0..width {
                for i1 in i0 + 1..=width {
                    for depth_test in [false, true] {
                        let mut color = vec![SENTINEL; width];
                        let mut depth = vec![f32::INFINITY; if depth_test { width } else { 0 }];
                        let n = if depth_test {
                            flat_span::<true>(&s0, 0, [i0, i1], &mut color, &mut depth, 7)
                        } else {
                            flat_span::<false>(&s0, 0, [i0, i1], &mut color, &mut depth, 7)
                        };
                        assert_eq!(n as usize, i1 - i0, "flat width {width} span {i0}..{i1}");
                        for (i, &c) in color.iter().enumerate() {
                            let inside = (i0..i1).contains(&i);
                            assert_eq!(
                                c,
                                if inside { 7 } else { SENTINEL },
                                "flat {width} {i0}..{i1} px {i}"
                            );
                        }
                        for (i, &z) in depth.iter().enumerate() {
                            let want = if (i0..i1).contains(&i) {
                                0.25 + 0.01 * (i as f32 + 0.5)
                            } else {
                                f32::INFINITY
                            };
                            assert_eq!(z, want, "depth {width} {i0}..{i1} px {i}");
                        }

                        let mut color = vec![SENTINEL; width];
                        let mut depth = vec![f32::INFINITY; if depth_test { width } else { 0 }];
                        let n = if depth_test {
                            gouraud_span::<false, true>(&s3, 0, [i0, i1], &mut color, &mut depth, &shader)
                        } else {
                            gouraud_span::<false, false>(&s3, 0, [i0, i1], &mut color, &mut depth, &shader)
                        };
                        assert_eq!(n as usize, i1 - i0, "gouraud width {width} span {i0}..{i1}");
                        for (i, &c) in color.iter().enumerate() {
                            let want = if (i0..i1).contains(&i) {
                                expect_gouraud(i)
                            } else {
                                SENTINEL
                            };
                            assert_eq!(c, want, "gouraud {width} {i0}..{i1} px {i}");
                        }
                    }
                }
            }
        }
    }

    /// The depth test per lane: nearer pixels win, farther and equal ones keep what is
    /// there, and only the winners are counted.
    #[test]
    fn depth_test_selects_per_lane() {
        let s3 = setup();
        let shader = GouraudShader::new([[0.0; 3], [255.0; 3], [128.0; 3]]);
        let width = 11;
        // z at pixel i is 0.25 + 0.01·(i + ½); the stored depth alternates nearer/farther.
        let stored: Vec<f32> = (0..width)
            .map(|i| 0.25 + 0.01 * (i as f32 + 0.5) + if i % 2 == 0 { 1.0 } else { -1.0 })
            .collect();
        let mut depth = stored.clone();
        let mut color = vec![SENTINEL; width];
        let n = gouraud_span::<false, true>(&s3, 0, [1, 10], &mut color, &mut depth, &shader);
        let winners: Vec<usize> = (1..10).filter(|i| i % 2 == 0).collect();
        assert_eq!(n as usize, winners.len());
        for i in 0..width {
            if winners.contains(&i) {
                assert_ne!(color[i], SENTINEL);
                assert!(depth[i] < stored[i]);
            } else {
                assert_eq!((color[i], depth[i]), (SENTINEL, stored[i]), "pixel {i}");
            }
        }
    }
}
