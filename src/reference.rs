//! The exact answer for the seed scene and the error figures that compare a frame with it.
//!
//! The seed scene (see `SEED_SCENE.md`) is an orthographic view, down −Z, of the unit sphere at
//! the origin, lit by one white directional light with the Phong model. For the *exact* sphere the
//! image does not depend on the animation frame, so it can be evaluated per pixel in `f64`:
//!
//! * pixel (i, j) (row 0 at the top) has its centre at world
//!   `x = (i + 0.5 − W/2) / r`, `y = (H/2 − (j + 0.5)) / r`, with `r` the sphere radius in pixels;
//! * the pixel is covered when `x² + y² < 1`; its normal is `N = (x, y, sqrt(1 − x² − y²))`;
//! * with `V = (0, 0, 1)`, `L` the unit direction towards the light and `R = 2N(N·L) − L`,
//!   `C = color·(kd·max(N·L, 0) + ka) + specular·ks·s`, where `s = max(R·V, 0)^n` when `N·L > 0`
//!   and `s = 0` otherwise;
//! * each channel is clamped to [0, 1] and stored as `round(255·c)`.
//!
//! [`compare`] and [`compare_nonblack`] measure a rendered frame against that image: colour error
//! (RMSE, maximum, PSNR) over the pixels both cover, and silhouette agreement as the
//! intersection-over-union of the covered sets ([`Accuracy`]).

/// Parameters of the exact sphere image. `Default` is the seed scene at 640×480
/// (`ExactSphere::seed(640, 480)`); use [`ExactSphere::seed`] for other sizes.
///
/// The image is W×H pixels, row 0 at the top, world +Y up. Pixel (i, j) has its centre at world
/// `x = (i + 0.5 − W/2) / radius_px`, `y = (H/2 − (j + 0.5)) / radius_px`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ExactSphere {
    /// Image width W in pixels.
    pub width: u32,
    /// Image height H in pixels.
    pub height: u32,
    /// Pixels per world unit, i.e. the sphere's radius in pixels:
    /// seed value `0.8 · min(W, H) / 2` (use [`ExactSphere::seed`]).
    pub radius_px: f64,
    /// Surface colour `Cs` (linear RGB, 0..1); seed: cyan (0, 1, 1).
    pub color: [f64; 3],
    /// Ambient coefficient `ka`; seed: 0.4.
    pub ka: f64,
    /// Diffuse coefficient `kd`; seed: 0.6.
    pub kd: f64,
    /// Specular coefficient `ks`; seed: 0.7.
    pub ks: f64,
    /// Phong exponent `n`; seed: 4. For `n = 0` the specular factor is 1 wherever `N·L > 0`.
    pub shininess: f64,
    /// Specular (light) colour `Cwhite`; seed: white (1, 1, 1).
    pub specular: [f64; 3],
    /// Unit direction towards the light, in world space; seed: `normalize(−1, 1, 1)`.
    /// It is used as given (not renormalized), so it must be of unit length.
    pub light: [f64; 3],
}

impl Default for ExactSphere {
    /// The seed scene at 640×480: `ExactSphere::seed(640, 480)`.
    fn default() -> Self {
        Self::seed(640, 480)
    }
}

impl ExactSphere {
    /// The seed scene at `width`×`height`: `radius_px = 0.8 · min(W, H) / 2`, colour cyan
    /// (0, 1, 1), `ka = 0.4`, `kd = 0.6`, `ks = 0.7`, `n = 4`, white specular, and the light
    /// direction `L = normalize(−1, 1, 1) = (−1, 1, 1)/√3`.
    pub fn seed(width: u32, height: u32) -> Self {
        let inv_sqrt3 = 1.0 / 3.0_f64.sqrt();
        Self {
            width,
            height,
            radius_px: 0.8 * f64::from(width.min(height)) / 2.0,
            color: [0.0, 1.0, 1.0],
            ka: 0.4,
            kd: 0.6,
            ks: 0.7,
            shininess: 4.0,
            specular: [1.0, 1.0, 1.0],
            light: [-inv_sqrt3, inv_sqrt3, inv_sqrt3],
        }
    }

    /// Number of pixels, `W · H`.
    fn len(&self) -> usize {
        self.width as usize * self.height as usize
    }

