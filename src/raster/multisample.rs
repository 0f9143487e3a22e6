//! The multisampled writers: a triangle's samples ([`super::coverage`]) into a band,
//! shaded once per pixel at the pixel centre by the same colour sources as the
//! single-sample writers ([`RowChunks`]), and the resolves that box-filter the samples
//! into the framebuffer. Two storages, chosen per frame like the depth test:
//!
//! - **Coverage** ([`fill_coverage`]), for frames without a depth test (one convex
//!   mesh, whose front faces tile its outline without overlapping): the frame is filled
//!   with one sample per pixel as without anti-aliasing; the pixels the silhouette
//!   crosses ([`crate::systems::silhouette`]) are marked ([`mark_silhouette`]) in an
//!   accumulator ([`Accum`], 8 bytes a pixel, all zero between frames; a tile map of 8x8
//!   pixels says where marks are), and a second pass over the faces adds, for those pixels
//!   only, `coverage × colour` and the coverage of every face that covers their samples
//!   (a face whose bounding box holds no marked tile is passed over after a few tests);
//!   [`resolve_coverage`] then writes them, `round((Σ + (S − coverage)·background)/S)` per
//!   channel, from the band's list of marks (not by scanning the band). Every other pixel
//!   keeps its single-sample colour. No per-sample buffer.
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

use super::coverage::{begin_samples, fold_spans, may_cover, sample_mask};

use super::masked::{RowChunks, Written};
use super::span::{clamp, Chunk};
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
    /// Band-local pixel indices of the marked accumulators.
    pub partial: &'a mut Vec<u32>,
    /// One flag per tile of [`TILE`]`×`[`TILE`] pixels of the band (rows of
    /// `⌈width/TILE⌉` tiles from the band's first row): whether it holds a mark.
    pub tiles: &'a mut [u8],
    /// One bit per pixel of the band (rows of [`words`]`(width)` words): whether it is
    /// marked, so that a row's marks are found a word at a time.
    pub bits: &'a mut [u64],
    /// The background, `0x00RRGGBB`.
    pub background: u32,
}

/// The 64-pixel words of a row of [`CoverageRows::bits`].
pub fn words(width: usize) -> usize {
    width.div_ceil(64)
}

/// The side of a tile of the coverage storage's tile map, in pixels.
pub const TILE: usize = 8;

/// The flag of a marked accumulator, in its coverage word.
const MARK: u16 = 0x8000;

impl CoverageRows<'_> {
    /// Whether a triangle with corners `[x0, y0, x1, y1, x2, y2]` (screen) may cover a
    /// sample of a marked pixel of the band `scissor`: its bounding box holds a marked
    /// tile. `false` is exact.
    #[inline(always)]
    pub fn marks_near(&self, [x0, y0, x1, y1, x2, y2]: [f32; 6], scissor: Scissor) -> bool {
        let width = scissor.width;
        let (xmin, xmax) = (x0.min(x1).min(x2), x0.max(x1).max(x2));
        let (ymin, ymax) = (y0.min(y1).min(y2), y0.max(y1).max(y2));
        if !may_cover(xmin, xmax, ymin, ymax, scissor) {
            return false;
        }
        let (row0, last) = (scissor.row0 as f32, (scissor.row1 - scissor.row0 - 1) as f32);
        let tile = |x: f32, hi: f32| clamp(x, 0.0, hi) as usize / TILE;
        let (c0, c1) = (tile(xmin, (width - 1) as f32), tile(xmax, (width - 1) as f32));
        let (t0, t1) = (tile(ymin - row0, last), tile(ymax - row0, last));
        let tiles_x = width.div_ceil(TILE);
        (t0..=t1).any(|t| {
            self.tiles[t * tiles_x + c0..=t * tiles_x + c1]
                .iter()
                .any(|&m| m != 0)
        })
    }
}

