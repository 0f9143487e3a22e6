//! # phong-raster
//!
//! An ECS-structured CPU rasterizer for the classic Phong reflection model, with the
//! three shading methods of the lecture it grew from: flat, Gouraud and per-pixel
//! Phong. Scenes are [`hecs`] worlds of plain components ([`Camera`], [`Light`],
//! [`MeshRef`], [`Transform`], [`Material`], [`ShadingMode`], [`Spin`]); a [`Renderer`]
//! runs its systems over them, in this order: rotation, the entities' matrices (whole
//! entities outside the view skipped), back-face culling, the normal transformation,
//! the view-volume classification, Phong evaluation ([`optics`]: per face or vertex
//! here, per pixel in the fill) and the scanline fill (clipping the faces that cross the
//! view volume), and draws the frame into an offscreen [`Framebuffer`], on as many
//! threads as it is given. Back faces are culled before the normal transformation, not
//! after it as the lecture orders them, so that they cost nothing per vertex.
//!
//! Everything a scene needs comes with `use phong_raster::prelude::*;`, and the exact
//! versions of the two crates the API speaks are re-exported as [`phong_raster::hecs`](hecs)
//! and [`phong_raster::glam`](glam), so a user's crate need not pin them itself.
//!
//! ## Features
//! - `cli` and `window` (default): the `phong-raster` binary (its command line, `bench`,
//!   `trade` and the minifb window). The library itself needs neither: depend on it with
//!   `default-features = false` and clap, indicatif and minifb are not compiled.
//! - `scene-file` (also enabled by `cli`): `scene::file`, whole scenes (camera, lights,
//!   meshes, materials, entities, animation) written down in TOML and loaded into a world,
//!   with errors naming `file:line:column`. Through serde and toml, which the library
//!   does not compile without it.
//! - `testing` (also enabled by `cli`): [`testing`], headless frame tests for users: golden
//!   images with readable failures and blessing, diff images, comparison figures and
//!   tolerances, the exact references.
//! - `internals`: the systems, raster loops and per-frame caches, public for the
//!   project's own benchmarks and property tests. Not a stable API.
//!
//! ## Conventions
//! - **World space** is right-handed, +Y up; the default camera looks down −Z, so +Z
//!   points at the viewer. Triangles are counter-clockwise seen from their front.
//! - **Screen space**: the origin is the top-left corner, x to the right, y *down*; row
//!   0 is the top row. The centre of pixel `(i, j)` is `(i + 0.5, j + 0.5)`, and a pixel
//!   is covered when its centre is inside a triangle (top-left fill rule on edges).
//! - **Depth** is in `[0, 1]`, smaller is nearer; the depth buffer clears to +∞.
//! - **Colour**: linear RGB floats in `[0, 1]` while shading, clamped per channel at the
//!   end and stored as `round(255·c)` in a `u32` as `0x00RRGGBB` (what minifb shows); no
//!   gamma.
//! - **Matrices** are glam's (column vectors, column-major) and named
//!   `target_from_source`, so `clip_from_model = clip_from_view · view_from_model`.
//! - **Precision**: positions in the world (a [`Transform`]'s translation, a camera's
//!   eye and target, a point light) are `f64` ([`glam::DVec3`]), so that scenes far from
//!   the origin keep their precision; directions, colours, scales and everything in
//!   model space are `f32` ([`glam::Vec3`]).
//! - **Pixels**: sizes and pixel coordinates are `u32` everywhere in the API (the
//!   framebuffer, the exact references, the image files).
//!
//! ## Example
//! ```
//! use phong_raster::prelude::*;
//!
//! // The seed scene of the lecture: a cyan sphere under one light.
//! let opts = SceneOptions { mode: ShadingMode::Phong, ..Default::default() };
//! let (mut world, _sphere) = scene::seed(64, 32, &opts).unwrap();
//! let mut fb = Framebuffer::new(160, 120).unwrap();
//! Renderer::new().render(&mut world, &mut fb).unwrap();
//! let [r, g, b] = fb.rgb(80, 60).unwrap();
//! assert!(g > 150 && g == b && r < g); // cyan in the middle
//!
//! // A scene of one's own: a perspective camera, two lights, a red ball.
//! let mut world = World::new();
//! world.spawn((Camera::perspective(50f32.to_radians()).look_at(DVec3::new(0.0, 1.0, 4.0), DVec3::ZERO),));
//! world.spawn((Light::directional(Vec3::new(-1.0, 1.0, 1.0)),));
//! world.spawn((Light::point(DVec3::new(2.0, 2.0, 2.0)).with_intensity(0.5),));
//! let ball = MeshRef::new(Mesh::uv_sphere(48, 24).unwrap());
//! let red = Material { color: Vec3::new(1.0, 0.1, 0.1), ..Default::default() };
//! world.spawn((ball, Transform::default(), red, ShadingMode::Phong));
//! let stats = Renderer::new().render(&mut world, &mut fb).unwrap();
//! assert!(stats.pixels_written > 0);
//! let [r, g, _] = fb.rgb(80, 60).unwrap();
//! assert!(r > g);
//! ```
#![warn(missing_docs)]
// `x.max(0.0).min(1.0)` is used on purpose: unlike `clamp` it maps NaN to a number.
#![allow(clippy::manual_clamp)]
// `!(d >= 0.0)` is used on purpose: it is true for NaN, which `d < 0.0` is not.
#![allow(clippy::neg_cmp_op_on_partial_ord)]
// Attribute loops index several parallel fixed-size arrays at once.
#![allow(clippy::needless_range_loop)]
// Without `internals`, items only the benchmarks and property tests reach are unused.
#![cfg_attr(not(feature = "internals"), allow(dead_code))]