    /// Exact colour at the centre of pixel (i, j) (row 0 at the top), each channel clamped to
    /// [0, 1] but not yet quantized; `None` if the centre is outside the disc (`x² + y² >= 1`).
    ///
    /// With `x = (i + 0.5 − W/2)/r`, `y = (H/2 − (j + 0.5))/r`, `N = (x, y, sqrt(1 − x² − y²))`,
    /// `V = (0, 0, 1)`, `L = self.light` and `R = 2N(N·L) − L` (so `R·V = 2·N_z·(N·L) − L_z`):
    ///
    /// `C = color·(kd·max(N·L, 0) + ka) + specular·ks·s`, with `s = max(R·V, 0)^n` when
    /// `N·L > 0` and `s = 0` otherwise (the clamp comes before the power; for `n = 0`, `s = 1`
    /// wherever `N·L > 0`). Each channel is then clamped to [0, 1].
    ///
    /// Pixels outside the image (`i >= W` or `j >= H`) are evaluated by the same formula.
    pub fn shade(&self, i: u32, j: u32) -> Option<[f64; 3]> {
        self.unclamped(i, j).map(|c| c.map(|v| v.clamp(0.0, 1.0)))
    }

    /// [`ExactSphere::shade`] before the final clamp: a channel above 1 saturates.
    pub fn unclamped(&self, i: u32, j: u32) -> Option<[f64; 3]> {
        let x = (f64::from(i) + 0.5 - f64::from(self.width) / 2.0) / self.radius_px;
        let y = (f64::from(self.height) / 2.0 - (f64::from(j) + 0.5)) / self.radius_px;
        let r2 = x * x + y * y;
        // A NaN (radius 0) counts as outside.
        if r2 >= 1.0 || r2.is_nan() {
            return None;
        }
        let z = (1.0 - r2).sqrt();
        let [lx, ly, lz] = self.light;
        let n_dot_l = x * lx + y * ly + z * lz;
        let (diffuse, spec) = if n_dot_l > 0.0 {
            // R·V with V = (0, 0, 1) is the z component of R = 2N(N·L) − L.
            let r_dot_v = (2.0 * z * n_dot_l - lz).max(0.0);
            let s = if self.shininess == 0.0 {
                1.0
            } else {
                r_dot_v.powf(self.shininess)
            };
            (n_dot_l, s)
        } else {
            (0.0, 0.0)
        };
        let base = self.kd * diffuse + self.ka;
        let ks_s = self.ks * spec;
        Some(std::array::from_fn(|k| {
            self.color[k] * base + self.specular[k] * ks_s
        }))
    }

    /// The exact 8-bit image and its coverage mask, both row-major `W·H`, row 0 at the top.
    ///
    /// A covered pixel is packed `0x00RRGGBB` with each channel `round(255·c)` (`f64::round`,
    /// half away from zero) of [`ExactSphere::shade`]'s clamped colour; an uncovered pixel is the
    /// background 0 and `false` in the mask. (A covered pixel can itself be 0 only if its colour
    /// rounds to black, which never happens in the seed scene: its ambient term alone is
    /// 0.4 on green and blue.)
    pub fn image(&self) -> (Vec<u32>, Vec<bool>) {
        let mut pixels = vec![0u32; self.len()];
        let mut mask = vec![false; self.len()];
        let w = self.width as usize;
        if w == 0 {
            return (pixels, mask);
        }
        for (j, (prow, mrow)) in pixels.chunks_mut(w).zip(mask.chunks_mut(w)).enumerate() {
            for (i, (p, m)) in prow.iter_mut().zip(mrow.iter_mut()).enumerate() {
                if let Some(c) = self.shade(i as u32, j as u32) {
                    *p = pack(quantize(c));
                    *m = true;
                }
            }
        }
        (pixels, mask)
    }
}

/// `round(255·c)` per channel, `c` already in [0, 1].
fn quantize(c: [f64; 3]) -> [u8; 3] {
    c.map(|v| (255.0 * v).round() as u8)
}

/// Pack 8-bit channels as `0x00RRGGBB`.
fn pack([r, g, b]: [u8; 3]) -> u32 {
    (u32::from(r) << 16) | (u32::from(g) << 8) | u32::from(b)
}

/// Unpack `0x00RRGGBB` into channel values (the top byte is ignored).
fn unpack(p: u32) -> [f64; 3] {
    [
        f64::from((p >> 16) & 0xff),
        f64::from((p >> 8) & 0xff),
        f64::from(p & 0xff),
    ]
}

