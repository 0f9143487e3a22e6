//! The speed/accuracy study of the seed scene: `phong-raster trade`.
//!
//! For every shading mode and sphere tessellation it measures the frame time (median over
//! a few frames, the spin advancing) and the error against the exact answer
//! ([`phong_raster::reference`]): RMSE, maximum error, PSNR and silhouette IoU. It marks the
//! Pareto front (the configurations no other beats on both time and RMSE), prints the
//! table and writes `trade.csv` and `trade.png` (RMSE against time, log–log).
//!
//! `trade --growth` measures instead how the cost grows: frame time against triangles
//! (640×480, Gouraud, 16 to over a million triangles) and against pixels (320×240 to
//! 3840×2160, sphere 128×64), with the cost per triangle and per pixel fitted by least
//! squares.
//!
//! [`Quality`] names three points of the measured front.

use crate::bench::{progress, tick, time_frames};
use crate::cli::Size;
use clap::Args;
use image::{Rgb, RgbImage};
use phong_raster::components::ShadingMode;
use phong_raster::framebuffer::Framebuffer;
use phong_raster::reference::{compare_nonblack, ExactSphere};
use phong_raster::render::Renderer;
use phong_raster::scene::{self, SceneOptions};
use std::path::PathBuf;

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
    /// The shading mode and sphere tessellation `(mode, slices, stacks)`.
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
    #[arg(long, default_value_t = 21, value_parser = clap::value_parser!(u32).range(1..))]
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
}

/// One configuration of the study and its figures.
#[derive(Debug, Clone, PartialEq)]
pub struct TradeRow {
    /// Shading mode.
    pub mode: ShadingMode,
    /// Sphere tessellation.
    pub tess: Tessellation,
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
    /// On the Pareto front of time and RMSE.
    pub pareto: bool,
}

