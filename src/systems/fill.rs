//! The fill system: every front face of every visible entity through clipping, set-up
//! and the scanline walk into a band of the framebuffer.
//!
//! The shading mode, the projection and the depth test are matched once per *entity*;
//! each combination runs its own monomorphized loop ([`draw_triangle`] with a concrete
//! span writer), so nothing is dispatched per triangle or per pixel.

use super::{FrameContext, FrameStats, RenderCache, CUT};
use crate::components::{Material, MeshRef, ShadingMode};
use crate::framebuffer::Rect;
use crate::math::unit;
use crate::optics::{pack, LightRig};
use crate::raster::masked::{self, RowChunks, WIDE};
use crate::raster::span::Chunk;
use crate::raster::{
    begin_triangle, clip_triangle, flat_span, gouraud_span, shade_span, to_screen, ClipVertex, Clipped,
    GouraudChunk, GouraudShader, PixelShader, Scan, Scissor, ScreenVertex, Setup, Solid,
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
/// evaluated with every light. Attributes: normal (3), then the view-space position (3)
/// when shading depends on it (`N = 6`; with `N = 3` the position is not interpolated).
#[derive(Debug, Clone, Copy)]
pub struct PhongShader<'a> {
    /// The surface.
    pub material: &'a Material,
    /// The lights.
    pub rig: &'a LightRig,
}

impl<const N: usize> PixelShader<N> for PhongShader<'_> {
    #[inline(always)]
    fn shade(&self, a: &[f32; N]) -> u32 {
        let n = unit(Vec3::new(a[0], a[1], a[2]));
        let p = if N >= 6 {
            Vec3::new(a[3], a[4], a[5])
        } else {
            Vec3::ZERO
        };
        pack(self.rig.shade(self.material, n, p))
    }
}

/// `clamp(x, 0, 1)^n`, the specular power, chosen once per entity.
pub trait Power: Copy {
    /// The power of `x` clamped to `[0, 1]` (NaN counts as 0).
    fn pow(self, x: f32) -> f32;

    /// [`Power::pow`] of each lane, in place.
    #[inline(always)]
    fn pow_lanes(self, x: &mut [f32; LANES]) {
        for v in x.iter_mut() {
            *v = self.pow(*v);
        }
    }
}

/// How many pixels the Phong span shades together (a width the compiler turns into
/// SIMD registers).
pub const LANES: usize = 4;

/// An integer exponent by repeated squaring: `⌈log₂ n⌉` multiplications instead of a
/// `powf` call, within a few ulp of it.
#[derive(Debug, Clone, Copy)]
pub struct IntPower(pub u32);

impl Power for IntPower {
    /// The exponent's bits drive the loop, the same for every lane, so each step is one
    /// multiply across all lanes.
    #[inline(always)]
    fn pow_lanes(self, x: &mut [f32; LANES]) {
        let mut base = x.map(|v| crate::raster::span::clamp(v, 0.0, 1.0));
        let mut r = [1.0f32; LANES];
        let mut e = self.0;
        while e > 0 {
            if e & 1 == 1 {
                for (r, b) in r.iter_mut().zip(&base) {
                    *r *= *b;
                }
            }
            for b in base.iter_mut() {
                *b *= *b;
            }
            e >>= 1;
        }
        *x = r;
    }

    #[inline(always)]
    fn pow(self, x: f32) -> f32 {
        let mut base = crate::raster::span::clamp(x, 0.0, 1.0);
        let mut e = self.0;
        let mut r = 1.0f32;
        while e > 0 {
            if e & 1 == 1 {
                r *= base;
            }
            base *= base;
            e >>= 1;
        }
        r
    }
}

/// No specular term at all (`k_s = 0`): the power is never computed.
#[derive(Debug, Clone, Copy)]
pub struct NoSpecular;

impl Power for NoSpecular {
    #[inline(always)]
    fn pow(self, _: f32) -> f32 {
        0.0
    }
}

