//! The fill of textured entities (issue 15): every front face of an entity that has a
//! [`Texture`] and a mesh with texture coordinates ([`Mesh::uvs`]), the texel sampled
//! per pixel. The faces go through the same projection, clipping and walk as the
//! untextured fill ([`super::fill::draw_triangle`]); with AVX-512 (F and VL) the flat,
//! Gouraud and one-light Phong pixels with nearest or bilinear filtering are shaded in
//! 16-lane packed chunks ([`crate::raster::packed_zmm`]), with AVX2 the rest in 8-lane
//! packed chunks ([`crate::raster::packed`], through [`PixelChunks`]: the pixels of
//! several rows in one chunk of lanes, the same colours as the masked rows of
//! [`RowChunks`] give), otherwise by the portable span writers through [`Chunk`], and
//! anti-aliased by the multisampled fill through [`RowChunks`].
//!
//! Per pixel, with `x = i + ½ − x₀` on row `j`: the attributes `a = a_row + ∂a/∂x·x`
//! (premultiplied by `1/w` under perspective and divided by the interpolated `1/w`
//! here, so `u, v` and the rest are perspective-correct), then the texel at `(u, v)`
//! ([`TextureImage::sample`]), then the mode's colour:
//! - flat: `texel ⊙ M_face + S_face` (the face's split lighting, `shading_textured`);
//! - Gouraud: `texel ⊙ M + S` with `M`, `S` interpolated from the vertices;
//! - Phong: the model at the renormalized interpolated normal, `texel ⊙ M(N) + S(N)`
//!   (the one-light folded model under one directional light and an orthographic
//!   camera, the whole light rig otherwise).
//!
//! Trilinear filtering needs the pixel's footprint `ρ`: with `q = 1/w` and `ũ = u/w`
//! interpolated linearly, `∂u/∂x = (∂ũ/∂x − u·∂q/∂x)/q` (the same along y), and
//! `ρ = max(|(∂u/∂x·W, ∂v/∂x·H)|, |(∂u/∂y·W, ∂v/∂y·H)|)` for a `W × H` level 0.
//! Nearest and bilinear skip it.
//!
//! Attribute layouts (`N`): `[u, v]` (flat, 2), `[u, v, M, S]` (Gouraud, 8),
//! `[u, v, N]` (Phong, 5) and `[u, v, N, P]` with the view-space position when the
//! lighting needs it (Phong, 8).
//!
//! ## Design notes
//! Measured with `bench --texture assets/textures/smooth.png` (sphere 128x64, 1920x1080,
//! bilinear; a loaded 2-core machine, so ratios within one session):
//! - the rows as structure of arrays, [`LANES`] pixels at a time (the texture's
//!   [`TextureImage::sample_lanes`], the one-light model's `parts_lanes`), against one
//!   pixel at a time through a per-lane closure: Gouraud one thread 36 → 9.3 ms, Phong
//!   52 → 16 ms (2 threads, first version);
//! - lost: AVX2 gathers for the four texels of the footprint (9.3 → 11.6 ms: this
//!   Xeon's gathers are microcoded), so the texels are loaded one by one; 8-lane rows
//!   for flat and Gouraud (the masked writers' `WIDE`): Gouraud one thread 8.7 → 11.7 ms
//!   (medians of 4 alternating runs), so every textured row is 4 lanes;
//! - where it stands (two threads, alternating with the untextured frame): Gouraud 4.7
//!   against 1.0–1.7 ms, Phong 5.9 against 2.0 ms. The texel loads (16 per 4 pixels),
//!   their unpacking and the blends cost more per pixel than the untextured Gouraud
//!   pixel (8 lanes, a few operations); the 1.6x is not reached. What is left to
//!   try: blending packed texels in 16-bit integers, and a texel layout of 4 floats per
//!   texel for small textures;
//! - bilinear through a padded level 0 (one index per pixel) with the cells in SSE2
//!   (`texture` module notes): on a machine loaded to 6–7 on 2 cores, textured Gouraud
//!   18.96 → 16.54 ms against 1.8 ms untextured (per-round ratio 10.4 → 7.3).
//! - with the bilinear lookup in AVX2 registers (`texture` module notes), flat and
//!   Gouraud rows are [`WIDE`] lanes through the masked writers (4 lanes through the
//!   portable span writers and the multisampled fill: the same numbers per pixel);
//!   Phong rows stayed at [`LANES`]. AMD EPYC (Zen 4) VM, `bench --size 1920x1080
//!   --threads 2` with `--texture assets/textures/smooth.png`, 5 alternating rounds:
//!   Gouraud 6.36 → 5.32 ms against 1.85 ms untextured (3.42 → 2.85x), Phong 6.79 →
//!   6.33 ms against 3.18 ms (2.18 → 1.94x). The 1.6x is not reached. With
//!   the lookup replaced by a constant (an experiment, 5 more rounds), textured
//!   Gouraud takes 2.91 ms against 2.07 ms untextured and 5.32 ms with the lookup:
//!   the eight interpolated attributes alone cost 1.54x, and the lookup itself as much
//!   again (Phong: 4.29 and 6.64 ms against 3.44 ms). Lost: extracting each channel
//!   with one byte shuffle instead of a shift and a mask (Gouraud 1.04x, Phong 1.01x,
//!   9 and 7 rounds: noise).
//! - Phong under one light (the folded model, orthographic) at [`WIDE`] lanes through
//!   the masked writers, where its 4-lane rows had looked each lane up twice in the
//!   8-lane lookup: callgrind, `bench --size 1920x1080 --threads 1 --frames 5 --mode
//!   phong --texture assets/textures/smooth.png`, 440.2 → 366.6 M instructions; one
//!   thread, 9 alternating rounds of 200 frames, textured Phong 14.31 → 13.07 ms
//!   (per-round ratio 0.858), textured/untextured 1.95 → 1.77x (the same pixels:
//!   PNGs of every filter, `--aa 4`, Spot and odd sizes compared). The whole-rig
//!   shaders (perspective, point lights) stay at [`LANES`]: at 8 lanes the perspective
//!   seed took 220.8 → 251.2 M instructions (eight attributes and the rig's lanes
//!   spill), and a small sphere (`--orthographic 6`) 124.8 → 127.1 M with the folded
//!   model, so short spans still lose a little.
//! - packed chunks ([`crate::raster::packed`]) instead of the masked rows: a row of a
//!   triangle of the textured seed at 1080p holds 5 pixels, so its 8-lane chunk looked
//!   up 8 texels for them (4.2 pixels a chunk); packed, only a triangle's last chunk is
//!   partial. The colours reach the rows by one rotation and one masked store per run
//!   of a row (stored pixel by pixel, the colour packing was no longer vectorized and
//!   the frame took more instructions than before). Callgrind, `bench --size 1920x1080
//!   --threads 1 --frames 5 --warmup 0 --texture assets/textures/smooth.png`: Gouraud
//!   412.3 → 365.9 M instructions, Phong 367.1 → 346.9 M. AMD EPYC (Zen 4) VM, one
//!   thread, alternating rounds of 200 frames, per-round ratios packed/rows: Gouraud
//!   0.875 (5 rounds), Phong 1.05 and 1.012 (5 and 7 rounds: no gain), flat 1.015,
//!   `assets/scenes/spot.toml` (trilinear, depth-tested: a row chunk wholly hidden
//!   is no longer shaded) 0.876. The same pixels: PNGs of every mode, perspective, trilinear and
//!   the spot scene compared with `cmp`.
//! - the lines of the attributes, `1/w`, the modulation and the colour packing in
//!   [`lanes`]' AVX2 registers, the bilinear lookup inlined into the packed fill, and
//!   each pending run's lanes stored as one slice: the compiler had left nested
//!   `array::from_fn` closures out of line (`a += ∂a/∂x·x` alone 10 instructions a
//!   pixel) and the lookup a call. Callgrind, `bench --size 1920x1080 --threads 1
//!   --frames 3 --warmup 0 --texture assets/textures/smooth.png`: Gouraud 230.1 →
//!   189.0 M instructions, flat 191.7 → 178.9 M, Phong 216.0 → 206.4 M (with its lanes
//!   left to the compiler: [`TexelShader::LANES_IN_REGISTERS`]). Two threads, five
//!   alternating rounds of 200 frames, new/old: Gouraud 0.750, Phong 0.967, flat
//!   0.891; textured/untextured Gouraud 3.30 → 2.54x, Phong 1.69 → 1.61x, flat 3.74 →
//!   3.52x. The same pixels (49 PNGs of every mode and filter, perspective, point
//!   lights, `--aa 4`, the spot and modes scenes compared with `cmp`).
//! - lost: the orthographic bilinear Gouraud chunk fused into one function of AVX2
//!   registers (the pixel's offsets, the eight attributes, the lookup, the modulation
//!   and the packing, no arrays between them), the same pixels: one thread, 7
//!   alternating rounds at 1920x1080, 1.023x the time. The compiler had already kept
//!   the helpers' arrays in registers. Where the time goes instead: 1920x1080, two
//!   threads, 5 alternating rounds, against the untextured frame (1.11 ms), textured
//!   Gouraud took 2.85x with bilinear, 2.58x with nearest and 1.99x with no lookup at
//!   all (an experiment: the coordinates as the texel). Callgrind (nearest) puts about 480
//!   instructions on a packed chunk of 8 pixels, half of them in the lookup, the
//!   attributes, the modulation and the packing, half in the walk and the chunk's
//!   bookkeeping (`raster::packed`'s notes: a scattering variant of the bookkeeping
//!   measured no faster). So the 1.6x needs a
//!   cheaper pixel than these chunks give, not a cheaper lookup alone.
//! - flat and Gouraud with nearest or bilinear filtering in packed chunks of 16 lanes
//!   in AVX-512 registers ([`crate::raster::packed_zmm`], the lookup in
//!   `TextureImage::level0_zmm`), on CPUs with AVX-512 F and VL; trilinear, Phong and
//!   anti-aliased fills keep the 8-lane chunks. AMD EPYC (Zen 5) VM, `bench --size
//!   1920x1080 --threads 2 --frames 200`, 7 alternating rounds against the 8-lane
//!   chunks, medians of the per-round ratios new/old: Gouraud bilinear 0.813 (3.65 →
//!   2.95 ms), nearest 0.830, flat bilinear 0.725, Gouraud bilinear on one thread
//!   0.839; the untextured frame 1.007 and `assets/scenes/spot.toml` (trilinear) 1.001
//!   (untouched). The same pixels (22 PNGs of both modes, both filters, perspective,
//!   point lights, odd sizes, 1 to 3 threads, the spot model and scenes, compared with
//!   `cmp`). Textured Gouraud still takes about 2.5x the untextured frame: without
//!   any shading (each chunk's colour a constant: an experiment) the 16-lane chunks
//!   took 1.7x the untextured frame on one thread, and perf put 12 % of those samples
//!   on the colour scatter (`vpscatterdd`).
//! - one-light Phong (orthographic) the same way, the folded model in zmm registers
//!   (`PhongOneLight::parts_zmm`, the bits of its lane loops: a proptest): 7
//!   alternating rounds against the 8-lane chunks, two threads at 1920x1080, textured
//!   Phong bilinear 0.516 of the time (4.95 → 2.63 ms), nearest 0.495, one thread 0.548;
//!   the same pixels (33 PNGs, `cmp`). In one run of 7 rounds, textured against
//!   untextured Phong (per-round ratios' medians): bilinear 1.46x, nearest 1.13x,
//!   trilinear (still 8 lanes) 4.15x; Gouraud bilinear 2.46x, nearest 1.97x.
//! - each triangle's window of texels (`TextureImage::window_zmm`) from loops and plain
//!   functions instead of closures and `map`: the closures had been compiled without
//!   the fill's instruction sets, so the corners' cells were an out-of-line call with
//!   `floor` a call into libm (perf, textured Gouraud at 480x270 on one thread, where
//!   a triangle has a few pixels, call graphs: 10.5 % of the samples in those calls
//!   and 1.5 % in `floorf`; the corners' attributes, by `map` too, 1.6 %, made three
//!   calls in the commit after). Zen 5 VM, alternating rounds against the closures,
//!   medians of the per-round ratios: Gouraud at 480x270 on one thread 0.887 (7 rounds), at
//!   1920x1080 on one 0.941 (9 rounds, a noisy spell; on two, medians of 7 rounds
//!   2.90 → 2.69 ms), Phong on two threads 0.955; the same pixels (23 textured PNGs,
//!   `cmp`).
//! - Gouraud faces whose corners' specular parts are grey (the three channels the
//!   same bits: a white specular colour under white lights) interpolate one channel
//!   for the three, `[u, v, M, s]`, and those whose modulation is grey too (a white
//!   `Kd`, a texture's usual material) `[u, v, m, s]` (`zmm::fill_gouraud`: each
//!   attribute is clipped, set up and interpolated alone, so equal corners give equal
//!   planes and equal pixels). Zen 5 VM, `bench --size 1920x1080 --threads 2 --frames
//!   200`, 7 alternating rounds, with the texel differences of the `texture` notes:
//!   Spot (`--obj spot.obj --texture assets/textures/spot.png --color 1,1,1`, four
//!   attributes) 0.943 of the time (the rounds 0.88–0.97); the seed (cyan: its `M`
//!   is not grey, six attributes) 2.49 → 2.42 ms in 11 rounds, within the noise.
//!   The same pixels (23 textured configurations and 7 more of white, grey and
//!   coloured materials, a coloured highlight, perspective and 3 threads, `cmp`).
//!   Lost: the seed's cyan `M` as four attributes too (each channel of `M` and `S`
//!   either the interpolated one or a plane of `+0` corners, zero at every pixel, by
//!   a masked move): the same pixels (36 configurations), one thread 1.004 of the
//!   time (9 rounds of a quiet spell, 0.96–1.05), so two fewer attributes do not
//!   show; not kept.
//! - where the textured Gouraud seed's time goes now (experiments, one thread at
//!   1920x1080, 7 alternating rounds, per-round ratios to the untextured frame): 2.16x
//!   as it is; 1.63x with no lookup and no window (the coordinates as the texel);
//!   2.05x in `packed_zmm::fill_paired`'s chunks of two rows instead of packed ones,
//!   and 1.34x there with no lookup. So without the packing the chunks themselves
//!   come near the 1.6x, and the lookup (about 0.5–0.7x of the untextured
//!   frame, its window per triangle included) is what is left; a direct A/B of the
//!   two chunk shapes with the lookup (9 rounds) was too noisy to choose (0.93 for the
//!   paired chunks, fastest frames 0.975; Phong 0.96 and 1.07).

