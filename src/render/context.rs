//! The frame context: what every system of a frame reads besides the world (the
//! camera's matrices, the lights in view space, the image size and the renderer's
//! settings), built whole by one constructor, [`FrameContext::new`], before the first
//! system runs: the camera checked ([`the_camera`], [`projection`]), the light rig
//! resolved into view space ([`light_rig`]), its generation number handed out
//! ([`RigGenerations`]).
//!
//! Design: nothing in it is patched later in the frame. The one decision a frame makes
//! after the context is built, whether the fill depth-tests (not when the entity
//! culling left one convex mesh), depends on the transform system's results, so it is
//! not in the context: the renderer gives the fill's bands depth rows only when the
//! frame needs the test, and the fill tests exactly when its band has them
//! ([`Band::depth`](crate::systems::fill::Band::depth)). The alternatives lost: a
//! `depth_test` field set after the transform system is a context built with a
//! placeholder and patched (what this replaced), and deciding before the entity culling
//! would depth-test every frame of a convex mesh drawn beside entities outside the view.
//! The light lists are reused from frame to frame ([`RigGenerations::recycle`]), so that
//! a steady-state frame allocates nothing (a9c4f99).

use super::RenderError;
use crate::components::{Ambient, Camera, Light, LightKind, Projection};
use crate::optics::{DirectionalLight, LightRig, PointLight};
use glam::dcamera::rh::proj::directx;
use glam::{DMat3, DMat4, Mat4, Vec3};
use hecs::World;
use std::sync::atomic::{AtomicU64, Ordering};

/// Per-frame state shared by the systems: camera matrices, the light rig in view space,
/// the image size and the renderer's settings for the frame.
#[derive(Debug, Clone)]
pub struct FrameContext {
    /// Image width in pixels.
    pub width: u32,
    /// Image height in pixels.
    pub height: u32,
    /// The camera's `view_from_world`, f64.
    pub view_from_world: DMat4,
    /// The projection `clip_from_view` (depth to `[0, 1]`).
    pub clip_from_view: Mat4,
    /// Whether the projection is perspective.
    pub perspective: bool,
    /// Every light, in view space.
    pub rig: LightRig,
    /// Changes whenever the light rig changes (kept by the renderer across frames).
    pub rig_generation: u64,
    /// Whether per-vertex and per-face work may be split across the renderer's
    /// threads.
    pub parallel: bool,
    /// Whether the fill may write rows with masked SIMD stores
    /// ([`crate::raster::masked`]) on a CPU that has them.
    pub masked_rows: bool,
    /// Samples per pixel (`RendererBuilder::antialiasing`): with more than one, the
    /// view-volume system keeps the faces that cover a sample but no pixel centre.
    pub samples: crate::Samples,
}

/// The renderer's settings that a frame context carries.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) struct Settings {
    /// [`FrameContext::parallel`]: the renderer has a thread pool.
    pub(crate) parallel: bool,
    /// [`FrameContext::masked_rows`]: `RendererBuilder::masked_rows`.
    pub(crate) masked_rows: bool,
    /// [`FrameContext::samples`]: `RendererBuilder::antialiasing`.
    pub(crate) samples: crate::Samples,
}

impl Default for Settings {
    /// One thread, masked rows allowed (the defaults of a [`crate::Renderer`]).
    fn default() -> Self {
        Settings {
            parallel: false,
            masked_rows: true,
            samples: crate::Samples::X1,
        }
    }
}

impl FrameContext {
    /// The context of a frame of `world` at `width × height`: its one camera checked and
    /// its projection built, every light in view space (in the lists of `rigs`' scratch
    /// rig, so that a renderer does not allocate them per frame), the rig's generation
    /// from `rigs`, and `settings`. Fails when the world has no camera or several, or
    /// when the camera's numbers are unusable.
    pub(crate) fn new(
        world: &World,
        width: u32,
        height: u32,
        settings: Settings,
        rigs: &mut RigGenerations,
    ) -> Result<Self, RenderError> {
        let camera = the_camera(world)?;
        let (clip_from_view, perspective) = projection(&camera, width, height)?;
        let view_from_world = camera.view_from_world();
        let rig = light_rig(
            world,
            view_from_world,
            perspective,
            std::mem::take(&mut rigs.scratch),
        );
        let rig_generation = rigs.generation_of(&rig);
        Ok(FrameContext {
            width,
            height,
            view_from_world,
            clip_from_view: clip_from_view.as_mat4(),
            perspective,
            rig,
            rig_generation,
            parallel: settings.parallel,
            masked_rows: settings.masked_rows,
            samples: settings.samples,
        })
    }

