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
//!
//! Runs of faces (issue 16, [`crate::face_cones`]): the faces are tested
//! [`RUN`](crate::face_cones::RUN) at a time by their run's normal cone and the ball of
//! their first vertices. A run wholly behind costs one test (none of its faces is read);
//! a run wholly in front is kept whole and marks its vertices from the run's list (each
//! vertex once, where face by face marked each about six times on a sphere); the rest go
//! face by face. The same face list, counts and marks (proptest below), so the same
//! images (`cmp` of 38 PNGs: every mode, the models, perspective, `--aa`, 1 and 2
//! threads). Callgrind on the 1024x512 sphere at 1920x1080, one thread: the back-face
//! system 40.3 → 15.6 M instructions (`stage_profile`, 3 frames), the frame 1061.6 →
//! 939.3 M (`bench`, 6 frames). It pays where consecutive faces are neighbours (the UV
//! spheres, grids, most generated meshes): the bunny's runs of 64 faces span a median
//! half-angle of 138°, so nearly all of them go face by face there.
//!
//! No branch on the side of a face (issue 16, AMD EPYC Zen 5 VM): the face-by-face loop
//! writes every face at the list's end and advances the end only past a front face, and
//! the front faces' vertices are marked afterwards, from the part of the list it wrote.
//! The loop had branched on each face's side, and the bunny's faces fall front and back
//! at random. `bench`, alternating rounds, new/old, the same images (`cmp` of 36 PNGs):
//! the bunny at 640x480, one thread 1.365 → 1.262 ms (0.923, 7 rounds), two threads
//! 0.766 → 0.727 ms (0.948, 5), in perspective (30°) one thread 0.902; the 512x256
//! sphere 0.990 (its runs are mostly decided whole); the seed at 1920x1080 1.006
//! (noise). Lost: each vertex's mark stored to a sink of the loop's own for a back face
//! (`std::hint::select_unpredictable` between the two targets): the compiler saw the
//! sink unread and made the selection a branch again (1.007 and 1.008).
//!
//! The face-by-face test 16 faces at a time where the CPU has AVX-512 (`zmm::front`:
//! the normals and first vertex indices of 16 faces by three loads and two
//! permutations each, the first vertices gathered, the same float operations, the
//! front faces' indices written by one compress-store). Zen 5 VM, one thread: `perf`
//! put the system at 6.4 and 7.3 % of the bunny's frame at 640x480 against 9.2 and 9.2
//! (two alternating runs); `stage_profile` on a bumpy million-face sphere at 1080p,
//! 5.96 → 4.60 ms (one run each); 5 alternating rounds, the bunny 0.972 of the time,
//! the bumpy mesh on two threads 0.981, the 512x256 sphere (its runs decided whole)
//! 1.000. The same face lists (the proptest below, with and without it) and images
//! (`cmp` of 36 + 22 + 9 PNGs).

use super::entities::for_each_entity;
use super::{FrameStats, Marks, RenderCache, CHUNK};
use crate::components::MeshRef;
use crate::face_cones::{eye_in_range, FaceRuns, Side, RUN};
use glam::Vec3;
use hecs::World;

// The parallel chunks are whole runs.
const _: () = assert!(CHUNK.is_multiple_of(RUN));