use super::fill::{by_spans, chunk_span, draw_triangle, faces_in_band, masked_rows, Band};
use super::{FrameContext, FrameStats, RenderCache};
use crate::components::{Material, ShadingMode};
use crate::math::unit;
use crate::mesh::Mesh;
use crate::optics::one_light::{self, with_one_light, PhongOneLight};
use crate::optics::power::Power;
use crate::optics::rig_lanes::{with_rig_lanes, RigLanes};
use crate::optics::LightRig;
use crate::raster::lanes::{self, Simd};
use crate::raster::masked::{RowChunks, WIDE};
use crate::raster::packed::PixelChunks;
use crate::raster::span::{pixel_offsets, Chunk};
use crate::raster::Setup;
use crate::texture::{Filter, Texels, Texture, TextureImage, LANES};
use glam::Vec3;

/// The texture an entity is drawn with: its [`Texture`] when its mesh has texture
/// coordinates (an entity whose mesh has none is drawn untextured).
#[inline]
pub fn textured<'a>(mesh: &Mesh, texture: Option<&'a Texture>) -> Option<&'a Texture> {
    texture.filter(|_| mesh.uvs().is_some())
}

/// The colours of `W` pixels ([`LANES`] unless named) from their attributes (divided
/// by `1/w`; each an array of lanes) and their texels.
pub trait TexelShader<const N: usize, const W: usize = LANES>: Copy {
    /// The unclamped colours, `[r, g, b]` of lanes.
    /// Whether the row's lines and the colour packing ([`TexRows::shade`]) go through
    /// [`lanes`]' AVX2 registers (where the CPU has them) rather than the compiler's
    /// lane loops. Measured per shader, callgrind on the textured seed at 1920x1080,
    /// one thread, three frames: Gouraud 230.1 → 189.0 M instructions and flat 191.7 →
    /// 178.9 M with them; the one-light Phong shader, whose lanes the compiler keeps
    /// in registers from the attributes on, 206.4 M with its loops and 238.9 M with
    /// them (216.0 M before either).
    const LANES_IN_REGISTERS: bool = true;

