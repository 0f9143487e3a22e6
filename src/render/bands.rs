//! The fill's bands: with more than one thread, the image is split into one band of rows
//! per thread, which that thread fills whole (clearing its own rows first), so no two
//! threads write one pixel and the fill takes no locks. The split is where the
//! estimated work ([`balanced_bands`]: face rows per row) is shared as [`BandShares`]
//! says, learnt from the last frames' band times; the bands are filled by recursive
//! joins on the renderer's pool ([`fill_bands`]). Every pixel is computed by the same
//! arithmetic whichever band it is in, so the image is identical at every thread count
//! and any split (tested below, and in `tests/determinism.rs`).
//!
//! Design, with the figures of the commits that chose it: one band per thread, split
//! where the estimated work is halved (6a3fc3a), rather than many small bands that
//! threads steal: every band walks every front face (skipping those outside it by
//! their row range alone), so few bands are best, and the balance comes from the
//! split. Even shares of the estimated work do not finish together (the band another
//! thread steals starts later, since that thread must wake up when frames are paced,
//! and threads of a shared machine run at different speeds); learnt shares made
//! Gouraud at 1080p on two threads about 7 % faster (17f3826; 1.02–1.18 → 0.96–1.04
//! ms in the README's step figures). The work estimate samples about 1024 faces per
//! entity, which the learnt shares correct: 10 µs less serial work a frame (c38f884).

use super::multisample::FrameSamples;
use super::FrameContext;
use crate::framebuffer::{PendingClear, Rect};
use crate::raster::Scissor;
use crate::systems::{self, fill::Band, FrameStats, RenderCache};
use hecs::World;
use std::time::Instant;

/// The renderer's band bookkeeping, kept across frames so that a frame allocates
/// nothing: the scratch of the split and the learnt shares.
#[derive(Debug, Clone, Default)]
pub(super) struct Bands {
    /// Estimated work per row.
    row_work: Vec<u32>,
    /// The band boundaries (rows).
    band_rows: Vec<usize>,
    /// Each band's share of the estimated work, learnt from the frames before.
    pub(super) shares: BandShares,
}

impl Bands {
    /// Fills the frame's `color` and `depth` (`width × height`, `depth` empty without a
    /// depth test) in `bands` bands on the current rayon pool, each band clearing its
    /// own rows by `clear` first; with `adaptive`, the shares learn from this frame's
    /// band times. Returns the pixels written and the rectangle touched.
    #[allow(clippy::too_many_arguments)]
    pub(super) fn fill(
        &mut self,
        world: &World,
        ctx: &FrameContext,
        color: &mut [u32],
        depth: &mut [f32],
        (width, height): (usize, usize),
        clear: &PendingClear,
        bands: usize,
        adaptive: bool,
        samples: Option<FrameSamples<'_>>,
    ) -> (u64, Rect) {
        // One band of rows per thread, split where the estimated work is shared as the
        // last frames' band times say (every band walks every front face, so few bands
        // are best, and balance comes from the split, not from stealing).
        self.shares.begin(bands, adaptive);
        balanced_bands(
            world,
            height,
            &self.shares.share,
            &mut self.row_work,
            &mut self.band_rows,
        );
        let start = Instant::now();
        let filled = fill_bands(
            world,
            ctx,
            color,
            depth,
            width,
            &self.band_rows,
            clear,
            start,
            &mut self.shares.end,
            samples,
        );
        if adaptive {
            self.shares.learn();
        }
        filled
    }
}

/// Band boundaries over `height` rows, one band per entry of `share` (fractions of the
/// work that add up to 1), into `bounds` (`share.len() + 1` rows, from 0 to `height`):
/// band `b` gets about `share[b]` of the face rows (a face's row range,
/// `RenderCache::face_rows`, stands for one span per row, the unit of the fill's work).
/// Faces are sampled (at most about 1024 per entity), so the cost does not grow with
/// the mesh; without any face the rows are split by `share` too.
fn balanced_bands(world: &World, height: usize, share: &[f64], work: &mut Vec<u32>, bounds: &mut Vec<usize>) {
    let bands = share.len().max(1);
    work.clear();
    work.resize(height + 1, 0);
    for p in world.query::<&RenderCache>().iter().filter(|p| p.visible) {
        let step = (p.face_rows.len() / 1024).max(1);
        for r in p.face_rows.iter().step_by(step) {
            let (r0, r1) = ((r[0] as usize).min(height), (r[1] as usize).min(height));
            if r0 < r1 {
                work[r0] = work[r0].wrapping_add(1);
                work[r1] = work[r1].wrapping_sub(1);
            }
        }
    }
    // Running sums: the face rows crossing each row, then their cumulative total.
    let (mut open, mut total) = (0u32, 0u64);
    for w in work.iter_mut().take(height) {
        open = open.wrapping_add(*w);
        *w = open;
        total += u64::from(open);
    }
    bounds.clear();
    bounds.push(0);
    let mut before = 0.0;
    let (mut acc, mut row) = (0u64, 0);
    for s in share.iter().take(bands - 1) {
        before += s;
        if total == 0 {
            bounds.push(((height as f64 * before) as usize).clamp(row, height));
            row = bounds[bounds.len() - 1];
            continue;
        }
        let target = (total as f64 * before) as u64;
        while row < height && acc + u64::from(work[row]) <= target {
            acc += u64::from(work[row]);
            row += 1;
        }
        bounds.push(row);
    }
    bounds.push(height);
}

