//! Exact answers, ray-traced in `f64`, and the error figures that compare a frame with them.
//!
//! Two references live here:
//!
//! * [`ExactSphere`]: the seed scene (see `SEED_SCENE.md`) in closed form, an orthographic view,
//!   down −Z, of the unit sphere at the origin, lit by one white directional light with the Phong
//!   model. [`compare`] and [`compare_nonblack`] measure a frame against it.
//! * [`ExactScene`]: any scene of spheres (entities drawing a [`Mesh::uv_sphere`](crate::Mesh::uv_sphere)
//!   with a uniform scale), under any camera (orthographic or perspective) and any lights
//!   (directional and point, coloured, summed, with the ambient light), read from a [`hecs::World`]
//!   exactly as the renderer reads it. [`compare_interior`] measures a frame against it away from
//!   the silhouettes; [`ExactScene::area_image`] averages it over each pixel's area (an `n × n`
//!   box filter, [`AreaImage`]) and [`compare_area`] measures a frame against that over every
//!   pixel and at the silhouettes ([`EdgeAccuracy`]): the measure of anti-aliasing.
//!
//! "Exact" is the true sphere shaded per pixel: the image that every shading mode approaches as the
//! tessellation grows (flat, Gouraud and Phong shading all converge to it). For the seed scene the
//! exact image does not depend on the animation frame:
//!
//! * pixel (i, j) (row 0 at the top) has its centre at world
//!   `x = (i + 0.5 − W/2) / r`, `y = (H/2 − (j + 0.5)) / r`, with `r` the sphere radius in pixels;
//! * the pixel is covered when `x² + y² < 1`; its normal is `N = (x, y, sqrt(1 − x² − y²))`;
//! * with `V = (0, 0, 1)`, `L` the unit direction towards the light and `R = 2N(N·L) − L`,
//!   `C = color·(kd·max(N·L, 0) + ka) + specular·ks·s`, where `s = max(R·V, 0)^n` when `N·L > 0`
//!   and `s = 0` otherwise;
//! * each channel is clamped to [0, 1] and stored as `round(255·c)`.
//!
//! The comparisons report colour error (RMSE, maximum, PSNR) over the pixels both cover, and
//! silhouette agreement as the intersection-over-union of the covered sets ([`Accuracy`]).

use crate::components::{Ambient, Camera, Light, LightKind, MeshRef, Projection, ShadingMode, Transform};
use crate::optics::{Material, MaterialError};
use crate::render::RenderError;
use glam::{DMat4, DVec3};
use hecs::{Entity, World};

mod textured;
pub use textured::{sample as texture_sample, sphere_uv};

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
        exact_image(self.width, self.height, 0, |i, j| self.shade(i, j))
    }
}

