//! The fill system: every front face of every visible entity through clipping (the
//! faces the view-volume system flagged, by [`crate::raster::clip_triangle`]), set-up
//! and the scanline walk into a band of the framebuffer. The colours come from the
//! shading system (flat, Gouraud) or, per pixel, from the model of [`crate::optics`]
//! (the one-light rows of [`crate::optics::one_light`], or the general
//! [`PhongShader`] over the whole light rig); this file holds no lighting maths.
//!
//! The shading mode, the projection and the depth test are matched once per *entity*;
//! each combination runs its own monomorphized loop ([`draw_triangle`] with a concrete
//! span writer), so nothing is dispatched per triangle or per pixel. Rows are written
//! by the masked AVX2 writers ([`crate::raster::masked`]) where the CPU has them and
//! the renderer allows them, by the portable span writers of [`crate::raster::span`]
//! otherwise: the same pixels and colours either way (proptests in `raster::masked`).
//! With the masked writers, faces of at most eight rows and fifteen columns (most faces
//! of a fine mesh, and of a model of a few pixels a face at 1080p) wait in a batch and
//! are filled eight at a time ([`crate::raster::tiny`]: Gouraud, flat and per-pixel
//! Phong, whose pixels are then shaded eight at a time too); a batch is written before
//! any other face is drawn, so the faces reach the band in their order and the image
//! is the same. Whether a face fits a batch is the view-volume system's [`TINY`] flag
//! on its entry (that system has its rows and screen x's at hand; `view_volume`'s
//! notes have the figures), so the loop over the faces reads no vertex to decide it.
//!
//! Per-pixel Phong under one light and Gouraud, on CPUs with AVX-512: the faces that do
//! not join a batch are shaded in 16-lane chunks of two rows
//! ([`crate::raster::packed_zmm::fill_paired`]: eight columns of a row and eight of the
//! next in one register, each half stored to its row under its mask). The same pixels
//! as the masked rows (proptests here and in `packed_zmm`). Gouraud, against its 8-lane
//! masked rows (AVX2 registers), on an AMD EPYC (Zen 5) VM, `bench --mode gouraud
//! --size 1920x1080`: the seed 0.875 of the time on two threads and 0.859 on one, in
//! perspective 0.931, the 16x8 sphere 0.763 (7 alternating rounds of 200 frames; the
//! bunny, the teapot, the cow and the 1024x512 sphere, whose faces are batched, within
//! the noise); `perf` on one thread, three alternating runs, put the fill at 8.3 times
//! the samples of the unchanged vertex and face stages against 9.0 before (0.92).
//! Flat faces lost in them (the 16x8 sphere 1.27x the time of the 16-lane masked rows:
//! a flat pixel costs too little for the lanes a row pair leaves empty), so they stay
//! in the masked rows. History of the Phong faces, the same machine, `bench --size
//! 1920x1080 --threads 2 --mode phong`, alternating rounds, medians of the per-round
//! ratios:
//! - faces narrower than 24 pixels in 16-lane packed chunks
//!   ([`crate::raster::packed_zmm::fill_triangle`]: the pixels of several rows
//!   compressed into one register, its colours scattered), wider ones in the masked
//!   rows, against the masked rows (9 rounds): the seed 0.877, the teapot 0.936, the
//!   bunny 0.901, the seed at 640x480 on one thread 0.877. With every face packed (no
//!   width test) the teapot had taken 1.06x the time (7 rounds).
//! - every face in chunks of two rows, against that (7 rounds, 200 frames): the seed
//!   0.815, the bunny 0.925, the teapot 0.881, the 16x8 sphere (faces of hundreds of
//!   pixels a row) 0.927, the seed on one thread 0.904, the bunny at 640x480 1.013.
//!   With the narrow faces alone in them: 0.828, 0.992, 0.916, 0.974, 0.899 and 0.958.
//!   The Phong pixel is cheap enough that the packing's compressions, rotations and
//!   scatter cost more than the lanes a row pair leaves empty; the textured pixels,
//!   whose lookups cost more, stay packed (textured Gouraud took 1.072x the time in
//!   chunks of two rows, 9 rounds).

use super::fill_samples::{self, ShaderRows};
use super::{FrameContext, FrameStats, RenderCache, CUT, FACE_INDEX, TINY};
use crate::components::{Material, MeshRef, ShadingMode};
use crate::framebuffer::{PendingClear, Rect};
use crate::optics::one_light::{self, with_one_light, PhongOneLight, LANES};
use crate::optics::per_pixel::PhongShader;
use crate::optics::power::Power;
use crate::optics::rig_lanes::{with_rig_lanes, RigLanes, RigRows};
use crate::raster::masked::{self, RowChunks, WIDE, WIDE_512};
use crate::raster::multisample::Multisample;
use crate::raster::span::{depth_span, write_span, Chunk};
use crate::raster::tiny;
use crate::raster::{
    begin_triangle, clip_triangle, flat_span, gouraud_span, shade_span, to_screen, ClipVertex, Clipped,
    GouraudChunk, GouraudShader, PixelShader, Scan, Scissor, ScreenVertex, Setup, Solid,
};
use hecs::World;

