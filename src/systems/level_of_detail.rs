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

use super::entity_culling::Frustum;
use super::{FrameContext, FrameStats};
use crate::budget::{self, Budget};
use crate::components::{Light, Material, MeshRef, ShadingMode, Transform};
use crate::lod::{self, Detail};
use glam::DMat3;
use hecs::World;

/// Chooses the level and mode of every [`Detail`] entity (see the module doc); counts
/// in `stats.budget_unmet` the entities for which nothing meets the budget.
pub fn run(world: &mut World, ctx: &FrameContext, stats: &mut FrameStats) {
    let Some(budget) = lod::world_budget(world) else {
        return;
    };
    let radiance: f64 = world
        .query::<&Light>()
        .iter()
        .map(|l| f64::from(l.intensity.max(0.0)) * f64::from(l.color.max_element().max(0.0)))
        .sum();
    choose_all(world, ctx, &budget, radiance, stats);
}

fn choose_all(world: &mut World, ctx: &FrameContext, budget: &Budget, radiance: f64, stats: &mut FrameStats) {
    let frustum = Frustum::new(ctx.clip_from_view.as_dmat4());
    let p = ctx.clip_from_view;
    let (hw, hh) = (f64::from(ctx.width) / 2.0, f64::from(ctx.height) / 2.0);
    // Pixels per unit at depth 1 (perspective) or per unit (orthographic).
    let focal = (f64::from(p.x_axis.x) * hw).max(f64::from(p.y_axis.y) * hh);
    let image = f64::from(ctx.width) * f64::from(ctx.height);
    for (detail, mesh, transform, mode, material) in world.query_mut::<(
        &mut Detail,
        &mut MeshRef,
        &Transform,
        Option<&mut ShadingMode>,
        Option<&Material>,
    )>() {
        let view_from_model = ctx.view_from_world * transform.world_from_model();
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
        let pixels = (std::f64::consts::PI * radius_px * radius_px).min(image);
        let material = material.copied().unwrap_or_default();
        let strength = budget::strength(&material, radiance);
        let fixed = detail.fixed_mode().or(if mode.is_none() {
            Some(ShadingMode::default())
        } else {
            None
        });
        let c = lod::choose(
            detail.levels().levels(),
            fixed,
            budget,
            &lod::Seen {
                radius_px,
                pixels,
                strength,
                magnification,
            },
            detail.choice(),
        );
        stats.budget_unmet += u32::from(!c.meets);
        let level = detail.levels().levels()[c.level];
        let changed = detail
            .chosen()
            .is_none_or(|(_, s, t)| (s, t) != (level.slices, level.stacks))
            || !mesh.0.is_unit_sphere();
        if changed {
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
