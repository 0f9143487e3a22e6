//! The error budget ([`Budget`]) and the model that turns it into a shading mode and a
//! level of detail: the silhouette's sagitta in pixels, the interior shading error of
//! each mode as a function of the tessellation's angular step, and the cost of drawing.
//!
//! # The silhouette
//!
//! A UV sphere of `slices × stacks` has its vertices on the unit sphere; every cell
//! between two rings is an isosceles trapezoid (a triangle at the poles), so its two
//! triangles lie in one plane. The polyhedron therefore contains the ball of radius
//! `d_min`, the smallest distance of a cell's plane from the centre, and its outline
//! lies between the discs of radius `R·d_min` and `R` (`R`: the sphere's projected
//! radius in pixels). For the cell between polar angles `θ₁ < θ₂` (from +Y) and
//! azimuth step `Δφ = 2π/slices`, with `h = Δφ/2`:
//!
//! `d(θ₁, θ₂) = cos h · sin(θ₂ − θ₁) / sqrt((cos θ₁ − cos θ₂)² + cos² h · (sin θ₂ − sin θ₁)²)`
//!
//! smallest at the equator, where it is `cos(Δφ/2)·cos(Δθ/2)` (`Δθ = π/stacks`). So the
//! silhouette's worst deviation over slices and stacks is
//! `R·(1 − d_min) ≈ R·(1 − cos(Δφ/2)·cos(Δθ/2)) ≈ R·(Δφ² + Δθ²)/8`: twice the sagitta
//! `R·(1 − cos(Δ/2))` of one direction alone when both steps are `Δ`
//! ([`sphere_sagitta`]; the unit test checks `d_min` against the planes of the built
//! meshes).
//!
//! # The interior shading error
//!
//! Let `ε(x)` be the colour error, in 8-bit steps, that a mode makes at a pixel before
//! rounding. Flat shading holds the colour of one normal over a facet, so `ε ∝ Δ` (the
//! first derivative of the shading times the facet's angular size `Δ`); Gouraud
//! interpolates the colour linearly, and Phong the normal, so `ε ∝ Δ²` (the second
//! derivative times `Δ²/8`). Write `ε = S·Δ^p` with `p = 1` (flat) or 2, `S` the
//! shading's strength (below). The frame and the exact answer are both rounded to
//! 8-bit steps; with a fractional part spread evenly, a pixel with `|ε| < 1` differs
//! by one step with probability `|ε|`, and one with a large `ε` by about `ε`. So the
//! measured RMSE follows
//!
//! `RMSE² = (a·S·Δ^p)² + b·S·Δ^p`
//!
//! (`a²` the mean of the squared error profile, `b` the mean of its magnitude): the
//! coarse tessellations fall as `Δ^p`, the fine ones as `Δ^(p/2)`, as the trade
//! study's table shows (Gouraud 0.288, 0.138, 0.068 from 128 to 512 slices: halving
//! with `Δ`, not quartering). The inverse has a closed form: the largest `x = S·Δ^p`
//! with `RMSE ≤ E` is `x = (sqrt(b² + 4a²E²) − b) / (2a²)` ([`largest_step`]).
//!
//! The strength `S` scales the fitted constants from the seed scene's material and
//! light to an entity's own ([`strength`]): the diffuse term's curvature is `∝ k_d`,
//! the specular lobe's `∝ k_s·n` over a patch whose share of the sphere is `∝ 1/n`,
//! so its RMSE `∝ k_s·√n`; each light adds its radiance:
//! `S = Σ_lights I·max(c) · (k_d·max(C_s) + k_s·max(C_spec)·√n) / 2` (the seed's is 1).
//!
//! ## The fitted constants
//!
//! Fitted on the seed scene (its material and light, orthographic, frame 0) at 640x480
//! against [`ExactScene`](crate::reference::ExactScene), interior RMSE with a 2-pixel
//! margin, over `slices = 2·stacks ∈ {16 … 512}`, least squares on `RMSE²`:
//!
//! ```text
//! cargo run --release --example fit_error_model
//! ```
//!
//! | mode    | p | a     | b     |
//! |---------|---|-------|-------|
//! | flat    | 1 | 38.40 | 8.26  |
//! | gouraud | 2 | 50.96 | 29.24 |
//! | phong   | 2 | 12.07 | 6.20  |
//!
//! The data, measured RMSE / the model's:
//!
//! ```text
//! slices  flat            gouraud         phong
//!     16  15.074 / 15.187  7.903 / 8.141  2.282 / 2.103
//!     32   7.692 / 7.647   2.359 / 2.233  0.624 / 0.675
//!     64   3.918 / 3.876   0.720 / 0.723  0.264 / 0.271
//!    128   1.988 / 1.990   0.286 / 0.292  0.131 / 0.126
//!    256   1.030 / 1.045   0.138 / 0.136  0.064 / 0.062
//!    512   0.573 / 0.569   0.067 / 0.067  0.030 / 0.031
//! ```
//!
//! ## Perspective
//!
//! Under a perspective camera the same tessellation measures worse, the more the nearer
//! the sphere: against the orthographic figure, the interior RMSE of a sphere at
//! distance `D` (radius `r`, filling 80 % of the view) grows by about `m = D/(D − r)`
//! for Gouraud and `√m` for flat and Phong ([`perspective_factor`]; measured with
//! `cargo run --release --example perspective_error`, not derived):
//!
//! ```text
//! D/r          2      3      4      6      12     50
//! m            2.00   1.50   1.33   1.20   1.09   1.02
//! gouraud 32   4.771  3.559  3.157  2.831  2.571  2.405   (ratio to D = 50: 1.98 1.48 1.31 1.18 1.07)
//! gouraud 64   1.370  1.027  0.922  0.839  0.773  0.730   (1.88 1.41 1.26 1.15 1.06)
//! phong 32     0.919  0.745  0.695  0.660  0.637  0.627   (1.47 1.19 1.11 1.05 1.02)
//! flat 64      5.440  4.777  4.540  4.309  4.096  3.956   (1.38 1.21 1.15 1.09 1.04)
//! ```
//!
//! # The cost
//!
//! A frame's time is modelled per entity as `t_tri·T + t_px·P + t_row·R·√T` ([`cost`]):
//! `T` the mesh's triangles (the back faces cost their test), `P` the pixels covered
//! (`π·R²` clipped to the image), and `R·√T` about the pixel rows the front triangles
//! span (each is about `R·Δ` rows high, `Δ ∝ 1/√T`), which the span setup pays per row.
//! Fitted from `bench --all-modes --threads 2 --frames 100` of the seed at 160x120 and
//! 1920x1080 with 16x8, 64x32 and 256x128 spheres (medians, ms):
//!
//! ```text
//! size       sphere    flat    gouraud  phong
//! 160x120    16x8      0.018   0.025    0.065
//! 160x120    64x32     0.230   0.283    0.293
//! 160x120    256x128   2.134   2.537    2.399
//! 1920x1080  16x8      0.334   0.556    2.151
//! 1920x1080  64x32     0.575   0.880    2.738
//! 1920x1080  256x128   3.455   4.090    6.620
//! ```
//!
//! | mode    | t_tri   | t_px    | t_px, positional | t_row |
//! |---------|---------|---------|------------------|-------|
//! | flat    | 32.6 ns | 0.59 ns | 0.59 ns          | 9 ns  |
//! | gouraud | 38.8 ns | 0.98 ns | 1.16 ns          | 9 ns  |
//! | phong   | 36 ns   | 3.77 ns | 11.8 ns          | 19 ns |
//!
//! Per-pixel Phong costs about four times Gouraud's pixel, which is why a coarse Phong
//! beats a fine Gouraud on small spheres (few pixels, the triangles dominate) and loses
//! on large ones. When shading needs the surface position (a perspective camera or a
//! point light: `bench --perspective 20 --slices 16 --stacks 8` at 1920x1080, 288 673
//! pixels: Phong 3.72 ms, Gouraud 0.32 ms, with the general model in lanes,
//! `optics::rig_lanes`; 11.74 ms before it; on an AMD EPYC VM 2.94 ms, and 1.86 ms
//! once its lanes were masked rather than branched, not refitted here) Phong's pixel
//! takes the general path and costs three times more, so Gouraud wins more often. An
//! entity that has not moved since the last frame has its per-vertex work reused by the
//! renderer, so its triangles cost the fill's set-up only ([`T_TRIANGLE_STILL`], 4 ns).

