//! The same frame, pixel for pixel, whatever the thread count and whether or not the
//! depth buffer is skipped for a convex mesh. A frame that differs writes the actual,
//! expected and diff images (named in the failure).

mod common;

use common::{assert_identical, frames_differ};
use phong_raster::prelude::*;

const TEST: &str = "determinism";

fn frame(world: &mut World, r: &mut Renderer, w: u32, h: u32) -> (Framebuffer, u64) {
    let mut fb = Framebuffer::new(w, h).unwrap();
    let stats = r.render(world, &mut fb).unwrap();
    (fb, stats.pixels_written)
}

#[test]
fn identical_images_at_every_thread_count() {
    for mode in ShadingMode::ALL {
        let opts = SceneOptions {
            mode,
            frame: 17.0,
            ..Default::default()
        };
        let (mut world, _) = scene::seed(64, 32, &opts).unwrap();
        // A second, overlapping entity makes the depth test necessary.
        world.spawn((
            MeshRef::new(Mesh::uv_sphere(20, 10).unwrap()),
            Transform {
                translation: DVec3::new(0.6, 0.3, 0.5),
                scale: Vec3::splat(0.5),
                ..Default::default()
            },
            Material::default(),
            mode,
        ));
        let (reference, written) = frame(&mut world, &mut Renderer::new(), 333, 247);
        for threads in [2, 3, 4, 7] {
            let mut r = Renderer::builder().threads(threads).build().unwrap();
            let (image, w) = frame(&mut world, &mut r, 333, 247);
            assert_identical(
                &image,
                &reference,
                (TEST, &format!("threads-{mode}-{threads}")),
                format_args!("{mode}: {threads} threads differ"),
            );
            assert_eq!(w, written, "{mode}: {threads} threads");
        }
    }
}

#[test]
fn skipping_the_depth_buffer_for_a_convex_mesh_changes_nothing() {
    for mode in ShadingMode::ALL {
        let opts = SceneOptions {
            mode,
            frame: 3.0,
            ..Default::default()
        };
        let (mut world, _) = scene::seed(128, 64, &opts).unwrap();
        let mut with = Renderer::builder().skip_depth_when_convex(false).build().unwrap();
        let mut fb = Framebuffer::new(640, 480).unwrap();
        let a = with.render(&mut world, &mut fb).unwrap();
        let image = fb.clone();
        let b = Renderer::new().render(&mut world, &mut fb).unwrap();
        assert!(a.depth_test && !b.depth_test);
        assert_identical(&fb, &image, (TEST, &format!("skip-depth-{mode}")), mode);
        assert_eq!(a.pixels_written, b.pixels_written);
    }
}

#[test]
fn reusing_a_framebuffer_gives_the_same_frames() {
    // Frames rendered one after another into one framebuffer (which clears only what
    // the last frame wrote) equal frames rendered into fresh ones.
    let opts = SceneOptions::default();
    let (mut world, e) = scene::seed(48, 24, &opts).unwrap();
    let mut r = Renderer::new();
    let mut reused = Framebuffer::new(200, 150).unwrap();
    for k in 0..6 {
        // Shrink the sphere over time so each frame covers less than the one before.
        world.get::<&mut Transform>(e).unwrap().scale = Vec3::splat(1.0 - 0.15 * k as f32);
        if k == 3 {
            *world.get::<&mut ShadingMode>(e).unwrap() = ShadingMode::Phong;
        }
        r.frame(&mut world, 0.05, &mut reused).unwrap();
        let mut fresh = Framebuffer::new(200, 150).unwrap();
        Renderer::new().render(&mut world, &mut fresh).unwrap();
        assert_identical(
            &reused,
            &fresh,
            (TEST, &format!("reused-frame-{k}")),
            format_args!("frame {k}"),
        );
    }
}