pub use glam;
pub use hecs;

pub mod budget;
pub mod components;
mod face_cones;
pub mod framebuffer;
mod input_file;
pub mod lod;
pub mod math;
pub mod mesh;
pub mod mesh_levels;
pub mod mesh_order;
pub mod obj;
pub mod optics;
pub mod reference;
pub mod render;
pub mod samples;
pub mod scene;
#[cfg(feature = "testing")]
pub mod testing;
pub mod texture;

#[cfg(feature = "internals")]
#[doc(hidden)]
pub mod raster;
#[cfg(not(feature = "internals"))]
mod raster;
#[cfg(feature = "internals")]
#[doc(hidden)]
pub mod systems;
#[cfg(not(feature = "internals"))]
mod systems;

/// The renderer's insides, for the project's own benchmarks and property tests: the
/// systems (in frame order, see their module doc), the raster loops, the lighting
/// internals of [`optics`] (the folded one-light model, the specular powers, the
/// general per-pixel shader) and the per-frame bookkeeping. Only with the `internals`
/// feature; not a stable API.
#[cfg(feature = "internals")]
pub mod internals {
    pub use crate::framebuffer::{PendingClear, Rect};
    pub use crate::optics::{one_light, per_pixel, power};
    pub use crate::raster;
    pub use crate::systems;

    /// The per-frame context of `world` for an image of `width × height`: the camera's
    /// matrices and the lights in view space, as [`Renderer::render`](crate::Renderer::render)
    /// builds it.
    pub fn frame_context(
        world: &hecs::World,
        width: u32,
        height: u32,
    ) -> Result<systems::FrameContext, crate::RenderError> {
        crate::render::frame_context(world, width, height)
    }

    /// Both buffers of `fb`, mutably; whatever is written through them, the next frame
    /// clears everything.
    pub fn buffers_mut(fb: &mut crate::Framebuffer) -> (&mut [u32], &mut [f32]) {
        fb.buffers_mut()
    }
}

pub use components::{Ambient, Camera, Light, LightKind, MeshRef, Projection, ShadingMode, Spin, Transform};
pub use framebuffer::{Framebuffer, FramebufferError};
pub use mesh::{Mesh, MeshError};
pub use obj::ObjError;
pub use optics::{Material, MaterialError};
pub use render::{FrameStats, RenderCache, RenderError, Renderer, RendererBuilder};
pub use samples::{Samples, SamplesError};
pub use scene::SceneOptions;

/// Everything needed to build, render and read a scene: `use phong_raster::prelude::*;`.
///
/// The components, the mesh, the framebuffer, the renderer, the error types, the seed
/// preset (`scene::seed`, [`SceneOptions`]), hecs's [`World`](hecs::World) and
/// [`Entity`](hecs::Entity), and glam's vector and quaternion types.
pub mod prelude {
    pub use crate::components::{
        Ambient, Camera, Light, LightKind, MeshRef, Projection, ShadingMode, Spin, Transform,
    };
    pub use crate::framebuffer::{Framebuffer, FramebufferError};
    pub use crate::mesh::{Mesh, MeshError};
    pub use crate::obj::ObjError;
    pub use crate::optics::{Material, MaterialError};
    pub use crate::render::{FrameStats, RenderError, Renderer, RendererBuilder};
    pub use crate::samples::Samples;
    pub use crate::scene::{self, SceneOptions};
    pub use glam::{DQuat, DVec3, Quat, Vec3};
    pub use hecs::{Entity, World};
}

/// The README's examples, compiled and run as doc-tests.
#[doc = include_str!("../README.md")]
#[cfg(doctest)]
pub struct ReadmeDoctests;
