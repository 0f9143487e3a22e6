//! Criterion benchmarks of the rasterizer (issue 5).
//!
//! * `{mode}/{W}x{H}/{N}tris`: whole frames of the seed scene (the spin advanced
//!   by 1/60 s each frame) for every shading mode × {640x480, 1920x1080} × spheres
//!   {16x8, 32x16, 128x64, 512x256};
//! * `floor/{W}x{H}/{N}px`: the memory floor of that size and sphere: clearing colour
//!   and depth, then storing one colour and one depth for as many pixels as the frame
//!   writes (`N`, the gouraud frame's `pixels_written`);
//! * `stage/{mode}/{W}x{H}/{N}tris/{stage}`: the systems on their own, on a world
//!   already rendered once: `transform` (rotation and the per-entity matrices, normal
//!   matrix included), `culling`, `vertices` (the per-vertex normal transformation),
//!   `shading`, `fill` (clear + fill);
//! * `only/{item}/{with,without}`: each piece of "only the work the scene needs", with
//!   and without it, at 1920x1080 with the 128x64 sphere (the images are the same, see
//!   `tests/determinism.rs`): `depth` (no depth buffer for one convex mesh), `clear`
//!   (only the rectangle the last frame wrote is cleared), `reuse` (an entity that did
//!   not move is not re-transformed or re-shaded), `specular` (Phong with `ks = 0`
//!   does no specular work, against the lecture's `ks = 0.7`). The vertex normals that
//!   flat shading skips show in `stage/flat/…/vertices` against `stage/gouraud/…`.
//!   The `only … with/without` lines printed after the run give each pair's ratio;
//! * `step/{item}/{with,without}`: speed steps that change no pixel, the same way:
//!   `masked-rows/{gouraud,phong}` (the AVX2 masked row writers against the span
//!   writers; equal on a CPU without AVX2), `band-shares` (two threads, the bands'
//!   shares of the work learnt from their times, against even shares of the estimated
//!   work) and `callers-thread` (two threads, the caller's among them, against a pool
//!   of two that the caller waits on).
//!
//! Every benchmark is timed with `iter_custom`; this binary keeps criterion's samples
//! and, after the run, prints each result as a ratio to the floor of its size and sphere
//! measured in the same run (`ratio to floor` lines). Buffers and worlds are made
//! outside the timed loops.
//!
//! Short settings are the default (10 samples, 1 s warm-up, 2 s measurement; the whole
//! grid takes about four minutes on two cores); criterion's own options override them,
//! e.g. `cargo bench --bench frames -- --measurement-time 5 '^gouraud/'`.

use criterion::Criterion;
use phong_raster::components::ShadingMode;
use phong_raster::framebuffer::Framebuffer;
use phong_raster::internals::raster::Scissor;
use phong_raster::internals::systems::{self, fill::Band};
use phong_raster::internals::Rect;
use phong_raster::internals::{buffers_mut, frame_context};
use phong_raster::render::Renderer;
use phong_raster::scene::{self, SceneOptions};
use phong_raster::FrameStats;
use std::collections::BTreeMap;
use std::hint::black_box;
use std::time::{Duration, Instant};

const SIZES: [(u32, u32); 2] = [(640, 480), (1920, 1080)];
const SPHERES: [(u32, u32); 4] = [(16, 8), (32, 16), (128, 64), (512, 256)];
/// The (size, sphere) pairs whose stages are timed on their own.
const STAGE_CONFIGS: [Key; 2] = [((640, 480), (128, 64)), ((1920, 1080), (512, 256))];
const DT: f32 = 1.0 / 60.0;
const DEFAULT_SAMPLES: usize = 10;

/// A workload: (image size, sphere slices × stacks).
type Key = ((u32, u32), (u32, u32));

/// Criterion's samples of each benchmark that ran, as (iterations, total time).
#[derive(Default)]
struct Ledger {
    samples: BTreeMap<String, Vec<(u64, Duration)>>,
    /// Floor benchmark name per (size, sphere).
    floors: BTreeMap<Key, String>,
    /// (benchmark, its (size, sphere)) in run order.
    order: Vec<(String, Key)>,
    sample_size: usize,
}

