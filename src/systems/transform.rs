//! The transform system: the matrices of every drawable entity, composed in f64
//! (camera-relative, so precision does not depend on the distance from the world
//! origin), and, in the same loop, the whole-entity culling of [`super::entity_culling`].
//! It also decides, per entity, whether last frame's results can be reused: the later
//! systems skip an entity whose matrices, mesh, mode, material and lights did not change
//! ([`EntityKey`]), and re-add its counts.

use super::entity_culling::{Culled, Frustum};
use super::{EntityKey, FrameContext, FrameStats, RenderCache};
use crate::components::{Material, MeshRef, ShadingMode, Transform};
use glam::{DMat3, DVec4};
use hecs::World;

/// For every drawable entity: composes `view_from_model = view_from_world ·
/// world_from_model` and `clip_from_model` in f64 (camera-relative, so precision does
/// not depend on the distance from the world origin), the normal matrix
/// `(M₃ₓ₃⁻¹)ᵀ`, and the model-space eye; marks the entity invisible when its transform
/// is not finite or invertible, or its bounding sphere lies outside a frustum plane
/// ([`Frustum::cull`]).
/// An entity whose matrices, mesh, mode, material and lights are those of its last
/// frame is marked for reuse: the later systems skip it and its counts are re-added.
pub fn run(world: &mut World, ctx: &FrameContext, stats: &mut FrameStats) {
    let frustum = Frustum::new(ctx.clip_from_view.as_dmat4());
    for (mesh, transform, mode, material, prep) in world.query_mut::<(
        &MeshRef,
        &Transform,
        Option<&ShadingMode>,
        Option<&Material>,
        &mut RenderCache,
    )>() {
        let (mode, material) = &super::surface(mode, material);
        stats.entities += 1;
        stats.triangles_in += mesh.0.triangles().len() as u64;
        prep.visible = false;
        prep.reuse = false;
        let view_from_model = ctx.view_from_world * transform.world_from_model();
        if let Some(why) = frustum.cull(&view_from_model, mesh.0.bounds()) {
            stats.entities_culled += 1;
            stats.entities_nonfinite += u32::from(why == Culled::NonFinite);
            stats.triangles_skipped += mesh.0.triangles().len() as u64;
            continue;
        }
        let clip_from_model = ctx.clip_from_view.as_dmat4() * view_from_model;
        let model_from_view = view_from_model.inverse();
        let eye = if ctx.perspective {
            model_from_view * DVec4::W
        } else {
            model_from_view * DVec4::new(0.0, 0.0, -1.0, 0.0)
        };
        prep.visible = true;
        prep.view_from_model = view_from_model.as_mat4();
        prep.clip_from_model = clip_from_model.as_mat4();
        let key = EntityKey {
            clip_from_model: prep.clip_from_model,
            view_from_model: prep.view_from_model,
            mesh: mesh.0.id(),
            mode: *mode,
            material: *material,
            rig_generation: ctx.rig_generation,
            size: (ctx.width, ctx.height),
            samples: ctx.samples,
        };
        prep.reuse = prep.key == Some(key);
        prep.key = Some(key);
        if prep.reuse {
            stats.add(&prep.counts);
        }
        let m3 = DMat3::from_mat4(view_from_model);
        prep.normal_from_model = m3.inverse().transpose().as_mat3();
        prep.eye_model = eye.as_vec4();
    }
}