/// Error figures of a frame against the exact answer, as computed by [`compare`].
///
/// Let B be the set of pixels covered by both the frame and the exact disc, F and E the pixels
/// covered only by the frame and only by the exact disc. For `p ∈ B` and channel `k ∈ {R, G, B}`,
/// `frame[p][k]` is the frame's 8-bit value and `exact[p][k] = round(255·c[p][k])` the
/// **quantized** exact value — what a perfect 8-bit renderer would write — so that a perfect
/// renderer scores `rmse = max = 0`. (Against the unquantized `255·c` even a perfect renderer
/// would keep a quantization floor of ≈ 1/√12 ≈ 0.29 steps.)
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Accuracy {
    /// Root-mean-square colour error in 8-bit steps over B and all three channels:
    /// `sqrt( Σ_{p∈B} Σ_k (frame[p][k] − exact[p][k])² / (3·|B|) )`, with `exact` the quantized
    /// `round(255·c)`. `NaN` when B is empty.
    pub rmse: f64,
    /// Largest absolute error `max_{p∈B, k} |frame[p][k] − exact[p][k]|` in 8-bit steps (quantized
    /// exact values, as for `rmse`). `NaN` when B is empty.
    pub max: f64,
    /// Peak signal-to-noise ratio in dB: `20·log10(255 / rmse)`; `f64::INFINITY` when
    /// `rmse == 0`, `NaN` when B is empty.
    pub psnr: f64,
    /// Silhouette intersection-over-union: `|B| / (|B| + |F| + |E|)`, i.e. |covered by both| /
    /// |covered by either|. 1 when neither covers any pixel.
    pub iou: f64,
    /// `|B|`: pixels covered by both the frame and the exact disc.
    pub both: usize,
    /// `|F|`: pixels covered by the frame but not by the exact disc.
    pub frame_only: usize,
    /// `|E|`: pixels covered by the exact disc but not by the frame.
    pub exact_only: usize,
}

/// Compare a frame with the exact answer.
///
/// `frame` is row-major `W·H` (row 0 at the top), each pixel `0x00RRGGBB` (the top byte is
/// ignored); frame pixel `p` counts as covered when `covered[p]` is true. The exact coverage is
/// the disc `x² + y² < 1` of [`ExactSphere::shade`]. Colour error is measured over the pixels
/// both cover, against the quantized exact image `round(255·c)` (see [`Accuracy`] for the
/// formulas). No image is allocated: the exact colour is evaluated pixel by pixel.
///
/// # Panics
/// If `frame.len()` or `covered.len()` differs from `W·H`.
pub fn compare(exact: &ExactSphere, frame: &[u32], covered: &[bool]) -> Accuracy {
    compare_with(exact, frame, covered, true)
}

/// [`compare`] with the frame's coverage taken as "pixel != 0" (the background is black,
/// 0x000000).
///
/// # Panics
/// If `frame.len()` differs from `W·H`.
pub fn compare_nonblack(exact: &ExactSphere, frame: &[u32]) -> Accuracy {
    let covered: Vec<bool> = frame.iter().map(|&p| p & 0x00ff_ffff != 0).collect();
    compare(exact, frame, &covered)
}