use crate::components::ShadingMode;
use crate::optics::Material;
use std::f64::consts::PI;
use std::fmt;

/// What the renderer may get wrong: `max_error`, the interior colour RMSE in 8-bit steps
/// (the project's accuracy unit, against the exact answer), and `max_silhouette`, the
/// silhouette's deviation in pixels (default 0.5).
///
/// A world holds at most one (the strictest of several is used); each entity with a
/// [`Detail`](crate::lod::Detail) then gets, every frame, the cheapest shading mode and
/// level predicted to stay within it (see [`crate::lod`]).
///
/// ```
/// use phong_raster::budget::{Budget, BudgetError};
/// let b = Budget::new(0.5, Budget::DEFAULT_SILHOUETTE).unwrap();
/// assert_eq!((b.max_error(), b.max_silhouette()), (0.5, 0.5));
/// assert!(matches!(Budget::new(0.0, 0.5), Err(BudgetError::MaxError(_))));
/// assert!(matches!(Budget::new(1.0, f32::NAN), Err(BudgetError::MaxSilhouette(_))));
/// assert!(Budget::new(f32::INFINITY, 0.5).is_err());
/// ```
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Budget {
    max_error: f32,
    max_silhouette: f32,
}

/// Why a budget is refused: each number must be finite and above 0.
#[derive(Debug, Clone, Copy, PartialEq, thiserror::Error)]
pub enum BudgetError {
    /// The colour error budget.
    #[error("max error {0} is not usable: expected a finite RMSE above 0, in 8-bit steps (e.g. 0.5)")]
    MaxError(f32),
    /// The silhouette budget.
    #[error("max silhouette {0} is not usable: expected a finite deviation above 0, in pixels (e.g. 0.5)")]
    MaxSilhouette(f32),
}