/// Any real exponent, through `powf`.
#[derive(Debug, Clone, Copy)]
pub struct RealPower(pub f32);

impl Power for RealPower {
    #[inline(always)]
    fn pow(self, x: f32) -> f32 {
        crate::optics::spec_power(x, self.0)
    }
}

/// Per-pixel Phong for the common case: one directional light and a viewer at
/// infinity (`V = +Z` in view space), so `R·V = 2(N·L)N_z − L_z` and every product of
/// colours is folded per frame:
/// `C = C_s·k_a·A + [N·L > 0]·(C_s·k_d·E·(N·L) + C_spec·k_s·E·clamp(R·V)^n)`.
#[derive(Debug, Clone, Copy)]
pub struct PhongOneLight<P: Power> {
    l: Vec3,
    base: Vec3,
    diffuse: Vec3,
    specular: Vec3,
    power: P,
}

impl<P: Power> PhongOneLight<P> {
    /// The folded constants for `material` under the rig's single directional light.
    pub fn new(material: &Material, rig: &LightRig, power: P) -> Self {
        let light = rig.directional[0];
        PhongOneLight {
            l: light.to_light,
            base: material.color * material.ka * rig.ambient,
            diffuse: material.color * material.kd * light.radiance,
            specular: material.specular * material.ks * light.radiance,
            power,
        }
    }
}

impl<P: Power> PhongOneLight<P> {
    /// The unclamped colour at unit normal `n` (a Gouraud vertex colour): the model of
    /// [`LightRig::shade`] with the folded constants, `N·L` capped at 1 and
    /// `R·V = 2(N·L)N_z − L_z`.
    #[inline(always)]
    pub fn color(&self, n: Vec3) -> Vec3 {
        let nl = n.dot(self.l);
        if !(nl > 0.0) {
            return self.base;
        }
        let l = if nl < 1.0 { nl } else { 1.0 };
        let rv = 2.0 * l * n.z - self.l.z;
        self.base + self.diffuse * l + self.specular * self.power.pow(rv)
    }

    /// Shades and writes pixels `i0..i1` of row `j` (orthographic; `color` and `depth`
    /// are the whole row), [`LANES`] at a time and branch-free, so the lane loops become
    /// SIMD; with `DEPTH` each pixel is also depth-tested (by selection). Returns the
    /// pixels written.
    #[inline(always)]
    pub fn span<const DEPTH: bool>(
        &self,
        setup: &Setup<3>,
        j: usize,
        span: [usize; 2],
        color: &mut [u32],
        depth: &mut [f32],
    ) -> u32 {
        use crate::raster::span::{depth_span, write_span};
        let row = PhongRow {
            shader: *self,
            ar: setup.row_attrs(j),
            d: setup.dadx,
            x0: setup.x0,
        };
        if !DEPTH {
            write_span::<LANES, _>(color, span, &row);
            return (span[1] - span[0]) as u32;
        }
        let zr = setup.row_plane(setup.z, j);
        depth_span(color, depth, span, &row, [zr, setup.z[1], setup.x0])
    }
}

/// One row of a [`PhongOneLight`] span: the normal `ar + d·(i + ½ − x0)` at pixel `i`.
#[derive(Debug, Clone, Copy)]
pub struct PhongRow<P: Power> {
    shader: PhongOneLight<P>,
    ar: [f32; 3],
    d: [f32; 3],
    x0: f32,
}

