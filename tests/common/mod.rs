//! Helpers shared by the integration tests.
#![allow(dead_code)]

use phong_raster::internals::raster::{scan_triangle, Scissor, ScreenVertex};
use phong_raster::prelude::*;
use phong_raster::testing::{check_frame, compare, Tolerance};
use std::path::PathBuf;

/// Where a failing image test of `test` (the test file) writes its images:
/// `$CARGO_TARGET_TMPDIR/failures/TEST/NAME.png`, beside which `phong_raster::testing`'s
/// `assert_frame` and `assert_exact` write `NAME.actual.png`, `NAME.expected.png` (or
/// `NAME.exact.png`) and `NAME.diff.png`, naming them in the panic. Characters other than
/// ASCII letters, digits, `.`, `-` and `_` in `name` become `-`.
pub fn artefacts(test: &str, name: &str) -> PathBuf {
    let name: String = name
        .chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() || "._-".contains(c) {
                c
            } else {
                '-'
            }
        })
        .collect();
    PathBuf::from(env!("CARGO_TARGET_TMPDIR"))
        .join("failures")
        .join(test)
        .join(format!("{name}.png"))
}

/// `actual` equal to `reference`, pixel for pixel: `check_frame` with `Tolerance::exact()`,
/// which on failure writes the actual, expected and diff images at [`artefacts`]`(test,
/// name)`; the panic gives `context`, the figures and those paths. `Tolerance::exact()`
/// compares the 24 colour bits of each pixel; the whole `u32`s are compared too, so that a
/// difference in the top byte (which no frame should hold: the colour buffer is
/// `0x00RRGGBB`) still fails, as `actual.color() == reference.color()` did.
#[track_caller]
pub fn assert_identical(
    actual: &Framebuffer,
    reference: &Framebuffer,
    (test, name): (&str, &str),
    context: impl std::fmt::Display,
) {
    if let Err(failure) = check_frame(actual, reference, &Tolerance::exact(), artefacts(test, name)) {
        panic!("{context}: {failure}");
    }
    assert!(
        actual.color() == reference.color(),
        "{context}: the frames differ in the top byte of a pixel (the colour bits are equal)"
    );
}

/// Whether `a` and `b` differ in some pixel (their colour bits: `testing::compare`).
pub fn frames_differ(a: &Framebuffer, b: &Framebuffer) -> bool {
    !compare(a, b, &Tolerance::exact()).unwrap().identical()
}

/// Whether to run the display tests: `false` (with a note) when there is no display,
/// a failure when there is none but one is required.
pub fn have_display(test: &str) -> bool {
    let display = std::env::var_os("DISPLAY").is_some_and(|d| !d.is_empty());
    let required = std::env::var("PHONG_RASTER_REQUIRE_DISPLAY").is_ok_and(|v| v == "1");
    if !display {
        assert!(
            !required,
            "{test}: PHONG_RASTER_REQUIRE_DISPLAY=1 but DISPLAY is not set (start Xvfb and set DISPLAY)"
        );
        eprintln!("{test}: skipped: DISPLAY is not set (set PHONG_RASTER_REQUIRE_DISPLAY=1 to require it)");
    }
    display
}

/// `../shared/models`, the public test models beside the repository. When it is missing
/// the test is skipped with a note (`None`), unless models are required: under CI
/// (`CI=true`) or with `PHONG_RASTER_REQUIRE_MODELS=1`, a missing folder fails the test.
pub fn models_dir(test: &str) -> Option<PathBuf> {
    let dir = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../shared/models");
    if dir.is_dir() {
        return Some(dir);
    }
    let env_is = |k: &str, v: &str| std::env::var(k).is_ok_and(|x| x.eq_ignore_ascii_case(v));
    let required = env_is("CI", "true") || env_is("PHONG_RASTER_REQUIRE_MODELS", "1");
    assert!(
        !required,
        "{test}: {} is missing, and CI=true or PHONG_RASTER_REQUIRE_MODELS=1 requires it",
        dir.display()
    );
    eprintln!(
        "{test}: skipped: {} is missing (set PHONG_RASTER_REQUIRE_MODELS=1 to require it)",
        dir.display()
    );
    None
}

/// Deterministic pseudo-random numbers in `[0, 1)` (xorshift), so failures reproduce.
pub struct Rng(pub u64);

