//! The reflection model of the lecture: ambient, diffuse (Lambert's law) and specular
//! (Phong) terms, the Lambert and Phong models, and the per-frame light rig that sums any
//! number of lights.
//!
//! All vectors are unit length and point *away* from the surface: `N` the normal, `L`
//! towards the light, `V` towards the viewer, `R = 2N(N·L) − L` the mirror direction.
//!
//! ```text
//! ambient   I_a  = k_a
//! diffuse   I_d  = k_d · max(N·L, 0)
//! specular  I_sp = k_s · max(R·V, 0)^n          (0 where N·L ≤ 0)
//! Lambert   C    = C_s · (k_d·max(N·L, 0) + k_a)
//! Phong     C    = C_s · (k_d·max(N·L, 0) + k_a) + C_spec · k_s · max(R·V, 0)^n
//! ```
//!
//! Choices where the lecture is silent, each tested:
//! - the cosine `R·V` is clamped to `[0, 1]` *before* the power, so rounding that gives
//!   `1.0000001` can neither exceed the exact limit nor, with a fractional `n`, give NaN;
//! - likewise `N·L` is clamped to at most 1 in the diffuse term, so unit vectors whose
//!   dot product rounds to `1 + ε` never give more than `k_d`;
//! - `n = 0` is defined as `max(R·V, 0)^0 = 1` wherever the light is in front: a uniform
//!   specular term on the lit side (`0^0 = 1`, as IEEE `pow` defines it);
//! - no specular where `N·L ≤ 0`: a light behind the surface makes no highlight, even
//!   where `R·V > 0` (the lecture's formula alone would allow one);
//! - colours are clamped per channel to `[0, 1]` only at the end ([`pack`]), after all
//!   lights are summed; a NaN channel (impossible from finite input) would pack as 0.
//!
//! The renderer's fast paths evaluate the same model in the submodules (public only with
//! the `internals` feature): `one_light`, the model folded for one directional light and
//! a viewer at infinity (flat face colours, Gouraud vertex colours and per-pixel Phong
//! rows, 4 pixels at a time), `power`, its specular power chosen once per entity, and
//! `per_pixel`, the general per-pixel shader over the whole [`LightRig`]. The shading
//! system and the fill both take their lighting from here.

use crate::math::{reflect, unit};
use glam::Vec3;

// The lighting internals of the renderer (public only with `internals`, like the systems).
#[cfg(feature = "internals")]
#[doc(hidden)]
pub mod one_light;
#[cfg(not(feature = "internals"))]
pub(crate) mod one_light;
#[cfg(feature = "internals")]
#[doc(hidden)]
pub mod per_pixel;
#[cfg(not(feature = "internals"))]
pub(crate) mod per_pixel;
#[cfg(feature = "internals")]
#[doc(hidden)]
pub mod power;
#[cfg(not(feature = "internals"))]
pub(crate) mod power;
#[cfg(feature = "internals")]
#[doc(hidden)]
pub mod rig_lanes;
#[cfg(not(feature = "internals"))]
pub(crate) mod rig_lanes;

/// Surface properties of the Phong model. [`Default`] is the lecture's: cyan,
/// `ka = 0.4`, `kd = 0.6`, `ks = 0.7`, `n = 4`, white highlights.
///
/// ```
/// use phong_raster::prelude::*;
/// use phong_raster::optics::phong;
/// let m = Material::default();
/// // Facing the light and the viewer: C = Cs·(kd + ka) + ks·1 = (0.7, 1.7, 1.7).
/// let c = phong(&m, Vec3::Z, Vec3::Z, Vec3::Z);
/// assert!((c - Vec3::new(0.7, 1.7, 1.7)).length() < 1e-6);
/// let plastic = Material { color: Vec3::new(1.0, 0.2, 0.2), shininess: 64.0, ..m };
/// assert!(plastic.validate().is_ok());
/// assert!(Material { ka: -1.0, ..m }.validate().is_err());
/// ```
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Material {
    /// Surface colour `C_s`, linear RGB in `[0, 1]`.
    pub color: Vec3,
    /// Ambient coefficient `k_a`.
    pub ka: f32,
    /// Diffuse coefficient `k_d`.
    pub kd: f32,
    /// Specular coefficient `k_s`.
    pub ks: f32,
    /// Shininess exponent `n` (≥ 0).
    pub shininess: f32,
    /// Specular colour `C_spec` (white in the lecture).
    pub specular: Vec3,
}

