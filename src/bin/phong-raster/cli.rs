//! The command line: `render` for headless frames (and, with later subcommands, the
//! window, benchmarks and the trade study).

use clap::{Args, Parser, Subcommand};
use glam::Vec3;
use phong_raster::components::{Material, ShadingMode};
use phong_raster::framebuffer::Framebuffer;
use phong_raster::mesh::Mesh;
use phong_raster::render::Renderer;
use phong_raster::scene::{self, SceneOptions};
use std::path::PathBuf;

/// Top-level command line. Without a subcommand it opens the window with the
/// rotating sphere; the window's options are then given directly.
#[derive(Debug, Parser)]
#[command(
    name = "phong-raster",
    version,
    about = "A CPU rasterizer for the Phong reflection model: flat, Gouraud and Phong shading",
    args_conflicts_with_subcommands = true
)]
pub struct Cli {
    /// What to do (default: the window).
    #[command(subcommand)]
    pub command: Option<Command>,
    /// Options of the window, when no subcommand is given.
    #[command(flatten)]
    pub window: crate::window::WindowArgs,
}

/// Subcommands.
#[derive(Debug, Subcommand)]
pub enum Command {
    /// Render one frame headlessly to a PNG file.
    Render(RenderArgs),
    /// Time frames of a configuration: median and p95 frame times and work counts.
    Bench(crate::bench::BenchArgs),
    /// The speed/accuracy study of the seed scene: trade.csv, trade.png and a table.
    Trade(crate::trade::TradeArgs),
    /// Compare two PNG images: RMSE, max, PSNR, IoU; exit 1 beyond the tolerance.
    Compare(crate::compare::CompareArgs),
}

/// Runs the parsed command line; returns a message for the user on failure.
pub fn run(cli: &Cli) -> Result<(), String> {
    match &cli.command {
        None => crate::window::run(&cli.window),
        Some(Command::Render(args)) => render(args),
        Some(Command::Bench(args)) => crate::bench::run(args),
        Some(Command::Trade(args)) => crate::trade::run(args),
        Some(Command::Compare(args)) => crate::compare::run(args),
    }
}

/// An image size `WxH`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Size {
    /// Width in pixels.
    pub width: u32,
    /// Height in pixels.
    pub height: u32,
}

impl std::str::FromStr for Size {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        let (w, h) = s
            .split_once(['x', 'X'])
            .ok_or_else(|| format!("'{s}' is not a size: expected WIDTHxHEIGHT, for example 640x480"))?;
        let parse = |t: &str, what: &str| {
            t.trim()
                .parse::<u32>()
                .map_err(|_| format!("'{s}': the {what} '{t}' is not a whole number"))
        };
        let size = Size {
            width: parse(w, "width")?,
            height: parse(h, "height")?,
        };
        phong_raster::framebuffer::check_size(size.width, size.height).map_err(|e| e.to_string())?;
        Ok(size)
    }
}

/// A colour given as `r,g,b` (each in `[0, 1]`) or `#RRGGBB`.
pub fn parse_color(s: &str) -> Result<Vec3, String> {
    if let Some(hex) = s.strip_prefix('#') {
        if hex.len() == 6 {
            if let Ok(v) = u32::from_str_radix(hex, 16) {
                let c = |k: u32| ((v >> k) & 0xFF) as f32 / 255.0;
                return Ok(Vec3::new(c(16), c(8), c(0)));
            }
        }
        return Err(format!("'{s}' is not a colour: expected #RRGGBB or r,g,b"));
    }
    let parts: Vec<&str> = s.split(',').collect();
    if parts.len() != 3 {
        return Err(format!(
            "'{s}' is not a colour: expected r,g,b (each 0..1) or #RRGGBB"
        ));
    }
    let mut c = [0.0f32; 3];
    for (k, p) in parts.iter().enumerate() {
        let v: f32 = p
            .trim()
            .parse()
            .map_err(|_| format!("'{s}': '{p}' is not a number"))?;
        if !(0.0..=1.0).contains(&v) {
            return Err(format!("'{s}': each channel must be in [0, 1], got {v}"));
        }
        c[k] = v;
    }
    Ok(Vec3::from_array(c))
}

fn non_negative(s: &str) -> Result<f32, String> {
    let v: f32 = s.parse().map_err(|_| format!("'{s}' is not a number"))?;
    if v.is_finite() && v >= 0.0 {
        Ok(v)
    } else {
        Err(format!("must be a finite number >= 0, got {s}"))
    }
}

