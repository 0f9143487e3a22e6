//! The systems: plain functions over the [`hecs::World`], run once per frame in this
//! order by [`crate::render::Renderer`]:
//!
//! 1. [`rotation`]: `rotation ← rotation · R(axis, rate·dt)` for every [`Spin`](crate::components::Spin);
//! 2. [`transform`]: per entity, `clip_from_model`, `view_from_model` and the normal
//!    matrix (inverse transpose), composed in f64; whole entities outside the view are
//!    marked invisible here, before any per-vertex work;
//! 3. [`culling`]: back faces per triangle, tested in model space against the eye
//!    (`N_face · (p − eye) < 0` is front), and the vertices of the front faces marked;
//! 4. [`vertices`]: the normal transformation: clip-space positions, and view-space
//!    normals (and positions, when lighting needs them) for the marked vertices only;
//! 5. [`clipping`]: front faces against the view volume: those wholly outside, or of
//!    zero area on screen, are dropped and counted;
//! 6. [`shading`]: the Phong evaluation per front face (flat) or per marked vertex
//!    (Gouraud); Phong mode defers it to the fill, per pixel;
//! 7. [`fill`]: clipping, set-up and the scanline fill, in bands of rows that threads
//!    own.
//!
//! Culling comes before the per-vertex normal transformation (rather than after it,
//! as the lecture orders them) so that back-facing halves of meshes cost nothing per
//! vertex; the result is the same because the back-face test needs only the model-space
//! face normal and the eye.
//!
//! The systems keep their per-entity results in a [`Prepared`] component that the
//! renderer adds on first sight and reuses, so steady-state frames do not allocate.

pub mod clipping;
pub mod culling;
pub mod fill;
pub mod rotation;
pub mod shading;
pub mod transform;
pub mod vertices;

use crate::optics::LightRig;
use glam::{DMat4, Mat3, Mat4, Vec3, Vec4};

/// The flag on an entry of [`Prepared::faces`] that says the triangle must be clipped;
/// the rest of the entry is the triangle's index.
pub const CUT: u32 = 1 << 31;

/// Per-frame state shared by the systems: camera matrices, the light rig in view space
/// and the image size.
#[derive(Debug, Clone)]
pub struct FrameContext {
    /// Image width in pixels.
    pub width: u32,
    /// Image height in pixels.
    pub height: u32,
    /// The camera's `view_from_world`, f64.
    pub view_from_world: DMat4,
    /// The projection `clip_from_view` (depth to `[0, 1]`).
    pub clip_from_view: Mat4,
    /// Whether the projection is perspective.
    pub perspective: bool,
    /// Every light, in view space.
    pub rig: LightRig,
    /// Whether the fill depth-tests. Off when the frame draws one convex mesh with back
    /// faces culled: its front faces cannot overlap, so the test (and clearing the depth
    /// buffer) would change nothing.
    pub depth_test: bool,
    /// Changes whenever the light rig changes (kept by the renderer).
    pub rig_generation: u64,
    /// Whether per-vertex and per-face work may be split across the renderer's
    /// threads.
    pub parallel: bool,
}

/// Runs `f(index, item)` over `items`, on the caller's thread or, when `parallel`, in
/// chunks on the current rayon pool (the renderer's: systems run inside its
/// `install`). Chunks are large, so short arrays stay on one thread.
pub fn for_each_indexed<T: Send, F>(parallel: bool, items: &mut [T], f: F)
where
    F: Fn(usize, &mut T) + Sync + Send,
{
    const CHUNK: usize = 4096;
    if parallel && items.len() > CHUNK {
        use rayon::prelude::*;
        items.par_chunks_mut(CHUNK).enumerate().for_each(|(c, chunk)| {
            for (k, item) in chunk.iter_mut().enumerate() {
                f(c * CHUNK + k, item);
            }
        });
    } else {
        for (k, item) in items.iter_mut().enumerate() {
            f(k, item);
        }
    }
}

impl FrameContext {
    /// Half the image width and height: the screen mapping's scale.
    #[inline]
    pub fn half_size(&self) -> (f32, f32) {
        (self.width as f32 * 0.5, self.height as f32 * 0.5)
    }

    /// Whether shading needs the surface position (point lights, or a viewer at a
    /// finite distance).
    #[inline]
    pub fn needs_position(&self) -> bool {
        self.perspective || !self.rig.point.is_empty()
    }
}

