//! Levels of detail: the sets of meshes an entity may be drawn with ([`Levels`]), the
//! component that asks the renderer to choose among them every frame ([`Detail`]), and
//! the choice itself ([`choose`]).
//!
//! An entity with a [`Detail`] in a world with a [`Budget`] gets, every frame, before
//! its matrices are composed (the `level_of_detail` system), the cheapest pair of a
//! shading mode and a level that the error model of [`crate::budget`] predicts within the
//! budget, from its projected radius, its material and the lights: the renderer writes
//! the level into its [`MeshRef`] and the mode into its [`ShadingMode`]. A mode given in
//! the [`Detail`] ([`Detail::with_mode`]) is kept; so is a single level
//! ([`Levels::uv_sphere`]), so an explicit mode or tessellation wins.
//!
//! Levels are built once, on first use, and shared: every UV sphere mesh comes from one
//! cache keyed by its tessellation ([`sphere_mesh`]), so two entities at one level hold
//! one `Arc`, and a level no entity draws is dropped. A steady view allocates nothing:
//! the choice is recomputed each frame but only a change of level touches the cache.
//! Hysteresis: the current choice is kept while it meets the budget and costs at most
//! [`HYSTERESIS`] times the best, so a still view never changes level and a slowly
//! moving one changes rarely.
//!
//! ```
//! use phong_raster::prelude::*;
//! use phong_raster::{budget::Budget, lod};
//! let (mut world, ball) = scene::seed(128, 64, &SceneOptions::default()).unwrap();
//! lod::apply_budget(&mut world, Budget::new(1.0, 0.5).unwrap());
//! let mut fb = Framebuffer::new(160, 120).unwrap();
//! Renderer::new().render(&mut world, &mut fb).unwrap();
//! let d = world.get::<&lod::Detail>(ball).unwrap();
//! let (mode, slices, stacks) = d.chosen().unwrap();
//! assert!(slices < 128, "{mode} {slices}x{stacks}"); // 48 px across: far fewer triangles
//! ```

use crate::budget::{self, Budget};
use crate::components::{MeshRef, ShadingMode, Transform};
use crate::mesh::Mesh;
use hecs::World;
use std::collections::HashMap;
use std::sync::{Arc, Mutex, OnceLock, Weak};

/// Keep the current choice while it costs at most this much more than the best one.
pub const HYSTERESIS: f64 = 1.25;

/// The tessellations of the UV-sphere ladder, `slices` (with `stacks = slices / 2`, so
/// that both angular steps are `2π/slices`).
pub const SPHERE_LADDER: [u32; 16] = [
    6, 8, 12, 16, 24, 32, 48, 64, 96, 128, 192, 256, 384, 512, 768, 1024,
];

/// One level: a UV sphere of `slices × stacks`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SphereLevel {
    /// Slices (around Y).
    pub slices: u32,
    /// Stacks (pole to pole).
    pub stacks: u32,
    /// The angular step `max(2π/slices, π/stacks)`, radians.
    pub step: f64,
    /// `1 − d_min` ([`budget::inner_radius`]): the sagitta per pixel of radius.
    pub sag: f64,
    /// Its triangles.
    pub triangles: u64,
    /// Phong at this level is the reference itself (a model's full mesh, against whose
    /// Phong render its levels are measured): its interior error is 0.
    pub phong_is_reference: bool,
    /// The RMS angle (radians) between the full mesh's normals and this level's
    /// ([`crate::mesh_levels::normal_deviation`]; 0 for spheres and a model's full mesh).
    pub normal_deviation: f64,
}

impl SphereLevel {
    /// The level's numbers (no mesh is built).
    pub fn new(slices: u32, stacks: u32) -> SphereLevel {
        let step =
            (2.0 * std::f64::consts::PI / f64::from(slices)).max(std::f64::consts::PI / f64::from(stacks));
        SphereLevel {
            slices,
            stacks,
            step,
            sag: 1.0 - budget::inner_radius(slices, stacks),
            triangles: 2 * u64::from(slices) * u64::from(stacks.saturating_sub(1)),
            phong_is_reference: false,
            normal_deviation: 0.0,
        }
    }
}

