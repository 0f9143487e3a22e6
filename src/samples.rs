//! Anti-aliasing: how many coverage samples a pixel has ([`Samples`]: 1, 4, 8 or 16)
//! and where they lie.
//!
//! With `N > 1` the renderer multisamples: coverage (and, where the frame needs the
//! depth test, depth) is decided at `N` points of each pixel, the colour is shaded once
//! per pixel per triangle at the pixel centre, and the pixel's colour is the box-filtered
//! mean of its samples. `N = 1` is the plain renderer, pixel for pixel.
//!
//! ## Sample positions
//! The samples of a pixel are `N` sub-rows at `y = (s + ½)/N` (`s = 0..N`), sample `s` at
//! `x = (π(s) + ½)/N` for a permutation `π` of `0..N`: an N-rooks pattern, so every
//! sub-row and every sub-column holds one sample, and an edge close to horizontal or
//! vertical crosses the samples one at a time (`N + 1` coverage levels, where a regular
//! `√N × √N` grid gives `√N + 1`). A scanline renderer walks the sub-rows like rows, each
//! with its own x offset. The offsets are dyadic (`k/2N`), exact in f32 next to any pixel
//! coordinate below 2¹⁸, so sample positions are computed without rounding.
//!
//! | N | π | edge error | closest pair (toroidal, pixels) |
//! |---|---|---|---|
//! | 4 | 1 3 0 2 (the rotated grid) | 0.0912 | 0.354 |
//! | 8 | 1 5 7 2 4 0 6 3 | 0.0553 | 0.280 |
//! | 16 | 6 11 2 15 9 5 0 12 8 4 14 1 10 7 3 13 | 0.0319 | 0.177 |
//!
//! The *edge error* is what anti-aliasing is for: the RMS difference between the
//! fraction of the samples a straight edge leaves inside and the pixel area it leaves
//! inside, over edges at every angle and every offset that crosses the pixel (in units
//! of the colour step across the edge; [`edge_error`]). The 8-sample permutation is the
//! best of all 8! = 40 320 on 6000 random edges (and within 0.5 % of the best on
//! [`edge_error`]'s edges); the 16-sample one the best of 60 hill climbs over swaps from
//! random starts on the random edges. The earlier patterns, chosen for the largest
//! closest pair instead (0 3 6 1 4 7 2 5, a lattice, and
//! 14 9 5 12 0 8 4 13 1 6 10 3 15 7 11 2), score 0.0609 and 0.0348:
//! lattices line their samples up along a few directions, and an edge along one of them
//! crosses several samples at once. On the seed scene (640x480, Gouraud 512x256, against
//! the 16x16 area image) the edge RMSE went 7.93 → 7.12 at 8 samples and 4.42 → 4.12 at
//! 16. Direct3D's standard 8x pattern scores 0.0567. No 8 points, in rooks or not, do much
//! better: a search over free positions (40 climbs) found 0.0493 against 0.0545 for
//! this pattern on the same random edges, and one sample per sub-row is what the
//! scanline walk needs. A test below checks the table.

use std::fmt;
use std::str::FromStr;

/// The number of samples per pixel: 1 (no anti-aliasing, the default), 4, 8 or 16.
///
/// ```
/// use phong_raster::Samples;
/// let s = Samples::try_from(4).unwrap();
/// assert_eq!(s.count(), 4);
/// assert_eq!("16".parse::<Samples>().unwrap(), Samples::X16);
/// assert!(Samples::try_from(3).is_err()); // only 1, 4, 8 and 16
/// assert_eq!(Samples::default(), Samples::X1);
/// ```
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default)]
pub enum Samples {
    /// One sample at the pixel centre: no anti-aliasing.
    #[default]
    X1,
    /// Four samples (a rotated grid).
    X4,
    /// Eight samples.
    X8,
    /// Sixteen samples.
    X16,
}

/// An unsupported sample count.
#[derive(Debug, Clone, Copy, PartialEq, Eq, thiserror::Error)]
#[error("unsupported anti-aliasing sample count {0}: use 1, 4, 8 or 16")]
pub struct SamplesError(pub u32);

const PI4: [u8; 4] = [1, 3, 0, 2];
const PI8: [u8; 8] = [1, 5, 7, 2, 4, 0, 6, 3];
const PI16: [u8; 16] = [6, 11, 2, 15, 9, 5, 0, 12, 8, 4, 14, 1, 10, 7, 3, 13];

impl Samples {
    /// Every supported count, in increasing order.
    pub const ALL: [Samples; 4] = [Samples::X1, Samples::X4, Samples::X8, Samples::X16];

    /// The number of samples per pixel.
    pub const fn count(self) -> u32 {
        match self {
            Samples::X1 => 1,
            Samples::X4 => 4,
            Samples::X8 => 8,
            Samples::X16 => 16,
        }
    }

