//! The renderer: runs the systems over a world, in order, into a [`Framebuffer`].

pub use crate::systems::{FrameStats, RenderCache};

use crate::components::{Ambient, Camera, Light, LightKind, Material, MeshRef, Projection, Transform};
use crate::framebuffer::{Framebuffer, Rect};
use crate::optics::{DirectionalLight, LightRig, PointLight};
use crate::raster::Scissor;
use crate::systems::{self, fill::Band, FrameContext};
use glam::dcamera::rh::proj::directx;
use glam::{DMat3, Vec3};
use hecs::World;
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::Arc;
use std::time::Instant;

/// Why a world cannot be rendered (drawing itself never fails: a degenerate or
/// non-finite triangle draws nothing and is counted in [`FrameStats`]).
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum RenderError {
    /// The world has no entity with a [`Camera`].
    #[error("the world has no camera: spawn an entity with a Camera component")]
    NoCamera,
    /// The world has more than one [`Camera`]: which one draws would be a guess. Keep
    /// one (a second view is a second world, or the camera component swapped between
    /// frames).
    #[error("the world has {0} cameras: keep exactly one Camera component")]
    SeveralCameras(usize),
    /// The camera's numbers are unusable.
    #[error("bad camera: {0}")]
    BadCamera(String),
    /// The thread pool could not be started.
    #[error("cannot start the render threads: {0}")]
    Threads(String),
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
    last_rig: LightRig,
    rig_generation: u64,
    /// The light lists of the last frame's context, reused by the next.
    scratch_rig: LightRig,
    /// Scratch of the band split: estimated work per row, and the band boundaries.
    row_work: Vec<u32>,
    band_rows: Vec<usize>,
    /// Each band's share of the estimated work, learnt from the frames before
    /// ([`BandShares`]).
    band_shares: BandShares,
}

/// What a [`RendererBuilder`] sets besides the threads.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
struct Options {
    /// The background, `0x00RRGGBB`.
    background: u32,
    skip_depth_when_convex: bool,
    masked_rows: bool,
    adaptive_bands: bool,
}

impl Default for Options {
    fn default() -> Self {
        Options {
            background: 0,
            skip_depth_when_convex: true,
            masked_rows: true,
            adaptive_bands: true,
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
            last_rig: LightRig::default(),
            rig_generation: 0,
            scratch_rig: LightRig::default(),
            row_work: Vec::new(),
            band_rows: Vec::new(),
            band_shares: BandShares::default(),
        }
    }
}

/// Hands out light-rig generations (starting at 1; 0 means "none yet").
static RIG_GENERATION: AtomicU64 = AtomicU64::new(1);

