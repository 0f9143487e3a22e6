//! The renderer: runs the systems over a world, in order, into a [`Framebuffer`].

use crate::components::{
    Ambient, Camera, Light, LightKind, Material, MeshRef, Projection, ShadingMode, Transform,
};
use crate::framebuffer::Framebuffer;
use crate::optics::{DirectionalLight, LightRig, PointLight};
use crate::raster::Scissor;
use crate::systems::{self, fill::Band, FrameContext, FrameStats, Prepared};
use glam::dcamera::rh::proj::directx;
use glam::{DMat3, Vec3};
use hecs::World;

/// Why a world cannot be rendered (drawing itself never fails: a degenerate or
/// non-finite triangle draws nothing and is counted in [`FrameStats`]).
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum RenderError {
    /// The world has no entity with a [`Camera`].
    #[error("the world has no camera: spawn an entity with a Camera component")]
    NoCamera,
    /// The camera's numbers are unusable.
    #[error("bad camera: {0}")]
    BadCamera(String),
}

/// Renders worlds into framebuffers. Holds nothing per frame that allocates: the
/// per-entity working sets live in each entity's [`Prepared`] component.
#[derive(Debug, Clone, Default)]
pub struct Renderer {
    /// The background colour, `0x00RRGGBB` (black by default).
    pub clear_color: u32,
}

impl Renderer {
    /// A renderer with a black background.
    pub fn new() -> Self {
        Self::default()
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

    /// Renders the world as it is (no rotation) into `fb`: clears it, then runs the
    /// transform, culling, vertex, shading and fill systems.
    pub fn render(&mut self, world: &mut World, fb: &mut Framebuffer) -> Result<FrameStats, RenderError> {
        let ctx = frame_context(world, fb.width() as u32, fb.height() as u32)?;
        attach_working_sets(world);
        let mut stats = FrameStats::default();
        systems::transform::run(world, &ctx, &mut stats);
        systems::culling::run(world, &mut stats);
        systems::vertices::run(world, &ctx);
        systems::shading::run(world, &ctx);
        fb.clear(self.clear_color);
        let (width, height) = (fb.width(), fb.height());
        let (color, depth) = fb.buffers_mut();
        let mut band = Band {
            color,
            depth,
            scissor: Scissor {
                width,
                row0: 0,
                row1: height,
            },
        };
        systems::fill::run(world, &ctx, &mut band, &mut stats);
        Ok(stats)
    }
}

/// Gives every drawable entity (one with a [`MeshRef`] and a [`Transform`]) its
/// [`Prepared`] working set, and a default [`Material`] and [`ShadingMode`] when it has
/// none. Allocates only when new entities appear.
fn attach_working_sets(world: &mut World) {
    let fresh: Vec<hecs::Entity> = world
        .query::<hecs::Entity>()
        .with::<(&MeshRef, &Transform)>()
        .without::<&Prepared>()
        .iter()
        .collect();
    for e in fresh {
        let has_material = world.get::<&Material>(e).is_ok();
        let has_mode = world.get::<&ShadingMode>(e).is_ok();
        // The entity exists: it was just found by the query.
        let _ = world.insert_one(e, Prepared::default());
        if !has_material {
            let _ = world.insert_one(e, Material::default());
        }
        if !has_mode {
            let _ = world.insert_one(e, ShadingMode::default());
        }
    }
}

/// The per-frame context: the camera's matrices and the lights in view space.
pub fn frame_context(world: &World, width: u32, height: u32) -> Result<FrameContext, RenderError> {
    let camera = {
        let mut q = world.query::<&Camera>();
        let cam = q.iter().next().copied().ok_or(RenderError::NoCamera)?;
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
    let mut rig = LightRig {
        ambient: Vec3::ONE,
        directional: Vec::new(),
        point: Vec::new(),
        eye: perspective.then_some(Vec3::ZERO),
    };
    for ambient in world.query::<&Ambient>().iter() {
        rig.ambient = ambient.0;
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
    })
}
