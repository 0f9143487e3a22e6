//! The speed/accuracy study of the seed scene: `phong-raster trade`.
//!
//! For every shading mode and sphere tessellation it measures the frame time (median over
//! a few frames, the spin advancing) and the error against the exact answer
//! ([`phong_raster::reference`]): RMSE, maximum error, PSNR and silhouette IoU. It marks the
//! Pareto front (the configurations no other beats on both time and RMSE), prints the
//! table and writes `trade.csv` and `trade.png` (RMSE against time, log–log).
//!
//! The chart is drawn by plotters, pure Rust (its bitmap backend, no system libraries):
//! its text is DejaVu Sans, bundled in `assets/fonts/` and rasterized by ab_glyph, with
//! the glyphs placed by [`Chart`] since plotters' own `ab_glyph` text misplaces them.
//!
//! `trade --growth` measures instead how the cost grows: frame time against triangles
//! (640×480, Gouraud, 16 to over a million triangles) and against pixels (320×240 to
//! 3840×2160, sphere 128×64), with the cost per triangle and per pixel fitted by least
//! squares.
//!
//! [`Quality`] names three points of the measured front.

use crate::bench::{progress, tick, time_frames};
use crate::cli::Size;
use ab_glyph::{Font, FontRef, ScaleFont};
use clap::Args;
use image::RgbImage;
use phong_raster::components::ShadingMode;
use phong_raster::framebuffer::Framebuffer;
use phong_raster::reference::{compare_area, compare_nonblack, AreaImage, ExactScene, ExactSphere};
use phong_raster::render::Renderer;
use phong_raster::scene::{self, SceneOptions};
use phong_raster::Samples;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};
use plotters::style::{register_font, FontStyle};
use plotters_backend::{BackendColor, BackendCoord, BackendTextStyle, DrawingErrorKind};
use std::path::PathBuf;
use std::sync::OnceLock;

/// A named trade-off between speed and accuracy for the seed scene, chosen from the
/// Pareto front measured by `phong-raster trade` (640×480, one thread, 2-core Intel Xeon
/// VM under load from other builds; `assets/trade.csv`). Errors are in 8-bit steps
/// against the exact image and do not depend on the machine; times do.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, clap::ValueEnum)]
pub enum Quality {
    /// Gouraud, sphere 32×16 (960 triangles): RMSE 2.37 (max 20, IoU 0.9925), 0.30 ms a
    /// frame (seed scene, 640x480, one thread). For previews and interaction.
    Draft,
    /// Gouraud, sphere 128×64 (16 128 triangles, the `render` default): RMSE 0.288 (max 5,
    /// IoU 0.9996), 1.46 ms. Phong at 64×32 reaches about the same RMSE (0.292, max 7) in
    /// less time at this size (0.98 ms), but its cost grows with the pixels and Gouraud's
    /// hardly does (at 1920x1080: 3.49 against 2.70 ms). The everyday setting.
    #[default]
    Balanced,
    /// Phong, sphere 256×128 (65 024 triangles): RMSE 0.067 (max 1, IoU 0.99993),
    /// 4.2 ms. For reference images and comparisons.
    Exact,
}

impl Quality {
    /// The error budget the preset stands for (issue 13): `--quality draft` is
    /// `--max-error 3`, `balanced` `0.3`, `exact` `0.1` (silhouette 0.5 px), each about
    /// the RMSE of its fixed setting below, so that at 640x480 the budget picks that
    /// setting or a cheaper one of the same error, and at other sizes what they need.
    pub fn budget(self) -> f32 {
        match self {
            Quality::Draft => 3.0,
            Quality::Balanced => 0.3,
            Quality::Exact => 0.1,
        }
    }

    /// The shading mode and sphere tessellation `(mode, slices, stacks)` of the preset
    /// before it became a budget: the first frame's mesh, which the budget then replaces.
    pub fn settings(self) -> (ShadingMode, u32, u32) {
        match self {
            Quality::Draft => (ShadingMode::Gouraud, 32, 16),
            Quality::Balanced => (ShadingMode::Gouraud, 128, 64),
            Quality::Exact => (ShadingMode::Phong, 256, 128),
        }
    }
}

/// A sphere tessellation `SLICESxSTACKS`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Tessellation {
    /// Slices around Y (3..=16384).
    pub slices: u32,
    /// Stacks pole to pole (2..=16384).
    pub stacks: u32,
}

impl Tessellation {
    /// Triangles of the UV sphere: `2·slices·(stacks − 1)`.
    pub fn triangles(self) -> u64 {
        2 * u64::from(self.slices) * u64::from(self.stacks - 1)
    }
}

impl std::str::FromStr for Tessellation {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        let (a, b) = s.split_once(['x', 'X']).ok_or_else(|| {
            format!("'{s}' is not a tessellation: expected SLICESxSTACKS, for example 64x32")
        })?;
        let parse = |t: &str| t.trim().parse::<u32>().ok();
        match (parse(a), parse(b)) {
            (Some(slices), Some(stacks))
                if (3..=16384).contains(&slices) && (2..=16384).contains(&stacks) =>
            {
                Ok(Tessellation { slices, stacks })
            }
            _ => Err(format!(
                "'{s}': slices must be a whole number in 3..=16384 and stacks in 2..=16384"
            )),
        }
    }
}

/// Options of `trade`.
#[derive(Debug, Clone, Args)]
pub struct TradeArgs {
    /// Image size, WIDTHxHEIGHT.
    #[arg(long, default_value = "640x480")]
    pub size: Size,
    /// Sphere tessellations to study, comma-separated SLICESxSTACKS.
    #[arg(
        long,
        value_delimiter = ',',
        default_value = "16x8,32x16,64x32,128x64,256x128,512x256"
    )]
    pub tessellations: Vec<Tessellation>,
    /// Timed frames per configuration (the median is reported), at least 1.
    #[arg(long, allow_negative_numbers = true, default_value_t = 21, value_parser = clap::value_parser!(u32).range(1..))]
    pub frames: u32,
    /// Untimed frames before timing each configuration.
    #[arg(long, default_value_t = 5)]
    pub warmup: u32,
    /// Where trade.csv and trade.png go (created if missing).
    #[arg(long, default_value = ".")]
    pub out_dir: PathBuf,
    /// Render threads (default 1, so that the figures are per core; 0: one per core).
    #[arg(long, default_value_t = 1, value_parser = clap::value_parser!(u16).range(0..=256))]
    pub threads: u16,
    /// Instead of the study: how frame time grows with triangles and with pixels, with
    /// least-squares costs per triangle and per pixel (nothing is written).
    #[arg(long)]
    pub growth: bool,
    /// Anti-aliasing sample counts to study, comma-separated (each of 1, 4, 8, 16): every
    /// mode and tessellation is measured at each.
    #[arg(long, value_delimiter = ',', default_value = "1", value_parser = parse_samples)]
    pub aa: Vec<Samples>,
    /// Instead of the study: texture filtering (nearest, bilinear, trilinear) on the
    /// textured seed sphere, cost and error against the exact answer
    /// (`trade_texture.csv`).
    #[arg(long, conflicts_with = "growth")]
    pub texture_filters: bool,
    /// With --texture-filters: study this texture (PNG or JPEG) instead of the two
    /// generated ones.
    #[arg(long, value_name = "FILE", requires = "texture_filters")]
    pub texture: Option<PathBuf>,
}

