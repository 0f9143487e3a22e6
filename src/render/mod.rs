//! The renderer: runs the systems over a world, in order, into a [`Framebuffer`].
//!
//! A frame ([`Renderer::render`]): the frame context is built whole (the `context`
//! module: the camera checked, the projection, the lights in view space); each drawable
//! entity gets its working set ([`RenderCache`]) on first sight; the transform system
//! runs (with the whole-entity culling), then the renderer decides whether the frame
//! needs the depth test; the per-vertex and per-face systems run, and the fill, in one
//! band of rows per thread (the `bands` module), all inside one entry into the
//! renderer's thread pool (`pool`). The systems and their order are described in the
//! module doc of `systems` (public with the `internals` feature).

pub use crate::systems::{FrameStats, RenderCache};

mod bands;
pub(crate) mod context;
mod multisample;
mod pool;

pub use multisample::{sample_bytes, MAX_SAMPLE_BYTES};

pub(crate) use context::frame_context;

use crate::components::{Material, MeshRef, Transform};
use crate::framebuffer::Framebuffer;
use crate::raster::Scissor;
use crate::samples::Samples;
use crate::systems;
use bands::Bands;
use context::{FrameContext, RigGenerations, Settings};
use glam::Vec3;
use hecs::World;
use std::sync::Arc;

/// Why a world cannot be rendered (drawing itself never fails: a degenerate or
/// non-finite triangle draws nothing and is counted in [`FrameStats`]).
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum RenderError {
    /// The world has no entity with a [`Camera`](crate::Camera).
    #[error("the world has no camera: spawn an entity with a Camera component")]
    NoCamera,
    /// The world has more than one [`Camera`](crate::Camera): which one draws would be
    /// a guess. Keep one (a second view is a second world, or the camera component
    /// swapped between frames).
    #[error("the world has {0} cameras: keep exactly one Camera component")]
    SeveralCameras(usize),
    /// The camera's numbers are unusable.
    #[error("bad camera: {0}")]
    BadCamera(String),
    /// The thread pool could not be started.
    #[error("cannot start the render threads: {0}")]
    Threads(String),
    /// Anti-aliasing with a depth test keeps a colour and a depth per sample, and this
    /// image would need more than [`MAX_SAMPLE_BYTES`] of them.
    #[error(
        "anti-aliasing {width}x{height} at {samples} samples with a depth test needs {} MB of sample buffers, more than the {} MB allowed: use fewer samples or a smaller image",
        bytes / 1_000_000,
        MAX_SAMPLE_BYTES / 1_000_000
    )]
    SampleMemory {
        /// Samples per pixel.
        samples: u32,
        /// Image width.
        width: u32,
        /// Image height.
        height: u32,
        /// The bytes the sample buffers would take.
        bytes: u64,
    },
}

/// Renders worlds into framebuffers. Holds nothing per frame that allocates: the
/// per-entity working sets live in each entity's [`RenderCache`] component.
///
/// Made by [`Renderer::new`] (one thread, black background) or, for anything else,
/// [`Renderer::builder`]:
///
/// ```
/// use phong_raster::prelude::*;
/// let mut renderer = Renderer::builder()
///     .threads(2)
///     .background(Vec3::new(0.1, 0.1, 0.2))
///     .build()
///     .unwrap();
/// let (mut world, _) = scene::seed(32, 16, &SceneOptions::default()).unwrap();
/// let mut fb = Framebuffer::new(64, 48).unwrap();
/// renderer.render(&mut world, &mut fb).unwrap();
/// assert_eq!(fb.rgb(0, 0), Some([26, 26, 51])); // round(255 · c) per channel
/// ```
///
/// With more than one thread the fill splits the image into bands of rows, one per
/// thread, each with the share of the estimated work that made the bands of the last
/// frames finish together (every band walks every face, so few bands are best), that
/// threads take whole, so no two threads write one pixel and
/// the fill takes no locks; every pixel is computed by the same arithmetic whichever
/// band it is in, so the image is identical at every thread count.
#[derive(Debug, Clone)]
pub struct Renderer {
    options: Options,
    threads: usize,
    pool: Option<Arc<rayon::ThreadPool>>,
    /// The lights of the frames before: the rig generation, and the lists the next
    /// frame's context reuses.
    rigs: RigGenerations,
    /// The band split's scratch and the bands' learnt shares of the work.
    bands: Bands,
    /// The multisample buffers, allocated when a frame first needs them.
    samples: multisample::SampleBuffers,
}

