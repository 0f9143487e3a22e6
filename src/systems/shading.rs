//! The shading system: the Phong model per face (flat) or per vertex (Gouraud).

use super::{FrameContext, Prepared, CUT};
use crate::components::{Material, MeshRef, ShadingMode};
use crate::math::unit;
use crate::optics::pack;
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
        match mode {
            ShadingMode::Flat => {
                prep.face_color.clear();
                for &f in &prep.faces {
                    let f = f & !CUT;
                    let n = unit(prep.normal_from_model * mesh.face_normals()[f as usize]);
                    let p = if needs_position {
                        let t = mesh.triangles()[f as usize];
                        let c = t.iter().map(|&v| mesh.positions()[v as usize]).sum::<Vec3>() / 3.0;
                        prep.view_from_model.transform_point3(c)
                    } else {
                        Vec3::ZERO
                    };
                    prep.face_color.push(pack(ctx.rig.shade(material, n, p)));
                }
            }
            ShadingMode::Gouraud => {
                let n = mesh.positions().len();
                if prep.vertex_color.len() != n {
                    prep.vertex_color.clear();
                    prep.vertex_color.resize(n, [0.0; 3]);
                }
                for v in 0..n {
                    if prep.marks[v] != prep.stamp {
                        continue;
                    }
                    let p = if needs_position {
                        prep.pos_view[v]
                    } else {
                        Vec3::ZERO
                    };
                    let c = ctx.rig.shade(material, prep.normal_view[v], p);
                    prep.vertex_color[v] = c.to_array();
                }
            }
            ShadingMode::Phong => {}
        }
    }
}