impl Budget {
    /// The silhouette budget when none is given: half a pixel.
    pub const DEFAULT_SILHOUETTE: f32 = 0.5;

    /// A budget of `max_error` steps RMSE and `max_silhouette` pixels; both must be
    /// finite and above 0.
    pub fn new(max_error: f32, max_silhouette: f32) -> Result<Budget, BudgetError> {
        if !(max_error.is_finite() && max_error > 0.0) {
            return Err(BudgetError::MaxError(max_error));
        }
        if !(max_silhouette.is_finite() && max_silhouette > 0.0) {
            return Err(BudgetError::MaxSilhouette(max_silhouette));
        }
        Ok(Budget {
            max_error,
            max_silhouette,
        })
    }

    /// The colour budget: interior RMSE in 8-bit steps.
    pub fn max_error(&self) -> f32 {
        self.max_error
    }

    /// The silhouette budget in pixels.
    pub fn max_silhouette(&self) -> f32 {
        self.max_silhouette
    }

    /// This budget with the colour error `e` (an entity's share of the frame's budget;
    /// `e` is finite and above 0 there).
    pub(crate) fn with_share(self, e: f64) -> Budget {
        Budget {
            max_error: e as f32,
            ..self
        }
    }

    /// The stricter of two budgets, number by number.
    pub fn min(self, o: Budget) -> Budget {
        Budget {
            max_error: self.max_error.min(o.max_error),
            max_silhouette: self.max_silhouette.min(o.max_silhouette),
        }
    }
}

impl fmt::Display for Budget {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "max error {} steps, silhouette {} px",
            self.max_error, self.max_silhouette
        )
    }
}

/// The fitted error constants of one mode: `RMSE² = (a·S·Δ^p)² + b·S·Δ^p`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ErrorFit {
    /// The exponent of the step: 1 (flat) or 2.
    pub p: i32,
    /// The continuous error's scale.
    pub a: f64,
    /// The rounding term's scale.
    pub b: f64,
}