/// For every visible entity, collects the front-facing triangles into
/// `RenderCache::faces` and marks their vertices. A face is front-facing when its outward
/// model-space normal points towards the eye: `N·(p₀ − eye) < 0` for a perspective eye,
/// `N·d < 0` for an orthographic view direction `d` (the lecture's `N.z > 0` once in
/// view space). The test is invariant under the model transform, non-uniform scale and
/// mirroring included, because `(M⁻ᵀN)·(M v) = N·v`. Zero-area faces (zero normal) and
/// exactly edge-on faces are dropped. With `parallel`, the per-face tests are split
/// across the current rayon pool; the face list comes out in the same order.
pub fn run(world: &mut World, parallel: bool, stats: &mut FrameStats) {
    let counts = for_each_entity::<(&MeshRef, &mut RenderCache), _>(world, parallel, |(mesh, prep)| {
        if !prep.visible || prep.reuse {
            return FrameStats::default();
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
        let runs = eye_in_range(eye_pos.as_dvec3()).then(|| mesh.face_runs());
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
            runs,
            positions,
            eye_pos,
            ortho,
            marks,
            stamp,
            zmm: crate::raster::masked::avx512() && zmm_fits(positions.len(), tris.len()),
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
        prep.counts = counts;
        counts
    });
    stats.add(&counts);
}

/// What the back-face test of a face reads, and the vertex marks it sets.
struct FaceTest<'a> {
    tris: &'a [[u32; 3]],
    normals: &'a [Vec3],
    /// The runs' cones ([`crate::face_cones`]); none when the eye is out of their range.
    runs: Option<&'a FaceRuns>,
    positions: &'a [Vec3],
    eye_pos: Vec3,
    ortho: bool,
    marks: &'a Marks,
    stamp: u32,
    /// The CPU has AVX-512 F and VL and the mesh fits [`zmm_fits`]: faces tested 16 at
    /// a time ([`zmm::front`]).
    zmm: bool,
}

impl FaceTest<'_> {
    /// The front faces among `first..first + out.len()` (`first` a multiple of [`RUN`],
    /// the end one or the face count) written in order to the start of `out`, their
    /// vertices marked; returns how many there are and how many of the others have a
    /// zero normal. Run by run: a run wholly behind is skipped, a run wholly in front
    /// kept without its normals, the others tested face by face.
    #[inline(always)]
    fn scan(&self, first: usize, out: &mut [u32]) -> (usize, u64) {
        let end = first + out.len();
        let Some(runs) = self.runs else {
            return self.face_by_face(first, end, out, 0);
        };
        let (cones, eye) = (runs.cones(), self.eye_pos.as_dvec3());
        let (mut kept, mut degenerate) = (0, 0u64);
        // From `lo`: the runs to test face by face (joined into one loop), then the run
        // decided whole, if any.
        let mut lo = first;
        while lo < end {
            let mut hi = lo;
            let mut decided = None;
            while hi < end {
                let Some(c) = cones.get(hi / RUN) else {
                    hi = end;
                    break;
                };
                let side = c.side(eye, self.ortho);
                if side != Side::Mixed {
                    decided = Some((c, side));
                    break;
                }
                hi = (hi + RUN).min(end);
            }
            let (k, d) = self.face_by_face(lo, hi, out, kept);
            (kept, degenerate) = (k, degenerate + d);
            let Some((c, side)) = decided else {
                break;
            };
            let next = (hi + RUN).min(end);
            if side == Side::Back {
                degenerate += u64::from(c.zero);
            } else {
                for (o, f) in out[kept..kept + (next - hi)].iter_mut().zip(hi as u32..) {
                    *o = f;
                }
                kept += next - hi;
                for &v in runs.verts(c) {
                    self.marks.set(v as usize, self.stamp);
                }
            }
            lo = next;
        }
        (kept, degenerate)
    }

    /// The front faces among `lo..hi` tested one by one, written to `out` from `kept`
    /// on, as [`FaceTest::scan`] gives them; returns the new `kept` and the count of
    /// the others with a zero normal (the loop chosen by the kind of view outside it:
    /// 2.8 fewer instructions a face than one loop asking inside, callgrind, the bunny
    /// at 640x480, 97.07 → 95.90 M for 6 frames).
    #[inline(always)]
    fn face_by_face(&self, lo: usize, hi: usize, out: &mut [u32], kept: usize) -> (usize, u64) {
        if self.ortho {
            self.face_by_face_in::<true>(lo, hi, out, kept)
        } else {
            self.face_by_face_in::<false>(lo, hi, out, kept)
        }
    }

    /// [`FaceTest::face_by_face`] for an orthographic view (`ORTHO`) or a perspective
    /// one. Without a branch on the side of a face (the bunny's faces fall front and
    /// back at random): every face is written at `kept`, which only the front ones
    /// advance; their vertices are marked afterwards, from the list.
    #[inline(always)]
    fn face_by_face_in<const ORTHO: bool>(
        &self,
        lo: usize,
        hi: usize,
        out: &mut [u32],
        kept: usize,
    ) -> (usize, u64) {
        let (start, mut kept, mut degenerate) = (kept, kept, 0u64);
        let mut lo = lo;
        #[cfg(target_arch = "x86_64")]
        if self.zmm {
            // SAFETY: `zmm` says the CPU has AVX-512 F and VL and the mesh fits;
            // `lo..hi` is inside the face arrays.
            (lo, kept, degenerate) = unsafe { zmm::front::<ORTHO>(self, lo, hi, out, kept) };
        }
        for (f, (t, &n)) in (lo as u32..).zip(self.tris[lo..hi].iter().zip(&self.normals[lo..hi])) {
            let toward = if ORTHO {
                n.dot(self.eye_pos)
            } else {
                n.dot(self.positions[t[0] as usize] - self.eye_pos)
            };
            let front = toward < 0.0;
            out[kept] = f;
            kept += usize::from(front);
            degenerate += u64::from(!front & (n == Vec3::ZERO));
        }
        for &f in &out[start..kept] {
            for &v in &self.tris[f as usize] {
                self.marks.set(v as usize, self.stamp);
            }
        }
        (kept, degenerate)
    }

    /// The one-thread pass of [`run`]: the front faces into `faces` (in order), their
    /// vertices marked; returns how many back faces have a zero normal.
    fn front_faces(&self, faces: &mut Vec<u32>) -> u64 {
        // Room for every face (after the first frame, no allocation; the zeros written
        // are the faces that were not kept the frame before).
        faces.resize(self.tris.len(), 0);
        let (kept, degenerate) = self.scan(0, faces);
        faces.truncate(kept);
        degenerate
    }

    /// One chunk of the parallel pass: the front faces among `first..first +
    /// out.len()` into the start of `out` (in order), their vertices marked; returns
    /// how many there are and how many of the others have a zero normal.
    fn chunk(&self, first: usize, out: &mut [u32]) -> (usize, u64) {
        self.scan(first, out)
    }
}