fn parse_samples(s: &str) -> Result<Samples, String> {
    s.parse()
}

/// One configuration of the study and its figures.
#[derive(Debug, Clone, PartialEq)]
pub struct TradeRow {
    /// Shading mode.
    pub mode: ShadingMode,
    /// Sphere tessellation.
    pub tess: Tessellation,
    /// Anti-aliasing samples per pixel.
    pub samples: Samples,
    /// Image width.
    pub width: u32,
    /// Image height.
    pub height: u32,
    /// Median frame time in milliseconds.
    pub ms: f64,
    /// RMSE against the exact image, 8-bit steps.
    pub rmse: f64,
    /// Largest error, 8-bit steps.
    pub max: f64,
    /// PSNR in dB.
    pub psnr: f64,
    /// Silhouette intersection-over-union.
    pub iou: f64,
    /// RMSE against the exact image averaged over each pixel's area (a 16x16 box filter),
    /// over every pixel either image touches: interior and silhouette together.
    pub rmse_all: f64,
    /// The same over the pixels the exact silhouette crosses alone (the edge).
    pub edge_rmse: f64,
    /// On the Pareto front of time and RMSE (of the fixed settings).
    pub pareto: bool,
    /// `Some(E)`: a row of the budget's curve (issue 13), drawn with `--max-error E`;
    /// `mode` and `tess` are what it chose.
    pub budget: Option<f32>,
}

/// The header row of `trade.csv`.
pub const CSV_HEADER: &str =
    "mode,slices,stacks,triangles,aa,width,height,ms,rmse,max,psnr,iou,rmse_all,edge_rmse,pareto,budget";

fn csv_number(x: f64, decimals: usize) -> String {
    if x.is_nan() {
        "nan".into()
    } else if x.is_infinite() {
        if x > 0.0 { "inf" } else { "-inf" }.into()
    } else {
        format!("{x:.decimals$}")
    }
}

impl TradeRow {
    /// The row as a CSV line (no newline), in the order of [`CSV_HEADER`].
    pub fn csv(&self) -> String {
        format!(
            "{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{}",
            self.mode,
            self.tess.slices,
            self.tess.stacks,
            self.tess.triangles(),
            self.samples,
            self.width,
            self.height,
            csv_number(self.ms, 4),
            csv_number(self.rmse, 4),
            csv_number(self.max, 0),
            csv_number(self.psnr, 2),
            csv_number(self.iou, 5),
            csv_number(self.rmse_all, 4),
            csv_number(self.edge_rmse, 3),
            self.pareto,
            self.budget.map_or(String::new(), |b| b.to_string())
        )
    }
}

/// The whole CSV file: header, one line per row, each line ending in `\n`.
pub fn to_csv(rows: &[TradeRow]) -> String {
    let mut s = String::from(CSV_HEADER);
    s.push('\n');
    for r in rows {
        s.push_str(&r.csv());
        s.push('\n');
    }
    s
}

/// The table printed by `trade` (Pareto rows marked `*`).
pub fn to_table(rows: &[TradeRow]) -> String {
    let mut s = format!(
        "{:<8} {:>9} {:>9} {:>3} {:>9} {:>9} {:>5} {:>8} {:>8} {:>8} {:>8}  {}\n",
        "mode", "sphere", "triangles", "aa", "ms", "rmse", "max", "psnr dB", "iou", "all", "edge", "pareto"
    );
    for r in rows {
        s.push_str(&format!(
            "{:<8} {:>9} {:>9} {:>3} {:>9.3} {:>9.3} {:>5} {:>8} {:>8.5} {:>8.3} {:>8.2}  {}\n",
            r.mode.name(),
            format!("{}x{}", r.tess.slices, r.tess.stacks),
            r.tess.triangles(),
            r.samples.count(),
            r.ms,
            r.rmse,
            csv_number(r.max, 0),
            csv_number(r.psnr, 2),
            r.iou,
            r.rmse_all,
            r.edge_rmse,
            match r.budget {
                Some(b) => format!("budget {b}"),
                None if r.pareto => "*".into(),
                None => String::new(),
            }
        ));
    }
    s
}

/// Which points `(time, error)` are on the Pareto front (smaller is better on both): a
/// point is on it when no other point is at least as good on both and better on one.
/// Points with a NaN coordinate are never on it, and never dominate; equal points are
/// all on it (or all off).
pub fn pareto_front(points: &[(f64, f64)]) -> Vec<bool> {
    let ok = |p: &(f64, f64)| !p.0.is_nan() && !p.1.is_nan();
    points
        .iter()
        .map(|p| {
            ok(p)
                && !points
                    .iter()
                    .any(|q| ok(q) && q.0 <= p.0 && q.1 <= p.1 && (q.0 < p.0 || q.1 < p.1))
        })
        .collect()
}

/// A least-squares straight line `y = a + b·x`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LineFit {
    /// Intercept `a`.
    pub a: f64,
    /// Slope `b`.
    pub b: f64,
    /// Coefficient of determination R² (1 when the points are exactly on the line).
    pub r2: f64,
}

