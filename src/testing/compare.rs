//! The figures of one frame against another (or against an exact reference), and the
//! [`Tolerance`] that holds them.

use super::TestingError;
use crate::framebuffer::Framebuffer;
use crate::reference::ExactScene;
use std::fmt;
use std::str::FromStr;

/// How far a frame may be from its reference, and how the figures are taken.
///
/// [`Tolerance::exact`] (the [`Default`]) is bit-identical images. [`Tolerance::new`] sets no
/// limit at all, and each setter adds one; limits not set are not checked:
///
/// ```
/// use phong_raster::testing::Tolerance;
/// let t = Tolerance::new().rmse(0.15).iou(0.999).margin(2.0);
/// assert_eq!(t.to_string(), "rmse=0.15,iou=0.999,margin=2");
/// assert_eq!("rmse=0.15,iou=0.999,margin=2".parse::<Tolerance>().unwrap(), t);
/// assert_eq!("exact".parse::<Tolerance>().unwrap(), Tolerance::exact());
/// assert_eq!(Tolerance::exact().to_string(), "rmse=0,max=0,iou=1");
/// ```
///
/// A frame passes when every figure is within its limit ([`Tolerance::violations`] lists
/// those that are not): `rmse ≤ rmse`, `max ≤ max`, `iou ≥ iou`, and at most `over_share` of
/// the measured pixels differ by more than `threshold` steps in some channel.
///
/// As text (`FromStr`, `Display`, the `--tolerance` of `phong-raster compare`): a comma-separated
/// list, applied left to right to [`Tolerance::new`]: `exact`, `machines` (the presets) or
/// `none` (no limits), `rmse=F`, `max=N`, `iou=F`, `over=T:S` (threshold `T` steps, share `S`
/// as a fraction or a percentage: `over=2:0.1%`), `margin=PX`, `background=#RRGGBB`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Tolerance {
    /// Largest RMSE allowed, in 8-bit steps over the measured pixels (∞: no limit).
    pub rmse: f64,
    /// Largest channel difference allowed over the measured pixels, in steps (255: no
    /// limit).
    pub max: u8,
    /// Smallest silhouette intersection-over-union allowed, over all pixels (0: no limit).
    pub iou: f64,
    /// The channel difference (steps) above which a measured pixel counts as "over".
    pub threshold: u8,
    /// Largest share (0..=1) of the measured pixels allowed over `threshold` (1: no limit).
    pub over_share: f64,
    /// Pixels this close to a silhouette (in pixels) are left out of the colour figures (0:
    /// none). Against an [`ExactScene`] the silhouettes are its true outlines
    /// ([`ExactScene::interior`]); between two frames they are the edges of either frame's
    /// coverage (a pixel is left out when a pixel of other coverage lies within `margin`
    /// of it, centre to centre, in either frame).
    pub margin: f64,
    /// The colour of uncovered pixels, `0x00RRGGBB` (black): a pixel is covered when it
    /// differs from it. Against an [`ExactScene`] its own background is used instead.
    pub background: u32,
}

impl Default for Tolerance {
    /// [`Tolerance::exact`].
    fn default() -> Self {
        Tolerance::exact()
    }
}

impl Tolerance {
    /// No limits (every frame passes) until the setters add some; black background.
    pub const fn new() -> Tolerance {
        Tolerance {
            rmse: f64::INFINITY,
            max: 255,
            iou: 0.0,
            threshold: 0,
            over_share: 1.0,
            margin: 0.0,
            background: 0,
        }
    }

    /// Bit-identical: every pixel equal (no colour error, no coverage change), black
    /// background: `Tolerance::new().rmse(0.0).max(0).iou(1.0)`.
    pub const fn exact() -> Tolerance {
        Tolerance {
            rmse: 0.0,
            max: 0,
            iou: 1.0,
            ..Tolerance::new()
        }
    }

