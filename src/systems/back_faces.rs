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
//! 9f241b3). On one thread (or for a mesh of one chunk) the two passes are one
//! (`front_faces`): the list pushed in face order, the same list and counts (issue 16:
//! 60.0 → 36.5 instructions per input triangle on the 512x256 sphere at 640x480 under
//! callgrind, the frame 8.44 → 7.68 ms, the bunny 3.42 → 3.14 ms, one thread, medians
//! of 5 alternated `bench` runs of 200 frames).

use super::{classify, gather, FrameStats, Marks, RenderCache, CHUNK};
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
        if !parallel || tris.len() <= CHUNK {
            // One thread: one pass, the list pushed in face order (the same list and
            // counts as the two passes below).
            let (back, degenerate) =
                front_faces(tris, normals, positions, eye_pos, ortho, faces, marks, stamp);
            counts.triangles_back = back;
            counts.triangles_degenerate = degenerate;
            stats.add(&counts);
            prep.counts = counts;
            continue;
        }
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

/// The one-thread pass of [`run`]: the front faces of `tris` into `faces` (in order),
/// their vertices marked with `stamp`; returns the back faces and, among them, those
/// with a zero normal. The same test as the parallel passes.
#[allow(clippy::too_many_arguments)]
fn front_faces(
    tris: &[[u32; 3]],
    normals: &[Vec3],
    positions: &[Vec3],
    eye_pos: Vec3,
    ortho: bool,
    faces: &mut Vec<u32>,
    marks: &Marks,
    stamp: u32,
) -> (u64, u64) {
    faces.clear();
    // Room for every face: after the first frame, pushing never allocates.
    faces.reserve(tris.len());
    let mut degenerate = 0u64;
    for (f, (t, &n)) in tris.iter().zip(normals).enumerate() {
        let toward = if ortho {
            n.dot(eye_pos)
        } else {
            n.dot(positions[t[0] as usize] - eye_pos)
        };
        if toward < 0.0 {
            faces.push(f as u32);
            for &v in t {
                marks.set(v as usize, stamp);
            }
        } else {
            degenerate += u64::from(n == Vec3::ZERO);
        }
    }
    ((tris.len() - faces.len()) as u64, degenerate)
}
