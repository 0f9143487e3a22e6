//! The command line: `render` for headless frames (and, with later subcommands, the
//! window, benchmarks and the trade study).

use clap::{Args, Parser, Subcommand};
use glam::{DVec3, Vec3};
use phong_raster::components::{Ambient, Camera, Light, Material, Projection, ShadingMode};
use phong_raster::framebuffer::Framebuffer;
use phong_raster::render::Renderer;
use phong_raster::scene::file::Scene;
use phong_raster::scene::{MaterialOverride, SceneOptions};
use phong_raster::{FrameStats, Samples};
use std::path::PathBuf;
use std::time::Instant;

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

/// A vector given as `x,y,z`.
pub fn parse_vec3(s: &str) -> Result<DVec3, String> {
    let parts: Vec<&str> = s.split(',').collect();
    if parts.len() != 3 {
        return Err(format!(
            "'{s}' is not a vector: expected x,y,z, for example -1,1,1"
        ));
    }
    let mut v = [0.0f64; 3];
    for (k, p) in parts.iter().enumerate() {
        v[k] = p
            .trim()
            .parse::<f64>()
            .ok()
            .filter(|x| x.is_finite())
            .ok_or_else(|| format!("'{s}': '{p}' is not a finite number"))?;
    }
    Ok(DVec3::from_array(v))
}

fn field_of_view(s: &str) -> Result<f64, String> {
    let min = f64::from(phong_raster::components::MIN_VIEW).to_degrees();
    match s.parse::<f64>() {
        Ok(v) if v >= min && v < 180.0 => Ok(v),
        _ => Err(format!(
            "'{s}' is not a field of view: expected degrees, at least {min:.1e} and less than 180"
        )),
    }
}

fn half_extent(s: &str) -> Result<f64, String> {
    let min = f64::from(phong_raster::components::MIN_VIEW);
    match s.parse::<f64>() {
        Ok(v) if v.is_finite() && v >= min => Ok(v),
        _ => Err(format!(
            "'{s}' is not a half extent: expected world units, finite and at least {:e} \
             (a smaller one magnifies past what the clip coordinates hold)",
            phong_raster::components::MIN_VIEW
        )),
    }
}

fn positive(s: &str) -> Result<f64, String> {
    match s.parse::<f64>() {
        Ok(v) if v.is_finite() && v > 0.0 => Ok(v),
        _ => Err(format!("'{s}' is not a finite number > 0")),
    }
}

fn parse_samples(s: &str) -> Result<Samples, String> {
    s.parse()
}

fn non_negative(s: &str) -> Result<f32, String> {
    let v: f32 = s.parse().map_err(|_| format!("'{s}' is not a number"))?;
    if v.is_finite() && v >= 0.0 {
        Ok(v)
    } else {
        Err(format!("must be a finite number >= 0, got {s}"))
    }
}

