//! Headless frame tests: golden images, exact references and readable failures (feature
//! `testing`).
//!
//! A test renders a frame into a [`Framebuffer`](crate::Framebuffer) and holds it to a
//! reference: a PNG stored with the tests (a *golden image*: yesterday's frame) or the *exact
//! answer* of a sphere scene (the truth, [`ExactScene`]). When it fails, the message gives the figures and the
//! paths of the actual frame and of a diff image written beside the reference; when a change
//! to the images is intended, the references are re-blessed with one environment variable.
//!
//! ```no_run
//! use phong_raster::prelude::*;
//! use phong_raster::testing::{assert_exact, assert_golden, ExactScene, Tolerance};
//!
//! #[test]
//! fn red_ball() -> Result<(), Box<dyn std::error::Error>> {
//!     let mut world = World::new();
//!     world.spawn((Camera::perspective(0.9).look_at(DVec3::new(0.0, 1.0, 4.0), DVec3::ZERO),));
//!     world.spawn((Light::point(DVec3::new(2.0, 2.0, 2.0)),));
//!     let red = Material { color: Vec3::new(1.0, 0.1, 0.1), ..Default::default() };
//!     world.spawn((MeshRef::new(Mesh::uv_sphere(256, 128)?), Transform::default(), red, ShadingMode::Phong));
//!     let mut fb = Framebuffer::new(320, 240)?;
//!     Renderer::new().render(&mut world, &mut fb)?;
//!     assert_golden(&fb, "tests/golden/red_ball.png", &Tolerance::exact()); // as yesterday, bit for bit
//!     let exact = ExactScene::from_world(&world, 320, 240)?; // and close to the truth
//!     assert_exact(&fb, &exact, &Tolerance::new().rmse(0.15).iou(0.999).margin(2.0), "target/failures/red_ball.png");
//!     Ok(())
//! }
//! ```
//!
//! The first run fails, as the reference does not exist yet; `PHONG_RASTER_BLESS=1 cargo test`
//! writes it (review it, commit it); later runs compare with it.
//!
//! # The figures
//! [`compare`] (frame against frame) and [`compare_exact`] (frame against an [`ExactScene`])
//! give [`Figures`]: over the pixels both images cover (a pixel is covered when it is not the
//! background), left out those within a margin of a silhouette, the RMSE and the largest
//! difference in 8-bit steps, the PSNR, and how many pixels differ by more than a threshold;
//! over all pixels, the intersection-over-union of the covered sets. A [`Tolerance`] holds
//! them: [`Tolerance::exact`] is bit-identical, [`Tolerance::new`] plus setters any other
//! limit, [`Tolerance::across_machines`] the one for references made elsewhere (see
//! [Determinism](#determinism)). Tolerances also parse from text (`"rmse=0.5,iou=0.999"`).
//!
//! # Golden images
//! [`Golden`] (and [`assert_golden`]) compares a frame with the PNG at a path:
//!
//! * on failure it writes `name.actual.png` and `name.diff.png` beside `name.png` (or in
//!   `$TMPDIR/phong-raster-failures/` when that directory cannot be written) and the message
//!   names them, with the figures and the limits broken; the [diff image](diff_image) shows
//!   equal pixels dimmed, colour differences in red (brighter when larger), pixels only the
//!   actual frame covers in green and only the reference covers in blue;
//! * on success it removes such files left by an earlier failure;
//! * blessing ([`Bless`]): `PHONG_RASTER_BLESS=1` writes missing references and replaces failing
//!   ones, `PHONG_RASTER_BLESS=new` writes missing ones only; with `CI` set (`CI=true`, as CI
//!   services set it) references are never written, so a missing reference fails the build
//!   instead of being made up. [`Golden::bless`] decides in code instead of the environment.
//!
//! # Exact references
//! [`ExactScene`] (from [`crate::reference`], re-exported here with [`ExactSphere`],
//! [`compare_interior`] and [`ReferenceError`]) is the analytic answer for scenes of spheres
//! under any camera and any lights, ray-traced per pixel in `f64`: the image every shading
//! mode approaches as the tessellation grows. [`assert_exact`] and [`check_exact`] hold a
//! frame to it and write the actual, exact and diff images on failure; there is nothing to
//! bless. A reference frame held in memory (rendered another way, computed by the test) is
//! checked the same way by [`assert_frame`] and [`check_frame`].
//!
//! # Bad input
//! A reference of another size, a colour type with no exact 8-bit RGB equivalent (see
//! [`load_png`] for the rule: opaque RGBA, grey and 16-bit images of 8-bit values are
//! converted), a corrupt PNG, a missing file or directory: each is a [`TestingError`] naming
//! the file (a failed check carries it), never a panic; the actual image is still written,
//! and for a reference of another size the diff image too (over the larger of the two sizes).
//!
//! # On the command line
//! `phong-raster compare ACTUAL.png REFERENCE.png [--tolerance SPEC] [--json] [--diff out.png]`
//! prints the same figures in one line (or as JSON) and exits with 0 within the tolerance
//! (default `exact`), 1 beyond it, 2 when an image cannot be read.
//!
//! # Determinism
//! What is bit-identical, each promise tested in `tests/testing_api.rs` with this module:
//!
//! | the same frame, bit for bit, … | test |
//! |---|---|
//! | at every thread count, 1 to N (bands of rows, split however; vertex and face work split) | `identical_at_every_thread_count` |
//! | frame after frame, renderer and framebuffer reused or fresh, band shares learnt or even | `identical_on_repeated_runs` |
//! | with the masked AVX2 row writers and with the portable span writers (`RendererBuilder::masked_rows(false)`); a CPU without AVX2 takes the span writers | `identical_with_and_without_avx2` |
//! | with the depth buffer skipped for one convex mesh or not | `identical_with_and_without_the_depth_shortcut` |
//! | on every x86-64 machine, with or without AVX2, for the same build (and the same libm, below) | `fingerprints_on_x86_64_linux` |
//!
//! Why across machines: every operation in the renderer is an IEEE-754 `f32` or `f64` addition,
//! subtraction, multiplication, division or square root, which x86-64 (SSE2, present on every
//! x86-64 CPU) rounds correctly, hence identically; Rust never contracts `a·b + c` into a fused
//! multiply-add (the crate calls no `mul_add` and its AVX2 code uses no FMA instruction), never
//! reorders floating-point sums, and the run-time choice between AVX2 and portable code is
//! between paths proven to give the same images (the test above). What this cannot promise:
//! the transcendental functions come from the platform's maths library (`sin` and `cos` of the
//! UV sphere's vertices and of rotations, `tan`/`atan` of a perspective camera, `powf` for a
//! non-integer shininess or more than one light), and another libm (another OS, another C
//! library, another architecture such as aarch64) may round one in the last place, which now
//! and then moves a colour across a rounding boundary (1 step) or a vertex across a pixel
//! centre. The same versions of this crate and of glam (`Cargo.lock`) are assumed too.
//!
//! What the tests prove here: the promises within a machine on the machine that runs them
//! (the AVX2 one only where the CPU has AVX2, which the test reports); and, on x86-64 Linux,
//! that frames hash to fingerprints recorded on the project's development machine (Intel
//! Xeon with AVX2, glibc 2.36), so every x86-64 Linux machine that runs the suite (CI, without
//! AVX2 or with) checks the promise across machines again.
//!
//! **Which tolerance to choose**: the same machine or another x86-64 Linux machine with the same
//! build: [`Tolerance::exact`]. References made on another OS or architecture:
//! [`Tolerance::across_machines`] (RMSE ≤ 0.1, at most 0.1 % of the pixels more than 1 step off,
//! IoU ≥ 0.999). Against an [`ExactScene`]: a tolerance on the shading error, away from the
//! silhouettes, such as the project's own for a 256×128 sphere at 640×480:
//! `Tolerance::new().rmse(0.15).iou(0.999).margin(2.0)` (Phong; Gouraud `rmse(0.4)`).

mod compare;
mod diff;
mod error;
mod golden;
mod image_io;

pub use compare::{compare, compare_exact, Figures, Tolerance};
pub use diff::{diff_image, DIFF_LEGEND};
pub use error::TestingError;
pub use golden::{
    assert_exact, assert_frame, assert_golden, check_exact, check_frame, Bless, Failure, FailureKind, Golden,
    Outcome, BLESS_VAR,
};
pub use image_io::load_png;

pub use crate::reference::{compare_area, AreaImage, EdgeAccuracy};
pub use crate::reference::{compare_interior, Accuracy, ExactScene, ExactSphere, ReferenceError};
