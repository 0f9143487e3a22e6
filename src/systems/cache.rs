//! The per-entity working set that the systems keep between frames ([`RenderCache`]),
//! the key that says when its results can be reused ([`EntityKey`]), and the vertex
//! marks that the back-face culling sets from several threads ([`Marks`]).
//!
//! Design: one component per drawable entity, attached by the renderer on first sight,
//! so that steady-state frames allocate nothing (a counting-allocator test, a9c4f99) and
//! an entity whose matrices, mesh, mode, material and lights did not change is not
//! re-transformed or re-shaded (b12a21f).

use super::FrameStats;
use glam::{Mat3, Mat4, Vec3, Vec4};
use std::sync::atomic::{AtomicU32, Ordering::Relaxed};

/// The flag on an entry of `RenderCache::faces` that says the triangle must be clipped;
/// the entry's [`FACE_INDEX`] bits are the triangle's index.
pub const CUT: u32 = 1 << 31;

/// The flag on an entry of `RenderCache::faces` that says the triangle may join a batch
/// of tiny triangles ([`crate::raster::tiny::fits`] of its rows and screen x, never
/// with [`CUT`]): set by the view-volume system, which has both at hand, so that the
/// fill's loop over the faces does not read three vertices a face to decide it.
pub const TINY: u32 = 1 << 30;

/// The bits of an entry of `RenderCache::faces` that are the triangle's index (a mesh
/// has fewer than 2³⁰ triangles: [`crate::mesh::MAX_TRIANGLES`]).
pub const FACE_INDEX: u32 = !(CUT | TINY);

/// Vertex marks that threads may set at once: `marks.view()[v] == stamp` when vertex `v`
/// belongs to a front face this frame. Relaxed atomics (plain loads and stores on
/// x86-64), because the faces around one vertex may be handled by different threads.
#[derive(Debug, Default)]
pub struct Marks(Vec<AtomicU32>);

impl Clone for Marks {
    fn clone(&self) -> Self {
        Marks(self.0.iter().map(|m| AtomicU32::new(m.load(Relaxed))).collect())
    }
}

impl Marks {
    /// The number of vertices.
    pub fn len(&self) -> usize {
        self.0.len()
    }

    /// Whether there are no vertices.
    pub fn is_empty(&self) -> bool {
        self.0.is_empty()
    }

    /// `n` vertices, all unmarked (0).
    pub fn reset(&mut self, n: usize) {
        self.0.clear();
        self.0.resize_with(n, || AtomicU32::new(0));
    }

    /// Every vertex back to 0.
    pub fn clear_all(&mut self) {
        for m in &mut self.0 {
            *m.get_mut() = 0;
        }
    }

    /// The marks as plain integers, for the readers after the back-face culling: the
    /// exclusive borrow guarantees that no thread is setting them meanwhile.
    #[inline]
    pub fn view(&mut self) -> &[u32] {
        let len = self.0.len();
        // SAFETY: `AtomicU32` has the size, alignment and bit validity of `u32`, and
        // `&mut self` excludes every concurrent access for the returned borrow.
        unsafe { std::slice::from_raw_parts(self.0.as_ptr().cast::<u32>(), len) }
    }

    /// Marks vertex `v` with `stamp` (from any thread).
    #[inline(always)]
    pub fn set(&self, v: usize, stamp: u32) {
        self.0[v].store(stamp, Relaxed);
    }
}