/// The body of [`compare`]; with `quantized == false` the reference is the unquantized `255·c`
/// instead of `round(255·c)` (used by the tests to measure the quantization floor).
fn compare_with(exact: &ExactSphere, frame: &[u32], covered: &[bool], quantized: bool) -> Accuracy {
    let n = exact.len();
    assert_eq!(
        frame.len(),
        n,
        "frame has {} pixels, expected W·H = {n}",
        frame.len()
    );
    assert_eq!(
        covered.len(),
        n,
        "coverage has {} entries, expected W·H = {n}",
        covered.len()
    );
    let w = exact.width as usize;
    let (mut both, mut frame_only, mut exact_only) = (0usize, 0usize, 0usize);
    let mut sum_sq = 0.0f64;
    let mut max = 0.0f64;
    if w > 0 {
        for (j, (frow, crow)) in frame.chunks(w).zip(covered.chunks(w)).enumerate() {
            for (i, (&p, &cov)) in frow.iter().zip(crow).enumerate() {
                match (exact.shade(i as u32, j as u32), cov) {
                    (Some(c), true) => {
                        both += 1;
                        let reference = if quantized {
                            quantize(c).map(f64::from)
                        } else {
                            c.map(|v| 255.0 * v)
                        };
                        let got = unpack(p);
                        for k in 0..3 {
                            let d = got[k] - reference[k];
                            sum_sq += d * d;
                            max = max.max(d.abs());
                        }
                    }
                    (Some(_), false) => exact_only += 1,
                    (None, true) => frame_only += 1,
                    (None, false) => {}
                }
            }
        }
    }
    let (rmse, max, psnr) = if both == 0 {
        (f64::NAN, f64::NAN, f64::NAN)
    } else {
        let rmse = (sum_sq / (3 * both) as f64).sqrt();
        let psnr = if rmse == 0.0 {
            f64::INFINITY
        } else {
            20.0 * (255.0 / rmse).log10()
        };
        (rmse, max, psnr)
    };
    let union = both + frame_only + exact_only;
    let iou = if union == 0 {
        1.0
    } else {
        both as f64 / union as f64
    };
    Accuracy {
        rmse,
        max,
        psnr,
        iou,
        both,
        frame_only,
        exact_only,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The centre pixel (W/2, H/2) = (320, 240) of the seed at 640×480, by hand:
    /// r = 192, x = 0.5/192, y = −0.5/192, z = sqrt(1 − 2·(0.5/192)²) = 0.99999321829…,
    /// N·L = (−x + y + z)/√3 = 0.57433932111…, R·V = 2z(N·L) − 1/√3 = 0.57132058304…,
    /// s = (R·V)⁴ = 0.10654166583…, so
    /// R = 0.7·s = 0.07457916608…, G = B = 0.6·(N·L) + 0.4 + 0.7·s = 0.81918275875…,
    /// i.e. 255·C = (19.0177, 208.8916, 208.8916) → (19, 209, 209) = 0x13D1D1.
    #[test]
    fn centre_pixel_640x480() {
        let s = ExactSphere::seed(640, 480);
        assert_eq!(s.radius_px, 192.0);
        let c = s.shade(320, 240).unwrap();
        let expected = [0.07457916608205326, 0.8191827587523858, 0.8191827587523858];
        for k in 0..3 {
            assert!((c[k] - expected[k]).abs() < 1e-12, "{c:?} vs {expected:?}");
        }
        let (img, mask) = s.image();
        assert!(mask[240 * 640 + 320]);
        assert_eq!(img[240 * 640 + 320], 0x13D1D1);
    }

    #[test]
    fn outside_and_default() {
        let s = ExactSphere::default();
        assert_eq!(s, ExactSphere::seed(640, 480));
        assert_eq!(s.shade(0, 0), None);
        assert_eq!(s.shade(639, 479), None);
        // Seed light is unit length.
        let l = s.light;
        assert!((l[0] * l[0] + l[1] * l[1] + l[2] * l[2] - 1.0).abs() < 1e-15);
        // The rim facing away from the light has only ambient: column 320, bottom rows of the
        // disc have N·L < 0 (N ≈ (0, −1, 0)): colour = ka·Cs = (0, 0.4, 0.4).
        let c = s.shade(320, 431).unwrap();
        assert_eq!(c, [0.0, 0.4, 0.4]);
    }

    /// Mirroring x ↔ −x (column i ↔ W−1−i) together with the light's x component is an exact
    /// symmetry (bit for bit, as the pixel-centre coordinates negate exactly); likewise y ↔ −y
    /// (row j ↔ H−1−j) with the light's y component.
    #[test]
    fn mirror_symmetry_with_flipped_light() {
        for &(w, h) in &[(640u32, 480u32), (101, 77), (64, 64)] {
            let s = ExactSphere::seed(w, h);
            let mut sx = s;
            sx.light[0] = -s.light[0];
            let mut sy = s;
            sy.light[1] = -s.light[1];
            for j in 0..h {
                for i in 0..w {
                    assert_eq!(s.shade(i, j), sx.shade(w - 1 - i, j), "x mirror at ({i},{j})");
                    assert_eq!(s.shade(i, j), sy.shade(i, h - 1 - j), "y mirror at ({i},{j})");
                }
            }
            // Without flipping the light the image is not mirror symmetric.
            assert_ne!(s.image().0, {
                let (img, _) = s.image();
                let mut m = img.clone();
                for j in 0..h as usize {
                    m[j * w as usize..(j + 1) * w as usize].reverse();
                }
                m
            });
        }
    }

    /// With L ∝ (−1, 1, 1) the scene is symmetric under (x, y) → (−y, −x), the reflection about
    /// the image diagonal through the light's projection (−1, 1). For a square image that maps
    /// pixel (i, j) to (j, i): the image equals its transpose. (The other diagonal is not a
    /// symmetry.)
    #[test]
    fn square_image_is_its_own_transpose() {
        let n = 257u32;
        let s = ExactSphere::seed(n, n);
        let mut anti_differs = false;
        for j in 0..n {
            for i in 0..n {
                assert_eq!(s.shade(i, j), s.shade(j, i), "({i},{j})");
                if s.shade(i, j) != s.shade(n - 1 - j, n - 1 - i) {
                    anti_differs = true;
                }
            }
        }
        assert!(anti_differs);
    }

    #[test]
    fn disc_area_matches_pi_r_squared() {
        for &(w, h) in &[(640u32, 480u32), (1920, 1080), (800, 800), (333, 517)] {
            let s = ExactSphere::seed(w, h);
            let (_, mask) = s.image();
            let count = mask.iter().filter(|&&m| m).count() as f64;
            let area = std::f64::consts::PI * s.radius_px * s.radius_px;
            let rel = (count - area).abs() / area;
            assert!(rel < 1e-3, "{w}x{h}: {count} vs {area} ({rel:e})");
        }
    }

    #[test]
    fn self_comparison_is_perfect() {
        let s = ExactSphere::seed(640, 480);
        let (img, mask) = s.image();
        let covered = mask.iter().filter(|&&m| m).count();
        for a in [compare(&s, &img, &mask), compare_nonblack(&s, &img)] {
            assert_eq!(a.rmse, 0.0);
            assert_eq!(a.max, 0.0);
            assert_eq!(a.psnr, f64::INFINITY);
            assert_eq!(a.iou, 1.0);
            assert_eq!((a.both, a.frame_only, a.exact_only), (covered, 0, 0));
        }
        // Every covered pixel is non-black, so compare_nonblack sees the same coverage.
        assert!(img.iter().zip(&mask).all(|(&p, &m)| (p != 0) == m));
    }

    #[test]
    fn one_pixel_change() {
        let s = ExactSphere::seed(640, 480);
        let (mut img, mask) = s.image();
        let both = mask.iter().filter(|&&m| m).count();
        let p = 240 * 640 + 320; // 0x13D1D1
        img[p] = 0x13D1D1 - 10; // blue 209 → 199
        let a = compare(&s, &img, &mask);
        let expected = (100.0 / (3.0 * both as f64)).sqrt();
        assert!((a.rmse - expected).abs() < 1e-12, "{} vs {expected}", a.rmse);
        assert_eq!(a.max, 10.0);
        assert!((a.psnr - 20.0 * (255.0 / expected).log10()).abs() < 1e-9);
        assert_eq!((a.both, a.frame_only, a.exact_only, a.iou), (both, 0, 0, 1.0));
        // Three channels changed by 3, 4 and 12: sum of squares 9 + 16 + 144 = 169.
        let (mut img, _) = s.image();
        img[p] = pack([19 + 3, 209 - 4, 209 + 12]);
        let a = compare(&s, &img, &mask);
        let expected = (169.0 / (3.0 * both as f64)).sqrt();
        assert!((a.rmse - expected).abs() < 1e-12);
        assert_eq!(a.max, 12.0);
        // The top byte is ignored.
        let (mut img, _) = s.image();
        img[p] |= 0xff00_0000;
        assert_eq!(compare(&s, &img, &mask).rmse, 0.0);
    }

    #[test]
    fn shifted_by_one_pixel() {
        let (w, h) = (640usize, 480usize);
        let s = ExactSphere::seed(w as u32, h as u32);
        let (img, mask) = s.image();
        // Shift right by one column: frame(i, j) = exact(i − 1, j).
        let mut shifted = vec![0u32; w * h];
        for j in 0..h {
            for i in 1..w {
                shifted[j * w + i] = img[j * w + i - 1];
            }
        }
        let a = compare_nonblack(&s, &shifted);
        // Expected counts, from the mask directly.
        let (mut both, mut fo, mut eo) = (0, 0, 0);
        for j in 0..h {
            for i in 0..w {
                let e = mask[j * w + i];
                let f = i > 0 && mask[j * w + i - 1];
                match (f, e) {
                    (true, true) => both += 1,
                    (true, false) => fo += 1,
                    (false, true) => eo += 1,
                    _ => {}
                }
            }
        }
        assert_eq!((a.both, a.frame_only, a.exact_only), (both, fo, eo));
        // Each of the disc's rows loses its leftmost pixel and gains one past its right end; the
        // disc spans rows 48..=431 (|H/2 − j − 0.5| < 192), i.e. 384 rows.
        let disc = mask.iter().filter(|&&m| m).count();
        assert_eq!((fo, eo), (384, 384));
        assert_eq!(both, disc - 384);
        let iou = both as f64 / (disc + 384) as f64;
        assert!((a.iou - iou).abs() < 1e-15 && a.iou < 1.0);
        assert!(a.rmse > 0.0 && a.rmse.is_finite() && a.max >= 1.0);
        println!("shift by 1 px at 640x480: {a:?}");
    }

    #[test]
    fn empty_overlap_and_empty_images() {
        let s = ExactSphere::seed(16, 16);
        let a = compare_nonblack(&s, &[0; 256]);
        assert!(a.rmse.is_nan() && a.max.is_nan() && a.psnr.is_nan());
        assert_eq!(a.iou, 0.0);
        assert_eq!(a.frame_only, 0);
        assert!(a.exact_only > 0);
        let z = ExactSphere::seed(0, 0);
        assert_eq!(z.image(), (vec![], vec![]));
        let a = compare_nonblack(&z, &[]);
        assert_eq!((a.iou, a.both), (1.0, 0));
    }

    #[test]
    #[should_panic]
    fn wrong_size_panics() {
        compare_nonblack(&ExactSphere::seed(4, 4), &[0; 15]);
    }

    /// The quantization floor: the quantized exact image against the unquantized 255·c.
    #[test]
    fn quantization_floor() {
        for &(w, h) in &[(640u32, 480u32), (1920, 1080)] {
            let s = ExactSphere::seed(w, h);
            let (img, mask) = s.image();
            let q = compare(&s, &img, &mask);
            let u = compare_with(&s, &img, &mask, false);
            println!(
                "{w}x{h}: covered {}, vs quantized rmse {} max {}; vs unquantized rmse {} max {} psnr {}",
                q.both, q.rmse, q.max, u.rmse, u.max, u.psnr
            );
            assert_eq!(q.rmse, 0.0);
            // Rounding error is at most 1/2 and, except where the channels clamp (exact 0 or
            // 255, or the constant ambient-only region), roughly uniform: RMSE ≤ 1/√12 ≈ 0.289.
            assert!(u.max <= 0.5 && u.rmse > 0.0 && u.rmse <= 0.2887);
            // Over the channel values that are not exact integers (clamped to 0 or 255, or the
            // ambient-only 0.4·255 = 102), the rounding error is close to uniform on [−½, ½].
            let (mut n, mut sum_sq) = (0usize, 0.0f64);
            for j in 0..h {
                for i in 0..w {
                    if let Some(c) = s.shade(i, j) {
                        for v in c.map(|v| 255.0 * v) {
                            if v != v.round() {
                                n += 1;
                                sum_sq += (v - v.round()).powi(2);
                            }
                        }
                    }
                }
            }
            let rmse_free = (sum_sq / n as f64).sqrt();
            println!(
                "  {n} of {} channel values non-integer; their rounding rmse {rmse_free}",
                3 * q.both
            );
            // Not exactly 1/√12: where a channel varies slowly near an integer (e.g. the red
            // specular term fading to 0 at the highlight's edge) the errors are not uniform.
            assert!(rmse_free > 0.27 && rmse_free < 1.0 / 12f64.sqrt());
        }
    }

    #[test]
    fn timing_1920x1080() {
        let s = ExactSphere::seed(1920, 1080);
        let t = std::time::Instant::now();
        let (img, mask) = s.image();
        let t_img = t.elapsed();
        let t = std::time::Instant::now();
        let a = compare(&s, &img, &mask);
        let t_cmp = t.elapsed();
        println!("1920x1080: image {t_img:?}, compare {t_cmp:?}");
        assert_eq!(a.rmse, 0.0);
    }
}