impl Ledger {
    /// Times `routine(iters)` under criterion as `name`, keeping the samples.
    fn bench(&mut self, c: &mut Criterion, name: &str, key: Key, mut routine: impl FnMut(u64)) {
        let mut record: Vec<(u64, Duration)> = Vec::new();
        c.bench_function(name, |b| {
            b.iter_custom(|iters| {
                let t0 = Instant::now();
                routine(iters);
                let d = t0.elapsed();
                record.push((iters, d));
                d
            })
        });
        if !record.is_empty() {
            // The warm-up calls come first; the last `sample_size` calls are the samples.
            let keep = record.len().min(self.sample_size);
            let tail = record.split_off(record.len() - keep);
            self.samples.insert(name.to_string(), tail);
            self.order.push((name.to_string(), key));
        }
    }

    /// Median over the samples of the time per iteration, in nanoseconds.
    fn ns(&self, name: &str) -> Option<f64> {
        let s = self.samples.get(name)?;
        let mut v: Vec<f64> = s.iter().map(|(n, d)| d.as_secs_f64() * 1e9 / *n as f64).collect();
        v.sort_by(f64::total_cmp);
        let n = v.len();
        (n > 0).then(|| {
            if n % 2 == 1 {
                v[n / 2]
            } else {
                0.5 * (v[n / 2 - 1] + v[n / 2])
            }
        })
    }

    /// The `{only,step}/{item}/with` benchmarks against their `without`, from this run.
    fn print_pairs(&self) {
        for (name, _) in &self.order {
            let Some((group, item)) = name
                .strip_suffix("/with")
                .and_then(|n| n.split_once('/'))
                .filter(|(g, _)| matches!(*g, "only" | "step"))
            else {
                continue;
            };
            let without = format!("{group}/{item}/without");
            if let (Some(a), Some(b)) = (self.ns(name), self.ns(&without)) {
                println!(
                    "{group} {item:<16} with {:>8.1} us, without {:>8.1} us: {:.2}x as fast with it",
                    a / 1e3,
                    b / 1e3,
                    b / a
                );
            }
        }
    }

    fn print_ratios(&self) {
        println!("\nratio to floor (median of criterion's samples in this run; floor = clear + one-colour store of the same pixel count):");
        for (name, key) in &self.order {
            if name.starts_with("floor/") {
                continue;
            }
            let (Some(t), Some(floor_name)) = (self.ns(name), self.floors.get(key)) else {
                continue;
            };
            match self.ns(floor_name) {
                Some(f) if f > 0.0 => println!(
                    "ratio to floor  {name:<44} {:>10.1} us  / {floor_name:<26} {:>8.1} us  = {:>8.3}x",
                    t / 1e3,
                    f / 1e3,
                    t / f
                ),
                _ => println!(
                    "ratio to floor  {name:<44} {:>10.1} us  (floor {floor_name} not run: widen the filter)",
                    t / 1e3
                ),
            }
        }
    }
}

fn world(mode: ShadingMode, (slices, stacks): (u32, u32)) -> hecs::World {
    let opts = SceneOptions {
        mode,
        ..Default::default()
    };
    scene::seed(slices, stacks, &opts).expect("valid sphere").0
}

fn frames(c: &mut Criterion, ledger: &mut Ledger) {
    for size in SIZES {
        for sphere in SPHERES {
            let key = (size, sphere);
            // The floor's pixel count: what the gouraud frame writes.
            let mut fb = Framebuffer::new(size.0, size.1).expect("size");
            let mut w = world(ShadingMode::Gouraud, sphere);
            let stats = Renderer::new().render(&mut w, &mut fb).expect("render");
            let pixels = stats.pixels_written as usize;
            let floor_name = format!("floor/{}x{}/{}px", size.0, size.1, pixels);
            ledger.floors.insert(key, floor_name.clone());
            ledger.bench(c, &floor_name, key, |iters| {
                for _ in 0..iters {
                    fb.clear(0);
                    let (color, depth) = buffers_mut(&mut fb);
                    let mut left = pixels;
                    while left > 0 {
                        let m = left.min(color.len());
                        color[..m].fill(0x0000_ffff);
                        depth[..m].fill(0.5);
                        left -= m;
                    }
                    black_box(&mut *color);
                    black_box(&mut *depth);
                }
            });
            for mode in ShadingMode::ALL {
                let mut w = world(mode, sphere);
                let mut renderer = Renderer::new();
                let tris = renderer.render(&mut w, &mut fb).expect("render").triangles_in;
                let name = format!("{mode}/{}x{}/{tris}tris", size.0, size.1);
                ledger.bench(c, &name, key, |iters| {
                    for _ in 0..iters {
                        let s = renderer.frame(&mut w, DT, &mut fb).expect("render");
                        black_box(s);
                    }
                    black_box(fb.color());
                });
            }
        }
    }
}

