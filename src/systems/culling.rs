//! The culling system: back faces per triangle.

use super::{FrameStats, Prepared};
use crate::components::MeshRef;
use glam::Vec3;
use hecs::World;

/// For every visible entity, collects the front-facing triangles into
/// [`Prepared::faces`] and marks their vertices. A face is front-facing when its outward
/// model-space normal points towards the eye: `N·(p₀ − eye) < 0` for a perspective eye,
/// `N·d < 0` for an orthographic view direction `d` (the lecture's `N.z > 0` once in
/// view space). The test is invariant under the model transform, non-uniform scale and
/// mirroring included, because `(M⁻ᵀN)·(M v) = N·v`. Zero-area faces (zero normal) and
/// exactly edge-on faces are dropped.
pub fn run(world: &mut World, stats: &mut FrameStats) {
    for (mesh, prep) in world.query_mut::<(&MeshRef, &mut Prepared)>() {
        if !prep.visible || prep.reuse {
            continue;
        }
        let mesh = &mesh.0;
        let mut counts = FrameStats::default();
        let n_verts = mesh.positions().len();
        if prep.marks.len() != n_verts {
            prep.marks.clear();
            prep.marks.resize(n_verts, 0);
            prep.stamp = 0;
        }
        prep.stamp = prep.stamp.wrapping_add(1);
        if prep.stamp == 0 {
            prep.marks.fill(0);
            prep.stamp = 1;
        }
        let stamp = prep.stamp;
        prep.faces.clear();
        let eye = prep.eye_model;
        let eye_pos = eye.truncate();
        let positions = mesh.positions();
        let ortho = eye.w == 0.0;
        for (f, (tri, n)) in mesh.triangles().iter().zip(mesh.face_normals()).enumerate() {
            let toward = if ortho {
                n.dot(eye_pos)
            } else {
                n.dot(positions[tri[0] as usize] - eye_pos)
            };
            if toward < 0.0 {
                prep.faces.push(f as u32);
                for &v in tri {
                    prep.marks[v as usize] = stamp;
                }
            } else {
                counts.triangles_back += 1;
                if *n == Vec3::ZERO {
                    counts.triangles_degenerate += 1;
                }
            }
        }
        stats.add(&counts);
        prep.counts = counts;
    }
}