/// What a [`RendererBuilder`] sets besides the threads.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
struct Options {
    /// The background, `0x00RRGGBB`.
    background: u32,
    skip_depth_when_convex: bool,
    masked_rows: bool,
    adaptive_bands: bool,
    /// Samples per pixel.
    samples: Samples,
}

impl Default for Options {
    fn default() -> Self {
        Options {
            background: 0,
            skip_depth_when_convex: true,
            masked_rows: true,
            adaptive_bands: true,
            samples: Samples::X1,
        }
    }
}

/// Sets up a [`Renderer`]: `Renderer::builder().threads(2).build()`. Every setting has
/// a default, so `Renderer::builder().build()` is [`Renderer::new`].
///
/// The last three settings are optimisations that change no pixel (the project's tests
/// hold each on and off to the same image); they are here to measure what they buy.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[must_use = "a builder does nothing until `build` is called"]
pub struct RendererBuilder {
    options: Options,
    threads: usize,
    join_calling_thread: bool,
}

impl Default for RendererBuilder {
    fn default() -> Self {
        RendererBuilder {
            options: Options::default(),
            threads: 1,
            join_calling_thread: false,
        }
    }
}

impl RendererBuilder {
    /// How many threads draw a frame (1, the default: all work on the caller's thread;
    /// `0`: one per available core). With more than one, the renderer owns a thread pool
    /// of that size; the image is the same at every count.
    pub fn threads(mut self, threads: usize) -> Self {
        self.threads = threads;
        self
    }

    /// Makes the calling thread one of the renderer's [`threads`](Self::threads)
    /// (off by default): a frame rendered from it starts on it at once, instead of being
    /// handed to a pool thread (which must be woken) while the caller sleeps until it is
    /// done. Worth about 0.05 ms a frame at 1080p on two cores (see the README's speed
    /// section).
    ///
    /// The cost: the thread joins the renderer's rayon pool for good (rayon's
    /// `ThreadPoolBuilder::use_current_thread`; the pool's registry is leaked, and
    /// rayon calls made later on this thread go to it, on one thread once the renderer
    /// is dropped). So use it on a thread that does little other rayon work, such as
    /// an application's main loop: the `phong-raster` commands do. On a thread that
    /// already belongs to a pool it is ignored.
    pub fn join_calling_thread(mut self, join: bool) -> Self {
        self.join_calling_thread = join;
        self
    }

    /// The background colour, linear RGB in `[0, 1]` (black by default), stored as
    /// every other colour is: `round(255·c)` per channel after clamping.
    pub fn background(mut self, color: Vec3) -> Self {
        self.options.background = crate::optics::pack(color);
        self
    }

    /// Whether a frame that is one convex mesh (the sphere) skips the depth buffer: its
    /// front faces cannot overlap, so neither the test nor the clear changes a pixel (on
    /// by default).
    pub fn skip_depth_when_convex(mut self, skip: bool) -> Self {
        self.options.skip_depth_when_convex = skip;
        self
    }

    /// Anti-aliasing: the samples per pixel ([`Samples::X1`], the default, is the plain
    /// renderer, pixel for pixel). With more, coverage (and depth, where the frame needs
    /// the test) is decided per sample, the colour shaded once per pixel per triangle,
    /// and each pixel is the mean of its samples (see [`crate::samples`]).
    ///
    /// ```
    /// use phong_raster::prelude::*;
    /// let mut renderer = Renderer::builder().antialiasing(Samples::X4).build().unwrap();
    /// let (mut world, _) = scene::seed(32, 16, &SceneOptions::default()).unwrap();
    /// let mut fb = Framebuffer::new(64, 48).unwrap();
    /// renderer.render(&mut world, &mut fb).unwrap();
    /// assert_eq!(renderer.antialiasing(), Samples::X4);
    /// ```
    pub fn antialiasing(mut self, samples: Samples) -> Self {
        self.options.samples = samples;
        self
    }