/// The rows of the framebuffer that one fill may write: `color` and `depth` hold rows
/// `scissor.row0..scissor.row1`, `scissor.width` pixels each.
#[derive(Debug)]
pub struct Band<'a> {
    /// Colour rows.
    pub color: &'a mut [u32],
    /// Depth rows, or none: the fill depth-tests exactly when the band has them. The
    /// renderer gives them only when the frame needs the test (not when one convex mesh
    /// is drawn, see [`FrameStats::depth_test`]), a decision that comes after the
    /// transform system and so is not in the [`FrameContext`].
    pub depth: &'a mut [f32],
    /// Which rows (and the width).
    pub scissor: Scissor,
    /// The pixels written so far (grown per span).
    pub touched: Rect,
    /// The multisampled storage, with more than one sample per pixel
    /// ([`crate::Samples`]); `None` fills one sample per pixel, as before.
    pub aa: Option<Multisample<'a>>,
    /// The clear the band still owes, done row by row as the faces reach the rows
    /// ([`Band::clear_to`]); `None` when the band was cleared before the fill (or needs
    /// no clear).
    pub clear: Option<LazyClear>,
}

/// The part of a frame's clear ([`PendingClear`]) that a band has not done yet: its rows
/// from `next` on. The fill clears the rows a face reaches just before it draws the
/// face ([`Band::clear_to`], a compare per face), and the rest at its end
/// ([`Band::finish_clear`]). A mesh's faces come in an order that moves down the image
/// a little at a time (the sphere's stacks, a scanned model's strips), so the lines a
/// clear writes are drawn over while they are still in the core's cache, where a clear
/// of the whole band first had left the first rows' lines to the shared cache or to
/// memory by the time the fill came back to them. Every row is cleared before any face
/// draws in it, and every row of the band by the end, so the image is the same.
/// Measured (AMD Zen 3 VM, `bench --size 1920x1080`, alternating rounds, per-round
/// ratios against the clear of the whole band first): the seed on one thread 0.885 in
/// Gouraud and 0.918 in Phong (9 rounds), on two 0.986 and 0.937 (9 and 7); the
/// bunny on two threads 1.019, 1.038, 1.041 and 0.952 (9, 7, 11 and 9 rounds: no
/// change beyond the noise either way; its faces reach the bottom rows early, so it clears
/// much as before), on one 0.997 (11), with 0.7 % more instructions (callgrind: the
/// compare per face and the clear in more, smaller steps).
#[derive(Debug, Clone, Copy)]
pub struct LazyClear {
    /// What the frame clears.
    pub pending: PendingClear,
    /// The first row (of the framebuffer) not cleared yet.
    pub next: usize,
}

impl Band<'_> {
    /// Clears the band's rows that [`Band::clear`] still owes below `end` (a face's end
    /// row, exclusive): to be called before a face whose rows end at `end` is drawn.
    #[inline(always)]
    pub fn clear_to(&mut self, end: u32) {
        if let Some(c) = &self.clear {
            if end as usize > c.next {
                self.clear_rows(end as usize);
            }
        }
    }

    /// Clears every row [`Band::clear`] still owes; the fill's last step.
    pub fn finish_clear(&mut self) {
        self.clear_rows(self.scissor.row1);
        self.clear = None;
    }

    #[inline(never)]
    fn clear_rows(&mut self, end: usize) {
        let Some(c) = &mut self.clear else {
            return;
        };
        let Scissor { width, row0, row1 } = self.scissor;
        let (start, end) = (c.next.max(row0), end.min(row1));
        if start >= end {
            return;
        }
        let span = (start - row0) * width..(end - row0) * width;
        let depth = if self.depth.is_empty() {
            &mut [][..]
        } else {
            &mut self.depth[span.clone()]
        };
        c.pending.apply(&mut self.color[span], depth, width, start, end);
        c.next = end;
    }
}