    /// `simd` says whether the lanes may use AVX2 ([`lanes`]).
    fn shade(&self, simd: Simd, a: &[[f32; W]; N], texel: &Texels<W>) -> Texels<W>;
}

/// `t ⊙ m + s` lane by lane, by closures over the lanes: for the Phong shaders, whose
/// `m` and `s` come from lane loops the compiler keeps in registers; through
/// [`lanes::modulate`] (which reads them from memory) the one-light shader's lanes went
/// scalar in the packed fill (callgrind, textured Phong seed at 1920x1080, three frames:
/// 216.0 → 244.4 M instructions).
#[inline(always)]
fn modulate_by<const W: usize>(
    t: &Texels<W>,
    m: impl Fn(usize, usize) -> f32,
    s: impl Fn(usize, usize) -> f32,
) -> Texels<W> {
    std::array::from_fn(|c| std::array::from_fn(|k| t[c][k] * m(c, k) + s(c, k)))
}

/// Flat: one split lighting per face.
#[derive(Debug, Clone, Copy)]
struct FlatTexel {
    mul: [f32; 3],
    add: [f32; 3],
}

impl<const W: usize> TexelShader<2, W> for FlatTexel {
    #[inline(always)]
    fn shade(&self, simd: Simd, _: &[[f32; W]; 2], t: &Texels<W>) -> Texels<W> {
        let (m, s) = (self.mul.map(|m| [m; W]), self.add.map(|s| [s; W]));
        lanes::modulate(simd, t, &m, &s)
    }
}