/// The ordinary least-squares line through `(x, y)` points; `None` with fewer than two
/// points or when every `x` is the same.
pub fn fit_line(points: &[(f64, f64)]) -> Option<LineFit> {
    let n = points.len() as f64;
    if points.len() < 2 {
        return None;
    }
    let mx = points.iter().map(|p| p.0).sum::<f64>() / n;
    let my = points.iter().map(|p| p.1).sum::<f64>() / n;
    let sxx: f64 = points.iter().map(|p| (p.0 - mx) * (p.0 - mx)).sum();
    let sxy: f64 = points.iter().map(|p| (p.0 - mx) * (p.1 - my)).sum();
    let syy: f64 = points.iter().map(|p| (p.1 - my) * (p.1 - my)).sum();
    if sxx.is_nan() || sxx <= 0.0 {
        return None;
    }
    let b = sxy / sxx;
    let a = my - b * mx;
    let r2 = if syy > 0.0 { sxy * sxy / (sxx * syy) } else { 1.0 };
    Some(LineFit { a, b, r2 })
}

/// The seed scene's exact image at `size`, averaged over each pixel's area (16x16 samples):
/// the reference of [`TradeRow::rmse_all`] and [`TradeRow::edge_rmse`], the same for every
/// row of a size (the exact sphere does not turn).
pub fn exact_area(size: Size) -> Result<AreaImage, String> {
    let (world, _) = scene::seed(8, 4, &SceneOptions::default()).map_err(|e| e.to_string())?;
    let exact = ExactScene::from_world(&world, size.width, size.height).map_err(|e| e.to_string())?;
    Ok(exact.area_image(16))
}

/// Measures one configuration: the error of frame 0 against the exact image (at pixel
/// centres, and against `area`, [`exact_area`] of the same size), and the median time
/// over `frames` frames after `warmup`.
#[allow(clippy::too_many_arguments)]
pub fn measure(
    mode: ShadingMode,
    tess: Tessellation,
    size: Size,
    area: &AreaImage,
    renderer: &mut Renderer,
    warmup: u32,
    frames: u32,
    tick: impl FnMut(),
) -> Result<TradeRow, String> {
    let opts = SceneOptions {
        mode,
        ..Default::default()
    };
    let (mut world, _) = scene::seed(tess.slices, tess.stacks, &opts).map_err(|e| e.to_string())?;
    measure_world(
        &mut world,
        size,
        area,
        renderer,
        warmup,
        frames,
        tick,
        None,
        |_| Ok((mode, tess)),
    )
}

/// Measures the seed scene `world` as a row of the study: frame 0 against the exact
/// image (at pixel centres, and against `area`), then the median time over `frames`
/// frames after `warmup`. The row's mode and tessellation are `drawn(world)`, read after
/// frame 0 (what an error budget chose, for the rows of its curve, marked `budget`).
#[allow(clippy::too_many_arguments)]
pub fn measure_world(
    world: &mut hecs::World,
    size: Size,
    area: &AreaImage,
    renderer: &mut Renderer,
    warmup: u32,
    frames: u32,
    tick: impl FnMut(),
    budget: Option<f32>,
    drawn: impl FnOnce(&hecs::World) -> Result<(ShadingMode, Tessellation), String>,
) -> Result<TradeRow, String> {
    let mut fb = Framebuffer::new(size.width, size.height).map_err(|e| e.to_string())?;
    renderer.render(world, &mut fb).map_err(|e| e.to_string())?;
    let acc = compare_nonblack(&ExactSphere::seed(size.width, size.height), fb.color());
    let edge = compare_area(area, fb.color());
    let (mode, tess) = drawn(world)?;
    let (times, _) = time_frames(world, &mut fb, renderer, warmup, frames, tick)?;
    Ok(TradeRow {
        mode,
        tess,
        samples: renderer.antialiasing(),
        width: size.width,
        height: size.height,
        ms: times.median,
        rmse: acc.rmse,
        max: acc.max,
        psnr: acc.psnr,
        iou: acc.iou,
        rmse_all: edge.rmse,
        edge_rmse: edge.edge_rmse,
        pareto: false,
        budget,
    })
}

/// Sets [`TradeRow::pareto`] on every row from the front of `(ms, rmse)`; of `(ms,
/// rmse_all)` when some row is anti-aliased (what anti-aliasing buys is the silhouette's
/// error, which the interior RMSE leaves out, and its blended edge pixels count against it
/// there).
pub fn mark_pareto(rows: &mut [TradeRow]) {
    let aa = rows.iter().any(|r| r.samples != Samples::X1);
    // The budget's rows are a curve of their own, not candidates of the front.
    let pts: Vec<(f64, f64)> = rows
        .iter()
        .map(|r| {
            if r.budget.is_some() {
                (f64::NAN, f64::NAN)
            } else {
                (r.ms, if aa { r.rmse_all } else { r.rmse })
            }
        })
        .collect();
    for (r, on) in rows.iter_mut().zip(pareto_front(&pts)) {
        r.pareto = on;
    }
}

/// Runs `trade`; returns a message for the user on failure.
pub fn run(args: &TradeArgs) -> Result<(), String> {
    if args.frames == 0 {
        return Err("--frames must be at least 1 (it is the number of timed frames)".into());
    }
    if args.growth {
        return growth(args);
    }
    if args.texture_filters {
        return crate::trade_texture::run(args);
    }
    if args.tessellations.is_empty() {
        return Err("--tessellations needs at least one SLICESxSTACKS".into());
    }
    let per = u64::from(args.warmup) + u64::from(args.frames);
    if args.aa.is_empty() {
        return Err("--aa needs at least one sample count".into());
    }
    let per = per * args.aa.len() as u64;
    let bar = progress(per * (ShadingMode::ALL.len() * args.tessellations.len()) as u64);
    let mut renderer = Renderer::builder()
        .threads(usize::from(args.threads))
        .join_calling_thread(true)
        .build()
        .map_err(|e| e.to_string())?;
    let mut rows = Vec::new();
    let area = exact_area(args.size)?;
    for mode in ShadingMode::ALL {
        for &tess in &args.tessellations {
            for &samples in &args.aa {
                if let Some(bar) = &bar {
                    bar.set_message(format!("{mode} {}x{} aa {samples}", tess.slices, tess.stacks));
                }
                renderer.set_antialiasing(samples);
                rows.push(measure(
                    mode,
                    tess,
                    args.size,
                    &area,
                    &mut renderer,
                    args.warmup,
                    args.frames,
                    tick(&bar),
                )?);
            }
        }
    }
    // The budget's curve (issue 13): the same measurements, the budget choosing, one
    // sample per pixel (the budget bounds the interior error).
    renderer.set_antialiasing(Samples::X1);
    for b in crate::budget::TRADE_BUDGETS {
        rows.push(crate::budget::measure_trade(
            b,
            args.size,
            &area,
            &mut renderer,
            args.warmup,
            args.frames,
        )?);
    }
    if let Some(bar) = bar {
        bar.finish_and_clear();
    }
    mark_pareto(&mut rows);
    std::fs::create_dir_all(&args.out_dir)
        .map_err(|e| format!("cannot create {}: {e}", args.out_dir.display()))?;
    let csv_path = args.out_dir.join("trade.csv");
    std::fs::write(&csv_path, to_csv(&rows))
        .map_err(|e| format!("cannot write {}: {e}", csv_path.display()))?;
    let png_path = args.out_dir.join("trade.png");
    let title = format!(
        "Seed scene {}x{}: RMSE against frame time (median of {} frames)",
        args.size.width, args.size.height, args.frames
    );
    chart(&rows, &title)?
        .save(&png_path)
        .map_err(|e| format!("cannot write {}: {e}", png_path.display()))?;
    println!(
        "seed scene {}x{}, 1 thread, median of {} frames after {} warm-up; error against the exact image \
         in 8-bit steps; * = Pareto front (time, {})",
        args.size.width,
        args.size.height,
        args.frames,
        args.warmup,
        if args.aa.iter().any(|&s| s != Samples::X1) {
            "all"
        } else {
            "rmse"
        }
    );
    print!("{}", to_table(&rows));
    println!("wrote {} and {}", csv_path.display(), png_path.display());
    Ok(())
}