impl<P: Power> Chunk<LANES> for PhongRow<P> {
    /// The model at [`LANES`] pixels at once, as plain arrays of scalars (structure of
    /// arrays), so each loop below is one SIMD loop.
    #[inline(always)]
    fn colors(&self, p: usize) -> [u32; LANES] {
        use crate::raster::span::{clamp, to_byte};
        let s = &self.shader;
        let (ar, d) = (self.ar, self.d);
        let [lx, ly, lz] = s.l.to_array();
        let (base, dif, spe) = (s.base.to_array(), s.diffuse.to_array(), s.specular.to_array());
        let xs = crate::raster::span::pixel_offsets::<LANES>(p, self.x0);
        let mut nl = [0.0f32; LANES];
        let mut rv = [0.0f32; LANES];
        for k in 0..LANES {
            let x = xs[k];
            let (nx, ny, nz) = (ar[0] + d[0] * x, ar[1] + d[1] * x, ar[2] + d[2] * x);
            let len2 = nx * nx + ny * ny + nz * nz;
            let inv = if len2 > 0.0 { 1.0 / len2.sqrt() } else { 0.0 };
            let l = (nx * lx + ny * ly + nz * lz) * inv;
            let l = if l < 1.0 { l } else { 1.0 };
            nl[k] = l;
            rv[k] = 2.0 * l * (nz * inv) - lz;
        }
        s.power.pow_lanes(&mut rv);
        // A plain loop: `array::from_fn` with this body is not always inlined.
        let mut out = [0u32; LANES];
        for k in 0..LANES {
            let lit = nl[k] > 0.0;
            let dn = if lit { nl[k] } else { 0.0 };
            let sp = if lit { rv[k] } else { 0.0 };
            let q = |ch: usize| to_byte(clamp(base[ch] + dif[ch] * dn + spe[ch] * sp, 0.0, 1.0) * 255.0);
            out[k] = (q(0) << 16) | (q(1) << 8) | q(2);
        }
        out
    }
}

/// Fills every visible entity into `band`.
pub fn run(world: &World, ctx: &FrameContext, band: &mut Band<'_>, stats: &mut FrameStats) {
    let mut query = world.query::<(&MeshRef, Option<&ShadingMode>, Option<&Material>, &RenderCache)>();
    for (mesh, mode, material, prep) in query.iter() {
        if !prep.visible {
            continue;
        }
        let (mode, material) = (
            mode.copied().unwrap_or_default(),
            &material.copied().unwrap_or_default(),
        );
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

/// Whether a face whose rows are `rows` (see [`RenderCache::face_rows`]) misses the band:
/// a test on a compact array, before any of the face's vertices are read.
#[inline(always)]
fn outside_band(rows: &[u32; 2], scissor: Scissor) -> bool {
    rows[1] as usize <= scissor.row0 || rows[0] as usize >= scissor.row1
}

/// The front faces of `prep` that may touch the band: `(entry, vertex indices, cut)`,
/// where `entry` indexes [`RenderCache::faces`] (and the arrays parallel to it).
#[inline(always)]
fn faces_in_band<'a>(
    mesh: &'a crate::mesh::Mesh,
    prep: &'a RenderCache,
    scissor: Scissor,
) -> impl Iterator<Item = (usize, [u32; 3], bool)> + 'a {
    let tris = mesh.triangles();
    prep.faces
        .iter()
        .zip(&prep.face_rows)
        .enumerate()
        .filter(move |(_, (_, rows))| !outside_band(rows, scissor))
        .map(move |(k, (&f, _))| (k, tris[(f & !CUT) as usize], f & CUT != 0))
}

fn fill_flat<const PERSP: bool, const DEPTH: bool>(
    mesh: &crate::mesh::Mesh,
    prep: &RenderCache,
    ctx: &FrameContext,
    band: &mut Band<'_>,
    stats: &mut FrameStats,
) {
    let masked = masked_rows(ctx);
    for (k, tri, cut) in faces_in_band(mesh, prep, band.scissor) {
        let color = prep.face_color[k];
        if masked {
            draw_triangle::<0, PERSP, _>(prep, tri, [[]; 3], cut, ctx, band, stats, |s, band, stats| {
                raster_masked::<0, WIDE, DEPTH, _>(s, band, stats, &FlatRows(color))
            });
        } else {
            draw_triangle::<0, PERSP, _>(
                prep,
                tri,
                [[]; 3],
                cut,
                ctx,
                band,
                stats,
                by_spans(|setup, j, span, c, d| flat_span::<DEPTH>(setup, j, span, c, d, color)),
            );
        }
    }
}