/// Whether [`zmm::front`] can take a mesh of `vertices` positions and `faces` faces: its
/// vertex gathers take `3·v + 2`, and its face indices `f`, as signed 32-bit lanes.
fn zmm_fits(vertices: usize, faces: usize) -> bool {
    vertices <= i32::MAX as usize / 3 && faces <= i32::MAX as usize
}

/// The face-by-face test 16 faces at a time in AVX-512 registers: the same float
/// operations as [`FaceTest::face_by_face_in`] in the same order (glam's `dot` is
/// `(x·x′ + y·y′) + z·z′`, no FMA), so the same faces are front faces; the front faces'
/// indices are written in order by one compress-store per 16.
#[cfg(target_arch = "x86_64")]
mod zmm {
    use super::FaceTest;
    use std::arch::x86_64::*;

    /// Component `c` of the 16 items of three floats (or `u32`s) held by the registers
    /// `r` (from [`three`]): lane `l` holds float `3l + c`, by two two-source
    /// permutations.
    #[inline(always)]
    unsafe fn component(r: [__m512; 3], c: i32) -> __m512 {
        unsafe {
            let mut first = [0i32; 16];
            let mut second = [0i32; 16];
            for l in 0..16 {
                let e = 3 * l as i32 + c;
                // From the first two registers where `e < 32`, else from the third.
                first[l] = if e < 32 { e } else { 0 };
                second[l] = if e < 32 { l as i32 } else { 16 + e - 32 };
            }
            let a = _mm512_permutex2var_ps(r[0], _mm512_loadu_si512(first.as_ptr().cast()), r[1]);
            _mm512_permutex2var_ps(a, _mm512_loadu_si512(second.as_ptr().cast()), r[2])
        }
    }