/// The tessellations of the triangle series of `--growth`: 16 to 1 046 528 triangles.
pub const GROWTH_TESSELLATIONS: [(u32, u32); 9] = [
    (4, 3),
    (8, 4),
    (16, 8),
    (32, 16),
    (64, 32),
    (128, 64),
    (256, 128),
    (512, 256),
    (1024, 512),
];

/// The image sizes of the pixel series of `--growth`.
pub const GROWTH_SIZES: [(u32, u32); 6] = [
    (320, 240),
    (640, 480),
    (1280, 720),
    (1920, 1080),
    (2560, 1440),
    (3840, 2160),
];

fn growth(args: &TradeArgs) -> Result<(), String> {
    let per = u64::from(args.warmup) + u64::from(args.frames);
    let bar = progress(per * (GROWTH_TESSELLATIONS.len() + GROWTH_SIZES.len()) as u64);
    let tick = tick(&bar);
    let say = |s: String| match &bar {
        Some(bar) => bar.suspend(|| println!("{s}")),
        None => println!("{s}"),
    };
    let mode = ShadingMode::Gouraud;
    let opts = SceneOptions {
        mode,
        ..Default::default()
    };
    let mut renderer = Renderer::builder()
        .threads(usize::from(args.threads))
        .join_calling_thread(true)
        .build()
        .map_err(|e| e.to_string())?;
    say(format!(
        "cost growth, {mode}, {} thread(s), median of {} frames after {} warm-up",
        renderer.threads(),
        args.frames,
        args.warmup
    ));
    say("against triangles (640x480):".into());
    say(format!(
        "  {:>9} {:>9} {:>9} {:>10} {:>9}",
        "sphere", "triangles", "front", "pixels", "ms"
    ));
    let mut tri_pts = Vec::new();
    let mut fb = Framebuffer::new(640, 480).map_err(|e| e.to_string())?;
    for (s, t) in GROWTH_TESSELLATIONS {
        let (mut world, _) = scene::seed(s, t, &opts).map_err(|e| e.to_string())?;
        let (times, stats) = time_frames(&mut world, &mut fb, &mut renderer, args.warmup, args.frames, tick)?;
        say(format!(
            "  {:>9} {:>9} {:>9} {:>10} {:>9.3}",
            format!("{s}x{t}"),
            stats.triangles_in,
            stats.triangles_front(),
            stats.pixels_written,
            times.median
        ));
        tri_pts.push((stats.triangles_in as f64, times.median));
    }
    say("against pixels (sphere 128x64):".into());
    say(format!(
        "  {:>9} {:>10} {:>10} {:>9}",
        "size", "pixels", "written", "ms"
    ));
    let mut px_pts = Vec::new();
    let (mut world, _) = scene::seed(128, 64, &opts).map_err(|e| e.to_string())?;
    for (w, h) in GROWTH_SIZES {
        fb.resize(w, h).map_err(|e| e.to_string())?;
        let (times, stats) = time_frames(&mut world, &mut fb, &mut renderer, args.warmup, args.frames, tick)?;
        say(format!(
            "  {:>9} {:>10} {:>10} {:>9.3}",
            format!("{w}x{h}"),
            u64::from(w) * u64::from(h),
            stats.pixels_written,
            times.median
        ));
        px_pts.push((f64::from(w) * f64::from(h), times.median));
    }
    if let Some(bar) = &bar {
        bar.finish_and_clear();
    }
    let describe = |fit: Option<LineFit>, what: &str| match fit {
        Some(f) => format!(
            "fit ms = a + b*{what}: b = {:.2} ns per {what}, a = {:.3} ms, R^2 = {:.4}",
            f.b * 1e6,
            f.a,
            f.r2
        ),
        None => format!("no fit for {what}: too few distinct points"),
    };
    println!("{}", describe(fit_line(&tri_pts), "triangle"));
    println!("{}", describe(fit_line(&px_pts), "pixel"));
    Ok(())
}

// ---- the chart: plotters on a pixel buffer, text in the bundled DejaVu Sans ----------

/// DejaVu Sans 2.37 (`assets/fonts/`, its licence beside it). Plotters' `ab_glyph` text
/// draws only fonts registered by hand; its other text backend (`ttf`, font-kit) would
/// look the system's fonts up through fontconfig and FreeType.
const FONT: &[u8] = include_bytes!(concat!(
    env!("CARGO_MANIFEST_DIR"),
    "/assets/fonts/DejaVuSans.ttf"
));

/// The font family of the chart's text.
const FAMILY: &str = "sans-serif";

/// Registers [`FONT`] as [`FAMILY`], once per process.
fn register_chart_font() -> Result<(), String> {
    static REGISTERED: OnceLock<bool> = OnceLock::new();
    let ok = *REGISTERED.get_or_init(|| register_font(FAMILY, FontStyle::Normal, FONT).is_ok());
    if ok {
        Ok(())
    } else {
        Err("the bundled font (DejaVu Sans) does not load".into())
    }
}