/// Fills every visible entity into `band`.
pub fn run(world: &World, ctx: &FrameContext, band: &mut Band<'_>, stats: &mut FrameStats) {
    let mut query = world.query::<(
        &MeshRef,
        Option<&ShadingMode>,
        Option<&Material>,
        Option<&crate::texture::Texture>,
        &RenderCache,
    )>();
    for (mesh, mode, material, texture, prep) in query.iter() {
        if !prep.visible {
            continue;
        }
        let (mode, material) = &super::surface(mode, material);
        let m = &mesh.0;
        if let Some(texture) = super::fill_textured::textured(m, texture) {
            super::fill_textured::run_entity(m, prep, ctx, *mode, material, texture, band, stats);
            continue;
        }
        match (mode, ctx.perspective, !band.depth.is_empty()) {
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

/// Whether a face whose rows are `rows` (see `RenderCache::face_rows`) misses the band:
/// a test on a compact array, before any of the face's vertices are read.
#[inline(always)]
fn outside_band(rows: &[u32; 2], scissor: Scissor) -> bool {
    rows[1] as usize <= scissor.row0 || rows[0] as usize >= scissor.row1
}

/// The front faces of `prep` that may touch the band: `(entry, vertex indices, face
/// flags, end row)`, where `entry` indexes `RenderCache::faces` (and the arrays
/// parallel to it), the flags are the entry's [`CUT`] and [`TINY`] bits and the end row
/// is the face's last row + 1 (for [`Band::clear_to`]).
#[inline(always)]
pub(super) fn faces_in_band<'a>(
    mesh: &'a crate::mesh::Mesh,
    prep: &'a RenderCache,
    scissor: Scissor,
) -> impl Iterator<Item = (usize, [u32; 3], Flags, u32)> + 'a {
    let tris = mesh.triangles();
    prep.faces
        .iter()
        .zip(&prep.face_rows)
        .enumerate()
        .filter(move |(_, (_, rows))| !outside_band(rows, scissor))
        .map(move |(k, (&f, rows))| (k, tris[(f & FACE_INDEX) as usize], Flags(f), rows[1]))
}

/// The flags of an entry of `RenderCache::faces` ([`faces_in_band`]).
#[derive(Clone, Copy)]
pub(super) struct Flags(u32);

impl Flags {
    /// [`CUT`]: the face must be clipped.
    #[inline(always)]
    pub(super) fn cut(self) -> bool {
        self.0 & CUT != 0
    }

    /// [`TINY`]: the face may wait in a batch of tiny triangles ([`tiny::fits`]).
    #[inline(always)]
    pub(super) fn tiny(self) -> bool {
        self.0 & TINY != 0
    }
}

fn fill_flat<const PERSP: bool, const DEPTH: bool>(
    mesh: &crate::mesh::Mesh,
    prep: &RenderCache,
    ctx: &FrameContext,
    band: &mut Band<'_>,
    stats: &mut FrameStats,
) {
    let masked = masked_rows(ctx);
    // Tiny triangles eight at a time, as in `fill_gouraud`.
    let batched = masked && band.aa.is_none();
    let mut batch = tiny::Batch::default();
    for (k, tri, flags, end) in faces_in_band(mesh, prep, band.scissor) {
        let cut = flags.cut();
        band.clear_to(end);
        if band.aa.is_some() && fill_samples::passes_over(band, prep, tri, cut) {
            continue;
        }
        let color = prep.face_color[k];
        if batched && flags.tiny() {
            if batch.push_flat(tri, color) {
                flush_flat::<PERSP, DEPTH>(&mut batch, prep, ctx, band, stats);
            }
            continue;
        }
        if !batch.is_empty() {
            flush_flat::<PERSP, DEPTH>(&mut batch, prep, ctx, band, stats);
        }
        if band.aa.is_some() {
            draw_triangle::<0, PERSP, _>(prep, tri, [[]; 3], cut, ctx, band, stats, |s, band, stats| {
                fill_samples::fill::<0, WIDE, _>(s, band, stats, &FlatRows(color))
            });
        } else if masked {
            flat_masked::<PERSP, DEPTH>(prep, tri, color, cut, ctx, band, stats);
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
    if !batch.is_empty() {
        flush_flat::<PERSP, DEPTH>(&mut batch, prep, ctx, band, stats);
    }
}

/// One flat triangle of colour `color` through the masked row writers (only where
/// [`masked_rows`] holds and the band has one sample per pixel).
#[inline(always)]
fn flat_masked<const PERSP: bool, const DEPTH: bool>(
    prep: &RenderCache,
    tri: [u32; 3],
    color: u32,
    cut: bool,
    ctx: &FrameContext,
    band: &mut Band<'_>,
    stats: &mut FrameStats,
) {
    draw_triangle::<0, PERSP, _>(prep, tri, [[]; 3], cut, ctx, band, stats, |s, band, stats| {
        if wide_512() {
            raster_masked::<0, WIDE_512, DEPTH, _>(s, band, stats, &FlatRows(color))
        } else {
            raster_masked::<0, WIDE, DEPTH, _>(s, band, stats, &FlatRows(color))
        }
    });
}

/// Writes the waiting tiny triangles of `batch` by `kernel` (one of [`tiny`]'s batch
/// kernels, called only with at least [`tiny::MIN_BATCH`] triangles) or, where the
/// kernel declines them (or too few wait), each by `one(batch, l, band, stats)` for its
/// triangle `l`; empties `batch`. Only where [`masked_rows`] holds (AVX2) and the band
/// has one sample per pixel. The batch is lent to `one` rather than copied for it (the
/// copy had been a `memcpy` call on every flush).
#[inline(always)]
fn flush(
    batch: &mut tiny::Batch,
    band: &mut Band<'_>,
    stats: &mut FrameStats,
    kernel: impl FnOnce(&tiny::Batch, &mut Band<'_>) -> tiny::Filled,
    mut one: impl FnMut(&tiny::Batch, usize, &mut Band<'_>, &mut FrameStats),
) {
    if batch.len() >= tiny::MIN_BATCH {
        if let tiny::Filled::Done(w) = kernel(batch, band) {
            record(w, band, stats);
            batch.clear();
            return;
        }
    }
    for l in 0..batch.len() {
        one(batch, l, band, stats);
    }
    batch.clear();
}

/// [`flush`] for flat triangles ([`tiny::fill_flat`], or each through
/// [`flat_masked`]).
#[inline(never)]
fn flush_flat<const PERSP: bool, const DEPTH: bool>(
    batch: &mut tiny::Batch,
    prep: &RenderCache,
    ctx: &FrameContext,
    band: &mut Band<'_>,
    stats: &mut FrameStats,
) {
    let kernel = |batch: &tiny::Batch, band: &mut Band<'_>| {
        // SAFETY: `masked_rows` checked that the CPU has AVX2.
        #[cfg(target_arch = "x86_64")]
        unsafe {
            tiny::fill_flat::<DEPTH>(batch, &prep.screen, band.color, band.depth, band.scissor)
        }
        #[cfg(not(target_arch = "x86_64"))]
        tiny::Filled::Fallback
    };
    flush(batch, band, stats, kernel, |tris, l, band, stats| {
        flat_masked::<PERSP, DEPTH>(prep, tris.triangle(l), tris.color(l), false, ctx, band, stats)
    });
}

fn fill_gouraud<const PERSP: bool, const DEPTH: bool>(
    mesh: &crate::mesh::Mesh,
    prep: &RenderCache,
    ctx: &FrameContext,
    band: &mut Band<'_>,
    stats: &mut FrameStats,
) {
    let masked = masked_rows(ctx);
    // Tiny triangles eight at a time (`raster::tiny`), in the faces' order: a batch is
    // written before any other triangle is drawn.
    let batched = masked && band.aa.is_none();
    let mut batch = tiny::Batch::default();
    for (_, tri, flags, end) in faces_in_band(mesh, prep, band.scissor) {
        let cut = flags.cut();
        band.clear_to(end);
        if band.aa.is_some() && fill_samples::passes_over(band, prep, tri, cut) {
            continue;
        }
        if batched && flags.tiny() {
            if batch.push(tri) {
                flush_gouraud::<PERSP, DEPTH>(&mut batch, prep, ctx, band, stats);
            }
            continue;
        }
        if !batch.is_empty() {
            flush_gouraud::<PERSP, DEPTH>(&mut batch, prep, ctx, band, stats);
        }
        if batched {
            gouraud_masked::<PERSP, DEPTH>(prep, tri, cut, ctx, band, stats);
            continue;
        }
        // Colours in 8-bit steps, scaled at the vertices rather than per span or pixel.
        let colors = tri.map(|v| prep.vertex_color[v as usize].map(|c| c * 255.0));
        let shader = GouraudShader::new(colors);
        if band.aa.is_some() {
            let rows = GouraudRows::<PERSP>(shader);
            draw_triangle::<3, PERSP, _>(prep, tri, colors, cut, ctx, band, stats, |s, band, stats| {
                fill_samples::fill::<3, WIDE, _>(s, band, stats, &rows)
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
    if !batch.is_empty() {
        flush_gouraud::<PERSP, DEPTH>(&mut batch, prep, ctx, band, stats);
    }
}

/// One Gouraud triangle through the masked row writers (only where [`masked_rows`]
/// holds and the band has one sample per pixel).
#[inline(always)]
fn gouraud_masked<const PERSP: bool, const DEPTH: bool>(
    prep: &RenderCache,
    tri: [u32; 3],
    cut: bool,
    ctx: &FrameContext,
    band: &mut Band<'_>,
    stats: &mut FrameStats,
) {
    // Colours in 8-bit steps, scaled at the vertices rather than per span or pixel.
    let colors = tri.map(|v| prep.vertex_color[v as usize].map(|c| c * 255.0));
    let rows = GouraudRows::<PERSP>(GouraudShader::new(colors));
    #[cfg(target_arch = "x86_64")]
    if crate::raster::packed_zmm::available() {
        // In 16-lane chunks of two rows where the CPU has AVX-512 (module notes).
        draw_triangle::<3, PERSP, _>(prep, tri, colors, cut, ctx, band, stats, |s, band, stats| {
            raster_zmm::<3, DEPTH, true, _>(s, band, stats, &rows)
        });
        return;
    }
    draw_triangle::<3, PERSP, _>(prep, tri, colors, cut, ctx, band, stats, |s, band, stats| {
        raster_masked::<3, WIDE, DEPTH, _>(s, band, stats, &rows)
    });
}

/// [`flush`] for Gouraud triangles ([`tiny::fill_gouraud`], or each through
/// [`gouraud_masked`]).
#[inline(never)]
fn flush_gouraud<const PERSP: bool, const DEPTH: bool>(
    batch: &mut tiny::Batch,
    prep: &RenderCache,
    ctx: &FrameContext,
    band: &mut Band<'_>,
    stats: &mut FrameStats,
) {
    let kernel = |batch: &tiny::Batch, band: &mut Band<'_>| {
        // SAFETY: `masked_rows` checked that the CPU has AVX2.
        #[cfg(target_arch = "x86_64")]
        unsafe {
            tiny::fill_gouraud::<PERSP, DEPTH>(
                batch,
                &prep.screen,
                &prep.vertex_color,
                band.color,
                band.depth,
                band.scissor,
            )
        }
        #[cfg(not(target_arch = "x86_64"))]
        tiny::Filled::Fallback
    };
    flush(batch, band, stats, kernel, |tris, l, band, stats| {
        gouraud_masked::<PERSP, DEPTH>(prep, tris.triangle(l), false, ctx, band, stats)
    });
}

/// [`flush`] for per-pixel Phong triangles shaded by `shader` ([`tiny::fill_points`],
/// or each by `one`).
#[inline(never)]
fn flush_points<const N: usize, const PERSP: bool, const DEPTH: bool, S: tiny::PointColors<N>>(
    batch: &mut tiny::Batch,
    prep: &RenderCache,
    shader: &S,
    band: &mut Band<'_>,
    stats: &mut FrameStats,
    one: &impl Fn([u32; 3], &mut Band<'_>, &mut FrameStats),
) {
    let kernel = |batch: &tiny::Batch, band: &mut Band<'_>| {
        // SAFETY: `masked_rows` checked that the CPU has AVX2.
        #[cfg(target_arch = "x86_64")]
        unsafe {
            tiny::fill_points::<N, PERSP, DEPTH, S>(
                batch,
                &prep.screen,
                arrays(&prep.normal_view),
                arrays(&prep.pos_view),
                shader,
                band.color,
                band.depth,
                band.scissor,
            )
        }
        #[cfg(not(target_arch = "x86_64"))]
        tiny::Filled::Fallback
    };
    flush(batch, band, stats, kernel, |tris, l, band, stats| {
        one(tris.triangle(l), band, stats)
    });
}

/// `v` as arrays of three floats (glam's `Vec3` is `#[repr(C)]` `{ x, y, z }`).
#[inline(always)]
fn arrays(v: &[glam::Vec3]) -> &[[f32; 3]] {
    const { assert!(size_of::<glam::Vec3>() == 12 && align_of::<glam::Vec3>() == 4) };
    // SAFETY: `Vec3` is three `f32`s in order, of the size and alignment of `[f32; 3]`.
    unsafe { std::slice::from_raw_parts(v.as_ptr().cast::<[f32; 3]>(), v.len()) }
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
    if !PERSP && one_light::applies(rig) {
        with_one_light!(material, rig, |shader| {
            fill_phong_one_light::<DEPTH, _>(mesh, prep, ctx, shader, band, stats);
        });
    } else {
        with_rig_lanes!(material, rig, |lanes| {
            match (&lanes, ctx.needs_position()) {
                (Some(lanes), true) => {
                    fill_phong_lanes::<6, PERSP, DEPTH, _>(mesh, prep, ctx, lanes, band, stats)
                }
                (Some(lanes), false) => {
                    fill_phong_lanes::<3, PERSP, DEPTH, _>(mesh, prep, ctx, lanes, band, stats)
                }
                (None, true) => {
                    let shader = PhongShader { material, rig };
                    fill_phong_with::<6, PERSP, DEPTH, _>(mesh, prep, ctx, &shader, band, stats);
                }
                (None, false) => {
                    let shader = PhongShader { material, rig };
                    fill_phong_with::<3, PERSP, DEPTH, _>(mesh, prep, ctx, &shader, band, stats);
                }
            }
        });
    }
}

/// Writes row `j` of the chunked rows `rows` over `span` of the row's colours `c` (and,
/// with `DEPTH`, depth-tests against `d`): the span writer of the rows of [`LANES`]
/// lanes, for [`by_spans`]. Returns the pixels written.
#[inline(always)]
pub(super) fn chunk_span<const N: usize, const DEPTH: bool, R: RowChunks<N, LANES>>(
    rows: &R,
    setup: &Setup<N>,
    j: usize,
    span: [usize; 2],
    c: &mut [u32],
    d: &mut [f32],
) -> u32 {
    let row = rows.row(setup, j);
    if DEPTH {
        let zr = setup.row_plane(setup.z, j);
        depth_span(c, d, span, &row, [zr, setup.z[1], setup.x0])
    } else {
        write_span::<LANES, _>(c, span, &row);
        (span[1] - span[0]) as u32
    }
}

/// The per-pixel Phong attributes of vertex `v`: its view-space normal, then (`N = 6`)
/// its view-space position.
#[inline(always)]
fn phong_attrs<const N: usize>(prep: &RenderCache, v: u32) -> [f32; N] {
    let v = v as usize;
    let mut attrs = [0.0; N];
    attrs[..3].copy_from_slice(&prep.normal_view[v].to_array());
    if N >= 6 {
        attrs[3..6].copy_from_slice(&prep.pos_view[v].to_array());
    }
    attrs
}

/// Whether screen triangle `tri` of `prep` (not cut) covers less than [`SMALL`] pixels
/// of area: its pixels are shaded one at a time rather than in chunks of lanes.
#[inline(always)]
fn small_triangle(prep: &RenderCache, tri: [u32; 3]) -> bool {
    let [a, b, c] = tri.map(|v| prep.screen[v as usize]);
    let area2 = (b[0] - a[0]) * (c[1] - a[1]) - (c[0] - a[0]) * (b[1] - a[1]);
    area2.abs() < 2.0 * SMALL
}

/// The area, in pixels, below which [`small_triangle`] holds.
const SMALL: f32 = 8.0;

/// Per-pixel Phong with the general model at [`LANES`] pixels at once
/// ([`crate::optics::rig_lanes`]): attributes the normal (`N = 3`) and the view-space
/// position (`N = 6`), through the masked row writers or the span writers, and the
/// multisampled storage when the band has one.
fn fill_phong_lanes<const N: usize, const PERSP: bool, const DEPTH: bool, P: Power>(
    mesh: &crate::mesh::Mesh,
    prep: &RenderCache,
    ctx: &FrameContext,
    lanes: &RigLanes<P>,
    band: &mut Band<'_>,
    stats: &mut FrameStats,
) {
    let masked = masked_rows(ctx);
    let rows = RigRows::<PERSP, P>(lanes);
    // Tiny triangles eight at a time, as in `fill_gouraud`, their pixels shaded eight
    // at a time too.
    let batched = masked && band.aa.is_none();
    let mut batch = tiny::Batch::default();
    let draw = |tri: [u32; 3], cut: bool, band: &mut Band<'_>, stats: &mut FrameStats| {
        let attrs = tri.map(|v| phong_attrs::<N>(prep, v));
        if band.aa.is_some() {
            draw_triangle::<N, PERSP, _>(prep, tri, attrs, cut, ctx, band, stats, |s, band, stats| {
                fill_samples::fill::<N, LANES, _>(s, band, stats, &rows)
            });
        } else if !cut && small_triangle(prep, tri) {
            // A pixel at a time: a triangle of a few pixels would waste most lanes of
            // its chunks (one or more per row).
            let span = |setup: &Setup<N>, j: usize, [i0, i1]: [usize; 2], c: &mut [u32], d: &mut [f32]| {
                let row = RowChunks::<N, LANES>::row(&rows, setup, j);
                let zr = setup.row_plane(setup.z, j);
                let mut written = 0;
                for i in i0..i1 {
                    if DEPTH {
                        let z = zr + setup.z[1] * ((i as f32 + 0.5) - setup.x0);
                        // NaN never passes.
                        if !(z < d[i]) {
                            continue;
                        }
                        d[i] = z;
                    }
                    c[i] = Chunk::<1>::colors(&row, i)[0];
                    written += 1;
                }
                written
            };
            draw_triangle::<N, PERSP, _>(prep, tri, attrs, cut, ctx, band, stats, by_spans(span));
        } else if masked {
            draw_triangle::<N, PERSP, _>(prep, tri, attrs, cut, ctx, band, stats, |s, band, stats| {
                raster_masked::<N, LANES, DEPTH, _>(s, band, stats, &rows)
            });
        } else {
            let span = |setup: &Setup<N>, j: usize, span: [usize; 2], c: &mut [u32], d: &mut [f32]| {
                chunk_span::<N, DEPTH, _>(&rows, setup, j, span, c, d)
            };
            draw_triangle::<N, PERSP, _>(prep, tri, attrs, cut, ctx, band, stats, by_spans(span));
        }
    };
    let one = |tri: [u32; 3], band: &mut Band<'_>, stats: &mut FrameStats| draw(tri, false, band, stats);
    for (_, tri, flags, end) in faces_in_band(mesh, prep, band.scissor) {
        let cut = flags.cut();
        band.clear_to(end);
        if band.aa.is_some() && fill_samples::passes_over(band, prep, tri, cut) {
            continue;
        }
        if batched && flags.tiny() {
            if batch.push(tri) {
                flush_points::<N, PERSP, DEPTH, _>(&mut batch, prep, lanes, band, stats, &one);
            }
            continue;
        }
        if !batch.is_empty() {
            flush_points::<N, PERSP, DEPTH, _>(&mut batch, prep, lanes, band, stats, &one);
        }
        draw(tri, cut, band, stats);
    }
    if !batch.is_empty() {
        flush_points::<N, PERSP, DEPTH, _>(&mut batch, prep, lanes, band, stats, &one);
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
    let (masked, wide) = (masked_rows(ctx), wide_512());
    // The faces that do not join a batch in 16-lane chunks of two rows where the CPU
    // has AVX-512 (module notes).
    let zmm = crate::raster::packed_zmm::available();
    // Tiny triangles eight at a time, as in `fill_phong_lanes`.
    let batched = masked && band.aa.is_none();
    let mut batch = tiny::Batch::default();
    let draw = |tri: [u32; 3], cut: bool, band: &mut Band<'_>, stats: &mut FrameStats| {
        let normals = tri.map(|v| prep.normal_view[v as usize].to_array());
        if band.aa.is_some() {
            draw_triangle::<3, false, _>(prep, tri, normals, cut, ctx, band, stats, |s, band, stats| {
                fill_samples::fill::<3, LANES, _>(s, band, stats, shader)
            });
        } else if masked && zmm {
            #[cfg(target_arch = "x86_64")]
            draw_triangle::<3, false, _>(prep, tri, normals, cut, ctx, band, stats, |s, band, stats| {
                // `packed_zmm::available` holds (`zmm`).
                raster_zmm::<3, DEPTH, true, _>(s, band, stats, shader)
            });
        } else if masked && wide {
            draw_triangle::<3, false, _>(prep, tri, normals, cut, ctx, band, stats, |s, band, stats| {
                raster_masked::<3, WIDE_512, DEPTH, _>(s, band, stats, shader)
            });
        } else if masked {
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
    };
    let one = |tri: [u32; 3], band: &mut Band<'_>, stats: &mut FrameStats| draw(tri, false, band, stats);
    for (_, tri, flags, end) in faces_in_band(mesh, prep, band.scissor) {
        let cut = flags.cut();
        band.clear_to(end);
        if band.aa.is_some() && fill_samples::passes_over(band, prep, tri, cut) {
            continue;
        }
        if batched && flags.tiny() {
            if batch.push(tri) {
                flush_points::<3, false, DEPTH, _>(&mut batch, prep, shader, band, stats, &one);
            }
            continue;
        }
        if !batch.is_empty() {
            flush_points::<3, false, DEPTH, _>(&mut batch, prep, shader, band, stats, &one);
        }
        draw(tri, cut, band, stats);
    }
    if !batch.is_empty() {
        flush_points::<3, false, DEPTH, _>(&mut batch, prep, shader, band, stats, &one);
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
    for (_, tri, flags, end) in faces_in_band(mesh, prep, band.scissor) {
        let cut = flags.cut();
        band.clear_to(end);
        if band.aa.is_some() && fill_samples::passes_over(band, prep, tri, cut) {
            continue;
        }
        let attrs = tri.map(|v| phong_attrs::<N>(prep, v));
        if band.aa.is_some() {
            let rows = ShaderRows::<PERSP, S>(shader);
            draw_triangle::<N, PERSP, _>(prep, tri, attrs, cut, ctx, band, stats, |s, band, stats| {
                fill_samples::fill::<N, 1, _>(s, band, stats, &rows)
            });
            continue;
        }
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
/// view volume takes its corners from `RenderCache::screen`; one flagged `cut` is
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
pub(super) fn masked_rows(ctx: &FrameContext) -> bool {
    ctx.masked_rows && masked::available()
}

/// Whether the one-light Phong rows ([`PhongOneLight`]) and the flat rows take masked
/// chunks of [`WIDE_512`] lanes (on CPUs with AVX-512) rather than [`LANES`] and
/// [`WIDE`]. Every lane is computed by the same operations whatever the chunk's width,
/// so the widths give the same pixels.
///
/// Measured on an AMD EPYC (Zen 5) VM, one thread, 1920x1080, 5 alternating rounds,
/// per-round ratios: 8 lanes against 4, the seed sphere 0.810, the teapot 0.79, the
/// bunny 1.00 (its small faces go to [`tiny`]'s batches); 16 lanes against 8, the seed
/// 0.846, the teapot 0.85, the bunny 1.00. On AVX2 alone (Zen 4, 256-bit registers)
/// 8 lanes against 4 was no clear gain (the notes at [`LANES`]), so 4 stay there.
/// The general model's rows ([`RigRows`]) lost at wider chunks on Zen 5 (8 lanes
/// against 4: perspective seed 1.08, a point light 1.30, the cow in perspective 1.04;
/// 16 lanes: 1.47, 2.6, 1.27), and stay at [`LANES`].
///
/// Flat rows at 16 lanes against 8, the same machine, 7 alternating rounds: the seed
/// at 1920x1080 0.945 on one thread and 0.95 on two, the teapot and the bunny 0.99
/// (their small faces go to [`tiny`]'s batches). Gouraud rows at 16 lanes took 2.9x
/// the time of 8 on the seed, and stay at [`WIDE`] (with AVX-512 the Gouraud faces take
/// the chunks of two rows instead: the module notes).
#[inline]
fn wide_512() -> bool {
    masked::avx512()
}

/// One colour for every row (flat shading), for the masked writers.
#[derive(Debug, Clone, Copy)]
struct FlatRows(u32);

impl<const W: usize> RowChunks<0, W> for FlatRows {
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

/// Gouraud pixels in AVX-512 registers, for the 16-lane writers: each channel
/// `a₀ + ∂a/∂y·(y_c − y₀) + ∂a/∂x·(x_c − x₀)` ([`crate::raster::packed_zmm::attributes`]),
/// times `1/(1/w)` under perspective ([`crate::raster::packed_zmm::perspective`]), then
/// clamped to the triangle's bounds and rounded, by the operations of the row chunks
/// ([`GouraudChunk`]: x86's `max` and `min` select as `span::clamp`'s comparisons do,
/// NaN to the lower bound), so the same bits.
#[cfg(target_arch = "x86_64")]
impl<const PERSP: bool> crate::raster::packed_zmm::ZmmPixels<3> for GouraudRows<PERSP> {
    type Triangle = ();

    #[inline(always)]
    unsafe fn triangle(&self, _: &[ScreenVertex<3>; 3]) {}

    #[inline(always)]
    unsafe fn colors(
        &self,
        _: &(),
        setup: &Setup<3>,
        i: std::arch::x86_64::__m512i,
        j: std::arch::x86_64::__m512i,
        _: u16,
    ) -> std::arch::x86_64::__m512i {
        use crate::raster::packed_zmm;
        use std::arch::x86_64::*;
        // SAFETY (whole block): the caller's AVX2, AVX-512 F and VL.
        unsafe {
            let (mut a, dy, x) = packed_zmm::attributes(setup, i, j);
            if PERSP {
                let q = packed_zmm::perspective(setup, dy, x);
                for a in a.iter_mut() {
                    *a = _mm512_mul_ps(*a, q);
                }
            }
            let GouraudShader { lo, hi } = self.0;
            // A loop, not a closure, so that it is compiled with the caller's instruction
            // set.
            for k in 0..3 {
                let v = _mm512_max_ps(a[k], _mm512_set1_ps(lo[k]));
                a[k] = _mm512_min_ps(v, _mm512_set1_ps(hi[k]));
            }
            packed_zmm::pack_steps(a)
        }
    }
}

/// The per-triangle fill of [`draw_triangle`] that runs the span writer `span` over
/// each row span ([`raster`]).
#[inline(always)]
pub(super) fn by_spans<const N: usize, F>(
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
pub(super) fn raster_masked<const N: usize, const W: usize, const DEPTH: bool, R: RowChunks<N, W>>(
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
        record(w, band, stats);
    }
    #[cfg(not(target_arch = "x86_64"))]
    let _ = (s, band, stats, rows);
}

/// Sets up one screen triangle and writes its pixels in 16-lane chunks, packed
/// ([`crate::raster::packed_zmm::fill_triangle`]) or of two rows with `PAIRED`
/// ([`crate::raster::packed_zmm::fill_paired`]), depth-tested with `DEPTH`; only
/// called where [`crate::raster::packed_zmm::available`] holds.
#[cfg(target_arch = "x86_64")]
#[inline(always)]
pub(super) fn raster_zmm<
    const N: usize,
    const DEPTH: bool,
    const PAIRED: bool,
    R: crate::raster::packed_zmm::ZmmPixels<N>,
>(
    s: &[ScreenVertex<N>; 3],
    band: &mut Band<'_>,
    stats: &mut FrameStats,
    rows: &R,
) {
    use crate::raster::packed_zmm::{fill_paired, fill_triangle};
    // SAFETY: the caller checked `packed_zmm::available`.
    let w = unsafe {
        if PAIRED {
            fill_paired::<N, DEPTH, R>(s, band.color, band.depth, band.scissor, rows)
        } else {
            fill_triangle::<N, DEPTH, R>(s, band.color, band.depth, band.scissor, rows)
        }
    }
    .expect("a band's colour rows cover its scissor");
    record(w, band, stats);
}

/// Counts the pixels the masked writers (or a batch of tiny triangles) wrote and grows
/// the band's touched rectangle by theirs.
#[inline(always)]
pub(super) fn record(w: masked::Written, band: &mut Band<'_>, stats: &mut FrameStats) {
    stats.pixels_written += w.pixels;
    let [x0, x1, y0, y1] = w.rect;
    if y0 < y1 {
        band.touched = band.touched.union(Rect { x0, y0, x1, y1 });
    }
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

#[cfg(all(test, target_arch = "x86_64"))]
mod tests {
    use super::*;
    use crate::raster::packed::tests::triangle_case;
    use crate::raster::packed_zmm;
    use crate::raster::test_floats::float_in;
    use proptest::prelude::*;

    type Buffers = (Vec<u32>, Vec<u32>, masked::Written);

    /// The Gouraud triangle through the 8-lane masked rows and through the 16-lane
    /// chunks of two rows, each into fresh buffers: colours, depth bits and what was
    /// written.
    fn both<const PERSP: bool, const DEPTH: bool>(
        v: &[ScreenVertex<3>; 3],
        s: Scissor,
        z: &[f32],
    ) -> (Buffers, Buffers) {
        let colors = v.map(|c| c.attrs.map(|a| if PERSP { a / c.inv_w } else { a }));
        let rows = GouraudRows::<PERSP>(GouraudShader::new(colors));
        let run = |paired: bool| {
            let (mut color, mut depth) = masked::tests::buffers(s, DEPTH.then_some(z));
            // SAFETY: the caller checked `packed_zmm::available`.
            let w = unsafe {
                if paired {
                    packed_zmm::fill_paired::<3, DEPTH, _>(v, &mut color, &mut depth, s, &rows)
                } else {
                    masked::fill_triangle::<3, WIDE, DEPTH, _>(v, &mut color, &mut depth, s, &rows)
                }
            }
            .unwrap();
            (color, depth.iter().map(|d| d.to_bits()).collect(), w)
        };
        (run(false), run(true))
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(3000))]

        /// Any Gouraud triangle (slivers, both windings, partly or wholly outside a band
        /// of an odd-sized image, colours beyond `[0, 255]` that the bounds clamp), in
        /// orthographic and perspective views (corners at `1/w` from 0.05 to 4), with and
        /// without a depth test against random depths: the chunks of two rows write the
        /// pixels, colours and depths the masked rows write, bit for bit, and count them
        /// alike.
        #[test]
        fn gouraud_pairs_write_what_the_masked_rows_write(
            (v, s, z) in triangle_case(),
            inv_w in prop::array::uniform3(float_in(0.05, 4.0)),
        ) {
            prop_assume!(packed_zmm::available());
            let mut p = v;
            for (c, q) in p.iter_mut().zip(inv_w) {
                c.inv_w = q;
                c.attrs = c.attrs.map(|a| a * q);
            }
            let cases = [
                both::<false, false>(&v, s, &z),
                both::<false, true>(&v, s, &z),
                both::<true, false>(&p, s, &z),
                both::<true, true>(&p, s, &z),
            ];
            for (rows, pairs) in cases {
                prop_assert_eq!(&pairs.0, &rows.0);
                prop_assert_eq!(&pairs.1, &rows.1);
                prop_assert_eq!(pairs.2, rows.2);
            }
        }
    }
}
