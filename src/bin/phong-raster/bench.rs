//! Frame-time measurement: `phong-raster bench` renders one configuration frame after
//! frame (the spin advanced by 1/60 s each time, so no two frames are the same) and
//! prints the median and 95th-percentile frame times with the work counts of the frame.
//!
//! The statistics helpers ([`median`], [`percentile`], [`FrameTimes`]) and the timed
//! loop ([`time_frames`]) are shared with the trade study ([`crate::trade`]).

use crate::cli::SceneArgs;
use clap::Args;
use phong_raster::components::ShadingMode;
use phong_raster::framebuffer::Framebuffer;
use phong_raster::render::FrameStats;
use phong_raster::render::Renderer;
use serde::{Serialize, Serializer};
use std::io::IsTerminal;
use std::time::Instant;

/// The time step of the spin between timed frames, in seconds (60 frames a second).
pub const FRAME_DT: f32 = 1.0 / 60.0;

/// Options of `bench`.
#[derive(Debug, Clone, Args)]
pub struct BenchArgs {
    /// The scene.
    #[command(flatten)]
    pub scene: SceneArgs,
    /// Frames to time (after the warm-up), at least 1.
    #[arg(long, allow_negative_numbers = true, default_value_t = 200, value_parser = clap::value_parser!(u32).range(1..))]
    pub frames: u32,
    /// Frames rendered before timing starts (not timed).
    #[arg(long, default_value_t = 20)]
    pub warmup: u32,
    /// Time every shading mode (flat, gouraud, phong) instead of only `--mode`.
    #[arg(long)]
    pub all_modes: bool,
    /// Print one JSON object per configuration on stdout (one per line) instead of text.
    #[arg(long)]
    pub json: bool,
}

/// The median of `values` (the mean of the two middle values for an even count);
/// `NaN` when empty. The order of `values` does not matter; NaNs sort last.
pub fn median(values: &[f64]) -> f64 {
    let v = sorted(values);
    let n = v.len();
    match n {
        0 => f64::NAN,
        _ if n % 2 == 1 => v[n / 2],
        _ => 0.5 * (v[n / 2 - 1] + v[n / 2]),
    }
}

/// The `p`-th percentile (`0 < p ≤ 100`) of `values` by the nearest-rank method: the
/// smallest value with at least `p`% of the values at or below it, i.e. the
/// `⌈p/100 · n⌉`-th smallest. `NaN` when empty or `p` is out of range.
pub fn percentile(values: &[f64], p: f64) -> f64 {
    let v = sorted(values);
    if v.is_empty() || !(p > 0.0 && p <= 100.0) {
        return f64::NAN;
    }
    let rank = (p / 100.0 * v.len() as f64).ceil() as usize;
    v[rank.clamp(1, v.len()) - 1]
}

fn sorted(values: &[f64]) -> Vec<f64> {
    let mut v = values.to_vec();
    v.sort_by(|a, b| a.total_cmp(b));
    v
}

/// Frame times of one timed run, in milliseconds.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FrameTimes {
    /// Timed frames.
    pub frames: u32,
    /// Median frame time.
    pub median: f64,
    /// 95th percentile (nearest rank).
    pub p95: f64,
    /// Fastest frame.
    pub min: f64,
    /// Mean frame time.
    pub mean: f64,
}

impl FrameTimes {
    /// The summary of `ms`, frame times in milliseconds (at least one).
    pub fn from_ms(ms: &[f64]) -> FrameTimes {
        FrameTimes {
            frames: ms.len() as u32,
            median: median(ms),
            p95: percentile(ms, 95.0),
            min: ms.iter().copied().fold(f64::INFINITY, f64::min),
            mean: ms.iter().sum::<f64>() / ms.len() as f64,
        }
    }
}

/// Renders `warmup` untimed frames, then times `frames` frames of `world` into `fb`, the
/// spin advanced by [`FRAME_DT`] before each (`Renderer::frame`). `tick` is called after
/// every frame, warm-up included (for a progress bar). Returns the times and the work
/// counts of the last frame.
pub fn time_frames(
    world: &mut hecs::World,
    fb: &mut Framebuffer,
    renderer: &mut Renderer,
    warmup: u32,
    frames: u32,
    tick: impl FnMut(),
) -> Result<(FrameTimes, FrameStats), String> {
    time_frames_between(world, fb, renderer, warmup, frames, tick, || {})
}

