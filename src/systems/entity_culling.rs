//! Whole-entity culling: an entity whose transform is unusable, or whose bounding sphere
//! lies wholly outside a plane of the view frustum, is skipped before any per-face or
//! per-vertex work, and its triangles are counted as skipped.
//!
//! Design: the test runs inside the transform system's loop ([`super::transform`]), on the
//! f64 `view_from_model` that the loop has just composed, rather than as a pass of its
//! own: a separate pass would compose the matrix again or keep an f64 copy of it per
//! entity. The sphere is tested against the six planes in view space (Gribb–Hartmann,
//! normalized so that `n·p + d` is a distance); a sphere that crosses a plane is kept,
//! and the view-volume system deals with its faces one by one.

use crate::mesh::BoundingSphere;
use glam::{DMat3, DMat4, DVec4};

/// Why an entity is skipped whole.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Culled {
    /// Its `view_from_model` is not finite, or not invertible.
    NonFinite,
    /// Its bounding sphere lies outside a plane of the view frustum.
    Outside,
}

/// The six planes of the view frustum in view space, for [`Frustum::cull`].
#[derive(Debug, Clone, Copy)]
pub struct Frustum([DVec4; 6]);

impl Frustum {
    /// The planes `(n, d)` of the projection `clip_from_view`, normalized so that `n·p + d`
    /// is the signed distance (positive inside), from its rows (Gribb–Hartmann; depth
    /// `0 ≤ z ≤ w`).
    pub fn new(clip_from_view: DMat4) -> Self {
        let p = clip_from_view;
        let (r0, r1, r2, r3) = (p.row(0), p.row(1), p.row(2), p.row(3));
        Frustum([r3 + r0, r3 - r0, r3 + r1, r3 - r1, r2, r3 - r2].map(|pl| {
            let len = pl.truncate().length();
            if len > 0.0 {
                pl / len
            } else {
                pl
            }
        }))
    }

    /// Whether (and why) an entity with `view_from_model` and model-space bounds `b` is
    /// skipped whole: [`Culled::NonFinite`] when the matrix is not finite or its upper
    /// 3×3 is not invertible, [`Culled::Outside`] when the sphere, moved into view space
    /// and scaled by the largest axis scale, lies outside one plane.
    #[inline]
    pub fn cull(&self, view_from_model: &DMat4, b: BoundingSphere) -> Option<Culled> {
        let m3 = DMat3::from_mat4(*view_from_model);
        let det = m3.determinant();
        if !(view_from_model.is_finite() && det.is_finite() && det != 0.0) {
            return Some(Culled::NonFinite);
        }
        let center = view_from_model.transform_point3(b.center.as_dvec3());
        let max_scale = m3.x_axis.length().max(m3.y_axis.length()).max(m3.z_axis.length());
        let radius = f64::from(b.radius) * max_scale;
        if self.0.iter().any(|p| p.truncate().dot(center) + p.w < -radius) {
            return Some(Culled::Outside);
        }
        None
    }
}
