//! The multisampled writers: a triangle's samples ([`super::coverage`]) into a band,
//! shaded once per pixel at the pixel centre by the same colour sources as the
//! single-sample writers ([`RowChunks`]), and the resolves that box-filter the samples
//! into the framebuffer. Two storages, chosen per frame like the depth test:
//!
//! - **Coverage** ([`fill_coverage`]), for frames without a depth test (one convex
//!   mesh, whose front faces do not overlap, so each sample is covered at most once): a
//!   pixel whose samples a triangle covers all (the row's inner span) is written straight
//!   into the framebuffer with its single-sample colour; an edge pixel adds `coverage ×
//!   colour` and its coverage to an accumulator ([`Accum`], 8 bytes a pixel), and is
//!   resolved as soon as its coverage reaches `S`; the pixels still partial when the
//!   band is done are found from the band's list of touched accumulators (not by
//!   scanning the band) and resolved against the background, `round((Σ + (S −
//!   coverage)·background)/S)` per channel ([`resolve_coverage`]). No per-sample buffer.
//! - **Samples** ([`fill_samples`]), where the frame needs the depth test: a colour and
//!   a depth per sample (8·S bytes a pixel), tested per sample at the sample position
//!   (`z = z(i + x_s, j + y_s)` from the triangle's depth plane), the colour shaded once
//!   per pixel when a sample passes; resolved by a box filter over the rectangle the
//!   band wrote, which also resets those samples for the next frame
//!   ([`resolve_samples`]).
//!
//! Either way a pixel wholly inside one triangle gets exactly its single-sample colour
//! (every sample holds it, and the mean of `S` equal bytes is that byte), and every
//! pixel's result is a function of the triangles that cover its samples and their order,
//! never of the band it is in.

use super::coverage::{begin_samples, fold_spans, sample_mask};

use super::masked::{RowChunks, Written};
use super::span::Chunk;
use super::{Scissor, ScreenVertex};

/// A pixel's accumulator in the coverage storage: `[Σ c·r, Σ c·g, Σ c·b, Σ c]` over the
/// triangles that covered `c` of its samples so far (at most `2S − 1` samples before it
/// is resolved, so the sums fit in 16 bits).
pub type Accum = [u16; 4];

/// The coverage storage of a band: one [`Accum`] per pixel of the band (all zero between
/// frames), the band-local indices of the accumulators touched since the last resolve,
/// and the background the uncovered samples of a partial pixel take.
#[derive(Debug)]
pub struct CoverageRows<'a> {
    /// One accumulator per pixel of the band, row-major.
    pub acc: &'a mut [Accum],
    /// Band-local pixel indices whose accumulator became non-zero.
    pub partial: &'a mut Vec<u32>,
    /// The background, `0x00RRGGBB`.
    pub background: u32,
}

/// The per-sample storage of a band: `S` colours and depths per pixel (pixel `p`'s
/// samples at `p·S..p·S + S`), the background and +∞ between frames.
#[derive(Debug)]
pub struct SampleRows<'a> {
    /// Sample colours.
    pub color: &'a mut [u32],
    /// Sample depths.
    pub depth: &'a mut [f32],
    /// The background, what [`resolve_samples`] resets the colours to.
    pub background: u32,
}

/// A band's multisampled storage, as the frame chose it.
#[derive(Debug)]
pub enum Storage<'a> {
    /// Coverage accumulators (no depth test).
    Coverage(CoverageRows<'a>),
    /// Per-sample colour and depth (depth test).
    Samples(SampleRows<'a>),
}

/// What a band fills with more than one sample per pixel: the count and the storage.
#[derive(Debug)]
pub struct Multisample<'a> {
    /// Samples per pixel (4, 8 or 16).
    pub samples: crate::samples::Samples,
    /// Where the samples go.
    pub storage: Storage<'a>,
}

/// `round(sum/n)` per channel of an accumulator, packed.
#[inline(always)]
fn mean(a: &Accum, n: u32) -> u32 {
    let ch = |k: usize| (u32::from(a[k]) + n / 2) / n;
    (ch(0) << 16) | (ch(1) << 8) | ch(2)
}