/// The `width × height` image of `shade` (clamped colours, `None` where uncovered) and its
/// coverage mask: covered pixels `round(255·c)` per channel, packed; the others `background`.
fn exact_image(
    width: u32,
    height: u32,
    background: u32,
    shade: impl Fn(u32, u32) -> Option<[f64; 3]>,
) -> (Vec<u32>, Vec<bool>) {
    let len = width as usize * height as usize;
    let mut pixels = vec![background; len];
    let mut mask = vec![false; len];
    let w = width as usize;
    if w == 0 {
        return (pixels, mask);
    }
    for (j, (prow, mrow)) in pixels.chunks_mut(w).zip(mask.chunks_mut(w)).enumerate() {
        for (i, (p, m)) in prow.iter_mut().zip(mrow.iter_mut()).enumerate() {
            if let Some(c) = shade(i as u32, j as u32) {
                *p = pack(quantize(c));
                *m = true;
            }
        }
    }
    (pixels, mask)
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

/// Error figures of a frame against the exact answer, as computed by [`compare`] (and
/// [`compare_interior`]).
///
/// Let B be the set of pixels covered by both the frame and the exact answer, F and E the pixels
/// covered only by the frame and only by the exact answer, and M ⊆ B the pixels the colour error
/// is measured over (M = B for [`compare`]; for [`compare_interior`] the pixels of B away from
/// the silhouettes). For `p ∈ M` and channel `k ∈ {R, G, B}`, `frame[p][k]` is the frame's 8-bit
/// value and `exact[p][k] = round(255·c[p][k])` the **quantized** exact value — what a perfect
/// 8-bit renderer would write — so that a perfect renderer scores `rmse = max = 0`. (Against the
/// unquantized `255·c` even a perfect renderer would keep a quantization floor of ≈ 1/√12 ≈ 0.29
/// steps.)
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Accuracy {
    /// Root-mean-square colour error in 8-bit steps over M and all three channels:
    /// `sqrt( Σ_{p∈M} Σ_k (frame[p][k] − exact[p][k])² / (3·|M|) )`, with `exact` the quantized
    /// `round(255·c)`. `NaN` when M is empty.
    pub rmse: f64,
    /// Largest absolute error `max_{p∈M, k} |frame[p][k] − exact[p][k]|` in 8-bit steps (quantized
    /// exact values, as for `rmse`). `NaN` when M is empty.
    pub max: f64,
    /// Peak signal-to-noise ratio in dB: `20·log10(255 / rmse)`; `f64::INFINITY` when
    /// `rmse == 0`, `NaN` when M is empty.
    pub psnr: f64,
    /// Silhouette intersection-over-union over all pixels: `|B| / (|B| + |F| + |E|)`, i.e.
    /// |covered by both| / |covered by either|. 1 when neither covers any pixel.
    pub iou: f64,
    /// `|B|`: pixels covered by both the frame and the exact answer.
    pub both: usize,
    /// `|F|`: pixels covered by the frame but not by the exact answer.
    pub frame_only: usize,
    /// `|E|`: pixels covered by the exact answer but not by the frame.
    pub exact_only: usize,
    /// `|M|`: the pixels of B the colour error is measured over (`both` for [`compare`]).
    pub measured: usize,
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
    tally(
        (exact.width, exact.height),
        |i, j| exact.shade(i, j),
        frame,
        covered,
        |_| true,
        quantized,
    )
}

/// The figures of `frame` (with coverage `covered`) against the exact colours `shade(i, j)` of a
/// `size.0 × size.1` image, the colour error measured over the pixels both cover for which
/// `measure(p)` holds (`p` the row-major index).
fn tally(
    (width, height): (u32, u32),
    shade: impl Fn(u32, u32) -> Option<[f64; 3]>,
    frame: &[u32],
    covered: &[bool],
    measure: impl Fn(usize) -> bool,
    quantized: bool,
) -> Accuracy {
    let n = width as usize * height as usize;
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
    let w = width as usize;
    let (mut both, mut frame_only, mut exact_only, mut measured) = (0usize, 0usize, 0usize, 0usize);
    let mut sum_sq = 0.0f64;
    let mut max = 0.0f64;
    if w > 0 {
        for (j, (frow, crow)) in frame.chunks(w).zip(covered.chunks(w)).enumerate() {
            for (i, (&p, &cov)) in frow.iter().zip(crow).enumerate() {
                match (shade(i as u32, j as u32), cov) {
                    (Some(c), true) => {
                        both += 1;
                        if !measure(j * w + i) {
                            continue;
                        }
                        measured += 1;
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
    let (rmse, max, psnr) = if measured == 0 {
        (f64::NAN, f64::NAN, f64::NAN)
    } else {
        let rmse = (sum_sq / (3 * measured) as f64).sqrt();
        (rmse, max, psnr(rmse))
    };
    let iou = iou(both, both + frame_only + exact_only);
    Accuracy {
        rmse,
        max,
        psnr,
        iou,
        both,
        frame_only,
        exact_only,
        measured,
    }
}

/// Why a world has no [`ExactScene`].
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ReferenceError {
    /// The world's camera cannot render (none, several, or unusable numbers), exactly as
    /// [`Renderer::render`](crate::Renderer::render) would report it.
    #[error("{0}")]
    Camera(#[from] RenderError),
    /// A drawable entity's mesh was not made by [`Mesh::uv_sphere`](crate::Mesh::uv_sphere)
    /// (see [`Mesh::is_unit_sphere`](crate::Mesh::is_unit_sphere)).
    #[error(
        "entity {entity:?} draws a mesh that is not a UV sphere (Mesh::uv_sphere): the exact \
         reference knows only spheres"
    )]
    NotASphere {
        /// The entity.
        entity: Entity,
    },
    /// A sphere's [`Transform::scale`] has unequal or negative components.
    #[error(
        "entity {entity:?} has the scale {scale:?}: an exact sphere needs a uniform scale \
         (three equal components, not negative)"
    )]
    NotUniform {
        /// The entity.
        entity: Entity,
        /// Its scale.
        scale: [f32; 3],
    },
    /// A sphere's transform has a NaN or infinite number (or a zero rotation).
    #[error("entity {entity:?} has a non-finite transform (translation, rotation or scale)")]
    NonFinite {
        /// The entity.
        entity: Entity,
    },
    /// A sphere's material is unusable ([`Material::validate`]).
    #[error("entity {entity:?}: {source}")]
    Material {
        /// The entity.
        entity: Entity,
        /// What is wrong with its material.
        source: MaterialError,
    },
}

/// An `f32` of the scene read as the shortest decimal that rounds to it (`0.4f32` is 0.4,
/// not 0.4000000059604645): what the user wrote, so the exact answer does not inherit the
/// `f32` rounding of its inputs.
fn decimal(v: f32) -> f64 {
    if v.is_finite() {
        v.to_string().parse().unwrap_or(f64::from(v))
    } else {
        f64::from(v)
    }
}

fn decimal3(v: glam::Vec3) -> DVec3 {
    DVec3::new(decimal(v.x), decimal(v.y), decimal(v.z))
}

/// How the camera maps view space to pixels (see [`ExactScene`]).
#[derive(Debug, Clone, Copy, PartialEq)]
struct View {
    perspective: bool,
    /// `max(W, 1)` and `max(H, 1)`, as the renderer takes them.
    w: f64,
    h: f64,
    /// View-space units per pixel: world units across the view plane (orthographic) or
    /// units of the image plane at distance 1 (perspective), the same along both axes.
    k: f64,
    near: f64,
    far: f64,
}

impl View {
    /// The ray through screen point `(sx, sy)` (pixel centres at half-integers), in view space:
    /// its origin and unit direction.
    fn ray(&self, sx: f64, sy: f64) -> (DVec3, DVec3) {
        let (x, y) = ((sx - self.w / 2.0) * self.k, (self.h / 2.0 - sy) * self.k);
        if self.perspective {
            (DVec3::ZERO, DVec3::new(x, y, -1.0).normalize())
        } else {
            (DVec3::new(x, y, 0.0), DVec3::NEG_Z)
        }
    }

    /// The screen point of view-space `p`; `None` at or behind the eye (perspective).
    fn project(&self, p: DVec3) -> Option<(f64, f64)> {
        let (x, y) = if self.perspective {
            let d = -p.z;
            if !(d > 0.0) {
                return None;
            }
            (p.x / d, p.y / d)
        } else {
            (p.x, p.y)
        };
        Some((x / self.k + self.w / 2.0, self.h / 2.0 - y / self.k))
    }

    /// Whether a point at `depth` (−z in view space) lies between the near and far planes.
    fn in_depth(&self, depth: f64) -> bool {
        depth >= self.near && depth <= self.far
    }
}

/// One sphere of an [`ExactScene`], in view space, with its material in `f64`.
#[derive(Debug, Clone, PartialEq)]
struct Ball {
    entity: Entity,
    center: DVec3,
    radius: f64,
    color: [f64; 3],
    ka: f64,
    kd: f64,
    ks: f64,
    shininess: f64,
    specular: [f64; 3],
    /// Its texture, when it is drawn with one (`textured`).
    texture: Option<textured::BallTexture>,
}

/// The nearest visible point of a ray.
#[derive(Debug, Clone, Copy)]
struct Hit {
    ball: usize,
    /// −z of the point in view space.
    depth: f64,
    /// The point and the unit outward normal there, view space.
    point: DVec3,
    normal: DVec3,
}

/// The exact answer for a scene of spheres under any camera and any lights, ray-traced per
/// pixel in `f64`.
///
/// Made from a world by [`ExactScene::from_world`], which reads it as
/// [`Renderer::render`](crate::Renderer::render) does:
///
/// * **the camera**: its one [`Camera`], orthographic or perspective, projecting exactly as the
///   renderer does: pixel (i, j) is sampled at its centre `(i + 0.5, j + 0.5)`; the half extent
///   (orthographic) or the field of view (perspective) spans the *smaller* image dimension, and
///   pixels are square; only points with `near ≤ −z_view ≤ far` are seen (the planes cut the
///   spheres as the renderer's clipping does, showing what lies behind the cut);
/// * **the lights**: every [`Light`], directional or point (no fall-off), with radiance colour ×
///   intensity, summed; lights the renderer skips (a zero direction, a non-finite radiance or
///   position) are skipped; the [`Ambient`]s, summed (none: white, 1);
/// * **the spheres**: every drawable entity (a [`MeshRef`] and a [`Transform`]); its mesh must be
///   a [`Mesh::uv_sphere`](crate::Mesh::uv_sphere) (of any tessellation: the reference is the
///   true sphere it approximates) and its scale uniform, which makes it the sphere of centre
///   `translation` and radius `scale` (the rotation turns it into itself); a missing
///   [`Material`] is the default one. The [`ShadingMode`] does not matter: every mode
///   approaches the same image as the tessellation grows, the true sphere shaded per pixel.
///   A sphere of scale 0 draws nothing (as in the renderer).
///
/// At a pixel the ray through its centre meets each sphere where it enters it (the front face:
/// back faces are culled); the nearest such point between the near and far planes is seen, with
/// the unit normal `N` of the true sphere there. Its colour is the Phong model of
/// [`optics`](crate::optics), in view space:
///
/// `C = C_s·k_a·A + Σ_l E_l ⊙ (C_s·k_d·min(N·L_l, 1) + C_spec·k_s·clamp(R_l·V, 0, 1)^n)` over the
/// lights with `N·L_l > 0` (no highlight from a light behind the surface), where `L_l` is the
/// unit vector towards the light (constant for a directional light, per point for a point
/// light), `R_l = 2N(N·L_l) − L_l`, and `V` the unit vector towards the eye: `(0, 0, 1)` for
/// orthographic, `unit(eye − p)` per point for perspective. (`n = 0` gives a specular factor of 1
/// wherever `N·L > 0`.) Each channel is then clamped to `[0, 1]` ([`ExactScene::shade`]) and
/// stored as `round(255·c)` ([`ExactScene::image`]).
///
/// Every `f32` of the scene (material, light colours and directions, scales, the field of view)
/// is read as the shortest decimal that rounds to it (`0.4f32` is 0.4): the reference is the scene
/// the user wrote, not its `f32` rounding. So the seed world gives exactly the image of
/// [`ExactSphere::seed`].
///
/// ```
/// use phong_raster::prelude::*;
/// use phong_raster::reference::{compare_interior, ExactScene};
///
/// let mut world = World::new();
/// world.spawn((Camera::perspective(50f32.to_radians()).look_at(DVec3::new(0.0, 1.0, 4.0), DVec3::ZERO),));
/// world.spawn((Light::point(DVec3::new(2.0, 2.0, 2.0)),));
/// world.spawn((MeshRef::new(Mesh::uv_sphere(128, 64).unwrap()), Transform::default(), ShadingMode::Phong));
/// let exact = ExactScene::from_world(&world, 160, 120).unwrap();
/// let mut fb = Framebuffer::new(160, 120).unwrap();
/// Renderer::new().render(&mut world, &mut fb).unwrap();
/// let acc = compare_interior(&exact, fb.color(), 2.0);
/// assert!(acc.rmse < 1.0 && acc.iou > 0.99, "{acc:?}");
/// ```
#[derive(Debug, Clone, PartialEq)]
pub struct ExactScene {
    width: u32,
    height: u32,
    background: u32,
    view: View,
    balls: Vec<Ball>,
    ambient: [f64; 3],
    /// Directional lights: unit direction towards the light (view space) and radiance.
    directional: Vec<(DVec3, [f64; 3])>,
    /// Point lights: position (view space) and radiance.
    point: Vec<(DVec3, [f64; 3])>,
}

impl ExactScene {
    /// The exact answer for `world` drawn at `width × height` (see [`ExactScene`] for what is
    /// read and how). The background is black; see [`ExactScene::with_background`].
    ///
    /// # Errors
    /// [`ReferenceError::Camera`] when the renderer would refuse the camera (none, several, bad
    /// numbers), and for a drawable entity whose mesh is not a UV sphere
    /// ([`ReferenceError::NotASphere`]), whose scale is not uniform
    /// ([`ReferenceError::NotUniform`]), whose transform is not finite
    /// ([`ReferenceError::NonFinite`]) or whose material is unusable
    /// ([`ReferenceError::Material`]); each names the entity.
    pub fn from_world(world: &World, width: u32, height: u32) -> Result<ExactScene, ReferenceError> {
        // The renderer's own checks of the camera, so both refuse the same worlds.
        crate::render::frame_context(world, width, height)?;
        let camera = *world
            .query::<&Camera>()
            .iter()
            .next()
            .ok_or(RenderError::NoCamera)?;
        let (w, h) = (f64::from(width.max(1)), f64::from(height.max(1)));
        let min = w.min(h);
        let (perspective, k) = match camera.projection {
            Projection::Orthographic { half_extent } => (false, 2.0 * decimal(half_extent) / min),
            Projection::Perspective { fov } => (true, 2.0 * (decimal(fov) / 2.0).tan() / min),
        };
        let view = View {
            perspective,
            w,
            h,
            k,
            near: decimal(camera.near),
            far: decimal(camera.far),
        };
        let view_from_world: DMat4 = camera.view_from_world();

        let mut ambient = [0.0; 3];
        let mut ambients = 0;
        for a in world.query::<&Ambient>().iter() {
            if a.0.is_finite() {
                let a = decimal3(a.0);
                for (s, v) in ambient.iter_mut().zip(a.to_array()) {
                    *s += v;
                }
            }
            ambients += 1;
        }
        if ambients == 0 {
            ambient = [1.0; 3];
        }
        let (mut directional, mut point) = (Vec::new(), Vec::new());
        for light in world.query::<&Light>().iter() {
            if !(light.color * light.intensity).is_finite() {
                continue;
            }
            let (c, i) = (decimal3(light.color), decimal(light.intensity));
            let radiance = [c.x * i, c.y * i, c.z * i];
            match light.kind {
                LightKind::Directional { towards } => {
                    if crate::math::try_unit(towards).is_some() {
                        let d = view_from_world.transform_vector3(decimal3(towards));
                        directional.push((d.normalize(), radiance));
                    }
                }
                LightKind::Point { position } => {
                    if position.is_finite() {
                        point.push((view_from_world.transform_point3(position), radiance));
                    }
                }
            }
        }

        let mut balls = Vec::new();
        let mut q = world.query::<(
            Entity,
            &MeshRef,
            &Transform,
            Option<&Material>,
            Option<&ShadingMode>,
            Option<&crate::texture::Texture>,
        )>();
        let mut found: Vec<_> = q
            .iter()
            .map(|(e, m, t, mat, _, tex)| {
                let tex = crate::systems::fill_textured::textured(&m.0, tex).cloned();
                (e, m.0.is_unit_sphere(), *t, mat.copied().unwrap_or_default(), tex)
            })
            .collect();
        // In entity order, so that errors and ties do not depend on the archetypes.
        found.sort_by_key(|f| f.0);
        for (entity, sphere, t, m, tex) in found {
            if !sphere {
                return Err(ReferenceError::NotASphere { entity });
            }
            if !(t.translation.is_finite()
                && t.rotation.is_finite()
                && t.rotation.length() > 0.0
                && t.scale.is_finite())
            {
                return Err(ReferenceError::NonFinite { entity });
            }
            let s = t.scale;
            if !(s.x == s.y && s.y == s.z && s.x >= 0.0) {
                return Err(ReferenceError::NotUniform {
                    entity,
                    scale: s.to_array(),
                });
            }
            m.validate()
                .map_err(|source| ReferenceError::Material { entity, source })?;
            if s.x == 0.0 {
                continue;
            }
            balls.push(Ball {
                entity,
                center: view_from_world.transform_point3(t.translation),
                radius: decimal(s.x),
                color: decimal3(m.color).to_array(),
                ka: decimal(m.ka),
                kd: decimal(m.kd),
                ks: decimal(m.ks),
                shininess: decimal(m.shininess),
                specular: decimal3(m.specular).to_array(),
                texture: tex.map(|tex| textured::BallTexture {
                    image: tex.image,
                    filter: tex.filter,
                    model_from_view: glam::DMat3::from_mat4(view_from_world)
                        .mul_mat3(&glam::DMat3::from_quat(t.rotation.as_dquat()))
                        .transpose(),
                }),
            });
        }
        Ok(ExactScene {
            width,
            height,
            background: 0,
            view,
            balls,
            ambient,
            directional,
            point,
        })
    }

    /// The same reference with the background `0x00RRGGBB` (the top byte is ignored): what
    /// [`ExactScene::image`] writes where no sphere is seen, and what [`compare_interior`] takes
    /// for "not covered" in a frame. Match the renderer's
    /// [`RendererBuilder::background`](crate::RendererBuilder::background), e.g. with
    /// [`Renderer::background`](crate::Renderer::background).
    pub fn with_background(self, background: u32) -> ExactScene {
        ExactScene {
            background: background & 0x00ff_ffff,
            ..self
        }
    }

    /// Image width W in pixels.
    pub fn width(&self) -> u32 {
        self.width
    }

    /// Image height H in pixels.
    pub fn height(&self) -> u32 {
        self.height
    }

    /// The background, `0x00RRGGBB`.
    pub fn background(&self) -> u32 {
        self.background
    }

    /// Number of pixels, `W · H`.
    fn len(&self) -> usize {
        self.width as usize * self.height as usize
    }

    /// The nearest visible point on the ray through screen point `(sx, sy)`.
    fn hit(&self, sx: f64, sy: f64) -> Option<Hit> {
        let (origin, dir) = self.view.ray(sx, sy);
        let mut best: Option<Hit> = None;
        for (index, b) in self.balls.iter().enumerate() {
            // The ray's closest approach to the centre, in radii: m = (rel − (rel·d)d) / r.
            let rel = b.center - origin;
            let along = rel.dot(dir);
            let m = (rel - along * dir) / b.radius;
            let q = m.length_squared();
            // A NaN counts as a miss, like a ray that passes outside.
            if !(q < 1.0) {
                continue;
            }
            let z = (1.0 - q).sqrt();
            // The entering point p = c + r·N with N = −m − z·d (no cancellation near the
            // surface); it is in front of the eye when it lies past the near plane.
            let normal = -m - z * dir;
            let point = b.center + b.radius * normal;
            let depth = -point.z;
            if !self.view.in_depth(depth) {
                continue;
            }
            if best.is_none_or(|h| depth < h.depth) {
                best = Some(Hit {
                    ball: index,
                    depth,
                    point,
                    normal,
                });
            }
        }
        best
    }

    /// The unclamped colour of a hit.
    fn color(&self, hit: &Hit) -> [f64; 3] {
        let b = &self.balls[hit.ball];
        let (n, p) = (hit.normal, hit.point);
        let v = if self.view.perspective {
            (-p).normalize()
        } else {
            DVec3::Z
        };
        let color = match &b.texture {
            Some(t) => {
                let texel = t.at(n);
                std::array::from_fn(|k| b.color[k] * texel[k])
            }
            None => b.color,
        };
        let mut c: [f64; 3] = std::array::from_fn(|k| color[k] * b.ka * self.ambient[k]);
        let mut light = |l: DVec3, e: &[f64; 3]| {
            let nl = n.dot(l);
            if !(nl > 0.0) {
                return;
            }
            let diffuse = b.kd * nl.min(1.0);
            let spec = if b.ks > 0.0 {
                let rv = 2.0 * nl * n.dot(v) - l.dot(v);
                b.ks * rv.max(0.0).min(1.0).powf(b.shininess)
            } else {
                0.0
            };
            for k in 0..3 {
                c[k] += e[k] * (color[k] * diffuse + b.specular[k] * spec);
            }
        };
        for (l, e) in &self.directional {
            light(*l, e);
        }
        for (pos, e) in &self.point {
            let d = *pos - p;
            let len = d.length();
            if len > 0.0 {
                light(d / len, e);
            }
        }
        c
    }

    /// Exact colour at the centre of pixel (i, j) (row 0 at the top), each channel clamped to
    /// [0, 1] but not yet quantized; `None` where the ray through the centre sees no sphere.
    /// Pixels outside the image are evaluated by the same rule.
    pub fn shade(&self, i: u32, j: u32) -> Option<[f64; 3]> {
        self.unclamped(i, j).map(|c| c.map(|v| v.max(0.0).min(1.0)))
    }

    /// [`ExactScene::shade`] before the final clamp: a channel above 1 saturates.
    pub fn unclamped(&self, i: u32, j: u32) -> Option<[f64; 3]> {
        let hit = self.hit(f64::from(i) + 0.5, f64::from(j) + 0.5)?;
        Some(self.color(&hit))
    }

    /// The entity whose sphere is seen at the centre of pixel (i, j), if any.
    pub fn entity_at(&self, i: u32, j: u32) -> Option<Entity> {
        self.hit(f64::from(i) + 0.5, f64::from(j) + 0.5)
            .map(|h| self.balls[h.ball].entity)
    }

    /// The exact 8-bit image and its coverage mask, both row-major `W·H`, row 0 at the top: a
    /// covered pixel is `round(255·c)` per channel of [`ExactScene::shade`], packed
    /// `0x00RRGGBB`; an uncovered one is the background and `false` in the mask.
    pub fn image(&self) -> (Vec<u32>, Vec<bool>) {
        exact_image(self.width, self.height, self.background, |i, j| self.shade(i, j))
    }

    /// Which pixels lie at least `margin_px` pixels from every silhouette, row-major `W·H`: the
    /// pixels [`compare_interior`] measures colour over.
    ///
    /// The silhouettes are the curves of the image across which the seen surface jumps: each
    /// sphere's outline (where rays graze it, also where it passes in front of another sphere),
    /// the curves where two spheres meet, and those where the near and far planes cut a sphere;
    /// only their visible parts count. Each is a circle in space; it is sampled at most 1/32
    /// pixel apart on screen, and a pixel is kept when its centre is at least
    /// `margin_px + 1/32` from every visible sample, so every kept pixel is at least
    /// `margin_px` from the true curves (and a pixel closer than `margin_px + 1/32` may be
    /// dropped). With `margin_px <= 0` (or NaN) every pixel is kept.
    pub fn interior(&self, margin_px: f64) -> Vec<bool> {
        let mut keep = vec![true; self.len()];
        if !(margin_px > 0.0) || self.len() == 0 {
            return keep;
        }
        let reach = margin_px + SAMPLE_GAP;
        let (w, h) = (self.width as usize, self.height as usize);
        for circle in self.silhouettes() {
            self.sample_circle(&circle, reach, |sx, sy| {
                let (i0, i1) = (
                    (sx - reach - 0.5).ceil().max(0.0),
                    (sx + reach - 0.5).floor().min(w as f64 - 1.0),
                );
                let (j0, j1) = (
                    (sy - reach - 0.5).ceil().max(0.0),
                    (sy + reach - 0.5).floor().min(h as f64 - 1.0),
                );
                if !(i0 <= i1 && j0 <= j1) {
                    return;
                }
                for j in j0 as usize..=j1 as usize {
                    let dy = j as f64 + 0.5 - sy;
                    for i in i0 as usize..=i1 as usize {
                        let dx = i as f64 + 0.5 - sx;
                        if dx * dx + dy * dy < reach * reach {
                            keep[j * w + i] = false;
                        }
                    }
                }
            });
        }
        keep
    }

    /// The circles in view space that may form silhouettes (see [`ExactScene::interior`]).
    fn silhouettes(&self) -> Vec<Circle> {
        let mut out = Vec::new();
        for (a, ba) in self.balls.iter().enumerate() {
            let (c, r) = (ba.center, ba.radius);
            // The outline: the circle of grazing rays.
            if self.view.perspective {
                let d2 = c.length_squared();
                if d2 > r * r {
                    let f = 1.0 - r * r / d2;
                    out.push(Circle {
                        center: c * f,
                        normal: c.normalize(),
                        radius: r * f.sqrt(),
                    });
                }
            } else {
                out.push(Circle {
                    center: c,
                    normal: DVec3::Z,
                    radius: r,
                });
            }
            // The cuts of the near and far planes.
            for plane in [self.view.near, self.view.far] {
                let off = c.z + plane;
                if off.abs() < r {
                    out.push(Circle {
                        center: DVec3::new(c.x, c.y, -plane),
                        normal: DVec3::Z,
                        radius: (r * r - off * off).sqrt(),
                    });
                }
            }
            // Where it meets each later sphere.
            for bb in &self.balls[a + 1..] {
                let axis = bb.center - c;
                let d = axis.length();
                let rb = bb.radius;
                if !(d > 0.0 && d < r + rb && d > (r - rb).abs()) {
                    continue;
                }
                let u = axis / d;
                let x = (d * d + r * r - rb * rb) / (2.0 * d);
                out.push(Circle {
                    center: c + x * u,
                    normal: u,
                    radius: (r * r - x * x).max(0.0).sqrt(),
                });
            }
        }
        out
    }

    /// Calls `f(sx, sy)` at the screen points of the visible samples of `circle`, taken at most
    /// about [`SAMPLE_GAP`] pixels apart where they fall within `reach` of the image.
    fn sample_circle(&self, circle: &Circle, reach: f64, mut f: impl FnMut(f64, f64)) {
        let (e1, e2) = circle.normal.any_orthonormal_pair();
        let at = |phi: f64| circle.center + circle.radius * (phi.cos() * e1 + phi.sin() * e2);
        let (w, h) = (f64::from(self.width), f64::from(self.height));
        let near_image = |(sx, sy): (f64, f64)| {
            sx > -reach - 1.0 && sx < w + reach + 1.0 && sy > -reach - 1.0 && sy < h + reach + 1.0
        };
        // The screen point of a sample that lies between the near and far planes.
        let screen = |p: DVec3| {
            let depth = -p.z;
            let slack = 1e-9 * depth.abs().max(1.0);
            if depth < self.view.near - slack || depth > self.view.far + slack {
                return None;
            }
            self.view.project(p)
        };
        // A coarse pass measures how far apart the samples fall on screen.
        const COARSE: usize = 1024;
        let tau = std::f64::consts::TAU;
        let mut gap = 0.0f64;
        let mut last: Option<(f64, f64)> = None;
        for k in 0..=COARSE {
            let s = screen(at(tau * k as f64 / COARSE as f64));
            if let (Some(a), Some(b)) = (last, s) {
                if near_image(a) || near_image(b) {
                    gap = gap.max((a.0 - b.0).hypot(a.1 - b.1));
                }
            }
            last = s;
        }
        if !(gap > 0.0) {
            return;
        }
        // Twice as fine as the coarse gaps ask for, as the gaps vary between coarse samples.
        let n = ((2.0 * COARSE as f64 * gap / SAMPLE_GAP).ceil() as usize).clamp(COARSE, 1 << 24);
        for k in 0..n {
            let p = at(tau * k as f64 / n as f64);
            let Some(s) = screen(p) else { continue };
            if !near_image(s) {
                continue;
            }
            // Visible when nothing is seen in front of it along its ray.
            let depth = -p.z;
            let visible = match self.hit(s.0, s.1) {
                None => true,
                Some(hit) => hit.depth >= depth - 1e-9 * depth.abs().max(1.0),
            };
            if visible {
                f(s.0, s.1);
            }
        }
    }
}

/// How far apart, at most, [`ExactScene::interior`] samples the silhouettes, in pixels.
const SAMPLE_GAP: f64 = 1.0 / 32.0;

/// A circle in view space.
#[derive(Debug, Clone, Copy)]
struct Circle {
    center: DVec3,
    /// Unit normal of its plane.
    normal: DVec3,
    radius: f64,
}

/// Compare a frame with an [`ExactScene`] away from the silhouettes.
///
/// `frame` is row-major `W·H` (row 0 at the top), `0x00RRGGBB` (the top byte is ignored); a
/// frame pixel counts as covered when it differs from the reference's
/// [background](ExactScene::with_background) (so render with that background; a drawn pixel
/// that happens to equal it counts as uncovered, as in [`compare_nonblack`]).
///
/// * The colour error ([`Accuracy::rmse`], `max`, `psnr`) is measured over the pixels both
///   cover that lie at least `margin_px` pixels from every silhouette
///   ([`ExactScene::interior`]), against the quantized exact image `round(255·c)`;
///   [`Accuracy::measured`] counts them. There a renderer's error is its shading error; at the
///   silhouettes a pixel's centre may fall on either side of the tessellated outline, and the
///   error is one of coverage, which
/// * the intersection-over-union of the covered sets, over all pixels, measures
///   ([`Accuracy::iou`], with `both`, `frame_only` and `exact_only`).
///
/// `margin_px = 0` measures colour over every pixel both cover, as [`compare`] does.
///
/// # Panics
/// If `frame.len()` differs from `W·H`.
pub fn compare_interior(exact: &ExactScene, frame: &[u32], margin_px: f64) -> Accuracy {
    let n = exact.len();
    assert_eq!(
        frame.len(),
        n,
        "frame has {} pixels, expected W·H = {n}",
        frame.len()
    );
    let covered: Vec<bool> = frame
        .iter()
        .map(|&p| p & 0x00ff_ffff != exact.background)
        .collect();
    let interior = exact.interior(margin_px);
    tally(
        (exact.width, exact.height),
        |i, j| exact.shade(i, j),
        frame,
        &covered,
        |p| interior[p],
        true,
    )
}

/// The exact image averaged over each pixel's area: an `n × n` box filter of the exact
/// colours, made by [`ExactScene::area_image`] and measured against by [`compare_area`].
///
/// Pixel (i, j) (row 0 at the top) is sampled at the centres of its `n × n` sub-squares, the
/// screen points `(i + (a + ½)/n, j + (b + ½)/n)` for `a, b ∈ 0..n`. With `c(a, b)` the
/// **clamped** exact colour there ([`ExactScene::shade`]'s rule at that point: the nearest
/// visible sphere, its Phong colour, each channel clamped to [0, 1]) where the ray meets a
/// sphere, and the background `β` (the reference's
/// [background](ExactScene::with_background) as linear `byte / 255`) where it misses:
///
/// * `color[p] = (1/n²) · Σ_{a,b} (c(a, b) or β)`, linear RGB in [0, 1];
/// * `coverage[p] = (number of samples that meet a sphere) / n²`, in [0, 1].
///
/// As `n` grows this tends to the colour of a perfect box-filtered (anti-aliased) render;
/// `n = 16` is the reference of issue 14.
#[derive(Debug, Clone, PartialEq)]
pub struct AreaImage {
    width: u32,
    height: u32,
    n: u32,
    background: u32,
    color: Vec<[f64; 3]>,
    coverage: Vec<f64>,
}

impl AreaImage {
    /// Image width W in pixels.
    pub fn width(&self) -> u32 {
        self.width
    }

    /// Image height H in pixels.
    pub fn height(&self) -> u32 {
        self.height
    }

    /// The samples per pixel along each axis, `n` (`n²` per pixel).
    pub fn samples(&self) -> u32 {
        self.n
    }

    /// The background, `0x00RRGGBB`, as in the [`ExactScene`] it was made from.
    pub fn background(&self) -> u32 {
        self.background
    }

    /// The area-averaged linear colours, row-major `W·H`, each channel in [0, 1].
    pub fn color(&self) -> &[[f64; 3]] {
        &self.color
    }

    /// The covered fraction of each pixel, row-major `W·H`, in [0, 1] (a multiple of `1/n²`).
    pub fn coverage(&self) -> &[f64] {
        &self.coverage
    }

    /// The image as an 8-bit frame, `round(255·c)` per channel packed `0x00RRGGBB`: what a
    /// perfect box-filtered renderer with `n × n` samples would write.
    pub fn quantized(&self) -> Vec<u32> {
        self.color.iter().map(|&c| pack(quantize(c))).collect()
    }

    /// How many pixels the silhouette crosses: `0 < coverage < 1`.
    pub fn edge_pixels(&self) -> usize {
        self.coverage.iter().filter(|&&f| f > 0.0 && f < 1.0).count()
    }
}

impl ExactScene {
    /// The exact image averaged over each pixel's area with `n × n` samples (see
    /// [`AreaImage`] for the formula). `n = 0` is taken as 1 (the pixel centres, the colours
    /// of [`ExactScene::shade`]). Rows are computed in parallel on the current rayon pool;
    /// the result does not depend on the thread count.
    pub fn area_image(&self, n: u32) -> AreaImage {
        use rayon::prelude::*;
        let n = n.max(1);
        let (w, h) = (self.width as usize, self.height as usize);
        let bg = unpack(self.background).map(|v| v / 255.0);
        let mut color = vec![bg; w * h];
        let mut coverage = vec![0.0; w * h];
        let inv = 1.0 / f64::from(n);
        let count = f64::from(n) * f64::from(n);
        if w > 0 {
            color
                .par_chunks_mut(w)
                .zip(coverage.par_chunks_mut(w))
                .enumerate()
                .for_each(|(j, (crow, frow))| {
                    for (i, (c, f)) in crow.iter_mut().zip(frow.iter_mut()).enumerate() {
                        let mut sum = [0.0f64; 3];
                        let mut hits = 0u32;
                        for b in 0..n {
                            let sy = j as f64 + (f64::from(b) + 0.5) * inv;
                            for a in 0..n {
                                let sx = i as f64 + (f64::from(a) + 0.5) * inv;
                                let s = match self.hit(sx, sy) {
                                    Some(hit) => {
                                        hits += 1;
                                        self.color(&hit).map(|v| v.max(0.0).min(1.0))
                                    }
                                    None => bg,
                                };
                                for k in 0..3 {
                                    sum[k] += s[k];
                                }
                            }
                        }
                        *c = sum.map(|v| v / count);
                        *f = f64::from(hits) / count;
                    }
                });
        }
        AreaImage {
            width: self.width,
            height: self.height,
            n,
            background: self.background,
            color,
            coverage,
        }
    }
}

/// Error figures of a frame against an [`AreaImage`], by [`compare_area`]: the overall error
/// over every pixel either image touches and the error at the silhouettes.
///
/// Errors are in 8-bit steps per channel: `frame[p][k] − round(255·color[p][k])`, the frame's
/// byte against the **rounded** area-averaged colour (what a perfect box-filtered 8-bit
/// renderer writes, so that it scores 0). The rounded reference is chosen over the unrounded
/// `255·c`: on the seed scene both reproduce the figures of issue 14 to the digits quoted (the
/// Gouraud 128×64 frame at 640×480 against `n = 16`: overall 3.454 against 3.455 unrounded, edge
/// 31.18 against 31.19, edge max 129 against 128.86, over 1420 edge pixels; an exact 4×4
/// supersampling, edge 4.02 against 4.01), and only the rounded one scores a perfect answer 0
/// and keeps the maximum a whole number of steps.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct EdgeAccuracy {
    /// RMSE over T and the three channels, T the pixels either image touches: the frame pixel
    /// differs from the background, or `coverage > 0`. `NaN` when T is empty.
    pub rmse: f64,
    /// `|T|`.
    pub touched: usize,
    /// RMSE over S and the three channels, S the pixels the exact silhouette crosses:
    /// `0 < coverage < 1`. `NaN` when S is empty.
    pub edge_rmse: f64,
    /// The largest absolute error over S and the three channels; `NaN` when S is empty.
    pub edge_max: f64,
    /// `|S|`.
    pub edge: usize,
}

/// Compare `frame` (row-major `W·H`, `0x00RRGGBB`, the top byte ignored) with the
/// area-averaged exact image `exact` (see [`EdgeAccuracy`] for the figures): the measure of
/// anti-aliasing, where [`compare_interior`] measures shading away from the silhouettes.
///
/// # Panics
/// If `frame.len()` differs from `W·H`.
pub fn compare_area(exact: &AreaImage, frame: &[u32]) -> EdgeAccuracy {
    compare_area_with(exact, frame, true)
}

/// The body of [`compare_area`]; with `quantized == false` the reference is the unrounded
/// `255·c` (used by the tests: on the seed both give the same figures to the digits quoted).
fn compare_area_with(exact: &AreaImage, frame: &[u32], quantized: bool) -> EdgeAccuracy {
    let n = exact.color.len();
    assert_eq!(
        frame.len(),
        n,
        "frame has {} pixels, expected W·H = {n}",
        frame.len()
    );
    let (mut sum, mut touched, mut edge_sum, mut edge, mut edge_max) =
        (0.0f64, 0usize, 0.0f64, 0usize, 0.0f64);
    for ((&p, c), &f) in frame.iter().zip(&exact.color).zip(&exact.coverage) {
        let drawn = p & 0x00ff_ffff != exact.background;
        if !(drawn || f > 0.0) {
            continue;
        }
        let reference = if quantized {
            quantize(*c).map(f64::from)
        } else {
            c.map(|v| 255.0 * v)
        };
        let got = unpack(p);
        let mut sq = 0.0;
        let mut worst = 0.0f64;
        for k in 0..3 {
            let d = got[k] - reference[k];
            sq += d * d;
            worst = worst.max(d.abs());
        }
        sum += sq;
        touched += 1;
        if f > 0.0 && f < 1.0 {
            edge_sum += sq;
            edge += 1;
            edge_max = edge_max.max(worst);
        }
    }
    let rms = |s: f64, m: usize| {
        if m == 0 {
            f64::NAN
        } else {
            (s / (3 * m) as f64).sqrt()
        }
    };
    EdgeAccuracy {
        rmse: rms(sum, touched),
        touched,
        edge_rmse: rms(edge_sum, edge),
        edge_max: if edge == 0 { f64::NAN } else { edge_max },
        edge,
    }
}

/// The peak signal-to-noise ratio of an RMSE in 8-bit steps, `20·log10(255 / rmse)` dB
/// (infinite for 0).
pub(crate) fn psnr(rmse: f64) -> f64 {
    if rmse == 0.0 {
        f64::INFINITY
    } else {
        20.0 * (255.0 / rmse).log10()
    }
}

/// Intersection over union of two covered sets, `both / union` (1 when both are empty).
pub(crate) fn iou(both: usize, union: usize) -> f64 {
    if union == 0 {
        1.0
    } else {
        both as f64 / union as f64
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

    // ---- ExactScene ----

    use crate::components::{Ambient, Camera, Light, MeshRef, ShadingMode, Transform};
    use crate::{Framebuffer, Mesh, Renderer};
    use glam::{DVec3, Vec3};

    fn sphere_entity(
        world: &mut World,
        at: DVec3,
        radius: f32,
        material: Material,
        mode: ShadingMode,
        mesh: &MeshRef,
    ) -> Entity {
        world.spawn((
            mesh.clone(),
            Transform {
                translation: at,
                scale: Vec3::splat(radius),
                ..Default::default()
            },
            material,
            mode,
        ))
    }

    #[test]
    fn the_seed_world_gives_the_exact_sphere_pixel_for_pixel() {
        for &(w, h) in &[(640u32, 480u32), (1920, 1080), (333, 517), (64, 64), (101, 77)] {
            for frame in [0.0, 37.0] {
                let opts = crate::SceneOptions {
                    frame,
                    ..Default::default()
                };
                let (world, _) = crate::scene::seed(12, 6, &opts).unwrap();
                let scene = ExactScene::from_world(&world, w, h).unwrap();
                let sphere = ExactSphere::seed(w, h);
                assert!(scene.image() == sphere.image(), "{w}x{h} frame {frame}");
                for (i, j) in [(w / 2, h / 2), (w / 3, h / 4), (w / 2 + 7, h / 2 - 11)] {
                    match (scene.shade(i, j), sphere.shade(i, j)) {
                        (Some(a), Some(b)) => {
                            assert!((0..3).all(|k| (a[k] - b[k]).abs() < 1e-12), "{a:?} {b:?}")
                        }
                        (a, b) => assert_eq!(a, b),
                    }
                }
                // And the figures of a frame against either are the same.
                let mut fb = Framebuffer::new(w, h).unwrap();
                let mut world = world;
                Renderer::new().render(&mut world, &mut fb).unwrap();
                let a = compare_nonblack(&sphere, fb.color());
                let b = compare_interior(&scene, fb.color(), 0.0);
                assert_eq!(a, b, "{w}x{h}");
            }
        }
    }

    #[test]
    fn a_point_light_at_the_eye_lights_the_facing_point_fully() {
        // A sphere straight ahead of a perspective camera, lit from the eye: at the point
        // facing the eye N = L = V, so C = Cs·(ka·A + kd) + Cspec·ks (A = 0.5 here).
        let mut world = World::new();
        world.spawn((Camera::perspective(0.8).look_at(DVec3::new(0.0, 0.0, 6.0), DVec3::ZERO),));
        world.spawn((Light::point(DVec3::new(0.0, 0.0, 6.0)),));
        world.spawn((Ambient(Vec3::splat(0.5)),));
        let m = Material {
            color: Vec3::new(0.5, 0.25, 0.0),
            ka: 0.5,
            kd: 0.25,
            ks: 0.125,
            shininess: 30.0,
            specular: Vec3::ONE,
        };
        let mesh = MeshRef::new(Mesh::uv_sphere(8, 4).unwrap());
        sphere_entity(&mut world, DVec3::ZERO, 2.0, m, ShadingMode::Flat, &mesh);
        // An odd size puts a pixel centre on the axis.
        let s = ExactScene::from_world(&world, 101, 101).unwrap();
        let c = s.unclamped(50, 50).unwrap();
        let want = [0.5 * (0.25 + 0.25) + 0.125, 0.25 * (0.25 + 0.25) + 0.125, 0.125];
        assert!((0..3).all(|k| (c[k] - want[k]).abs() < 1e-12), "{c:?}");
        // The outline: the sphere spans the half-angle asin(2/6) of the 0.8 rad view.
        let half_angle = (2.0f64 / 6.0).asin();
        let r_px = half_angle.tan() / (0.4f64.tan() / 50.5);
        let (_, mask) = s.image();
        for j in 0..101usize {
            for i in 0..101usize {
                let d = (i as f64 - 50.0).hypot(j as f64 - 50.0);
                if (d - r_px).abs() > 1e-6 {
                    assert_eq!(
                        mask[j * 101 + i],
                        d < r_px,
                        "({i},{j}) at {d} from the centre, r {r_px}"
                    );
                }
            }
        }
        assert_eq!(s.entity_at(0, 0), None);
        assert!(s.entity_at(50, 50).is_some());
    }

    #[test]
    fn the_near_plane_cuts_a_hole() {
        // The camera 1.5 from the centre of the unit sphere, near 0.55: the plane cuts the cap
        // facing the eye (nearest point 0.5 away), and behind it the back faces are culled.
        // The eye sees the front faces within asin(1/1.5) = 42° of the axis.
        let mut world = World::new();
        world.spawn((Camera::perspective(1.6)
            .with_depth(0.55, 10.0)
            .look_at(DVec3::new(0.0, 0.0, 1.5), DVec3::ZERO),));
        world.spawn((Light::directional(Vec3::Z),));
        let mesh = MeshRef::new(Mesh::uv_sphere(256, 128).unwrap());
        sphere_entity(
            &mut world,
            DVec3::ZERO,
            1.0,
            Material::default(),
            ShadingMode::Phong,
            &mesh,
        );
        let s = ExactScene::from_world(&world, 161, 121).unwrap();
        assert_eq!(s.shade(80, 60), None, "the middle is the hole");
        let mut fb = Framebuffer::new(161, 121).unwrap();
        Renderer::new().render(&mut world, &mut fb).unwrap();
        assert_eq!(fb.pixel(80, 60), Some(0));
        let a = compare_interior(&s, fb.color(), 2.0);
        println!("near cut: {a:?}");
        assert!(a.iou > 0.99 && a.rmse < 0.5, "{a:?}");
    }

    #[test]
    fn the_interior_keeps_the_pixels_away_from_the_outline() {
        let (world, _) = crate::scene::seed(8, 4, &Default::default()).unwrap();
        let (w, h) = (200u32, 150u32);
        let s = ExactScene::from_world(&world, w, h).unwrap();
        let r = 0.8 * 150.0 / 2.0;
        for margin in [0.5, 2.0, 3.7] {
            let keep = s.interior(margin);
            let mut dropped = 0;
            for j in 0..h as usize {
                for i in 0..w as usize {
                    let d = ((i as f64 + 0.5 - 100.0).hypot(j as f64 + 0.5 - 75.0) - r).abs();
                    if keep[j * w as usize + i] {
                        assert!(d >= margin, "({i},{j}) kept at {d}");
                    } else {
                        dropped += 1;
                        assert!(d < margin + 1.0 / 16.0, "({i},{j}) dropped at {d}");
                    }
                }
            }
            // A band of width 2·margin around the circumference.
            let band = 2.0 * margin * std::f64::consts::TAU * r;
            assert!(
                (dropped as f64 - band).abs() < 0.05 * band + 20.0,
                "{dropped} vs {band}"
            );
        }
        assert!(s.interior(0.0).iter().all(|&k| k));
    }

    #[test]
    fn the_curve_where_two_spheres_meet_is_a_silhouette() {
        // Two spheres of radius 0.8 at x = ±0.5, seen from +Z: they meet in the circle x = 0,
        // y² + z² = 0.39, whose front half projects to the segment x = 0, |y| < 0.6245.
        let mut world = World::new();
        world.spawn((Camera::orthographic(1.5),));
        world.spawn((Light::directional(Vec3::new(0.2, 0.3, 1.0)),));
        let mesh = MeshRef::new(Mesh::uv_sphere(8, 4).unwrap());
        for x in [-0.5, 0.5] {
            sphere_entity(
                &mut world,
                DVec3::new(x, 0.0, 0.0),
                0.8,
                Material::default(),
                ShadingMode::Phong,
                &mesh,
            );
        }
        let s = ExactScene::from_world(&world, 300, 300).unwrap();
        let keep = s.interior(2.0);
        // 100 px per unit, the centre at (150, 150).
        let at = |i: usize, j: usize| keep[j * 300 + i];
        assert!(
            !at(150, 150) && !at(148, 100) && !at(151, 200),
            "the segment is dropped"
        );
        assert!(
            at(146, 150) && at(154, 150) && at(150, 215),
            "beside and beyond it, kept"
        );
        assert!(!at(150, 150 - 63) || !at(150, 150 - 62));
        assert_ne!(s.entity_at(140, 150), s.entity_at(160, 150));
    }

    #[test]
    fn background_and_self_comparison() {
        let (world, _) = crate::scene::seed(8, 4, &Default::default()).unwrap();
        let s = ExactScene::from_world(&world, 64, 48)
            .unwrap()
            .with_background(0xff20_3040);
        assert_eq!(s.background(), 0x20_3040);
        let (img, mask) = s.image();
        assert_eq!(img[0], 0x20_3040);
        assert!(!mask[0] && mask[24 * 64 + 32]);
        let a = compare_interior(&s, &img, 1.0);
        assert_eq!(
            (a.rmse, a.max, a.iou, a.frame_only, a.exact_only),
            (0.0, 0.0, 1.0, 0, 0)
        );
        assert!(a.measured < a.both && a.measured > 0);
        assert_eq!((s.width(), s.height()), (64, 48));
        let z = ExactScene::from_world(&world, 0, 0).unwrap();
        assert_eq!(z.image(), (vec![], vec![]));
        assert!(z.interior(2.0).is_empty());
    }

    #[test]
    fn worlds_without_an_exact_answer_are_errors() {
        let sphere = MeshRef::new(Mesh::uv_sphere(8, 4).unwrap());
        let world_with = |t: Transform, m: Material, mesh: MeshRef| {
            let mut world = World::new();
            world.spawn((Camera::default(),));
            let e = world.spawn((mesh, t, m));
            (world, e)
        };
        let (world, e) = world_with(Transform::default(), Material::default(), sphere.clone());
        assert!(ExactScene::from_world(&world, 8, 8).is_ok());
        let cube = Mesh::with_computed_normals(sphere.0.positions().to_vec(), sphere.0.triangles().to_vec())
            .unwrap();
        let (world, e2) = world_with(Transform::default(), Material::default(), MeshRef::new(cube));
        let err = ExactScene::from_world(&world, 8, 8).unwrap_err();
        assert_eq!(err, ReferenceError::NotASphere { entity: e2 });
        assert!(err.to_string().contains(&format!("{e2:?}")), "{err}");
        for scale in [Vec3::new(1.0, 2.0, 1.0), Vec3::splat(-1.0)] {
            let t = Transform {
                scale,
                ..Default::default()
            };
            let (world, _) = world_with(t, Material::default(), sphere.clone());
            let err = ExactScene::from_world(&world, 8, 8).unwrap_err();
            assert!(matches!(err, ReferenceError::NotUniform { .. }), "{err}");
            assert!(err.to_string().contains("uniform"), "{err}");
        }
        let t = Transform {
            translation: DVec3::new(f64::NAN, 0.0, 0.0),
            ..Default::default()
        };
        let (world, _) = world_with(t, Material::default(), sphere.clone());
        assert!(matches!(
            ExactScene::from_world(&world, 8, 8),
            Err(ReferenceError::NonFinite { .. })
        ));
        let bad = Material {
            kd: -1.0,
            ..Default::default()
        };
        let (world, _) = world_with(Transform::default(), bad, sphere.clone());
        let err = ExactScene::from_world(&world, 8, 8).unwrap_err();
        assert!(
            matches!(err, ReferenceError::Material { .. }) && err.to_string().contains("kd"),
            "{err}"
        );
        // A zero scale draws nothing, as in the renderer.
        let t = Transform {
            scale: Vec3::ZERO,
            ..Default::default()
        };
        let (world, _) = world_with(t, Material::default(), sphere.clone());
        assert!(ExactScene::from_world(&world, 8, 8)
            .unwrap()
            .image()
            .1
            .iter()
            .all(|&m| !m));
        // Cameras: none, two, bad.
        let mut world = World::new();
        assert_eq!(
            ExactScene::from_world(&world, 8, 8),
            Err(ReferenceError::Camera(RenderError::NoCamera))
        );
        world.spawn((Camera::default(),));
        world.spawn((Camera::default(),));
        assert_eq!(
            ExactScene::from_world(&world, 8, 8),
            Err(ReferenceError::Camera(RenderError::SeveralCameras(2)))
        );
        let mut world = World::new();
        world.spawn((Camera::perspective(4.0),));
        let err = ExactScene::from_world(&world, 8, 8).unwrap_err();
        assert!(err.to_string().contains("field of view"), "{err}");
        let _ = e;
    }

    #[test]
    fn the_area_image_of_the_seed() {
        let (world, _) = crate::scene::seed(12, 6, &Default::default()).unwrap();
        let scene = ExactScene::from_world(&world, 64, 48).unwrap();
        let a = scene.area_image(8);
        assert_eq!((a.width(), a.height(), a.samples()), (64, 48, 8));
        // The covered area is the disc's, π·r² with r = 19.2 pixels, to within the
        // sampling error of the rim (at most the rim's pixels, 2π·r, times 1/8).
        let r = 19.2f64;
        let area: f64 = a.coverage().iter().sum();
        let disc = std::f64::consts::PI * r * r;
        assert!(
            (area - disc).abs() < 2.0 * std::f64::consts::PI * r / 8.0,
            "{area} vs {disc}"
        );
        // A pixel well inside is fully covered, its colour near the centre colour; far out
        // it is the background.
        let p = 24 * 64 + 32;
        assert_eq!(a.coverage()[p], 1.0);
        let centre = scene.shade(32, 24).unwrap();
        assert!((0..3).all(|k| (a.color()[p][k] - centre[k]).abs() < 0.02));
        assert_eq!((a.coverage()[0], a.color()[0]), (0.0, [0.0; 3]));
        // The quantized image against itself is perfect; the edge is the partly covered pixels.
        let q = a.quantized();
        let e = compare_area(&a, &q);
        assert_eq!((e.rmse, e.edge_rmse, e.edge_max), (0.0, 0.0, 0.0));
        assert_eq!(e.edge, a.edge_pixels());
        assert!(e.edge > 0 && e.touched >= e.edge);
        // Against the unrounded colours a perfect 8-bit answer keeps a floor below ½ step.
        let raw = compare_area_with(&a, &q, false);
        assert!(raw.rmse > 0.0 && raw.rmse < 0.5 && raw.edge_max <= 0.5, "{raw:?}");
        // n = 1 samples the pixel centres: the colours of `shade`.
        let one = scene.area_image(1);
        let (image, mask) = scene.image();
        assert_eq!(one.quantized(), image);
        assert!(one.coverage().iter().zip(&mask).all(|(&f, &m)| (f == 1.0) == m));
        // A background shows where the samples miss.
        let grey = scene.with_background(0x0080_8080).area_image(2);
        assert_eq!(grey.color()[0], [128.0 / 255.0; 3]);
        let touched = grey.coverage().iter().filter(|&&f| f > 0.0).count();
        assert_eq!(compare_area(&grey, &grey.quantized()).touched, touched);
    }
}
