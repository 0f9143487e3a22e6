//! Plain-data components of the ECS world: what an entity *is*. Systems
//! (run by [`Renderer`](crate::Renderer)) read these and write the renderer's per-entity caches.
//!
//! A drawable entity carries [`MeshRef`], [`Transform`], [`Material`] and [`ShadingMode`];
//! a [`Spin`] makes it rotate. The camera is an entity with a [`Camera`]; each light an
//! entity with a [`Light`]; an optional [`Ambient`] sets the ambient light (white, 1, if
//! absent).

use crate::mesh::Mesh;
use glam::{DMat4, DQuat, DVec3, Quat, Vec3};
use std::fmt;
use std::str::FromStr;
use std::sync::Arc;

pub use crate::optics::Material;

/// A shared handle to an immutable mesh: cloning it copies a pointer, so many entities
/// can draw one mesh.
///
/// ```
/// use phong_raster::prelude::*;
/// let ball = MeshRef::new(Mesh::uv_sphere(32, 16).unwrap());
/// let mut world = World::new();
/// for x in [-1.0, 1.0] {
///     let at = Transform { translation: DVec3::new(x, 0.0, 0.0), ..Default::default() };
///     world.spawn((ball.clone(), at)); // one mesh in memory, drawn twice
/// }
/// assert_eq!(std::sync::Arc::strong_count(&ball.0), 3);
/// ```
#[derive(Debug, Clone)]
pub struct MeshRef(pub Arc<Mesh>);

impl MeshRef {
    /// Wraps a mesh in a new shared handle.
    pub fn new(mesh: Mesh) -> Self {
        MeshRef(Arc::new(mesh))
    }
}

/// Where an entity is: `world_from_model = T(translation) · R(rotation) · S(scale)`.
///
/// The translation is f64 so that a scene far from the origin keeps its precision; the
/// renderer composes `view_from_model` in f64 and only then rounds to f32
/// (camera-relative rendering).
///
/// ```
/// use phong_raster::prelude::*;
/// let t = Transform {
///     translation: DVec3::new(2.0, 0.0, 0.0),
///     rotation: Quat::from_rotation_y(std::f32::consts::FRAC_PI_2),
///     scale: Vec3::splat(0.5),
/// };
/// // The model's +X axis, halved, turned to −Z, moved to x = 2.
/// let p = t.world_from_model().transform_point3(DVec3::X);
/// assert!((p - DVec3::new(2.0, 0.0, -0.5)).length() < 1e-6);
/// ```
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Transform {
    /// Position of the model origin in the world.
    pub translation: DVec3,
    /// Orientation (unit quaternion).
    pub rotation: Quat,
    /// Per-axis scale; a non-uniform scale is allowed (normals use the inverse
    /// transpose).
    pub scale: Vec3,
}

impl Default for Transform {
    fn default() -> Self {
        Transform {
            translation: DVec3::ZERO,
            rotation: Quat::IDENTITY,
            scale: Vec3::ONE,
        }
    }
}

impl Transform {
    /// The `world_from_model` matrix in f64.
    pub fn world_from_model(&self) -> DMat4 {
        DMat4::from_scale_rotation_translation(
            self.scale.as_dvec3(),
            self.rotation.as_dquat(),
            self.translation,
        )
    }
}

/// Rotation over time: the entity turns about `axis` (in its own model space) at `rate`
/// radians per second, `rotation ← rotation · R(axis, rate·dt)`.
///
/// ```
/// use phong_raster::prelude::*;
/// let mut world = World::new();
/// let e = world.spawn((Transform::default(), Spin { axis: Vec3::Y, rate: std::f32::consts::PI }));
/// Spin::advance(&mut world, 0.5); // half a second at π rad/s: a quarter turn
/// let q = world.get::<&Transform>(e).unwrap().rotation;
/// assert!(q.angle_between(Quat::from_rotation_y(std::f32::consts::FRAC_PI_2)) < 1e-6);
/// ```
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Spin {
    /// Rotation axis in model space (normalized when applied; a zero axis does nothing).
    pub axis: Vec3,
    /// Angular speed in radians per second.
    pub rate: f32,
}

impl Spin {
    /// Turns every entity of `world` that has a [`Spin`] and a [`Transform`] by `dt`
    /// seconds of its spin (the rotation system; [`Renderer::frame`](crate::Renderer::frame)
    /// runs it before it renders).
    pub fn advance(world: &mut hecs::World, dt: f32) {
        crate::systems::rotation::run(world, dt);
    }
}