fn fill_gouraud<const PERSP: bool, const DEPTH: bool>(
    mesh: &crate::mesh::Mesh,
    prep: &RenderCache,
    ctx: &FrameContext,
    band: &mut Band<'_>,
    stats: &mut FrameStats,
) {
    let masked = masked_rows(ctx);
    for (_, tri, cut) in faces_in_band(mesh, prep, band.scissor) {
        // Colours in 8-bit steps, scaled at the vertices rather than per span or pixel.
        let colors = tri.map(|v| prep.vertex_color[v as usize].map(|c| c * 255.0));
        let shader = GouraudShader::new(colors);
        if masked {
            let rows = GouraudRows::<PERSP>(shader);
            draw_triangle::<3, PERSP, _>(prep, tri, colors, cut, ctx, band, stats, |s, band, stats| {
                raster_masked::<3, WIDE, DEPTH, _>(s, band, stats, &rows)
            });
        } else {
            draw_triangle::<3, PERSP, _>(
                prep,
                tri,
                colors,
                cut,
                ctx,
                band,
                stats,
                by_spans(|setup, j, span, c, d| gouraud_span::<PERSP, DEPTH>(setup, j, span, c, d, &shader)),
            );
        }
    }
}

fn fill_phong<const PERSP: bool, const DEPTH: bool>(
    mesh: &crate::mesh::Mesh,
    prep: &RenderCache,
    ctx: &FrameContext,
    material: &Material,
    band: &mut Band<'_>,
    stats: &mut FrameStats,
) {
    let rig = &ctx.rig;
    let one_light = !PERSP && rig.eye.is_none() && rig.point.is_empty() && rig.directional.len() == 1;
    let n = material.shininess;
    if one_light && material.ks == 0.0 {
        let shader = PhongOneLight::new(material, rig, NoSpecular);
        fill_phong_one_light::<DEPTH, _>(mesh, prep, ctx, &shader, band, stats);
    } else if one_light && n.fract() == 0.0 && (0.0..=1024.0).contains(&n) {
        let shader = PhongOneLight::new(material, rig, IntPower(n as u32));
        fill_phong_one_light::<DEPTH, _>(mesh, prep, ctx, &shader, band, stats);
    } else if one_light {
        let shader = PhongOneLight::new(material, rig, RealPower(n));
        fill_phong_one_light::<DEPTH, _>(mesh, prep, ctx, &shader, band, stats);
    } else if ctx.needs_position() {
        let shader = PhongShader { material, rig };
        fill_phong_with::<6, PERSP, DEPTH, _>(mesh, prep, ctx, &shader, band, stats);
    } else {
        let shader = PhongShader { material, rig };
        fill_phong_with::<3, PERSP, DEPTH, _>(mesh, prep, ctx, &shader, band, stats);
    }
}

fn fill_phong_one_light<const DEPTH: bool, P: Power>(
    mesh: &crate::mesh::Mesh,
    prep: &RenderCache,
    ctx: &FrameContext,
    shader: &PhongOneLight<P>,
    band: &mut Band<'_>,
    stats: &mut FrameStats,
) {
    let masked = masked_rows(ctx);
    for (_, tri, cut) in faces_in_band(mesh, prep, band.scissor) {
        let normals = tri.map(|v| prep.normal_view[v as usize].to_array());
        if masked {
            draw_triangle::<3, false, _>(prep, tri, normals, cut, ctx, band, stats, |s, band, stats| {
                raster_masked::<3, LANES, DEPTH, _>(s, band, stats, shader)
            });
        } else {
            draw_triangle::<3, false, _>(
                prep,
                tri,
                normals,
                cut,
                ctx,
                band,
                stats,
                by_spans(|setup, j, span, c, d| shader.span::<DEPTH>(setup, j, span, c, d)),
            );
        }
    }
}

