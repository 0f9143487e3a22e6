//! Textured spheres in the exact answer (issue 15): the true sphere's point seen at a
//! pixel, its model-space direction `(sin φ sin λ, cos φ, sin φ cos λ)` turned back
//! from view space, `u = λ/2π` (`λ` in `[0, 2π)`), `v = φ/π`, and the texel there by the
//! same lookup the renderer makes ([`crate::texture`]: texel centres at `(i + ½)/w`,
//! `u` wrapped, `v` clamped), in `f64`. Nearest is the texel whose cell holds the point;
//! bilinear and trilinear are both the bilinear blend of level 0: the exact answer is
//! the texture itself, magnified or not, so it measures what a filter loses (or, by
//! aliasing, makes up) when the texture is minified.

use crate::texture::{Filter, TextureImage};
use glam::{DMat3, DVec3};
use std::f64::consts::PI;
use std::sync::Arc;

/// A ball's texture in the exact scene: the image, its filter and the rotation from
/// view space back to the model's.
#[derive(Debug, Clone, PartialEq)]
pub(super) struct BallTexture {
    pub(super) image: Arc<TextureImage>,
    pub(super) filter: Filter,
    pub(super) model_from_view: DMat3,
}

impl BallTexture {
    /// The texel (linear RGB) at the point of unit view-space normal `n`.
    pub(super) fn at(&self, n: DVec3) -> [f64; 3] {
        let m = (self.model_from_view * n).normalize();
        let [u, v] = sphere_uv(m);
        sample(&self.image, self.filter, u, v)
    }
}

/// `(u, v)` of the unit model-space direction `d`: `λ = atan2(d.x, d.z)` in `[0, 2π)`,
/// `φ = acos(d.y)`.
pub fn sphere_uv(d: DVec3) -> [f64; 2] {
    let mut lambda = d.x.atan2(d.z);
    if lambda < 0.0 {
        lambda += 2.0 * PI;
    }
    [lambda / (2.0 * PI), d.y.clamp(-1.0, 1.0).acos() / PI]
}

fn texel(t: &TextureImage, i: u32, j: u32) -> [f64; 3] {
    // The renderer's linear value byte / 255, exactly.
    t.texel(0, i, j)
        .map(|c| c.map(|c| (f64::from(c) * 255.0).round() / 255.0))
        .unwrap_or([0.0; 3])
}

/// The texture at `(u, v)` in `f64` (see the module docs).
pub fn sample(t: &TextureImage, filter: Filter, u: f64, v: f64) -> [f64; 3] {
    let [w, h] = t.size();
    let (fw, fh) = (f64::from(w), f64::from(h));
    let u = u - u.floor();
    let v = v.clamp(0.0, 1.0);
    if filter == Filter::Nearest {
        let i = ((u * fw) as u32).min(w - 1);
        let j = ((v * fh) as u32).min(h - 1);
        return texel(t, i, j);
    }
    let (x, y) = (u * fw - 0.5, v * fh - 0.5);
    let (fx, fy) = (x.floor(), y.floor());
    let (tx, ty) = (x - fx, y - fy);
    let i0 = (fx as i64).rem_euclid(i64::from(w)) as u32;
    let i1 = (i0 + 1) % w;
    let j0 = (fy.max(0.0) as u32).min(h - 1);
    let j1 = if fy < 0.0 { 0 } else { (j0 + 1).min(h - 1) };
    let (a, b, c, d) = (
        texel(t, i0, j0),
        texel(t, i1, j0),
        texel(t, i0, j1),
        texel(t, i1, j1),
    );
    std::array::from_fn(|k| {
        let top = a[k] + (b[k] - a[k]) * tx;
        let bottom = c[k] + (d[k] - c[k]) * tx;
        top + (bottom - top) * ty
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_uv_formula_of_the_issue() {
        // φ from +Y, λ from +Z towards +X.
        let at = |phi: f64, lambda: f64| {
            sphere_uv(DVec3::new(
                phi.sin() * lambda.sin(),
                phi.cos(),
                phi.sin() * lambda.cos(),
            ))
        };
        for (phi, lambda) in [(0.3, 0.0), (1.0, 1.0), (2.0, 4.0), (PI / 2.0, 6.0)] {
            let [u, v] = at(phi, lambda);
            assert!((u - lambda / (2.0 * PI)).abs() < 1e-12 && (v - phi / PI).abs() < 1e-12);
        }
        assert_eq!(sphere_uv(DVec3::Y)[1], 0.0);
        assert_eq!(sphere_uv(DVec3::NEG_Y)[1], 1.0);
    }

    #[test]
    fn the_f64_lookup_is_the_renderers() {
        let t = crate::texture::smooth(16, 8).unwrap();
        for k in 0..200 {
            let (u, v) = (k as f64 * 0.0173 - 1.0, k as f64 * 0.0061 - 0.1);
            for f in Filter::ALL {
                let a = sample(&t, f, u, v);
                let b = t.sample(f, u as f32, v as f32, 1.0).to_array();
                for c in 0..3 {
                    assert!((a[c] - f64::from(b[c])).abs() < 1e-4, "{f} {u} {v}: {a:?} {b:?}");
                }
            }
        }
    }
}