fn stages(c: &mut Criterion, ledger: &mut Ledger) {
    for (size, sphere) in STAGE_CONFIGS {
        let key = (size, sphere);
        for mode in ShadingMode::ALL {
            let mut fb = Framebuffer::new(size.0, size.1).expect("size");
            let mut w = world(mode, sphere);
            // One full frame attaches the working sets (`RenderCache`) and fills them.
            let tris = Renderer::new()
                .render(&mut w, &mut fb)
                .expect("render")
                .triangles_in;
            let ctx = frame_context(&w, size.0, size.1).expect("camera");
            let base = format!("stage/{mode}/{}x{}/{tris}tris", size.0, size.1);
            ledger.bench(c, &format!("{base}/transform"), key, |iters| {
                for _ in 0..iters {
                    let mut stats = FrameStats::default();
                    systems::rotation::run(&mut w, DT);
                    systems::transform::run(&mut w, &ctx, &mut stats);
                    black_box(stats);
                }
            });
            ledger.bench(c, &format!("{base}/culling"), key, |iters| {
                for _ in 0..iters {
                    let mut stats = FrameStats::default();
                    systems::back_faces::run(&mut w, false, &mut stats);
                    black_box(stats);
                }
            });
            ledger.bench(c, &format!("{base}/vertices"), key, |iters| {
                for _ in 0..iters {
                    systems::normals::run(&mut w, &ctx);
                }
            });
            ledger.bench(c, &format!("{base}/shading"), key, |iters| {
                for _ in 0..iters {
                    systems::shading::run(&mut w, &ctx);
                }
            });
            ledger.bench(c, &format!("{base}/fill"), key, |iters| {
                for _ in 0..iters {
                    let mut stats = FrameStats::default();
                    fb.clear(0);
                    let (width, height) = (fb.width() as usize, fb.height() as usize);
                    let (color, depth) = buffers_mut(&mut fb);
                    let mut band = Band {
                        color,
                        depth,
                        scissor: Scissor {
                            width,
                            row0: 0,
                            row1: height,
                        },
                        touched: Rect::EMPTY,
                        aa: None,
                        clear: None,
                    };
                    systems::fill::run(&w, &ctx, &mut band, &mut stats);
                    black_box(stats);
                }
            });
        }
    }
}

/// The with/without pairs of "only the work the scene needs" (see the module doc).
fn only(c: &mut Criterion, ledger: &mut Ledger) {
    let key = ((1920, 1080), (128, 64));
    let mut fb = Framebuffer::new(1920, 1080).expect("size");
    let mut pair =
        |ledger: &mut Ledger, item: &str, with: bool, mut run: Box<dyn FnMut(&mut Framebuffer)>| {
            let name = format!("only/{item}/{}", if with { "with" } else { "without" });
            run(&mut fb);
            ledger.bench(c, &name, key, |iters| {
                for _ in 0..iters {
                    run(&mut fb);
                }
                black_box(fb.color());
            });
        };
    for skip in [true, false] {
        let (mut w, mut r) = (world(ShadingMode::Gouraud, (128, 64)), Renderer::new());
        r.set_skip_depth_when_convex(skip);
        pair(
            ledger,
            "depth",
            skip,
            Box::new(move |fb| drop(black_box(r.frame(&mut w, DT, fb)))),
        );
    }
    for dirty_only in [true, false] {
        let (mut w, mut r) = (world(ShadingMode::Gouraud, (128, 64)), Renderer::new());
        pair(
            ledger,
            "clear",
            dirty_only,
            Box::new(move |fb| {
                if !dirty_only {
                    fb.clear(0);
                }
                drop(black_box(r.frame(&mut w, DT, fb)));
            }),
        );
    }
    for still in [true, false] {
        let (mut w, mut r) = (world(ShadingMode::Gouraud, (128, 64)), Renderer::new());
        let dt = if still { 0.0 } else { DT };
        pair(
            ledger,
            "reuse",
            still,
            Box::new(move |fb| drop(black_box(r.frame(&mut w, dt, fb)))),
        );
    }
    for ks0 in [true, false] {
        let mut opts = SceneOptions {
            mode: ShadingMode::Phong,
            ..Default::default()
        };
        if ks0 {
            opts.material.ks = 0.0;
        }
        let mut w = scene::seed(128, 64, &opts).expect("valid sphere").0;
        let mut r = Renderer::new();
        pair(
            ledger,
            "specular",
            ks0,
            Box::new(move |fb| drop(black_box(r.frame(&mut w, DT, fb)))),
        );
    }
}

