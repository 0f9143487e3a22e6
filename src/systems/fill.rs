//! The fill system: every front face of every visible entity through clipping, set-up
//! and the scanline walk into a band of the framebuffer.
//!
//! The shading mode and the projection are matched once per *entity*; each combination
//! runs its own monomorphized loop ([`draw_triangle`] with a concrete [`PixelShader`]),
//! so nothing is dispatched per triangle or per pixel.

use super::{FrameContext, FrameStats, Prepared};
use crate::components::{Material, MeshRef, ShadingMode};
use crate::math::unit;
use crate::optics::{pack, LightRig};
use crate::raster::{
    clip_triangle, scan_triangle, shade_span, to_screen, ClipVertex, Clipped, ConstantShader, GouraudShader,
    PixelShader, Scissor, ScreenVertex,
};
use glam::Vec3;
use hecs::World;

/// The rows of the framebuffer that one fill may write: `color` and `depth` hold rows
/// `scissor.row0..scissor.row1`, `scissor.width` pixels each.
#[derive(Debug)]
pub struct Band<'a> {
    /// Colour rows.
    pub color: &'a mut [u32],
    /// Depth rows.
    pub depth: &'a mut [f32],
    /// Which rows (and the width).
    pub scissor: Scissor,
}

/// Per-pixel Phong shading: the interpolated normal renormalized and the model
/// evaluated with every light. Attributes: normal (3), view-space position (3).
#[derive(Debug, Clone, Copy)]
pub struct PhongShader<'a> {
    /// The surface.
    pub material: &'a Material,
    /// The lights.
    pub rig: &'a LightRig,
}

impl PixelShader<6> for PhongShader<'_> {
    #[inline(always)]
    fn shade(&self, a: &[f32; 6]) -> u32 {
        let n = unit(Vec3::new(a[0], a[1], a[2]));
        let p = Vec3::new(a[3], a[4], a[5]);
        pack(self.rig.shade(self.material, n, p))
    }
}

/// Fills every visible entity into `band`.
pub fn run(world: &World, ctx: &FrameContext, band: &mut Band<'_>, stats: &mut FrameStats) {
    let mut query = world.query::<(&MeshRef, &ShadingMode, &Material, &Prepared)>();
    for (mesh, mode, material, prep) in query.iter() {
        if !prep.visible {
            continue;
        }
        match (mode, ctx.perspective) {
            (ShadingMode::Flat, false) => fill_flat::<false>(&mesh.0, prep, ctx, band, stats),
            (ShadingMode::Flat, true) => fill_flat::<true>(&mesh.0, prep, ctx, band, stats),
            (ShadingMode::Gouraud, false) => fill_gouraud::<false>(&mesh.0, prep, ctx, band, stats),
            (ShadingMode::Gouraud, true) => fill_gouraud::<true>(&mesh.0, prep, ctx, band, stats),
            (ShadingMode::Phong, false) => fill_phong::<false>(&mesh.0, prep, ctx, material, band, stats),
            (ShadingMode::Phong, true) => fill_phong::<true>(&mesh.0, prep, ctx, material, band, stats),
        }
    }
}

fn fill_flat<const PERSP: bool>(
    mesh: &crate::mesh::Mesh,
    prep: &Prepared,
    ctx: &FrameContext,
    band: &mut Band<'_>,
    stats: &mut FrameStats,
) {
    let tris = mesh.triangles();
    for (&f, &color) in prep.faces.iter().zip(&prep.face_color) {
        let t = tris[f as usize].map(|v| ClipVertex {
            pos: prep.clip[v as usize],
            attrs: [],
        });
        draw_triangle::<0, PERSP, _>(&t, &ConstantShader(color), ctx, band, stats);
    }
}

fn fill_gouraud<const PERSP: bool>(
    mesh: &crate::mesh::Mesh,
    prep: &Prepared,
    ctx: &FrameContext,
    band: &mut Band<'_>,
    stats: &mut FrameStats,
) {
    let tris = mesh.triangles();
    for &f in &prep.faces {
        let t = tris[f as usize].map(|v| ClipVertex {
            pos: prep.clip[v as usize],
            attrs: prep.vertex_color[v as usize],
        });
        let shader = GouraudShader::new([t[0].attrs, t[1].attrs, t[2].attrs]);
        draw_triangle::<3, PERSP, _>(&t, &shader, ctx, band, stats);
    }
}

fn fill_phong<const PERSP: bool>(
    mesh: &crate::mesh::Mesh,
    prep: &Prepared,
    ctx: &FrameContext,
    material: &Material,
    band: &mut Band<'_>,
    stats: &mut FrameStats,
) {
    let tris = mesh.triangles();
    let with_pos = ctx.needs_position();
    let shader = PhongShader {
        material,
        rig: &ctx.rig,
    };
    for &f in &prep.faces {
        let t = tris[f as usize].map(|v| {
            let v = v as usize;
            let n = prep.normal_view[v];
            let p = if with_pos { prep.pos_view[v] } else { Vec3::ZERO };
            ClipVertex {
                pos: prep.clip[v],
                attrs: [n.x, n.y, n.z, p.x, p.y, p.z],
            }
        });
        draw_triangle::<6, PERSP, _>(&t, &shader, ctx, band, stats);
    }
}

/// Clips one triangle, projects what is left and fills it (a cut polygon as a fan).
#[inline]
pub fn draw_triangle<const N: usize, const PERSP: bool, S: PixelShader<N>>(
    t: &[ClipVertex<N>; 3],
    shader: &S,
    ctx: &FrameContext,
    band: &mut Band<'_>,
    stats: &mut FrameStats,
) {
    let (hw, hh) = (ctx.width as f32 * 0.5, ctx.height as f32 * 0.5);
    match clip_triangle(t) {
        Clipped::Inside => {
            let s = t.map(|v| to_screen::<N, PERSP>(&v, hw, hh));
            raster::<N, PERSP, S>(&s, shader, band, stats);
        }
        Clipped::Outside => stats.triangles_outside += 1,
        Clipped::Cut(poly) => {
            stats.triangles_clipped += 1;
            let v = poly.vertices();
            let s0 = to_screen::<N, PERSP>(&v[0], hw, hh);
            for k in 1..v.len() - 1 {
                let s = [
                    s0,
                    to_screen::<N, PERSP>(&v[k], hw, hh),
                    to_screen::<N, PERSP>(&v[k + 1], hw, hh),
                ];
                raster::<N, PERSP, S>(&s, shader, band, stats);
            }
        }
    }
}

#[inline(always)]
fn raster<const N: usize, const PERSP: bool, S: PixelShader<N>>(
    s: &[ScreenVertex<N>; 3],
    shader: &S,
    band: &mut Band<'_>,
    stats: &mut FrameStats,
) {
    let scissor = band.scissor;
    let width = scissor.width;
    let mut written = 0u64;
    let (color, depth) = (&mut *band.color, &mut *band.depth);
    let ok = scan_triangle(s, scissor, |setup, j, i0, i1| {
        let row = (j - scissor.row0) * width;
        written += u64::from(shade_span::<N, PERSP, S>(
            setup,
            j,
            i0,
            &mut color[row + i0..row + i1],
            &mut depth[row + i0..row + i1],
            shader,
        ));
    });
    if !ok {
        stats.triangles_degenerate_screen += 1;
    }
    stats.pixels_written += written;
}