/// What to draw: the seed scene, a model or a scene file, its tessellation, mode and
/// material, the camera and the lights.
#[derive(Debug, Clone, Args)]
pub struct SceneArgs {
    /// Built-in scene (only `seed`: the rotating cyan sphere).
    #[arg(long, default_value = "seed", value_parser = ["seed"], conflicts_with = "obj")]
    pub scene: String,
    /// An OBJ model to draw instead of the sphere, framed to fit the view, in its own
    /// materials (its `mtllib` files) where it has them.
    #[arg(long)]
    pub obj: Option<PathBuf>,
    /// A scene file (TOML: camera, lights, entities) to draw instead of the seed scene.
    /// --mode, --size, --slices/--stacks (every sphere), --quality and the material,
    /// camera and light options override what it says.
    #[arg(long, value_name = "FILE", conflicts_with_all = ["obj", "scene"])]
    pub scene_file: Option<PathBuf>,
    /// Shading mode: flat, gouraud or phong.
    #[arg(long, default_value = "gouraud")]
    pub mode: ShadingMode,
    /// Image size, WIDTHxHEIGHT.
    #[arg(long, default_value = "640x480", allow_hyphen_values = true)]
    pub size: Size,
    /// Sphere slices (around Y), at least 3.
    #[arg(long, allow_negative_numbers = true, default_value_t = 128, value_parser = clap::value_parser!(u32).range(3..=16384))]
    pub slices: u32,
    /// Sphere stacks (pole to pole), at least 2.
    #[arg(long, allow_negative_numbers = true, default_value_t = 64, value_parser = clap::value_parser!(u32).range(2..=16384))]
    pub stacks: u32,
    /// Surface colour, r,g,b in [0, 1] or #RRGGBB (default cyan 0,1,1).
    #[arg(long, value_parser = parse_color)]
    pub color: Option<Vec3>,
    /// Ambient coefficient ka (default 0.4).
    #[arg(long, allow_negative_numbers = true, value_parser = non_negative)]
    pub ka: Option<f32>,
    /// Diffuse coefficient kd (default 0.6).
    #[arg(long, allow_negative_numbers = true, value_parser = non_negative)]
    pub kd: Option<f32>,
    /// Specular coefficient ks (default 0.7).
    #[arg(long, allow_negative_numbers = true, value_parser = non_negative)]
    pub ks: Option<f32>,
    /// Shininess exponent n (default 4).
    #[arg(long, allow_negative_numbers = true, value_parser = non_negative)]
    pub shininess: Option<f32>,
    /// Specular (highlight) colour, r,g,b in [0, 1] or #RRGGBB (default white).
    #[arg(long, value_parser = parse_color)]
    pub specular: Option<Vec3>,
    /// A texture (PNG or JPEG) for the surface colour (times --color): on the sphere
    /// (and a scene file's spheres) and on models with texture coordinates (vt). A file
    /// that cannot be read is an error.
    #[arg(long, value_name = "FILE")]
    pub texture: Option<PathBuf>,
    /// How textures are sampled: nearest, bilinear (the default) or trilinear (mipmaps).
    #[arg(long, value_name = "FILTER")]
    pub texture_filter: Option<phong_raster::texture::Filter>,
    /// The camera and the lights.
    #[command(flatten)]
    pub view: ViewArgs,
    /// A preset error budget from the measured speed/accuracy front: draft is
    /// --max-error 3 (about Gouraud 32x16 at 640x480), balanced 0.3 (Gouraud 128x64),
    /// exact 0.1 (Phong 256x128). --max-error, --mode and --slices/--stacks given win.
    #[arg(long, value_enum)]
    pub quality: Option<crate::trade::Quality>,
    /// Anti-aliasing: samples per pixel, 1 (none, the default), 4, 8 or 16. Overrides a
    /// scene file's `antialiasing`.
    #[arg(long, value_name = "N", value_parser = parse_samples)]
    pub aa: Option<Samples>,
    /// Render threads: 0 for one per core, 1 for none (all work on the calling thread).
    /// The image is the same at every count.
    #[arg(long, default_value_t = 0, allow_negative_numbers = true, value_parser = clap::value_parser!(u16).range(0..=256))]
    pub threads: u16,
    /// The error budget (--max-error, --max-silhouette).
    #[command(flatten)]
    pub budget: crate::budget::BudgetArgs,
    /// Which of the options with defaults were given on the command line (set by
    /// [`note_given`]): only those override a scene file.
    #[arg(skip)]
    pub given: Given,
}

/// Which options with default values were given on the command line.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct Given {
    /// `--mode`.
    pub mode: bool,
    /// `--size`.
    pub size: bool,
    /// `--slices` or `--stacks`.
    pub tessellation: bool,
}