    /// For a reference made on another machine: RMSE ≤ 0.1, at most 0.1 % of the measured
    /// pixels more than 1 step off (by any amount: a pixel centre on an edge may fall on the
    /// neighbouring flat face), IoU ≥ 0.999. On x86-64 with the same build the images are
    /// bit-identical (see the [module documentation](super#determinism) for what is promised
    /// and tested); this allows for what may differ elsewhere: a platform's `powf`, `sin`,
    /// `cos` or `tan` rounding differently in the last place, which moves a colour across a
    /// rounding boundary (1 step) or a vertex across a pixel centre.
    pub const fn across_machines() -> Tolerance {
        Tolerance {
            rmse: 0.1,
            iou: 0.999,
            threshold: 1,
            over_share: 0.001,
            ..Tolerance::new()
        }
    }

    /// This tolerance with the RMSE limit `rmse` (steps).
    pub fn rmse(self, rmse: f64) -> Tolerance {
        Tolerance { rmse, ..self }
    }

    /// This tolerance with the largest channel difference `max` (steps).
    pub fn max(self, max: u8) -> Tolerance {
        Tolerance { max, ..self }
    }

    /// This tolerance with the smallest IoU `iou`.
    pub fn iou(self, iou: f64) -> Tolerance {
        Tolerance { iou, ..self }
    }

    /// This tolerance allowing `share` (0..=1) of the measured pixels to differ by more than
    /// `threshold` steps.
    pub fn over(self, threshold: u8, share: f64) -> Tolerance {
        Tolerance {
            threshold,
            over_share: share,
            ..self
        }
    }

    /// This tolerance leaving out pixels within `margin` pixels of a silhouette.
    pub fn margin(self, margin: f64) -> Tolerance {
        Tolerance { margin, ..self }
    }

    /// This tolerance with the background `0x00RRGGBB` (the top byte is ignored).
    pub fn background(self, background: u32) -> Tolerance {
        Tolerance {
            background: background & 0x00ff_ffff,
            ..self
        }
    }

    /// The limits `figures` break, one phrase each (empty: it passes).
    ///
    /// ```
    /// use phong_raster::testing::{compare, Tolerance};
    /// use phong_raster::Framebuffer;
    /// let a = Framebuffer::from_pixels(2, 1, &[0x101010, 0x101010]).unwrap();
    /// let b = Framebuffer::from_pixels(2, 1, &[0x101010, 0x101013]).unwrap();
    /// let f = compare(&a, &b, &Tolerance::exact()).unwrap();
    /// assert_eq!(Tolerance::exact().violations(&f), ["rmse 1.2247 > 0", "max 3 > 0"]);
    /// assert!(Tolerance::new().max(3).passes(&f));
    /// ```
    pub fn violations(&self, f: &Figures) -> Vec<String> {
        let mut v = Vec::new();
        if !(f.rmse <= self.rmse) {
            v.push(format!("rmse {:.4} > {}", f.rmse, self.rmse));
        }
        if f.max > self.max {
            v.push(format!("max {} > {}", f.max, self.max));
        }
        if !(f.iou >= self.iou) {
            v.push(format!("iou {:.5} < {}", f.iou, self.iou));
        }
        if self.over_share < 1.0 {
            let allowed = (self.over_share * f.measured as f64).floor();
            if f.over as f64 > allowed {
                v.push(format!(
                    "{} pixels over {} steps > {allowed} ({} of {} measured)",
                    f.over,
                    self.threshold,
                    percent(self.over_share),
                    f.measured
                ));
            }
        }
        v
    }

    /// Whether `figures` are within every limit.
    pub fn passes(&self, figures: &Figures) -> bool {
        self.violations(figures).is_empty()
    }
}

fn percent(share: f64) -> String {
    format!("{}%", share * 100.0)
}