/// How a drawable entity is shaded.
///
/// ```
/// use phong_raster::prelude::*;
/// assert_eq!("Phong".parse::<ShadingMode>(), Ok(ShadingMode::Phong));
/// assert_eq!(ShadingMode::default(), ShadingMode::Gouraud);
/// assert!("toon".parse::<ShadingMode>().is_err());
/// ```
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default)]
pub enum ShadingMode {
    /// One colour per triangle, from its geometric normal.
    Flat,
    /// The model evaluated at each vertex, colours interpolated across the triangle.
    #[default]
    Gouraud,
    /// Normals interpolated across the triangle, renormalized, the model evaluated per
    /// pixel.
    Phong,
}

impl ShadingMode {
    /// All modes, in order of cost.
    pub const ALL: [ShadingMode; 3] = [ShadingMode::Flat, ShadingMode::Gouraud, ShadingMode::Phong];

    /// The lower-case name (`flat`, `gouraud`, `phong`).
    pub fn name(self) -> &'static str {
        match self {
            ShadingMode::Flat => "flat",
            ShadingMode::Gouraud => "gouraud",
            ShadingMode::Phong => "phong",
        }
    }
}

impl fmt::Display for ShadingMode {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

impl FromStr for ShadingMode {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        match s.to_ascii_lowercase().as_str() {
            "flat" => Ok(ShadingMode::Flat),
            "gouraud" => Ok(ShadingMode::Gouraud),
            "phong" => Ok(ShadingMode::Phong),
            _ => Err(format!(
                "unknown shading mode '{s}' (expected flat, gouraud or phong)"
            )),
        }
    }
}

/// The smallest orthographic half extent (world units) and perspective field of view
/// (radians) a camera may have: one smaller magnifies the scene past what the f32 clip
/// coordinates hold (a unit sphere filling the view at `1e-17` lost half its pixels at
/// `1e-18` and all of them at `1e-20`), so the renderer refuses it
/// ([`RenderError::BadCamera`](crate::RenderError::BadCamera)) rather than draw a
/// wrong picture. `1e-12` leaves a margin of five orders of magnitude for larger scenes.
pub const MIN_VIEW: f32 = 1e-12;

/// How the camera projects.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Projection {
    /// Parallel projection; `half_extent` world units span half the *smaller* image
    /// dimension (the seed scene uses 1.25, so radius 1 covers 80 % of it).
    Orthographic {
        /// Half the smaller image dimension, in world units.
        half_extent: f32,
    },
    /// Pinhole projection; `fov` (radians) is the full angle across the *smaller* image
    /// dimension.
    Perspective {
        /// Field of view across the smaller image dimension, radians.
        fov: f32,
    },
}

/// The camera: an eye at `position` looking along its local −Z with +Y up, rotated by
/// `rotation`. Depth runs from `near` to `far` (both > 0, world units).
///
/// [`Default`] is the seed scene's camera: orthographic with half extent 1.25 (radius 1
/// covers 80 % of the smaller image dimension), at `z = 10` looking down −Z, near 0.1,
/// far 100. Other cameras start from [`Camera::orthographic`] or
/// [`Camera::perspective`], which keep that placement, and are placed with
/// [`Camera::look_at`]:
///
/// ```
/// use phong_raster::prelude::*;
/// let cam = Camera::perspective(60f32.to_radians())
///     .look_at(DVec3::new(0.0, 2.0, 5.0), DVec3::ZERO)
///     .with_depth(0.5, 50.0);
/// assert_eq!(cam.position, DVec3::new(0.0, 2.0, 5.0));
/// // The camera looks along its −Z: from the eye towards the target.
/// let forward = cam.rotation * DVec3::NEG_Z;
/// assert!((forward - DVec3::new(0.0, -2.0, -5.0).normalize()).length() < 1e-12);
/// ```
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Camera {
    /// Eye position in the world (f64, see [`Transform`]).
    pub position: DVec3,
    /// Orientation: the identity looks down −Z.
    pub rotation: DQuat,
    /// The projection.
    pub projection: Projection,
    /// Near clipping distance.
    pub near: f32,
    /// Far clipping distance.
    pub far: f32,
}

impl Default for Camera {
    /// The seed scene's camera (see [`Camera`]).
    fn default() -> Self {
        Camera::orthographic(1.25)
    }
}

impl Camera {
    /// An orthographic camera: `half_extent` world units span half the smaller image
    /// dimension. At `z = 10` looking down −Z, near 0.1, far 100, until placed.
    pub fn orthographic(half_extent: f32) -> Self {
        Camera::with_projection(Projection::Orthographic { half_extent })
    }

    /// A perspective camera: `fov` (radians) is the full angle across the smaller image
    /// dimension. At `z = 10` looking down −Z, near 0.1, far 100, until placed.
    pub fn perspective(fov: f32) -> Self {
        Camera::with_projection(Projection::Perspective { fov })
    }