/// The camera and the lights (for the seed scene, a model and a scene file alike).
#[derive(Debug, Clone, Default, Args)]
pub struct ViewArgs {
    /// A perspective camera with this field of view, in degrees across the smaller image
    /// dimension (the seed's camera is orthographic).
    #[arg(long, allow_negative_numbers = true, value_name = "FOV", value_parser = field_of_view, conflicts_with = "orthographic")]
    pub perspective: Option<f64>,
    /// An orthographic camera showing this many world units across half the smaller image
    /// dimension (the seed's is 1.25).
    #[arg(long, allow_negative_numbers = true, value_name = "HALF_EXTENT", value_parser = half_extent)]
    pub orthographic: Option<f64>,
    /// The camera's eye, x,y,z (the seed's is 0,0,10). It looks at --target.
    #[arg(long, value_name = "X,Y,Z", value_parser = parse_vec3, allow_hyphen_values = true)]
    pub eye: Option<DVec3>,
    /// The point the camera looks at, x,y,z (default: the scene's centre when --eye or
    /// --up is given).
    #[arg(long, value_name = "X,Y,Z", value_parser = parse_vec3, allow_hyphen_values = true)]
    pub target: Option<DVec3>,
    /// The camera's up direction, x,y,z (default 0,1,0).
    #[arg(long, value_name = "X,Y,Z", value_parser = parse_vec3, allow_hyphen_values = true)]
    pub up: Option<DVec3>,
    /// A white directional light from this direction (towards the light), x,y,z. May be
    /// given several times; the lights given replace the scene's.
    #[arg(long, value_name = "X,Y,Z", value_parser = parse_vec3, allow_hyphen_values = true)]
    pub light: Vec<DVec3>,
    /// A white point light at this position, x,y,z. May be given several times; the
    /// lights given replace the scene's.
    #[arg(long, value_name = "X,Y,Z", value_parser = parse_vec3, allow_hyphen_values = true)]
    pub point_light: Vec<DVec3>,
    /// The ambient light, r,g,b in [0, 1] or #RRGGBB (default white).
    #[arg(long, value_parser = parse_color)]
    pub ambient: Option<Vec3>,
    /// The background colour, r,g,b in [0, 1] or #RRGGBB (default black).
    #[arg(long, value_parser = parse_color)]
    pub background: Option<Vec3>,
}

impl ViewArgs {
    /// Applies the options to `scene`: its camera, lights, ambient and background.
    pub fn apply(&self, scene: &mut Scene) -> Result<(), String> {
        let mut camera = scene.camera;
        if let Some(fov) = self.perspective {
            camera.projection = Projection::Perspective {
                fov: fov.to_radians() as f32,
            };
        }
        if let Some(h) = self.orthographic {
            camera.projection = Projection::Orthographic {
                half_extent: h as f32,
            };
        }
        if self.eye.is_some() || self.target.is_some() || self.up.is_some() {
            let eye = self.eye.unwrap_or(camera.position);
            let target = self.target.unwrap_or(scene.bounds.0);
            let up = self.up.unwrap_or(DVec3::Y);
            let forward = (target - eye).try_normalize().ok_or_else(|| {
                format!("--eye {eye} and --target {target} are the same point: the camera needs a direction")
            })?;
            if up
                .try_normalize()
                .is_none_or(|u| forward.cross(u).length() < 1e-9)
            {
                return Err(format!(
                    "--up {up} is zero or along the view direction: expected an up direction across it"
                ));
            }
            camera = camera.look_at_with_up(eye, target, up.as_vec3());
        }
        if camera != scene.camera {
            scene.set_camera(camera);
            if let Some(i) = scene.camera_inside_sphere() {
                return Err(format!(
                    "the camera (eye at {}) is inside a sphere of the scene (entity {}), which would show nothing of it: move --eye out",
                    camera.position,
                    scene.entities[i].table + 1
                ));
            }
        }
        if !self.light.is_empty() || !self.point_light.is_empty() {
            let old: Vec<hecs::Entity> = scene
                .world
                .query::<(hecs::Entity, &Light)>()
                .iter()
                .map(|(e, _)| e)
                .collect();
            for e in old {
                let _ = scene.world.despawn(e);
            }
            for &d in &self.light {
                // Scaled before it is normalized, so that very long or very short
                // directions (1e20 or 1e-30 in each component) are directions too.
                let Some(towards) = phong_raster::math::try_unit_f64(d) else {
                    return Err(format!("--light {d}: a light's direction must not be zero"));
                };
                scene.world.spawn((Light::directional(towards),));
            }
            for &p in &self.point_light {
                scene.world.spawn((Light::point(p),));
            }
        }
        if let Some(a) = self.ambient {
            let old: Vec<hecs::Entity> = scene
                .world
                .query::<(hecs::Entity, &Ambient)>()
                .iter()
                .map(|(e, _)| e)
                .collect();
            for e in old {
                let _ = scene.world.despawn(e);
            }
            scene.world.spawn((Ambient(a),));
        }
        if let Some(b) = self.background {
            scene.background = b;
        }
        Ok(())
    }
}