    /// Whether rows are written with masked SIMD stores where the CPU has them (AVX2,
    /// detected at run time; on by default). Off, the portable span loops write them.
    pub fn masked_rows(mut self, masked: bool) -> Self {
        self.options.masked_rows = masked;
        self
    }

    /// Whether the fill's work is shared among the threads' bands of rows as the last
    /// frames' band times say (on by default); off, every band gets an even share of
    /// the estimated work.
    pub fn adaptive_bands(mut self, adaptive: bool) -> Self {
        self.options.adaptive_bands = adaptive;
        self
    }

    /// The renderer; fails only when its thread pool cannot be started.
    pub fn build(self) -> Result<Renderer, RenderError> {
        let mut r = Renderer::with_pool(self.threads, self.join_calling_thread)?;
        r.options = self.options;
        Ok(r)
    }
}

impl Default for Renderer {
    fn default() -> Self {
        Renderer {
            options: Options::default(),
            threads: 1,
            pool: None,
            rigs: RigGenerations::default(),
            bands: Bands::default(),
            samples: multisample::SampleBuffers::default(),
        }
    }
}

impl Renderer {
    /// A single-threaded renderer with a black background: `Renderer::builder().build()`.
    pub fn new() -> Self {
        Self::default()
    }

    /// A [`RendererBuilder`] with every setting at its default.
    pub fn builder() -> RendererBuilder {
        RendererBuilder::default()
    }

    fn with_pool(threads: usize, on_this_thread: bool) -> Result<Self, RenderError> {
        let threads = if threads == 0 {
            pool::default_threads()
        } else {
            threads
        };
        Ok(Renderer {
            threads,
            pool: pool::thread_pool(threads, on_this_thread)?,
            ..Self::default()
        })
    }

    /// The number of threads a frame uses.
    pub fn threads(&self) -> usize {
        self.threads
    }

    /// The background, `0x00RRGGBB` as the framebuffer stores it.
    pub fn background(&self) -> u32 {
        self.options.background
    }

    /// The samples per pixel ([`RendererBuilder::antialiasing`]).
    pub fn antialiasing(&self) -> Samples {
        self.options.samples
    }

    /// Changes the samples per pixel from the next frame on (the buffers a count needs
    /// are allocated by the first frame that uses it, and kept).
    pub fn set_antialiasing(&mut self, samples: Samples) {
        self.options.samples = samples;
    }

    /// [`RendererBuilder::skip_depth_when_convex`] on a built renderer (`internals`:
    /// for benchmarks that compare both on one renderer).
    #[cfg(feature = "internals")]
    #[doc(hidden)]
    pub fn set_skip_depth_when_convex(&mut self, skip: bool) {
        self.options.skip_depth_when_convex = skip;
    }

    /// [`RendererBuilder::masked_rows`] on a built renderer (`internals`).
    #[cfg(feature = "internals")]
    #[doc(hidden)]
    pub fn set_masked_rows(&mut self, masked: bool) {
        self.options.masked_rows = masked;
    }

    /// [`RendererBuilder::adaptive_bands`] on a built renderer (`internals`).
    #[cfg(feature = "internals")]
    #[doc(hidden)]
    pub fn set_adaptive_bands(&mut self, adaptive: bool) {
        self.options.adaptive_bands = adaptive;
    }

    /// One whole frame: the rotation system by `dt` seconds, then [`Renderer::render`].
    pub fn frame(
        &mut self,
        world: &mut World,
        dt: f32,
        fb: &mut Framebuffer,
    ) -> Result<FrameStats, RenderError> {
        systems::rotation::run(world, dt);
        self.render(world, fb)
    }

