//! The same frame, pixel for pixel, whatever the thread count and whether or not the
//! depth buffer is skipped for a convex mesh.

use glam::DVec3;
use phong_raster::components::{Material, MeshRef, ShadingMode, Transform};
use phong_raster::framebuffer::Framebuffer;
use phong_raster::mesh::Mesh;
use phong_raster::render::Renderer;
use phong_raster::scene::{self, SceneOptions};

fn frame(world: &mut hecs::World, r: &mut Renderer, w: u32, h: u32) -> (Vec<u32>, u64) {
    let mut fb = Framebuffer::new(w, h).unwrap();
    let stats = r.render(world, &mut fb).unwrap();
    (fb.color().to_vec(), stats.pixels_written)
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
                scale: glam::Vec3::splat(0.5),
                ..Default::default()
            },
            Material::default(),
            mode,
        ));
        let (reference, written) = frame(&mut world, &mut Renderer::new(), 333, 247);
        for threads in [2, 3, 4, 7] {
            let mut r = Renderer::with_threads(threads).unwrap();
            let (image, w) = frame(&mut world, &mut r, 333, 247);
            assert!(image == reference, "{mode}: {threads} threads differ");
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
        let mut with = Renderer::new();
        with.skip_depth_when_convex = false;
        let mut fb = Framebuffer::new(640, 480).unwrap();
        let a = with.render(&mut world, &mut fb).unwrap();
        let image = fb.color().to_vec();
        let b = Renderer::new().render(&mut world, &mut fb).unwrap();
        assert!(a.depth_test && !b.depth_test);
        assert!(fb.color() == &image[..], "{mode}");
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
        world.get::<&mut Transform>(e).unwrap().scale = glam::Vec3::splat(1.0 - 0.15 * k as f32);
        if k == 3 {
            *world.get::<&mut ShadingMode>(e).unwrap() = ShadingMode::Phong;
        }
        r.frame(&mut world, 0.05, &mut reused).unwrap();
        let mut fresh = Framebuffer::new(200, 150).unwrap();
        Renderer::new().render(&mut world, &mut fresh).unwrap();
        assert!(reused.color() == fresh.color(), "frame {k}");
    }
}

#[test]
fn a_still_entity_is_not_recomputed_but_changes_are_seen() {
    use phong_raster::components::Light;
    let (mut world, e) = scene::seed(32, 16, &SceneOptions::default()).unwrap();
    let mut r = Renderer::new();
    let mut fb = Framebuffer::new(160, 120).unwrap();
    let first = r.render(&mut world, &mut fb).unwrap();
    let image = fb.color().to_vec();
    // Nothing moved: same image, same counts.
    let again = r.render(&mut world, &mut fb).unwrap();
    assert_eq!(first, again);
    assert!(fb.color() == &image[..]);
    // Each kind of change shows in the next frame, exactly as a fresh render would.
    let changes: [&dyn Fn(&mut hecs::World); 4] = [
        &|w| *w.get::<&mut ShadingMode>(e).unwrap() = ShadingMode::Flat,
        &|w| w.get::<&mut Material>(e).unwrap().color = glam::Vec3::new(1.0, 0.2, 0.2),
        &|w| {
            for l in w.query_mut::<&mut Light>() {
                *l = Light::directional(glam::Vec3::new(1.0, 0.0, 1.0));
            }
        },
        &|w| w.get::<&mut Transform>(e).unwrap().translation.x = 0.3,
    ];
    for (k, change) in changes.iter().enumerate() {
        change(&mut world);
        let before = fb.color().to_vec();
        r.render(&mut world, &mut fb).unwrap();
        let mut fresh = Framebuffer::new(160, 120).unwrap();
        Renderer::new().render(&mut world, &mut fresh).unwrap();
        assert!(fb.color() == fresh.color(), "change {k} rendered stale");
        assert!(fb.color() != &before[..], "change {k} did nothing");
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
        let reference = fb.color().to_vec();
        for threads in [2, 3] {
            let mut r = Renderer::with_threads(threads).unwrap();
            let mut fb2 = Framebuffer::new(320, 240).unwrap();
            let b = r.render(&mut world, &mut fb2).unwrap();
            assert!(fb2.color() == &reference[..], "{mode}: {threads} threads differ");
            assert_eq!(a, b, "{mode}: {threads} threads count differently");
        }
    }
}