#[test]
fn a_reused_framebuffer_is_cleared_before_any_face_is_drawn() {
    // The clear of what the last frame wrote is done row by row as the faces reach the
    // rows (`fill::LazyClear`). Two spheres that overlap (so the depth test runs) and
    // move up and down between frames, each frame into one reused framebuffer at every
    // thread count, in every mode: the same as a fresh framebuffer each time.
    let opts = SceneOptions::default();
    let (mut world, a) = scene::seed(40, 20, &opts).unwrap();
    let b = world.spawn((
        MeshRef::new(Mesh::uv_sphere(24, 12).unwrap()),
        Transform::default(),
        Material::default(),
        ShadingMode::Gouraud,
    ));
    for threads in [1, 2, 3] {
        let mut r = Renderer::builder().threads(threads).build().unwrap();
        let mut reused = Framebuffer::new(160, 120).unwrap();
        for k in 0..9 {
            let t = k as f64;
            let mode = [ShadingMode::Gouraud, ShadingMode::Flat, ShadingMode::Phong][k % 3];
            for e in [a, b] {
                *world.get::<&mut ShadingMode>(e).unwrap() = mode;
            }
            {
                let mut ta = world.get::<&mut Transform>(a).unwrap();
                ta.translation = DVec3::new(0.3 * (t * 0.7).sin(), 0.5 * (t * 1.3).cos(), 0.0);
                ta.scale = Vec3::splat(0.6 + 0.05 * t as f32);
            }
            {
                let mut tb = world.get::<&mut Transform>(b).unwrap();
                tb.translation = DVec3::new(0.4 - 0.1 * t, 0.6 * (t * 0.9).sin(), 0.2);
                tb.scale = Vec3::splat(0.5 - 0.03 * t as f32);
            }
            r.frame(&mut world, 0.05, &mut reused).unwrap();
            let mut fresh = Framebuffer::new(160, 120).unwrap();
            Renderer::new().render(&mut world, &mut fresh).unwrap();
            assert_identical(
                &reused,
                &fresh,
                (TEST, &format!("reused-two-{threads}-{k}")),
                format_args!("{threads} threads, frame {k}"),
            );
        }
    }
}

#[test]
fn a_still_entity_is_not_recomputed_but_changes_are_seen() {
    let (mut world, e) = scene::seed(32, 16, &SceneOptions::default()).unwrap();
    let mut r = Renderer::new();
    let mut fb = Framebuffer::new(160, 120).unwrap();
    let first = r.render(&mut world, &mut fb).unwrap();
    let image = fb.clone();
    // Nothing moved: same image, same counts.
    let again = r.render(&mut world, &mut fb).unwrap();
    assert_eq!(first, again);
    assert_identical(&fb, &image, (TEST, "still"), "nothing moved");
    // Each kind of change shows in the next frame, exactly as a fresh render would.
    let changes: [&dyn Fn(&mut World); 4] = [
        &|w| *w.get::<&mut ShadingMode>(e).unwrap() = ShadingMode::Flat,
        &|w| w.get::<&mut Material>(e).unwrap().color = Vec3::new(1.0, 0.2, 0.2),
        &|w| {
            for l in w.query_mut::<&mut Light>() {
                *l = Light::directional(Vec3::new(1.0, 0.0, 1.0));
            }
        },
        &|w| w.get::<&mut Transform>(e).unwrap().translation.x = 0.3,
    ];
    for (k, change) in changes.iter().enumerate() {
        change(&mut world);
        let before = fb.clone();
        r.render(&mut world, &mut fb).unwrap();
        let mut fresh = Framebuffer::new(160, 120).unwrap();
        Renderer::new().render(&mut world, &mut fresh).unwrap();
        assert_identical(
            &fb,
            &fresh,
            (TEST, &format!("change-{k}")),
            format_args!("change {k} rendered stale"),
        );
        assert!(frames_differ(&fb, &before), "change {k} did nothing");
    }
}

#[test]
fn identical_images_when_the_vertex_work_is_split_too() {
    // 256x128: 32 514 vertices and 65 024 faces, enough for the per-vertex and per-face
    // systems to split their work across threads.
    for mode in ShadingMode::ALL {
        let opts = SceneOptions {
            mode,
            frame: 5.0,
            ..Default::default()
        };
        let (mut world, _) = scene::seed(256, 128, &opts).unwrap();
        let mut one = Renderer::new();
        let mut fb = Framebuffer::new(320, 240).unwrap();
        let a = one.render(&mut world, &mut fb).unwrap();
        for threads in [2, 3] {
            let mut r = Renderer::builder().threads(threads).build().unwrap();
            let mut fb2 = Framebuffer::new(320, 240).unwrap();
            let b = r.render(&mut world, &mut fb2).unwrap();
            assert_identical(
                &fb2,
                &fb,
                (TEST, &format!("vertex-split-{mode}-{threads}")),
                format_args!("{mode}: {threads} threads differ"),
            );
            assert_eq!(a, b, "{mode}: {threads} threads count differently");
        }
    }
}