/// The fitted constants per mode (see the module doc for the data and the command).
pub fn fit(mode: ShadingMode) -> ErrorFit {
    match mode {
        ShadingMode::Flat => ErrorFit {
            p: 1,
            a: 38.4,
            b: 8.26,
        },
        ShadingMode::Gouraud => ErrorFit {
            p: 2,
            a: 50.96,
            b: 29.24,
        },
        ShadingMode::Phong => ErrorFit {
            p: 2,
            a: 12.07,
            b: 6.20,
        },
    }
}

/// The predicted interior RMSE (8-bit steps) of `mode` at angular step `step` (radians)
/// and shading strength `strength` ([`strength`]; 1 for the seed scene).
///
/// ```
/// use phong_raster::{budget::shading_error, ShadingMode};
/// let step = std::f64::consts::TAU / 128.0;
/// let e = shading_error(ShadingMode::Gouraud, step, 1.0);
/// assert!((e - 0.29).abs() < 0.02, "{e}"); // measured 0.288 at 128x64
/// assert_eq!(shading_error(ShadingMode::Phong, step, 0.0), 0.0); // nothing lit
/// ```
pub fn shading_error(mode: ShadingMode, step: f64, strength: f64) -> f64 {
    let ErrorFit { p, a, b } = fit(mode);
    let x = strength * step.powi(p);
    ((a * x).powi(2) + b * x).sqrt()
}

/// The largest angular step (radians) at which `mode` is predicted to stay within
/// `max_error` steps RMSE at shading strength `strength`: the inverse of
/// [`shading_error`], `x = (sqrt(b² + 4a²E²) − b)/(2a²)`, `Δ = (x/S)^(1/p)`. Infinite
/// when `strength` is 0.
///
/// ```
/// use phong_raster::{budget::{largest_step, shading_error}, ShadingMode};
/// for mode in ShadingMode::ALL {
///     let d = largest_step(mode, 0.3, 1.0);
///     assert!((shading_error(mode, d, 1.0) - 0.3).abs() < 1e-9);
/// }
/// ```
pub fn largest_step(mode: ShadingMode, max_error: f64, strength: f64) -> f64 {
    if !(strength > 0.0) {
        return f64::INFINITY;
    }
    let ErrorFit { p, a, b } = fit(mode);
    let e2 = max_error * max_error;
    let x = (b * b + 4.0 * a * a * e2).sqrt() - b;
    let x = x / (2.0 * a * a);
    (x / strength).powf(1.0 / f64::from(p))
}

/// The factor by which a perspective view raises the interior RMSE of a sphere whose
/// centre is at distance `D` from the eye with radius `r`, from `m = D/(D − r)` (the
/// magnification of its nearest point against its centre's; 1 for orthographic
/// views): `m` for Gouraud, `√m` for flat and Phong. Measured, not derived (see the
/// module doc's perspective data): a sphere filling 80 % of a 640x480 view at
/// `D = 2 … 50`.
///
/// ```
/// use phong_raster::{budget::perspective_factor, ShadingMode};
/// assert_eq!(perspective_factor(ShadingMode::Gouraud, 1.0), 1.0);
/// assert_eq!(perspective_factor(ShadingMode::Gouraud, 2.0), 2.0);
/// assert_eq!(perspective_factor(ShadingMode::Phong, 4.0), 2.0);
/// ```
pub fn perspective_factor(mode: ShadingMode, magnification: f64) -> f64 {
    let m = magnification.max(1.0);
    match mode {
        ShadingMode::Gouraud => m,
        ShadingMode::Flat | ShadingMode::Phong => m.sqrt(),
    }
}

/// The seed scene's `Σ I·max(c) · (k_d·max(C_s) + k_s·max(C_spec)·√n)`: white light of
/// intensity 1, `k_d = 0.6`, `k_s = 0.7`, `n = 4`, so `0.6 + 0.7·2 = 2`.
const SEED_STRENGTH: f64 = 2.0;

