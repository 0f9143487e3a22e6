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
//! ## What a frame of small triangles costs, per stage (issue 16)
//!
//! Instructions per input triangle (and per written pixel), callgrind over 5 frames of
//! `examples/stage_profile.rs` (each system behind its own non-inlined function), one
//! thread, Gouraud, 640x480; "before" is main at 63771e3, "after" this layout (the exact
//! empty test of [`view_volume`], the one-pass [`back_faces`]). The fill's three parts
//! are attributed by the source of the inlined code: the per-face fetch in [`fill`]
//! (face list, vertex colours and screen positions, colour bounds), the set-up and
//! walk of `raster::scan` (sort, edges, rows, slopes, the spans of each batch of rows,
//! the plane equations) and the row writers (`raster::masked`, `raster::span`).
//!
//! | stage | sphere 512x256, before | after (per pixel) | bunny, before | after (per pixel) |
//! |---|---|---|---|---|
//! | back faces | 60.0 | 36.5 (82) | 61.2 | 37.0 (51) |
//! | normals (vertex transform, screen) | 40.0 | 40.0 (90) | 42.7 | 42.7 (59) |
//! | view volume | 29.5 | 36.1 (81) | 33.2 | 43.1 (59) |
//! | shading | 17.4 | 17.4 (39) | 17.8 | 17.8 (25) |
//! | fill: per-face fetch | 70.9 | 49.2 (111) | 83.5 | 72.0 (99) |
//! | fill: set-up and walk | 133.1 | 95.9 (216) | 162.5 | 144.5 (199) |
//! | fill: row writes | 60.3 | 50.1 (113) | 113.4 | 106.5 (147) |
//! | frame | 412.7 | 326.7 (737) | 520.0 | 468.5 (645) |
//!
//! (rotation and transform are per entity: nothing per triangle.) The sphere has 261 120
//! triangles, 130 560 front faces, 115 816 pixels written, 73 800 faces drawn after
//! the exact empty test (110 200 before it); the bunny 69 451, 32 800, 50 400, 27 000
//! (31 300). Time shares (perf, cpu-clock) after: sphere fill 57 %, view volume 16 %,
//! normals 10 %, back faces 9 %, shading 4 %, clear 3 %; bunny fill 74 %, normals,
//! back faces and view volume 5 % each. One thread, `bench` medians of 7 alternated runs
//! of 200 frames against main (load average 1.3–2.2): sphere 11.09 → 8.39 ms (1.32x;
//! 32 ns per input triangle), bunny 3.84 → 3.49 ms (1.10x; 50 ns). What is left
//! toward 15 ns: a drawn face of about 1.6 pixels still costs about 690 instructions
//! in the fill, half of them in the set-up and walk of one triangle at a time.
//! Since then the fill takes such faces eight at a time ([`crate::raster::tiny`]):
//! callgrind, 3 frames, the same counts, fill instructions per input triangle: sphere
//! 512x256 195 → 87, bunny at 640x480 309 → 145, bunny at 1920x1080 511 → 495 (its
//! faces are larger there, and few join a batch).
//!
//! Two threads (issue 16 point 3; `bench`, 1920x1080, Gouraud, 5 alternated rounds in a
//! quiet spell of the shared 2-core machine, medians, at 63963a1): the bunny 5.06 →
//! 3.07 ms (1.65x), the 1024x512 sphere (a million triangles) 38.65 → 21.17 ms
//! (1.83x). Read as Amdahl's law, `s = 2/S₂ − 1` is 0.21 and 0.093, which would give
//! 3.2x and 4.9x on 8 cores, 4.5x and 9.3x on 64. The code that runs on one thread is
//! far less: the context, transform and band split (a few µs), joining the back-face
//! parts (a copy of the front list) and, in every band, the walk of the whole face list
//! to skip the faces outside it (`stage_profile`'s one-row band: 0.015 ms for the bunny,
//! 0.24 ms for the million-triangle sphere); about 0.6 % and 1 % of the frame. The rest
//! of the deficit grows with the thread count rather than being serial: about ten
//! fork-joins a frame (each per-vertex pass, the bands), chunks of 4096 vertices or
//! faces (the bunny's stages have 9 to 17, which bounds them at that many threads), band
//! imbalance, and the memory bandwidth the cores share.
//!
//! The per-vertex and per-face stages one by one (`examples/stage_profile.rs`, 1920x1080,
//! Gouraud, one against two threads, two runs each in a quiet spell, 2026-12-21), ms:
//!
//! | stage | bunny, 1 → 2 threads | 1024x512 sphere, 1 → 2 threads |
//! |---|---|---|
//! | back faces | 0.335 → 0.183 (1.83x) | 2.78 → 1.87 (1.49x) |
//! | normals | 0.136 → 0.098 (1.39x) | 1.84 → 1.32 (1.39x) |
//! | view volume | 0.320 → 0.216 (1.48x) | 5.26 → 3.07 (1.71x) |
//! | shading | 0.080 → 0.048 (1.68x) | 1.00 → 0.65 (1.54x) |
//! | all four | 0.871 → 0.545 (1.60x) | 10.88 → 6.91 (1.57x) |
//!
//! None of them reaches 1.8x. The sphere's arrays outgrow the caches (its face indices
//! alone are 12.6 MB), and its stages scale least where they do the least arithmetic
//! per byte (the normals, the back faces): memory bandwidth, not serial code. Read as
//! Amdahl's law stage by stage (`s = 2t₂/t₁ − 1` each), the four would run 2.9x (bunny)
//! and 2.8x (sphere) faster on 8 cores, 3.8x and 3.6x on 64. Chunks of 1024 instead of
//! 4096 (more chunks to share) changed none of them (the bunny's stages, three runs
//! each; `bench` on two threads, 7 alternating rounds: bunny 1080p Gouraud 0.947 and
//! 0.978, Phong 0.950, bunny 640x480 1.001, the 1024x512 sphere 0.999, the seed 0.968:
//! within noise) and were not kept.
//!
//! The systems keep their per-entity results in a [`RenderCache`] component ([`cache`])
//! that the renderer adds on first sight and reuses, so steady-state frames do not
//! allocate; [`compaction`] holds the parallel passes they share, `entities` the loop
//! over entities that the threads share (a scene of many small meshes, each below one
//! chunk, scales by it: `entities.rs` has the figures) and [`stats`] their counts.

pub mod rotation;

pub mod level_of_detail;

pub mod transform;

pub mod entity_culling;

pub mod back_faces;

pub mod normals;

mod vertex_lanes;

pub mod view_volume;

pub mod shading;

pub(crate) mod shading_textured;

pub mod fill;

pub mod fill_samples;

pub mod silhouette;

pub mod fill_textured;

pub mod cache;

mod entities;

pub mod compaction;

pub mod stats;

#[cfg_attr(not(feature = "internals"), allow(unused_imports))]
pub use cache::{EntityKey, Marks, RenderCache, CUT, FACE_INDEX, TINY};
pub(crate) use compaction::CHUNK;
// `classify` is the general form (its tests, `internals` users); the systems use the others.
#[cfg_attr(not(feature = "internals"), allow(unused_imports))]
pub use compaction::classify;
pub use compaction::{classify_chunks, for_each_chunk, for_each_indexed, gather, tally};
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