/// Records in `cli` which options with defaults were given on the command line (clap's
/// derive cannot tell a default from a given value).
pub fn note_given(cli: &mut Cli, matches: &clap::ArgMatches) {
    fn given(m: &clap::ArgMatches, id: &str) -> bool {
        m.try_get_raw(id).is_ok() && m.value_source(id) == Some(clap::parser::ValueSource::CommandLine)
    }
    let note = |args: &mut SceneArgs, m: &clap::ArgMatches| {
        args.given = Given {
            mode: given(m, "mode"),
            size: given(m, "size"),
            tessellation: given(m, "slices") || given(m, "stacks"),
        };
    };
    match (&mut cli.command, matches.subcommand()) {
        (None, _) => note(&mut cli.window.scene, matches),
        (Some(Command::Render(args)), Some((_, m))) => note(&mut args.scene, m),
        (Some(Command::Bench(args)), Some((_, m))) => note(&mut args.scene, m),
        _ => {}
    }
}

impl SceneArgs {
    /// The material: the lecture's, with the overrides applied.
    pub fn material(&self) -> Material {
        self.overrides().apply(Material::default())
    }

    /// The material options given (`--color`, `--ka`, `--kd`, `--ks`, `--shininess`,
    /// `--specular`), to set on every material.
    pub fn overrides(&self) -> MaterialOverride {
        MaterialOverride {
            color: self.color,
            ka: self.ka,
            kd: self.kd,
            ks: self.ks,
            shininess: self.shininess,
            specular: self.specular,
        }
    }

    /// The shading mode and sphere tessellation in effect: the `--quality` preset's, or
    /// `--mode`, `--slices` and `--stacks`.
    pub fn effective(&self) -> (ShadingMode, u32, u32) {
        self.quality
            .map(|q| q.settings())
            .unwrap_or((self.mode, self.slices, self.stacks))
    }

    /// The scene at `frame`: the seed scene, the `--obj` model in its place, or the
    /// `--scene-file`, with every option applied. Warnings (a missing MTL file, a scene
    /// without lights) are printed to stderr.
    pub fn scene(&self, frame: f64) -> Result<Scene, String> {
        let (mode, slices, stacks) = self.effective();
        let opts = SceneOptions {
            mode,
            frame,
            material: self.material(),
        };
        let mut scene = match (&self.scene_file, &self.obj) {
            (Some(path), _) => {
                let mut scene = phong_raster::scene::file::load(path).map_err(|e| e.to_string())?;
                if self.given.mode || self.quality.is_some() {
                    scene.set_mode(mode);
                }
                if self.given.tessellation || self.quality.is_some() {
                    scene
                        .set_sphere_tessellation(slices, stacks)
                        .map_err(|e| e.to_string())?;
                }
                scene.override_materials(&self.overrides());
                scene
            }
            (None, Some(path)) => {
                let model = phong_raster::obj::load_obj_model(path).map_err(|e| e.to_string())?;
                for w in &model.warnings {
                    eprintln!("warning: {w}");
                }
                Scene::model(&model.normalized().spatially_ordered(), &opts, &self.overrides())
            }
            (None, None) => Scene::seed(slices, stacks, &opts).map_err(|e| e.to_string())?,
        };
        for w in &scene.warnings {
            eprintln!("warning: {w}");
        }
        self.apply_texture(&mut scene)?;
        self.view.apply(&mut scene)?;
        crate::budget::apply(self, &mut scene)?;
        scene.set_frame(frame);
        Ok(scene)
    }