/// The shading strength `S` of a material under lights of summed radiance `radiance`
/// (`Σ I·max(colour)` over the lights), relative to the seed scene's (1): see the
/// module doc.
///
/// ```
/// use phong_raster::{budget::strength, Material};
/// assert_eq!(strength(&Material::default(), 1.0), 1.0);
/// let matte = Material { ks: 0.0, ..Default::default() };
/// assert!((strength(&matte, 1.0) - 0.3).abs() < 1e-6);
/// ```
pub fn strength(material: &Material, radiance: f64) -> f64 {
    let max = |v: glam::Vec3| f64::from(v.max_element().max(0.0));
    let diffuse = f64::from(material.kd) * max(material.color);
    let specular =
        f64::from(material.ks) * max(material.specular) * f64::from(material.shininess.max(0.0)).sqrt();
    radiance.max(0.0) * (diffuse + specular) / SEED_STRENGTH
}

/// The smallest distance from the centre of the plane of a cell of a `slices × stacks`
/// UV sphere (see the module doc): the polyhedron holds the ball of this radius.
///
/// ```
/// use phong_raster::budget::inner_radius;
/// let d = inner_radius(128, 64);
/// let h = std::f64::consts::PI / 128.0;
/// assert!((d - h.cos() * h.cos()).abs() < 1e-6); // ≈ cos(Δφ/2)·cos(Δθ/2), Δθ = Δφ
/// ```
pub fn inner_radius(slices: u32, stacks: u32) -> f64 {
    let h = PI / f64::from(slices.max(3));
    let stacks = stacks.max(2);
    let ch = h.cos();
    (0..stacks)
        .map(|k| {
            let t1 = PI * f64::from(k) / f64::from(stacks);
            let t2 = PI * f64::from(k + 1) / f64::from(stacks);
            let num = ch * (t2 - t1).sin();
            let den = ((t1.cos() - t2.cos()).powi(2) + ch * ch * (t2.sin() - t1.sin()).powi(2)).sqrt();
            num / den
        })
        .fold(1.0, f64::min)
}

/// The silhouette's worst deviation in pixels of a `slices × stacks` UV sphere whose
/// projected radius is `radius_px`: `R·(1 − d_min)` ([`inner_radius`]).
///
/// ```
/// use phong_raster::budget::sphere_sagitta;
/// // The issue's figure: a 32x16 sphere is off by several pixels at 4K (R = 864 px).
/// assert!(sphere_sagitta(864.0, 32, 16) > 4.0);
/// assert!(sphere_sagitta(864.0, 256, 128) < 0.5);
/// ```
pub fn sphere_sagitta(radius_px: f64, slices: u32, stacks: u32) -> f64 {
    radius_px * (1.0 - inner_radius(slices, stacks))
}

/// The cost constants of one mode, seconds: per mesh triangle (front or back), per
/// covered pixel, and per pixel row of the front triangles (`R·√T` rows in all).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CostFit {
    /// Per triangle of the mesh.
    pub triangle: f64,
    /// Per covered pixel.
    pub pixel: f64,
    /// Per covered pixel when shading needs the surface position (a perspective camera
    /// or a point light): Phong's per-pixel model then takes its general path.
    pub pixel_positional: f64,
    /// Per unit of `R·√T`.
    pub row: f64,
}

/// The fitted cost constants per mode (see the module doc).
pub fn cost_fit(mode: ShadingMode) -> CostFit {
    match mode {
        ShadingMode::Flat => CostFit {
            triangle: 32.6e-9,
            pixel: 0.59e-9,
            pixel_positional: 0.59e-9,
            row: 9e-9,
        },
        ShadingMode::Gouraud => CostFit {
            triangle: 38.8e-9,
            pixel: 0.98e-9,
            pixel_positional: 1.16e-9,
            row: 9e-9,
        },
        ShadingMode::Phong => CostFit {
            triangle: 36e-9,
            pixel: 3.77e-9,
            pixel_positional: 11.8e-9,
            row: 19e-9,
        },
    }
}