/// Gouraud: the split lighting interpolated.
#[derive(Debug, Clone, Copy)]
struct GouraudTexel;

impl<const W: usize> TexelShader<8, W> for GouraudTexel {
    #[inline(always)]
    fn shade(&self, simd: Simd, a: &[[f32; W]; 8], t: &Texels<W>) -> Texels<W> {
        lanes::modulate(simd, t, &[a[2], a[3], a[4]], &[a[5], a[6], a[7]])
    }
}

/// Phong under one directional light, viewer at infinity (the folded model), at any
/// lane count (the masked rows use [`WIDE`]).
#[derive(Debug, Clone, Copy)]
struct OneLightTexel<'a, P: Power>(&'a PhongOneLight<P>);

impl<P: Power, const W: usize> TexelShader<5, W> for OneLightTexel<'_, P> {
    const LANES_IN_REGISTERS: bool = false;

    #[inline(always)]
    fn shade(&self, _: Simd, a: &[[f32; W]; 5], t: &Texels<W>) -> Texels<W> {
        let (m, s) = self.0.parts_lanes([a[2], a[3], a[4]]);
        modulate_by(t, |c, k| m[c][k], |c, k| s[c][k])
    }
}

/// Phong over the whole light rig (`N = 5` without the position, 8 with it), one
/// pixel at a time: for rigs of more lights than [`RigLanes`] takes.
#[derive(Debug, Clone, Copy)]
struct RigTexel<'a> {
    material: &'a Material,
    rig: &'a LightRig,
}

impl<const N: usize, const W: usize> TexelShader<N, W> for RigTexel<'_> {
    #[inline(always)]
    fn shade(&self, _: Simd, a: &[[f32; W]; N], t: &Texels<W>) -> Texels<W> {
        let mut out = [[0.0; W]; 3];
        for k in 0..W {
            let n = unit(Vec3::new(a[2][k], a[3][k], a[4][k]));
            let p = if N >= 8 {
                Vec3::new(a[5][k], a[6][k], a[7][k])
            } else {
                Vec3::ZERO
            };
            let (m, s) = self.rig.shade_parts(self.material, n, p);
            for c in 0..3 {
                out[c][k] = t[c][k] * m[c] + s[c];
            }
        }
        out
    }
}

/// Phong with the general model at [`LANES`] pixels ([`RigLanes`]): `N = 5` without the
/// position, 8 with it.
#[derive(Debug, Clone, Copy)]
struct RigLanesTexel<'a, P: Power>(&'a RigLanes<P>);

impl<const N: usize, const W: usize, P: Power> TexelShader<N, W> for RigLanesTexel<'_, P> {
    #[inline(always)]
    fn shade(&self, _: Simd, a: &[[f32; W]; N], t: &Texels<W>) -> Texels<W> {
        let p = if N >= 8 { [a[5], a[6], a[7]] } else { [[0.0; W]; 3] };
        let (m, s) = self.0.parts::<W>([a[2], a[3], a[4]], p);
        modulate_by(t, |c, k| m[c][k], |c, k| s[c][k])
    }
}

/// A triangle's textured rows in chunks of `W` lanes: the shader, the texture and its
/// filter.
#[derive(Debug, Clone, Copy)]
pub struct TexRows<'a, const N: usize, const PERSP: bool, S, const W: usize = LANES> {
    shader: S,
    image: &'a TextureImage,
    filter: Filter,
    /// Whether the CPU has AVX2 (asked once per entity, for the lookup and the lanes).
    simd: Simd,
}

/// One row of a [`TexRows`]: attributes `ar + d·x`, `1/w` `wr + dw·x`, and the y
/// gradients trilinear filtering needs.
#[derive(Debug, Clone, Copy)]
pub struct TexRow<'a, const N: usize, const PERSP: bool, S, const W: usize = LANES> {
    rows: TexRows<'a, N, PERSP, S, W>,
    ar: [f32; N],
    d: [f32; N],
    /// `∂(u/w)/∂y`, `∂(v/w)/∂y`, `∂(1/w)/∂y`.
    dy: [f32; 3],
    wr: f32,
    dw: f32,
    x0: f32,
}

impl<'a, const N: usize, const PERSP: bool, S: TexelShader<N, W>, const W: usize>
    TexRows<'a, N, PERSP, S, W>
{
    #[inline(always)]
    fn row_of(&self, setup: &Setup<N>, j: usize) -> TexRow<'a, N, PERSP, S, W> {
        TexRow {
            rows: *self,
            ar: setup.row_attrs(j),
            d: setup.dadx,
            dy: [setup.dady[0], setup.dady[1], setup.inv_w[2]],
            wr: setup.row_plane(setup.inv_w, j),
            dw: setup.inv_w[1],
            x0: setup.x0,
        }
    }
}

impl<const N: usize, const PERSP: bool, S: TexelShader<N, W>, const W: usize> Chunk<W>
    for TexRow<'_, N, PERSP, S, W>
{
    #[inline(always)]
    fn colors(&self, p: usize) -> [u32; W] {
        let x = pixel_offsets::<W>(p, self.x0);
        self.rows.shade(
            self.ar.map(|a| [a; W]),
            [self.wr; W],
            x,
            &self.d,
            self.dw,
            self.dy,
        )
    }
}