/// [`time_frames`], calling `between` after every frame (warm-up included), outside
/// the timed part: for a baseline timed in step with the frames ([`ClearBaseline`]).
pub fn time_frames_between(
    world: &mut hecs::World,
    fb: &mut Framebuffer,
    renderer: &mut Renderer,
    warmup: u32,
    frames: u32,
    mut tick: impl FnMut(),
    mut between: impl FnMut(),
) -> Result<(FrameTimes, FrameStats), String> {
    if frames == 0 {
        return Err("the number of timed frames must be at least 1".into());
    }
    for _ in 0..warmup {
        renderer.frame(world, FRAME_DT, fb).map_err(|e| e.to_string())?;
        between();
        tick();
    }
    let mut ms = Vec::with_capacity(frames as usize);
    let mut stats = FrameStats::default();
    for _ in 0..frames {
        let t0 = Instant::now();
        stats = renderer.frame(world, FRAME_DT, fb).map_err(|e| e.to_string())?;
        ms.push(t0.elapsed().as_secs_f64() * 1e3);
        between();
        tick();
    }
    Ok((FrameTimes::from_ms(&ms), stats))
}

/// The memory floor a frame is compared with: filling a colour buffer of the frame's
/// size with one colour (what `Framebuffer::clear` does to the colour buffer), timed
/// once after every frame so that the frames and the floor see the same machine (a
/// shared machine's slow spells hit both, and their ratio stays put).
#[derive(Debug, Clone)]
pub struct ClearBaseline {
    /// The buffer filled: as large as the frame's colour buffer, and apart from it.
    color: Vec<u32>,
    /// Fills still to run untimed (one per warm-up frame).
    warmup: u32,
    /// Each timed fill's time, ms.
    ms: Vec<f64>,
}

impl ClearBaseline {
    /// A floor for colour buffers of `pixels` pixels, whose first `warmup` fills are
    /// not kept, with room for `runs` timings.
    pub fn new(pixels: usize, warmup: u32, runs: u32) -> Self {
        Self {
            color: vec![1; pixels],
            warmup,
            ms: Vec::with_capacity(runs as usize),
        }
    }

    /// Fills the whole buffer once, and keeps its time past the warm-up.
    pub fn time_one(&mut self) {
        let t0 = Instant::now();
        self.color.fill(0);
        std::hint::black_box(&self.color);
        let ms = t0.elapsed().as_secs_f64() * 1e3;
        match self.warmup {
            0 => self.ms.push(ms),
            _ => self.warmup -= 1,
        }
    }

    /// The median fill time, ms (NaN before any timing).
    pub fn median(&self) -> f64 {
        median(&self.ms)
    }
}

/// A progress bar of `len` frames on standard error, or `None` when it is not a
/// terminal (scripts, `--json` pipelines, CI).
pub fn progress(len: u64) -> Option<indicatif::ProgressBar> {
    if !std::io::stderr().is_terminal() {
        return None;
    }
    let bar = indicatif::ProgressBar::new(len);
    if let Ok(style) =
        indicatif::ProgressStyle::with_template("{msg} [{bar:40}] {pos}/{len} frames, eta {eta}")
    {
        bar.set_style(style.progress_chars("=> "));
    }
    Some(bar)
}

/// A per-frame callback that advances `bar`, if there is one.
pub fn tick(bar: &Option<indicatif::ProgressBar>) -> impl Fn() + Copy + '_ {
    move || {
        if let Some(bar) = bar {
            bar.inc(1);
        }
    }
}

/// Pixels of `color` that are not `background`: the covered pixels of a final image.
pub fn covered_pixels(color: &[u32], background: u32) -> u64 {
    color.iter().filter(|&&c| c & 0x00ff_ffff != background).count() as u64
}