/// The header row of `trade.csv`.
pub const CSV_HEADER: &str = "mode,slices,stacks,triangles,width,height,ms,rmse,max,psnr,iou,pareto";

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
            "{},{},{},{},{},{},{},{},{},{},{},{}",
            self.mode,
            self.tess.slices,
            self.tess.stacks,
            self.tess.triangles(),
            self.width,
            self.height,
            csv_number(self.ms, 4),
            csv_number(self.rmse, 4),
            csv_number(self.max, 0),
            csv_number(self.psnr, 2),
            csv_number(self.iou, 5),
            self.pareto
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
        "{:<8} {:>9} {:>9} {:>9} {:>9} {:>5} {:>8} {:>8}  {}\n",
        "mode", "sphere", "triangles", "ms", "rmse", "max", "psnr dB", "iou", "pareto"
    );
    for r in rows {
        s.push_str(&format!(
            "{:<8} {:>9} {:>9} {:>9.3} {:>9.3} {:>5} {:>8} {:>8.5}  {}\n",
            r.mode.name(),
            format!("{}x{}", r.tess.slices, r.tess.stacks),
            r.tess.triangles(),
            r.ms,
            r.rmse,
            csv_number(r.max, 0),
            csv_number(r.psnr, 2),
            r.iou,
            if r.pareto { "*" } else { "" }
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
    if !(sxx > 0.0) {
        return None;
    }
    let b = sxy / sxx;
    let a = my - b * mx;
    let r2 = if syy > 0.0 { sxy * sxy / (sxx * syy) } else { 1.0 };
    Some(LineFit { a, b, r2 })
}

/// Measures one configuration: the error of frame 0 against the exact image, and the
/// median time over `frames` frames after `warmup`.
pub fn measure(
    mode: ShadingMode,
    tess: Tessellation,
    size: Size,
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
    let mut fb = Framebuffer::new(size.width, size.height).map_err(|e| e.to_string())?;
    renderer.render(&mut world, &mut fb).map_err(|e| e.to_string())?;
    let acc = compare_nonblack(&ExactSphere::seed(size.width, size.height), fb.color());
    let (times, _) = time_frames(&mut world, &mut fb, renderer, warmup, frames, tick)?;
    Ok(TradeRow {
        mode,
        tess,
        width: size.width,
        height: size.height,
        ms: times.median,
        rmse: acc.rmse,
        max: acc.max,
        psnr: acc.psnr,
        iou: acc.iou,
        pareto: false,
    })
}

/// Sets [`TradeRow::pareto`] on every row from the front of `(ms, rmse)`.
pub fn mark_pareto(rows: &mut [TradeRow]) {
    let pts: Vec<(f64, f64)> = rows.iter().map(|r| (r.ms, r.rmse)).collect();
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
    if args.tessellations.is_empty() {
        return Err("--tessellations needs at least one SLICESxSTACKS".into());
    }
    let per = u64::from(args.warmup) + u64::from(args.frames);
    let bar = progress(per * (ShadingMode::ALL.len() * args.tessellations.len()) as u64);
    let mut renderer = Renderer::builder()
        .threads(usize::from(args.threads))
        .join_calling_thread(true)
        .build()
        .map_err(|e| e.to_string())?;
    let mut rows = Vec::new();
    for mode in ShadingMode::ALL {
        for &tess in &args.tessellations {
            if let Some(bar) = &bar {
                bar.set_message(format!("{mode} {}x{}", tess.slices, tess.stacks));
            }
            rows.push(measure(
                mode,
                tess,
                args.size,
                &mut renderer,
                args.warmup,
                args.frames,
                tick(&bar),
            )?);
        }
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
        "SEED SCENE {}X{}: RMSE VS FRAME TIME (MEDIAN OF {})",
        args.size.width, args.size.height, args.frames
    );
    chart(&rows, &title)
        .save(&png_path)
        .map_err(|e| format!("cannot write {}: {e}", png_path.display()))?;
    println!(
        "seed scene {}x{}, 1 thread, median of {} frames after {} warm-up; error against the exact image \
         in 8-bit steps; * = Pareto front (time, rmse)",
        args.size.width, args.size.height, args.frames, args.warmup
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

// ---- the chart: drawn with `image` only, text from a built-in 3×5 pixel font ----------

/// Colour of each mode in the chart.
pub fn mode_color(mode: ShadingMode) -> Rgb<u8> {
    match mode {
        ShadingMode::Flat => Rgb([228, 26, 28]),
        ShadingMode::Gouraud => Rgb([40, 110, 200]),
        ShadingMode::Phong => Rgb([30, 160, 60]),
    }
}

/// A 3×5 glyph: five rows of three bits, the top row first, the high bit on the left.
fn glyph(c: char) -> [u8; 5] {
    match c.to_ascii_uppercase() {
        '0' => [7, 5, 5, 5, 7],
        '1' => [2, 6, 2, 2, 7],
        '2' => [7, 1, 7, 4, 7],
        '3' => [7, 1, 7, 1, 7],
        '4' => [5, 5, 7, 1, 1],
        '5' => [7, 4, 7, 1, 7],
        '6' => [7, 4, 7, 5, 7],
        '7' => [7, 1, 1, 1, 1],
        '8' => [7, 5, 7, 5, 7],
        '9' => [7, 5, 7, 1, 7],
        'A' => [2, 5, 7, 5, 5],
        'B' => [6, 5, 6, 5, 6],
        'C' => [3, 4, 4, 4, 3],
        'D' => [6, 5, 5, 5, 6],
        'E' => [7, 4, 6, 4, 7],
        'F' => [7, 4, 6, 4, 4],
        'G' => [3, 4, 5, 5, 3],
        'H' => [5, 5, 7, 5, 5],
        'I' => [7, 2, 2, 2, 7],
        'J' => [1, 1, 1, 5, 2],
        'K' => [5, 5, 6, 5, 5],
        'L' => [4, 4, 4, 4, 7],
        'M' => [5, 7, 7, 5, 5],
        'N' => [6, 5, 5, 5, 5],
        'O' => [2, 5, 5, 5, 2],
        'P' => [6, 5, 6, 4, 4],
        'Q' => [2, 5, 5, 6, 3],
        'R' => [6, 5, 6, 5, 5],
        'S' => [3, 4, 2, 1, 6],
        'T' => [7, 2, 2, 2, 2],
        'U' => [5, 5, 5, 5, 7],
        'V' => [5, 5, 5, 5, 2],
        'W' => [5, 5, 7, 7, 5],
        'X' => [5, 5, 2, 5, 5],
        'Y' => [5, 5, 2, 2, 2],
        'Z' => [7, 1, 2, 4, 7],
        '.' => [0, 0, 0, 0, 2],
        ',' => [0, 0, 0, 2, 4],
        '-' => [0, 0, 7, 0, 0],
        '+' => [0, 2, 7, 2, 0],
        '(' => [1, 2, 2, 2, 1],
        ')' => [4, 2, 2, 2, 4],
        '/' => [1, 1, 2, 4, 4],
        ':' => [0, 2, 0, 2, 0],
        '=' => [0, 7, 0, 7, 0],
        '*' => [0, 5, 2, 5, 0],
        _ => [0; 5],
    }
}

struct Canvas {
    img: RgbImage,
}

impl Canvas {
    fn put(&mut self, x: i64, y: i64, c: Rgb<u8>) {
        if x >= 0 && y >= 0 && (x as u32) < self.img.width() && (y as u32) < self.img.height() {
            self.img.put_pixel(x as u32, y as u32, c);
        }
    }

    fn rect(&mut self, x0: i64, y0: i64, x1: i64, y1: i64, c: Rgb<u8>) {
        for y in y0..=y1 {
            for x in x0..=x1 {
                self.put(x, y, c);
            }
        }
    }

    /// A line `thick` pixels wide (a square brush), by stepping along the longer axis.
    fn line(&mut self, (x0, y0): (f64, f64), (x1, y1): (f64, f64), thick: i64, c: Rgb<u8>) {
        let n = (x1 - x0).abs().max((y1 - y0).abs()).ceil().max(1.0) as i64;
        let r0 = -(thick - 1) / 2;
        for k in 0..=n {
            let t = k as f64 / n as f64;
            let (x, y) = (
                (x0 + t * (x1 - x0)).round() as i64,
                (y0 + t * (y1 - y0)).round() as i64,
            );
            self.rect(x + r0, y + r0, x + r0 + thick - 1, y + r0 + thick - 1, c);
        }
    }

    fn disc(&mut self, (cx, cy): (f64, f64), r: f64, c: Rgb<u8>) {
        self.ring((cx, cy), -1.0, r, c);
    }

    fn ring(&mut self, (cx, cy): (f64, f64), r0: f64, r1: f64, c: Rgb<u8>) {
        let (x0, x1) = ((cx - r1).floor() as i64, (cx + r1).ceil() as i64);
        let (y0, y1) = ((cy - r1).floor() as i64, (cy + r1).ceil() as i64);
        for y in y0..=y1 {
            for x in x0..=x1 {
                let d = ((x as f64 + 0.5 - cx).powi(2) + (y as f64 + 0.5 - cy).powi(2)).sqrt();
                if d <= r1 && d > r0 {
                    self.put(x, y, c);
                }
            }
        }
    }

    /// Text with its top-left corner at `(x, y)`, each font pixel `scale` pixels.
    fn text(&mut self, x: i64, y: i64, s: &str, scale: i64, c: Rgb<u8>) {
        for (k, ch) in s.chars().enumerate() {
            let g = glyph(ch);
            let gx = x + k as i64 * 4 * scale;
            for (row, bits) in g.iter().enumerate() {
                for col in 0..3 {
                    if bits >> (2 - col) & 1 == 1 {
                        let (px, py) = (gx + col * scale, y + row as i64 * scale);
                        self.rect(px, py, px + scale - 1, py + scale - 1, c);
                    }
                }
            }
        }
    }
}

/// Width in pixels of `s` drawn by [`Canvas::text`] at `scale`.
fn text_width(s: &str, scale: i64) -> i64 {
    (s.chars().count() as i64 * 4 - 1).max(0) * scale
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

/// The study's chart: RMSE against frame time, both on log scales, one colour per mode,
/// each mode's tessellations joined in order, the Pareto front ringed in black and joined
/// by a dashed black line, a colour key with labels.
pub fn chart(rows: &[TradeRow], title: &str) -> RgbImage {
    const W: u32 = 900;
    const H: u32 = 620;
    let (left, right, top, bottom) = (80.0, W as f64 - 30.0, 60.0, H as f64 - 70.0);
    let mut cv = Canvas {
        img: RgbImage::from_pixel(W, H, Rgb([255, 255, 255])),
    };
    let black = Rgb([0, 0, 0]);
    let grid = Rgb([225, 225, 225]);
    let minor = Rgb([242, 242, 242]);
    // Zero errors cannot be drawn on a log scale: they sit at the bottom edge.
    let (xa, xb) = decades(rows.iter().map(|r| r.ms));
    let (ya, yb) = decades(rows.iter().map(|r| r.rmse));
    let sx = |v: f64| left + (v.log10() - f64::from(xa)) / f64::from(xb - xa) * (right - left);
    let sy = |v: f64| {
        let v = v.max(10f64.powi(ya));
        bottom - (v.log10() - f64::from(ya)) / f64::from(yb - ya) * (bottom - top)
    };
    // Grid: minor lines at 2..9 times each decade, major lines and labels at decades
    // (and at 2 and 5 when there are few decades).
    for (a, b, vertical) in [(xa, xb, true), (ya, yb, false)] {
        let few = b - a <= 2;
        for d in a..=b {
            for m in 1..=9 {
                let v = f64::from(m) * 10f64.powi(d);
                if d == b && m > 1 {
                    break;
                }
                let major = m == 1;
                let labelled = major || (few && (m == 2 || m == 5));
                let colour = if major { grid } else { minor };
                if vertical {
                    let x = sx(v);
                    cv.line((x, top), (x, bottom), 1, colour);
                    cv.line((x, bottom), (x, bottom + if major { 6.0 } else { 3.0 }), 1, black);
                    if labelled {
                        let s = tick_label(v);
                        cv.text(x as i64 - text_width(&s, 2) / 2, bottom as i64 + 10, &s, 2, black);
                    }
                } else {
                    let y = sy(v);
                    cv.line((left, y), (right, y), 1, colour);
                    cv.line((left - if major { 6.0 } else { 3.0 }, y), (left, y), 1, black);
                    if labelled {
                        let s = tick_label(v);
                        cv.text(left as i64 - 10 - text_width(&s, 2), y as i64 - 5, &s, 2, black);
                    }
                }
            }
        }
    }
    cv.line((left, top), (left, bottom), 1, black);
    cv.line((left, bottom), (right, bottom), 1, black);
    cv.line((left, top), (right, top), 1, black);
    cv.line((right, top), (right, bottom), 1, black);
    cv.text(left as i64, 14, title, 2, black);
    cv.text(left as i64, 38, "RMSE (8-BIT STEPS, LOG)", 2, black);
    let xl = "FRAME TIME, MS (LOG)";
    cv.text(
        ((left + right) / 2.0) as i64 - text_width(xl, 2) / 2,
        H as i64 - 28,
        xl,
        2,
        black,
    );
    // Pareto front: a dashed line through the front in time order.
    let mut front: Vec<(f64, f64)> = rows
        .iter()
        .filter(|r| r.pareto)
        .map(|r| (sx(r.ms), sy(r.rmse)))
        .collect();
    front.sort_by(|a, b| a.0.total_cmp(&b.0));
    for w in front.windows(2) {
        let (p, q) = (w[0], w[1]);
        let n = 12;
        for k in (0..n).step_by(2) {
            let t0 = k as f64 / n as f64;
            let t1 = (k + 1) as f64 / n as f64;
            let lerp = |t: f64| (p.0 + t * (q.0 - p.0), p.1 + t * (q.1 - p.1));
            cv.line(lerp(t0), lerp(t1), 1, black);
        }
    }
    for mode in ShadingMode::ALL {
        let c = mode_color(mode);
        let pts: Vec<(f64, f64)> = rows
            .iter()
            .filter(|r| r.mode == mode && r.ms > 0.0 && !r.rmse.is_nan())
            .map(|r| (sx(r.ms), sy(r.rmse)))
            .collect();
        for w in pts.windows(2) {
            cv.line(w[0], w[1], 2, c);
        }
    }
    for r in rows.iter().filter(|r| r.ms > 0.0 && !r.rmse.is_nan()) {
        let p = (sx(r.ms), sy(r.rmse));
        if r.pareto {
            cv.ring(p, 6.0, 8.5, black);
        }
        cv.disc(p, 5.0, mode_color(r.mode));
        let label = r.tess.slices.to_string();
        cv.text(p.0 as i64 + 9, p.1 as i64 - 13, &label, 1, Rgb([90, 90, 90]));
    }
    // The key, top right inside the plot.
    let (kx, mut ky) = (right as i64 - 190, top as i64 + 12);
    cv.rect(
        kx - 10,
        ky - 8,
        right as i64 - 8,
        ky + 4 * 22 + 18,
        Rgb([255, 255, 255]),
    );
    for mode in ShadingMode::ALL {
        cv.disc((kx as f64 + 5.0, ky as f64 + 5.0), 5.0, mode_color(mode));
        cv.text(kx + 18, ky, mode.name(), 2, black);
        ky += 22;
    }
    cv.ring((kx as f64 + 5.0, ky as f64 + 5.0), 6.0, 8.5, black);
    cv.text(kx + 18, ky, "PARETO FRONT", 2, black);
    ky += 22;
    cv.text(kx, ky, "SMALL NUMBERS: SLICES", 1, Rgb([90, 90, 90]));
    cv.img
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
        let mut last = f64::INFINITY;
        for (q, documented) in [
            (Quality::Draft, 2.37),
            (Quality::Balanced, 0.288),
            (Quality::Exact, 0.067),
        ] {
            let (mode, slices, stacks) = q.settings();
            let tess = Tessellation { slices, stacks };
            let row = measure(mode, tess, size, &mut Renderer::new(), 0, 1, || ()).unwrap();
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
            width: 640,
            height: 480,
            ms,
            rmse,
            max: 12.0,
            psnr: 40.25,
            iou: 0.99,
            pareto: false,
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
            "gouraud,64,32,3968,640,480,1.2346,2.5000,12,40.25,0.99000,false"
        );
        assert_eq!(
            lines[2],
            "phong,512,256,261120,640,480,10.0000,0.0000,12,inf,0.99000,true"
        );
        let columns = CSV_HEADER.split(',').count();
        assert!(lines.iter().all(|l| l.split(',').count() == columns));
        for col in [
            "mode", "slices", "stacks", "width", "height", "ms", "rmse", "max", "psnr", "iou", "pareto",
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
        let tess = Tessellation {
            slices: 16,
            stacks: 8,
        };
        let mut rows = vec![
            measure(ShadingMode::Flat, tess, size, &mut Renderer::new(), 0, 1, || {}).unwrap(),
            measure(ShadingMode::Phong, tess, size, &mut Renderer::new(), 0, 1, || {}).unwrap(),
        ];
        mark_pareto(&mut rows);
        assert!(rows.iter().any(|r| r.pareto));
        for r in &rows {
            assert!(r.rmse.is_finite() && r.rmse > 0.0, "{r:?}");
            assert!(r.iou > 0.8 && r.iou <= 1.0, "{r:?}");
            assert!(r.ms >= 0.0);
        }
        let img = chart(&rows, "TEST");
        assert_eq!(img.dimensions(), (900, 620));
        // The mode colours are drawn.
        for mode in [ShadingMode::Flat, ShadingMode::Phong] {
            assert!(img.pixels().any(|p| *p == mode_color(mode)), "{mode}");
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
        };
        run(&args).unwrap();
        let csv = std::fs::read_to_string(dir.join("trade.csv")).unwrap();
        assert_eq!(csv.lines().count(), 1 + 3 * 2);
        let img = image::open(dir.join("trade.png")).unwrap();
        assert_eq!((img.width(), img.height()), (900, 620));
        std::fs::remove_dir_all(&dir).ok();
        args.frames = 0;
        assert!(run(&args).unwrap_err().contains("--frames"));
    }
}