    /// The next count after this one, back to 1 after 16 (the window's key).
    pub fn cycle(self) -> Samples {
        match self {
            Samples::X1 => Samples::X4,
            Samples::X4 => Samples::X8,
            Samples::X8 => Samples::X16,
            Samples::X16 => Samples::X1,
        }
    }

    /// The horizontal sample index `π(s)` of each sub-row `s` (see the module doc).
    pub fn permutation(self) -> &'static [u8] {
        match self {
            Samples::X1 => &[0],
            Samples::X4 => &PI4,
            Samples::X8 => &PI8,
            Samples::X16 => &PI16,
        }
    }

    /// Sample `s`'s position inside its pixel, `[x, y]` in `(0, 1)`:
    /// `[(π(s) + ½)/N, (s + ½)/N]` (exact in f32). For `N = 1`, the centre.
    ///
    /// ```
    /// use phong_raster::Samples;
    /// assert_eq!(Samples::X1.position(0), [0.5, 0.5]);
    /// assert_eq!(Samples::X4.position(0), [0.375, 0.125]);
    /// ```
    pub fn position(self, s: usize) -> [f32; 2] {
        let n = self.count() as f32;
        let pi = self.permutation()[s];
        [(f32::from(pi) + 0.5) / n, (s as f32 + 0.5) / n]
    }
}

/// The edge error of `samples` (see the module doc): over `M = 16 384` edges
/// `x cos θ + y sin θ < d` that cross the unit pixel, the RMS of
/// `(samples inside)/N − (area inside)`, the area computed exactly. Edge `k` has
/// `θ = 2π·frac(½ + k/g)` and `d` at the fraction `frac(½ + k/g²)` of the offsets that
/// cross the pixel, `g = 1.3247…` the plastic number (Roberts' R2 sequence: well spread
/// over directions and offsets, and unlike a regular grid of them, in step with no
/// pattern).
///
/// ```
/// use phong_raster::samples::edge_error;
/// use phong_raster::Samples;
/// // One sample at the centre: in or out, whatever the area the edge leaves.
/// assert!((edge_error(Samples::X1) - 0.249).abs() < 0.001);
/// assert!(edge_error(Samples::X16) < edge_error(Samples::X8));
/// ```
pub fn edge_error(samples: Samples) -> f64 {
    edge_error_of(samples.permutation())
}

/// [`edge_error`] of the N-rooks pattern of any permutation `pi` of `0..N` (sample `s` at
/// `[(π(s) + ½)/N, (s + ½)/N]`, as [`Samples::position`]).
fn edge_error_of(pi: &[u8]) -> f64 {
    let n = pi.len();
    let points: Vec<[f64; 2]> = (0..n)
        .map(|k| [(f64::from(pi[k]) + 0.5) / n as f64, (k as f64 + 0.5) / n as f64])
        .collect();
    const M: usize = 16_384;
    const G: f64 = 1.324_717_957_244_746;
    let mut sum = 0.0;
    for k in 0..M {
        let t = (0.5 + k as f64 / G).fract() * std::f64::consts::TAU;
        let f = (0.5 + k as f64 / (G * G)).fract();
        let (c, s) = (t.cos(), t.sin());
        let corners = [0.0, c, s, c + s];
        let lo = corners.iter().copied().fold(f64::INFINITY, f64::min);
        let hi = corners.iter().copied().fold(f64::NEG_INFINITY, f64::max);
        let d = lo + f * (hi - lo);
        let inside = points.iter().filter(|p| p[0] * c + p[1] * s < d).count();
        let e = inside as f64 / n as f64 - half_plane_area(c, s, d);
        sum += e * e;
    }
    (sum / M as f64).sqrt()
}

/// The area of `{x cos θ + y sin θ < d}` within the unit square: the square clipped by
/// the half-plane (one Sutherland–Hodgman step), then the shoelace formula.
fn half_plane_area(c: f64, s: f64, d: f64) -> f64 {
    let square = [[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]];
    let f = |p: [f64; 2]| d - (p[0] * c + p[1] * s);
    let mut poly: Vec<[f64; 2]> = Vec::with_capacity(5);
    for k in 0..4 {
        let (p, q) = (square[k], square[(k + 1) % 4]);
        let (fp, fq) = (f(p), f(q));
        if fp >= 0.0 {
            poly.push(p);
        }
        if (fp >= 0.0) != (fq >= 0.0) {
            let t = fp / (fp - fq);
            poly.push([p[0] + t * (q[0] - p[0]), p[1] + t * (q[1] - p[1])]);
        }
    }
    let m = poly.len();
    let twice: f64 = (0..m)
        .map(|k| {
            let (p, q) = (poly[k], poly[(k + 1) % m]);
            p[0] * q[1] - q[0] * p[1]
        })
        .sum();
    twice.abs() / 2.0
}