    /// Half the image width and height: the screen mapping's scale.
    #[inline]
    pub fn half_size(&self) -> (f32, f32) {
        (self.width as f32 * 0.5, self.height as f32 * 0.5)
    }

    /// Whether shading needs the surface position (point lights, or a viewer at a
    /// finite distance).
    #[inline]
    pub fn needs_position(&self) -> bool {
        self.perspective || !self.rig.point.is_empty()
    }
}

/// The context of `world` as a new single-threaded renderer would build it (its own
/// rig generation): for the `internals` feature's benchmarks, and for the exact
/// references, which refuse the cameras the renderer refuses.
pub(crate) fn frame_context(world: &World, width: u32, height: u32) -> Result<FrameContext, RenderError> {
    FrameContext::new(
        world,
        width,
        height,
        Settings::default(),
        &mut RigGenerations::default(),
    )
}

/// Hands out light-rig generations (starting at 1; 0 means "none yet"), unique across
/// renderers, so that a world rendered by two of them never reuses results made for
/// the other's lights.
static RIG_GENERATION: AtomicU64 = AtomicU64::new(1);

/// A renderer's light rigs across frames: the last frame's rig and its generation
/// number (a new one whenever the rig changes, so that the entities' cached results
/// made under other lights are not reused), and a scratch rig whose lists the next
/// context fills.
#[derive(Debug, Clone, Default)]
pub(crate) struct RigGenerations {
    last: LightRig,
    generation: u64,
    scratch: LightRig,
}

impl RigGenerations {
    /// The generation of `rig`: the last one when `rig` equals the last frame's rig,
    /// else a new one (allocating only when the lists grow).
    fn generation_of(&mut self, rig: &LightRig) -> u64 {
        if *rig != self.last || self.generation == 0 {
            self.generation = RIG_GENERATION.fetch_add(1, Ordering::Relaxed);
            self.last.clone_from(rig);
        }
        self.generation
    }

    /// Takes back a finished frame's rig, whose lists the next context reuses.
    pub(crate) fn recycle(&mut self, rig: LightRig) {
        self.scratch = rig;
    }
}

/// The world's one camera: [`RenderError::NoCamera`] without one,
/// [`RenderError::SeveralCameras`] with more.
fn the_camera(world: &World) -> Result<Camera, RenderError> {
    let mut q = world.query::<&Camera>();
    let mut cameras = q.iter();
    let cam = cameras.next().copied().ok_or(RenderError::NoCamera)?;
    let more = cameras.count();
    if more > 0 {
        return Err(RenderError::SeveralCameras(more + 1));
    }
    Ok(cam)
}

/// The camera's projection `clip_from_view` (f64, depth to `[0, 1]`) for an image of
/// `width × height`, and whether it is perspective; the size of the view is given for
/// the image's smaller dimension. [`RenderError::BadCamera`] when the near and far
/// planes, the pose, the half extent or the field of view are unusable.
fn projection(camera: &Camera, width: u32, height: u32) -> Result<(DMat4, bool), RenderError> {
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
    match camera.projection {
        Projection::Orthographic { half_extent } => {
            let e = f64::from(half_extent);
            if !(e >= f64::from(crate::components::MIN_VIEW) && e.is_finite()) {
                return Err(RenderError::BadCamera(format!(
                    "orthographic half extent must be finite and at least {:e} (a smaller one \
                     magnifies past what the clip coordinates hold), got {half_extent}",
                    crate::components::MIN_VIEW
                )));
            }
            let (hw, hh) = (e * w / min, e * h / min);
            Ok((directx::orthographic(-hw, hw, -hh, hh, near, far), false))
        }
        Projection::Perspective { fov } => {
            let f = f64::from(fov);
            if !(f >= f64::from(crate::components::MIN_VIEW) && f < std::f64::consts::PI) {
                return Err(RenderError::BadCamera(format!(
                    "perspective field of view must be at least {:e} and below pi radians, got {fov}",
                    crate::components::MIN_VIEW
                )));
            }
            let tan_y = (f * 0.5).tan() * h / min;
            Ok((directx::perspective(2.0 * tan_y.atan(), w / h, near, far), true))
        }
    }
}

/// Every light of `world` in view space, into the lists of `rig` (cleared first): the
/// ambients summed (white, 1, when there is none; non-finite ones add nothing),
/// directional lights turned by the camera's rotation, point lights moved into view
/// space (in f64, then to f32 relative to the camera, so they keep their precision far
/// from the origin); lights with a non-finite radiance, direction or position are
/// skipped. The viewer is at the origin under `perspective`, at infinity otherwise.
fn light_rig(world: &World, view_from_world: DMat4, perspective: bool, mut rig: LightRig) -> LightRig {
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
    rig
}