impl Default for Material {
    fn default() -> Self {
        Material {
            color: Vec3::new(0.0, 1.0, 1.0),
            ka: 0.4,
            kd: 0.6,
            ks: 0.7,
            shininess: 4.0,
            specular: Vec3::ONE,
        }
    }
}

/// Why a material is unusable.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("material {field} must be a finite number >= 0, got {value}")]
pub struct MaterialError {
    /// The field's name (`ka`, `kd`, `ks`, `shininess`, `color`, `specular`).
    pub field: &'static str,
    /// The rejected value.
    pub value: f32,
}

impl Material {
    /// Checks that every coefficient and colour channel is finite and non-negative.
    pub fn validate(&self) -> Result<(), MaterialError> {
        let scalars = [
            ("ka", self.ka),
            ("kd", self.kd),
            ("ks", self.ks),
            ("shininess", self.shininess),
        ];
        let channels = self
            .color
            .to_array()
            .map(|c| ("color", c))
            .into_iter()
            .chain(self.specular.to_array().map(|c| ("specular", c)));
        for (field, value) in scalars.into_iter().chain(channels) {
            if !(value.is_finite() && value >= 0.0) {
                return Err(MaterialError { field, value });
            }
        }
        Ok(())
    }
}

/// Ambient term `C_s · k_a`.
#[inline]
pub fn ambient(color: Vec3, ka: f32) -> Vec3 {
    color * ka
}

/// Diffuse intensity by Lambert's law, `k_d · max(N·L, 0)`, with `N·L` clamped to at
/// most 1 (rounding of unit vectors can give `1 + ε`).
///
/// ```
/// use glam::Vec3;
/// assert_eq!(phong_raster::optics::diffuse(Vec3::Z, Vec3::Z, 0.6), 0.6);
/// assert_eq!(phong_raster::optics::diffuse(Vec3::Z, -Vec3::Z, 0.6), 0.0);
/// ```
#[inline]
pub fn diffuse(n: Vec3, l: Vec3, kd: f32) -> f32 {
    kd * n.dot(l).max(0.0).min(1.0)
}

/// The specular factor `max(R·V, 0)^n` with `R = 2N(N·L) − L`, and 0 where `N·L ≤ 0`.
/// The cosine is clamped to `[0, 1]` before the power.
///
/// ```
/// use glam::Vec3;
/// use phong_raster::optics::specular;
/// // Light, normal and viewer aligned: the peak of the highlight.
/// assert_eq!(specular(Vec3::Z, Vec3::Z, Vec3::Z, 4.0), 1.0);
/// // Light behind the surface: no highlight.
/// assert_eq!(specular(Vec3::Z, -Vec3::Z, Vec3::Z, 4.0), 0.0);
/// ```
#[inline]
pub fn specular(n: Vec3, l: Vec3, v: Vec3, shininess: f32) -> f32 {
    let nl = n.dot(l);
    if nl <= 0.0 {
        return 0.0;
    }
    let rv = reflect(n, l).dot(v);
    spec_power(rv, shininess)
}

/// `clamp(cos, 0, 1)^n`: never NaN, never above 1, `n = 0` gives 1.
#[inline]
pub fn spec_power(cos: f32, shininess: f32) -> f32 {
    // `max`/`min` (not `clamp`) so that a NaN cosine gives 0, not NaN.
    cos.max(0.0).min(1.0).powf(shininess)
}