impl TryFrom<u32> for Samples {
    type Error = SamplesError;

    fn try_from(n: u32) -> Result<Self, SamplesError> {
        match n {
            1 => Ok(Samples::X1),
            4 => Ok(Samples::X4),
            8 => Ok(Samples::X8),
            16 => Ok(Samples::X16),
            n => Err(SamplesError(n)),
        }
    }
}

impl FromStr for Samples {
    type Err = String;

    fn from_str(s: &str) -> Result<Self, String> {
        let n: u32 = s
            .trim()
            .parse()
            .map_err(|_| format!("anti-aliasing takes a sample count (1, 4, 8 or 16), not {s:?}"))?;
        Samples::try_from(n).map_err(|e| e.to_string())
    }
}

impl fmt::Display for Samples {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}", self.count())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The smallest toroidal distance between two samples, in pixels.
    fn closest(s: Samples) -> f32 {
        let n = s.count() as usize;
        let mut best = f32::INFINITY;
        for a in 0..n {
            for b in a + 1..n {
                let (pa, pb) = (s.position(a), s.position(b));
                let d = |u: f32, v: f32| {
                    let d = (u - v).abs();
                    d.min(1.0 - d)
                };
                best = best.min(d(pa[0], pb[0]).hypot(d(pa[1], pb[1])));
            }
        }
        best
    }

    #[test]
    fn every_pattern_is_n_rooks_and_spread_as_the_table_says() {
        for s in Samples::ALL {
            let mut p = s.permutation().to_vec();
            p.sort_unstable();
            assert_eq!(p, (0..s.count() as u8).collect::<Vec<_>>(), "{s}");
            for k in 0..s.count() as usize {
                let [x, y] = s.position(k);
                assert!(x > 0.0 && x < 1.0 && y > 0.0 && y < 1.0);
                // Dyadic: exact next to a pixel coordinate.
                assert_eq!((x * 64.0).fract(), 0.0);
            }
        }
        for (s, want, pair) in [
            (Samples::X4, 0.0912, 0.354),
            (Samples::X8, 0.0553, 0.280),
            (Samples::X16, 0.0319, 0.177),
        ] {
            assert!((closest(s) - pair).abs() < 1e-3, "{s}: {}", closest(s));
            assert!((edge_error(s) - want).abs() < 1e-4, "{s}: {}", edge_error(s));
        }
    }

    #[test]
    fn the_patterns_beat_the_lattices_and_direct3d_at_edges() {
        // (pattern, another, the largest ratio of their edge errors)
        for (s, old, ratio) in [
            (Samples::X8, &[0u8, 3, 6, 1, 4, 7, 2, 5][..], 0.95), // the lattice before
            (Samples::X8, &[7, 2, 4, 0, 6, 3, 1, 5], 1.0),        // Direct3D 8x
            (
                Samples::X16,
                &[14, 9, 5, 12, 0, 8, 4, 13, 1, 6, 10, 3, 15, 7, 11, 2],
                0.95,
            ),
        ] {
            let (new, old_error) = (edge_error(s), edge_error_of(old));
            assert!(new < ratio * old_error, "{s}: {new} against {old:?}: {old_error}");
        }
    }

    #[test]
    fn half_plane_areas_are_exact() {
        assert!((half_plane_area(1.0, 0.0, 0.25) - 0.25).abs() < 1e-12);
        assert!((half_plane_area(0.0, 1.0, 2.0) - 1.0).abs() < 1e-12);
        assert_eq!(half_plane_area(0.0, 1.0, -1.0), 0.0);
        let r = std::f64::consts::FRAC_1_SQRT_2;
        // The diagonal x + y < 1 halves the square.
        assert!((half_plane_area(r, r, r) - 0.5).abs() < 1e-12);
    }

    #[test]
    fn counts_round_trip_and_others_are_refused() {
        for s in Samples::ALL {
            assert_eq!(Samples::try_from(s.count()), Ok(s));
            assert_eq!(s.to_string().parse::<Samples>(), Ok(s));
        }
        for n in [0, 2, 3, 5, 32, u32::MAX] {
            assert_eq!(Samples::try_from(n), Err(SamplesError(n)));
        }
        assert!("x".parse::<Samples>().unwrap_err().contains("sample count"));
        assert!("2".parse::<Samples>().unwrap_err().contains("1, 4, 8 or 16"));
        let mut s = Samples::X1;
        for want in [Samples::X4, Samples::X8, Samples::X16, Samples::X1] {
            s = s.cycle();
            assert_eq!(s, want);
        }
    }
}