impl fmt::Display for Tolerance {
    /// The text form, the limits that are set (`none` for none), which parses back to the same
    /// tolerance.
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let mut items = Vec::new();
        if self.rmse != f64::INFINITY {
            items.push(format!("rmse={}", self.rmse));
        }
        if self.max != 255 {
            items.push(format!("max={}", self.max));
        }
        if self.iou != 0.0 {
            items.push(format!("iou={}", self.iou));
        }
        if self.over_share < 1.0 || self.threshold != 0 {
            items.push(format!("over={}:{}", self.threshold, percent(self.over_share)));
        }
        if self.margin != 0.0 {
            items.push(format!("margin={}", self.margin));
        }
        if self.background != 0 {
            items.push(format!("background=#{:06x}", self.background));
        }
        if items.is_empty() {
            f.write_str("none")
        } else {
            f.write_str(&items.join(","))
        }
    }
}

impl FromStr for Tolerance {
    type Err = TestingError;

    fn from_str(spec: &str) -> Result<Tolerance, TestingError> {
        let bad = |reason: String| TestingError::Tolerance {
            spec: spec.to_string(),
            reason,
        };
        let number = |key: &str, v: &str| -> Result<f64, TestingError> {
            match v.trim().parse::<f64>() {
                Ok(x) if x.is_finite() && x >= 0.0 => Ok(x),
                _ => Err(bad(format!("{key} must be a number >= 0, got '{v}'"))),
            }
        };
        let share = |v: &str| -> Result<f64, TestingError> {
            let v = v.trim();
            let x = match v.strip_suffix('%') {
                Some(p) => number("the share", p)? / 100.0,
                None => number("the share", v)?,
            };
            if x > 1.0 {
                return Err(bad(format!("the share {v} is more than all the pixels")));
            }
            Ok(x)
        };
        let steps = |key: &str, v: &str| -> Result<u8, TestingError> {
            v.trim().parse::<u8>().map_err(|_| {
                bad(format!(
                    "{key} must be a whole number of steps 0..=255, got '{v}'"
                ))
            })
        };
        let mut t = Tolerance::new();
        for item in spec.split(',').map(str::trim).filter(|s| !s.is_empty()) {
            let (key, value) = match item.split_once('=') {
                Some((k, v)) => (k.trim(), Some(v)),
                None => (item, None),
            };
            match (key, value) {
                ("exact", None) => t = Tolerance::exact(),
                ("machines", None) => t = Tolerance::across_machines(),
                ("none", None) => t = Tolerance::new(),
                ("rmse", Some(v)) => t = t.rmse(number("rmse", v)?),
                ("max", Some(v)) => t = t.max(steps("max", v)?),
                ("iou", Some(v)) => {
                    let x = number("iou", v)?;
                    if x > 1.0 {
                        return Err(bad(format!("iou is at most 1, got {v}")));
                    }
                    t = t.iou(x)
                }
                ("over", Some(v)) => {
                    let (th, s) = v
                        .split_once(':')
                        .ok_or_else(|| bad(format!("over=THRESHOLD:SHARE, e.g. over=2:0.1%, got '{v}'")))?;
                    t = t.over(steps("the threshold", th)?, share(s)?)
                }
                ("margin", Some(v)) => t = t.margin(number("margin", v)?),
                ("background", Some(v)) => {
                    let hex = v.trim().trim_start_matches('#');
                    let c = u32::from_str_radix(hex, 16)
                        .ok()
                        .filter(|_| hex.len() == 6)
                        .ok_or_else(|| bad(format!("background=#RRGGBB, got '{v}'")))?;
                    t = t.background(c)
                }
                _ => {
                    return Err(bad(format!(
                        "unknown item '{item}' (expected exact, machines, none, rmse=, max=, iou=, \
                         over=T:S, margin=, background=#RRGGBB)"
                    )))
                }
            }
        }
        Ok(t)
    }
}

