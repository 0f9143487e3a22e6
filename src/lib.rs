//! # phong-raster
//!
//! An ECS-structured CPU rasterizer for the classic Phong reflection model, with the
//! three shading methods of the lecture it grew from: flat, Gouraud and per-pixel
//! Phong. Scenes are [`hecs`] worlds; systems (plain functions in [`systems`]) turn them
//! into frames in an offscreen [`framebuffer::Framebuffer`].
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
//!
//! ## Example
//! ```
//! use phong_raster::{components::ShadingMode, framebuffer::Framebuffer, render::Renderer, scene};
//! let opts = scene::SceneOptions { mode: ShadingMode::Phong, ..Default::default() };
//! let (mut world, _sphere) = scene::seed(64, 32, &opts).unwrap();
//! let mut fb = Framebuffer::new(160, 120).unwrap();
//! Renderer::new().render(&mut world, &mut fb).unwrap();
//! let [r, g, b] = fb.rgb(80, 60).unwrap();
//! assert!(g > 150 && g == b && r < g); // cyan in the middle
//! ```
#![warn(missing_docs)]
// `x.max(0.0).min(1.0)` is used on purpose: unlike `clamp` it maps NaN to a number.
#![allow(clippy::manual_clamp)]
// `!(d >= 0.0)` is used on purpose: it is true for NaN, which `d < 0.0` is not.
#![allow(clippy::neg_cmp_op_on_partial_ord)]
// Attribute loops index several parallel fixed-size arrays at once.
#![allow(clippy::needless_range_loop)]

pub mod components;
pub mod framebuffer;
pub mod math;
pub mod mesh;
pub mod obj;
pub mod optics;
pub mod raster;
pub mod reference;
pub mod render;
pub mod scene;
pub mod systems;

/// The README's examples, compiled and run as doc-tests.
#[doc = include_str!("../README.md")]
#[cfg(doctest)]
pub struct ReadmeDoctests;