    /// How many pixels of the current frame saturate: some channel of the unclamped
    /// colour is above 1 and is clipped by the final clamp (`ka + kd + ks > 1`, or many
    /// lights). Renders one diagnostic frame into `fb` with every material's colours
    /// halved: halving is exact in binary floating point and the model is linear in
    /// the colours, so a channel ends at 128 or more exactly when its full value is
    /// 1 or more. The materials are restored (exactly) afterwards; `fb` then holds the
    /// half-bright frame. Costs one frame; the hot loops carry no counter.
    ///
    /// ```
    /// use phong_raster::{framebuffer::Framebuffer, render::Renderer, scene};
    /// let (mut world, _) = scene::seed(32, 16, &scene::SceneOptions::default()).unwrap();
    /// let mut fb = Framebuffer::new(160, 120).unwrap();
    /// // The seed's highlight reaches 0.6 + 0.4 + 0.7 = 1.7 in green and blue.
    /// assert!(Renderer::new().saturated_pixels(&mut world, &mut fb).unwrap() > 0);
    /// ```
    pub fn saturated_pixels(&mut self, world: &mut World, fb: &mut Framebuffer) -> Result<u64, RenderError> {
        // A drawable entity without a Material is drawn in the default one: give it that
        // material, explicitly, for the diagnostic frame, so that it is halved too.
        let implicit: Vec<hecs::Entity> = world
            .query::<hecs::Entity>()
            .with::<(&MeshRef, &Transform)>()
            .without::<&Material>()
            .iter()
            .collect();
        for &e in &implicit {
            // The entity exists: it was just found by the query.
            let _ = world.insert_one(e, Material::default());
        }
        let scale = |world: &mut World, k: f32| {
            for m in world.query_mut::<&mut Material>() {
                m.color *= k;
                m.specular *= k;
            }
        };
        scale(world, 0.5);
        let result = self.render(world, fb);
        scale(world, 2.0);
        for &e in &implicit {
            let _ = world.remove_one::<Material>(e);
        }
        result?;
        let half = self.options.background;
        Ok(fb
            .color()
            .iter()
            .filter(|&&c| c != half && crate::framebuffer::unpack(c).iter().any(|&v| v >= 128))
            .count() as u64)
    }