/// Fills the bands between consecutive `bounds` (rows) of `color` and `depth` (which
/// start at row `bounds[0]`), splitting them in halves across the current rayon pool;
/// each band first clears its own rows, and records in its entry of `ends` when it
/// finished, in seconds since `start`. Returns the pixels written and the rectangle
/// touched.
#[allow(clippy::too_many_arguments)]
fn fill_bands(
    world: &World,
    ctx: &FrameContext,
    color: &mut [u32],
    depth: &mut [f32],
    width: usize,
    bounds: &[usize],
    clear: &PendingClear,
    start: Instant,
    ends: &mut [f64],
    samples: Option<FrameSamples<'_>>,
) -> (u64, Rect) {
    if bounds.len() <= 2 {
        let (row0, row1) = (bounds[0], bounds[bounds.len() - 1]);
        let scissor = Scissor { width, row0, row1 };
        let mut s = FrameStats::default();
        let t = fill_band(world, ctx, color, depth, scissor, clear, &mut s, samples);
        if let Some(end) = ends.first_mut() {
            *end = start.elapsed().as_secs_f64();
        }
        return (s.pixels_written, t);
    }
    let mid = bounds.len() / 2;
    let at = (bounds[mid] - bounds[0]) * width;
    let (c0, c1) = color.split_at_mut(at);
    let (d0, d1) = if depth.is_empty() {
        (&mut [][..], &mut [][..])
    } else {
        depth.split_at_mut(at)
    };
    let (e0, e1) = ends.split_at_mut(mid.min(ends.len()));
    let (s0, s1) = match samples.map(|s| s.split(bounds[mid] - bounds[0], mid)) {
        Some((s0, s1)) => (Some(s0), Some(s1)),
        None => (None, None),
    };
    let (a, b) = rayon::join(
        || fill_bands(world, ctx, c0, d0, width, &bounds[..=mid], clear, start, e0, s0),
        || fill_bands(world, ctx, c1, d1, width, &bounds[mid..], clear, start, e1, s1),
    );
    (a.0 + b.0, a.1.union(b.1))
}

/// How the fill's work is shared among its bands, learnt from the frames before: the
/// threads do not start a frame's bands at the same moment (the one that steals a band
/// starts later), nor run them at the same speed (a shared machine), so equal shares of
/// the estimated work do not finish together, and the frame waits for the last band.
/// After each frame every band's share is moved towards the one that would have made
/// the bands finish together, had each kept its speed (work per second, from its finish
/// time): a tenth of the way, so one slow frame moves it little. Which rows
/// a band holds changes nothing in the image (every pixel is computed alike in any
/// band).
#[derive(Debug, Clone, Default)]
pub(super) struct BandShares {
    /// Each band's fraction of the estimated work (they add up to 1).
    share: Vec<f64>,
    /// When each band finished in the last frame, in seconds from the start of the fill.
    end: Vec<f64>,
}

impl BandShares {
    /// The smallest share a band is given, as a fraction of an even share.
    const FLOOR: f64 = 0.25;
    /// How far, at most, one frame moves the shares towards its balance.
    const STEP: f64 = 0.1;

    /// Readies the shares for a frame of `bands` bands: even shares when the count
    /// changed (which allocates only then) or when not `adaptive`.
    fn begin(&mut self, bands: usize, adaptive: bool) {
        if self.share.len() != bands {
            self.share.clear();
            self.share.resize(bands, 0.0);
            self.end.clear();
            self.end.resize(bands, 0.0);
            self.share.fill(1.0 / bands as f64);
        } else if !adaptive {
            self.share.fill(1.0 / bands as f64);
        }
        self.end.fill(0.0);
    }