impl<const N: usize, const PERSP: bool, S: TexelShader<N, W>, const W: usize> TexRows<'_, N, PERSP, S, W> {
    /// The colours of `W` pixels from their row values of the attributes `ar` and of
    /// `1/w` `wr` (lanes), their column offsets `x = i + ½ − x₀`, the x gradients `d`
    /// and `dw`, and the y gradients `dy` (see [`TexRow`]). Structure of arrays: each
    /// loop is one operation on every lane.
    #[inline(always)]
    fn shade(
        &self,
        ar: [[f32; W]; N],
        wr: [f32; W],
        x: [f32; W],
        d: &[f32; N],
        dw: f32,
        dy: [f32; 3],
    ) -> [u32; W] {
        let TexRows {
            shader,
            image,
            filter,
            simd,
        } = *self;
        // The lookup takes AVX2 wherever the CPU has it; the lanes around it only for
        // the shaders that gain (`LANES_IN_REGISTERS`).
        let lookup = simd;
        let simd = if <S as TexelShader<N, W>>::LANES_IN_REGISTERS {
            simd
        } else {
            Simd::PORTABLE
        };
        let mut a = ar;
        lanes::add_scaled(simd, &mut a, d, &x);
        let q = if PERSP {
            let q = lanes::reciprocal_line(simd, &wr, dw, &x);
            lanes::scale(simd, &mut a, &q);
            q
        } else {
            [1.0; W]
        };
        let (u, v) = (a[0], a[1]);
        let rho = if filter == Filter::Trilinear {
            let [w, h] = image.size().map(|s| s as f32);
            std::array::from_fn(|k| {
                let (dux, dvx, duy, dvy) = if PERSP {
                    (
                        (d[0] - u[k] * dw) * q[k],
                        (d[1] - v[k] * dw) * q[k],
                        (dy[0] - u[k] * dy[2]) * q[k],
                        (dy[1] - v[k] * dy[2]) * q[k],
                    )
                } else {
                    (d[0], d[1], dy[0], dy[1])
                };
                let (fx, fy) = (
                    dux * dux * w * w + dvx * dvx * h * h,
                    duy * duy * w * w + dvy * dvy * h * h,
                );
                (if fx > fy { fx } else { fy }).sqrt()
            })
        } else {
            [0.0; W]
        };
        let t = image.sample_lanes_on(lookup.avx2(), filter, u, v, rho);
        lanes::pack_rgb(simd, &shader.shade(simd, &a, &t))
    }
}

impl<const N: usize, const PERSP: bool, S: TexelShader<N, W>, const W: usize> PixelChunks<N, W>
    for TexRows<'_, N, PERSP, S, W>
{
    /// The row values lane by lane (`a₀ + ∂a/∂y·(y_c − y₀)`, as [`Setup::row_attrs`]),
    /// then [`TexRows::shade`]: the bits a row of [`TexRows::row_of`] gives.
    #[inline(always)]
    fn colors_at(&self, setup: &Setup<N>, i: [i32; W], j: [i32; W]) -> [u32; W] {
        let simd = if <S as TexelShader<N, W>>::LANES_IN_REGISTERS {
            self.simd
        } else {
            Simd::PORTABLE
        };
        let dy = lanes::centre_offsets(simd, &j, setup.y0);
        let ar = lanes::line(simd, &setup.a0, &setup.dady, &dy);
        let [wr] = lanes::line(simd, &[setup.inv_w[0]], &[setup.inv_w[2]], &dy);
        self.shade(
            ar,
            wr,
            lanes::centre_offsets(simd, &i, setup.x0),
            &setup.dadx,
            setup.inv_w[1],
            [setup.dady[0], setup.dady[1], setup.inv_w[2]],
        )
    }
}

impl<'a, const N: usize, const PERSP: bool, S: TexelShader<N, W>, const W: usize> RowChunks<N, W>
    for TexRows<'a, N, PERSP, S, W>
{
    type Row = TexRow<'a, N, PERSP, S, W>;
    #[inline(always)]
    fn row(&self, setup: &Setup<N>, j: usize) -> Self::Row {
        self.row_of(setup, j)
    }
}

/// Fills one textured entity into `band` (its mode, the projection and the depth test
/// matched once here, as in [`super::fill::run`]).
#[allow(clippy::too_many_arguments)]
pub(crate) fn run_entity(
    mesh: &Mesh,
    prep: &RenderCache,
    ctx: &FrameContext,
    mode: ShadingMode,
    material: &Material,
    texture: &Texture,
    band: &mut Band<'_>,
    stats: &mut FrameStats,
) {
    match (ctx.perspective, !band.depth.is_empty()) {
        (false, false) => by_mode::<false, false>(mesh, prep, ctx, mode, material, texture, band, stats),
        (false, true) => by_mode::<false, true>(mesh, prep, ctx, mode, material, texture, band, stats),
        (true, false) => by_mode::<true, false>(mesh, prep, ctx, mode, material, texture, band, stats),
        (true, true) => by_mode::<true, true>(mesh, prep, ctx, mode, material, texture, band, stats),
    }
}