    /// Renders the world as it is (no rotation) into `fb`: clears it, then runs the
    /// transform (with the whole-entity culling), back-face culling, normal
    /// transformation, view-volume, shading and fill systems.
    ///
    /// What the world needs: exactly one [`Camera`] (none or several is an error), any
    /// number of [`Light`]s (none: only the ambient term shows) and [`Ambient`]s (summed;
    /// none means white, 1). Drawn are the entities with a [`MeshRef`] and a
    /// [`Transform`]; one without a [`Material`] or a [`ShadingMode`] is drawn with
    /// their defaults (the lecture's cyan, Gouraud).
    ///
    /// What it writes into the world: a [`RenderCache`] on each drawable entity, the
    /// first time it sees it (the entity's working set, reused frame after frame), and
    /// nothing else.
    ///
    /// [`Camera`]: crate::Camera
    /// [`Light`]: crate::Light
    /// [`Ambient`]: crate::Ambient
    /// [`ShadingMode`]: crate::ShadingMode
    pub fn render(&mut self, world: &mut World, fb: &mut Framebuffer) -> Result<FrameStats, RenderError> {
        let settings = Settings {
            parallel: self.pool.is_some(),
            masked_rows: self.options.masked_rows,
            samples: self.options.samples,
        };
        let ctx = FrameContext::new(world, fb.width(), fb.height(), settings, &mut self.rigs)?;
        attach_working_sets(world);
        let mut stats = FrameStats::default();
        systems::level_of_detail::run(world, &ctx, &mut stats);
        systems::transform::run(world, &ctx, &mut stats);
        // Decided on what the entity culling left: the fill's bands get depth rows only
        // when the frame needs the test (the fill tests exactly when it has them).
        let depth_test = !self.options.skip_depth_when_convex || needs_depth_test(world);
        stats.depth_test = depth_test;
        let per_vertex = |world: &mut World, stats: &mut FrameStats| {
            systems::back_faces::run(world, ctx.parallel, stats);
            systems::normals::run(world, &ctx);
            systems::view_volume::run(world, &ctx, stats);
            systems::shading::run(world, &ctx);
        };
        let size = (fb.width() as usize, fb.height() as usize);
        let (samples, background) = (self.options.samples, self.options.background);
        // Without a depth test, anti-aliasing takes the coverage storage, which needs the
        // silhouette (exact unless a drawn face is clipped: then the per-sample storage).
        // The coverage storage blends only the silhouette's pixels, so a flat-shaded mesh,
        // whose colour jumps at every inner edge, takes the per-sample storage too.
        let coverage = samples != Samples::X1 && !depth_test && !any_flat(world);
        let silhouette = |world: &mut World| {
            if !coverage {
                return false;
            }
            systems::silhouette::run(world);
            world
                .query::<&RenderCache>()
                .iter()
                .all(|p| !p.visible || p.silhouette_exact)
        };
        let per_sample = |exact: bool| depth_test || !exact;
        // With samples, the depth is tested in the sample buffers: the framebuffer's own
        // is neither cleared nor written.
        let fb_depth = depth_test && samples == Samples::X1;
        // Refused before anything is drawn when the per-sample storage would not fit.
        if depth_test {
            self.samples
                .frame(samples, true, size, background, self.threads)?;
        }
        let touched = match &self.pool {
            None => {
                per_vertex(world, &mut stats);
                let exact = silhouette(world);
                let samples = self
                    .samples
                    .frame(samples, per_sample(exact), size, background, 1)?;
                let (color, depth, clear) = fb.begin_frame_deferred(self.options.background, fb_depth);
                let (width, height) = size;
                let scissor = Scissor {
                    width,
                    row0: 0,
                    row1: height,
                };
                bands::fill_band(world, &ctx, color, depth, scissor, &clear, &mut stats, samples)
            }
            Some(pool) => {
                let (threads, background) = (self.threads, self.options.background);
                let (bands, adaptive) = (&mut self.bands, self.options.adaptive_bands);
                // One entry into the pool for the whole frame.
                let buffers = &mut self.samples;
                pool.install(|| {
                    per_vertex(world, &mut stats);
                    let exact = silhouette(world);
                    let samples = buffers.frame(samples, per_sample(exact), size, background, threads)?;
                    let (color, depth, clear) = fb.begin_frame_deferred(background, fb_depth);
                    let (written, touched) = bands.fill(
                        world, &ctx, color, depth, size, &clear, threads, adaptive, samples,
                    );
                    stats.pixels_written += written;
                    Ok::<_, RenderError>(touched)
                })?
            }
        };
        fb.end_frame(touched, fb_depth);
        self.rigs.recycle(ctx.rig);
        Ok(stats)
    }
}

/// Whether a visible entity is flat-shaded (its own mode, or the default).
fn any_flat(world: &World) -> bool {
    world
        .query::<(&RenderCache, Option<&crate::components::ShadingMode>)>()
        .iter()
        .any(|(p, m)| p.visible && m.copied().unwrap_or_default() == crate::components::ShadingMode::Flat)
}

/// Whether this frame needs a depth test: not when exactly one entity is visible and its
/// mesh is convex (its front faces cannot overlap on screen).
fn needs_depth_test(world: &World) -> bool {
    let mut visible = 0;
    let mut convex = true;
    for (mesh, prep) in world.query::<(&MeshRef, &RenderCache)>().iter() {
        if prep.visible {
            visible += 1;
            convex &= mesh.0.is_convex();
        }
    }
    !(visible == 1 && convex)
}

/// Gives every drawable entity (one with a [`MeshRef`] and a [`Transform`]) its
/// [`RenderCache`] working set. Allocates only when new entities appear.
fn attach_working_sets(world: &mut World) {
    let fresh: Vec<hecs::Entity> = world
        .query::<hecs::Entity>()
        .with::<(&MeshRef, &Transform)>()
        .without::<&RenderCache>()
        .iter()
        .collect();
    for e in fresh {
        // The entity exists: it was just found by the query.
        let _ = world.insert_one(e, RenderCache::default());
    }
}