/// The tiles a band of `rows × width` pixels needs.
pub fn tile_count(width: usize, rows: usize) -> usize {
    width.div_ceil(TILE) * rows.div_ceil(TILE)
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

/// The rectangle a walk wrote, grown by a row span.
#[inline(always)]
fn grow(rect: &mut [usize; 4], j: usize, [o0, o1]: [usize; 2]) {
    rect[0] = rect[0].min(o0);
    rect[1] = rect[1].max(o1);
    rect[2] = rect[2].min(j);
    rect[3] = j + 1;
}

/// Marks, in the coverage storage `cov` of the band `scissor`, every pixel whose square
/// one of `edges` (`[x0, y0, x1, y1]`, screen) crosses or touches (within 10⁻³ pixel),
/// and lists it once. Non-finite edges are skipped.
pub fn mark_silhouette(edges: &[[f32; 4]], cov: &mut CoverageRows<'_>, scissor: Scissor) {
    const EPS: f32 = 1e-3;
    let (w, row0, row1) = (scissor.width, scissor.row0, scissor.row1);
    let tiles_x = w.div_ceil(TILE);
    // Clamped as a float first (exact for image coordinates), then floored.
    // (Truncation is the floor there, the values being at least 0.)
    let floor_in = |v: f32, lo: usize, hi: usize| -> usize { clamp(v, lo as f32, hi as f32) as usize };
    for &[xa, ya, xb, yb] in edges {
        if !(xa.is_finite() && ya.is_finite() && xb.is_finite() && yb.is_finite()) {
            continue;
        }
        let ((xa, ya), (xb, yb)) = if ya <= yb {
            ((xa, ya), (xb, yb))
        } else {
            ((xb, yb), (xa, ya))
        };
        if yb + EPS < row0 as f32 || ya - EPS >= row1 as f32 {
            continue;
        }
        let (r0, r1) = (
            floor_in(ya - EPS, row0, row1 - 1),
            floor_in(yb + EPS, row0, row1 - 1),
        );
        let slope = if yb > ya { (xb - xa) / (yb - ya) } else { 0.0 };
        for j in r0..=r1 {
            let (y0, y1) = (ya.max(j as f32), yb.min(j as f32 + 1.0));
            let (x0, x1) = if yb > ya {
                (xa + (y0 - ya) * slope, xa + (y1 - ya) * slope)
            } else {
                (xa, xb)
            };
            let (lo, hi) = (x0.min(x1) - EPS, x0.max(x1) + EPS);
            if hi < 0.0 || lo >= w as f32 {
                continue;
            }
            let (c0, c1) = (floor_in(lo, 0, w - 1), floor_in(hi, 0, w - 1));
            let at = (j - row0) * w;
            for i in c0..=c1 {
                // Tested in the bit map (one bit a pixel), not in the accumulator (8 bytes a
                // pixel over the image: a cache miss to load): the accumulator is only stored to.
                let word = &mut cov.bits[(j - row0) * words(w) + i / 64];
                if *word & (1 << (i % 64)) == 0 {
                    *word |= 1 << (i % 64);
                    cov.acc[at + i][3] = MARK;
                    cov.partial.push((at + i) as u32);
                    cov.tiles[((j - row0) / TILE) * tiles_x + i / TILE] = 1;
                }
            }
        }
    }
}

/// Whether any bit of columns `x0..=x1` is set in a row's bits.
#[inline(always)]
fn any_bit(line: &[u64], x0: usize, x1: usize) -> bool {
    let (w0, w1) = (x0 / 64, x1 / 64);
    let lo = u64::MAX << (x0 % 64);
    let hi = u64::MAX >> (63 - x1 % 64);
    if w0 == w1 {
        return line[w0] & lo & hi != 0;
    }
    line[w0] & lo != 0 || line[w0 + 1..w1].iter().any(|&w| w != 0) || line[w1] & hi != 0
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

/// The coverage storage's second pass for triangle `v` (any winding), `S` samples per
/// pixel, in the band `scissor`: for each marked pixel of `cov` (see
/// [`mark_silhouette`]) whose samples the triangle covers, adds `c × colour` and `c`
/// to its accumulator, `c` the samples covered and the colour that of `rows` at the
/// pixel (shaded once, at its centre). A triangle whose bounding box holds no marked
/// tile costs its set-up and a few tile tests. Returns the pixels accumulated (none
/// written: [`resolve_coverage`] writes them) and their rectangle.
#[inline(always)]
pub fn fill_coverage<const N: usize, const W: usize, const S: usize, R: RowChunks<N, W>>(
    v: &[ScreenVertex<N>; 3],
    cov: &mut CoverageRows<'_>,
    scissor: Scissor,
    rows: &R,
) -> Written {
    let mut out = Written::NOTHING;
    // The bounding box in tiles, before any set-up: any mark inside? (Most faces of a
    // mesh are nowhere near its silhouette.)
    let width = scissor.width;
    let xy = [v[0].x, v[0].y, v[1].x, v[1].y, v[2].x, v[2].y];
    if !cov.marks_near(xy, scissor) {
        return out;
    }
    let col = |x: f32| clamp(x, 0.0, (width - 1) as f32) as usize;
    let (x0, x1) = (
        col(v[0].x.min(v[1].x).min(v[2].x)),
        col(v[0].x.max(v[1].x).max(v[2].x)),
    );
    let Some(walk) = begin_samples::<N, S>(v, scissor) else {
        return out;
    };
    let [r0, r1] = walk.rows();
    let mut setup = None;
    for j in r0..r1 {
        let line = &cov.bits[(j - scissor.row0) * words(width)..][..words(width)];
        // No mark under the bounding box on this row: no span to compute.
        if !any_bit(line, x0, x1) {
            continue;
        }
        let spans = walk.row(j);
        let Some(([o0, o1], _)) = fold_spans(&spans) else {
            continue;
        };
        let at = (j - scissor.row0) * width;
        let mut chunk = None;
        let (o0, o1) = (o0 as usize, o1 as usize);
        // The marked pixels of `[o0, o1)`, a word of the row's bits at a time.
        let mut marked = 0u64;
        let mut word = o0 / 64;
        loop {
            if marked == 0 {
                if word * 64 >= o1 {
                    break;
                }
                let lo = if word == o0 / 64 {
                    u64::MAX << (o0 % 64)
                } else {
                    u64::MAX
                };
                let hi = if word == (o1 - 1) / 64 {
                    u64::MAX >> (63 - (o1 - 1) % 64)
                } else {
                    u64::MAX
                };
                marked = line[word] & lo & hi;
                word += 1;
                continue;
            }
            let i = (word - 1) * 64 + marked.trailing_zeros() as usize;
            marked &= marked - 1;
            let c = coverage(&spans, i as i32);
            if c == 0 {
                continue;
            }
            let setup = &*setup.get_or_insert_with(|| walk.setup(v));
            let rgb = chunk.get_or_insert_with(|| rows.row(setup, j)).colors(i)[0];
            let a = &mut cov.acc[at + i];
            a[0] = a[0].saturating_add(c * ((rgb >> 16) & 0xFF) as u16);
            a[1] = a[1].saturating_add(c * ((rgb >> 8) & 0xFF) as u16);
            a[2] = a[2].saturating_add(c * (rgb & 0xFF) as u16);
            // The count stays below the mark bit (should faces overlap after all).
            a[3] = MARK | ((a[3] & !MARK) + c).min(MARK - 1);
            out.pixels += 1;
            let r = &mut out.rect;
            if r[2] >= r[3] {
                *r = [i, i + 1, j, j + 1];
            } else {
                *r = [r[0].min(i), r[1].max(i + 1), r[2], j + 1];
            }
        }
    }
    out
}

/// Resolves the marked pixels of a band's coverage storage into its colour rows
/// `color` (`s` samples a pixel): a pixel with coverage `c < s` becomes
/// `round((Σ + (s − c)·background)/s)` (the background for `c = 0`), one with every
/// sample covered `round(Σ/c)`; the accumulators, the list and the tile map are
/// emptied. Returns the pixels written.
pub fn resolve_coverage(color: &mut [u32], cov: &mut CoverageRows<'_>, s: u32) -> u64 {
    let bg = cov.background;
    let bg = [(bg >> 16) & 0xFF, (bg >> 8) & 0xFF, bg & 0xFF];
    let mut written = 0;
    for &p in cov.partial.iter() {
        let a = &mut cov.acc[p as usize];
        let c = u32::from(a[3] & !MARK);
        color[p as usize] = if c >= s {
            mean(a, c)
        } else {
            let rest = s - c;
            let ch = |k: usize| ((u32::from(a[k]) + rest * bg[k]) + s / 2) / s;
            (ch(0) << 16) | (ch(1) << 8) | ch(2)
        };
        *a = [0; 4];
        written += 1;
    }
    cov.partial.clear();
    cov.tiles.fill(0);
    cov.bits.fill(0);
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
        let mut tiles = vec![0u8; tile_count(8, 4)];
        let mut bits = vec![0u64; words(8) * 4];
        let mut cov = CoverageRows {
            acc: &mut acc,
            partial: &mut partial,
            tiles: &mut tiles,
            bits: &mut bits,
            background: 0,
        };
        // The silhouette: the vertical edge; columns 2 (and 3, which it touches at
        // x = 2.5 ± 10⁻³: no, 2.5 is inside column 2) of rows 0..4 are marked.
        mark_silhouette(&[[2.5, -10.0, 2.5, 40.0]], &mut cov, s);
        assert_eq!(cov.partial.len(), 4);
        let w = fill_coverage::<0, 8, 16, _>(&t, &mut cov, s, &Flat(0xC8C8C8));
        assert_eq!(w.pixels, 4);
        let resolved = resolve_coverage(&mut color, &mut cov, 16);
        assert_eq!(resolved, 4);
        assert_eq!((color[2], color[3]), (0x646464, 0));
        assert!(
            acc.iter().all(|a| *a == [0; 4])
                && partial.is_empty()
                && tiles.iter().all(|&t| t == 0)
                && bits == [0; 4]
        );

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