/// The Lambert model (diffuse and ambient): `C_s · (k_d·max(N·L, 0) + k_a)`.
#[inline]
pub fn lambert(m: &Material, n: Vec3, l: Vec3) -> Vec3 {
    m.color * (diffuse(n, l, m.kd) + m.ka)
}

/// The Phong model with one white light of intensity 1:
/// `C_s·(k_d·max(N·L, 0) + k_a) + C_spec·k_s·max(R·V, 0)^n`. Unclamped; see [`pack`].
///
/// ```
/// use glam::Vec3;
/// use phong_raster::optics::{phong, Material};
/// let c = phong(&Material::default(), Vec3::Z, Vec3::Z, Vec3::Z);
/// // cyan · (0.6 + 0.4) + white · 0.7
/// assert_eq!(c, Vec3::new(0.7, 1.7, 1.7));
/// ```
#[inline]
pub fn phong(m: &Material, n: Vec3, l: Vec3, v: Vec3) -> Vec3 {
    lambert(m, n, l) + m.specular * (m.ks * specular(n, l, v, m.shininess))
}

/// Clamps each channel to `[0, 1]`; NaN becomes 0.
#[inline]
pub fn clamp_color(c: Vec3) -> Vec3 {
    c.max(Vec3::ZERO).min(Vec3::ONE)
}

/// Packs a colour as `0x00RRGGBB`, each channel clamped to `[0, 1]` and stored as
/// `round(255·c)`.
///
/// ```
/// use glam::Vec3;
/// assert_eq!(phong_raster::optics::pack(Vec3::new(0.0, 1.7, 0.5)), 0x00_00_FF_80);
/// ```
#[inline]
pub fn pack(c: Vec3) -> u32 {
    let c = clamp_color(c) * 255.0 + Vec3::splat(0.5);
    ((c.x as u32) << 16) | ((c.y as u32) << 8) | (c.z as u32)
}

/// Whether any channel of the unclamped colour exceeds 1 (the pixel saturated).
#[inline]
pub fn saturates(c: Vec3) -> bool {
    c.max_element() > 1.0
}

/// A directional light in the rig's space: unit direction towards the light and its
/// radiance (colour × intensity).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DirectionalLight {
    /// Unit vector towards the light.
    pub to_light: Vec3,
    /// Colour × intensity.
    pub radiance: Vec3,
}

/// A point light in the rig's space (no distance fall-off).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PointLight {
    /// Position of the light.
    pub position: Vec3,
    /// Colour × intensity.
    pub radiance: Vec3,
}

/// Every light of a frame, resolved into one space (the renderer uses view space, so
/// that positions are camera-relative and stay precise far from the origin).
///
/// [`LightRig::shade`] sums the lights:
/// `C = C_s·k_a·A + Σ_l E_l ⊙ (C_s·k_d·max(N·L_l, 0) + C_spec·k_s·max(R_l·V, 0)^n)`,
/// where `A` is the ambient light and `E_l` each light's radiance. With the seed scene's
/// single white light and white ambient this is exactly [`phong`].
#[derive(Debug, Clone, Default, PartialEq)]
pub struct LightRig {
    /// Ambient light `A` (white, 1 by default in scenes).
    pub ambient: Vec3,
    /// Directional lights.
    pub directional: Vec<DirectionalLight>,
    /// Point lights.
    pub point: Vec<PointLight>,
    /// The viewer: `None` for a viewer at infinity looking along −Z (orthographic, `V =
    /// +Z`), `Some(eye)` for a viewer at `eye` (perspective, `V = unit(eye − p)`).
    pub eye: Option<Vec3>,
}

impl LightRig {
    /// The view vector at `p`.
    #[inline]
    pub fn view_dir(&self, p: Vec3) -> Vec3 {
        match self.eye {
            None => Vec3::Z,
            Some(eye) => unit(eye - p),
        }
    }