#[allow(clippy::too_many_arguments)]
fn by_mode<const PERSP: bool, const DEPTH: bool>(
    mesh: &Mesh,
    prep: &RenderCache,
    ctx: &FrameContext,
    mode: ShadingMode,
    material: &Material,
    texture: &Texture,
    band: &mut Band<'_>,
    stats: &mut FrameStats,
) {
    let uvs = mesh.uvs().unwrap_or(&[]);
    if uvs.len() != mesh.positions().len() {
        return;
    }
    let uv = |v: u32| uvs[v as usize].to_array();
    let e = Entity {
        mesh,
        prep,
        ctx,
        image: &texture.image,
        filter: texture.filter,
    };
    let rig = &ctx.rig;
    match mode {
        ShadingMode::Flat => {
            if prep.face_parts.len() < prep.faces.len() {
                return;
            }
            let flat = |k: usize| {
                let p = prep.face_parts[k];
                FlatTexel {
                    mul: [p[0], p[1], p[2]],
                    add: [p[3], p[4], p[5]],
                }
            };
            #[cfg(target_arch = "x86_64")]
            if zmm::applies(ctx, band, texture.filter) {
                zmm::fill::<2, PERSP, DEPTH, _>(&e, band, stats, uv, flat);
                return;
            }
            fill::<2, WIDE, PERSP, DEPTH, _>(&e, band, stats, uv, flat);
        }
        ShadingMode::Gouraud => {
            if prep.vertex_parts.len() != mesh.positions().len() {
                return;
            }
            let attrs = |v: u32| {
                let [u, t] = uv(v);
                let p = prep.vertex_parts[v as usize];
                [u, t, p[0], p[1], p[2], p[3], p[4], p[5]]
            };
            #[cfg(target_arch = "x86_64")]
            if zmm::applies(ctx, band, texture.filter) {
                zmm::fill_gouraud::<PERSP, DEPTH>(&e, band, stats, attrs);
                return;
            }
            fill::<8, WIDE, PERSP, DEPTH, _>(&e, band, stats, attrs, |_| GouraudTexel);
        }
        ShadingMode::Phong => {
            let normal = |v: u32| {
                let [u, t] = uv(v);
                let n = prep.normal_view[v as usize];
                [u, t, n.x, n.y, n.z]
            };
            if !PERSP && one_light::applies(rig) {
                with_one_light!(material, rig, |one| {
                    #[cfg(target_arch = "x86_64")]
                    let wide = zmm::applies(ctx, band, texture.filter);
                    #[cfg(not(target_arch = "x86_64"))]
                    let wide = false;
                    if wide {
                        #[cfg(target_arch = "x86_64")]
                        zmm::fill::<5, PERSP, DEPTH, _>(&e, band, stats, normal, |_| OneLightTexel(one));
                    } else {
                        fill::<5, WIDE, PERSP, DEPTH, _>(&e, band, stats, normal, |_| OneLightTexel(one));
                    }
                });
            } else {
                let attrs = |v: u32| {
                    let [u, t, nx, ny, nz] = normal(v);
                    let p = prep.pos_view[v as usize];
                    [u, t, nx, ny, nz, p.x, p.y, p.z]
                };
                with_rig_lanes!(material, rig, |lanes| {
                    match (&lanes, ctx.needs_position()) {
                        (Some(lanes), true) => {
                            fill::<8, LANES, PERSP, DEPTH, _>(&e, band, stats, attrs, |_| {
                                RigLanesTexel(lanes)
                            })
                        }
                        (Some(lanes), false) => {
                            fill::<5, LANES, PERSP, DEPTH, _>(&e, band, stats, normal, |_| {
                                RigLanesTexel(lanes)
                            })
                        }
                        (None, true) => fill::<8, LANES, PERSP, DEPTH, _>(&e, band, stats, attrs, |_| {
                            RigTexel { material, rig }
                        }),
                        (None, false) => fill::<5, LANES, PERSP, DEPTH, _>(&e, band, stats, normal, |_| {
                            RigTexel { material, rig }
                        }),
                    }
                });
            }
        }
    }
}

/// What every face of one textured entity is filled with: its mesh and per-frame
/// results, the frame, and its texture image and filter.
#[derive(Clone, Copy)]
struct Entity<'a> {
    mesh: &'a Mesh,
    prep: &'a RenderCache,
    ctx: &'a FrameContext,
    image: &'a TextureImage,
    filter: Filter,
}

/// The faces of `prep` in the band, each with the attributes `attrs(vertex)` at its
/// corners and the shader `shader(entry)` (entry: its index in `RenderCache::faces`).
#[inline(always)]
fn fill<const N: usize, const W: usize, const PERSP: bool, const DEPTH: bool, S>(
    e: &Entity<'_>,
    band: &mut Band<'_>,
    stats: &mut FrameStats,
    attrs: impl Fn(u32) -> [f32; N],
    shader: impl Fn(usize) -> S,
) where
    S: TexelShader<N> + TexelShader<N, W>,
{
    let Entity {
        mesh,
        prep,
        ctx,
        image,
        filter,
    } = *e;
    let masked = masked_rows(ctx);
    let simd = Simd::detect();
    for (k, tri, flags, end) in faces_in_band(mesh, prep, band.scissor) {
        let cut = flags.cut();
        band.clear_to(end);
        let rows = TexRows::<N, PERSP, S> {
            shader: shader(k),
            image,
            filter,
            simd,
        };
        let wide = TexRows::<N, PERSP, S, W> {
            shader: rows.shader,
            image,
            filter,
            simd,
        };
        // Three calls, not `map`, which the compiler had left out of line.
        let a = [attrs(tri[0]), attrs(tri[1]), attrs(tri[2])];
        if band.aa.is_some() {
            // Anti-aliased: the same colour rows into the band's multisampled storage.
            if !super::fill_samples::passes_over(band, prep, tri, cut) {
                draw_triangle::<N, PERSP, _>(prep, tri, a, cut, ctx, band, stats, |s, band, stats| {
                    super::fill_samples::fill::<N, LANES, _>(s, band, stats, &rows)
                });
            }
        } else if masked {
            draw_triangle::<N, PERSP, _>(prep, tri, a, cut, ctx, band, stats, |s, band, stats| {
                raster_packed::<N, W, DEPTH, _>(s, band, stats, &wide)
            });
        } else {
            let span = |setup: &Setup<N>, j: usize, span: [usize; 2], c: &mut [u32], d: &mut [f32]| {
                chunk_span::<N, DEPTH, _>(&rows, setup, j, span, c, d)
            };
            draw_triangle::<N, PERSP, _>(prep, tri, a, cut, ctx, band, stats, by_spans(span));
        }
    }
}