    /// `--texture` on every surface that takes it, `--texture-filter` on every texture.
    fn apply_texture(&self, scene: &mut Scene) -> Result<(), String> {
        use phong_raster::texture::{Texture, TextureImage};
        if let Some(path) = &self.texture {
            let image = TextureImage::load(path).map_err(|e| e.to_string())?;
            let texture = Texture::new(image, self.texture_filter.unwrap_or_default());
            for w in scene.set_texture(&texture).map_err(|e| e.to_string())? {
                eprintln!("warning: {w}");
            }
        }
        if let Some(filter) = self.texture_filter {
            scene.set_texture_filter(filter);
        }
        Ok(())
    }

    /// The image size: `--size` if given, else the scene file's, else the default.
    pub fn size_of(&self, scene: &Scene) -> Size {
        match scene.size {
            Some((width, height)) if !self.given.size => Size { width, height },
            _ => self.size,
        }
    }

    /// A renderer for `scene`: [`SceneArgs::renderer`] with the scene's background.
    pub fn renderer_for(&self, scene: &Scene) -> Result<Renderer, String> {
        let builder = scene.renderer_builder();
        let builder = match self.aa {
            Some(aa) => builder.antialiasing(aa),
            None => builder,
        };
        builder
            .threads(usize::from(self.threads))
            .join_calling_thread(true)
            .build()
            .map_err(|e| e.to_string())
    }

    /// A renderer with `--threads` threads, the caller's among them (the commands own
    /// their main thread: [`RendererBuilder::join_calling_thread`](phong_raster::RendererBuilder::join_calling_thread)).
    pub fn renderer(&self) -> Result<Renderer, String> {
        Renderer::builder()
            .background(self.view.background.unwrap_or(Vec3::ZERO))
            .antialiasing(self.aa.unwrap_or_default())
            .threads(usize::from(self.threads))
            .join_calling_thread(true)
            .build()
            .map_err(|e| e.to_string())
    }

    /// The world at `frame` ([`SceneArgs::scene`]) and its first drawable entity.
    pub fn world(&self, frame: f64) -> Result<(hecs::World, hecs::Entity), String> {
        let scene = self.scene(frame)?;
        let first = scene
            .entities
            .first()
            .map(|e| e.entity)
            .ok_or("the scene has no entities")?;
        Ok((scene.world, first))
    }
}

