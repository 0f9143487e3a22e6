//! Vector helpers of the lecture: the guarded unit vector, the face normal and the
//! reflection vector. Thin wrappers over glam, named for what they compute.

use glam::{DVec3, Vec3};

/// The unit vector `v / |v|`, or `None` when `v` has no direction: zero length, or a
/// NaN or infinite component.
///
/// Very small and very large vectors are scaled by their largest component first, so
/// `|v|²` neither underflows nor overflows: `(1e-30, 0, 0)` still gives `+X`.
///
/// ```
/// use glam::Vec3;
/// use phong_raster::math::try_unit;
/// assert_eq!(try_unit(Vec3::new(3.0, 0.0, 4.0)), Some(Vec3::new(0.6, 0.0, 0.8)));
/// assert_eq!(try_unit(Vec3::ZERO), None);
/// assert_eq!(try_unit(Vec3::new(f32::NAN, 1.0, 0.0)), None);
/// assert_eq!(try_unit(Vec3::new(1e-30, 0.0, 0.0)), Some(Vec3::X));
/// ```
#[inline]
pub fn try_unit(v: Vec3) -> Option<Vec3> {
    let len2 = v.length_squared();
    // Fast path: |v|² is a normal, finite number.
    if len2.is_normal() && len2.is_finite() {
        return Some(v * len2.sqrt().recip());
    }
    if !v.is_finite() {
        return None;
    }
    let m = v.abs().max_element();
    if m == 0.0 {
        return None;
    }
    let w = v / m;
    Some(w * w.length().recip())
}

/// [`try_unit`] of a direction given in f64 (a scene file's or the command line's),
/// as f32: the f32 vector's own unit vector where it has one (so the same bits as
/// [`try_unit`]), otherwise the f64 vector scaled by its largest component first, so that
/// components past f32's range (`1e300`, `1e-300`) still give their direction.
///
/// ```
/// use glam::{DVec3, Vec3};
/// use phong_raster::math::try_unit_f64;
/// assert_eq!(try_unit_f64(DVec3::new(1e300, 0.0, 0.0)), Some(Vec3::X));
/// assert_eq!(try_unit_f64(DVec3::new(0.0, -1e-300, 0.0)), Some(Vec3::NEG_Y));
/// assert_eq!(try_unit_f64(DVec3::ZERO), None);
/// ```
#[inline]
pub fn try_unit_f64(v: DVec3) -> Option<Vec3> {
    try_unit(v.as_vec3()).or_else(|| try_unit((v / v.abs().max_element()).as_vec3()))
}

/// The unit vector of `v`, or `fallback` when `v` has no direction (see [`try_unit`]).
#[inline]
pub fn unit_or(v: Vec3, fallback: Vec3) -> Vec3 {
    try_unit(v).unwrap_or(fallback)
}

/// The lecture's `unitVector`: `v / |v|`, and the zero vector when `v` is zero-length or
/// not finite. A zero normal lights nothing (every cosine with it is 0), which is the
/// lecture's own behaviour for a zero vector, and never a NaN.
///
/// ```
/// use glam::Vec3;
/// use phong_raster::math::unit;
/// assert_eq!(unit(Vec3::new(0.0, -2.0, 0.0)), Vec3::NEG_Y);
/// assert_eq!(unit(Vec3::ZERO), Vec3::ZERO);
/// assert_eq!(unit(Vec3::splat(f32::INFINITY)), Vec3::ZERO);
/// ```
#[inline]
pub fn unit(v: Vec3) -> Vec3 {
    unit_or(v, Vec3::ZERO)
}

/// The (unnormalized) normal of triangle `a b c`: the cross product of two edges,
/// `(b − a) × (c − a)`. It points to the side from which `a b c` is counter-clockwise,
/// and its length is twice the triangle's area.
///
/// ```
/// use glam::Vec3;
/// use phong_raster::math::face_normal;
/// assert_eq!(face_normal(Vec3::ZERO, Vec3::X, Vec3::Y), Vec3::Z);
/// ```
#[inline]
pub fn face_normal(a: Vec3, b: Vec3, c: Vec3) -> Vec3 {
    (b - a).cross(c - a)
}

/// The mirror reflection of the light direction `l` about the normal `n`:
/// `R = 2N(N·L) − L`. With unit `n` and `l`, `R` is unit too and `R·N = L·N`.
///
/// ```
/// use glam::Vec3;
/// use phong_raster::math::reflect;
/// let r = reflect(Vec3::Y, Vec3::new(1.0, 1.0, 0.0));
/// assert_eq!(r, Vec3::new(-1.0, 1.0, 0.0));
/// ```
#[inline]
pub fn reflect(n: Vec3, l: Vec3) -> Vec3 {
    2.0 * n.dot(l) * n - l
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn unit_of_exact_vectors() {
        assert_eq!(unit(Vec3::new(0.0, 0.0, 5.0)), Vec3::Z);
        assert_eq!(unit(Vec3::new(3.0, 4.0, 0.0)), Vec3::new(0.6, 0.8, 0.0));
        let u = unit(Vec3::new(-1.0, 1.0, 1.0));
        let k = 1.0 / 3f32.sqrt();
        assert!((u - Vec3::new(-k, k, k)).abs().max_element() < 1e-7);
    }

    #[test]
    fn zero_and_non_finite_vectors_never_give_nan() {
        for v in [
            Vec3::ZERO,
            Vec3::NAN,
            Vec3::new(f32::INFINITY, 0.0, 0.0),
            Vec3::new(f32::NEG_INFINITY, 1.0, 1.0),
            Vec3::new(0.0, f32::NAN, 0.0),
        ] {
            assert_eq!(unit(v), Vec3::ZERO, "{v:?}");
            assert_eq!(try_unit(v), None, "{v:?}");
            assert_eq!(unit_or(v, Vec3::Z), Vec3::Z);
        }
    }

    #[test]
    fn tiny_and_huge_vectors_normalize() {
        for s in [1e-38f32, 1e-42, 1e-20, 1e20, 3e38] {
            let u = unit(Vec3::new(s, s, 0.0));
            assert!((u.length() - 1.0).abs() < 1e-6, "{s}: {u:?}");
            assert!((u.x - u.y).abs() < 1e-7);
        }
    }

    #[test]
    fn face_normal_is_twice_the_area_and_ccw() {
        let n = face_normal(Vec3::ZERO, Vec3::new(2.0, 0.0, 0.0), Vec3::new(0.0, 3.0, 0.0));
        assert_eq!(n, Vec3::new(0.0, 0.0, 6.0));
        let m = face_normal(Vec3::ZERO, Vec3::new(0.0, 3.0, 0.0), Vec3::new(2.0, 0.0, 0.0));
        assert_eq!(m, -n);
        assert_eq!(face_normal(Vec3::ZERO, Vec3::X, Vec3::X * 2.0), Vec3::ZERO);
    }

    #[test]
    fn reflection_keeps_angle_with_normal() {
        let n = Vec3::Z;
        let l = unit(Vec3::new(-1.0, 1.0, 1.0));
        let r = reflect(n, l);
        assert!((r.dot(n) - l.dot(n)).abs() < 1e-7);
        assert!((r.length() - 1.0).abs() < 1e-6);
        assert!((r - Vec3::new(-l.x, -l.y, l.z)).length() < 1e-6);
        // Light straight along the normal reflects onto itself.
        assert_eq!(reflect(Vec3::Y, Vec3::Y), Vec3::Y);
    }
}
