//! Normal cones of runs of faces: the back-face test of [`RUN`] consecutive faces at
//! once (issue 16), so that a run wholly behind costs one test and no reads of its faces,
//! and a run wholly in front skips its faces' normals.
//!
//! A run's cone holds the unit normals `n̂` of its faces (those with a nonzero normal):
//! an axis `a` and a half-angle `θ` with `n̂·a ≥ cos θ` for each. A ball of centre `c`
//! and radius `r` holds the faces' first vertices `p₀`, the vertex the per-face test
//! uses. A face is front-facing when `n·(p₀ − e) < 0` (the eye `e` in model space; with
//! an orthographic view `n·d < 0` for the view direction `d`), computed in f32 by
//! [`crate::systems::back_faces`]. With `w = c − e` and `α` the angle between `a` and
//! `w`, every face of the run has, exactly,
//!
//! `n̂·(p₀ − e) = n̂·w + n̂·(p₀ − c) ≥ |w|·cos(α + θ) − r` (for `α + θ ≤ π`),
//!
//! and the same with `−w` and `π − α` bounds it from above. A run is wholly behind when
//! `|w|·cos(α + θ) − r > ε·(|w| + r)` and wholly in front when `|w|·cos(π − α + θ) − r >
//! ε·(|w| + r)`, with `ε = 10⁻⁵`; since `|p₀ − e| ≤ |w| + r` and the f32 test's rounding
//! error is below `4·10⁻⁷·|n|·|p₀ − e|` (unit normals, coordinates below
//! [`MAX_COORDINATE`], so nothing overflows or goes subnormal), the f32 test of each face
//! then gives the run's answer: the face list and the counts are those of the face by
//! face test, bit for bit (a proptest in `back_faces` holds the two to each other). The
//! cone and the ball are computed in f64 from the stored f32 normals and positions; other
//! runs (a cone wider than a hemisphere, a face with a zero normal where the run would be
//! in front, coordinates out of range, a non-finite eye) are tested face by face.

use glam::{DVec3, Vec3};

/// Faces per run. A multiple divides the parallel chunks of the back-face system.
/// Callgrind, frame instructions (`bench`, 6 frames, one thread), runs of 32 / 64 / 128
/// faces: the 1024x512 sphere at 1920x1080 909.5 / 903.9 / 908.2 M, the 512x256 sphere
/// at 640x480 210.3 / 210.1 / 213.5 M (presumably: shorter runs have narrower cones but
/// cost more tests and mark shared vertices more often; longer ones go face by face
/// more often near the silhouette).
pub(crate) const RUN: usize = 64;

/// The largest coordinate (of a face's first vertex, or the eye) a run's test takes: the
/// f32 products of the per-face test stay far from overflow.
pub(crate) const MAX_COORDINATE: f64 = 1e30;

/// The relative margin `ε` of the run tests (see the module docs).
const MARGIN: f64 = 1e-5;

/// The bounds of one run of faces (see the module docs).
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct FaceCone {
    /// The cone's unit axis `a`.
    axis: DVec3,
    /// `cos θ` and `sin θ` of its half-angle, `θ < π/2` (both rounded outwards).
    cos: f64,
    sin: f64,
    /// The ball holding the faces' first vertices.
    center: DVec3,
    radius: f64,
    /// How many faces of the run have a zero normal (never front-facing).
    pub(crate) zero: u32,
    /// Whether the bounds hold (otherwise the run is tested face by face).
    usable: bool,
    /// Where the run's vertices lie in [`FaceRuns::verts`] (each once): what a run wholly
    /// in front marks.
    verts: [u32; 2],
}

/// The cones of a mesh's runs and the vertices of the usable ones.
#[derive(Debug, Clone, Default, PartialEq)]
pub(crate) struct FaceRuns {
    cones: Vec<FaceCone>,
    verts: Vec<u32>,
}

impl FaceRuns {
    /// The cones, run by run.
    #[inline]
    pub(crate) fn cones(&self) -> &[FaceCone] {
        &self.cones
    }