/// Writes pixels `i0..i1` of a row in chunks of `W` colours from `chunk`.
#[inline(always)]
fn write_inner<const W: usize, K: Chunk<W>>(line: &mut [u32], [i0, i1]: [usize; 2], chunk: &K) {
    let mut p = i0;
    while p + W <= i1 {
        line[p..p + W].copy_from_slice(&chunk.colors(p));
        p += W;
    }
    if p < i1 {
        let v = chunk.colors(p);
        line[p..i1].copy_from_slice(&v[..i1 - p]);
    }
}

/// The rectangle a walk wrote, grown by a row span.
#[inline(always)]
fn grow(rect: &mut [usize; 4], j: usize, [o0, o1]: [usize; 2]) {
    rect[0] = rect[0].min(o0);
    rect[1] = rect[1].max(o1);
    rect[2] = rect[2].min(j);
    rect[3] = j + 1;
}

/// Fills triangle `v` (any winding) with `S` samples per pixel into the band rows
/// `color` (rows `scissor.row0..scissor.row1`) and its coverage storage `cov`, with the
/// colours of `rows` (see the module doc). Returns the pixels written into `color` and
/// a rectangle that holds every pixel written or accumulated.
#[inline(always)]
pub fn fill_coverage<const N: usize, const W: usize, const S: usize, R: RowChunks<N, W>>(
    v: &[ScreenVertex<N>; 3],
    color: &mut [u32],
    cov: &mut CoverageRows<'_>,
    scissor: Scissor,
    rows: &R,
) -> Written {
    let mut out = Written {
        pixels: 0,
        rect: [usize::MAX, 0, usize::MAX, 0],
    };
    let Some(walk) = begin_samples::<N, S>(v, scissor) else {
        out.rect = [0; 4];
        return out;
    };
    let width = scissor.width;
    let [r0, r1] = walk.rows();
    let mut setup = None;
    for j in r0..r1 {
        let spans = walk.row(j);
        let Some(([o0, o1], [n0, n1])) = fold_spans(&spans) else {
            continue;
        };
        let setup = &*setup.get_or_insert_with(|| walk.setup(v));
        let chunk = rows.row(setup, j);
        let at = (j - scissor.row0) * width;
        let line = &mut color[at..at + width];
        let acc = &mut cov.acc[at..at + width];
        let [o0, o1, n0, n1] = [o0, o1, n0, n1].map(|c| c as usize);
        if n0 < n1 {
            write_inner(line, [n0, n1], &chunk);
            out.pixels += (n1 - n0) as u64;
        }
        // The edge pixels, left and right of the inner span: one chunk of colours for
        // up to `W` of them.
        for [e0, e1] in [[o0, n0], [n1, o1]] {
            let mut p = e0;
            while p < e1 {
                let colors = chunk.colors(p);
                for l in 0..W.min(e1 - p) {
                    let i = p + l;
                    let c = coverage(&spans, i as i32);
                    if c == 0 {
                        continue;
                    }
                    out.pixels += accumulate::<S>(&mut line[i], &mut acc[i], cov.partial, (at + i) as u32, c, colors[l]);
                }
                p += W;
            }
        }
        grow(&mut out.rect, j, [o0, o1]);
    }
    if out.rect[2] == usize::MAX {
        out.rect = [0; 4];
    }
    out
}

/// How many of the samples of column `i` the spans cover.
#[inline(always)]
fn coverage<const S: usize>([first, end]: &[[i32; S]; 2], i: i32) -> u16 {
    let mut c = 0;
    for s in 0..S {
        c += u16::from(first[s] <= i) & u16::from(i < end[s]);
    }
    c
}