/// The modelled time (seconds) of drawing a mesh of `triangles` triangles, of projected
/// radius `radius_px` (at most the image's larger side counts), over `pixels` pixels
/// in `mode`: `t_tri·T + t_px·P + t_row·R·√T`, with the positional pixel cost when
/// `positional` (a perspective camera or a point light), and [`T_TRIANGLE_STILL`] per
/// triangle when `still` (the entity did not move: the renderer reuses its per-vertex
/// work, and only the fill pays for its triangles).
///
/// ```
/// use phong_raster::{budget::cost, ShadingMode};
/// // 160x120, the seed: a fine Gouraud mesh costs more than a coarse Phong one.
/// let (r, px) = (48.0, 7232.0);
/// assert!(cost(ShadingMode::Gouraud, 16128, px, r, false, false) > 3.0 * cost(ShadingMode::Phong, 960, px, r, false, false));
/// ```
pub fn cost(
    mode: ShadingMode,
    triangles: u64,
    pixels: f64,
    radius_px: f64,
    positional: bool,
    still: bool,
) -> f64 {
    let f = cost_fit(mode);
    let pixel = if positional { f.pixel_positional } else { f.pixel };
    let triangle = if still { T_TRIANGLE_STILL } else { f.triangle };
    let t = triangles as f64;
    triangle * t + pixel * pixels + f.row * radius_px * t.sqrt()
}

/// Seconds per triangle of an entity that did not move since the last frame: its
/// culling, transformation and shading are reused, and the fill's set-up of its front
/// triangles is what is left. Measured on `assets/scenes/lod_field.toml` at 1920x1080
/// (two threads, under load): Phong 128x64 everywhere 151.3 ms against 64x32's
/// 127.2 ms, 12.2 million triangles more, 2.0 ns each; taken as 4 ns.
///
/// That figure is for the triangles of far spheres, most of which cover no pixel
/// centre. A triangle that is drawn costs far more, which the model leaves to its row
/// term: on a 2-core AMD EPYC VM the same field in Gouraud at 8x4 to 128x64 everywhere
/// (one thread) fits `5.9 ms + 0.53 ns · triangles in + 115 ns · triangles drawn`,
/// with `T_f·(1 − e^(−P/T_f))` drawn of a sphere's `T_f` front triangles over `P`
/// pixels. The field with every sphere turning is `assets/scenes/lod_field_moving.toml`;
/// `scripts/field_bound.py` finds the cheapest choice the error model allows for either
/// under costs like these.
pub const T_TRIANGLE_STILL: f64 = 4e-9;

#[cfg(test)]
mod tests {
    use super::*;
    use crate::mesh::Mesh;

    /// `inner_radius` is the smallest plane distance of the built mesh's faces.
    #[test]
    fn inner_radius_is_the_meshes_smallest_face_distance() {
        for (s, t) in [(3, 2), (4, 3), (8, 4), (12, 7), (32, 16), (128, 64), (256, 17)] {
            let m = Mesh::uv_sphere(s, t).unwrap();
            let p = m.positions();
            let min = m
                .triangles()
                .iter()
                .map(|&[a, b, c]| {
                    let (a, b, c) = (
                        p[a as usize].as_dvec3(),
                        p[b as usize].as_dvec3(),
                        p[c as usize].as_dvec3(),
                    );
                    let n = (b - a).cross(c - a).normalize();
                    n.dot(a).abs()
                })
                .fold(f64::INFINITY, f64::min);
            let d = inner_radius(s, t);
            assert!((d - min).abs() < 1e-6, "{s}x{t}: formula {d}, mesh {min}");
        }
    }

    /// Finer meshes have smaller sagittas, and the sagitta is about `R·(Δφ² + Δθ²)/8`.
    #[test]
    fn sagitta_shrinks_with_the_step() {
        let mut last = f64::INFINITY;
        for s in [16u32, 32, 64, 128, 256, 512] {
            let g = sphere_sagitta(1000.0, s, s / 2);
            assert!(g < last);
            last = g;
            let step = 2.0 * PI / f64::from(s);
            let approx = 1000.0 * 2.0 * step * step / 8.0;
            assert!((g / approx - 1.0).abs() < 0.1, "{s}: {g} vs {approx}");
        }
    }

    #[test]
    fn largest_step_inverts_the_error() {
        for mode in ShadingMode::ALL {
            for e in [0.1, 0.3, 1.0, 3.0] {
                for s in [0.2, 1.0, 5.0] {
                    let d = largest_step(mode, e, s);
                    assert!((shading_error(mode, d, s) / e - 1.0).abs() < 1e-9);
                }
            }
        }
    }
}