/// The chart's size in pixels.
pub const CHART_SIZE: (u32, u32) = (900, 620);

/// Colour of each mode in the chart.
pub fn mode_color(mode: ShadingMode) -> RGBColor {
    match mode {
        ShadingMode::Flat => RGBColor(228, 26, 28),
        ShadingMode::Gouraud => RGBColor(40, 110, 200),
        ShadingMode::Phong => RGBColor(30, 160, 60),
    }
}

/// Plotters' bitmap backend with the text drawn right. Plotters 0.3.7's `ab_glyph` text
/// (the same on its main branch) puts each glyph at the pen without its side bearing, so
/// that letters bunch and gape ("fl at"), and sits the text a few pixels above the box it
/// laid it out in (ticks, legend keys). This draws every glyph where ab_glyph places it,
/// capitals and digits centred in plotters' box; the layout stays plotters' own.
/// (`plotters_backend::BackendStyle` is not imported: in scope, its `stroke_width` would
/// clash with `Color`'s.)
struct Chart<'a> {
    bitmap: BitMapBackend<'a>,
    font: FontRef<'static>,
}

type BackendError<'a> = DrawingErrorKind<<BitMapBackend<'a> as DrawingBackend>::ErrorType>;

impl<'a> DrawingBackend for Chart<'a> {
    type ErrorType = <BitMapBackend<'a> as DrawingBackend>::ErrorType;

    fn get_size(&self) -> (u32, u32) {
        self.bitmap.get_size()
    }

    fn ensure_prepared(&mut self) -> Result<(), BackendError<'a>> {
        self.bitmap.ensure_prepared()
    }

    fn present(&mut self) -> Result<(), BackendError<'a>> {
        self.bitmap.present()
    }

    fn draw_pixel(&mut self, at: BackendCoord, color: BackendColor) -> Result<(), BackendError<'a>> {
        self.bitmap.draw_pixel(at, color)
    }

    fn draw_line<S: plotters_backend::BackendStyle>(
        &mut self,
        from: BackendCoord,
        to: BackendCoord,
        style: &S,
    ) -> Result<(), BackendError<'a>> {
        self.bitmap.draw_line(from, to, style)
    }

    fn draw_rect<S: plotters_backend::BackendStyle>(
        &mut self,
        upper_left: BackendCoord,
        bottom_right: BackendCoord,
        style: &S,
        fill: bool,
    ) -> Result<(), BackendError<'a>> {
        self.bitmap.draw_rect(upper_left, bottom_right, style, fill)
    }

    fn draw_path<S: plotters_backend::BackendStyle, I: IntoIterator<Item = BackendCoord>>(
        &mut self,
        path: I,
        style: &S,
    ) -> Result<(), BackendError<'a>> {
        self.bitmap.draw_path(path, style)
    }

    fn draw_circle<S: plotters_backend::BackendStyle>(
        &mut self,
        center: BackendCoord,
        radius: u32,
        style: &S,
        fill: bool,
    ) -> Result<(), BackendError<'a>> {
        self.bitmap.draw_circle(center, radius, style, fill)
    }

    fn fill_polygon<S: plotters_backend::BackendStyle, I: IntoIterator<Item = BackendCoord>>(
        &mut self,
        vert: I,
        style: &S,
    ) -> Result<(), BackendError<'a>> {
        self.bitmap.fill_polygon(vert, style)
    }

    fn blit_bitmap(
        &mut self,
        at: BackendCoord,
        size: (u32, u32),
        src: &[u8],
    ) -> Result<(), BackendError<'a>> {
        self.bitmap.blit_bitmap(at, size, src)
    }

    fn draw_text<S: BackendTextStyle>(
        &mut self,
        text: &str,
        style: &S,
        at: BackendCoord,
    ) -> Result<(), BackendError<'a>> {
        let color = style.color();
        if color.alpha == 0.0 {
            return Ok(());
        }
        // The box plotters laid the text out in, and its anchor, as its own draw_text.
        let ((x0, y0), (x1, y1)) = style
            .layout_box(text)
            .map_err(|e| DrawingErrorKind::FontError(Box::new(e)))?;
        let (w, h) = (x1 - x0, y1 - y0);
        let dx = match style.anchor().h_pos {
            HPos::Left => 0,
            HPos::Center => -w / 2,
            HPos::Right => -w,
        };
        let dy = match style.anchor().v_pos {
            VPos::Top => 0,
            VPos::Center => -h / 2,
            VPos::Bottom => -h,
        };
        // The same pixel scale as plotters' ab_glyph text, so its widths fit the glyphs.
        let font = self.font.as_scaled(style.size() as f32);
        let cap = font
            .outline_glyph(font.scaled_glyph('H'))
            .map_or(0.7 * font.ascent(), |g| -g.px_bounds().min.y);
        let baseline = (h as f32 + cap) / 2.0;
        let turn = style.transform();
        let (width, height) = self.get_size();
        let mut pixels = Vec::new();
        let (mut pen, mut prev) = (0.0f32, None);
        for c in text.chars() {
            let id = font.glyph_id(c);
            if let Some(p) = prev {
                pen += font.kern(p, id);
            }
            prev = Some(id);
            let glyph = id.with_scale_and_position(font.scale(), ab_glyph::point(pen, baseline));
            if let Some(outline) = font.outline_glyph(glyph) {
                let b = outline.px_bounds();
                outline.draw(|gx, gy, coverage| {
                    let (x, y) =
                        turn.transform(b.min.x as i32 + gx as i32 + dx, b.min.y as i32 + gy as i32 + dy);
                    let (x, y) = (at.0 + x, at.1 + y);
                    if coverage > 0.0 && x >= 0 && y >= 0 && x < width as i32 && y < height as i32 {
                        pixels.push(((x, y), coverage));
                    }
                });
            }
            pen += font.h_advance(id);
        }
        for (p, coverage) in pixels {
            let alpha = color.alpha * f64::from(coverage.min(1.0));
            self.bitmap.draw_pixel(
                p,
                BackendColor {
                    alpha,
                    rgb: color.rgb,
                },
            )?;
        }
        Ok(())
    }
}