    /// The vertices of the faces of the run of `cone`, each once, in increasing order
    /// (none for a run that is not usable).
    #[inline]
    pub(crate) fn verts(&self, cone: &FaceCone) -> &[u32] {
        &self.verts[cone.verts[0] as usize..cone.verts[1] as usize]
    }
}

/// Where a run of faces lies from the eye.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Side {
    /// Every face is a back face (none is front-facing).
    Back,
    /// Every face is front-facing.
    Front,
    /// Test each face.
    Mixed,
}

impl FaceCone {
    /// Where the run lies from the eye `eye` (a point, or the view direction when
    /// `ortho`), as [`crate::systems::back_faces`] gives it in model space.
    #[inline]
    pub(crate) fn side(&self, eye: DVec3, ortho: bool) -> Side {
        if !self.usable {
            return Side::Mixed;
        }
        // The view direction, or the vector from the eye to the ball, and how far the
        // faces' points may lie off it.
        let (w, r) = if ortho {
            (eye, 0.0)
        } else {
            (self.center - eye, self.radius)
        };
        let len = w.length();
        // cos α and sin α; NaN (a non-finite eye) fails every compare below.
        let ca = self.axis.dot(w) / len;
        let sa = (1.0 - ca * ca).max(0.0).sqrt();
        let need = r + MARGIN * (len + r);
        // cos(α + θ) with α < π/2 behind, cos(π − α + θ) with α > π/2 in front.
        let back = ca * self.cos - sa * self.sin;
        let front = -ca * self.cos - sa * self.sin;
        if ca > 0.0 && len * back > need {
            Side::Back
        } else if ca < 0.0 && self.zero == 0 && len * front > need {
            Side::Front
        } else {
            Side::Mixed
        }
    }
}

/// Whether an eye (a point or a direction) is one the run tests take: finite, within
/// [`MAX_COORDINATE`].
#[inline]
pub(crate) fn eye_in_range(eye: DVec3) -> bool {
    eye.is_finite() && eye.abs().max_element() <= MAX_COORDINATE
}

/// The cones of the runs of `RUN` faces of `triangles` (the last run may be shorter),
/// from their stored normals `normals` (unit or zero) and the positions, and the
/// vertices of each usable run.
pub(crate) fn face_runs(positions: &[Vec3], triangles: &[[u32; 3]], normals: &[Vec3]) -> FaceRuns {
    let mut verts = Vec::new();
    let cones = triangles
        .chunks(RUN)
        .zip(normals.chunks(RUN))
        .map(|(tris, normals)| {
            let mut c = cone(positions, tris, normals);
            // (The ranges are u32: past that many vertices the runs go face by face.)
            if c.usable && verts.len() + 3 * tris.len() <= u32::MAX as usize {
                let start = verts.len();
                verts.extend(tris.iter().flatten());
                verts[start..].sort_unstable();
                // Each vertex once: the sorted run deduplicated in place.
                let mut end = start;
                for k in start..verts.len() {
                    if end == start || verts[k] != verts[end - 1] {
                        verts[end] = verts[k];
                        end += 1;
                    }
                }
                verts.truncate(end);
                c.verts = [start as u32, end as u32];
            } else {
                c.usable = false;
            }
            c
        })
        .collect();
    FaceRuns { cones, verts }
}