/// The number of threads `0` stands for: one per available core.
fn default_threads() -> usize {
    std::thread::available_parallelism().map_or(1, |n| n.get())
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
        let threads = if threads == 0 { default_threads() } else { threads };
        let pool = if threads > 1 {
            let builder = || {
                rayon::ThreadPoolBuilder::new()
                    .num_threads(threads)
                    .thread_name(|i| format!("phong-raster-{i}"))
            };
            let joined = if on_this_thread {
                builder().use_current_thread().build().ok()
            } else {
                None
            };
            let pool = match joined {
                Some(pool) => pool,
                None => builder()
                    .build()
                    .map_err(|e| RenderError::Threads(e.to_string()))?,
            };
            Some(Arc::new(pool))
        } else {
            None
        };
        Ok(Renderer {
            threads,
            pool,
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
        let scale = |world: &mut World, k: f32| {
            for m in world.query_mut::<&mut Material>() {
                m.color *= k;
                m.specular *= k;
            }
        };
        scale(world, 0.5);
        let result = self.render(world, fb);
        scale(world, 2.0);
        result?;
        let half = self.options.background;
        Ok(fb
            .color()
            .iter()
            .filter(|&&c| c != half && crate::framebuffer::unpack(c).iter().any(|&v| v >= 128))
            .count() as u64)
    }

    /// Renders the world as it is (no rotation) into `fb`: clears it, then runs the
    /// transform, culling, vertex, shading and fill systems.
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
    pub fn render(&mut self, world: &mut World, fb: &mut Framebuffer) -> Result<FrameStats, RenderError> {
        let scratch = std::mem::take(&mut self.scratch_rig);
        let ctx = frame_context_reusing(world, fb.width(), fb.height(), scratch)?;
        attach_working_sets(world);
        let mut stats = FrameStats::default();
        let mut ctx = ctx;
        if ctx.rig != self.last_rig || self.rig_generation == 0 {
            // Unique across renderers, so a world rendered by two of them never reuses
            // results made for the other's lights.
            self.rig_generation = RIG_GENERATION.fetch_add(1, Ordering::Relaxed);
            self.last_rig.clone_from(&ctx.rig);
        }
        ctx.rig_generation = self.rig_generation;
        systems::transform::run(world, &ctx, &mut stats);
        ctx.depth_test = !self.options.skip_depth_when_convex || needs_depth_test(world);
        stats.depth_test = ctx.depth_test;
        ctx.parallel = self.pool.is_some();
        ctx.masked_rows = self.options.masked_rows;
        let per_vertex = |world: &mut World, stats: &mut FrameStats| {
            systems::back_faces::run(world, ctx.parallel, stats);
            systems::normals::run(world, &ctx);
            systems::view_volume::run(world, &ctx, stats);
            systems::shading::run(world, &ctx);
        };
        let (width, height) = (fb.width() as usize, fb.height() as usize);
        let touched = match &self.pool {
            None => {
                per_vertex(world, &mut stats);
                let (color, depth, clear) = fb.begin_frame_deferred(self.options.background, ctx.depth_test);
                let scissor = Scissor {
                    width,
                    row0: 0,
                    row1: height,
                };
                clear.apply(color, depth, width, 0, height);
                fill_band(world, &ctx, color, depth, scissor, &mut stats)
            }
            Some(pool) => {
                let (threads, clear_color) = (self.threads, self.options.background);
                let (row_work, band_rows) = (&mut self.row_work, &mut self.band_rows);
                let (shares, adaptive) = (&mut self.band_shares, self.options.adaptive_bands);
                // One entry into the pool for the whole frame.
                pool.install(|| {
                    per_vertex(world, &mut stats);
                    let (color, depth, clear) = fb.begin_frame_deferred(clear_color, ctx.depth_test);
                    // One band of rows per thread, split where the estimated work is
                    // shared as the last frames' band times say (every band walks
                    // every front face, so few bands are best, and balance comes from
                    // the split, not from stealing).
                    shares.begin(threads, adaptive);
                    balanced_bands(world, height, &shares.share, row_work, band_rows);
                    let start = Instant::now();
                    let ends = &mut shares.end;
                    let (written, touched) =
                        fill_bands(world, &ctx, color, depth, width, band_rows, &clear, start, ends);
                    if adaptive {
                        shares.learn();
                    }
                    stats.pixels_written += written;
                    touched
                })
            }
        };
        fb.end_frame(touched, ctx.depth_test);
        self.scratch_rig = ctx.rig;
        Ok(stats)
    }
}

/// Band boundaries over `height` rows, one band per entry of `share` (fractions of the
/// work that add up to 1), into `bounds` (`share.len() + 1` rows, from 0 to `height`):
/// band `b` gets about `share[b]` of the face rows (a face's row range,
/// [`RenderCache::face_rows`], stands for one span per row, the unit of the fill's work).
/// Faces are sampled (at most about 1024 per entity), so the cost does not grow with
/// the mesh; without any face the rows are split by `share` too.
fn balanced_bands(world: &World, height: usize, share: &[f64], work: &mut Vec<u32>, bounds: &mut Vec<usize>) {
    let bands = share.len().max(1);
    work.clear();
    work.resize(height + 1, 0);
    for p in world.query::<&RenderCache>().iter().filter(|p| p.visible) {
        let step = (p.face_rows.len() / 1024).max(1);
        for r in p.face_rows.iter().step_by(step) {
            let (r0, r1) = ((r[0] as usize).min(height), (r[1] as usize).min(height));
            if r0 < r1 {
                work[r0] = work[r0].wrapping_add(1);
                work[r1] = work[r1].wrapping_sub(1);
            }
        }
    }
    // Running sums: the face rows crossing each row, then their cumulative total.
    let (mut open, mut total) = (0u32, 0u64);
    for w in work.iter_mut().take(height) {
        open = open.wrapping_add(*w);
        *w = open;
        total += u64::from(open);
    }
    bounds.clear();
    bounds.push(0);
    let mut before = 0.0;
    let (mut acc, mut row) = (0u64, 0);
    for s in share.iter().take(bands - 1) {
        before += s;
        if total == 0 {
            bounds.push(((height as f64 * before) as usize).clamp(row, height));
            row = bounds[bounds.len() - 1];
            continue;
        }
        let target = (total as f64 * before) as u64;
        while row < height && acc + u64::from(work[row]) <= target {
            acc += u64::from(work[row]);
            row += 1;
        }
        bounds.push(row);
    }
    bounds.push(height);
}

/// Fills the bands between consecutive `bounds` (rows) of `color` and `depth` (which
/// start at row `bounds[0]`), splitting them in halves across the current rayon pool;
/// each band first clears its own rows, and records in its entry of `ends` when it
/// finished, in seconds since `start`. Returns the pixels written and the rectangle
/// touched.
#[allow(clippy::too_many_arguments)]
fn fill_bands(
    world: &World,
    ctx: &FrameContext,
    color: &mut [u32],
    depth: &mut [f32],
    width: usize,
    bounds: &[usize],
    clear: &crate::framebuffer::PendingClear,
    start: Instant,
    ends: &mut [f64],
) -> (u64, Rect) {
    if bounds.len() <= 2 {
        let (row0, row1) = (bounds[0], bounds[bounds.len() - 1]);
        let scissor = Scissor { width, row0, row1 };
        clear.apply(color, depth, width, row0, row1);
        let mut s = FrameStats::default();
        let t = fill_band(world, ctx, color, depth, scissor, &mut s);
        if let Some(end) = ends.first_mut() {
            *end = start.elapsed().as_secs_f64();
        }
        return (s.pixels_written, t);
    }
    let mid = bounds.len() / 2;
    let at = (bounds[mid] - bounds[0]) * width;
    let (c0, c1) = color.split_at_mut(at);
    let (d0, d1) = if depth.is_empty() {
        (&mut [][..], &mut [][..])
    } else {
        depth.split_at_mut(at)
    };
    let (e0, e1) = ends.split_at_mut(mid.min(ends.len()));
    let (a, b) = rayon::join(
        || fill_bands(world, ctx, c0, d0, width, &bounds[..=mid], clear, start, e0),
        || fill_bands(world, ctx, c1, d1, width, &bounds[mid..], clear, start, e1),
    );
    (a.0 + b.0, a.1.union(b.1))
}

/// How the fill's work is shared among its bands, learnt from the frames before: the
/// threads do not start a frame's bands at the same moment (the one that steals a band
/// starts later), nor run them at the same speed (a shared machine), so equal shares of
/// the estimated work do not finish together, and the frame waits for the last band.
/// After each frame every band's share is moved towards the one that would have made
/// the bands finish together, had each kept its speed (work per second, from its finish
/// time): a tenth of the way, so one slow frame moves it little. Which rows
/// a band holds changes nothing in the image (every pixel is computed alike in any
/// band).
#[derive(Debug, Clone, Default)]
struct BandShares {
    /// Each band's fraction of the estimated work (they add up to 1).
    share: Vec<f64>,
    /// When each band finished in the last frame, in seconds from the start of the fill.
    end: Vec<f64>,
}

impl BandShares {
    /// The smallest share a band is given, as a fraction of an even share.
    const FLOOR: f64 = 0.25;
    /// How far, at most, one frame moves the shares towards its balance.
    const STEP: f64 = 0.1;

    /// Readies the shares for a frame of `bands` bands: even shares when the count
    /// changed (which allocates only then) or when not `adaptive`.
    fn begin(&mut self, bands: usize, adaptive: bool) {
        if self.share.len() != bands {
            self.share.clear();
            self.share.resize(bands, 0.0);
            self.end.clear();
            self.end.resize(bands, 0.0);
            self.share.fill(1.0 / bands as f64);
        } else if !adaptive {
            self.share.fill(1.0 / bands as f64);
        }
        self.end.fill(0.0);
    }

    /// Moves the shares towards the balance of the frame just filled (nothing when a
    /// band's time is missing or zero).
    fn learn(&mut self) {
        let n = self.share.len();
        if n < 2 || !self.end.iter().all(|&t| t > 0.0 && t.is_finite()) {
            return;
        }
        // Speeds in work per second; the balanced shares are proportional to them.
        let total: f64 = self.share.iter().zip(&self.end).map(|(s, t)| s / t).sum();
        let floor = Self::FLOOR / n as f64;
        for (s, t) in self.share.iter_mut().zip(&self.end) {
            let balanced = (*s / *t) / total;
            *s += Self::STEP * (balanced - *s);
        }
        // The shares still add up to 1; those below the floor are raised to it, and
        // the others lowered in proportion.
        let (low, rest) =
            self.share.iter().fold(
                (0usize, 0.0),
                |(k, r), &s| {
                    if s < floor {
                        (k + 1, r)
                    } else {
                        (k, r + s)
                    }
                },
            );
        if low > 0 {
            let scale = (1.0 - low as f64 * floor) / rest;
            self.share
                .iter_mut()
                .for_each(|s| *s = if *s < floor { floor } else { *s * scale });
        }
    }
}

/// Fills the rows of `scissor` (held by `color` and `depth`); returns the pixels
/// written.
fn fill_band(
    world: &World,
    ctx: &FrameContext,
    color: &mut [u32],
    depth: &mut [f32],
    scissor: Scissor,
    stats: &mut FrameStats,
) -> Rect {
    let mut band = Band {
        color,
        depth,
        scissor,
        touched: Rect::EMPTY,
    };
    systems::fill::run(world, ctx, &mut band, stats);
    band.touched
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

/// The per-frame context: the camera's matrices and the lights in view space.
#[cfg_attr(not(feature = "internals"), allow(dead_code))]
pub(crate) fn frame_context(world: &World, width: u32, height: u32) -> Result<FrameContext, RenderError> {
    frame_context_reusing(world, width, height, LightRig::default())
}

/// [`frame_context`], filling the light lists of `rig` (cleared first) so that a
/// renderer reusing one rig frame after frame does not allocate.
fn frame_context_reusing(
    world: &World,
    width: u32,
    height: u32,
    mut rig: LightRig,
) -> Result<FrameContext, RenderError> {
    let camera = {
        let mut q = world.query::<&Camera>();
        let mut cameras = q.iter();
        let cam = cameras.next().copied().ok_or(RenderError::NoCamera)?;
        let more = cameras.count();
        if more > 0 {
            return Err(RenderError::SeveralCameras(more + 1));
        }
        cam
    };
    let (near, far) = (f64::from(camera.near), f64::from(camera.far));
    if !(near > 0.0 && far > near && far.is_finite()) {
        return Err(RenderError::BadCamera(format!(
            "near and far must satisfy 0 < near < far < inf, got near {} and far {}",
            camera.near, camera.far
        )));
    }
    if !(camera.position.is_finite() && camera.rotation.is_finite() && camera.rotation.length() > 0.0) {
        return Err(RenderError::BadCamera(
            "position and rotation must be finite".into(),
        ));
    }
    let (w, h) = (f64::from(width.max(1)), f64::from(height.max(1)));
    let min = w.min(h);
    let (clip_from_view, perspective) = match camera.projection {
        Projection::Orthographic { half_extent } => {
            let e = f64::from(half_extent);
            if !(e > 0.0 && e.is_finite()) {
                return Err(RenderError::BadCamera(format!(
                    "orthographic half extent must be > 0, got {half_extent}"
                )));
            }
            let (hw, hh) = (e * w / min, e * h / min);
            (directx::orthographic(-hw, hw, -hh, hh, near, far), false)
        }
        Projection::Perspective { fov } => {
            let f = f64::from(fov);
            if !(f > 0.0 && f < std::f64::consts::PI) {
                return Err(RenderError::BadCamera(format!(
                    "perspective field of view must be in (0, pi) radians, got {fov}"
                )));
            }
            let tan_y = (f * 0.5).tan() * h / min;
            (directx::perspective(2.0 * tan_y.atan(), w / h, near, far), true)
        }
    };
    let view_from_world = camera.view_from_world();
    let rot = DMat3::from_mat4(view_from_world);
    rig.ambient = Vec3::ZERO;
    let mut ambients = 0;
    rig.directional.clear();
    rig.point.clear();
    rig.eye = perspective.then_some(Vec3::ZERO);
    for ambient in world.query::<&Ambient>().iter() {
        if ambient.0.is_finite() {
            rig.ambient += ambient.0;
        }
        ambients += 1;
    }
    if ambients == 0 {
        rig.ambient = Vec3::ONE;
    }
    for light in world.query::<&Light>().iter() {
        let radiance = light.color * light.intensity;
        if !radiance.is_finite() {
            continue;
        }
        match light.kind {
            LightKind::Directional { towards } => {
                if let Some(d) = crate::math::try_unit(towards) {
                    rig.directional.push(DirectionalLight {
                        to_light: (rot * d.as_dvec3()).normalize().as_vec3(),
                        radiance,
                    });
                }
            }
            LightKind::Point { position } => {
                if position.is_finite() {
                    rig.point.push(PointLight {
                        position: view_from_world.transform_point3(position).as_vec3(),
                        radiance,
                    });
                }
            }
        }
    }
    Ok(FrameContext {
        width,
        height,
        view_from_world,
        clip_from_view: clip_from_view.as_mat4(),
        perspective,
        rig,
        depth_test: true,
        rig_generation: 0,
        parallel: false,
        masked_rows: true,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn entity_with_rows(world: &mut World, rows: &[[u32; 2]]) {
        let prep = RenderCache {
            visible: true,
            face_rows: rows.to_vec(),
            ..RenderCache::default()
        };
        world.spawn((prep,));
    }

    fn bands_of(world: &World, height: usize, bands: usize) -> Vec<usize> {
        let (mut work, mut bounds) = (vec![], vec![]);
        balanced_bands(
            world,
            height,
            &vec![1.0 / bands as f64; bands],
            &mut work,
            &mut bounds,
        );
        bounds
    }

    #[test]
    fn bands_cover_every_row_in_order() {
        let mut world = World::new();
        assert_eq!(
            bands_of(&world, 100, 4),
            vec![0, 25, 50, 75, 100],
            "no faces: even split"
        );
        // Faces that start on the row where others end (a count that wraps below zero
        // and back in the running sums).
        entity_with_rows(&mut world, &[[10, 20], [20, 30], [0, 100], [95, 100], [50, 95]]);
        for bands in 1..=9 {
            let b = bands_of(&world, 100, bands);
            assert_eq!((b.len(), b[0], b[bands]), (bands + 1, 0, 100));
            assert!(b.windows(2).all(|w| w[0] <= w[1]), "{b:?}");
        }
    }

    #[test]
    fn bands_take_their_shares_of_the_work() {
        let mut world = World::new();
        let rows: Vec<[u32; 2]> = (0..100).map(|r| [r, r + 1]).collect();
        entity_with_rows(&mut world, &rows);
        let (mut work, mut bounds) = (vec![], vec![]);
        balanced_bands(&world, 100, &[0.75, 0.25], &mut work, &mut bounds);
        assert_eq!(bounds, vec![0, 75, 100]);
        balanced_bands(&world, 100, &[0.1, 0.6, 0.3], &mut work, &mut bounds);
        assert_eq!(bounds, vec![0, 10, 70, 100]);
        // Without faces the rows are shared alike.
        balanced_bands(&World::new(), 100, &[0.75, 0.25], &mut work, &mut bounds);
        assert_eq!(bounds, vec![0, 75, 100]);
    }

    /// Band `b` starts `delay[b]` seconds into the fill and does a unit of work in
    /// `cost[b]` seconds: its finish time for a share.
    fn finish(share: &[f64], delay: &[f64], cost: &[f64]) -> Vec<f64> {
        (0..share.len()).map(|b| delay[b] + share[b] * cost[b]).collect()
    }

    #[test]
    fn shares_learn_to_finish_the_bands_together() {
        let (delay, cost) = ([0.0, 0.05e-3, 0.02e-3], [1.0e-3, 1.3e-3, 0.9e-3]);
        let mut shares = BandShares::default();
        shares.begin(3, true);
        assert_eq!(shares.share, vec![1.0 / 3.0; 3]);
        let before = finish(&shares.share, &delay, &cost);
        for _ in 0..200 {
            shares.begin(3, true);
            shares.end = finish(&shares.share, &delay, &cost);
            shares.learn();
            assert!((shares.share.iter().sum::<f64>() - 1.0).abs() < 1e-12);
        }
        let after = finish(&shares.share, &delay, &cost);
        let spread = |t: &[f64]| {
            t.iter().cloned().fold(f64::MIN, f64::max) - t.iter().cloned().fold(f64::MAX, f64::min)
        };
        assert!(spread(&after) < 1e-3 * spread(&before), "{before:?} -> {after:?}");
        // The frame ends when the last band does: sooner than with even shares.
        let last = |t: &[f64]| t.iter().cloned().fold(f64::MIN, f64::max);
        assert!(last(&after) < last(&before));
    }

    #[test]
    fn one_slow_frame_or_a_missing_time_moves_the_shares_little() {
        let mut shares = BandShares::default();
        shares.begin(2, true);
        // A band that took 100 times as long (the machine paused it).
        shares.end = vec![1e-3, 0.1];
        shares.learn();
        assert!(shares.share[1] >= 0.5 * 0.9 - 1e-12, "{:?}", shares.share);
        // A band with no time (it did not run): no change.
        let kept = shares.share.clone();
        shares.begin(2, true);
        shares.end = vec![1e-3, 0.0];
        shares.learn();
        assert_eq!(shares.share, kept);
        // However slow a band, it keeps a quarter of an even share.
        for _ in 0..1000 {
            shares.begin(2, true);
            shares.end = vec![1e-3, 1.0];
            shares.learn();
        }
        assert!((shares.share[1] - 0.125).abs() < 1e-9, "{:?}", shares.share);
    }

    #[test]
    fn any_shares_give_the_same_image() {
        let size = (97, 83);
        let render = |renderer: &mut Renderer, shares: Option<Vec<f64>>| {
            let (mut world, _) = crate::scene::seed(24, 12, &Default::default()).unwrap();
            let mut fb = Framebuffer::new(size.0, size.1).unwrap();
            let mut frames = vec![];
            for _ in 0..3 {
                if let Some(s) = &shares {
                    renderer.band_shares.begin(s.len(), true);
                    renderer.band_shares.share = s.clone();
                }
                renderer.frame(&mut world, 0.3, &mut fb).unwrap();
                frames.push(fb.color().to_vec());
            }
            frames
        };
        let want = render(&mut Renderer::new(), None);
        for shares in [
            vec![0.5, 0.5],
            vec![0.05, 0.95],
            vec![0.9, 0.1],
            vec![0.2, 0.3, 0.5],
        ] {
            let mut r = Renderer::builder().threads(shares.len()).build().unwrap();
            assert_eq!(render(&mut r, Some(shares.clone())), want, "{shares:?}");
        }
    }

    #[test]
    fn bands_split_where_the_work_is_halved() {
        // All the faces in the bottom quarter: the split lands inside it, at its middle.
        let mut world = World::new();
        let rows: Vec<[u32; 2]> = (0..1000).map(|_| [750, 1000]).collect();
        entity_with_rows(&mut world, &rows);
        let b = bands_of(&world, 1000, 2);
        assert!((870..=880).contains(&b[1]), "{b:?}");
    }
}