/// One measured configuration of `bench`.
#[derive(Debug, Clone, PartialEq)]
pub struct BenchResult {
    /// Shading mode.
    pub mode: ShadingMode,
    /// Image width.
    pub width: u32,
    /// Image height.
    pub height: u32,
    /// What was drawn: `sphere 128x64` or the OBJ path.
    pub model: String,
    /// Warm-up frames.
    pub warmup: u32,
    /// Frame times.
    pub times: FrameTimes,
    /// Work counts of the last timed frame.
    pub stats: FrameStats,
    /// Non-background pixels of the last timed frame.
    pub covered: u64,
    /// Render threads.
    pub threads: usize,
    /// Anti-aliasing samples per pixel.
    pub samples: u32,
    /// The baseline of the same run: median time to fill the whole colour buffer of this
    /// size with one colour (`Framebuffer::clear` of the colour buffer alone), ms.
    pub clear_ms: f64,
}

impl BenchResult {
    /// Pixels written per covered pixel (`NaN` when nothing is covered).
    pub fn overdraw(&self) -> f64 {
        if self.covered == 0 {
            f64::NAN
        } else {
            self.stats.pixels_written as f64 / self.covered as f64
        }
    }

    /// The result as one line of JSON (see [`BenchJson`] for the fields).
    pub fn to_json(&self) -> String {
        // A struct of numbers and strings always serializes.
        serde_json::to_string(&self.json_record()).expect("a BenchJson always serializes")
    }

    /// The record that [`BenchResult::to_json`] writes.
    pub fn json_record(&self) -> BenchJson<'_> {
        BenchJson {
            mode: self.mode.name(),
            width: self.width,
            height: self.height,
            model: &self.model,
            triangles: self.stats.triangles_in,
            triangles_front: self.stats.triangles_front(),
            pixels_written: self.stats.pixels_written,
            pixels_covered: self.covered,
            overdraw: self.overdraw(),
            threads: self.threads,
            aa: self.samples,
            frames: self.times.frames,
            warmup: self.warmup,
            ms_median: self.times.median,
            ms_p95: self.times.p95,
            ms_min: self.times.min,
            ms_mean: self.times.mean,
            clear_ms: self.clear_ms,
            ratio_to_clear: self.times.median / self.clear_ms,
        }
    }

    /// The result as text for a person.
    pub fn to_text(&self) -> String {
        let t = &self.times;
        format!(
            "{} {}x{}, {}, {} thread(s), aa {}x\n  \
             frame time over {} frames after {} warm-up: median {:.3} ms, p95 {:.3} ms \
             (min {:.3}, mean {:.3}; {:.0} fps at the median)\n  \
             work: {} triangles in, {} after culling, {} pixels written, {} covered, overdraw {:.3}\n  \
             baseline in this run (timed after every frame): filling the {}x{} colour buffer takes {:.3} ms; the frame is {:.2}x that",
            self.mode,
            self.width,
            self.height,
            self.model,
            self.threads,
            self.samples,
            t.frames,
            self.warmup,
            t.median,
            t.p95,
            t.min,
            t.mean,
            1e3 / t.median,
            self.stats.triangles_in,
            self.stats.triangles_front(),
            self.stats.pixels_written,
            self.covered,
            self.overdraw(),
            self.width,
            self.height,
            self.clear_ms,
            t.median / self.clear_ms,
        )
    }
}

/// One line of `bench --json`: the fields in this order. Every `f64` goes through
/// [`json_number`]: rounded to 6 decimals, `null` when not finite.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct BenchJson<'a> {
    /// Shading mode: `flat`, `gouraud` or `phong`.
    pub mode: &'static str,
    /// Image width.
    pub width: u32,
    /// Image height.
    pub height: u32,
    /// What was drawn: `sphere 128x64` or the OBJ path.
    pub model: &'a str,
    /// Triangles in (last timed frame).
    pub triangles: u64,
    /// Triangles left after culling.
    pub triangles_front: u64,
    /// Pixels written, overdraw included.
    pub pixels_written: u64,
    /// Non-background pixels of the final image.
    pub pixels_covered: u64,
    /// Pixels written per covered pixel (`null` when nothing is covered).
    #[serde(serialize_with = "json_number")]
    pub overdraw: f64,
    /// Render threads.
    pub threads: usize,
    /// Anti-aliasing samples per pixel.
    pub aa: u32,
    /// Timed frames.
    pub frames: u32,
    /// Warm-up frames.
    pub warmup: u32,
    /// Median frame time, ms.
    #[serde(serialize_with = "json_number")]
    pub ms_median: f64,
    /// 95th-percentile frame time, ms.
    #[serde(serialize_with = "json_number")]
    pub ms_p95: f64,
    /// Fastest frame, ms.
    #[serde(serialize_with = "json_number")]
    pub ms_min: f64,
    /// Mean frame time, ms.
    #[serde(serialize_with = "json_number")]
    pub ms_mean: f64,
    /// Median time to fill the colour buffer once, ms (the floor).
    #[serde(serialize_with = "json_number")]
    pub clear_ms: f64,
    /// `ms_median / clear_ms`.
    #[serde(serialize_with = "json_number")]
    pub ratio_to_clear: f64,
}

