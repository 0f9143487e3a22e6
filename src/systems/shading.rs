//! The shading system: the Phong model of [`crate::optics`] per front face (flat) or per
//! marked vertex (Gouraud), before the fill; per-pixel Phong is evaluated in the fill.
//! Under one directional light seen from infinity both go through the folded model
//! ([`crate::optics::one_light`]), otherwise through
//! [`LightRig::shade`](crate::optics::LightRig::shade).

use super::entities::for_each_entity;
use super::vertex_lanes::one_light_colors;
use super::{for_each_chunk, for_each_indexed, FrameContext, FrameStats, RenderCache, FACE_INDEX};
use crate::components::{Material, MeshRef, ShadingMode};
use crate::math::unit;
use crate::optics::one_light::{self, with_one_light};
use crate::optics::pack;
use glam::Vec3;
use hecs::World;

/// Evaluates the reflection model where the mode asks for it:
/// - flat: once per front face, with its geometric normal `unit(M⁻ᵀ N_face)` and, when
///   position matters, the face's centroid; stored packed in `RenderCache::face_color`;
/// - Gouraud: once per marked vertex with its transformed normal, into
///   `RenderCache::vertex_color`, *unclamped*: the clamp to `[0, 1]` comes per pixel after
///   interpolation, as the model defines it. Clamping at the vertices instead (as
///   fixed-function OpenGL does) cuts the highlight's saturated plateau into polygons:
///   on the seed scene at 640x480 with 128x64 it measured RMSE 0.405 against 0.288 for
///   the per-pixel clamp;
/// - Phong: nothing here; the fill evaluates the model per pixel.
pub fn run(world: &mut World, ctx: &FrameContext) {
    let needs_position = ctx.needs_position();
    type Q<'a> = (
        &'a MeshRef,
        Option<&'a ShadingMode>,
        Option<&'a Material>,
        Option<&'a crate::texture::Texture>,
        &'a mut RenderCache,
    );
    for_each_entity::<Q, _>(world, ctx.parallel, |(mesh, mode, material, texture, prep)| {
        let (mode, material) = &super::surface(mode, material);
        if !prep.visible || prep.reuse {
            return FrameStats::default();
        }
        if super::fill_textured::textured(&mesh.0, texture).is_some() {
            super::shading_textured::run_entity(&mesh.0, *mode, material, prep, ctx);
            return FrameStats::default();
        }
        let mesh = &mesh.0;
        let par = ctx.parallel;
        let RenderCache {
            faces,
            face_color,
            vertex_color,
            marks,
            stamp,
            normal_view,
            pos_view,
            normal_from_model,
            view_from_model,
            ..
        } = prep;
        let marks = marks.view();
        let (stamp, normal_from_model, view_from_model) = (*stamp, *normal_from_model, *view_from_model);
        match mode {
            ShadingMode::Flat if one_directional_light(ctx) => {
                face_color.resize(faces.len(), 0);
                let (faces, normals) = (&*faces, mesh.face_normals());
                let face_normal =
                    |k: usize| unit(normal_from_model * normals[(faces[k] & FACE_INDEX) as usize]);
                with_one_light!(material, &ctx.rig, |one| {
                    for_each_indexed(par, face_color, |k, out| *out = pack(one.color(face_normal(k))));
                })
            }
            ShadingMode::Flat => {
                face_color.resize(faces.len(), 0);
                let faces = &*faces;
                for_each_indexed(par, face_color, |k, out| {
                    let f = faces[k] & FACE_INDEX;
                    let n = unit(normal_from_model * mesh.face_normals()[f as usize]);
                    let p = if needs_position {
                        let t = mesh.triangles()[f as usize];
                        let c = t.iter().map(|&v| mesh.positions()[v as usize]).sum::<Vec3>() / 3.0;
                        view_from_model.transform_point3(c)
                    } else {
                        Vec3::ZERO
                    };
                    *out = pack(ctx.rig.shade(material, n, p));
                });
            }
            ShadingMode::Gouraud => {
                let n = mesh.positions().len();
                if vertex_color.len() != n {
                    vertex_color.clear();
                    vertex_color.resize(n, [0.0; 3]);
                }
                let rig = &ctx.rig;
                let normals = &*normal_view;
                if one_directional_light(ctx) {
                    // In lanes, eight vertices at a time (`vertex_lanes`), in the chunks
                    // of `for_each_chunk`.
                    with_one_light!(material, rig, |one| {
                        for_each_chunk(par, vertex_color, |at, out| {
                            one_light_colors(one, &normals[at.clone()], &marks[at], stamp, out);
                        });
                    });
                } else {
                    for_each_indexed(par, vertex_color, |v, out| {
                        if marks[v] == stamp {
                            let p = if needs_position { pos_view[v] } else { Vec3::ZERO };
                            *out = rig.shade(material, normals[v], p).to_array();
                        }
                    });
                }
            }
            ShadingMode::Phong => {}
        }
        FrameStats::default()
    });
}

/// Whether the frame is lit by one directional light seen from infinity (the seed
/// scene): then the model folds into [`PhongOneLight`](one_light::PhongOneLight).
fn one_directional_light(ctx: &FrameContext) -> bool {
    one_light::applies(&ctx.rig)
}