/// The meshes an entity may be drawn with, coarsest first; cloning shares them.
#[derive(Debug, Clone)]
pub struct Levels(Arc<LevelsInner>);

/// What [`Levels`] shares: the levels' numbers and, for an arbitrary mesh's levels
/// ([`crate::mesh_levels`]), their meshes.
#[derive(Debug)]
pub struct LevelsInner {
    levels: Vec<SphereLevel>,
    meshes: Option<Vec<MeshRef>>,
}

impl Levels {
    /// The UV-sphere ladder ([`SPHERE_LADDER`]), shared by every entity that uses it.
    pub fn uv_spheres() -> Levels {
        static LADDER: OnceLock<Levels> = OnceLock::new();
        LADDER
            .get_or_init(|| {
                Levels(Arc::new(LevelsInner {
                    levels: SPHERE_LADDER
                        .iter()
                        .map(|&s| SphereLevel::new(s, s / 2))
                        .collect(),
                    meshes: None,
                }))
            })
            .clone()
    }

    /// One fixed `slices × stacks` sphere: the budget then chooses only the mode.
    pub fn uv_sphere(slices: u32, stacks: u32) -> Levels {
        Levels(Arc::new(LevelsInner {
            levels: vec![SphereLevel::new(slices, stacks)],
            meshes: None,
        }))
    }

    /// The levels of an arbitrary mesh: `levels[i]`'s numbers (`slices` and `stacks`
    /// 0, `sag` the simplifier's bound per pixel of radius) for `meshes[i]`, coarsest
    /// first ([`crate::mesh_levels::build`]).
    ///
    /// # Panics
    /// If the two lengths differ or are 0.
    pub fn from_meshes(levels: Vec<SphereLevel>, meshes: Vec<MeshRef>) -> Levels {
        assert!(!levels.is_empty() && levels.len() == meshes.len());
        Levels(Arc::new(LevelsInner {
            levels,
            meshes: Some(meshes),
        }))
    }

    pub(crate) fn from_inner(inner: Arc<LevelsInner>) -> Levels {
        Levels(inner)
    }

    pub(crate) fn downgrade(&self) -> Weak<LevelsInner> {
        Arc::downgrade(&self.0)
    }

    /// Whether both share one set of levels.
    pub fn ptr_eq(&self, o: &Levels) -> bool {
        Arc::ptr_eq(&self.0, &o.0)
    }

    /// The levels, coarsest first.
    pub fn levels(&self) -> &[SphereLevel] {
        &self.0.levels
    }

    /// The meshes of an arbitrary mesh's levels (`None` for UV spheres, built from
    /// their tessellation by [`sphere_mesh`]).
    pub fn meshes(&self) -> Option<&[MeshRef]> {
        self.0.meshes.as_deref()
    }
}

/// The shared UV spheres by tessellation.
type SphereCache = HashMap<(u32, u32), Weak<Mesh>>;

/// The UV sphere of `slices × stacks`, built once and shared while anything holds it:
/// a cache keyed by tessellation, holding weak references.
pub fn sphere_mesh(slices: u32, stacks: u32) -> Result<MeshRef, crate::mesh::MeshError> {
    static CACHE: OnceLock<Mutex<SphereCache>> = OnceLock::new();
    let cache = CACHE.get_or_init(Default::default);
    let mut map = cache.lock().unwrap_or_else(|e| e.into_inner());
    if let Some(m) = map.get(&(slices, stacks)).and_then(Weak::upgrade) {
        return Ok(MeshRef(m));
    }
    let mesh = Arc::new(Mesh::uv_sphere(slices, stacks)?);
    map.retain(|_, w| w.strong_count() > 0);
    map.insert((slices, stacks), Arc::downgrade(&mesh));
    Ok(MeshRef(mesh))
}