/// `render`: one frame to a PNG, or an animation.
#[derive(Debug, Clone, Args)]
pub struct RenderArgs {
    /// The scene.
    #[command(flatten)]
    pub scene: SceneArgs,
    /// Frame index of the animation (60 frames a second): the seed's model is turned
    /// RotY(frame · 3°), a scene file's spins turn by rate · frame / 60.
    #[arg(long, default_value_t = 0.0, allow_negative_numbers = true, value_parser = finite, conflicts_with = "frames")]
    pub frame: f64,
    /// Render the frames A..B (B excluded; A..=B includes it) as an animation: --out
    /// spin.gif writes an animated GIF, spin.png (or .apng) an animated PNG, and a folder
    /// (an existing one, a path ending in /, or one without an extension) one
    /// frame-NNNN.png per frame.
    #[arg(long, value_name = "A..B", value_parser = crate::animate::parse_frames, allow_hyphen_values = true)]
    pub frames: Option<std::ops::Range<i64>>,
    /// Playback rate of an animation, frames per second (a GIF's delays are whole
    /// hundredths of a second, so it plays at 100/round(100/fps)).
    #[arg(long, allow_negative_numbers = true, default_value_t = 50.0, value_parser = positive)]
    pub fps: f64,
    /// Output file (PNG; with --frames a GIF, an animated PNG or a folder).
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
    let t0 = Instant::now();
    let mut scene = args.scene.scene(args.frame)?;
    let loaded = t0.elapsed();
    let size = args.scene.size_of(&scene);
    let mut fb = Framebuffer::new(size.width, size.height).map_err(|e| e.to_string())?;
    let mut renderer = args.scene.renderer_for(&scene)?;
    if let Some(frames) = &args.frames {
        return crate::animate::run(&mut scene, &mut renderer, &mut fb, frames.clone(), args);
    }
    let t1 = Instant::now();
    let stats = renderer
        .render(&mut scene.world, &mut fb)
        .map_err(|e| e.to_string())?;
    let rendered = t1.elapsed();
    let png = args
        .out
        .extension()
        .and_then(|e| e.to_str())
        .map(str::to_ascii_lowercase);
    if !matches!(png.as_deref(), Some("png")) {
        eprintln!(
            "warning: {} is written as a PNG image, whatever its name says",
            args.out.display()
        );
    }
    fb.save_png(&args.out).map_err(|e| e.to_string())?;
    eprintln!(
        "wrote {} ({}x{}, {}, aa {}x): {} triangles, {} after culling, {} pixels written; loaded in {:.1} ms, rendered in {:.1} ms",
        args.out.display(),
        size.width,
        size.height,
        describe_frame(&args.scene, &scene, &stats),
        renderer.antialiasing(),
        stats.triangles_in,
        stats.triangles_front(),
        stats.pixels_written,
        loaded.as_secs_f64() * 1e3,
        rendered.as_secs_f64() * 1e3,
    );
    let camera = scene.world.query::<&Camera>().iter().next().copied();
    if let Some(why) = nothing_drawn(&stats, camera.as_ref()) {
        eprintln!("warning: nothing was drawn, the image is the background alone: {why}");
    }
    Ok(())
}

/// Why a frame wrote no pixel, from its counts (`None` when it wrote some), so that an
/// empty picture comes with a reason rather than silently.
pub fn nothing_drawn(stats: &FrameStats, camera: Option<&Camera>) -> Option<String> {
    if stats.pixels_written > 0 {
        return None;
    }
    let planes = camera.map_or(String::new(), |c| {
        format!(" (depth from {} to {} in front of the eye)", c.near, c.far)
    });
    let considered = stats.triangles_in - stats.triangles_skipped;
    Some(if stats.entities == 0 {
        "the scene has no drawable entity".into()
    } else if stats.entities_nonfinite == stats.entities {
        "no entity has a finite transform".into()
    } else if stats.entities_culled == stats.entities {
        format!("every entity lies outside the view volume{planes}")
    } else if stats.triangles_degenerate == considered {
        "every triangle has zero area (its corners coincide or lie on a line)".into()
    } else if stats.triangles_front() == 0 {
        "every triangle faces away from the camera".into()
    } else if stats.triangles_outside + stats.triangles_degenerate_screen >= stats.triangles_front() {
        format!("every front-facing triangle lies outside the view volume{planes} or has no area on screen")
    } else {
        "no front-facing triangle covers a pixel centre (too small or too thin at this size)".into()
    })
}

/// What is drawn, for messages: the mode, or a scene file's summary.
pub fn describe(args: &SceneArgs, scene: &Scene) -> String {
    match &args.scene_file {
        Some(_) => scene.summary.to_string(),
        None => args.effective().0.to_string(),
    }
}

/// [`describe`], with the levels the budget chose (when there is one) and a warning,
/// once, when no level met it.
pub fn describe_frame(args: &SceneArgs, scene: &Scene, stats: &phong_raster::FrameStats) -> String {
    crate::budget::describe(args, scene, stats, describe(args, scene))
}