/// Adds `c` samples of colour `rgb` to a pixel's accumulator `a` (listing it in
/// `partial`, as `index`, when it was empty); when every sample is covered, resolves it
/// into `px` at once and empties the accumulator. Returns the pixels written (0 or 1).
#[inline(always)]
fn accumulate<const S: usize>(px: &mut u32, a: &mut Accum, partial: &mut Vec<u32>, index: u32, c: u16, rgb: u32) -> u64 {
    if a[3] == 0 {
        partial.push(index);
    }
    a[0] += c * ((rgb >> 16) & 0xFF) as u16;
    a[1] += c * ((rgb >> 8) & 0xFF) as u16;
    a[2] += c * (rgb & 0xFF) as u16;
    a[3] += c;
    if usize::from(a[3]) >= S {
        // Every sample covered: resolved now (by its own count, should faces overlap
        // after all), and the accumulator is free again.
        *px = mean(a, u32::from(a[3]));
        *a = [0; 4];
        return 1;
    }
    0
}

/// Resolves the partial pixels of a band's coverage storage into its colour rows
/// `color` (`s` samples a pixel): each pixel on the list whose accumulator still holds
/// coverage becomes `round((Σ + (s − coverage)·background)/s)`, and its accumulator is
/// zeroed; the list is emptied. Returns the pixels written.
pub fn resolve_coverage(color: &mut [u32], cov: &mut CoverageRows<'_>, s: u32) -> u64 {
    let bg = cov.background;
    let bg = [(bg >> 16) & 0xFF, (bg >> 8) & 0xFF, bg & 0xFF];
    let mut written = 0;
    for &p in cov.partial.iter() {
        let a = &mut cov.acc[p as usize];
        let c = u32::from(a[3]);
        if c == 0 {
            continue;
        }
        let rest = s.saturating_sub(c);
        let ch = |k: usize| ((u32::from(a[k]) + rest * bg[k]) + s / 2) / s;
        color[p as usize] = (ch(0) << 16) | (ch(1) << 8) | ch(2);
        *a = [0; 4];
        written += 1;
    }
    cov.partial.clear();
    written
}

/// Fills triangle `v` with `S` samples per pixel into a band's per-sample storage
/// `target` (rows `scissor.row0..scissor.row1`), depth-tested per sample (a sample is
/// written where its depth is below the stored one, which it then replaces; NaN never
/// passes), with the colours of `rows`, shaded once per pixel at its centre. Returns the
/// pixels with a sample written and a rectangle that holds them.
#[inline(always)]
pub fn fill_samples<const N: usize, const W: usize, const S: usize, R: RowChunks<N, W>>(
    v: &[ScreenVertex<N>; 3],
    target: &mut SampleRows<'_>,
    scissor: Scissor,
    rows: &R,
) -> Written {
    let mut out = Written {
        pixels: 0,
        rect: [usize::MAX, 0, usize::MAX, 0],
    };
    let Some(walk) = begin_samples::<N, S>(v, scissor) else {
        out.rect = [0; 4];
        return out;
    };
    let width = scissor.width;
    let [r0, r1] = walk.rows();
    let (xs, ys) = (*walk.x_offsets(), *walk.y_offsets());
    let mut setup = None;
    for j in r0..r1 {
        let spans = walk.row(j);
        let Some(([o0, o1], _)) = fold_spans(&spans) else {
            continue;
        };
        let setup = &*setup.get_or_insert_with(|| walk.setup(v));
        let chunk = rows.row(setup, j);
        let base = (j as u32) as f32;
        let (dz, x0) = (setup.z[1], setup.x0);
        let zr: [f32; S] = std::array::from_fn(|s| setup.eval(setup.z, x0, base + ys[s]));
        let at = (j - scissor.row0) * width;
        let (o0, o1) = (o0 as usize, o1 as usize);
        let mut wrote = false;
        let mut p = o0;
        while p < o1 {
            let mut colors: Option<[u32; W]> = None;
            for l in 0..W.min(o1 - p) {
                let i = p + l;
                let m = sample_mask(&spans, i as i32);
                if m == 0 {
                    continue;
                }
                let px = (at + i) * S;
                let depth = &mut target.depth[px..px + S];
                let mut pass = 0u32;
                for s in 0..S {
                    let z = zr[s] + dz * ((i as f32 + xs[s]) - x0);
                    if m & (1 << s) != 0 && z < depth[s] {
                        depth[s] = z;
                        pass |= 1 << s;
                    }
                }
                if pass != 0 {
                    let c = colors.get_or_insert_with(|| chunk.colors(p))[l];
                    let color = &mut target.color[px..px + S];
                    for s in 0..S {
                        if pass & (1 << s) != 0 {
                            color[s] = c;
                        }
                    }
                    out.pixels += 1;
                    wrote = true;
                }
            }
            p += W;
        }
        if wrote {
            grow(&mut out.rect, j, [o0, o1]);
        }
    }
    if out.rect[2] == usize::MAX {
        out.rect = [0; 4];
    }
    out
}