/// Textured flat, Gouraud and one-light Phong pixels in packed chunks of 16 lanes in
/// AVX-512 registers ([`crate::raster::packed_zmm`]), for nearest and bilinear
/// filtering: the operations of [`TexRows::shade`] with [`FlatTexel`], [`GouraudTexel`]
/// and [`OneLightTexel`], lane by lane in the same order, so the same bits as the 8-lane
/// chunks.
#[cfg(target_arch = "x86_64")]
mod zmm {
    use super::super::fill::{draw_triangle, faces_in_band, masked_rows, raster_zmm, Band};
    use super::super::{FrameContext, FrameStats};
    use super::{Entity, FlatTexel, GouraudTexel, OneLightTexel};
    use crate::optics::power::Power;
    use crate::raster::packed_zmm::{self, ZmmPixels};
    use crate::raster::{ScreenVertex, Setup};
    use crate::texture::{Filter, TextureImage, WindowZmm};
    use std::arch::x86_64::*;

    /// Whether the band's textured flat, Gouraud and one-light Phong faces take this path: a CPU with
    /// AVX-512 F and VL, the masked writers, no anti-aliasing, and a filter without
    /// mip levels.
    #[inline]
    pub(super) fn applies(ctx: &FrameContext, band: &Band<'_>, filter: Filter) -> bool {
        masked_rows(ctx) && band.aa.is_none() && filter != Filter::Trilinear && packed_zmm::available()
    }

    /// The lighting a texel is modulated by, `texel ⊙ m + s`, from a pixel's attributes.
    pub(super) trait ZmmLight<const N: usize>: Copy {
        /// `(m, s)`, three channels of 16 lanes each.
        ///
        /// # Safety
        ///
        /// AVX-512 F enabled in the caller.
        unsafe fn parts(&self, a: &[__m512; N]) -> ([__m512; 3], [__m512; 3]);
    }

    impl ZmmLight<2> for FlatTexel {
        #[inline(always)]
        unsafe fn parts(&self, _: &[__m512; 2]) -> ([__m512; 3], [__m512; 3]) {
            // SAFETY: the caller's AVX-512 F.
            // (No closures: a closure does not take the caller's instruction set.)
            unsafe {
                let [m0, m1, m2] = self.mul;
                let [s0, s1, s2] = self.add;
                (
                    [_mm512_set1_ps(m0), _mm512_set1_ps(m1), _mm512_set1_ps(m2)],
                    [_mm512_set1_ps(s0), _mm512_set1_ps(s1), _mm512_set1_ps(s2)],
                )
            }
        }
    }