    fn with_projection(projection: Projection) -> Self {
        Camera {
            position: DVec3::new(0.0, 0.0, 10.0),
            rotation: DQuat::IDENTITY,
            projection,
            near: 0.1,
            far: 100.0,
        }
    }

    /// This camera moved to `eye` and turned to look at `target`, with +Y up (see
    /// [`Camera::look_at_with_up`]).
    pub fn look_at(self, eye: DVec3, target: DVec3) -> Self {
        self.look_at_with_up(eye, target, Vec3::Y)
    }

    /// This camera moved to `eye` and turned to look at `target`, `up` giving the roll
    /// (right-handed). Degenerate input (target at the eye, up along the view) falls
    /// back to looking down −Z / a perpendicular up, never NaN.
    pub fn look_at_with_up(self, eye: DVec3, target: DVec3, up: Vec3) -> Self {
        let forward = (target - eye).try_normalize().unwrap_or(DVec3::NEG_Z);
        let up = up.as_dvec3().try_normalize().unwrap_or(DVec3::Y);
        let up = if forward.cross(up).length_squared() < 1e-12 {
            forward.any_orthonormal_vector()
        } else {
            up
        };
        let right = forward.cross(up).normalize();
        let true_up = right.cross(forward);
        let basis = glam::DMat3::from_cols(right, true_up, -forward);
        Camera {
            position: eye,
            rotation: DQuat::from_mat3(&basis).normalize(),
            ..self
        }
    }

    /// This camera with its depth range from `near` to `far` (world units; the renderer
    /// requires `0 < near < far < ∞`).
    pub fn with_depth(self, near: f32, far: f32) -> Self {
        Camera { near, far, ..self }
    }

    /// `view_from_world` in f64: the inverse of the camera's placement.
    pub fn view_from_world(&self) -> DMat4 {
        DMat4::from_rotation_translation(self.rotation, self.position).inverse()
    }
}

/// What kind of light, and where.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum LightKind {
    /// A light at infinity; `towards` is the world direction *towards* the light
    /// (normalized when used).
    Directional {
        /// World direction towards the light.
        towards: Vec3,
    },
    /// A light at a world position, shining in all directions, with no fall-off.
    Point {
        /// World position.
        position: DVec3,
    },
}

/// A light source: its kind, colour and intensity (radiance = colour × intensity).
///
/// ```
/// use phong_raster::prelude::*;
/// let key = Light::directional(Vec3::new(-1.0, 1.0, 1.0)); // white, intensity 1
/// let fill = Light::point(DVec3::new(0.0, 3.0, 2.0))
///     .with_color(Vec3::new(1.0, 0.9, 0.8))
///     .with_intensity(0.5);
/// let mut world = World::new();
/// world.spawn((key,));
/// world.spawn((fill,));
/// assert!(matches!(fill.kind, LightKind::Point { .. }));
/// ```
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Light {
    /// Directional or point.
    pub kind: LightKind,
    /// Colour, linear RGB.
    pub color: Vec3,
    /// Intensity multiplier.
    pub intensity: f32,
}

impl Light {
    /// A white directional light of intensity 1 coming from `towards`.
    pub fn directional(towards: Vec3) -> Self {
        Light {
            kind: LightKind::Directional { towards },
            color: Vec3::ONE,
            intensity: 1.0,
        }
    }

    /// A white point light of intensity 1 at `position` (a world position, so f64 like
    /// every position in the world; see the crate's conventions).
    pub fn point(position: DVec3) -> Self {
        Light {
            kind: LightKind::Point { position },
            color: Vec3::ONE,
            intensity: 1.0,
        }
    }

    /// This light with colour `color` (linear RGB).
    pub fn with_color(self, color: Vec3) -> Self {
        Light { color, ..self }
    }

    /// This light with intensity `intensity`.
    pub fn with_intensity(self, intensity: f32) -> Self {
        Light { intensity, ..self }
    }
}

/// The ambient light `A` of the scene (multiplies `C_s·k_a`), linear RGB. Absent means
/// white, 1; several are summed.
///
/// ```
/// use phong_raster::prelude::*;
/// let (mut world, _) = scene::seed(32, 16, &SceneOptions::default()).unwrap();
/// world.spawn((Ambient(Vec3::ZERO),)); // no ambient term: the unlit side goes black
/// let mut fb = Framebuffer::new(64, 64).unwrap();
/// Renderer::new().render(&mut world, &mut fb).unwrap();
/// assert_eq!(fb.rgb(50, 44), Some([0, 0, 0])); // lower right: facing away from the light
/// ```
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Ambient(pub Vec3);