/// The cone of one run.
fn cone(positions: &[Vec3], tris: &[[u32; 3]], normals: &[Vec3]) -> FaceCone {
    let unusable = |zero| FaceCone {
        axis: DVec3::ZERO,
        cos: 0.0,
        sin: 1.0,
        center: DVec3::ZERO,
        radius: 0.0,
        zero,
        usable: false,
        verts: [0; 2],
    };
    let zero = normals.iter().filter(|&&n| n == Vec3::ZERO).count() as u32;
    // The unit normals of the faces that have one, and the faces' first vertices (each
    // walked a few times: no allocation per run).
    let units = || {
        normals
            .iter()
            .filter(|&&n| n != Vec3::ZERO)
            .map(|n| n.as_dvec3().normalize_or_zero())
    };
    let p0 = || {
        tris.iter()
            .map(|t| positions.get(t[0] as usize).map_or(DVec3::NAN, |p| p.as_dvec3()))
    };
    let count = normals.len() - zero as usize;
    if count == 0 || units().any(|n| !n.is_finite() || n == DVec3::ZERO) {
        return unusable(zero);
    }
    let sum: DVec3 = units().sum();
    if sum.length() < 1e-6 * count as f64 {
        return unusable(zero);
    }
    let axis = sum.normalize();
    // The half-angle: the widest normal, rounded outwards (a little below its cosine).
    let cos = units().map(|n| n.dot(axis)).fold(1.0f64, f64::min) - 1e-12;
    if cos < 0.02 || !p0().all(|p| p.is_finite() && p.abs().max_element() <= MAX_COORDINATE) {
        return unusable(zero);
    }
    let sin = (1.0 - cos * cos).max(0.0).sqrt() + 1e-12;
    let (center, radius) = crate::mesh::bounding_ball(p0());
    FaceCone {
        axis,
        cos,
        sin,
        center,
        radius: radius * (1.0 + 1e-12) + f64::MIN_POSITIVE,
        zero,
        usable: true,
        verts: [0; 2],
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn run_of(normals: &[Vec3], points: &[Vec3]) -> FaceCone {
        let tris: Vec<[u32; 3]> = (0..points.len() as u32).map(|i| [i, i, i]).collect();
        cone(points, &tris, normals)
    }

    /// A flat patch facing +Z: behind an eye below it, in front of one above, mixed for
    /// an eye in its plane; orthographic views along ±Z the same.
    #[test]
    fn a_flat_patch_is_behind_or_in_front() {
        let points = [
            Vec3::new(0.0, 0.0, 0.0),
            Vec3::new(1.0, 0.0, 0.0),
            Vec3::new(0.0, 1.0, 0.0),
        ];
        let c = run_of(&[Vec3::Z; 3], &points);
        assert_eq!(c.side(DVec3::new(0.3, 0.3, 5.0), false), Side::Front);
        assert_eq!(c.side(DVec3::new(0.3, 0.3, -5.0), false), Side::Back);
        assert_eq!(c.side(DVec3::new(9.0, 0.0, 0.0), false), Side::Mixed);
        // Orthographic: front-facing when n·d < 0.
        assert_eq!(c.side(DVec3::new(0.0, 0.0, -1.0), true), Side::Front);
        assert_eq!(c.side(DVec3::new(0.0, 0.0, 1.0), true), Side::Back);
        assert_eq!(c.side(DVec3::new(1.0, 0.0, 0.0), true), Side::Mixed);
        assert_eq!(c.side(DVec3::NAN, true), Side::Mixed);
        assert_eq!(c.side(DVec3::new(0.0, 0.0, f64::INFINITY), false), Side::Mixed);
    }

    /// A run whose normals span more than a hemisphere, or with a zero normal, is never
    /// wholly in front; a zero normal still lets it be behind.
    #[test]
    fn wide_and_zero_normal_runs() {
        let points = [Vec3::ZERO; 2];
        let wide = run_of(&[Vec3::Z, -Vec3::Z], &points);
        assert_eq!(wide.side(DVec3::new(0.0, 0.0, 5.0), false), Side::Mixed);
        let with_zero = run_of(&[Vec3::Z, Vec3::ZERO], &points);
        assert_eq!(with_zero.zero, 1);
        assert_eq!(with_zero.side(DVec3::new(0.0, 0.0, 5.0), false), Side::Mixed);
        assert_eq!(with_zero.side(DVec3::new(0.0, 0.0, -5.0), false), Side::Back);
        let far = run_of(&[Vec3::Z], &[Vec3::splat(1e31)]);
        assert_eq!(far.side(DVec3::new(0.0, 0.0, -5.0), false), Side::Mixed);
    }
}