/// The with/without pairs of the speed steps that change no pixel (see the module doc).
fn steps(c: &mut Criterion, ledger: &mut Ledger) {
    let key = ((1920, 1080), (128, 64));
    let mut fb = Framebuffer::new(1920, 1080).expect("size");
    // Times `r`'s frames of a fresh world in `mode` as `step/{item}/{with|without}`, after
    // `settle` untimed frames.
    let mut pair = |ledger: &mut Ledger, item: &str, with: bool, mode, r: &mut Renderer, settle: usize| {
        let mut w = world(mode, (128, 64));
        let name = format!("step/{item}/{}", if with { "with" } else { "without" });
        for _ in 0..settle {
            drop(black_box(r.frame(&mut w, DT, &mut fb)));
        }
        ledger.bench(c, &name, key, |iters| {
            for _ in 0..iters {
                drop(black_box(r.frame(&mut w, DT, &mut fb)));
            }
            black_box(fb.color());
        });
    };
    for (item, mode) in [
        ("masked-rows/gouraud", ShadingMode::Gouraud),
        ("masked-rows/phong", ShadingMode::Phong),
    ] {
        for with in [true, false] {
            let mut r = Renderer::new();
            r.set_masked_rows(with);
            pair(ledger, item, with, mode, &mut r, 1);
        }
    }
    // One renderer that joins this thread to its pool (a thread joins one pool only),
    // for both band-shares runs and the callers-thread run with it; 60 frames let the
    // shares settle (or be reset to even ones).
    let mut joined = Renderer::builder()
        .threads(2)
        .join_calling_thread(true)
        .build()
        .expect("a thread pool");
    for with in [true, false] {
        joined.set_adaptive_bands(with);
        pair(ledger, "band-shares", with, ShadingMode::Gouraud, &mut joined, 60);
    }
    joined.set_adaptive_bands(true);
    let mut apart = Renderer::builder().threads(2).build().expect("a thread pool");
    pair(
        ledger,
        "callers-thread",
        true,
        ShadingMode::Gouraud,
        &mut joined,
        60,
    );
    pair(
        ledger,
        "callers-thread",
        false,
        ShadingMode::Gouraud,
        &mut apart,
        60,
    );
}

/// `--sample-size N` from the command line, if given (criterion reads it too).
fn sample_size_arg() -> usize {
    let args: Vec<String> = std::env::args().collect();
    args.iter()
        .enumerate()
        .find_map(|(i, a)| {
            a.strip_prefix("--sample-size=")
                .map(str::to_string)
                .or_else(|| (a == "--sample-size").then(|| args.get(i + 1).cloned()).flatten())
        })
        .and_then(|v| v.parse().ok())
        .unwrap_or(DEFAULT_SAMPLES)
}

fn main() {
    let mut c = Criterion::default()
        .sample_size(DEFAULT_SAMPLES)
        .warm_up_time(Duration::from_secs(1))
        .measurement_time(Duration::from_secs(2))
        .without_plots()
        .configure_from_args();
    let mut ledger = Ledger {
        sample_size: sample_size_arg(),
        ..Default::default()
    };
    frames(&mut c, &mut ledger);
    stages(&mut c, &mut ledger);
    only(&mut c, &mut ledger);
    steps(&mut c, &mut ledger);
    c.final_summary();
    ledger.print_ratios();
    ledger.print_pairs();
}
