//! The systems of a frame one by one, each behind its own non-inlined function, so that
//! `valgrind --tool=callgrind` (inclusive cost per `stage_*` function) or `perf` gives
//! what each stage costs per input triangle and per written pixel (issue 16, point 1).
//! The frames are those of `bench` (the seed scene's spin advanced 1/60 s a frame, one
//! thread, one sample per pixel), the systems called in the renderer's order; the
//! image is cleared whole each frame (the renderer clears only what the last frame
//! wrote), which is the `stage_clear` line.
//!
//! ```sh
//! cargo build --release --example stage_profile
//! valgrind --tool=callgrind --callgrind-out-file=cg.out \
//!     target/release/examples/stage_profile --slices 512 --stacks 256 --frames 5
//! callgrind_annotate --inclusive=yes cg.out | grep stage_
//! target/release/examples/stage_profile --obj bunny.obj --frames 5
//! ```
//!
//! Arguments: `--obj FILE` (else the UV sphere of `--slices`, `--stacks`, 512x256 by
//! default), `--size WxH` (640x480), `--mode flat|gouraud|phong` (gouraud), `--frames N`
//! (5, after one untimed frame), `--threads N` (1: the per-vertex and per-face systems
//! on a pool of N threads, in parallel chunks as the renderer runs them, each frame in
//! one entry into the pool as the renderer's; the fill stays on one thread). After the
//! stages, each frame also fills the top and bottom halves of the image as two bands
//! and a band of one row, one after the other on this thread (`fill top`, `fill
//! bottom`, `fill 1 row`: what the renderer's bands cost, and what each band pays for
//! walking the face list whatever its rows). Prints the frame's counts and the mean time of each
//! stage (one run: for shares, not for A/B comparisons).
//!
//! With an entry into the pool per stage (before 2026-12-21), each stage also timed the
//! pool's wake-up, and two threads showed no gain at all (the 512x256 sphere's back
//! faces 0.86 → 1.11 ms); with one entry per frame, 0.75 → 0.46 ms.

use phong_raster::components::{ShadingMode, Spin, Transform};
use phong_raster::framebuffer::Framebuffer;
use phong_raster::internals::raster::Scissor;
use phong_raster::internals::systems::{self, fill::Band, FrameContext};
use phong_raster::internals::{buffers_mut, frame_context, Rect};
use phong_raster::render::Renderer;
use phong_raster::scene::file::Scene;
use phong_raster::scene::{MaterialOverride, SceneOptions};
use phong_raster::{FrameStats, RenderCache};
use std::hint::black_box;
use std::time::Instant;

const DT: f32 = 1.0 / 60.0;

fn arg<T: std::str::FromStr>(args: &[String], name: &str) -> Option<T> {
    let at = args.iter().position(|a| a == name)?;
    args.get(at + 1)?.parse().ok()
}

#[inline(never)]
fn stage_rotation(w: &mut hecs::World) {
    systems::rotation::run(w, DT);
}

#[inline(never)]
fn stage_transform(w: &mut hecs::World, ctx: &FrameContext, stats: &mut FrameStats) {
    systems::transform::run(w, ctx, stats);
}

#[inline(never)]
fn stage_back_faces(w: &mut hecs::World, parallel: bool, stats: &mut FrameStats) {
    systems::back_faces::run(w, parallel, stats);
}

#[inline(never)]
fn stage_normals(w: &mut hecs::World, ctx: &FrameContext) {
    systems::normals::run(w, ctx);
}

#[inline(never)]
fn stage_view_volume(w: &mut hecs::World, ctx: &FrameContext, stats: &mut FrameStats) {
    systems::view_volume::run(w, ctx, stats);
}

#[inline(never)]
fn stage_shading(w: &mut hecs::World, ctx: &FrameContext) {
    systems::shading::run(w, ctx);
}

#[inline(never)]
fn stage_clear(fb: &mut Framebuffer) {
    fb.clear(0);
}

#[inline(never)]
fn stage_fill(w: &hecs::World, ctx: &FrameContext, fb: &mut Framebuffer, depth: bool, s: &mut FrameStats) {
    let height = fb.height() as usize;
    fill_rows(w, ctx, fb, depth, [0, height], s);
}

