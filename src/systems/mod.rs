//! The systems: plain functions over the [`hecs::World`], run once per frame by
//! [`crate::render::Renderer`] in this order (the order of the modules below):
//!
//! 1. [`rotation`]: `rotation ← rotation · R(axis, rate·dt)` for every
//!    [`Spin`](crate::components::Spin) (in [`Renderer::frame`](crate::Renderer::frame));
//! 2. [`transform`]: per entity, `clip_from_model`, `view_from_model` and the normal
//!    matrix (inverse transpose), composed in f64; in the same loop [`entity_culling`]
//!    marks whole entities outside the view, or with an unusable transform, invisible,
//!    before any per-face or per-vertex work;
//! 3. [`back_faces`]: back faces per triangle, tested in model space against the eye
//!    (`N_face · (p − eye) < 0` is front), and the vertices of the front faces marked;
//! 4. [`normals`]: the normal transformation, for the marked vertices only: clip-space
//!    positions, outcodes and screen positions, view-space normals (and positions, when
//!    lighting needs them);
//! 5. [`view_volume`]: the front faces classified against the view volume: those wholly
//!    outside one plane, of zero area on screen or covering no pixel centre are dropped
//!    and counted, those that cross it flagged for the fill to clip (eight faces at a time
//!    with AVX2);
//! 6. [`shading`]: the Phong evaluation ([`crate::optics`]) per front face (flat) or per
//!    marked vertex (Gouraud); Phong mode defers it to the fill, per pixel;
//! 7. [`fill`]: in bands of rows that threads own, every front face clipped when flagged
//!    ([`crate::raster::clip_triangle`]), set up and scan-converted by the span writers of
//!    [`crate::raster`] (the masked AVX2 row writers where the CPU has them), Phong mode
//!    evaluating the model of [`crate::optics`] per pixel.
//!
//! Before step 2, with a [`Budget`](crate::budget::Budget) in the world,
//! [`level_of_detail`] chooses the mesh and shading mode of every
//! [`Detail`](crate::lod::Detail) entity from its projected size.
//!
//! Between steps 2 and 3 the renderer decides whether the frame needs the depth test
//! (not when one convex mesh is visible), which depends on what the entity culling left.
//!
//! The design card orders its pipeline rotation, normal transformation, culling, Phong
//! evaluation, scanline fill. Here back-face culling comes before the per-vertex normal
//! transformation, so that back-facing halves of meshes cost nothing per vertex; the
//! result is the same because the back-face test needs only the model-space face normal
//! and the eye. The view-volume step is split from the clipping: the classification runs
//! once per frame (exact counts at any thread count, bands that only scan), the clipping
//! of the few faces that need it in the fill.
//!
//! The systems keep their per-entity results in a [`RenderCache`] component ([`cache`])
//! that the renderer adds on first sight and reuses, so steady-state frames do not
//! allocate; [`compaction`] holds the parallel passes they share and [`stats`] their
//! counts.

pub mod rotation;

pub mod level_of_detail;

pub mod transform;

pub mod entity_culling;

pub mod back_faces;

pub mod normals;

pub mod view_volume;

pub mod shading;

pub(crate) mod shading_textured;

pub mod fill;

pub mod fill_samples;

pub mod silhouette;

pub mod fill_textured;

pub mod cache;

pub mod compaction;

pub mod stats;

#[cfg_attr(not(feature = "internals"), allow(unused_imports))]
pub use cache::{EntityKey, Marks, RenderCache, CUT};
pub(crate) use compaction::CHUNK;
pub use compaction::{classify, classify_chunks, for_each_indexed, gather, tally};
pub use stats::FrameStats;

// The modules' names before the layout of issue 11 (`internals` paths in use elsewhere).
#[cfg_attr(not(feature = "internals"), allow(unused_imports))]
#[doc(hidden)]
pub use back_faces as culling;
#[cfg_attr(not(feature = "internals"), allow(unused_imports))]
#[doc(hidden)]
pub use normals as vertices;
#[cfg_attr(not(feature = "internals"), allow(unused_imports))]
#[doc(hidden)]
pub use view_volume as clipping;

/// The frame context the systems read, built by the renderer ([`crate::render`]'s
/// `context` module).
pub use crate::render::context::FrameContext;

/// An entity's shading mode and material as the systems read them: its own components, or
/// the defaults (Gouraud, the lecture's material) where it has none. The renderer adds
/// neither to the world (see [`crate::Renderer::render`]).
#[inline]
pub(crate) fn surface(
    mode: Option<&crate::ShadingMode>,
    material: Option<&crate::Material>,
) -> (crate::ShadingMode, crate::Material) {
    (
        mode.copied().unwrap_or_default(),
        material.copied().unwrap_or_default(),
    )
}
