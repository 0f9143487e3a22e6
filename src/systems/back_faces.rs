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
//! 9f241b3). Issue 16 made it one pass: on one thread (or for a mesh of one chunk) the
//! front faces are pushed in face order (`FaceTest::front_faces`); with threads each
//! chunk writes its own front faces into its part of a scratch list
//! (`FaceTest::chunk`), and the parts are joined in chunk order: the same list and
//! counts as the one-thread pass, so the same image at every thread count. The two
//! passes cost 60.0 instructions per input triangle (512x256 sphere at 640x480,
//! callgrind), the one pass 36.5; one thread, the frame went 8.44 → 7.68 ms and the
//! bunny 3.42 → 3.14 ms (medians of 5 alternated `bench` runs of 200 frames); two
//! threads, at 1920x1080, the bunny 5.38 → 5.14 ms and the 1024x512 sphere 42.5 → 40.5
//! ms (medians of 9 alternated runs; the machine's second core was mostly busy).
//! Tried and dropped (AMD EPYC Zen 4 VM, one thread, alternated rounds, the same face
//! lists): the test eight faces at a time in AVX2 lanes (normals by 16-byte loads, the
//! front faces' bits walked by `trailing_zeros`): 2 % fewer instructions on the 512x256
//! sphere at 640x480 (callgrind, 229.2 → 224.4 M for 3 frames), but 1.033 and 1.068 the
//! time there (15 and 25 rounds), whose face order gives long, well-predicted runs of
//! front and back faces, against 0.969 on the bunny.

use super::{FrameStats, Marks, RenderCache, CHUNK};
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
            front_scratch,
            marks,
            kept_per_chunk,
            ..
        } = prep;
        let test = FaceTest {
            tris,
            normals,
            positions,
            eye_pos,
            ortho,
            marks,
            stamp,
        };
        let degenerate = if !parallel || tris.len() <= CHUNK {
            // One thread: one pass, the list pushed in face order.
            test.front_faces(faces)
        } else {
            // Each chunk of faces writes its front faces into its own part of the
            // scratch, in order, in parallel; the parts are then joined in chunk order,
            // so the list is the one-thread list.
            use rayon::prelude::*;
            front_scratch.resize(tris.len(), 0);
            kept_per_chunk.clear();
            kept_per_chunk.resize(tris.len().div_ceil(CHUNK), 0);
            let degenerate = front_scratch
                .par_chunks_mut(CHUNK)
                .zip(kept_per_chunk.par_iter_mut())
                .enumerate()
                .map(|(c, (out, kept))| {
                    let (k, degenerate) = test.chunk(c * CHUNK, out);
                    *kept = k as u32;
                    degenerate
                })
                .sum();
            faces.clear();
            faces.reserve(tris.len());
            for (part, &k) in front_scratch.chunks(CHUNK).zip(kept_per_chunk.iter()) {
                faces.extend_from_slice(&part[..k as usize]);
            }
            degenerate
        };
        counts.triangles_back = (tris.len() - faces.len()) as u64;
        counts.triangles_degenerate = degenerate;
        stats.add(&counts);
        prep.counts = counts;
    }
}

/// What the back-face test of a face reads, and the vertex marks it sets.
struct FaceTest<'a> {
    tris: &'a [[u32; 3]],
    normals: &'a [Vec3],
    positions: &'a [Vec3],
    eye_pos: Vec3,
    ortho: bool,
    marks: &'a Marks,
    stamp: u32,
}

impl FaceTest<'_> {
    /// Whether the face with vertices `t` and normal `n` is front-facing.
    #[inline(always)]
    fn front(&self, t: &[u32; 3], n: Vec3) -> bool {
        let toward = if self.ortho {
            n.dot(self.eye_pos)
        } else {
            n.dot(self.positions[t[0] as usize] - self.eye_pos)
        };
        toward < 0.0
    }

    /// Marks the vertices of `t`.
    #[inline(always)]
    fn mark(&self, t: &[u32; 3]) {
        for &v in t {
            self.marks.set(v as usize, self.stamp);
        }
    }

    /// The one-thread pass of [`run`]: the front faces into `faces` (in order), their
    /// vertices marked; returns how many back faces have a zero normal.
    fn front_faces(&self, faces: &mut Vec<u32>) -> u64 {
        faces.clear();
        // Room for every face: after the first frame, pushing never allocates.
        faces.reserve(self.tris.len());
        let mut degenerate = 0u64;
        for (f, (t, &n)) in self.tris.iter().zip(self.normals).enumerate() {
            if self.front(t, n) {
                faces.push(f as u32);
                self.mark(t);
            } else {
                degenerate += u64::from(n == Vec3::ZERO);
            }
        }
        degenerate
    }

    /// One chunk of the parallel pass: the front faces among `first..first +
    /// out.len()` into the start of `out` (in order), their vertices marked; returns
    /// how many there are and how many of the others have a zero normal.
    fn chunk(&self, first: usize, out: &mut [u32]) -> (usize, u64) {
        let end = first + out.len();
        let (mut kept, mut degenerate) = (0, 0u64);
        for (f, (t, &n)) in self.tris[first..end]
            .iter()
            .zip(&self.normals[first..end])
            .enumerate()
        {
            if self.front(t, n) {
                out[kept] = (first + f) as u32;
                kept += 1;
                self.mark(t);
            } else {
                degenerate += u64::from(n == Vec3::ZERO);
            }
        }
        (kept, degenerate)
    }
}