/// What the budget decided for an entity.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Choice {
    /// Index into the levels.
    pub level: usize,
    /// The mode.
    pub mode: ShadingMode,
    /// Its predicted interior RMSE, 8-bit steps.
    pub error: f64,
    /// Its predicted silhouette deviation, pixels.
    pub silhouette: f64,
    /// Its modelled cost, seconds.
    pub cost: f64,
    /// Whether it meets the budget (false: nothing does, this is the finest).
    pub meets: bool,
}

/// Asks the renderer to choose this entity's mesh and shading mode from its
/// [`Levels`] every frame, within the world's [`Budget`] (see the module doc).
#[derive(Debug, Clone)]
pub struct Detail {
    levels: Levels,
    mode: Option<ShadingMode>,
    choice: Option<Choice>,
    /// This frame's view of the entity (the level-of-detail system's first pass).
    pub(crate) seen: Option<Seen>,
    /// The last frame's `view_from_model`, to tell a still entity.
    pub(crate) last_view: Option<glam::DMat4>,
}

impl Detail {
    /// The UV-sphere ladder, mode chosen by the budget.
    pub fn sphere() -> Detail {
        Detail::new(Levels::uv_spheres())
    }

    /// These levels, mode chosen by the budget.
    pub fn new(levels: Levels) -> Detail {
        Detail {
            levels,
            mode: None,
            choice: None,
            seen: None,
            last_view: None,
        }
    }

    /// With the shading mode fixed to `mode` (the budget chooses only the level).
    pub fn with_mode(mut self, mode: ShadingMode) -> Detail {
        self.mode = Some(mode);
        self
    }

    /// The fixed mode, if any.
    pub fn fixed_mode(&self) -> Option<ShadingMode> {
        self.mode
    }

    /// The levels.
    pub fn levels(&self) -> &Levels {
        &self.levels
    }

    /// The last frame's choice: mode, slices, stacks (`None` before the entity was
    /// first seen inside the view with a budget).
    pub fn chosen(&self) -> Option<(ShadingMode, u32, u32)> {
        self.choice.map(|c| {
            let l = self.levels.levels()[c.level];
            (c.mode, l.slices, l.stacks)
        })
    }

    /// How the entity was seen in the last frame (`None` outside the view).
    pub fn seen(&self) -> Option<Seen> {
        self.seen
    }

    /// The last frame's choice in full.
    pub fn choice(&self) -> Option<Choice> {
        self.choice
    }

    pub(crate) fn set_choice(&mut self, c: Choice) {
        self.choice = Some(c);
    }
}

/// How an entity is seen this frame, for [`choose`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Seen {
    /// Its projected radius, pixels.
    pub radius_px: f64,
    /// The pixels it covers (`π·R²`, at most the image's).
    pub pixels: f64,
    /// The shading strength of its material under the lights ([`budget::strength`]).
    pub strength: f64,
    /// The perspective magnification `D/(D − r)` ([`budget::perspective_factor`]; 1 for
    /// orthographic views).
    pub magnification: f64,
    /// The image's larger side, pixels (the rows a huge sphere's triangles can span).
    pub image_side: f64,
    /// Whether shading needs the surface position (a perspective camera or a point
    /// light), which makes Phong's pixels dearer ([`budget::cost`]).
    pub positional: bool,
    /// Whether the entity is where it was in the last frame (same `view_from_model`):
    /// its per-vertex work is then reused, and triangles cost less ([`budget::cost`]).
    pub still: bool,
}

impl Seen {
    /// A sphere of radius `radius_px` in an orthographic view of the seed's material
    /// and light.
    pub fn orthographic(radius_px: f64) -> Seen {
        Seen {
            radius_px,
            pixels: std::f64::consts::PI * radius_px * radius_px,
            strength: 1.0,
            magnification: 1.0,
            image_side: f64::INFINITY,
            positional: false,
            still: false,
        }
    }
}