/// Rows of per-pixel Phong under one light, for the masked writers, in chunks of
/// [`LANES`] (a pixel costs enough that wider chunks lose on short spans).
impl<P: Power> RowChunks<3, LANES> for PhongOneLight<P> {
    type Row = PhongRow<P>;
    #[inline(always)]
    fn row(&self, setup: &Setup<3>, j: usize) -> PhongRow<P> {
        PhongRow {
            shader: *self,
            ar: setup.row_attrs(j),
            d: setup.dadx,
            x0: setup.x0,
        }
    }
}

fn fill_phong_with<const N: usize, const PERSP: bool, const DEPTH: bool, S: PixelShader<N>>(
    mesh: &crate::mesh::Mesh,
    prep: &RenderCache,
    ctx: &FrameContext,
    shader: &S,
    band: &mut Band<'_>,
    stats: &mut FrameStats,
) {
    for (_, tri, cut) in faces_in_band(mesh, prep, band.scissor) {
        let attrs = tri.map(|v| {
            let v = v as usize;
            let mut attrs = [0.0; N];
            attrs[..3].copy_from_slice(&prep.normal_view[v].to_array());
            if N >= 6 {
                attrs[3..6].copy_from_slice(&prep.pos_view[v].to_array());
            }
            attrs
        });
        draw_triangle::<N, PERSP, _>(
            prep,
            tri,
            attrs,
            cut,
            ctx,
            band,
            stats,
            by_spans(|setup, j, span, c, d| shade_span::<N, PERSP, DEPTH, _>(setup, j, span, c, d, shader)),
        );
    }
}

/// Projects triangle `tri` of `prep` (with `attrs` at its corners) and fills it, calling
/// `span(setup, row, [first, end], color, depth)` for each row span, with that row's
/// slices (`depth` is empty when the frame has no depth test). A triangle inside the
/// view volume takes its corners from [`RenderCache::screen`]; one flagged `cut` is
/// clipped first and what is left is filled as a fan.
#[allow(clippy::too_many_arguments)]
#[inline(always)]
pub fn draw_triangle<const N: usize, const PERSP: bool, F>(
    prep: &RenderCache,
    tri: [u32; 3],
    attrs: [[f32; N]; 3],
    cut: bool,
    ctx: &FrameContext,
    band: &mut Band<'_>,
    stats: &mut FrameStats,
    mut fill: F,
) where
    F: FnMut(&[ScreenVertex<N>; 3], &mut Band<'_>, &mut FrameStats),
{
    let (hw, hh) = ctx.half_size();
    let t = |k: usize| ClipVertex {
        pos: prep.clip[tri[k] as usize],
        attrs: attrs[k],
    };
    let inside = |k: usize| {
        let [x, y, z, inv_w] = prep.screen[tri[k] as usize];
        let mut a = attrs[k];
        if PERSP {
            for v in &mut a {
                *v *= inv_w;
            }
        }
        ScreenVertex {
            x,
            y,
            z,
            inv_w,
            attrs: a,
        }
    };
    if !cut {
        fill(&[inside(0), inside(1), inside(2)], band, stats);
        return;
    }
    let t = [t(0), t(1), t(2)];
    match clip_triangle(&t) {
        // A vertex was flagged outside a plane, so `screen` does not hold it.
        Clipped::Inside => {
            let s = t.map(|v| to_screen::<N, PERSP>(&v, hw, hh));
            fill(&s, band, stats);
        }
        // Counted once per frame by the view-volume system, not here in every band.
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
                fill(&s, band, stats);
            }
        }
    }
}

/// Whether this frame's fill writes rows with masked stores: allowed by the context and
/// supported by the CPU.
#[inline]
fn masked_rows(ctx: &FrameContext) -> bool {
    ctx.masked_rows && masked::available()
}

/// One colour for every row (flat shading), for the masked writers.
#[derive(Debug, Clone, Copy)]
struct FlatRows(u32);

impl RowChunks<0, WIDE> for FlatRows {
    type Row = Solid;
    #[inline(always)]
    fn row(&self, _: &Setup<0>, _: usize) -> Solid {
        Solid(self.0)
    }
}