    /// The three registers of the 48 floats from `p`.
    #[inline(always)]
    unsafe fn three(p: *const f32) -> [__m512; 3] {
        unsafe {
            [
                _mm512_loadu_ps(p),
                _mm512_loadu_ps(p.add(16)),
                _mm512_loadu_ps(p.add(32)),
            ]
        }
    }

    /// The front faces among `lo..hi`, 16 at a time, written to `out` from `kept` on;
    /// returns the first face not tested (the rest, fewer than 16, are the caller's),
    /// the new `kept` and the count of the back faces with a zero normal. A block with
    /// a vertex index outside the positions stops the loop: the caller's loop then
    /// panics on it as the scalar code does.
    ///
    /// # Safety
    ///
    /// AVX-512 F and VL; `lo..hi` inside `test.tris` and `test.normals`; the mesh
    /// fits [`super::zmm_fits`]. (The loop stops where `out` has no room for 16 more.)
    #[target_feature(enable = "avx2,avx512f,avx512vl")]
    pub(super) unsafe fn front<const ORTHO: bool>(
        test: &FaceTest<'_>,
        mut lo: usize,
        hi: usize,
        out: &mut [u32],
        mut kept: usize,
    ) -> (usize, usize, u64) {
        let mut degenerate = 0u64;
        let e = [
            _mm512_set1_ps(test.eye_pos.x),
            _mm512_set1_ps(test.eye_pos.y),
            _mm512_set1_ps(test.eye_pos.z),
        ];
        let zero = _mm512_setzero_ps();
        let lanes = _mm512_setr_epi32(0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 13, 14, 15);
        let vertices = _mm512_set1_epi32(test.positions.len() as i32);
        while lo + 16 <= hi && kept + 16 <= out.len() {
            // SAFETY: faces `lo..lo + 16` are inside the arrays (`lo + 16 ≤ hi`): 48
            // floats of normals from `lo`.
            let n = unsafe {
                let n = three(test.normals.as_ptr().add(lo).cast());
                [component(n, 0), component(n, 1), component(n, 2)]
            };
            let toward = if ORTHO {
                _mm512_add_ps(
                    _mm512_add_ps(_mm512_mul_ps(n[0], e[0]), _mm512_mul_ps(n[1], e[1])),
                    _mm512_mul_ps(n[2], e[2]),
                )
            } else {
                // SAFETY: as for the normals, 48 vertex indices from `lo`.
                let t0 =
                    unsafe { _mm512_castps_si512(component(three(test.tris.as_ptr().add(lo).cast()), 0)) };
                // Unsigned `t₀ < vertices`: else the scalar loop takes the block.
                if _mm512_cmplt_epu32_mask(t0, vertices) != 0xffff {
                    break;
                }
                let at = _mm512_add_epi32(_mm512_add_epi32(t0, t0), t0);
                let base: *const f32 = test.positions.as_ptr().cast();
                // SAFETY: `3·t₀ + c` (`c < 3`) is inside the positions (`t₀ <
                // vertices`), and fits in an i32 (`zmm_fits`).
                let p = unsafe {
                    [
                        _mm512_i32gather_ps::<4>(at, base),
                        _mm512_i32gather_ps::<4>(at, base.add(1)),
                        _mm512_i32gather_ps::<4>(at, base.add(2)),
                    ]
                };
                let d = [
                    _mm512_sub_ps(p[0], e[0]),
                    _mm512_sub_ps(p[1], e[1]),
                    _mm512_sub_ps(p[2], e[2]),
                ];
                _mm512_add_ps(
                    _mm512_add_ps(_mm512_mul_ps(n[0], d[0]), _mm512_mul_ps(n[1], d[1])),
                    _mm512_mul_ps(n[2], d[2]),
                )
            };
            let front = _mm512_cmp_ps_mask::<_CMP_LT_OQ>(toward, zero);
            let flat = _mm512_cmp_ps_mask::<_CMP_EQ_OQ>(n[0], zero)
                & _mm512_cmp_ps_mask::<_CMP_EQ_OQ>(n[1], zero)
                & _mm512_cmp_ps_mask::<_CMP_EQ_OQ>(n[2], zero);
            degenerate += u64::from((!front & flat).count_ones());
            let ids = _mm512_add_epi32(_mm512_set1_epi32(lo as i32), lanes);
            // SAFETY: `kept + 16 ≤ out.len()`.
            unsafe { _mm512_mask_compressstoreu_epi32(out.as_mut_ptr().add(kept).cast(), front, ids) };
            kept += front.count_ones() as usize;
            lo += 16;
        }
        (lo, kept, degenerate)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::mesh::Mesh;
    use proptest::prelude::*;

    /// The front faces, the back faces with a zero normal and the marked vertices of
    /// `mesh` seen from `eye` (a point, or with `ortho` a view direction), with the runs'
    /// cones or face by face, in one pass or in chunks of `chunk` faces, with the
    /// 16-lane test where `zmm` asks for it and the CPU has it.
    fn cull(
        mesh: &Mesh,
        eye: Vec3,
        ortho: bool,
        cones: bool,
        chunk: Option<usize>,
        zmm: bool,
    ) -> (Vec<u32>, u64, Vec<u32>) {
        let mut marks = Marks::default();
        marks.reset(mesh.positions().len());
        let test = FaceTest {
            tris: mesh.triangles(),
            normals: mesh.face_normals(),
            runs: cones.then(|| mesh.face_runs()),
            positions: mesh.positions(),
            eye_pos: eye,
            ortho,
            marks: &marks,
            stamp: 1,
            zmm: zmm && crate::raster::masked::avx512(),
        };
        let mut faces = Vec::new();
        let degenerate = match chunk {
            None => test.front_faces(&mut faces),
            Some(size) => {
                let mut degenerate = 0;
                let mut out = vec![0; size];
                for first in (0..mesh.triangles().len()).step_by(size) {
                    let len = size.min(mesh.triangles().len() - first);
                    let (k, d) = test.chunk(first, &mut out[..len]);
                    faces.extend_from_slice(&out[..k]);
                    degenerate += d;
                }
                degenerate
            }
        };
        (faces, degenerate, marks.view().to_vec())
    }

    /// A UV sphere with its vertices moved by `bumps` (a bumpy, non-convex surface whose
    /// face order is still coherent) and `flat` faces made degenerate.
    fn bumpy(slices: u32, stacks: u32, bumps: f32, flat: usize) -> Mesh {
        let sphere = Mesh::uv_sphere(slices, stacks).unwrap();
        let positions: Vec<Vec3> = sphere
            .positions()
            .iter()
            .enumerate()
            .map(|(i, p)| *p * (1.0 + bumps * ((i as f32 * 0.7).sin())))
            .collect();
        let mut tris = sphere.triangles().to_vec();
        let step = tris.len() / flat.max(1) + 1;
        for t in tris.iter_mut().step_by(step).take(flat) {
            t[2] = t[1];
        }
        Mesh::with_computed_normals(positions, tris).unwrap()
    }

    /// On a sphere seen from outside, most runs are decided whole: the cones do work (a
    /// 256x128 sphere from 5 radii away: 756 of its 1016 runs).
    #[test]
    fn most_runs_of_a_sphere_are_decided_whole() {
        let sphere = Mesh::uv_sphere(256, 128).unwrap();
        let runs = sphere.face_runs();
        for (eye, ortho) in [
            (Vec3::new(0.0, 0.0, 5.0), false),
            (Vec3::new(0.3, -0.2, -1.0), true),
        ] {
            let decided = runs
                .cones()
                .iter()
                .filter(|c| c.side(eye.as_dvec3(), ortho) != Side::Mixed)
                .count();
            assert!(
                decided * 2 > runs.cones().len(),
                "{decided} of {}",
                runs.cones().len()
            );
        }
    }

    /// The definition, face by face and with nothing shared with the system's loops:
    /// the faces with `N·(p₀ − eye) < 0` (or `N·d < 0`), the back faces with a zero
    /// normal, and the marks (1 on every vertex of a front face, 0 elsewhere).
    fn by_definition(mesh: &Mesh, eye: Vec3, ortho: bool) -> (Vec<u32>, u64, Vec<u32>) {
        let (mut faces, mut degenerate) = (Vec::new(), 0);
        let mut marks = vec![0; mesh.positions().len()];
        for (f, (t, &n)) in mesh.triangles().iter().zip(mesh.face_normals()).enumerate() {
            let p0 = mesh.positions()[t[0] as usize];
            let toward = if ortho { n.dot(eye) } else { n.dot(p0 - eye) };
            if toward < 0.0 {
                faces.push(f as u32);
                for &v in t {
                    marks[v as usize] = 1;
                }
            } else if n == Vec3::ZERO {
                degenerate += 1;
            }
        }
        (faces, degenerate, marks)
    }

    /// `mesh` with its faces in a scattered order (face `i` goes to `i·k mod n`, `k`
    /// coprime to `n`), as a scanned model's come, so that front and back alternate.
    fn scattered(mesh: &Mesh) -> Mesh {
        let tris = mesh.triangles();
        let n = tris.len();
        let k = (n / 2 + 1..).find(|k| gcd(*k, n) == 1).unwrap();
        let mut out = vec![[0; 3]; n];
        for (i, t) in tris.iter().enumerate() {
            out[i * k % n] = *t;
        }
        Mesh::with_computed_normals(mesh.positions().to_vec(), out).unwrap()
    }

    fn gcd(a: usize, b: usize) -> usize {
        if b == 0 {
            a
        } else {
            gcd(b, a % b)
        }
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(64))]