    /// The summed, unclamped colour of surface point `p` with unit normal `n`.
    #[inline]
    pub fn shade(&self, m: &Material, n: Vec3, p: Vec3) -> Vec3 {
        let v = self.view_dir(p);
        let mut c = m.color * (m.ka * self.ambient);
        for l in &self.directional {
            c += one_light(m, n, l.to_light, v, l.radiance);
        }
        for l in &self.point {
            c += one_light(m, n, unit(l.position - p), v, l.radiance);
        }
        c
    }
}

impl LightRig {
    /// [`LightRig::shade`] split for a textured surface, `C = C_s' ⊙ M + S`: `M` the
    /// ambient and diffuse terms with the material's own colour (`color·(k_a·A +
    /// Σ E_l·k_d·min(N·L_l, 1))`, what the texel multiplies) and `S` the specular
    /// terms (`Σ E_l ⊙ C_spec·k_s·clamp(R_l·V)^n`), added. With a white texel, `M + S`
    /// is [`LightRig::shade`] (up to rounding).
    #[inline]
    pub fn shade_parts(&self, m: &Material, n: Vec3, p: Vec3) -> (Vec3, Vec3) {
        let v = self.view_dir(p);
        let mut mul = m.color * (m.ka * self.ambient);
        let mut add = Vec3::ZERO;
        let mut light = |l: Vec3, radiance: Vec3| {
            let nl = n.dot(l);
            if nl <= 0.0 {
                return;
            }
            mul += radiance * (m.color * (m.kd * nl.min(1.0)));
            if m.ks > 0.0 {
                let rv = (2.0 * nl * n - l).dot(v);
                add += radiance * (m.specular * (m.ks * spec_power(rv, m.shininess)));
            }
        };
        for l in &self.directional {
            light(l.to_light, l.radiance);
        }
        for l in &self.point {
            light(unit(l.position - p), l.radiance);
        }
        (mul, add)
    }
}

#[inline]
fn one_light(m: &Material, n: Vec3, l: Vec3, v: Vec3, radiance: Vec3) -> Vec3 {
    let nl = n.dot(l);
    if nl <= 0.0 {
        return Vec3::ZERO;
    }
    let mut c = m.color * (m.kd * nl.min(1.0));
    if m.ks > 0.0 {
        let rv = (2.0 * nl * n - l).dot(v);
        c += m.specular * (m.ks * spec_power(rv, m.shininess));
    }
    radiance * c
}

#[cfg(test)]
mod tests {
    use super::*;

    fn seed_light() -> Vec3 {
        unit(Vec3::new(-1.0, 1.0, 1.0))
    }

    #[test]
    fn terms_with_exact_numbers() {
        let k = 1.0 / 3f32.sqrt();
        assert_eq!(ambient(Vec3::new(0.0, 1.0, 1.0), 0.4), Vec3::new(0.0, 0.4, 0.4));
        assert!((diffuse(Vec3::Z, seed_light(), 0.6) - 0.6 * k).abs() < 1e-7);
        // R = 2N(N·L) − L = (k, −k, k) for N = Z; R·V = k; k^4 = 1/9.
        let s = specular(Vec3::Z, seed_light(), Vec3::Z, 4.0);
        assert!((s - 1.0 / 9.0).abs() < 1e-6, "{s}");
        let c = phong(&Material::default(), Vec3::Z, seed_light(), Vec3::Z);
        let expect = Vec3::new(0.0, 0.6 * k + 0.4, 0.6 * k + 0.4) + Vec3::splat(0.7 / 9.0);
        assert!((c - expect).abs().max_element() < 1e-6, "{c:?}");
        assert_eq!(pack(c), pack(expect));
        assert_eq!(
            lambert(&Material::default(), Vec3::Z, -Vec3::Z),
            Vec3::new(0.0, 0.4, 0.4)
        );
    }

