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
//! | N | π | closest pair (toroidal, pixels) |
//! |---|---|---|
//! | 4 | 1 3 0 2 (the rotated grid) | 0.354 |
//! | 8 | 0 3 6 1 4 7 2 5 | 0.354 |
//! | 16 | 14 9 5 12 0 8 4 13 1 6 10 3 15 7 11 2 | 0.225 |
//!
//! The 8- and 16-sample permutations were found by a small search (hill climbing over
//! swaps from 200 random starts) for the largest smallest distance between two samples on
//! the torus (the pattern repeats from pixel to pixel), ties broken by fewer closest
//! pairs; Direct3D's standard 8x pattern scores 0.280 by the same measure. A test below
//! checks the table's figures.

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
const PI8: [u8; 8] = [0, 3, 6, 1, 4, 7, 2, 5];
const PI16: [u8; 16] = [14, 9, 5, 12, 0, 8, 4, 13, 1, 6, 10, 3, 15, 7, 11, 2];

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
        for (s, want) in [(Samples::X4, 0.354), (Samples::X8, 0.354), (Samples::X16, 0.225)] {
            assert!((closest(s) - want).abs() < 1e-3, "{s}: {}", closest(s));
        }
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
