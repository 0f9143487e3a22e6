//! The level-of-detail system: before the transform system, for every entity with a
//! [`Detail`] in a world with a [`Budget`], the entity's projected radius in pixels,
//! then the cheapest shading mode and level within the budget ([`crate::lod::choose`]),
//! written into its [`MeshRef`] and [`ShadingMode`] when they change.
//!
//! An entity outside the view (the transform system's own frustum test) keeps what it
//! has, so no level is built for an entity that is not drawn. The projected radius of a
//! sphere of radius `r` whose centre is at distance `D` (depth `z`) from a perspective
//! eye is `f·r/sqrt(D² − r²) · D/z` pixels (`f` the focal length in pixels; the last
//! factor stretches spheres seen off-axis), `f·r` under an orthographic camera; an eye
//! inside the bounding sphere makes it infinite, which only the finest level serves.
//!
//! **The budget is the frame's.** The colour budget `E` bounds the RMSE over the whole
//! frame, `Σ P_e·ε_e² ≤ E²·Σ P_e` (`P_e` the pixels entity `e` covers, `ε_e` its
//! RMSE), not each entity's own: a far sphere of few pixels may be drawn worse, which
//! the frame's RMSE hardly sees, and that is where most of a field's triangles go.
//! The shares that minimise the cost: with cost `∝ 1/ε` (Gouraud and Phong: `T ∝ 1/Δ²`,
//! `ε ∝ Δ²`) and the same constant for every entity, Lagrange's condition gives
//! `ε_e ∝ P_e^(−1/3)`, so entity `e` gets `ε_e = κ·P_e^(−1/3)` with
//! `κ = E·sqrt(ΣP / ΣP^(1/3))`, which meets the frame's budget exactly; each entity
//! then takes the cheapest choice within its share, which the discrete levels leave
//! below it. One entity gets `E` itself. Two passes over the entities, no allocation.
//! The silhouette budget is each entity's own.

use super::entity_culling::Frustum;
use super::{FrameContext, FrameStats};
use crate::budget::{self, Budget};
use crate::components::{Light, Material, MeshRef, ShadingMode, Transform};
use crate::lod::{self, Detail};
use glam::DMat3;
use hecs::World;

/// Chooses the level and mode of every [`Detail`] entity (see the module doc); counts
/// in `stats.budget_unmet` the entities for which nothing meets their share.
pub fn run(world: &mut World, ctx: &FrameContext, stats: &mut FrameStats) {
    let Some(budget) = lod::world_budget(world) else {
        return;
    };
    let radiance: f64 = world
        .query::<&Light>()
        .iter()
        .map(|l| f64::from(l.intensity.max(0.0)) * f64::from(l.color.max_element().max(0.0)))
        .sum();
    let (pixels, cube_roots) = look(world, ctx, radiance);
    if pixels > 0.0 {
        choose_all(world, &budget, share_scale(&budget, pixels, cube_roots), stats);
    }
}

/// `κ = E·sqrt(ΣP / ΣP^(1/3))`: entity `e` may reach `κ·P_e^(−1/3)` (see the module doc).
fn share_scale(budget: &Budget, pixels: f64, cube_roots: f64) -> f64 {
    f64::from(budget.max_error()) * (pixels / cube_roots).sqrt()
}

/// The first pass: how every [`Detail`] entity is seen ([`lod::Seen`], kept in its
/// component; `None` outside the view), and the sums `ΣP` and `ΣP^(1/3)` over them.
fn look(world: &mut World, ctx: &FrameContext, radiance: f64) -> (f64, f64) {
    let frustum = Frustum::new(ctx.clip_from_view.as_dmat4());
    let p = ctx.clip_from_view;
    let (hw, hh) = (f64::from(ctx.width) / 2.0, f64::from(ctx.height) / 2.0);
    // Pixels per unit at depth 1 (perspective) or per unit (orthographic).
    let focal = (f64::from(p.x_axis.x) * hw).max(f64::from(p.y_axis.y) * hh);
    let image = f64::from(ctx.width) * f64::from(ctx.height);
    let image_side = f64::from(ctx.width.max(ctx.height));
    let (mut total, mut cube_roots) = (0.0, 0.0);
    for (detail, mesh, transform, material) in
        world.query_mut::<(&mut Detail, &MeshRef, &Transform, Option<&Material>)>()
    {
        detail.seen = None;
        let view_from_model = ctx.view_from_world * transform.world_from_model();
        let still = detail.last_view == Some(view_from_model);
        detail.last_view = Some(view_from_model);
        let bounds = mesh.0.bounds();
        if frustum.cull(&view_from_model, bounds).is_some() {
            continue;
        }
        let m3 = DMat3::from_mat4(view_from_model);
        let scale = m3.x_axis.length().max(m3.y_axis.length()).max(m3.z_axis.length());
        let r = f64::from(bounds.radius) * scale;
        let centre = view_from_model.transform_point3(bounds.center.as_dvec3());
        let (radius_px, magnification) = if ctx.perspective {
            let d2 = centre.length_squared();
            let z = -centre.z;
            if d2 <= r * r || z <= 0.0 {
                (f64::INFINITY, f64::INFINITY)
            } else {
                let d = d2.sqrt();
                (focal * r / (d2 - r * r).sqrt() * (d / z).max(1.0), d / (d - r))
            }
        } else {
            (focal * r, 1.0)
        };
        let pixels = (std::f64::consts::PI * radius_px * radius_px).clamp(1.0, image.max(1.0));
        let material = material.copied().unwrap_or_default();
        detail.seen = Some(lod::Seen {
            radius_px,
            pixels,
            strength: budget::strength(&material, radiance),
            magnification,
            image_side,
            positional: ctx.needs_position(),
            still,
        });
        total += pixels;
        cube_roots += pixels.cbrt();
    }
    (total, cube_roots)
}

/// The second pass: each entity seen gets the cheapest choice within its share of the
/// budget, written into its mesh and mode when they change.
fn choose_all(world: &mut World, budget: &Budget, kappa: f64, stats: &mut FrameStats) {
    for (detail, mesh, mode) in world.query_mut::<(&mut Detail, &mut MeshRef, Option<&mut ShadingMode>)>() {
        let Some(seen) = detail.seen else {
            continue;
        };
        let share = budget.with_share((kappa / seen.pixels.cbrt()).min(MAX_SHARE));
        let fixed = detail.fixed_mode().or(if mode.is_none() {
            Some(ShadingMode::default())
        } else {
            None
        });
        let c = lod::choose(detail.levels().levels(), fixed, &share, &seen, detail.choice());
        stats.budget_unmet += u32::from(!c.meets);
        let level = detail.levels().levels()[c.level];
        if let Some(meshes) = detail.levels().meshes() {
            // A model's levels, built with it: only a change of level clones an `Arc`.
            let want = &meshes[c.level];
            if !std::sync::Arc::ptr_eq(&mesh.0, &want.0) {
                *mesh = want.clone();
            }
        } else if detail
            .chosen()
            .is_none_or(|(_, s, t)| (s, t) != (level.slices, level.stacks))
            || !mesh.0.is_unit_sphere()
        {
            match lod::sphere_mesh(level.slices, level.stacks) {
                Ok(m) => *mesh = m,
                // A level that cannot be built (too fine) keeps the mesh there is.
                Err(_) => continue,
            }
        }
        if let Some(mode) = mode {
            *mode = c.mode;
        }
        detail.set_choice(c);
    }
}

/// The largest share of the colour budget one entity may get (in 8-bit steps): a
/// sphere of a pixel or two may be drawn coarsely, not in any colour.
const MAX_SHARE: f64 = 16.0;