/// A tick label for a power of ten or a multiple of one: `0.01`, `2`, `500`.
fn tick_label(v: f64) -> String {
    let s = if v >= 1.0 {
        format!("{v:.0}")
    } else {
        let decimals = (-v.log10()).ceil().max(0.0) as usize;
        format!("{v:.decimals$}")
    };
    s
}

/// The decade range `[10^lo, 10^hi]` covering the positive values (at least one decade).
fn decades(values: impl Iterator<Item = f64>) -> (i32, i32) {
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    for v in values.filter(|v| v.is_finite() && *v > 0.0) {
        lo = lo.min(v);
        hi = hi.max(v);
    }
    if !lo.is_finite() {
        return (0, 1);
    }
    let (a, b) = (lo.log10().floor() as i32, hi.log10().ceil() as i32);
    (a, if b > a { b } else { a + 1 })
}

/// The ticks of a log axis over the decades `10^a ..= 10^b`: the labelled ones (every
/// decade, and 2 and 5 times each when the axis spans at most two decades) and the minor
/// grid lines (1 to 9 times each decade).
fn log_ticks(a: i32, b: i32) -> (Vec<f64>, Vec<f64>) {
    let few = b - a <= 2;
    let (mut labelled, mut minor) = (Vec::new(), Vec::new());
    for d in a..=b {
        for m in 1..=9 {
            if d == b && m > 1 {
                break;
            }
            let v = f64::from(m) * 10f64.powi(d);
            minor.push(v);
            if m == 1 || (few && (m == 2 || m == 5)) {
                labelled.push(v);
            }
        }
    }
    (labelled, minor)
}

/// The study's chart: RMSE against frame time, both on log scales, one colour per mode,
/// each mode's tessellations joined in order and labelled with their slices, the Pareto
/// front ringed in black and joined by a dashed black line, a legend.
pub fn chart(rows: &[TradeRow], title: &str) -> Result<RgbImage, String> {
    register_chart_font()?;
    let (w, h) = CHART_SIZE;
    let mut buf = vec![255u8; w as usize * h as usize * 3];
    draw_chart(&mut buf, rows, title).map_err(|e| format!("cannot draw the chart: {e}"))?;
    RgbImage::from_raw(w, h, buf).ok_or_else(|| "the chart's buffer has the wrong size".into())
}