impl Rng {
    /// The next number in `[0, 1)`.
    pub fn next(&mut self) -> f32 {
        self.0 ^= self.0 << 13;
        self.0 ^= self.0 >> 7;
        self.0 ^= self.0 << 17;
        (self.0 >> 40) as f32 / (1u64 << 24) as f32
    }
}

/// A screen-space vertex at `(x, y)` with depth `z`, `1/w` and attributes.
pub fn sv<const N: usize>(x: f32, y: f32, z: f32, inv_w: f32, attrs: [f32; N]) -> ScreenVertex<N> {
    ScreenVertex {
        x,
        y,
        z,
        inv_w,
        attrs,
    }
}

/// An additive count buffer (dEQP style): how many of `tris` (screen space) cover each
/// pixel of a `w × h` image, through the renderer's own scanline walk.
pub fn coverage_counts(tris: &[[ScreenVertex<0>; 3]], w: usize, h: usize) -> Vec<u32> {
    let mut count = vec![0u32; w * h];
    let scissor = Scissor {
        width: w,
        row0: 0,
        row1: h,
    };
    for t in tris {
        scan_triangle(t, scissor, |_, j, i0, i1| {
            for c in &mut count[j * w + i0..j * w + i1] {
                *c += 1;
            }
        });
    }
    count
}

/// One frame of `world` at `w × h` from a fresh single-threaded renderer.
pub fn render(world: &mut World, w: u32, h: u32) -> (Framebuffer, FrameStats) {
    let mut fb = Framebuffer::new(w, h).unwrap();
    let stats = Renderer::new().render(world, &mut fb).unwrap();
    (fb, stats)
}

/// `0x00RRGGBB` as `[r, g, b]`, signed for differences.
pub fn channels(c: u32) -> [i32; 3] {
    [(c >> 16) as i32 & 255, (c >> 8) as i32 & 255, c as i32 & 255]
}

/// The seed scene (a 64×32 sphere, frame 0) with `mode` and `material`.
pub fn sphere_world(mode: ShadingMode, material: Material) -> World {
    scene::seed(
        64,
        32,
        &SceneOptions {
            mode,
            material,
            ..Default::default()
        },
    )
    .unwrap()
    .0
}

/// Only the specular term, white: the pixel's green channel is `255·max(R·V, 0)^n`.
pub fn specular_only(shininess: f32) -> Material {
    Material {
        color: Vec3::ZERO,
        ka: 0.0,
        kd: 0.0,
        ks: 1.0,
        shininess,
        specular: Vec3::ONE,
    }
}

/// Shininess exponents from 0 to far beyond any real material.
pub const SHININESS: [f32; 7] = [0.0, 1e-3, 1.0, 4.0, 200.0, 1e4, 1e6];

/// A mesh of `tris` over `positions`, normals computed.
pub fn tri_mesh(positions: Vec<Vec3>, tris: Vec<[u32; 3]>) -> Mesh {
    Mesh::with_computed_normals(positions, tris).unwrap()
}

/// `mesh` in the seed scene's camera and light, untilted: it faces the camera as given.
pub fn flat_world(mesh: Mesh, mode: ShadingMode) -> World {
    let (mut world, _) = scene::model(
        mesh,
        &SceneOptions {
            mode,
            frame: 0.0,
            material: Material::default(),
        },
    );
    for t in world.query_mut::<&mut Transform>() {
        t.rotation = Quat::IDENTITY;
    }
    world
}

/// Replaces the cameras of `world` with `camera`.
pub fn set_camera(world: &mut World, camera: Camera) {
    let cams: Vec<Entity> = world
        .query::<(Entity, &Camera)>()
        .iter()
        .map(|(e, _)| e)
        .collect();
    for c in cams {
        world.despawn(c).unwrap();
    }
    world.spawn((camera,));
}

/// Replaces the cameras of `world` with a perspective one (35° vertical field of view,
/// at (0.3, 0.8, 3.2) looking at the origin): the textured and perspective tests' view.
pub fn perspective(world: &mut World) {
    set_camera(
        world,
        Camera::perspective(35f32.to_radians()).look_at(DVec3::new(0.3, 0.8, 3.2), DVec3::ZERO),
    );
}
