//! The back-face culling system: per triangle, in model space, before any vertex is
//! transformed; it collects the front faces and marks their vertices, so that the
//! normal transformation and the shading touch only those.
//!
//! Design: culling comes before the per-vertex normal transformation (rather than after
//! it, as the lecture orders them) so that the back-facing half of a mesh costs nothing
//! per vertex; the result is the same because the test needs only the model-space face
//! normal and the eye (the transform system gives the eye in model space). The test per
//! face is independent, so it runs in parallel chunks into one byte per face, and a
//! stable compaction (parallel too) builds the face list in face order (5dc45c9,
//! 9f241b3).

use super::{classify, gather, FrameStats, RenderCache};
use crate::components::MeshRef;
use glam::Vec3;
use hecs::World;

/// For every visible entity, collects the front-facing triangles into
/// `RenderCache::faces` and marks their vertices. A face is front-facing when its outward
/// model-space normal points towards the eye: `N·(p₀ − eye) < 0` for a perspective eye,
/// `N·d < 0` for an orthographic view direction `d` (the lecture's `N.z > 0` once in
/// view space). The test is invariant under the model transform, non-uniform scale and
/// mirroring included, because `(M⁻ᵀN)·(M v) = N·v`. Zero-area faces (zero normal) and
/// exactly edge-on faces are dropped. With `parallel`, the per-face tests are split
/// across the current rayon pool; the face list comes out in the same order.
pub fn run(world: &mut World, parallel: bool, stats: &mut FrameStats) {
    for (mesh, prep) in world.query_mut::<(&MeshRef, &mut RenderCache)>() {
        if !prep.visible || prep.reuse {
            continue;
        }
        let mesh = &mesh.0;
        let mut counts = FrameStats::default();
        let n_verts = mesh.positions().len();
        if prep.marks.len() != n_verts {
            prep.marks.reset(n_verts);
            prep.stamp = 0;
        }
        prep.stamp = prep.stamp.wrapping_add(1);
        if prep.stamp == 0 {
            prep.marks.clear_all();
            prep.stamp = 1;
        }
        let stamp = prep.stamp;
        let eye = prep.eye_model;
        let eye_pos = eye.truncate();
        let positions = mesh.positions();
        let ortho = eye.w == 0.0;
        let (tris, normals) = (mesh.triangles(), mesh.face_normals());
        let RenderCache {
            faces,
            face_front,
            marks,
            kept_per_chunk,
            no_output,
            ..
        } = prep;
        // The test per face is independent: in parallel into one byte per face, then a
        // stable compaction (parallel too) builds the list and marks the vertices.
        // Classes: 1 front, 2 back with a zero normal (degenerate), 0 other back faces.
        face_front.resize(tris.len(), 0);
        let hist = classify(parallel, face_front, kept_per_chunk, |f, front| {
            let n = normals[f];
            let toward = if ortho {
                n.dot(eye_pos)
            } else {
                n.dot(positions[tris[f][0] as usize] - eye_pos)
            };
            *front = u8::from(toward < 0.0);
            match (*front, n == Vec3::ZERO) {
                (1, _) => (1, true),
                (_, true) => (2, false),
                _ => (0, false),
            }
        });
        let (face_front, marks) = (&*face_front, &*marks);
        gather(parallel, tris.len(), kept_per_chunk, faces, no_output, |f| {
            (face_front[f] != 0).then(|| {
                for &v in &tris[f] {
                    marks.set(v as usize, stamp);
                }
                (f as u32, ())
            })
        });
        counts.triangles_back = hist[0] + hist[2];
        counts.triangles_degenerate = hist[2];
        stats.add(&counts);
        prep.counts = counts;
    }
}