/// Gouraud rows within a triangle's colour bounds, for the masked writers.
#[derive(Debug, Clone, Copy)]
struct GouraudRows<const PERSP: bool>(GouraudShader);

impl<const PERSP: bool> RowChunks<3, WIDE> for GouraudRows<PERSP> {
    type Row = GouraudChunk<PERSP>;
    #[inline(always)]
    fn row(&self, setup: &Setup<3>, j: usize) -> Self::Row {
        GouraudChunk::new(setup, j, &self.0)
    }
}

/// The per-triangle fill of [`draw_triangle`] that runs the span writer `span` over
/// each row span ([`raster`]).
#[inline(always)]
fn by_spans<const N: usize, F>(
    mut span: F,
) -> impl FnMut(&[ScreenVertex<N>; 3], &mut Band<'_>, &mut FrameStats)
where
    F: FnMut(&Setup<N>, usize, [usize; 2], &mut [u32], &mut [f32]) -> u32,
{
    move |s, band, stats| raster(s, band, stats, &mut span)
}

/// Sets up one screen triangle and writes its rows with the masked writers
/// ([`masked::fill_triangle`], depth-tested with `DEPTH`); only called where
/// [`masked_rows`] holds.
#[inline(always)]
fn raster_masked<const N: usize, const W: usize, const DEPTH: bool, R: RowChunks<N, W>>(
    s: &[ScreenVertex<N>; 3],
    band: &mut Band<'_>,
    stats: &mut FrameStats,
    rows: &R,
) {
    #[cfg(target_arch = "x86_64")]
    {
        // SAFETY: `masked_rows` checked that the CPU has AVX2.
        let w =
            unsafe { masked::fill_triangle::<N, W, DEPTH, R>(s, band.color, band.depth, band.scissor, rows) }
                .expect("a band's colour rows cover its scissor");
        stats.pixels_written += w.pixels;
        let [x0, x1, y0, y1] = w.rect;
        if y0 < y1 {
            band.touched = band.touched.union(Rect { x0, y0, x1, y1 });
        }
    }
    #[cfg(not(target_arch = "x86_64"))]
    let _ = (s, band, stats, rows);
}

/// Sets up and walks one screen triangle, calling `span` for each row span. Not
/// inlined into its three call sites in [`draw_triangle`] (a call per triangle is
/// cheap), so that `span`, called once in here, is inlined into the row loop.
#[inline(never)]
fn raster<const N: usize, F>(
    s: &[ScreenVertex<N>; 3],
    band: &mut Band<'_>,
    stats: &mut FrameStats,
    span: &mut F,
) where
    F: FnMut(&Setup<N>, usize, [usize; 2], &mut [u32], &mut [f32]) -> u32,
{
    let scissor = band.scissor;
    let width = scissor.width;
    let mut written = 0u64;
    let (color, depth) = (&mut *band.color, &mut *band.depth);
    let has_depth = !depth.is_empty();
    // The touched rectangle, kept in registers over the rows and merged once.
    let (mut c0, mut c1, mut r0, mut r1) = (usize::MAX, 0, usize::MAX, 0);
    if let Scan::Rows(mut walk) = begin_triangle(s, scissor) {
        // Planes only once there is a span to fill.
        let mut next = walk.next_span();
        if next.is_some() {
            let setup = walk.setup(s);
            while let Some((j, i0, i1)) = next {
                let row = (j - scissor.row0) * width;
                let d: &mut [f32] = if has_depth {
                    &mut depth[row..row + width]
                } else {
                    &mut []
                };
                written += u64::from(span(&setup, j, [i0, i1], &mut color[row..row + width], d));
                (c0, c1, r0, r1) = (c0.min(i0), c1.max(i1), r0.min(j), j + 1);
                next = walk.next_span();
            }
        }
    }
    if r0 < r1 {
        band.touched = band.touched.union(Rect {
            x0: c0,
            y0: r0,
            x1: c1,
            y1: r1,
        });
    }
    stats.pixels_written += written;
}