/// What to draw: the seed scene or a model, its tessellation, mode and material.
#[derive(Debug, Clone, Args)]
pub struct SceneArgs {
    /// Built-in scene (only `seed`: the rotating cyan sphere).
    #[arg(long, default_value = "seed", value_parser = ["seed"], conflicts_with = "obj")]
    pub scene: String,
    /// An OBJ model to draw instead of the sphere, framed to fit the view.
    #[arg(long)]
    pub obj: Option<PathBuf>,
    /// Shading mode: flat, gouraud or phong.
    #[arg(long, default_value = "gouraud")]
    pub mode: ShadingMode,
    /// Image size, WIDTHxHEIGHT.
    #[arg(long, default_value = "640x480")]
    pub size: Size,
    /// Sphere slices (around Y), at least 3.
    #[arg(long, default_value_t = 128, value_parser = clap::value_parser!(u32).range(3..=16384))]
    pub slices: u32,
    /// Sphere stacks (pole to pole), at least 2.
    #[arg(long, default_value_t = 64, value_parser = clap::value_parser!(u32).range(2..=16384))]
    pub stacks: u32,
    /// Surface colour, r,g,b in [0, 1] or #RRGGBB (default cyan 0,1,1).
    #[arg(long, value_parser = parse_color)]
    pub color: Option<Vec3>,
    /// Ambient coefficient ka (default 0.4).
    #[arg(long, value_parser = non_negative)]
    pub ka: Option<f32>,
    /// Diffuse coefficient kd (default 0.6).
    #[arg(long, value_parser = non_negative)]
    pub kd: Option<f32>,
    /// Specular coefficient ks (default 0.7).
    #[arg(long, value_parser = non_negative)]
    pub ks: Option<f32>,
    /// Shininess exponent n (default 4).
    #[arg(long, value_parser = non_negative)]
    pub shininess: Option<f32>,
    /// A preset from the measured speed/accuracy front (draft: Gouraud 32x16; balanced:
    /// Gouraud 128x64; exact: Phong 256x128). Overrides --mode, --slices and --stacks.
    #[arg(long, value_enum)]
    pub quality: Option<crate::trade::Quality>,
    /// Render threads: 0 for one per core, 1 for none (all work on the calling thread).
    /// The image is the same at every count.
    #[arg(long, default_value_t = 0, value_parser = clap::value_parser!(u16).range(0..=256))]
    pub threads: u16,
}

impl SceneArgs {
    /// The material: the lecture's, with the overrides applied.
    pub fn material(&self) -> Material {
        let d = Material::default();
        Material {
            color: self.color.unwrap_or(d.color),
            ka: self.ka.unwrap_or(d.ka),
            kd: self.kd.unwrap_or(d.kd),
            ks: self.ks.unwrap_or(d.ks),
            shininess: self.shininess.unwrap_or(d.shininess),
            specular: d.specular,
        }
    }

    /// The shading mode and sphere tessellation in effect: the `--quality` preset's, or
    /// `--mode`, `--slices` and `--stacks`.
    pub fn effective(&self) -> (ShadingMode, u32, u32) {
        self.quality
            .map(|q| q.settings())
            .unwrap_or((self.mode, self.slices, self.stacks))
    }

    /// The mesh to draw: the sphere, or the model loaded and framed.
    pub fn mesh(&self) -> Result<Mesh, String> {
        match &self.obj {
            Some(path) => Ok(phong_raster::obj::load_obj(path)
                .map_err(|e| e.to_string())?
                .normalized()),
            None => {
                let (_, slices, stacks) = self.effective();
                Mesh::uv_sphere(slices, stacks).map_err(|e| e.to_string())
            }
        }
    }

    /// A renderer with `--threads` threads, the caller's among them (the commands own
    /// their main thread: [`Renderer::with_threads_on_this_thread`]).
    pub fn renderer(&self) -> Result<Renderer, String> {
        Renderer::builder()
            .threads(usize::from(self.threads))
            .join_calling_thread(true)
            .build()
            .map_err(|e| e.to_string())
    }

    /// The world at `frame`.
    pub fn world(&self, frame: f64) -> Result<(hecs::World, hecs::Entity), String> {
        let opts = SceneOptions {
            mode: self.effective().0,
            frame,
            material: self.material(),
        };
        Ok(scene::model(self.mesh()?, &opts))
    }
}

/// `render`: one frame to a PNG.
#[derive(Debug, Clone, Args)]
pub struct RenderArgs {
    /// The scene.
    #[command(flatten)]
    pub scene: SceneArgs,
    /// Frame index of the seed animation: the model is turned RotY(frame · 3°).
    #[arg(long, default_value_t = 0.0, allow_negative_numbers = true, value_parser = finite)]
    pub frame: f64,
    /// Output PNG file.
    #[arg(long, default_value = "frame.png")]
    pub out: PathBuf,
}

fn finite(s: &str) -> Result<f64, String> {
    match s.parse::<f64>() {
        Ok(v) if v.is_finite() => Ok(v),
        _ => Err(format!("'{s}' is not a finite number")),
    }
}

/// Runs `render`; returns a message for the user on failure.
pub fn render(args: &RenderArgs) -> Result<(), String> {
    let (mut world, _) = args.scene.world(args.frame)?;
    let size = args.scene.size;
    let mut fb = Framebuffer::new(size.width, size.height).map_err(|e| e.to_string())?;
    let stats = args
        .scene
        .renderer()?
        .render(&mut world, &mut fb)
        .map_err(|e| e.to_string())?;
    fb.save_png(&args.out).map_err(|e| e.to_string())?;
    eprintln!(
        "wrote {} ({}x{}, {}): {} triangles, {} after culling, {} pixels written",
        args.out.display(),
        size.width,
        size.height,
        args.scene.effective().0,
        stats.triangles_in,
        stats.triangles_front(),
        stats.pixels_written
    );
    Ok(())
}
