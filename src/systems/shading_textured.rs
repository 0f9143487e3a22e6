//! The shading system's part for textured entities (issue 15): the lighting split as
//! `C = texel ⊙ M + S`, `M` the ambient and diffuse terms with the material's colour
//! (what the texel multiplies) and `S` the specular terms (added), per front face
//! (flat, into `RenderCache::face_parts`) or per marked vertex (Gouraud, into
//! `RenderCache::vertex_parts`). Phong mode evaluates the model per pixel in the fill
//! (`fill_textured`). Only entities with a texture come here, so untextured entities
//! neither compute nor store the split.
//!
//! A textured entity's per-entity results are not reused across frames (its key is
//! cleared), so adding or removing a texture never leaves the fill stale arrays.

use super::{for_each_indexed, FrameContext, RenderCache, FACE_INDEX};
use crate::components::{Material, ShadingMode};
use crate::math::unit;
use crate::mesh::Mesh;
use crate::optics::one_light::{self, with_one_light};
use glam::Vec3;

fn join((m, s): (Vec3, Vec3)) -> [f32; 6] {
    [m.x, m.y, m.z, s.x, s.y, s.z]
}

/// The split lighting of one textured entity (visible, not reused).
pub(crate) fn run_entity(
    mesh: &Mesh,
    mode: ShadingMode,
    material: &Material,
    prep: &mut RenderCache,
    ctx: &FrameContext,
) {
    let needs_position = ctx.needs_position();
    let par = ctx.parallel;
    let one = one_light::applies(&ctx.rig);
    // Never reused: the next frame recomputes (see the module docs).
    prep.key = None;
    let RenderCache {
        faces,
        face_parts,
        vertex_parts,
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
    let rig = &ctx.rig;
    match mode {
        ShadingMode::Flat => {
            face_parts.clear();
            face_parts.resize(faces.len(), [0.0; 6]);
            let faces = &*faces;
            let face_normal =
                |k: usize| unit(normal_from_model * mesh.face_normals()[(faces[k] & FACE_INDEX) as usize]);
            if one {
                with_one_light!(material, rig, |light| {
                    for_each_indexed(par, face_parts, |k, out| *out = join(light.parts(face_normal(k))));
                });
            } else {
                for_each_indexed(par, face_parts, |k, out| {
                    let p = if needs_position {
                        let t = mesh.triangles()[(faces[k] & FACE_INDEX) as usize];
                        let c = t.iter().map(|&v| mesh.positions()[v as usize]).sum::<Vec3>() / 3.0;
                        view_from_model.transform_point3(c)
                    } else {
                        Vec3::ZERO
                    };
                    *out = join(rig.shade_parts(material, face_normal(k), p));
                });
            }
        }
        ShadingMode::Gouraud => {
            let n = mesh.positions().len();
            if vertex_parts.len() != n {
                vertex_parts.clear();
                vertex_parts.resize(n, [0.0; 6]);
            }
            let normals = &*normal_view;
            if one {
                with_one_light!(material, rig, |light| {
                    for_each_indexed(par, vertex_parts, |v, out| {
                        if marks[v] == stamp {
                            *out = join(light.parts(normals[v]));
                        }
                    });
                });
            } else {
                for_each_indexed(par, vertex_parts, |v, out| {
                    if marks[v] == stamp {
                        let p = if needs_position { pos_view[v] } else { Vec3::ZERO };
                        *out = join(rig.shade_parts(material, normals[v], p));
                    }
                });
            }
        }
        ShadingMode::Phong => {}
    }
}