    impl<P: Power> ZmmLight<5> for OneLightTexel<'_, P> {
        #[inline(always)]
        unsafe fn parts(&self, a: &[__m512; 5]) -> ([__m512; 3], [__m512; 3]) {
            // SAFETY: the caller's AVX-512 F.
            unsafe { self.0.parts_zmm([a[2], a[3], a[4]]) }
        }
    }

    impl ZmmLight<8> for GouraudTexel {
        #[inline(always)]
        unsafe fn parts(&self, a: &[__m512; 8]) -> ([__m512; 3], [__m512; 3]) {
            ([a[2], a[3], a[4]], [a[5], a[6], a[7]])
        }
    }

    /// Gouraud whose specular part is grey at every corner of the face: `[u, v, M, s]`.
    impl ZmmLight<6> for GouraudTexel {
        #[inline(always)]
        unsafe fn parts(&self, a: &[__m512; 6]) -> ([__m512; 3], [__m512; 3]) {
            ([a[2], a[3], a[4]], [a[5]; 3])
        }
    }

    /// Gouraud whose modulation and specular part are grey at every corner of the
    /// face: `[u, v, m, s]`.
    impl ZmmLight<4> for GouraudTexel {
        #[inline(always)]
        unsafe fn parts(&self, a: &[__m512; 4]) -> ([__m512; 3], [__m512; 3]) {
            ([a[2]; 3], [a[3]; 3])
        }
    }

    /// One triangle's pixels: its lighting, the texture and whether it is bilinear.
    #[derive(Clone, Copy)]
    struct TexZmm<'a, const PERSP: bool, L> {
        light: L,
        image: &'a TextureImage,
        bilinear: bool,
    }

    impl<const N: usize, const PERSP: bool, L: ZmmLight<N>> ZmmPixels<N> for TexZmm<'_, PERSP, L> {
        /// The window of texels a triangle's lookups fall in, where it has one.
        type Triangle = Option<WindowZmm>;

        #[inline(always)]
        unsafe fn triangle(&self, v: &[ScreenVertex<N>; 3]) -> Option<WindowZmm> {
            // The corners' (u, v): the attributes, divided by `1/w` under perspective (a
            // loop, not `map`: a closure does not take the caller's instruction set).
            let mut uv = [[0.0; 2]; 3];
            for (uv, c) in uv.iter_mut().zip(v) {
                let q = if PERSP { c.inv_w } else { 1.0 };
                *uv = [c.attrs[0] / q, c.attrs[1] / q];
            }
            // SAFETY: the caller's AVX2 and AVX-512 F.
            unsafe { self.image.window_zmm(self.bilinear, uv) }
        }

        #[inline(always)]
        unsafe fn colors(
            &self,
            tri: &Option<WindowZmm>,
            setup: &Setup<N>,
            i: __m512i,
            j: __m512i,
            live: u16,
        ) -> __m512i {
            // SAFETY (whole block): the caller's AVX2, AVX-512 F and VL.
            unsafe {
                let (mut a, dy, x) = packed_zmm::attributes(setup, i, j);
                if PERSP {
                    let q = packed_zmm::perspective(setup, dy, x);
                    for a in a.iter_mut() {
                        *a = _mm512_mul_ps(*a, q);
                    }
                }
                let t = self
                    .image
                    .level0_zmm(self.bilinear, tri.as_ref(), live, a[0], a[1]);
                let (m, s) = self.light.parts(&a);
                packed_zmm::pack_rgb([
                    _mm512_add_ps(_mm512_mul_ps(t[0], m[0]), s[0]),
                    _mm512_add_ps(_mm512_mul_ps(t[1], m[1]), s[1]),
                    _mm512_add_ps(_mm512_mul_ps(t[2], m[2]), s[2]),
                ])
            }
        }
    }

    /// The faces of the entity in the band (as [`super::fill`] takes them), each with
    /// the attributes `attrs(vertex)` at its corners and the lighting `light(entry)`;
    /// only where [`applies`] holds.
    #[inline(always)]
    pub(super) fn fill<const N: usize, const PERSP: bool, const DEPTH: bool, L: ZmmLight<N>>(
        e: &Entity<'_>,
        band: &mut Band<'_>,
        stats: &mut FrameStats,
        attrs: impl Fn(u32) -> [f32; N],
        light: impl Fn(usize) -> L,
    ) {
        faces(e, band, stats, attrs, |k, tri, a, cut, band, stats| {
            draw::<N, PERSP, DEPTH, L>(e, tri, a, cut, band, stats, light(k));
        });
    }

    /// Gouraud faces as [`fill`] takes them, with the attributes `[u, v, M, S]` of
    /// `attrs(vertex)`, each face with as few as its lighting needs: where the three
    /// channels of `S` (or of `M` and of `S`) are the same bits at its three corners,
    /// their planes are the same bits too (the clipping, the set-up and the pixels'
    /// attributes treat each attribute alone, by the same operations), so one is
    /// interpolated for all three: `[u, v, M, s]` or `[u, v, m, s]`. A white specular
    /// colour and white lights make `S` grey, a grey `Kd` (a texture's usual white)
    /// `M` too. The same pixels as the eight attributes give.
    #[inline(always)]
    pub(super) fn fill_gouraud<const PERSP: bool, const DEPTH: bool>(
        e: &Entity<'_>,
        band: &mut Band<'_>,
        stats: &mut FrameStats,
        attrs: impl Fn(u32) -> [f32; 8],
    ) {
        let same = |a: &[[f32; 8]; 3], c: usize| {
            a.iter()
                .all(|a| a[c].to_bits() == a[c + 1].to_bits() && a[c].to_bits() == a[c + 2].to_bits())
        };
        faces(e, band, stats, attrs, |_, tri, a, cut, band, stats| {
            match (same(&a, 2), same(&a, 5)) {
                (true, true) => {
                    let grey = |a: &[f32; 8]| [a[0], a[1], a[2], a[5]];
                    let a = [grey(&a[0]), grey(&a[1]), grey(&a[2])];
                    draw::<4, PERSP, DEPTH, _>(e, tri, a, cut, band, stats, GouraudTexel);
                }
                (false, true) => {
                    let grey = |a: &[f32; 8]| [a[0], a[1], a[2], a[3], a[4], a[5]];
                    let a = [grey(&a[0]), grey(&a[1]), grey(&a[2])];
                    draw::<6, PERSP, DEPTH, _>(e, tri, a, cut, band, stats, GouraudTexel);
                }
                _ => draw::<8, PERSP, DEPTH, _>(e, tri, a, cut, band, stats, GouraudTexel),
            }
        });
    }

    /// Each face of the entity in the band (as [`super::fill`] takes them), its band
    /// cleared up to it first: `each(entry, face, its corners' attrs(vertex), whether
    /// the view volume cuts it, band, stats)`.
    #[inline(always)]
    fn faces<const N: usize>(
        e: &Entity<'_>,
        band: &mut Band<'_>,
        stats: &mut FrameStats,
        attrs: impl Fn(u32) -> [f32; N],
        mut each: impl FnMut(usize, [u32; 3], [[f32; N]; 3], bool, &mut Band<'_>, &mut FrameStats),
    ) {
        for (k, tri, flags, end) in faces_in_band(e.mesh, e.prep, band.scissor) {
            band.clear_to(end);
            // Three calls, not `map`, which the compiler had left out of line.
            let a = [attrs(tri[0]), attrs(tri[1]), attrs(tri[2])];
            each(k, tri, a, flags.cut(), band, stats);
        }
    }

    /// Face `tri` of the entity, with the attributes `a` at its corners, lit by `light`,
    /// into the band.
    #[inline(always)]
    fn draw<const N: usize, const PERSP: bool, const DEPTH: bool, L: ZmmLight<N>>(
        e: &Entity<'_>,
        tri: [u32; 3],
        a: [[f32; N]; 3],
        cut: bool,
        band: &mut Band<'_>,
        stats: &mut FrameStats,
        light: L,
    ) {
        let rows = TexZmm::<PERSP, L> {
            light,
            image: e.image,
            bilinear: e.filter == Filter::Bilinear,
        };
        // `applies` checked that the CPU has AVX2, AVX-512 F and VL.
        draw_triangle::<N, PERSP, _>(e.prep, tri, a, cut, e.ctx, band, stats, |s, band, stats| {
            raster_zmm::<N, DEPTH, false, _>(s, band, stats, &rows)
        });
    }
}

/// Sets up one screen triangle and writes its pixels in packed chunks
/// ([`crate::raster::packed::fill_triangle`], depth-tested with `DEPTH`); only called
/// where [`masked_rows`] holds.
#[inline(always)]
fn raster_packed<const N: usize, const W: usize, const DEPTH: bool, R: PixelChunks<N, W>>(
    s: &[crate::raster::ScreenVertex<N>; 3],
    band: &mut Band<'_>,
    stats: &mut FrameStats,
    rows: &R,
) {
    #[cfg(target_arch = "x86_64")]
    {
        // SAFETY: `masked_rows` checked that the CPU has AVX2.
        let w = unsafe {
            crate::raster::packed::fill_triangle::<N, W, DEPTH, R>(
                s,
                band.color,
                band.depth,
                band.scissor,
                rows,
            )
        }
        .expect("a band's colour rows cover its scissor");
        super::fill::record(w, band, stats);
    }
    #[cfg(not(target_arch = "x86_64"))]
    let _ = (s, band, stats, rows);
}