/// Serializes `x` as a JSON number rounded to 6 decimals (a whole number without a
/// fraction, as `2`), or `null` for NaN and infinities, which JSON has no numbers for.
pub fn json_number<S: Serializer>(x: &f64, s: S) -> Result<S::Ok, S::Error> {
    if !x.is_finite() {
        return s.serialize_none();
    }
    let rounded = (x * 1e6).round() / 1e6;
    // Far beyond 6 decimals (|x| > 1e302) the product overflows: keep x as it is.
    // Adding 0 turns -0 into 0.
    let v = if rounded.is_finite() { rounded + 0.0 } else { *x };
    if v.fract() == 0.0 && v.abs() < 9.0e15 {
        s.serialize_i64(v as i64)
    } else {
        s.serialize_f64(v)
    }
}

fn model_name(scene: &SceneArgs) -> String {
    if let Some(p) = &scene.scene_file {
        return p.display().to_string();
    }
    match &scene.obj {
        Some(p) => p.display().to_string(),
        None => format!("sphere {}x{}", scene.slices, scene.stacks),
    }
}

/// Runs `bench`; returns a message for the user on failure.
pub fn run(args: &BenchArgs) -> Result<(), String> {
    if args.frames == 0 {
        return Err("--frames must be at least 1 (it is the number of timed frames)".into());
    }
    let modes: Vec<ShadingMode> = if args.all_modes {
        ShadingMode::ALL.to_vec()
    } else {
        vec![args.scene.effective().0]
    };
    let mut renderer = args.scene.renderer()?;
    let size = args.scene.size;
    let per_config = u64::from(args.warmup) + u64::from(args.frames);
    let bar = progress(per_config * modes.len() as u64);
    let mut fb = Framebuffer::new(size.width, size.height).map_err(|e| e.to_string())?;
    for mode in modes {
        let (_, slices, stacks) = args.scene.effective();
        let scene = SceneArgs {
            mode,
            slices,
            stacks,
            quality: None,
            // A scene file keeps its own modes and spheres unless they are asked for.
            given: crate::cli::Given {
                // --quality is a budget (issue 13): it fixes neither.
                mode: args.all_modes || args.scene.given.mode,
                tessellation: args.scene.given.tessellation,
                ..args.scene.given
            },
            ..args.scene.clone()
        };
        let (mut world, _) = scene.world(0.0)?;
        if let Some(bar) = &bar {
            bar.set_message(format!("{mode} {}x{}", size.width, size.height));
        }
        // The floor is timed after every frame (the warm-up's are dropped).
        let pixels = size.width as usize * size.height as usize;
        let mut floor = ClearBaseline::new(pixels, args.warmup, args.frames);
        let (times, stats) = time_frames_between(
            &mut world,
            &mut fb,
            &mut renderer,
            args.warmup,
            args.frames,
            tick(&bar),
            || floor.time_one(),
        )?;
        let result = BenchResult {
            mode,
            width: size.width,
            height: size.height,
            model: crate::budget::with_levels(model_name(&scene), &world),
            warmup: args.warmup,
            times,
            stats,
            covered: covered_pixels(fb.color(), renderer.background()),
            threads: renderer.threads(),
            samples: renderer.antialiasing().count(),
            clear_ms: floor.median(),
        };
        let text = if args.json {
            result.to_json()
        } else {
            result.to_text()
        };
        match &bar {
            Some(bar) => bar.suspend(|| println!("{text}")),
            None => println!("{text}"),
        }
    }
    if let Some(bar) = bar {
        bar.finish_and_clear();
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn median_of_odd_and_even_counts() {
        assert_eq!(median(&[3.0, 1.0, 2.0]), 2.0);
        assert_eq!(median(&[4.0, 1.0, 3.0, 2.0]), 2.5);
        assert_eq!(median(&[7.0]), 7.0);
        assert!(median(&[]).is_nan());
    }

    #[test]
    fn p95_is_the_nearest_rank() {
        let v: Vec<f64> = (1..=100).rev().map(f64::from).collect();
        assert_eq!(percentile(&v, 95.0), 95.0);
        assert_eq!(percentile(&v, 100.0), 100.0);
        assert_eq!(percentile(&v, 50.0), 50.0);
        // 20 values: rank ceil(19) = 19.
        let w: Vec<f64> = (1..=20).map(f64::from).collect();
        assert_eq!(percentile(&w, 95.0), 19.0);
        // Few values: the largest.
        assert_eq!(percentile(&[1.0, 2.0, 3.0], 95.0), 3.0);
        assert_eq!(percentile(&[5.0], 95.0), 5.0);
        assert!(percentile(&[], 95.0).is_nan());
        assert!(percentile(&[1.0], 0.0).is_nan());
        assert!(percentile(&[1.0], 101.0).is_nan());
    }

    #[test]
    fn frame_times_summary() {
        let t = FrameTimes::from_ms(&[2.0, 1.0, 4.0, 3.0]);
        assert_eq!(t.frames, 4);
        assert_eq!(t.median, 2.5);
        assert_eq!(t.p95, 4.0);
        assert_eq!(t.min, 1.0);
        assert_eq!(t.mean, 2.5);
    }

    /// `v` through [`json_number`], as serde_json writes it.
    fn number(v: f64) -> String {
        let mut out = Vec::new();
        json_number(&v, &mut serde_json::Serializer::new(&mut out)).unwrap();
        String::from_utf8(out).unwrap()
    }

    #[test]
    fn json_numbers_are_rounded_and_never_nan() {
        assert_eq!(number(1.5), "1.5");
        assert_eq!(number(2.0), "2");
        assert_eq!(number(0.0), "0");
        assert_eq!(number(-0.0000001), "0");
        assert_eq!(number(0.1234567), "0.123457");
        assert_eq!(number(-3.25), "-3.25");
        assert_eq!(number(0.00005), "0.00005");
        // Beyond whole numbers an i64 holds: serde_json's shortest form, an exponent.
        assert_eq!(number(1e300), "1e+300");
        assert_eq!(number(f64::NAN), "null");
        assert_eq!(number(f64::INFINITY), "null");
        assert_eq!(number(f64::NEG_INFINITY), "null");
    }

    #[test]
    fn the_json_line_parses_back_with_every_field_in_order() {
        let result = BenchResult {
            mode: ShadingMode::Phong,
            width: 320,
            height: 240,
            model: "C:\\models\\\"teapot\".obj\n".into(),
            warmup: 7,
            times: FrameTimes {
                frames: 11,
                median: 1.25,
                p95: 2.0000004,
                min: 0.75,
                mean: 1.3333333333,
            },
            stats: FrameStats {
                triangles_in: 900,
                triangles_back: 400,
                pixels_written: 5000,
                ..Default::default()
            },
            covered: 0,
            threads: 2,
            samples: 4,
            clear_ms: 0.5,
        };
        let line = result.to_json();
        assert!(!line.contains('\n'), "{line}");
        let v: serde_json::Value = serde_json::from_str(&line).unwrap();
        let obj = v.as_object().unwrap();
        let expected = [
            ("mode", serde_json::json!("phong")),
            ("width", serde_json::json!(320)),
            ("height", serde_json::json!(240)),
            ("model", serde_json::json!("C:\\models\\\"teapot\".obj\n")),
            ("triangles", serde_json::json!(900)),
            (
                "triangles_front",
                serde_json::json!(result.stats.triangles_front()),
            ),
            ("pixels_written", serde_json::json!(5000)),
            ("pixels_covered", serde_json::json!(0)),
            // Nothing covered: the overdraw is NaN, written as null.
            ("overdraw", serde_json::Value::Null),
            ("threads", serde_json::json!(2)),
            ("aa", serde_json::json!(4)),
            ("frames", serde_json::json!(11)),
            ("warmup", serde_json::json!(7)),
            ("ms_median", serde_json::json!(1.25)),
            ("ms_p95", serde_json::json!(2)),
            ("ms_min", serde_json::json!(0.75)),
            ("ms_mean", serde_json::json!(1.333333)),
            ("clear_ms", serde_json::json!(0.5)),
            ("ratio_to_clear", serde_json::json!(2.5)),
        ];
        assert_eq!(obj.len(), expected.len(), "{line}");
        for (key, value) in &expected {
            assert_eq!(obj.get(*key), Some(value), "{key} in {line}");
        }
        // The keys come in the documented order.
        let at: Vec<usize> = expected
            .iter()
            .map(|(key, _)| line.find(&format!("\"{key}\":")).unwrap())
            .collect();
        assert!(at.windows(2).all(|w| w[0] < w[1]), "{line}");
        assert_eq!(obj["triangles_front"], 500, "{line}");
    }

    #[test]
    fn zero_frames_is_an_error_not_a_panic() {
        let (mut world, _) = phong_raster::scene::seed(8, 4, &Default::default()).unwrap();
        let mut fb = Framebuffer::new(16, 12).unwrap();
        let err = time_frames(&mut world, &mut fb, &mut Renderer::new(), 0, 0, || {}).unwrap_err();
        assert!(err.contains("at least 1"), "{err}");
    }

    #[test]
    fn the_floor_is_timed_after_every_frame_and_the_warm_up_is_dropped() {
        let (mut world, _) = phong_raster::scene::seed(8, 4, &Default::default()).unwrap();
        let mut fb = Framebuffer::new(32, 24).unwrap();
        let mut floor = ClearBaseline::new(32 * 24, 3, 4);
        assert!(floor.median().is_nan());
        let (mut calls, mut ticks) = (0u32, 0u32);
        time_frames_between(
            &mut world,
            &mut fb,
            &mut Renderer::new(),
            3,
            4,
            || ticks += 1,
            || {
                floor.time_one();
                calls += 1;
            },
        )
        .unwrap();
        assert_eq!((calls, ticks, floor.ms.len()), (7, 7, 4));
        assert!(floor.median() >= 0.0 && floor.color.iter().all(|&c| c == 0));
    }

    #[test]
    fn a_short_run_counts_the_work() {
        let (mut world, _) = phong_raster::scene::seed(16, 8, &Default::default()).unwrap();
        let mut fb = Framebuffer::new(64, 48).unwrap();
        let mut ticks = 0;
        let (times, stats) =
            time_frames(&mut world, &mut fb, &mut Renderer::new(), 2, 3, || ticks += 1).unwrap();
        assert_eq!(ticks, 5);
        assert_eq!(times.frames, 3);
        assert!(times.median >= 0.0 && times.p95 >= times.median);
        assert_eq!(stats.triangles_in, 2 * 16 * 7);
        assert!(stats.triangles_front() > 0 && stats.triangles_front() < stats.triangles_in);
        let covered = covered_pixels(fb.color(), 0);
        assert!(covered > 0 && stats.pixels_written >= covered);
        let r = BenchResult {
            mode: ShadingMode::Gouraud,
            width: 64,
            height: 48,
            model: "sphere 16x8".into(),
            warmup: 2,
            times,
            stats,
            covered,
            threads: 1,
            samples: 1,
            clear_ms: 0.5,
        };
        let json = r.to_json();
        for key in [
            "\"mode\":\"gouraud\"",
            "\"width\":64",
            "\"height\":48",
            "\"triangles\":224",
            "\"threads\":1",
            "\"ms_median\":",
            "\"ms_p95\":",
        ] {
            assert!(json.contains(key), "{key} missing in {json}");
        }
        assert!(json.starts_with('{') && json.ends_with('}') && !json.contains('\n'));
        assert!(r.overdraw() >= 1.0);
        assert!(r.to_text().contains("overdraw"));
    }
}