/// The cheapest (mode, level) of `levels` predicted within `budget` for an entity seen
/// as `seen`, with `mode` fixed if given. Keeps `current` while
/// it meets the budget and costs at most [`HYSTERESIS`] × the best. When nothing meets
/// the budget: the finest level in the mode of least error (`meets == false`).
pub fn choose(
    levels: &[SphereLevel],
    mode: Option<ShadingMode>,
    budget: &Budget,
    seen: &Seen,
    current: Option<Choice>,
) -> Choice {
    let Seen {
        radius_px,
        pixels,
        strength,
        magnification,
        image_side,
        positional,
        still,
    } = *seen;
    let modes: &[ShadingMode] = match &mode {
        Some(m) => std::slice::from_ref(m),
        None => &ShadingMode::ALL,
    };
    let evaluate = |level: usize, mode: ShadingMode| {
        let l = levels[level];
        let error = if l.phong_is_reference && mode == ShadingMode::Phong {
            0.0
        } else {
            let e = budget::shading_error(mode, l.step, strength)
                * budget::perspective_factor(mode, magnification);
            let n = crate::mesh_levels::normal_error(l.normal_deviation, strength);
            (e * e + n * n).sqrt()
        };
        let silhouette = radius_px * l.sag;
        let meets =
            error <= f64::from(budget.max_error()) && silhouette <= f64::from(budget.max_silhouette());
        Choice {
            level,
            mode,
            error,
            silhouette,
            cost: budget::cost(
                mode,
                l.triangles,
                pixels,
                radius_px.min(image_side),
                positional,
                still,
            ),
            meets,
        }
    };
    let mut best: Option<Choice> = None;
    for &m in modes {
        // The coarsest level that meets the budget in this mode is its cheapest.
        if let Some(c) = (0..levels.len()).map(|i| evaluate(i, m)).find(|c| c.meets) {
            if best.is_none_or(|b| c.cost < b.cost) {
                best = Some(c);
            }
        }
    }
    match best {
        Some(b) => {
            if let Some(cur) = current.filter(|c| c.level < levels.len() && modes.contains(&c.mode)) {
                let now = evaluate(cur.level, cur.mode);
                if now.meets && now.cost <= HYSTERESIS * b.cost {
                    return now;
                }
            }
            b
        }
        None => {
            let finest = levels.len() - 1;
            modes
                .iter()
                .map(|&m| evaluate(finest, m))
                .min_by(|a, b| a.error.total_cmp(&b.error))
                .unwrap_or_else(|| evaluate(finest, ShadingMode::Phong))
        }
    }
}

/// Puts `budget` in `world` (replacing any there) and gives every drawable entity whose
/// mesh is a UV sphere, and that has no [`Detail`] yet, the sphere ladder with its mode
/// chosen ([`Detail::sphere`]); entities without a [`ShadingMode`] get one, so that the
/// renderer can set it. Every other mesh (an OBJ model) gets its own levels, built here
/// once per mesh and shared ([`crate::mesh_levels::levels_for`]): the budget chooses
/// its mode and, for a mesh of many triangles, a simplified level. The one place a scene
/// of the library takes a budget: the window, `render`, `bench` and scene files go
/// through it.
pub fn apply_budget(world: &mut World, budget: Budget) {
    // One budget in the world: the first one found takes the new value, the others go.
    let mut held = world.query_mut::<&mut Budget>().into_iter();
    match held.next() {
        Some(b) => *b = budget,
        None => {
            drop(held);
            world.spawn((budget,));
        }
    }
    let extra: Vec<hecs::Entity> = world
        .query::<hecs::Entity>()
        .with::<&Budget>()
        .iter()
        .skip(1)
        .collect();
    for e in extra {
        let _ = world.remove_one::<Budget>(e);
    }
    let drawn: Vec<(hecs::Entity, MeshRef, bool)> = world
        .query::<(hecs::Entity, &MeshRef, Option<&ShadingMode>)>()
        .with::<&Transform>()
        .without::<&Detail>()
        .iter()
        .map(|(e, m, mode)| (e, m.clone(), mode.is_some()))
        .collect();
    for (e, mesh, has_mode) in drawn {
        let detail = if mesh.0.is_unit_sphere() {
            Detail::sphere()
        } else {
            Detail::new(crate::mesh_levels::levels_for(&mesh))
        };
        let _ = world.insert_one(e, detail);
        if !has_mode {
            let _ = world.insert_one(e, ShadingMode::default());
        }
    }
}