/// The fill of rows `row0..row1` alone, as one band of the renderer fills them.
fn fill_rows(
    w: &hecs::World,
    ctx: &FrameContext,
    fb: &mut Framebuffer,
    depth: bool,
    [row0, row1]: [usize; 2],
    stats: &mut FrameStats,
) {
    let width = fb.width() as usize;
    let (color, d) = buffers_mut(fb);
    let mut band = Band {
        color: &mut color[row0 * width..row1 * width],
        depth: if depth {
            &mut d[row0 * width..row1 * width]
        } else {
            &mut []
        },
        scissor: Scissor { width, row0, row1 },
        touched: Rect::EMPTY,
        aa: None,
        clear: None,
    };
    systems::fill::run(w, ctx, &mut band, stats);
}

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let (slices, stacks) = (
        arg(&args, "--slices").unwrap_or(512),
        arg(&args, "--stacks").unwrap_or(256),
    );
    let frames: u32 = arg(&args, "--frames").unwrap_or(5);
    let size: String = arg(&args, "--size").unwrap_or_else(|| "640x480".into());
    let threads: usize = arg(&args, "--threads").unwrap_or(1);
    // With one thread the stages run on this one (as the renderer runs them), so that
    // callgrind's inclusive cost of each `stage_*` function is all of its work.
    let pool = (threads > 1).then(|| {
        rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .expect("a thread pool")
    });
    let install = |f: &mut (dyn FnMut() + Send)| match &pool {
        Some(pool) => pool.install(f),
        None => f(),
    };
    let (width, height) = size
        .split_once('x')
        .and_then(|(a, b)| Some((a.parse().ok()?, b.parse().ok()?)))
        .expect("--size WxH");
    let mode = match arg::<String>(&args, "--mode").as_deref() {
        Some("flat") => ShadingMode::Flat,
        Some("phong") => ShadingMode::Phong,
        _ => ShadingMode::Gouraud,
    };
    let opts = SceneOptions {
        mode,
        ..Default::default()
    };
    let mut scene = match arg::<String>(&args, "--obj") {
        Some(path) => {
            let model = phong_raster::obj::load_obj_model(&path).expect("an OBJ model");
            Scene::model(&model.normalized(), &opts, &MaterialOverride::default())
        }
        None => Scene::seed(slices, stacks, &opts).expect("a sphere"),
    };
    scene.set_frame(0.0);
    let w = &mut scene.world;
    let mut fb = Framebuffer::new(width, height).expect("a size");
    // One frame through the renderer attaches the working sets and says whether the
    // frame depth-tests.
    let first = Renderer::new().frame(w, DT, &mut fb).expect("a frame");
    let depth = first.depth_test;
    let spinning = w.query::<(&Spin, &Transform)>().iter().count();
    let mut times = [0.0f64; 11];
    let mut stats = FrameStats::default();
    let mut one_frame = || {
        let mut ctx = frame_context(w, width, height).expect("a camera");
        ctx.parallel = threads > 1;
        stats = FrameStats::default();
        let mut t = Instant::now();
        let mut lap = |k: usize| {
            let now = Instant::now();
            times[k] += (now - t).as_secs_f64() * 1e3;
            t = now;
        };
        stage_rotation(w);
        lap(0);
        stage_transform(w, &ctx, &mut stats);
        lap(1);
        stage_back_faces(w, ctx.parallel, &mut stats);
        lap(2);
        stage_normals(w, &ctx);
        lap(3);
        stage_view_volume(w, &ctx, &mut stats);
        lap(4);
        stage_shading(w, &ctx);
        lap(5);
        stage_clear(&mut fb);
        lap(6);
        stage_fill(w, &ctx, &mut fb, depth, &mut stats);
        lap(7);
        black_box(fb.color());
        // The fill in two even bands of rows, and in a band of one row (which walks
        // the face list and skips nearly every face: what each band pays whatever its
        // rows), each on this thread.
        let mut s = FrameStats::default();
        let (h, half) = (height as usize, height as usize / 2);
        fill_rows(w, &ctx, &mut fb, depth, [0, half], &mut s);
        lap(8);
        fill_rows(w, &ctx, &mut fb, depth, [half, h], &mut s);
        lap(9);
        fill_rows(w, &ctx, &mut fb, depth, [h - 1, h], &mut s);
        lap(10);
    };
    // The frame's stages in one entry into the pool, as the renderer runs them (an
    // entry per stage timed each pool's wake-up as well).
    for _ in 0..frames {
        install(&mut one_frame);
    }
    let drawn: usize = w.query::<&RenderCache>().iter().map(|_| 1).sum::<usize>();
    println!(
        "{width}x{height} {mode}, {} entities ({spinning} spinning, {drawn} drawn), depth test {depth}",
        stats.entities
    );
    println!(
        "triangles in {}, back {}, degenerate {}, outside {}, clipped {}, degenerate on screen {}, \
         empty {}, kept {}; pixels written {}",
        stats.triangles_in,
        stats.triangles_back,
        stats.triangles_degenerate,
        stats.triangles_outside,
        stats.triangles_clipped,
        stats.triangles_degenerate_screen,
        stats.triangles_empty,
        stats.triangles_front()
            - stats.triangles_outside
            - stats.triangles_degenerate_screen
            - stats.triangles_empty,
        stats.pixels_written
    );
    let names = [
        "rotation",
        "transform",
        "back_faces",
        "normals",
        "view_volume",
        "shading",
        "clear",
        "fill",
        "fill top",
        "fill bottom",
        "fill 1 row",
    ];
    let total: f64 = times[..8].iter().sum();
    for (k, (n, t)) in names.iter().zip(times).enumerate() {
        if k == 8 {
            println!(
                "{:>12}: {:.3} ms, {:.1} ns per input triangle",
                "total",
                total / f64::from(frames),
                total / f64::from(frames) * 1e6 / stats.triangles_in as f64
            );
        }
        let ms = t / f64::from(frames);
        println!(
            "{n:>12}: {ms:.3} ms, {:.1} ns per input triangle",
            ms * 1e6 / stats.triangles_in as f64
        );
    }
}