    #[test]
    fn specular_is_clamped_before_the_power() {
        for n in [0.0, 1e-3, 0.5, 1.0, 4.0, 200.0, 1e4, 1e6] {
            for cos in [1.0000001f32, 1.5, 1.0, 0.0, -1e-7, 1e-7, -1.0, f32::NAN] {
                let s = spec_power(cos, n);
                assert!(s.is_finite() && (0.0..=1.0).contains(&s), "{cos}^{n} = {s}");
            }
            assert_eq!(spec_power(1.0000001, n), 1.0);
        }
        assert_eq!(spec_power(0.0, 0.0), 1.0);
        assert_eq!(spec_power(-0.5, 0.0), 1.0);
        assert_eq!(spec_power(0.5, 1.0), 0.5);
    }

    #[test]
    fn no_highlight_from_behind() {
        // R·V would be positive here, but the light is below the surface.
        let l = unit(Vec3::new(0.0, -0.1, -1.0));
        assert_eq!(specular(Vec3::Y, l, unit(Vec3::new(0.0, 0.1, -1.0)), 4.0), 0.0);
        assert_eq!(
            specular(Vec3::Z, unit(Vec3::new(1.0, 0.0, 0.0)), Vec3::Z, 0.0),
            0.0
        );
    }

    #[test]
    fn pack_rounds_and_clamps() {
        assert_eq!(pack(Vec3::ZERO), 0);
        assert_eq!(pack(Vec3::ONE), 0x00FF_FFFF);
        assert_eq!(pack(Vec3::splat(-3.0)), 0);
        assert_eq!(pack(Vec3::splat(0.5 / 255.0)), 0x0001_0101);
        assert_eq!(pack(Vec3::splat(0.49 / 255.0)), 0);
        assert_eq!(pack(Vec3::new(f32::NAN, 2.0, 0.2)), 0x0000_FF33);
    }

    #[test]
    fn rig_with_one_white_light_is_the_phong_model() {
        let rig = LightRig {
            ambient: Vec3::ONE,
            directional: vec![DirectionalLight {
                to_light: seed_light(),
                radiance: Vec3::ONE,
            }],
            point: vec![],
            eye: None,
        };
        let m = Material::default();
        for n in [
            Vec3::Z,
            unit(Vec3::new(0.3, 0.5, 0.8)),
            unit(Vec3::new(-0.9, 0.1, 0.2)),
        ] {
            let a = rig.shade(&m, n, Vec3::ZERO);
            let b = phong(&m, n, seed_light(), Vec3::Z);
            assert!((a - b).abs().max_element() < 1e-6);
        }
        // Two identical lights double the direct terms, ambient stays.
        let mut two = rig.clone();
        two.directional.push(two.directional[0]);
        let n = Vec3::Z;
        let one = rig.shade(&m, n, Vec3::ZERO) - m.color * m.ka;
        let both = two.shade(&m, n, Vec3::ZERO) - m.color * m.ka;
        assert!((both - 2.0 * one).abs().max_element() < 1e-6);
    }

    #[test]
    fn point_light_at_the_surface_adds_nothing() {
        let rig = LightRig {
            ambient: Vec3::ZERO,
            point: vec![PointLight {
                position: Vec3::ZERO,
                radiance: Vec3::ONE,
            }],
            ..Default::default()
        };
        assert_eq!(rig.shade(&Material::default(), Vec3::Z, Vec3::ZERO), Vec3::ZERO);
    }

    #[test]
    fn material_validation() {
        assert!(Material::default().validate().is_ok());
        let bad = Material {
            shininess: -1.0,
            ..Default::default()
        };
        assert_eq!(bad.validate().unwrap_err().field, "shininess");
        let bad = Material {
            color: Vec3::new(0.0, f32::NAN, 0.0),
            ..Default::default()
        };
        assert_eq!(bad.validate().unwrap_err().field, "color");
    }
}