fn draw_chart(buf: &mut [u8], rows: &[TradeRow], title: &str) -> Result<(), Box<dyn std::error::Error>> {
    let font = FontRef::try_from_slice(FONT)?;
    let root = Chart {
        bitmap: BitMapBackend::with_buffer(buf, CHART_SIZE),
        font,
    }
    .into_drawing_area();
    root.fill(&WHITE)?;
    // With anti-aliased rows, the error that anti-aliasing trades is the silhouette's:
    // the chart then shows the overall RMSE (interior and silhouette), else the interior.
    let counts: Vec<Samples> = {
        let mut c: Vec<Samples> = rows.iter().map(|r| r.samples).collect();
        c.sort_by_key(|s| s.count());
        c.dedup();
        c
    };
    let overall = counts.len() > 1 || counts.iter().any(|&s| s != Samples::X1);
    let err = move |r: &TradeRow| if overall { r.rmse_all } else { r.rmse };
    // Zero errors cannot be drawn on a log scale: they sit at the bottom edge.
    let (xa, xb) = decades(rows.iter().map(|r| r.ms));
    let (ya, yb) = decades(rows.iter().map(err));
    let (x_labelled, x_minor) = log_ticks(xa, xb);
    let (y_labelled, y_minor) = log_ticks(ya, yb);
    let y_floor = 10f64.powi(ya);
    let mut chart = ChartBuilder::on(&root)
        .caption(title, (FAMILY, 20))
        .margin(20)
        .x_label_area_size(50)
        .y_label_area_size(70)
        .build_cartesian_2d(
            (10f64.powi(xa)..10f64.powi(xb))
                .log_scale()
                .with_key_points(x_labelled)
                .with_light_points(x_minor),
            (y_floor..10f64.powi(yb))
                .log_scale()
                .with_key_points(y_labelled)
                .with_light_points(y_minor),
        )?;
    chart
        .configure_mesh()
        .x_desc("frame time, ms (log scale)")
        .y_desc(if overall {
            "overall RMSE (16x16 area-averaged exact image), 8-bit steps (log)"
        } else {
            "RMSE against the exact image, 8-bit steps (log scale)"
        })
        .x_label_formatter(&|v| tick_label(*v))
        .y_label_formatter(&|v| tick_label(*v))
        .bold_line_style(RGBColor(215, 215, 215))
        .light_line_style(RGBColor(242, 242, 242))
        .label_style((FAMILY, 15))
        .axis_desc_style((FAMILY, 16))
        .draw()?;
    let drawn = |r: &&TradeRow| r.ms > 0.0 && !err(r).is_nan();
    let at = |r: &TradeRow| (r.ms, err(r).max(y_floor));
    // The Pareto front: a dashed line through it in time order.
    let mut front: Vec<(f64, f64)> = rows.iter().filter(|r| r.pareto).filter(drawn).map(at).collect();
    front.sort_by(|a, b| a.0.total_cmp(&b.0));
    chart.draw_series(DashedLineSeries::new(front, 6, 5, BLACK.stroke_width(1)))?;
    for mode in ShadingMode::ALL {
        let c = mode_color(mode);
        // One line per sample count, through the tessellations.
        for (k, &samples) in counts.iter().enumerate() {
            let pts: Vec<(f64, f64)> = rows
                .iter()
                .filter(|r| r.mode == mode && r.samples == samples && r.budget.is_none())
                .filter(drawn)
                .map(at)
                .collect();
            chart.draw_series(LineSeries::new(pts.iter().copied(), c.stroke_width(2)))?;
            let dots = chart.draw_series(pts.iter().map(|&p| Circle::new(p, 5, c.filled())))?;
            if k == 0 {
                dots.label(mode.name())
                    .legend(move |(x, y)| Circle::new((x + 8, y), 5, c.filled()));
            }
        }
    }
    // The budget's curve: black squares, labelled with the budget.
    let budget: Vec<(f64, f64, f32)> = rows
        .iter()
        .filter(drawn)
        .filter_map(|r| r.budget.map(|b| (r.ms, r.rmse.max(y_floor), b)))
        .collect();
    if !budget.is_empty() {
        chart.draw_series(LineSeries::new(
            budget.iter().map(|&(x, y, _)| (x, y)),
            BLACK.stroke_width(2),
        ))?;
        chart
            .draw_series(budget.iter().map(|&(x, y, _)| {
                Rectangle::new([(x * 0.97, y * 0.95), (x * 1.03, y * 1.05)], BLACK.filled())
            }))?
            .label("--max-error budget (label: E)")
            .legend(move |(x, y)| Rectangle::new([(x + 4, y - 4), (x + 12, y + 4)], BLACK.filled()));
        let label = (FAMILY, 12)
            .into_font()
            .color(&BLACK)
            .pos(Pos::new(HPos::Right, VPos::Top));
        chart.draw_series(budget.iter().map(|&(x, y, b)| {
            EmptyElement::at((x, y)) + Text::new(format!("E {b}"), (-8, 6), label.clone())
        }))?;
    }
    let ring = BLACK.stroke_width(2);
    chart
        .draw_series(
            rows.iter()
                .filter(|r| r.pareto)
                .filter(drawn)
                .map(|r| Circle::new(at(r), 8, ring)),
        )?
        .label("Pareto front (time, RMSE)")
        .legend(move |(x, y)| Circle::new((x + 8, y), 8, ring));
    let grey = RGBColor(90, 90, 90);
    let small = (FAMILY, 12).into_font().color(&grey);
    let legend_small = small.clone();
    // Each point's slices above it, to its right, or to its left near the right edge.
    let near_right = |ms: f64| (ms.log10() - f64::from(xa)) / f64::from(xb - xa) > 0.94;
    chart
        .draw_series(rows.iter().filter(|r| r.budget.is_none()).filter(drawn).map(|r| {
            let (dx, h) = if near_right(r.ms) {
                (-8, HPos::Right)
            } else {
                (8, HPos::Left)
            };
            let style = small.pos(Pos::new(h, VPos::Bottom));
            let text = if r.samples == Samples::X1 {
                r.tess.slices.to_string()
            } else {
                format!("{} aa{}", r.tess.slices, r.samples)
            };
            EmptyElement::at(at(r)) + Text::new(text, (dx, -6), style)
        }))?
        .label("sphere slices")
        .legend(move |(x, y)| {
            Text::new(
                "64",
                (x + 8, y),
                legend_small.pos(Pos::new(HPos::Center, VPos::Center)),
            )
        });
    chart
        .configure_series_labels()
        .position(SeriesLabelPosition::UpperRight)
        .background_style(WHITE.mix(0.9))
        .border_style(BLACK)
        .label_font((FAMILY, 15))
        .draw()?;
    root.present()?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn quality_presets_meet_their_documented_errors() {
        // The figures in `Quality`'s documentation (640x480, frame 0).
        let size = Size {
            width: 640,
            height: 480,
        };
        let area = exact_area(size).unwrap();
        let mut last = f64::INFINITY;
        for (q, documented) in [
            (Quality::Draft, 2.37),
            (Quality::Balanced, 0.288),
            (Quality::Exact, 0.067),
        ] {
            let (mode, slices, stacks) = q.settings();
            let tess = Tessellation { slices, stacks };
            let row = measure(mode, tess, size, &area, &mut Renderer::new(), 0, 1, || ()).unwrap();
            // Without anti-aliasing the silhouette dominates: its pixels are off by far more
            // than the interior ones, and they lift the error over all pixels above it.
            assert!(
                row.edge_rmse > row.rmse_all && row.rmse_all > row.rmse,
                "{q:?}: edge {} all {} interior {}",
                row.edge_rmse,
                row.rmse_all,
                row.rmse
            );
            assert!(
                row.rmse <= documented + 0.005,
                "{q:?}: rmse {} above {documented}",
                row.rmse
            );
            assert!(
                row.rmse < last,
                "{q:?} is not more accurate than the preset before it"
            );
            last = row.rmse;
        }
    }

    fn row(mode: ShadingMode, slices: u32, ms: f64, rmse: f64) -> TradeRow {
        TradeRow {
            mode,
            tess: Tessellation {
                slices,
                stacks: slices / 2,
            },
            samples: Samples::X1,
            width: 640,
            height: 480,
            ms,
            rmse,
            max: 12.0,
            psnr: 40.25,
            iou: 0.99,
            rmse_all: 3.0,
            edge_rmse: 30.0,
            pareto: false,
            budget: None,
        }
    }

    #[test]
    fn pareto_front_keeps_the_undominated() {
        let pts = [
            (1.0, 10.0), // fastest: on
            (2.0, 5.0),  // on
            (3.0, 6.0),  // dominated by (2, 5)
            (4.0, 1.0),  // on
            (4.0, 2.0),  // dominated by (4, 1): equal time, worse error
            (5.0, 1.0),  // dominated by (4, 1): equal error, slower
            (f64::NAN, 0.1),
            (0.5, f64::NAN),
        ];
        assert_eq!(
            pareto_front(&pts),
            vec![true, true, false, true, false, false, false, false]
        );
        // Equal points are all on it.
        assert_eq!(pareto_front(&[(1.0, 1.0), (1.0, 1.0)]), vec![true, true]);
        assert!(pareto_front(&[]).is_empty());
        let mut rows = vec![
            row(ShadingMode::Flat, 16, 1.0, 9.0),
            row(ShadingMode::Phong, 16, 2.0, 10.0),
        ];
        mark_pareto(&mut rows);
        assert!(rows[0].pareto && !rows[1].pareto);
    }

    #[test]
    fn least_squares_line() {
        let pts: Vec<(f64, f64)> = (0..10)
            .map(|i| (f64::from(i), 3.0 + 2.0 * f64::from(i)))
            .collect();
        let f = fit_line(&pts).unwrap();
        assert!((f.a - 3.0).abs() < 1e-12 && (f.b - 2.0).abs() < 1e-12 && (f.r2 - 1.0).abs() < 1e-12);
        // Symmetric noise around y = x: the slope 1 and intercept 0 are recovered.
        let noisy = [(0.0, 1.0), (0.0, -1.0), (2.0, 3.0), (2.0, 1.0)];
        let f = fit_line(&noisy).unwrap();
        assert!((f.a - 0.0).abs() < 1e-12 && (f.b - 1.0).abs() < 1e-12);
        assert!(f.r2 > 0.0 && f.r2 < 1.0);
        assert_eq!(fit_line(&[(1.0, 2.0)]), None);
        assert_eq!(fit_line(&[(1.0, 2.0), (1.0, 3.0)]), None);
        assert_eq!(fit_line(&[]), None);
    }

    #[test]
    fn csv_has_a_header_and_one_line_per_row() {
        let mut rows = vec![
            row(ShadingMode::Gouraud, 64, 1.23456, 2.5),
            row(ShadingMode::Phong, 512, 10.0, 0.0),
        ];
        rows[1].psnr = f64::INFINITY;
        rows[1].pareto = true;
        let csv = to_csv(&rows);
        let lines: Vec<&str> = csv.lines().collect();
        assert_eq!(lines.len(), 3);
        assert_eq!(lines[0], CSV_HEADER);
        assert_eq!(
            lines[1],
            "gouraud,64,32,3968,1,640,480,1.2346,2.5000,12,40.25,0.99000,3.0000,30.000,false,"
        );
        assert_eq!(
            lines[2],
            "phong,512,256,261120,1,640,480,10.0000,0.0000,12,inf,0.99000,3.0000,30.000,true,"
        );
        let columns = CSV_HEADER.split(',').count();
        assert!(lines.iter().all(|l| l.split(',').count() == columns));
        for col in [
            "mode", "slices", "stacks", "aa", "width", "height", "ms", "rmse", "max", "psnr", "iou", "pareto",
        ] {
            assert!(CSV_HEADER.split(',').any(|c| c == col), "{col}");
        }
        assert!(csv.ends_with('\n'));
        assert_eq!(csv_number(f64::NAN, 2), "nan");
        let table = to_table(&rows);
        assert_eq!(table.lines().count(), 3);
        assert!(table.lines().nth(2).unwrap().trim_end().ends_with('*'));
    }

    #[test]
    fn tessellations_parse_and_count() {
        let t: Tessellation = "128x64".parse().unwrap();
        assert_eq!((t.slices, t.stacks, t.triangles()), (128, 64, 16128));
        assert_eq!("1024X512".parse::<Tessellation>().unwrap().triangles(), 1_046_528);
        for bad in ["", "64", "2x8", "8x1", "ax3", "8x99999"] {
            assert!(bad.parse::<Tessellation>().is_err(), "{bad}");
        }
        let (s, t) = GROWTH_TESSELLATIONS[0];
        assert_eq!(Tessellation { slices: s, stacks: t }.triangles(), 16);
        let (s, t) = GROWTH_TESSELLATIONS[GROWTH_TESSELLATIONS.len() - 1];
        assert!(Tessellation { slices: s, stacks: t }.triangles() > 1_000_000);
    }

    #[test]
    fn quality_settings_are_valid_sphere_settings() {
        for q in [Quality::Draft, Quality::Balanced, Quality::Exact] {
            let (_, s, t) = q.settings();
            assert!(s >= 3 && t >= 2);
        }
        let tris = |q: Quality| {
            let (_, s, t) = q.settings();
            Tessellation { slices: s, stacks: t }.triangles()
        };
        assert!(tris(Quality::Draft) <= tris(Quality::Balanced));
        assert!(tris(Quality::Balanced) <= tris(Quality::Exact));
    }

    #[test]
    fn tick_labels_and_decades() {
        assert_eq!(tick_label(0.01), "0.01");
        assert_eq!(tick_label(0.2), "0.2");
        assert_eq!(tick_label(1.0), "1");
        assert_eq!(tick_label(500.0), "500");
        assert_eq!(decades([0.3, 7.0].into_iter()), (-1, 1));
        assert_eq!(decades([1.0].into_iter()), (0, 1));
        assert_eq!(decades([f64::NAN, 0.0].into_iter()), (0, 1));
    }

    #[test]
    fn a_small_study_measures_and_draws() {
        let size = Size {
            width: 64,
            height: 48,
        };
        let area = exact_area(size).unwrap();
        let tess = Tessellation {
            slices: 16,
            stacks: 8,
        };
        let mut rows = vec![
            measure(
                ShadingMode::Flat,
                tess,
                size,
                &area,
                &mut Renderer::new(),
                0,
                1,
                || {},
            )
            .unwrap(),
            measure(
                ShadingMode::Phong,
                tess,
                size,
                &area,
                &mut Renderer::new(),
                0,
                1,
                || {},
            )
            .unwrap(),
        ];
        mark_pareto(&mut rows);
        assert!(rows.iter().any(|r| r.pareto));
        for r in &rows {
            assert!(r.rmse.is_finite() && r.rmse > 0.0, "{r:?}");
            assert!(r.iou > 0.8 && r.iou <= 1.0, "{r:?}");
            assert!(r.ms >= 0.0);
        }
        let img = chart(&rows, "Test").unwrap();
        assert_eq!(img.dimensions(), CHART_SIZE);
        // The mode colours are drawn.
        for mode in [ShadingMode::Flat, ShadingMode::Phong] {
            let RGBColor(r, g, b) = mode_color(mode);
            assert!(img.pixels().any(|p| p.0 == [r, g, b]), "{mode}");
        }
    }

    #[test]
    fn run_writes_csv_and_png_and_rejects_zero_frames() {
        let dir = std::env::temp_dir().join(format!("trade-test-{}", std::process::id()));
        let mut args = TradeArgs {
            size: Size {
                width: 48,
                height: 36,
            },
            tessellations: vec!["8x4".parse().unwrap(), "16x8".parse().unwrap()],
            frames: 1,
            warmup: 0,
            out_dir: dir.clone(),
            threads: 1,
            growth: false,
            aa: vec![Samples::X1, Samples::X4],
            texture_filters: false,
            texture: None,
        };
        run(&args).unwrap();
        let csv = std::fs::read_to_string(dir.join("trade.csv")).unwrap();
        // Three modes by two tessellations by two sample counts, and the budget's curve.
        assert_eq!(
            csv.lines().count(),
            1 + 3 * 2 * 2 + crate::budget::TRADE_BUDGETS.len()
        );
        assert!(csv.lines().nth(2).unwrap().contains(",4,48,36,"), "{csv}");
        assert!(csv.lines().last().unwrap().ends_with(",10"), "{csv}");
        let img = image::open(dir.join("trade.png")).unwrap();
        assert_eq!((img.width(), img.height()), (900, 620));
        std::fs::remove_dir_all(&dir).ok();
        args.frames = 0;
        assert!(run(&args).unwrap_err().contains("--frames"));
    }
}