/// The figures of an actual frame against a reference, as [`compare`] and [`compare_exact`]
/// take them (the project's figures, those of [`crate::reference::Accuracy`]).
///
/// B is the set of pixels both images cover (a pixel is covered when it is not the
/// background), M ⊆ B the pixels measured: those of B at least [`Tolerance::margin`] from a
/// silhouette (all of B with margin 0). Colour differences are in 8-bit steps, per channel.
/// An empty M gives `rmse = 0`, `max = 0`, `psnr = ∞` (then the IoU tells whether anything
/// was expected).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Figures {
    /// Image width.
    pub width: u32,
    /// Image height.
    pub height: u32,
    /// Root-mean-square channel difference over M.
    pub rmse: f64,
    /// Largest channel difference over M.
    pub max: u8,
    /// `20·log10(255 / rmse)` in dB, `∞` for `rmse = 0`.
    pub psnr: f64,
    /// `|B| / |covered by either|` over all pixels; 1 when neither covers any.
    pub iou: f64,
    /// `|B|`.
    pub both: usize,
    /// Pixels only the actual frame covers.
    pub actual_only: usize,
    /// Pixels only the reference covers.
    pub reference_only: usize,
    /// `|M|`.
    pub measured: usize,
    /// The threshold of `over`, in steps (the tolerance's).
    pub threshold: u8,
    /// Pixels of M with a channel differing by more than `threshold`.
    pub over: usize,
}

impl Figures {
    /// Whether the two images were identical: every pixel of both equal (no colour error, no
    /// coverage change, nothing left out).
    pub fn identical(&self) -> bool {
        self.max == 0 && self.actual_only == 0 && self.reference_only == 0 && self.measured == self.both
    }

    /// The figures as one JSON object (numbers; `psnr` is `null` when infinite).
    ///
    /// ```
    /// use phong_raster::testing::{compare, Tolerance};
    /// use phong_raster::Framebuffer;
    /// let a = Framebuffer::from_pixels(2, 1, &[0x101010, 0]).unwrap();
    /// let json = compare(&a, &a, &Tolerance::exact()).unwrap().to_json();
    /// assert!(json.starts_with(r#"{"width":2,"height":1,"rmse":0,"max":0,"psnr":null,"iou":1,"#), "{json}");
    /// ```
    pub fn to_json(&self) -> String {
        let num = |x: f64| {
            if x.is_finite() {
                format!("{x}")
            } else {
                "null".to_string()
            }
        };
        format!(
            "{{\"width\":{},\"height\":{},\"rmse\":{},\"max\":{},\"psnr\":{},\"iou\":{},\"both\":{},\
             \"actual_only\":{},\"reference_only\":{},\"measured\":{},\"threshold\":{},\"over\":{}}}",
            self.width,
            self.height,
            num(self.rmse),
            self.max,
            num(self.psnr),
            num(self.iou),
            self.both,
            self.actual_only,
            self.reference_only,
            self.measured,
            self.threshold,
            self.over
        )
    }
}

impl fmt::Display for Figures {
    /// One line: `rmse 0.0685 max 1 psnr 71.41 dB iou 0.99986; 0 of 55449 measured px over 1
    /// step; covered by both 57954, only actual 0, only reference 8; 640x480`.
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "rmse {:.4} max {} psnr {:.2} dB iou {:.5}; {} of {} measured px over {} step{}; \
             covered by both {}, only actual {}, only reference {}; {}x{}",
            self.rmse,
            self.max,
            self.psnr,
            self.iou,
            self.over,
            self.measured,
            self.threshold,
            if self.threshold == 1 { "" } else { "s" },
            self.both,
            self.actual_only,
            self.reference_only,
            self.width,
            self.height
        )
    }
}

