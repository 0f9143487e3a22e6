//! The culling system: back faces per triangle.

use super::{for_each_indexed, FrameStats, Prepared};
use crate::components::MeshRef;
use glam::Vec3;
use hecs::World;

/// For every visible entity, collects the front-facing triangles into
/// [`Prepared::faces`] and marks their vertices. A face is front-facing when its outward
/// model-space normal points towards the eye: `N·(p₀ − eye) < 0` for a perspective eye,
/// `N·d < 0` for an orthographic view direction `d` (the lecture's `N.z > 0` once in
/// view space). The test is invariant under the model transform, non-uniform scale and
/// mirroring included, because `(M⁻ᵀN)·(M v) = N·v`. Zero-area faces (zero normal) and
/// exactly edge-on faces are dropped. With `parallel`, the per-face tests are split
/// across the current rayon pool; the face list comes out in the same order.
pub fn run(world: &mut World, parallel: bool, stats: &mut FrameStats) {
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
        let eye = prep.eye_model;
        let eye_pos = eye.truncate();
        let positions = mesh.positions();
        let ortho = eye.w == 0.0;
        let (tris, normals) = (mesh.triangles(), mesh.face_normals());
        let Prepared {
            faces,
            face_front,
            marks,
            ..
        } = prep;
        // The test per face is independent: in parallel into one byte per face, then the
        // list and the vertex marks are built in face order on one thread.
        face_front.resize(tris.len(), 0);
        for_each_indexed(parallel, face_front, |f, front| {
            let n = normals[f];
            let toward = if ortho {
                n.dot(eye_pos)
            } else {
                n.dot(positions[tris[f][0] as usize] - eye_pos)
            };
            *front = u8::from(toward < 0.0);
        });
        faces.clear();
        for (f, (&front, tri)) in face_front.iter().zip(tris).enumerate() {
            if front != 0 {
                faces.push(f as u32);
                for &v in tri {
                    marks[v as usize] = stamp;
                }
            } else {
                counts.triangles_back += 1;
                if normals[f] == Vec3::ZERO {
                    counts.triangles_degenerate += 1;
                }
            }
        }
        stats.add(&counts);
        prep.counts = counts;
    }
}
