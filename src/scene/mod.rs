//! Built-in scenes: the seed scene of `SEED_SCENE.md`, and a loaded model framed and lit
//! the same way; and, with the `scene-file` feature, scenes of one's own written down in
//! a TOML file (the module `file`).
//!
//! The seed scene: a unit UV sphere at the origin, `world = RotX(20°) · RotY(f · 3°)` at
//! frame `f` (120 frames a turn), an orthographic camera looking down −Z with radius 1
//! covering `0.8 · min(W, H) / 2` pixels, one white directional light from
//! `normalize(−1, 1, 1)`, the lecture's cyan material, black background.

use crate::components::{Camera, Light, Material, MeshRef, ShadingMode, Spin, Transform};
use crate::mesh::{Mesh, MeshError};
use crate::obj::ObjModel;
use glam::{DQuat, Quat, Vec3};
use hecs::{Entity, World};

#[cfg(feature = "scene-file")]
pub mod file;
#[cfg(feature = "scene-file")]
mod file_texture;

/// The tilt about X of the seed scene, in degrees.
pub const SEED_TILT_DEG: f64 = 20.0;
/// The turn about Y per frame of the seed scene, in degrees.
pub const SEED_DEG_PER_FRAME: f64 = 3.0;
/// The seed scene's spin rate when animated at 60 frames per second (π rad/s: one turn
/// in two seconds).
pub const SEED_SPIN_RATE: f32 = std::f32::consts::PI;
/// The orthographic half extent that maps radius 1 to `0.8 · min(W, H) / 2` pixels.
pub const SEED_HALF_EXTENT: f32 = 1.25;

/// The seed scene's model rotation at frame `frame`: `RotX(20°) · RotY(frame · 3°)`,
/// composed in f64.
pub fn seed_rotation(frame: f64) -> Quat {
    let q = DQuat::from_rotation_x(SEED_TILT_DEG.to_radians())
        * DQuat::from_rotation_y((frame * SEED_DEG_PER_FRAME).to_radians());
    q.as_quat()
}

/// The seed scene's direction towards the light, `normalize(−1, 1, 1)`.
pub fn seed_light_direction() -> Vec3 {
    Vec3::new(-1.0, 1.0, 1.0).normalize()
}

/// The seed scene's camera: orthographic, at `z = 10` looking down −Z, near 0.1, far 100
/// (the [`Camera`] default).
pub fn seed_camera() -> Camera {
    Camera::orthographic(SEED_HALF_EXTENT)
}

/// What to draw and how, for [`seed`] and [`model`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SceneOptions {
    /// Shading mode.
    pub mode: ShadingMode,
    /// Frame index (the rotation `RotY(frame · 3°)`).
    pub frame: f64,
    /// The surface.
    pub material: Material,
}

impl Default for SceneOptions {
    fn default() -> Self {
        SceneOptions {
            mode: ShadingMode::Gouraud,
            frame: 0.0,
            material: Material::default(),
        }
    }
}

/// The seed scene with a `slices × stacks` sphere. Returns the world and the sphere's
/// entity.
///
/// ```
/// use phong_raster::{framebuffer::Framebuffer, render::Renderer, scene};
/// let (mut world, _) = scene::seed(32, 16, &scene::SceneOptions::default()).unwrap();
/// let mut fb = Framebuffer::new(64, 48).unwrap();
/// let stats = Renderer::new().render(&mut world, &mut fb).unwrap();
/// assert!(stats.pixels_written > 0);
/// assert_eq!(fb.pixel(0, 0), Some(0)); // the corner is background
/// ```
pub fn seed(slices: u32, stacks: u32, opts: &SceneOptions) -> Result<(World, Entity), MeshError> {
    let mesh = Mesh::uv_sphere(slices, stacks)?;
    Ok(model(mesh, opts))
}

/// A world holding `mesh` as the seed scene holds its sphere: same camera, light,
/// rotation and spin. The mesh is drawn as given: frame it first with
/// [`Mesh::normalized`] to fill the view as the sphere does.
pub fn model(mesh: Mesh, opts: &SceneOptions) -> (World, Entity) {
    let mut world = World::new();
    world.spawn((seed_camera(),));
    world.spawn((Light::directional(seed_light_direction()),));
    let e = world.spawn((
        MeshRef::new(mesh),
        Transform {
            rotation: seed_rotation(opts.frame),
            ..Default::default()
        },
        opts.material,
        opts.mode,
        Spin {
            axis: Vec3::Y,
            rate: SEED_SPIN_RATE,
        },
    ));
    (world, e)
}

/// A model loaded with its materials ([`crate::obj::load_obj_model`]) in the seed scene's
/// place: the world of [`model`], with one entity per part of the model, all with the
/// seed's rotation and spin. Each part is drawn in its own material with `overrides`
/// applied, or in `opts.material` where it has none. The model is drawn as given: frame
/// it first with [`ObjModel::normalized`].
pub fn obj_model(
    model: &ObjModel,
    opts: &SceneOptions,
    overrides: &MaterialOverride,
) -> (World, Vec<Entity>) {
    let mut world = World::new();
    world.spawn((seed_camera(),));
    world.spawn((Light::directional(seed_light_direction()),));
    let transform = Transform {
        rotation: seed_rotation(opts.frame),
        ..Default::default()
    };
    let spin = Spin {
        axis: Vec3::Y,
        rate: SEED_SPIN_RATE,
    };
    let entities = model.spawn(
        &mut world,
        transform,
        opts.mode,
        Some(spin),
        opts.material,
        overrides,
    );
    (world, entities)
}

/// Material fields to set on top of other materials, field by field: what the command
/// line's `--color`, `--ka`, … and a scene file's `material` table do to a model's own
/// materials. `None` keeps the field.
///
/// ```
/// use phong_raster::prelude::*;
/// use phong_raster::scene::MaterialOverride;
/// let shiny = MaterialOverride { ks: Some(1.0), shininess: Some(64.0), ..Default::default() };
/// let m = shiny.apply(Material::default());
/// assert_eq!((m.ks, m.shininess, m.kd), (1.0, 64.0, Material::default().kd));
/// ```
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct MaterialOverride {
    /// Surface colour.
    pub color: Option<Vec3>,
    /// Ambient coefficient.
    pub ka: Option<f32>,
    /// Diffuse coefficient.
    pub kd: Option<f32>,
    /// Specular coefficient.
    pub ks: Option<f32>,
    /// Shininess exponent.
    pub shininess: Option<f32>,
    /// Specular colour.
    pub specular: Option<Vec3>,
}

impl MaterialOverride {
    /// `base` with every field that is set here replaced.
    pub fn apply(&self, base: Material) -> Material {
        Material {
            color: self.color.unwrap_or(base.color),
            ka: self.ka.unwrap_or(base.ka),
            kd: self.kd.unwrap_or(base.kd),
            ks: self.ks.unwrap_or(base.ks),
            shininess: self.shininess.unwrap_or(base.shininess),
            specular: self.specular.unwrap_or(base.specular),
        }
    }

    /// Whether no field is set.
    pub fn is_empty(&self) -> bool {
        *self == MaterialOverride::default()
    }

    /// These overrides, then `later`'s on top.
    pub fn then(&self, later: &MaterialOverride) -> MaterialOverride {
        MaterialOverride {
            color: later.color.or(self.color),
            ka: later.ka.or(self.ka),
            kd: later.kd.or(self.kd),
            ks: later.ks.or(self.ks),
            shininess: later.shininess.or(self.shininess),
            specular: later.specular.or(self.specular),
        }
    }
}
