//! OBJ text → `parse_obj` → frame → render, in every shading mode and both projections.
//!
//! Run from `fuzz/` (stable toolchain with nightly features unlocked; `corpus/` is the
//! working corpus, not kept; `seeds/` the hand-written starting inputs):
//! `RUSTC_BOOTSTRAP=1 cargo fuzz run obj_render corpus/obj_render seeds/obj_render --
//!  -max_total_time=600 -dict=obj.dict -artifact_prefix=regressions/`
//! A crashing input lands in `fuzz/regressions/`; after the fix, copy it to
//! `tests/data/fuzz-regressions/`, where `fuzz_regressions_replay` in `tests/extremes_input.rs`
//! replays it on every `cargo test`.
//!
//! Checks, besides "no panic": every parse error names the file, and the frame
//! statistics are consistent.
#![no_main]

use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    if let Ok(text) = std::str::from_utf8(data) {
        phong_raster_fuzz_check(text);
    }
});

fn phong_raster_fuzz_check(text: &str) {
    use phong_raster::components::{Camera, Projection, ShadingMode};
    use phong_raster::framebuffer::Framebuffer;
    use phong_raster::render::Renderer;
    use phong_raster::scene::{self, SceneOptions};
    let mesh = match phong_raster::obj::parse_obj(text, "fuzz.obj") {
        Ok(m) => m,
        Err(e) => {
            // Every error names the file.
            assert!(e.to_string().starts_with("fuzz.obj"), "{e}");
            return;
        }
    };
    let mut fb = Framebuffer::new(24, 16).unwrap();
    for (mode, persp) in [
        (ShadingMode::Flat, false),
        (ShadingMode::Gouraud, true),
        (ShadingMode::Phong, false),
        (ShadingMode::Phong, true),
    ] {
        for framed in [true, false] {
            let m = if framed { mesh.normalized() } else { mesh.clone() };
            let (mut world, _) = scene::model(
                m,
                &SceneOptions {
                    mode,
                    ..Default::default()
                },
            );
            if persp {
                for cam in world.query_mut::<&mut Camera>() {
                    cam.projection = Projection::Perspective { fov: 0.8 };
                }
            }
            let stats = Renderer::new().render(&mut world, &mut fb).unwrap();
            assert!(stats.pixels_written <= 24 * 16 * stats.triangles_in.max(1) * 9);
            assert!(stats.triangles_back + stats.triangles_skipped <= stats.triangles_in);
        }
    }
}