/// The renderer's working set for one drawable entity: what the systems computed for it
/// this frame (its matrices, front faces, transformed and shaded vertices, face row
/// ranges), kept so that the next frame reuses the allocations, and the results when
/// nothing changed.
///
/// [`Renderer::render`](crate::Renderer::render) attaches one to every entity that has a
/// [`MeshRef`](crate::MeshRef) and a [`Transform`](crate::Transform) the first time it
/// sees it; this is the only component the renderer adds to a world. It is opaque: its
/// contents are the renderer's. Removing it (or despawning the entity) frees its memory;
/// the next frame rebuilds it.
#[derive(Debug, Clone, Default)]
pub struct RenderCache {
    /// Inside the view this frame (and with finite matrices).
    pub(crate) visible: bool,
    /// `clip_from_model`.
    pub(crate) clip_from_model: Mat4,
    /// `view_from_model`.
    pub(crate) view_from_model: Mat4,
    /// The normal matrix: inverse transpose of the upper 3×3 of `view_from_model`.
    pub(crate) normal_from_model: Mat3,
    /// Model-space eye position (perspective) or view direction (orthographic, `w = 0`).
    pub(crate) eye_model: Vec4,
    /// Front-facing triangle indices; the view-volume system sets [`CUT`] on those that
    /// cross the view volume's boundary and must be clipped, and [`TINY`] on those that
    /// may join a batch of tiny triangles ([`FACE_INDEX`] masks both off).
    pub(crate) faces: Vec<u32>,
    /// Per-vertex clip outcodes (valid where marked), see [`crate::raster::outcode`].
    pub(crate) outcodes: Vec<u8>,
    /// Scratch of the back-face culling with threads: each chunk's front faces.
    pub(crate) front_scratch: Vec<u32>,
    /// Scratch of the view-volume system: one class and row range per front face.
    pub(crate) face_class: Vec<super::view_volume::FaceClass>,
    /// Scratch of the back-face culling and view-volume compaction: items kept per chunk.
    pub(crate) kept_per_chunk: Vec<u32>,
    /// Scratch of the view-volume system: the next face list.
    pub(crate) faces_next: Vec<u32>,
    /// The rows `[first, end)` each entry of `faces` can touch (all rows for a cut
    /// face), so that a band skips the faces outside it without reading their vertices.
    pub(crate) face_rows: Vec<[u32; 2]>,
    /// `marks.view()[v] == stamp` when vertex `v` belongs to a front face.
    pub(crate) marks: Marks,
    /// The current frame's mark.
    pub(crate) stamp: u32,
    /// Clip-space vertex positions (valid where marked).
    pub(crate) clip: Vec<Vec4>,
    /// Screen `[x, y, z, 1/w]` of the marked vertices inside the view volume (outcode
    /// 0), computed once per vertex for every face that uses it (valid there only).
    pub(crate) screen: Vec<[f32; 4]>,
    /// View-space unit vertex normals (Phong; valid where marked).
    pub(crate) normal_view: Vec<Vec3>,
    /// View-space vertex positions (when shading needs them; valid where marked).
    pub(crate) pos_view: Vec<Vec3>,
    /// Vertex colours, unclamped (Gouraud; valid where marked).
    pub(crate) vertex_color: Vec<[f32; 3]>,
    /// Packed face colours, parallel to `faces` (flat).
    pub(crate) face_color: Vec<u32>,
    /// Textured entities only (`shading_textured`): per marked vertex (Gouraud) the
    /// lighting split as `[M, S]`, the part the texel multiplies and the specular added.
    pub(crate) vertex_parts: Vec<[f32; 6]>,
    /// Textured entities only: `[M, S]` per entry of `faces` (flat).
    pub(crate) face_parts: Vec<[f32; 6]>,
    /// What the working set was computed for; when this frame's is the same, the
    /// back-face culling, normal transformation, view-volume and shading systems keep
    /// last frame's results.
    pub(crate) key: Option<EntityKey>,
    /// Set by the transform system when `key` matched: nothing to recompute.
    pub(crate) reuse: bool,
    /// This entity's share of the back-face and view-volume counts, re-added when reused.
    pub(crate) counts: FrameStats,
    /// Anti-aliasing without a depth test ([`super::silhouette`]): the face across each
    /// edge of every triangle, for the mesh `adjacency_of` (its id).
    pub(crate) adjacency: Vec<[u32; 3]>,
    /// The mesh `adjacency` was computed for.
    pub(crate) adjacency_of: Option<u64>,
    /// Scratch of the silhouette system: 1 for each triangle drawn this frame.
    pub(crate) drawn: Vec<u8>,
    /// The silhouette's screen edges `[x0, y0, x1, y1]` this frame.
    pub(crate) silhouette: Vec<[f32; 4]>,
    /// Whether `silhouette` is exact (no drawn face is clipped).
    pub(crate) silhouette_exact: bool,
}

/// Everything the per-entity results depend on: the matrices (which include the camera
/// and the image size), the mesh, the mode, the material and the lights.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct EntityKey {
    /// `clip_from_model`.
    pub clip_from_model: Mat4,
    /// `view_from_model`.
    pub view_from_model: Mat4,
    /// The mesh's [`crate::mesh::Mesh::id`].
    pub mesh: u64,
    /// The shading mode.
    pub mode: crate::components::ShadingMode,
    /// The material.
    pub material: crate::components::Material,
    /// [`FrameContext::rig_generation`](super::FrameContext::rig_generation).
    pub rig_generation: u64,
    /// The image size.
    pub size: (u32, u32),
    /// The samples per pixel (the faces kept depend on it).
    pub samples: crate::Samples,
}
