//! Steady-state frames allocate nothing: a counting global allocator around the
//! renderer, after warm-up frames that size every buffer.

mod common;

use phong_raster::prelude::*;
use phong_raster::texture::{self, Filter, Texture};
use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;
use std::sync::atomic::{AtomicU64, Ordering};

struct Counting;

/// Allocations on every thread.
static ALLOCATIONS: AtomicU64 = AtomicU64::new(0);

thread_local! {
    /// Allocations on this thread (a const-initialised cell: reading it never allocates).
    static ON_THIS_THREAD: Cell<u64> = const { Cell::new(0) };
}

fn count() {
    ALLOCATIONS.fetch_add(1, Ordering::Relaxed);
    // `try_with`: a thread being torn down may still allocate.
    let _ = ON_THIS_THREAD.try_with(|c| c.set(c.get() + 1));
}

unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        count();
        unsafe { System.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        unsafe { System.dealloc(ptr, layout) }
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        count();
        unsafe { System.realloc(ptr, layout, new_size) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

/// Allocations during 200 steady-state frames: `(on every thread, on this thread)`.
fn allocations_over_frames(mode: ShadingMode, threads: usize, slices: u32, stacks: u32) -> (u64, u64) {
    allocations_with(mode, threads, slices, stacks, Samples::X1, false)
}

/// [`allocations_over_frames`] with anti-aliasing (`depth`: the depth test forced on, so
/// the per-sample storage; off, the coverage storage).
fn allocations_with(
    mode: ShadingMode,
    threads: usize,
    slices: u32,
    stacks: u32,
    samples: Samples,
    depth: bool,
) -> (u64, u64) {
    let opts = SceneOptions {
        mode,
        ..Default::default()
    };
    let (mut world, _) = scene::seed(slices, stacks, &opts).unwrap();
    let mut r = Renderer::builder()
        .threads(threads)
        .antialiasing(samples)
        .skip_depth_when_convex(!depth)
        .build()
        .unwrap();
    steady_frames(&mut world, &mut r)
}

/// [`allocations_over_frames`] for the seed and 24 small spheres around it, overlapping
/// (the depth test on).
fn allocations_many(mode: ShadingMode, threads: usize) -> (u64, u64) {
    let opts = SceneOptions {
        mode,
        ..Default::default()
    };
    let (mut world, _) = scene::seed(32, 16, &opts).unwrap();
    for k in 0..24 {
        let a = k as f64 * std::f64::consts::TAU / 24.0;
        world.spawn((
            MeshRef::new(Mesh::uv_sphere(12, 6).unwrap()),
            Transform {
                translation: DVec3::new(0.8 * a.cos(), 0.8 * a.sin(), 0.3),
                scale: Vec3::splat(0.2),
                ..Default::default()
            },
            Material::default(),
            mode,
        ));
    }
    let mut r = Renderer::builder().threads(threads).build().unwrap();
    steady_frames(&mut world, &mut r)
}

/// One test in this binary, so the test harness allocates nothing (no other test's
/// output) while frames are counted.
#[test]
fn steady_state_frames_allocate_nothing() {
    // Single-threaded first: a dropped thread pool's workers may still be winding down
    // (and freeing) while the next measurement runs. On one thread the renderer does
    // all its work on this thread, so this thread's count is the renderer's; the count
    // over all threads also holds the test harness's own thread, which can be setting
    // up its wait for this test while the first frames run (seen once in CI: 4).
    for mode in ShadingMode::ALL {
        for (s, t) in [(32, 16), (128, 64)] {
            let (_, n) = allocations_over_frames(mode, 1, s, t);
            assert_eq!(n, 0, "{mode} {s}x{t}: {n} allocations in 200 frames");
        }
    }
    // Anti-aliased (issue 14): both storages, allocated by the first frames and reused.
    for mode in ShadingMode::ALL {
        for samples in [Samples::X4, Samples::X16] {
            for depth in [false, true] {
                let (_, n) = allocations_with(mode, 1, 48, 24, samples, depth);
                assert_eq!(
                    n, 0,
                    "{mode} N={samples} depth {depth}: {n} allocations in 200 frames"
                );
            }
        }
    }
    for mode in ShadingMode::ALL {
        // 256x128 also splits the per-vertex work across the threads. The renderer
        // itself allocates nothing here either, but rayon's work-stealing deques resize
        // now and then (measured: 6 allocations in 200 frames); what must not happen is
        // an allocation per frame or per band, which would give 200 or more.
        for (s, t) in [(32, 16), (256, 128)] {
            let (n, _) = allocations_over_frames(mode, 2, s, t);
            assert!(
                n < 20,
                "{mode} {s}x{t}: {n} allocations in 200 frames on 2 threads"
            );
        }
    }
    // Many entities (the systems' per-entity loop spread across the threads): on one
    // thread none at all, on two no more than rayon's own deques above.
    for mode in ShadingMode::ALL {
        let (_, n) = allocations_many(mode, 1);
        assert_eq!(n, 0, "{mode}, 25 entities: {n} allocations in 200 frames");
        let (n, _) = allocations_many(mode, 2);
        assert!(
            n < 20,
            "{mode}, 25 entities: {n} allocations in 200 frames on 2 threads"
        );
    }
    // With an error budget (issue 13): the level-of-detail system chooses every frame,
    // and a steady view (the seed spins in place) keeps its level, so nothing is built.
    for e in [0.3, 1.0, 3.0] {
        let (world, _) = scene::seed(128, 64, &SceneOptions::default()).unwrap();
        let n = allocations_with_budget(world, e);
        assert_eq!(n, 0, "budget {e}: {n} allocations in 200 frames");
    }
    // Textured entities (issue 15): every mode and filter (trilinear reads the mip
    // chain, built once with the texture), orthographic and in perspective.
    let tex = texture::smooth(64, 32).unwrap();
    for mode in ShadingMode::ALL {
        for filter in Filter::ALL {
            for persp in [false, true] {
                let n = allocations_textured(mode, Texture::new(tex.clone(), filter), persp);
                assert_eq!(
                    n, 0,
                    "textured {mode} {filter} perspective {persp}: {n} allocations in 200 frames"
                );
            }
        }
    }
    // A model under a budget (issue 13): its coarser levels are built once (in the
    // warm-up frames) and the level chosen for a steady view is kept.
    if let Some(dir) = common::models_dir("no_alloc") {
        let mesh = MeshRef::new(
            Mesh::from_obj_file(dir.join("stanford-bunny.obj"))
                .unwrap()
                .normalized(),
        );
        for e in [0.3, 3.0, 30.0] {
            let (world, ent) = scene::model(Mesh::uv_sphere(4, 2).unwrap(), &SceneOptions::default());
            *world.get::<&mut MeshRef>(ent).unwrap() = mesh.clone();
            let n = allocations_with_budget(world, e);
            assert_eq!(n, 0, "bunny, budget {e}: {n} allocations in 200 frames");
        }
    }
}

/// Allocations on this thread during 200 steady frames of the seed sphere (64x32, with
/// texture coordinates) textured with `tex` in `mode`, seen by the seed's camera or
/// (`perspective`) a perspective one.
fn allocations_textured(mode: ShadingMode, tex: Texture, perspective: bool) -> u64 {
    let opts = SceneOptions {
        mode,
        ..Default::default()
    };
    let (mut world, e) = scene::seed(3, 2, &opts).unwrap();
    let mesh = MeshRef::new(Mesh::uv_sphere_textured(64, 32).unwrap());
    world.insert(e, (mesh, tex)).unwrap();
    if perspective {
        common::perspective(&mut world);
    }
    steady_frames(&mut world, &mut Renderer::new()).1
}

/// Allocations during 200 frames, after 20 that size every buffer: `(on every thread,
/// on this thread)`.
fn steady_frames(world: &mut World, r: &mut Renderer) -> (u64, u64) {
    let mut fb = Framebuffer::new(320, 240).unwrap();
    for _ in 0..20 {
        r.frame(world, 1.0 / 60.0, &mut fb).unwrap();
    }
    let before = (
        ALLOCATIONS.load(Ordering::Relaxed),
        ON_THIS_THREAD.with(Cell::get),
    );
    for _ in 0..200 {
        r.frame(world, 1.0 / 60.0, &mut fb).unwrap();
    }
    (
        ALLOCATIONS.load(Ordering::Relaxed) - before.0,
        ON_THIS_THREAD.with(Cell::get) - before.1,
    )
}

/// Allocations on this thread during 200 steady frames of `world` with a budget of `e`.
fn allocations_with_budget(mut world: World, e: f32) -> u64 {
    phong_raster::lod::apply_budget(&mut world, phong_raster::budget::Budget::new(e, 0.5).unwrap());
    steady_frames(&mut world, &mut Renderer::new()).1
}