/// The figures of `actual` against the frame `reference`, taken as `tolerance` says (its
/// background, threshold and margin); hold them to it with [`Tolerance::violations`].
///
/// # Errors
/// [`TestingError::SizeMismatch`] when the sizes differ.
///
/// ```
/// use phong_raster::prelude::*;
/// use phong_raster::testing::{compare, Tolerance};
///
/// let (mut world, _) = scene::seed(32, 16, &SceneOptions::default()).unwrap();
/// let mut a = Framebuffer::new(64, 48).unwrap();
/// Renderer::new().render(&mut world, &mut a).unwrap();
/// let mut b = a.clone();
/// Renderer::builder().threads(2).build().unwrap().render(&mut world, &mut b).unwrap();
/// let f = compare(&a, &b, &Tolerance::exact()).unwrap();
/// assert!(f.identical() && Tolerance::exact().passes(&f));
/// ```
pub fn compare(
    actual: &Framebuffer,
    reference: &Framebuffer,
    tolerance: &Tolerance,
) -> Result<Figures, TestingError> {
    let size = same_size(actual, (reference.width(), reference.height()))?;
    let bg = tolerance.background & 0x00ff_ffff;
    let cov = |p: &[u32]| p.iter().map(|&c| c & 0x00ff_ffff != bg).collect::<Vec<bool>>();
    let (ca, cr) = (cov(actual.color()), cov(reference.color()));
    let measure = if tolerance.margin > 0.0 {
        let (ea, er) = (
            edge_band(&ca, size, tolerance.margin),
            edge_band(&cr, size, tolerance.margin),
        );
        ea.iter().zip(&er).map(|(a, b)| !a && !b).collect()
    } else {
        vec![true; ca.len()]
    };
    Ok(figures(
        size,
        (actual.color(), &ca),
        (reference.color(), &cr),
        &measure,
        tolerance.threshold,
    ))
}

/// The figures of `actual` against the exact answer `exact` (its quantized image
/// `round(255·c)`, its coverage, its true silhouettes for the margin, its background), the
/// threshold and margin taken from `tolerance`. With margin `m` the colour figures equal
/// those of [`compare_interior(exact, actual, m)`](crate::reference::compare_interior).
///
/// # Errors
/// [`TestingError::SizeMismatch`] when the sizes differ.
///
/// ```
/// use phong_raster::prelude::*;
/// use phong_raster::testing::{compare_exact, ExactScene, Tolerance};
///
/// let (mut world, _) = scene::seed(128, 64, &SceneOptions { mode: ShadingMode::Phong, ..Default::default() }).unwrap();
/// let mut fb = Framebuffer::new(320, 240).unwrap();
/// Renderer::new().render(&mut world, &mut fb).unwrap();
/// let exact = ExactScene::from_world(&world, 320, 240).unwrap();
/// let t = Tolerance::new().rmse(0.3).iou(0.998).margin(1.0);
/// let f = compare_exact(&fb, &exact, &t).unwrap();
/// assert!(t.passes(&f), "{f}");
/// ```
pub fn compare_exact(
    actual: &Framebuffer,
    exact: &ExactScene,
    tolerance: &Tolerance,
) -> Result<Figures, TestingError> {
    let size = same_size(actual, (exact.width(), exact.height()))?;
    let (pixels, cr) = exact.image();
    let bg = exact.background();
    let ca: Vec<bool> = actual.color().iter().map(|&c| c & 0x00ff_ffff != bg).collect();
    let measure = exact.interior(tolerance.margin);
    Ok(figures(
        size,
        (actual.color(), &ca),
        (&pixels, &cr),
        &measure,
        tolerance.threshold,
    ))
}

fn same_size(actual: &Framebuffer, reference: (u32, u32)) -> Result<(u32, u32), TestingError> {
    let a = (actual.width(), actual.height());
    if a != reference {
        return Err(TestingError::SizeMismatch { actual: a, reference });
    }
    Ok(a)
}