/// Removes the world's budget: entities keep the mesh and mode last chosen.
pub fn remove_budget(world: &mut World) {
    let old: Vec<hecs::Entity> = world.query::<hecs::Entity>().with::<&Budget>().iter().collect();
    for e in old {
        let _ = world.remove_one::<Budget>(e);
    }
}

/// The world's budget: the strictest of its [`Budget`]s, `None` without one.
pub fn world_budget(world: &World) -> Option<Budget> {
    world.query::<&Budget>().iter().copied().reduce(Budget::min)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn seed_choice(radius: f64, budget: Budget, mode: Option<ShadingMode>) -> Choice {
        let levels = Levels::uv_spheres();
        let pixels = std::f64::consts::PI * radius * radius;
        choose(
            levels.levels(),
            mode,
            &budget,
            &Seen {
                pixels,
                ..Seen::orthographic(radius)
            },
            None,
        )
    }

    #[test]
    fn the_choice_meets_the_budget_and_refines_with_size() {
        let b = Budget::new(0.5, 0.5).unwrap();
        let mut last = 0;
        for r in [5.0, 48.0, 192.0, 432.0, 864.0] {
            let c = seed_choice(r, b, None);
            assert!(c.meets && c.error <= 0.5 && c.silhouette <= 0.5, "{r}: {c:?}");
            assert!(c.level >= last);
            last = c.level;
        }
    }

    #[test]
    fn a_fixed_mode_is_kept() {
        let b = Budget::new(1.0, 0.5).unwrap();
        for m in ShadingMode::ALL {
            assert_eq!(seed_choice(100.0, b, Some(m)).mode, m);
        }
    }

    #[test]
    fn an_unmeetable_budget_takes_the_finest_level() {
        let b = Budget::new(0.001, 0.5).unwrap();
        let c = seed_choice(100.0, b, None);
        assert!(!c.meets);
        assert_eq!(c.level, SPHERE_LADDER.len() - 1);
        assert_eq!(c.mode, ShadingMode::Phong);
    }

    #[test]
    fn hysteresis_keeps_a_choice_that_still_meets() {
        let b = Budget::new(0.5, 0.5).unwrap();
        let levels = Levels::uv_spheres();
        let at = |r: f64, cur| choose(levels.levels(), None, &b, &Seen::orthographic(r), cur);
        let first = at(200.0, None);
        // A still view: the same choice, frame after frame.
        assert_eq!(at(200.0, Some(first)), first);
        // Shrinking a little keeps it (it still meets, and costs little more).
        let smaller = at(190.0, Some(first));
        assert_eq!((smaller.level, smaller.mode), (first.level, first.mode));
    }

    #[test]
    fn one_budget_in_the_world() {
        let (mut world, ball) = crate::scene::seed(8, 4, &Default::default()).unwrap();
        apply_budget(&mut world, Budget::new(1.0, 0.5).unwrap());
        let n = world.len();
        apply_budget(&mut world, Budget::new(0.3, 0.5).unwrap());
        assert_eq!(world.len(), n, "stepping the budget adds no entity");
        assert_eq!(world_budget(&world).unwrap().max_error(), 0.3);
        assert!(world.get::<&Detail>(ball).is_ok());
        remove_budget(&mut world);
        assert!(world_budget(&world).is_none());
    }

    #[test]
    fn shared_meshes() {
        let a = sphere_mesh(24, 12).unwrap();
        let b = sphere_mesh(24, 12).unwrap();
        assert!(Arc::ptr_eq(&a.0, &b.0));
    }
}
