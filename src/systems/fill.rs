//! The fill system: every front face of every visible entity through clipping, set-up
//! and the scanline walk into a band of the framebuffer.
//!
//! The shading mode, the projection and the depth test are matched once per *entity*;
//! each combination runs its own monomorphized loop ([`draw_triangle`] with a concrete
//! span writer), so nothing is dispatched per triangle or per pixel.

use super::{FrameContext, FrameStats, Prepared};
use crate::components::{Material, MeshRef, ShadingMode};
use crate::framebuffer::Rect;
use crate::math::unit;
use crate::optics::{pack, LightRig};
use crate::raster::{
    clip_triangle, flat_span, gouraud_span, scan_triangle, shade_span, to_screen, ClipVertex, Clipped,
    GouraudShader, PixelShader, Scissor, ScreenVertex, Setup,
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
    /// The pixels written so far (grown per span).
    pub touched: Rect,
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
        let m = &mesh.0;
        match (mode, ctx.perspective, ctx.depth_test) {
            (ShadingMode::Flat, false, true) => fill_flat::<false, true>(m, prep, ctx, band, stats),
            (ShadingMode::Flat, false, false) => fill_flat::<false, false>(m, prep, ctx, band, stats),
            (ShadingMode::Flat, true, true) => fill_flat::<true, true>(m, prep, ctx, band, stats),
            (ShadingMode::Flat, true, false) => fill_flat::<true, false>(m, prep, ctx, band, stats),
            (ShadingMode::Gouraud, false, true) => fill_gouraud::<false, true>(m, prep, ctx, band, stats),
            (ShadingMode::Gouraud, false, false) => fill_gouraud::<false, false>(m, prep, ctx, band, stats),
            (ShadingMode::Gouraud, true, true) => fill_gouraud::<true, true>(m, prep, ctx, band, stats),
            (ShadingMode::Gouraud, true, false) => fill_gouraud::<true, false>(m, prep, ctx, band, stats),
            (ShadingMode::Phong, false, true) => {
                fill_phong::<false, true>(m, prep, ctx, material, band, stats)
            }
            (ShadingMode::Phong, false, false) => {
                fill_phong::<false, false>(m, prep, ctx, material, band, stats)
            }
            (ShadingMode::Phong, true, true) => fill_phong::<true, true>(m, prep, ctx, material, band, stats),
            (ShadingMode::Phong, true, false) => {
                fill_phong::<true, false>(m, prep, ctx, material, band, stats)
            }
        }
    }
}

/// Whether triangle `t` (clip space) can touch rows `row0..row1`: a cheap reject before
/// clipping and set-up, for bands that do not hold the triangle. Conservative: it only
/// rejects when all three vertices are in front of the eye and beyond the band.
#[inline(always)]
fn misses_band<const N: usize>(t: &[ClipVertex<N>; 3], ctx: &FrameContext, scissor: Scissor) -> bool {
    if scissor.row0 == 0 && scissor.row1 as u32 >= ctx.height {
        return false;
    }
    let hh = ctx.height as f32 * 0.5;
    let mut lo = f32::INFINITY;
    let mut hi = f32::NEG_INFINITY;
    for v in t {
        if !(v.pos.w > 0.0) {
            return false;
        }
        let y = (1.0 - v.pos.y / v.pos.w) * hh;
        lo = lo.min(y);
        hi = hi.max(y);
    }
    // Rows whose centres lie in [lo, hi) are the only candidates.
    hi < scissor.row0 as f32 || lo > scissor.row1 as f32
}

fn fill_flat<const PERSP: bool, const DEPTH: bool>(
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
        if misses_band(&t, ctx, band.scissor) {
            continue;
        }
        draw_triangle::<0, PERSP, _>(&t, ctx, band, stats, |setup, j, i0, c, d| {
            flat_span::<DEPTH>(setup, j, i0, c, d, color)
        });
    }
}

fn fill_gouraud<const PERSP: bool, const DEPTH: bool>(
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
        if misses_band(&t, ctx, band.scissor) {
            continue;
        }
        let shader = GouraudShader::new([t[0].attrs, t[1].attrs, t[2].attrs]);
        draw_triangle::<3, PERSP, _>(&t, ctx, band, stats, |setup, j, i0, c, d| {
            gouraud_span::<PERSP, DEPTH>(setup, j, i0, c, d, &shader)
        });
    }
}

fn fill_phong<const PERSP: bool, const DEPTH: bool>(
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
        if misses_band(&t, ctx, band.scissor) {
            continue;
        }
        draw_triangle::<6, PERSP, _>(&t, ctx, band, stats, |setup, j, i0, c, d| {
            shade_span::<6, PERSP, DEPTH, _>(setup, j, i0, c, d, &shader)
        });
    }
}

/// Clips one triangle, projects what is left and fills it (a cut polygon as a fan),
/// calling `span(setup, row, first_column, color, depth)` for each row span with that
/// span's slices (`depth` is empty when the frame has no depth test).
#[inline(always)]
pub fn draw_triangle<const N: usize, const PERSP: bool, F>(
    t: &[ClipVertex<N>; 3],
    ctx: &FrameContext,
    band: &mut Band<'_>,
    stats: &mut FrameStats,
    mut span: F,
) where
    F: FnMut(&Setup<N>, usize, usize, &mut [u32], &mut [f32]) -> u32,
{
    let (hw, hh) = (ctx.width as f32 * 0.5, ctx.height as f32 * 0.5);
    match clip_triangle(t) {
        Clipped::Inside => {
            let s = t.map(|v| to_screen::<N, PERSP>(&v, hw, hh));
            raster(&s, band, stats, &mut span);
        }
        // Counted once per frame by the clipping system, not here in every band.
        Clipped::Outside => {}
        Clipped::Cut(poly) => {
            let v = poly.vertices();
            let s0 = to_screen::<N, PERSP>(&v[0], hw, hh);
            for k in 1..v.len() - 1 {
                let s = [
                    s0,
                    to_screen::<N, PERSP>(&v[k], hw, hh),
                    to_screen::<N, PERSP>(&v[k + 1], hw, hh),
                ];
                raster(&s, band, stats, &mut span);
            }
        }
    }
}

#[inline(always)]
fn raster<const N: usize, F>(
    s: &[ScreenVertex<N>; 3],
    band: &mut Band<'_>,
    stats: &mut FrameStats,
    span: &mut F,
) where
    F: FnMut(&Setup<N>, usize, usize, &mut [u32], &mut [f32]) -> u32,
{
    let scissor = band.scissor;
    let width = scissor.width;
    let mut written = 0u64;
    let (color, depth, touched) = (&mut *band.color, &mut *band.depth, &mut band.touched);
    let has_depth = !depth.is_empty();
    scan_triangle(s, scissor, |setup, j, i0, i1| {
        let row = (j - scissor.row0) * width;
        let d: &mut [f32] = if has_depth {
            &mut depth[row + i0..row + i1]
        } else {
            &mut []
        };
        written += u64::from(span(setup, j, i0, &mut color[row + i0..row + i1], d));
        touched.add_span(j, i0, i1);
    });
    stats.pixels_written += written;
}