/// Pixels within `margin` (centre to centre) of a pixel of other coverage.
pub(super) fn edge_band(cov: &[bool], (w, h): (u32, u32), margin: f64) -> Vec<bool> {
    let (w, h) = (w as usize, h as usize);
    let r = margin.floor() as isize;
    let offsets: Vec<(isize, isize)> = (-r..=r)
        .flat_map(|dy| (-r..=r).map(move |dx| (dx, dy)))
        .filter(|&(dx, dy)| (dx * dx + dy * dy) as f64 <= margin * margin && (dx, dy) != (0, 0))
        .collect();
    let mut band = vec![false; cov.len()];
    for j in 0..h {
        for i in 0..w {
            let c = cov[j * w + i];
            // Only pixels next to a change start a search.
            let edge = (i > 0 && cov[j * w + i - 1] != c)
                || (i + 1 < w && cov[j * w + i + 1] != c)
                || (j > 0 && cov[(j - 1) * w + i] != c)
                || (j + 1 < h && cov[(j + 1) * w + i] != c);
            if !edge {
                continue;
            }
            for &(dx, dy) in &offsets {
                let (x, y) = (i as isize + dx, j as isize + dy);
                if x >= 0 && y >= 0 && (x as usize) < w && (y as usize) < h {
                    let q = y as usize * w + x as usize;
                    if cov[q] != c {
                        band[j * w + i] = true;
                        band[q] = true;
                    }
                }
            }
        }
    }
    band
}

/// The figures, in the order and arithmetic of [`crate::reference::compare`] (row by row,
/// channel by channel), so that they agree with it to the last digit.
fn figures(
    (width, height): (u32, u32),
    (actual, ca): (&[u32], &[bool]),
    (reference, cr): (&[u32], &[bool]),
    measure: &[bool],
    threshold: u8,
) -> Figures {
    let (mut both, mut actual_only, mut reference_only, mut measured, mut over) = (0, 0, 0, 0, 0);
    let mut sum_sq = 0.0f64;
    let mut max = 0u8;
    for p in 0..actual.len() {
        match (ca[p], cr[p]) {
            (true, true) => {
                both += 1;
                if !measure[p] {
                    continue;
                }
                measured += 1;
                let (a, r) = (
                    crate::framebuffer::unpack(actual[p]),
                    crate::framebuffer::unpack(reference[p]),
                );
                let mut worst = 0u8;
                for k in 0..3 {
                    let d = f64::from(a[k]) - f64::from(r[k]);
                    sum_sq += d * d;
                    worst = worst.max(a[k].abs_diff(r[k]));
                }
                max = max.max(worst);
                over += usize::from(worst > threshold);
            }
            (true, false) => actual_only += 1,
            (false, true) => reference_only += 1,
            (false, false) => {}
        }
    }
    let rmse = if measured == 0 {
        0.0
    } else {
        (sum_sq / (3 * measured) as f64).sqrt()
    };
    let psnr = crate::reference::psnr(rmse);
    let iou = crate::reference::iou(both, both + actual_only + reference_only);
    Figures {
        width,
        height,
        rmse,
        max,
        psnr,
        iou,
        both,
        actual_only,
        reference_only,
        measured,
        threshold,
        over,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The band against its definition, by brute force: a pixel is in it when a pixel of
    /// other coverage lies within `margin`, centre to centre.
    #[test]
    fn edge_band_is_its_definition() {
        let (w, h) = (23usize, 17usize);
        let mut seed = 12345u32;
        let cov: Vec<bool> = (0..w * h)
            .map(|k| {
                seed = seed.wrapping_mul(1_103_515_245).wrapping_add(12345);
                // Blobs: a disc and noise.
                let (x, y) = ((k % w) as f64 - 11.0, (k / w) as f64 - 8.0);
                x * x + y * y < 30.0 || (seed >> 16).is_multiple_of(11)
            })
            .collect();
        for margin in [0.5, 1.0, 1.5, 2.0, 2.9] {
            let band = edge_band(&cov, (w as u32, h as u32), margin);
            for p in 0..w * h {
                let (px, py) = ((p % w) as f64, (p / w) as f64);
                let near = (0..w * h).any(|q| {
                    let (qx, qy) = ((q % w) as f64, (q / w) as f64);
                    cov[q] != cov[p] && (px - qx).hypot(py - qy) <= margin
                });
                assert_eq!(band[p], near, "pixel {p} at margin {margin}");
            }
        }
    }
}