/// The renderer's per-entity working set, written by the systems each frame.
#[derive(Debug, Clone, Default)]
pub struct Prepared {
    /// Inside the view this frame (and with finite matrices).
    pub visible: bool,
    /// `clip_from_model`.
    pub clip_from_model: Mat4,
    /// `view_from_model`.
    pub view_from_model: Mat4,
    /// The normal matrix: inverse transpose of the upper 3×3 of `view_from_model`.
    pub normal_from_model: Mat3,
    /// Model-space eye position (perspective) or view direction (orthographic, `w = 0`).
    pub eye_model: Vec4,
    /// Front-facing triangle indices; the clipping system sets [`CUT`] on those that
    /// cross the view volume's boundary and must be clipped.
    pub faces: Vec<u32>,
    /// Per-vertex clip outcodes (valid where marked), see [`crate::raster::outcode`].
    pub outcodes: Vec<u8>,
    /// Scratch of the culling system: 1 for each front-facing triangle.
    pub face_front: Vec<u8>,
    /// Scratch of the clipping system: one class and row range per front face.
    pub face_class: Vec<(u8, [u32; 2])>,
    /// The rows `[first, end)` each entry of `faces` can touch (all rows for a cut
    /// face), so that a band skips the faces outside it without reading their vertices.
    pub face_rows: Vec<[u32; 2]>,
    /// `marks[v] == stamp` when vertex `v` belongs to a front face.
    pub marks: Vec<u32>,
    /// The current frame's mark.
    pub stamp: u32,
    /// Clip-space vertex positions (valid where marked).
    pub clip: Vec<Vec4>,
    /// Screen `[x, y, z, 1/w]` of the marked vertices inside the view volume (outcode
    /// 0), computed once per vertex for every face that uses it (valid there only).
    pub screen: Vec<[f32; 4]>,
    /// View-space unit vertex normals (Phong; valid where marked).
    pub normal_view: Vec<Vec3>,
    /// View-space vertex positions (when shading needs them; valid where marked).
    pub pos_view: Vec<Vec3>,
    /// Vertex colours, unclamped (Gouraud; valid where marked).
    pub vertex_color: Vec<[f32; 3]>,
    /// Packed face colours, parallel to `faces` (flat).
    pub face_color: Vec<u32>,
    /// What the working set was computed for; when this frame's is the same, the
    /// culling, vertex, clipping and shading systems keep last frame's results.
    pub key: Option<EntityKey>,
    /// Set by the transform system when `key` matched: nothing to recompute.
    pub reuse: bool,
    /// This entity's share of the culling and clipping counts, re-added when reused.
    pub counts: FrameStats,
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
    /// [`FrameContext::rig_generation`].
    pub rig_generation: u64,
    /// The image size.
    pub size: (u32, u32),
}

/// Work counts of one frame.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct FrameStats {
    /// Drawable entities in the world.
    pub entities: u32,
    /// Entities skipped whole: outside the view, or with a non-finite transform.
    pub entities_culled: u32,
    /// Entities skipped because their transform was not finite (counted in
    /// `entities_culled` too).
    pub entities_nonfinite: u32,
    /// Triangles of the entities considered (visible or not).
    pub triangles_in: u64,
    /// Triangles of entities skipped whole.
    pub triangles_skipped: u64,
    /// Triangles dropped as back-facing or edge-on.
    pub triangles_back: u64,
    /// Triangles of zero area in model space (a subset of `triangles_back`).
    pub triangles_degenerate: u64,
    /// Triangles cut by the near/far planes or the guard band.
    pub triangles_clipped: u64,
    /// Front-facing triangles entirely outside the view volume after clipping.
    pub triangles_outside: u64,
    /// Front-facing triangles of zero or non-finite area on screen (dropped before the
    /// fill).
    pub triangles_degenerate_screen: u64,
    /// Front-facing triangles inside the view that cover no pixel centre (dropped
    /// before the fill).
    pub triangles_empty: u64,
    /// Pixels written (passed the depth test).
    pub pixels_written: u64,
    /// Whether the frame used the depth buffer (see [`FrameContext::depth_test`]).
    pub depth_test: bool,
}

impl FrameStats {
    /// Triangles left after culling.
    pub fn triangles_front(&self) -> u64 {
        self.triangles_in - self.triangles_back - self.triangles_skipped
    }

    /// Adds another frame's (or band's) counts.
    pub fn add(&mut self, o: &FrameStats) {
        self.entities += o.entities;
        self.entities_culled += o.entities_culled;
        self.entities_nonfinite += o.entities_nonfinite;
        self.triangles_in += o.triangles_in;
        self.triangles_skipped += o.triangles_skipped;
        self.triangles_back += o.triangles_back;
        self.triangles_degenerate += o.triangles_degenerate;
        self.triangles_clipped += o.triangles_clipped;
        self.triangles_outside += o.triangles_outside;
        self.triangles_degenerate_screen += o.triangles_degenerate_screen;
        self.triangles_empty += o.triangles_empty;
        self.pixels_written += o.pixels_written;
        self.depth_test |= o.depth_test;
    }
}