    /// Moves the shares towards the balance of the frame just filled (nothing when a
    /// band's time is missing or zero).
    fn learn(&mut self) {
        let n = self.share.len();
        if n < 2 || !self.end.iter().all(|&t| t > 0.0 && t.is_finite()) {
            return;
        }
        // Speeds in work per second; the balanced shares are proportional to them.
        let total: f64 = self.share.iter().zip(&self.end).map(|(s, t)| s / t).sum();
        let floor = Self::FLOOR / n as f64;
        for (s, t) in self.share.iter_mut().zip(&self.end) {
            let balanced = (*s / *t) / total;
            *s += Self::STEP * (balanced - *s);
        }
        // The shares still add up to 1; those below the floor are raised to it, and
        // the others lowered in proportion.
        let (low, rest) =
            self.share.iter().fold(
                (0usize, 0.0),
                |(k, r), &s| {
                    if s < floor {
                        (k + 1, r)
                    } else {
                        (k, r + s)
                    }
                },
            );
        if low > 0 {
            let scale = (1.0 - low as f64 * floor) / rest;
            self.share
                .iter_mut()
                .for_each(|s| *s = if *s < floor { floor } else { *s * scale });
        }
    }
}

/// Clears the rows of `scissor` (held by `color` and `depth`) as `clear` says and fills
/// them (and `samples` when the frame multisamples, which are then resolved into
/// `color`); returns the rectangle touched. With one sample per pixel the clear is done
/// row by row as the faces reach the rows ([`systems::fill::LazyClear`]), otherwise
/// before the fill.
#[allow(clippy::too_many_arguments)]
pub(super) fn fill_band(
    world: &World,
    ctx: &FrameContext,
    color: &mut [u32],
    depth: &mut [f32],
    scissor: Scissor,
    clear: &PendingClear,
    stats: &mut FrameStats,
    mut samples: Option<FrameSamples<'_>>,
) -> Rect {
    let lazy = samples.is_none();
    if !lazy {
        clear.apply(color, depth, scissor.width, scissor.row0, scissor.row1);
    }
    let mut band = Band {
        color,
        depth,
        scissor,
        touched: Rect::EMPTY,
        aa: None,
        clear: lazy.then_some(systems::fill::LazyClear {
            pending: *clear,
            next: scissor.row0,
        }),
    };
    // One sample per pixel: the whole frame, or, for the coverage storage, all but the
    // silhouette's pixels.
    if samples.as_ref().is_none_or(|s| s.is_coverage()) {
        systems::fill::run(world, ctx, &mut band, stats);
    }
    band.finish_clear();
    let Some(samples) = samples.as_mut() else {
        return band.touched;
    };
    let coverage = samples.is_coverage();
    band.aa = Some(samples.band(world, scissor));
    // The coverage pass writes nothing itself (the resolve does, over pixels the first
    // pass counted), so it does not count pixels.
    let mut pass = FrameStats::default();
    systems::fill::run(world, ctx, &mut band, if coverage { &mut pass } else { stats });
    let Band {
        color, touched, aa, ..
    } = band;
    if let Some(ms) = aa {
        super::multisample::resolve(ms, color, scissor, touched);
    }
    touched
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::framebuffer::Framebuffer;
    use crate::render::Renderer;
    use crate::systems::RenderCache;

    fn entity_with_rows(world: &mut World, rows: &[[u32; 2]]) {
        let prep = RenderCache {
            visible: true,
            face_rows: rows.to_vec(),
            ..RenderCache::default()
        };
        world.spawn((prep,));
    }

    fn bands_of(world: &World, height: usize, bands: usize) -> Vec<usize> {
        let (mut work, mut bounds) = (vec![], vec![]);
        balanced_bands(
            world,
            height,
            &vec![1.0 / bands as f64; bands],
            &mut work,
            &mut bounds,
        );
        bounds
    }

    #[test]
    fn bands_cover_every_row_in_order() {
        let mut world = World::new();
        assert_eq!(
            bands_of(&world, 100, 4),
            vec![0, 25, 50, 75, 100],
            "no faces: even split"
        );
        // Faces that start on the row where others end (a count that wraps below zero
        // and back in the running sums).
        entity_with_rows(&mut world, &[[10, 20], [20, 30], [0, 100], [95, 100], [50, 95]]);
        for bands in 1..=9 {
            let b = bands_of(&world, 100, bands);
            assert_eq!((b.len(), b[0], b[bands]), (bands + 1, 0, 100));
            assert!(b.windows(2).all(|w| w[0] <= w[1]), "{b:?}");
        }
    }

    #[test]
    fn bands_take_their_shares_of_the_work() {
        let mut world = World::new();
        let rows: Vec<[u32; 2]> = (0..100).map(|r| [r, r + 1]).collect();
        entity_with_rows(&mut world, &rows);
        let (mut work, mut bounds) = (vec![], vec![]);
        balanced_bands(&world, 100, &[0.75, 0.25], &mut work, &mut bounds);
        assert_eq!(bounds, vec![0, 75, 100]);
        balanced_bands(&world, 100, &[0.1, 0.6, 0.3], &mut work, &mut bounds);
        assert_eq!(bounds, vec![0, 10, 70, 100]);
        // Without faces the rows are shared alike.
        balanced_bands(&World::new(), 100, &[0.75, 0.25], &mut work, &mut bounds);
        assert_eq!(bounds, vec![0, 75, 100]);
    }

    /// Band `b` starts `delay[b]` seconds into the fill and does a unit of work in
    /// `cost[b]` seconds: its finish time for a share.
    fn finish(share: &[f64], delay: &[f64], cost: &[f64]) -> Vec<f64> {
        (0..share.len()).map(|b| delay[b] + share[b] * cost[b]).collect()
    }

    #[test]
    fn shares_learn_to_finish_the_bands_together() {
        let (delay, cost) = ([0.0, 0.05e-3, 0.02e-3], [1.0e-3, 1.3e-3, 0.9e-3]);
        let mut shares = BandShares::default();
        shares.begin(3, true);
        assert_eq!(shares.share, vec![1.0 / 3.0; 3]);
        let before = finish(&shares.share, &delay, &cost);
        for _ in 0..200 {
            shares.begin(3, true);
            shares.end = finish(&shares.share, &delay, &cost);
            shares.learn();
            assert!((shares.share.iter().sum::<f64>() - 1.0).abs() < 1e-12);
        }
        let after = finish(&shares.share, &delay, &cost);
        let spread = |t: &[f64]| {
            t.iter().cloned().fold(f64::MIN, f64::max) - t.iter().cloned().fold(f64::MAX, f64::min)
        };
        assert!(spread(&after) < 1e-3 * spread(&before), "{before:?} -> {after:?}");
        // The frame ends when the last band does: sooner than with even shares.
        let last = |t: &[f64]| t.iter().cloned().fold(f64::MIN, f64::max);
        assert!(last(&after) < last(&before));
    }

    #[test]
    fn one_slow_frame_or_a_missing_time_moves_the_shares_little() {
        let mut shares = BandShares::default();
        shares.begin(2, true);
        // A band that took 100 times as long (the machine paused it).
        shares.end = vec![1e-3, 0.1];
        shares.learn();
        assert!(shares.share[1] >= 0.5 * 0.9 - 1e-12, "{:?}", shares.share);
        // A band with no time (it did not run): no change.
        let kept = shares.share.clone();
        shares.begin(2, true);
        shares.end = vec![1e-3, 0.0];
        shares.learn();
        assert_eq!(shares.share, kept);
        // However slow a band, it keeps a quarter of an even share.
        for _ in 0..1000 {
            shares.begin(2, true);
            shares.end = vec![1e-3, 1.0];
            shares.learn();
        }
        assert!((shares.share[1] - 0.125).abs() < 1e-9, "{:?}", shares.share);
    }

    #[test]
    fn any_shares_give_the_same_image() {
        let size = (97, 83);
        let render = |renderer: &mut Renderer, shares: Option<Vec<f64>>| {
            let (mut world, _) = crate::scene::seed(24, 12, &Default::default()).unwrap();
            let mut fb = Framebuffer::new(size.0, size.1).unwrap();
            let mut frames = vec![];
            for _ in 0..3 {
                if let Some(s) = &shares {
                    renderer.bands.shares.begin(s.len(), true);
                    renderer.bands.shares.share = s.clone();
                }
                renderer.frame(&mut world, 0.3, &mut fb).unwrap();
                frames.push(fb.color().to_vec());
            }
            frames
        };
        let want = render(&mut Renderer::new(), None);
        for shares in [
            vec![0.5, 0.5],
            vec![0.05, 0.95],
            vec![0.9, 0.1],
            vec![0.2, 0.3, 0.5],
        ] {
            let mut r = Renderer::builder().threads(shares.len()).build().unwrap();
            assert_eq!(render(&mut r, Some(shares.clone())), want, "{shares:?}");
        }
    }

    #[test]
    fn bands_split_where_the_work_is_halved() {
        // All the faces in the bottom quarter: the split lands inside it, at its middle.
        let mut world = World::new();
        let rows: Vec<[u32; 2]> = (0..1000).map(|_| [750, 1000]).collect();
        entity_with_rows(&mut world, &rows);
        let b = bands_of(&world, 1000, 2);
        assert!((870..=880).contains(&b[1]), "{b:?}");
    }
}