        /// The system's pass (with the runs' cones or face by face, in one pass or in
        /// chunks) gives the definition's face list, counts and marks, from any eye
        /// (near, far, grazing, orthographic), on smooth, bumpy and partly degenerate
        /// surfaces whose faces come in coherent or scattered order.
        #[test]
        fn the_pass_gives_the_definition(
            slices in 3u32..80,
            stacks in 2u32..40,
            bumps in prop_oneof![Just(0.0f32), 0.0f32..0.2],
            flat in 0usize..5,
            scatter in any::<bool>(),
            dir in (-1.0f32..1.0, -1.0f32..1.0, -1.0f32..1.0),
            dist in prop_oneof![1.0001f32..1.1, 1.1f32..10.0, 10.0f32..1e6],
            ortho in any::<bool>(),
            cones in any::<bool>(),
            chunk in prop_oneof![Just(None), Just(Some(RUN)), Just(Some(4 * RUN))],
            zmm in any::<bool>(),
        ) {
            let mesh = bumpy(slices, stacks, bumps, flat);
            let mesh = if scatter { scattered(&mesh) } else { mesh };
            let d = Vec3::new(dir.0, dir.1, dir.2);
            prop_assume!(d.length() > 1e-3);
            let eye = if ortho { d } else { d.normalize() * dist * (1.0 + bumps) };
            prop_assert_eq!(cull(&mesh, eye, ortho, cones, chunk, zmm), by_definition(&mesh, eye, ortho));
        }
    }

    /// Eyes at the edges of the runs' range: on a face's plane, at a vertex, far beyond
    /// `MAX_COORDINATE`, non-finite: the same result as face by face.
    #[test]
    fn runs_at_the_extremes_give_the_face_by_face_result() {
        let mesh = bumpy(64, 32, 0.05, 3);
        let p = mesh.positions()[mesh.triangles()[100][0] as usize];
        let n = mesh.face_normals()[100];
        for (eye, ortho) in [
            (p, false),
            (p + n.any_orthonormal_vector() * 3.0, false),
            (Vec3::splat(1e35), false),
            (Vec3::new(0.0, 0.0, f32::MAX), false),
            (Vec3::NAN, false),
            (Vec3::new(f32::INFINITY, 0.0, 0.0), true),
            (Vec3::new(1e-30, 0.0, 0.0), true),
            (n.any_orthonormal_vector(), true),
        ] {
            assert_eq!(
                cull(&mesh, eye, ortho, true, None, true),
                cull(&mesh, eye, ortho, false, None, true),
                "{eye} {ortho}"
            );
        }
    }
}
