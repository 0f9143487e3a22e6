//! The shading system: the Phong model per face (flat) or per vertex (Gouraud).

use super::{for_each_indexed, FrameContext, Prepared, CUT};
use crate::components::{Material, MeshRef, ShadingMode};
use crate::math::unit;
use crate::optics::pack;
use crate::systems::fill::{IntPower, NoSpecular, PhongOneLight, Power, RealPower};
use glam::Vec3;
use hecs::World;

/// Evaluates the reflection model where the mode asks for it:
/// - flat: once per front face, with its geometric normal `unit(M⁻ᵀ N_face)` and, when
///   position matters, the face's centroid; stored packed in [`Prepared::face_color`];
/// - Gouraud: once per marked vertex with its transformed normal, into
///   [`Prepared::vertex_color`], *unclamped*: the clamp to `[0, 1]` comes per pixel after
///   interpolation, as the model defines it. Clamping at the vertices instead (as
///   fixed-function OpenGL does) cuts the highlight's saturated plateau into polygons:
///   on the seed scene at 640x480 with 128x64 it measured RMSE 0.405 against 0.288 for
///   the per-pixel clamp;
/// - Phong: nothing here; the fill evaluates the model per pixel.
pub fn run(world: &mut World, ctx: &FrameContext) {
    let needs_position = ctx.needs_position();
    for (mesh, mode, material, prep) in
        world.query_mut::<(&MeshRef, &ShadingMode, &Material, &mut Prepared)>()
    {
        if !prep.visible || prep.reuse {
            continue;
        }
        let mesh = &mesh.0;
        let par = ctx.parallel;
        let Prepared {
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
            ShadingMode::Flat => {
                face_color.resize(faces.len(), 0);
                let faces = &*faces;
                for_each_indexed(par, face_color, |k, out| {
                    let f = faces[k] & !CUT;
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
                let n = material.shininess;
                let normals = &*normal_view;
                // One directional light and a viewer at infinity (the seed scene): the
                // model with its colour products folded once, and an integer power by
                // squaring, as the per-pixel Phong fill does.
                if rig.eye.is_none() && rig.point.is_empty() && rig.directional.len() == 1 {
                    if material.ks == 0.0 {
                        let one = PhongOneLight::new(material, rig, NoSpecular);
                        one_light(par, vertex_color, marks, stamp, normals, &one);
                    } else if n.fract() == 0.0 && (0.0..=1024.0).contains(&n) {
                        let one = PhongOneLight::new(material, rig, IntPower(n as u32));
                        one_light(par, vertex_color, marks, stamp, normals, &one);
                    } else {
                        let one = PhongOneLight::new(material, rig, RealPower(n));
                        one_light(par, vertex_color, marks, stamp, normals, &one);
                    }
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
    }
}

/// Gouraud vertex colours under one directional light (see [`PhongOneLight::color`]).
fn one_light<P: Power + Sync>(
    par: bool,
    vertex_color: &mut [[f32; 3]],
    marks: &[u32],
    stamp: u32,
    normals: &[Vec3],
    one: &PhongOneLight<P>,
) {
    for_each_indexed(par, vertex_color, |v, out| {
        if marks[v] == stamp {
            *out = one.color(normals[v]).to_array();
        }
    });
}