/// Resolves the samples of columns `x0..x1` of band rows `y0..y1` (band-local) into the
/// colour rows `color` (`width` pixels a row, `s` samples a pixel): each pixel becomes
/// the rounded mean of its samples, which are reset to the background and +∞.
pub fn resolve_samples(
    color: &mut [u32],
    target: &mut SampleRows<'_>,
    width: usize,
    s: usize,
    [x0, x1, y0, y1]: [usize; 4],
) {
    let bg = target.background;
    let half = s as u32 / 2;
    for y in y0..y1 {
        for x in x0..x1 {
            let p = y * width + x;
            let samples = &mut target.color[p * s..p * s + s];
            let mut sum = [0u32; 3];
            for c in samples.iter() {
                sum[0] += (c >> 16) & 0xFF;
                sum[1] += (c >> 8) & 0xFF;
                sum[2] += c & 0xFF;
            }
            let ch = |k: usize| (sum[k] + half) / s as u32;
            color[p] = (ch(0) << 16) | (ch(1) << 8) | ch(2);
            samples.fill(bg);
            target.depth[p * s..p * s + s].fill(f32::INFINITY);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::raster::span::Solid;
    use crate::raster::Setup;

    struct Flat(u32);

    impl RowChunks<0, 8> for Flat {
        type Row = Solid;
        fn row(&self, _: &Setup<0>, _: usize) -> Solid {
            Solid(self.0)
        }
    }

    fn v(x: f32, y: f32, z: f32) -> ScreenVertex<0> {
        ScreenVertex {
            x,
            y,
            z,
            inv_w: 1.0,
            attrs: [],
        }
    }

    #[test]
    fn a_half_covered_pixel_resolves_to_half_the_colour() {
        // A big triangle whose vertical left edge x = 2.5 splits column 2 in half (the
        // samples at x = 0.125.. 0.875: half of them lie right of 0.5).
        let t = [v(2.5, -10.0, 0.5), v(40.0, 20.0, 0.5), v(2.5, 40.0, 0.5)];
        let s = Scissor {
            width: 8,
            row0: 0,
            row1: 4,
        };
        let mut color = vec![0u32; 32];
        let mut acc = vec![[0u16; 4]; 32];
        let mut partial = vec![];
        let mut cov = CoverageRows {
            acc: &mut acc,
            partial: &mut partial,
            background: 0,
        };
        let w = fill_coverage::<0, 8, 16, _>(&t, &mut color, &mut cov, s, &Flat(0xC8C8C8));
        assert_eq!(color[3], 0xC8C8C8);
        assert_eq!(color[2], 0);
        assert!(w.pixels > 0);
        let resolved = resolve_coverage(&mut color, &mut cov, 16);
        assert_eq!(resolved, 4);
        assert_eq!(color[2], 0x646464);
        assert!(acc.iter().all(|a| *a == [0; 4]) && partial.is_empty());

        // The same with per-sample storage, nearer than the stored depths.
        let mut sc = vec![0u32; 32 * 16];
        let mut sd = vec![f32::INFINITY; 32 * 16];
        let mut target = SampleRows {
            color: &mut sc,
            depth: &mut sd,
            background: 0,
        };
        let w = fill_samples::<0, 8, 16, _>(&t, &mut target, s, &Flat(0xC8C8C8));
        let mut color = vec![0u32; 32];
        resolve_samples(&mut color, &mut target, 8, 16, w.rect);
        assert_eq!((color[2], color[3]), (0x646464, 0xC8C8C8));
        assert!(sd.iter().all(|z| *z == f32::INFINITY) && sc.iter().all(|c| *c == 0));
    }
}