#[test]
fn masked_row_writers_change_nothing() {
    // The masked (AVX2) row writers against the span writers, pixel for pixel and count
    // for count: every mode, orthographic and perspective, one convex mesh (no depth
    // buffer) and two overlapping ones (depth-tested), a mesh cut by the near plane and
    // the image edges, odd sizes, and several threads. On a CPU without AVX2 both
    // renderers take the span writers and the test still passes, proving nothing more.
    for mode in ShadingMode::ALL {
        for persp in [false, true] {
            for (slices, stacks, w, h, dx) in [
                (128, 64, 333, 247, 0.0),
                (20, 10, 64, 17, 0.9),
                (256, 128, 97, 401, -0.6),
            ] {
                for overlap in [false, true] {
                    let opts = SceneOptions {
                        mode,
                        frame: 11.0,
                        ..Default::default()
                    };
                    let (mut world, e) = scene::seed(slices, stacks, &opts).unwrap();
                    world.get::<&mut Transform>(e).unwrap().translation.x = dx;
                    if overlap {
                        world.spawn((
                            MeshRef::new(Mesh::uv_sphere(24, 12).unwrap()),
                            Transform {
                                translation: DVec3::new(0.4, 0.2, 0.6),
                                scale: Vec3::splat(0.6),
                                ..Default::default()
                            },
                            Material::default(),
                            mode,
                        ));
                    }
                    if persp {
                        for cam in world.query_mut::<&mut Camera>() {
                            cam.projection = Projection::Perspective { fov: 1.1 };
                            // Close enough that the near plane cuts the sphere (its nearest
                            // point is 0.5 away) and the image edges cut it too.
                            cam.position.z = 1.5;
                            cam.near = 0.6;
                        }
                    }
                    for threads in [1, 3] {
                        let mut spans = Renderer::builder()
                            .threads(threads)
                            .masked_rows(false)
                            .build()
                            .unwrap();
                        let (reference, written) = frame(&mut world, &mut spans, w, h);
                        let mut masked = Renderer::builder().threads(threads).build().unwrap();
                        let (image, n) = frame(&mut world, &mut masked, w, h);
                        let case = format!(
                            "{mode} persp {persp} overlap {overlap} {slices}x{stacks} {w}x{h} threads {threads}"
                        );
                        assert!(written > 0, "{case}: nothing drawn");
                        assert_eq!(n, written, "{case}");
                        assert_identical(
                            &image,
                            &reference,
                            (TEST, &format!("masked-{case}")),
                            format_args!("{case}: images differ"),
                        );
                    }
                }
            }
        }
    }
}

#[test]
fn a_renderer_that_joins_the_callers_thread_gives_the_same_frames() {
    // On a thread of its own, since the thread stays in the renderer's pool.
    std::thread::spawn(|| {
        let (mut world, _) = scene::seed(96, 48, &SceneOptions::default()).unwrap();
        let (reference, written) = frame(&mut world, &mut Renderer::new(), 211, 157);
        // The first joins this thread; the second finds it taken and starts its own.
        let mut first = Renderer::builder()
            .threads(2)
            .join_calling_thread(true)
            .build()
            .unwrap();
        let mut second = Renderer::builder()
            .threads(3)
            .join_calling_thread(true)
            .build()
            .unwrap();
        assert_eq!((first.threads(), second.threads()), (2, 3));
        for r in [&mut first, &mut second] {
            for _ in 0..3 {
                let (image, n) = frame(&mut world, r, 211, 157);
                let threads = r.threads();
                assert_identical(
                    &image,
                    &reference,
                    (TEST, &format!("joined-{threads}-threads")),
                    format_args!("joined, {threads} threads"),
                );
                assert_eq!(n, written);
            }
        }
        drop(first);
        // Still usable once the pool it joined is gone.
        let (image, _) = frame(&mut world, &mut second, 211, 157);
        assert_identical(
            &image,
            &reference,
            (TEST, "joined-pool-gone"),
            "once the joined pool is gone",
        );
    })
    .join()
    .unwrap();
}
