//! The general per-pixel Phong shader: the interpolated normal renormalized and
//! [`LightRig::shade`] with every light, as a [`PixelShader`] for the raster's span
//! writers ([`crate::raster::shade_span`]). Any number of lights, any viewer; the fill
//! uses it where the one-light model (`one_light`) does not apply.

use super::{pack, LightRig, Material};
use crate::math::unit;
use crate::raster::PixelShader;
use glam::Vec3;

/// Per-pixel Phong shading: the interpolated normal renormalized and the model
/// evaluated with every light. Attributes: normal (3), then the view-space position (3)
/// when shading depends on it (`N = 6`; with `N = 3` the position is not interpolated).
#[derive(Debug, Clone, Copy)]
pub struct PhongShader<'a> {
    /// The surface.
    pub material: &'a Material,
    /// The lights.
    pub rig: &'a LightRig,
}

impl<const N: usize> PixelShader<N> for PhongShader<'_> {
    #[inline(always)]
    fn shade(&self, a: &[f32; N]) -> u32 {
        let n = unit(Vec3::new(a[0], a[1], a[2]));
        let p = if N >= 6 {
            Vec3::new(a[3], a[4], a[5])
        } else {
            Vec3::ZERO
        };
        pack(self.rig.shade(self.material, n, p))
    }
}
