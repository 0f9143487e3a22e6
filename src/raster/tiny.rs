//! Tiny triangles eight at a time (issue 16): the set-up, the walk and the colours of a
//! batch of triangles of at most [`ROWS`] rows and a few columns each computed in the
//! lanes of AVX2 registers, one triangle a lane, then their pixels written one
//! triangle after the other in the batch's order, so that the image is the one the
//! masked row writers ([`super::masked`]) give triangle by triangle, bit for bit (the
//! proptests below hold the two to each other). Gouraud ([`fill_gouraud`]) and flat
//! ([`fill_flat`]) batches compute their colours in the lanes; per-pixel Phong batches
//! ([`fill_points`]) set up and walk in the lanes, interpolate each pixel's attributes
//! as it is written, and shade the pixels that pass the depth test eight at a time
//! whatever triangle they belong to ([`PointColors`]), so the shading's lanes are
//! full where a triangle of one or two pixels would leave most of a row's chunk
//! empty.
//!
//! Why: on a fine mesh nearly every drawn triangle covers one or two pixels (a 512x256
//! sphere at 640x480 draws 73 820 triangles a frame for 115 816 pixels), and the masked
//! writers spend most of such a triangle's time on its own set-up (the sort by y, the
//! edge slopes, the plane equations) and on the branches that pick its rows, all of it
//! scalar. Here those operations are the same float operations in the same order as
//! [`super::scan`]'s `begin`, `Walk::spans` and `plane_setup`, done on eight triangles
//! at once; the per-pixel values are those of [`super::span::GouraudChunk`]
//! (`a_row + ∂a/∂x·(i + ½ − x₀)`, clamped to the triangle's colour bounds and rounded).
//!
//! A triangle joins a batch when [`fits`] holds: at most [`ROWS`] rows and an x
//! extent below `COLS − 1` pixels, so no span is longer than [`COLS`]. The kernel checks that again on the spans it
//! computes and, should one be longer, writes nothing and says so
//! ([`Filled::Fallback`]): the caller then draws the batch triangle by triangle.
//!
//! ## Design notes
//! Measured on a 2-core AMD EPYC (Zen 4) VM against the build before (60eaaae), Gouraud,
//! `bench --frames 200 --warmup 20`, 5 alternating rounds, medians of per-round ratios;
//! the images are the same (`cmp` of `render --out` PNGs: the 512x256 sphere, the bunny
//! at 640x480 and 1080p, the seed at 1080p, the cow in perspective):
//! - the 512x256 sphere at 640x480: one thread 11.67 → 7.41 ms (0.686), two threads
//!   7.13 → 5.24 ms (0.794); the bunny at 640x480: 4.46 → 3.25 ms (0.715), two threads
//!   2.75 → 2.21 ms (0.839); the bunny at 1080p 0.931 (one thread) and 0.918, 1.027
//!   (two threads, two sets); the seed at 1080p 0.998 and 1.081 (two threads, two sets:
//!   noise, and 0.8 % more fill instructions, the cost of testing each face and of the
//!   batches cut short near the outline); the teapot 0.955.
//! - callgrind, `examples/stage_profile.rs`, 3 frames, fill instructions: sphere 512x256
//!   152.7 → 68.1 M, bunny 640x480 64.3 → 30.1 M, bunny 1080p 106.5 → 102.4 M, seed 1080p
//!   44.0 → 44.3 M. A full batch costs about 1650 instructions, 206 a triangle, where the
//!   masked writers spent about 520 on each of the sphere's drawn faces.
//! - the limits: first at most 4 rows and an extent under 7 columns (4 rows by under 4
//!   columns and 3 by under 3 were no better on the sphere and the bunny at 640x480 and
//!   no different at 1080p within noise). Then 8 rows by under 15 columns, for the
//!   faces of a few pixels at 1080p, which the 4-by-7 limit left to the masked writers
//!   one face at a time (callgrind, 3 frames, fill instructions, 4x8 → 8x16: the bunny
//!   at 1080p 103.9 → 68.2 M, the teapot at 1080p 18.4 → 17.9 M, the seed at 1080p
//!   44.4 → 43.7 M, the cow at 1080p 18.0 → 17.7 M, the bunny and the 512x256 sphere at
//!   640x480 unchanged; 8 by 8 gave 69.5 M on the bunny at 1080p, 12 by 16 and 16 by 24
//!   nothing more). Larger slot arrays cost more than they save: with room for 16 rows
//!   of 24 the same 8-by-16 limit took 80.4 M (stack probes of the bigger frame). Time,
//!   `bench --obj stanford-bunny.obj --size 1920x1080 --frames 100 --warmup 10`, 5
//!   alternating rounds, per-round ratios: 0.870 on one thread, 0.885 on two; the seed
//!   at 1080p on two threads 0.914. A batch cut short with fewer than [`MIN_BATCH`]
//!   triangles goes one by one (callgrind, bunny 1080p: 106.9 → 104.7 M; a minimum of 5:
//!   105.7 M).
//! - lost: the set-up as closures inside the `target_feature` function. They were not
//!   inlined (the gathers were a call a corner), and the colour buffers were zeroed by a
//!   `memset` each batch: about 2780 instructions a batch, against 1650 with
//!   `#[inline(always)]` helpers and uninitialised buffers.
//! - flat faces ([`fill_flat`]), one thread, 7 alternating rounds, per-round ratios
//!   against 60eaaae: the 512x256 sphere 11.96 → 8.87 ms (0.763), the bunny at 640x480
//!   4.82 → 3.94 ms (0.761), the bunny at 1080p 0.996, the seed at 1080p 1.040 (its
//!   fastest frames equal: 1.33 ms both); the same PNGs (`cmp`: those five scenes above
//!   in flat).
//! - per-pixel Phong ([`fill_points`]), the one-light model and the general one: the
//!   same images bit for bit (`cmp` of `render --out` PNGs of 16 scenes in Phong:
//!   the bunny at 640x480 and 1080p, the teapot, the cow and suzanne in perspective,
//!   fandisk, beetle, spot, the seed at 160x120 and 1080p (orthographic and
//!   perspective), the 512x256 sphere, and the scene files `lod_field`, `field`,
//!   `teapot` and `modes`). Callgrind, 3 frames, fill instructions, one light: the
//!   bunny at 640x480 70.1 → 43.0 M, at 1080p 129.3 → 95.3 M. `bench --mode phong
//!   --size 1920x1080 --threads 2`, 5 alternating rounds, per-round ratios: the bunny
//!   0.822 (Mesa's llvmpipe, two threads, in the same rounds: 5.11 times the new
//!   frame, 4.05 the old), the teapot 0.993, the seed (faces too large for a batch)
//!   1.04; one thread, the bunny at 640x480 0.756.
//! - the corners by 16-byte loads and transposes ([`load_lanes`]) instead of
//!   eight-lane gathers, and the depth and colour lines of every span prefetched
//!   before the pixel loop of [`fill_points`] (perf had 8 % of the Phong field's
//!   samples on the depth test's load, `assets/scenes/lod_field_moving.toml`): one
//!   thread, 15 alternating rounds, per-round ratios against 79724f3, the field 0.918
//!   (prefetch alone 0.969, 5 rounds), the 512x256 sphere at 640x480 in Gouraud 0.977;
//!   the same PNGs.
//! - without the depth test (one convex mesh, whose front faces share no pixel, so any
//!   order of writes gives the same image), Gouraud batches write their pixels by
//!   AVX-512 scatters, one per row and pixel column across the eight triangles
//!   ([`scatter_spans`]), where the CPU has AVX-512 F and VL. The scalar loop per
//!   triangle and row it replaces ran 1.6 pixels a triangle on the 512x256 sphere at
//!   640x480, with trip counts that change from one triangle to the next. One thread,
//!   15 alternating rounds: the 512x256 sphere at 640x480 0.845 the time of the
//!   scalar writes; the 1024x512 sphere at 1920x1080 on two threads 0.903 (7 rounds);
//!   the same PNGs (29 scenes and modes, `cmp`). Flat batches without the depth test
//!   too ([`fill_flat`]: no vertex colours and no per-pixel work, each face's colour
//!   scattered): the 512x256 sphere in flat at 640x480, one thread, 0.932 (11 rounds).
//! - without AVX-512, the same writes in any order ([`scatter_spans`] without its
//!   scatters): per row and pixel column, eight scalar stores, each lane's to its pixel
//!   or, where the lane's span does not reach the column, to a slot on the stack, in
//!   place of the loop per triangle and row. AMD EPYC (Zen 3, AVX2 only) VM, 7
//!   alternating rounds, per-round ratios against the loops: the 512x256 sphere at
//!   640x480 on one thread 0.942 in Gouraud and 0.972 in flat, the 1024x512 sphere at
//!   1920x1080 on two threads 0.901, the seed at 1080p 0.967; callgrind, the 512x256
//!   sphere, 3 frames: 218.8 → 206.3 M instructions. The same PNGs (35 scenes, `cmp`).
//! - with the depth test, where the CPU has AVX-512 F, VL and CD, a batch's pixels
//!   are compressed into a list (where, depth, colour, lane; row by row and column by
//!   column), the list tested for a pixel named twice by conflict detection
//!   (`vpconflictd` within each register of 16 and on each pair of 8-lane halves of
//!   two registers), and where none is, depth-tested by one gather and written by two
//!   scatters per register ([`scatter_depth_tested`]): every pixel then meets the
//!   depth the batch found, as the writes in the batch's order would have it. A batch
//!   with a pixel twice (two of its triangles over one pixel: a fold of the mesh) or
//!   more than [`SCATTERED`] pixels goes by the loop per triangle below. AMD EPYC
//!   (Zen 5) VM, 7 alternating rounds against the loop, the same PNGs (51 scenes,
//!   `cmp`): the bunny at 640x480 on one thread 0.871, at 1080p on two threads 0.829,
//!   a bumpy 1 M-triangle mesh at 1080p on two threads 0.899 (5 rounds). With room for
//!   fewer pixels: one register gave the bunny at 640x480 0.913 and the bumpy mesh
//!   0.937 (5 rounds, the list built before its count was known); for the bunny at
//!   1080p (whose batches hold 16 to 112 pixels) 2 registers gave 0.994, 3 0.944, 5
//!   0.871 and 8 0.829; at 640x480 (under 32 a batch) 5 and 8 the same.
//! - per-pixel Phong batches the same way ([`points_scattered`]): each pixel's depth and
//!   attributes computed in the lanes for each row and column (the operations of the
//!   loop per triangle, the same bits), compressed, depth-tested by gathers and
//!   scatters, and those that pass compressed again and shaded [`LANES`] at a time.
//!   7 alternating rounds against the loop, the same PNGs (47 scenes in Phong and
//!   Gouraud, `cmp`): the bunny in Phong at 1080p on two threads 0.955, at 640x480 on
//!   one thread 0.946 (5 rounds); the teapot at 1080p 0.990 (5 rounds).
//! - before that, with the depth test the pixels were written by a scalar loop per
//!   triangle, as they still are without AVX-512 (the order must be the faces'
//!   order where two triangles share a pixel). Tried and dropped for the depth test:
//!   each triangle's
//!   rows by AVX-512 masked loads, compares and masked stores after an 8×8 transpose
//!   per row (the same PNGs): the bunny at 640x480 took 1.086 the time (one thread,
//!   11 alternating rounds), perhaps because a masked load cannot take its data from
//!   the masked store of the triangle before it on the same row (not measured); and
//!   the depth and colour lines of each row prefetched as [`fill_points`] does: the
//!   bunny 1.016 (11 rounds), noise.
//! - on AMD Zen 3 (AVX2 only), the depth-tested writes loop over the rows the batch
//!   has instead of all [`ROWS`], and each row's depth and colour lines are prefetched
//!   as soon as its spans are known, ahead of the colours of that row and the next
//!   (perf had a fifth of the batch's samples on the compare that waits for the
//!   depth load). Callgrind, the bunny, 10 frames: 640x480 20.7 → 19.5 M instructions
//!   a frame, 1080p 40.0 → 39.7 M (the prefetches add 0.2 M). One thread, 9
//!   alternating rounds, per-round ratios against the loop over all rows: the bunny
//!   at 640x480 0.918 (the row bound alone 0.949), at 1080p 0.974; two threads at
//!   1080p 0.938 (the row bound alone 0.974). The same PNGs.
//! - the depth-tested Gouraud batches compiled for AVX-512 F and VL (32 vector
//!   registers instead of 16), AMD EPYC (Zen 5) VM, one thread, 5 alternating rounds:
//!   the bunny at 640x480 took 1.024 the time of the build before, the AVX2 build 1.032
//!   in the same rounds: no gain worth a second copy of the kernel. A first
//!   try had measured 3.0x: with a second caller, [`fill_batch`]'s `array::map`
//!   closures were left out of line, and with them every intrinsic inside
//!   (`channels!`, which writes them out, since).
//! - the depth-tested scatters report what passed as a count and a bit per lane
//!   ([`Passed`]: the lanes' bits or-ed under the pass mask, one instruction a
//!   register) instead of a count per lane (a compare, a mask and a count per lane and
//!   register: 4.4 % of the kernel's samples on the bunny at 640x480), and
//!   [`checked_indices`] checks and fills the corners' indices a register at a time
//!   (its loop over 24 indices had 6.4 %). AMD EPYC (Zen 5) VM, the bunny at 640x480
//!   on one thread, 9 alternating rounds, per-round ratios against the build before:
//!   0.941 (1.251 → 1.184 ms; the first change alone 0.980); the same PNGs (27
//!   scenes, `cmp`).
//! - the pixel lists of the depth-tested scatters, and the Phong batches' attribute
//!   and shading queues, left uninitialised (read only where written: the list's
//!   loads masked by its length or the pass mask): their zeroing had 7 % of the
//!   Gouraud kernel's samples, and the Phong batches zeroed about 6.6 KB a batch; the
//!   rectangle of the lanes that wrote in lanes, not by a loop over their bits (3.8 %).
//!   9 alternating rounds, per-round ratios against 8fdad5c, one thread, 640x480: the
//!   bunny in Gouraud 0.844 (the fastest frames 0.927, where the two changes above
//!   gave 0.955), in Phong 0.845 (1.281 → 1.100 ms); the bumpy million-face mesh at
//!   1080p on two threads 0.827 (5 rounds, 23.8 → 17.8 ms). The same PNGs.
//! - the Phong batches' shading queue read a group at a time: each attribute by one
//!   masked load and a blend (the lanes past the last pixel repeat the group's
//!   first, as before), the colours written by one masked scatter, where eight
//!   scalar loads an attribute and eight bounds-checked stores had been. 9 alternating
//!   rounds against the build before, the same PNGs: the bunny in Phong at 640x480 on
//!   one thread 0.939 (1.031 → 0.970 ms), at 1080p on two threads 0.890 (7 rounds).
//! - no gain either: the Phong queue of a batch of at most 16 pixels kept compressed
//!   in registers and shaded from their halves (`perf` had 15 % of the kernel's
//!   samples on the queue's masked loads): 9 alternating rounds, the bunny in Phong at
//!   640x480 on one thread, 1.070 the time (fastest frames 1.045); the kernel's share
//!   50.4, 48.3, 49.4 % against 50.0, 49.5, 46.0 %. Not kept.
//! - no gain: a batch of at most 16 pixels listed in one 512-bit register a field
//!   (each row and column's lanes compressed and expanded after the last, so that
//!   the conflict test, the gather and the scatters read registers, not the 16-lane
//!   loads of a list written by 8-lane stores, which cannot take their data from
//!   them). `perf` put the kernel at 45.3, 43.4 and 46.1 % of the bunny's frame at
//!   640x480 against 47.2, 47.2 and 47.1 %, but 15 alternating rounds gave 0.991 the
//!   time (fastest frames 0.993): not kept.
//! - lost: the depth-tested batch resolved in a tile of 16 columns by up to 16 rows
//!   held in 512-bit rows on the stack (each triangle's row span a 16-bit mask, its
//!   depths and colours computed for the tile row's 16 columns at once, the rows
//!   written back once under the mask of what passed; no list, no conflict test, no
//!   gather or scatter, and folds resolved in order). The same PNGs, but the bunny at
//!   640x480 on one thread took 1.214 the time (7 rounds): a span of one or two
//!   pixels used 2 of the 16 lanes, where the lanes across the batch's triangles are
//!   mostly full, and its loop over each triangle's rows branched on empty spans.

use super::masked::Written;
use super::Scissor;

/// `[e(0), e(1), e(2)]` for the three channels, written out: an `array::map` closure is
/// a function of its own, which does not take its caller's `target_feature`s, so where
/// the inliner declines it every intrinsic inside becomes a call. That happened to
/// [`fill_batch`] once it had a second caller with the same parameters: the bunny at
/// 640x480 took 3.25x the time (perf: `_mm256_mul_ps` and `_mm256_add_ps` out of line),
/// where written out it takes 1.001 the time of the closures (7 rounds).
macro_rules! channels {
    (|$k:ident| $e:expr) => {
        [
            {
                let $k = 0;
                $e
            },
            {
                let $k = 1;
                $e
            },
            {
                let $k = 2;
                $e
            },
        ]
    };
}

/// Triangles in a batch (the lanes of one AVX2 register).
pub const LANES: usize = 8;
/// The most rows a triangle of a batch may have.
pub const ROWS: usize = 8;
/// The most pixels a row span of a batch's triangle may have.
pub const COLS: usize = 16;
/// The fewest triangles worth a batch: fewer (a batch cut short by a larger triangle
/// that must be drawn after it) are drawn one by one, which costs them less.
pub const MIN_BATCH: usize = 3;

/// Whether a triangle whose rows are `rows` (`[first, end)`, as the view-volume system
/// found them) and whose vertices' x coordinates are `xs` may join a batch:
/// [`fits_rows`] and [`fits_columns`]. NaN coordinates may pass: such a triangle has a
/// NaN area and draws nothing either way.
#[inline(always)]
pub fn fits(rows: [u32; 2], xs: [f32; 3]) -> bool {
    fits_rows(rows) && fits_columns(xs)
}

/// The first half of [`fits`], which reads no vertex: at most [`ROWS`] rows.
#[inline(always)]
pub fn fits_rows(rows: [u32; 2]) -> bool {
    rows[1].wrapping_sub(rows[0]) <= ROWS as u32
}

/// The second half of [`fits`]: an x extent below `COLS − 1` pixels, so that no row
/// span is longer than [`COLS`].
#[inline(always)]
pub fn fits_columns(xs: [f32; 3]) -> bool {
    // Plain compares (one `minss`/`maxss` each), not `f32::min`'s NaN handling (which
    // costs a compare and three logic operations more each); with a NaN coordinate the
    // triangle may pass or not, as [`fits`] says.
    let (min, max) = (
        |a: f32, b: f32| if a < b { a } else { b },
        |a: f32, b: f32| if a > b { a } else { b },
    );
    let lo = min(min(xs[0], xs[1]), xs[2]);
    let hi = max(max(xs[0], xs[1]), xs[2]);
    hi - lo < (COLS - 1) as f32
}

/// Up to [`LANES`] triangles (vertex indices) waiting to be filled together.
#[derive(Debug, Clone, Copy, Default)]
pub struct Batch {
    /// Corner `k` of triangle `l` at `tris[k][l]`.
    tris: [[u32; LANES]; 3],
    /// Each triangle's colour, for flat shading ([`fill_flat`]).
    colors: [u32; LANES],
    len: usize,
}

impl Batch {
    /// Adds a triangle; returns whether the batch is now full.
    #[inline(always)]
    pub fn push(&mut self, tri: [u32; 3]) -> bool {
        let l = self.len;
        self.tris[0][l] = tri[0];
        self.tris[1][l] = tri[1];
        self.tris[2][l] = tri[2];
        self.len += 1;
        self.len == LANES
    }

    /// Adds a flat triangle of colour `color` (`0x00RRGGBB`); returns whether the
    /// batch is now full.
    #[inline(always)]
    pub fn push_flat(&mut self, tri: [u32; 3], color: u32) -> bool {
        self.colors[self.len] = color;
        self.push(tri)
    }

    /// The colour of flat triangle `l` (`l < len`).
    #[inline(always)]
    pub fn color(&self, l: usize) -> u32 {
        self.colors[l]
    }

    /// Triangle `l` of the batch (`l < len`).
    #[inline(always)]
    pub fn triangle(&self, l: usize) -> [u32; 3] {
        [self.tris[0][l], self.tris[1][l], self.tris[2][l]]
    }

    /// How many triangles wait.
    #[inline(always)]
    pub fn len(&self) -> usize {
        self.len
    }

    /// Empties the batch.
    #[inline(always)]
    pub fn clear(&mut self) {
        self.len = 0;
    }

    /// Whether no triangle waits.
    #[inline(always)]
    pub fn is_empty(&self) -> bool {
        self.len == 0
    }
}

/// What [`fill_gouraud`] did.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Filled {
    /// The batch is written: the pixels and the rectangle that holds them (the union of
    /// the walks' bounds of the triangles that wrote pixels, as the masked writers give
    /// each).
    Done(Written),
    /// Nothing was written (a triangle of more than [`ROWS`] rows or with a span longer
    /// than [`COLS`], an index outside the vertex arrays, or buffers too short for the
    /// scissor): draw the triangles one by one.
    Fallback,
}

/// Fills the Gouraud triangles of `batch` (in their order) whose vertex `v` has the
/// screen position `screen[v]` (`[x, y, z, 1/w]`) and the colour `colors[v]` (in
/// `[0, 1]`; scaled to 8-bit steps and, with `PERSP`, multiplied by `1/w` here, as the
/// fill does for the masked writers) into `color` (and, with `DEPTH`, depth-tested
/// against `depth`), which hold the rows of `scissor`: the same pixels, colours and
/// depths as [`super::masked::fill_triangle`] with Gouraud rows gives for each
/// triangle in turn.
///
/// # Safety
///
/// The CPU must support AVX2 ([`super::masked::available`]).
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
pub unsafe fn fill_gouraud<const PERSP: bool, const DEPTH: bool>(
    batch: &Batch,
    screen: &[[f32; 4]],
    colors: &[[f32; 3]],
    color: &mut [u32],
    depth: &mut [f32],
    scissor: Scissor,
) -> Filled {
    // SAFETY: AVX2 is enabled here, AVX-512 F and VL where `avx512` found them.
    unsafe {
        if !DEPTH && super::masked::avx512() {
            fill_gouraud_scattered::<PERSP>(batch, screen, colors, color, scissor)
        } else if DEPTH && avx512cd() {
            fill_gouraud_depth_scattered::<PERSP>(batch, screen, colors, color, depth, scissor)
        } else {
            fill_batch::<false, PERSP, DEPTH, false>(batch, screen, colors, color, depth, scissor)
        }
    }
}

/// [`fill_gouraud`] without the depth test, the pixels written by AVX-512 scatters
/// (see [`scatter_spans`]).
///
/// # Safety
///
/// The CPU must support AVX2 and AVX-512 F and VL.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,avx512f,avx512vl")]
unsafe fn fill_gouraud_scattered<const PERSP: bool>(
    batch: &Batch,
    screen: &[[f32; 4]],
    colors: &[[f32; 3]],
    color: &mut [u32],
    scissor: Scissor,
) -> Filled {
    // SAFETY: AVX2, AVX-512 F and VL are enabled here.
    unsafe { fill_batch::<false, PERSP, false, true>(batch, screen, colors, color, &mut [], scissor) }
}

/// [`fill_gouraud`] with the depth test, the pixels of a batch written by AVX-512
/// gathers and scatters where no two of them are the same pixel
/// ([`scatter_depth_tested`]), one by one otherwise.
///
/// # Safety
///
/// The CPU must support AVX2 and AVX-512 F, VL and CD ([`avx512cd`]).
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,avx512f,avx512vl,avx512cd")]
unsafe fn fill_gouraud_depth_scattered<const PERSP: bool>(
    batch: &Batch,
    screen: &[[f32; 4]],
    colors: &[[f32; 3]],
    color: &mut [u32],
    depth: &mut [f32],
    scissor: Scissor,
) -> Filled {
    // SAFETY: AVX2, AVX-512 F, VL and CD are enabled here.
    unsafe { fill_batch::<false, PERSP, true, true>(batch, screen, colors, color, depth, scissor) }
}

/// Whether the CPU has AVX-512 F and VL ([`super::masked::avx512`]) and CD (conflict
/// detection), for the depth-tested scatters (std caches the checks).
#[cfg(target_arch = "x86_64")]
#[inline]
fn avx512cd() -> bool {
    super::masked::avx512() && std::arch::is_x86_feature_detected!("avx512cd")
}

/// [`fill_gouraud`] for flat triangles, each in its colour ([`Batch::push_flat`]): the
/// same pixels and depths as [`super::masked::fill_triangle`] with one colour per
/// triangle (the depth is interpolated on screen, so the projection does not matter).
///
/// # Safety
///
/// The CPU must support AVX2 ([`super::masked::available`]).
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
pub unsafe fn fill_flat<const DEPTH: bool>(
    batch: &Batch,
    screen: &[[f32; 4]],
    color: &mut [u32],
    depth: &mut [f32],
    scissor: Scissor,
) -> Filled {
    // SAFETY: AVX2 is enabled here, AVX-512 F and VL where `avx512` found them.
    unsafe {
        if !DEPTH && super::masked::avx512() {
            fill_flat_scattered(batch, screen, color, scissor)
        } else if DEPTH && avx512cd() {
            fill_flat_depth_scattered(batch, screen, color, depth, scissor)
        } else {
            fill_batch::<true, false, DEPTH, false>(batch, screen, &[], color, depth, scissor)
        }
    }
}

/// [`fill_flat`] without the depth test, the pixels written by AVX-512 scatters (see
/// [`scatter_spans`]).
///
/// # Safety
///
/// The CPU must support AVX2 and AVX-512 F and VL.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,avx512f,avx512vl")]
unsafe fn fill_flat_scattered(
    batch: &Batch,
    screen: &[[f32; 4]],
    color: &mut [u32],
    scissor: Scissor,
) -> Filled {
    // SAFETY: AVX2, AVX-512 F and VL are enabled here.
    unsafe { fill_batch::<true, false, false, true>(batch, screen, &[], color, &mut [], scissor) }
}

/// [`fill_flat`] with the depth test, written as [`fill_gouraud`]'s depth-tested
/// batches are with AVX-512 ([`scatter_depth_tested`]).
///
/// # Safety
///
/// The CPU must support AVX2 and AVX-512 F, VL and CD ([`avx512cd`]).
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,avx512f,avx512vl,avx512cd")]
unsafe fn fill_flat_depth_scattered(
    batch: &Batch,
    screen: &[[f32; 4]],
    color: &mut [u32],
    depth: &mut [f32],
    scissor: Scissor,
) -> Filled {
    // SAFETY: AVX2, AVX-512 F, VL and CD are enabled here.
    unsafe { fill_batch::<true, false, true, true>(batch, screen, &[], color, depth, scissor) }
}

#[cfg(target_arch = "x86_64")]
use std::arch::x86_64::*;
#[cfg(target_arch = "x86_64")]
use std::mem::MaybeUninit;

/// `v < lo ? … : …` clamps by compares: `min(max(v, lo), hi)` (`vmaxps`, `vminps`), as
/// [`super::span::clamp`] (NaN to `lo`).
#[cfg(target_arch = "x86_64")]
#[inline(always)]
unsafe fn clamp8(v: __m256, lo: __m256, hi: __m256) -> __m256 {
    unsafe { _mm256_min_ps(_mm256_max_ps(v, lo), hi) }
}

/// One compare-and-swap of [`super::scan`]'s `sort_by_y` on eight triangles' corners
/// `[x, y, z, 1/w, attributes…]`: swapped where `b.y < a.y`.
#[cfg(target_arch = "x86_64")]
#[inline(always)]
unsafe fn sort_pair<const K: usize>(a: &mut [__m256; K], b: &mut [__m256; K]) {
    unsafe {
        let swap = _mm256_cmp_ps::<_CMP_LT_OQ>(b[1], a[1]);
        for k in 0..K {
            let (p, q) = (a[k], b[k]);
            a[k] = _mm256_blendv_ps(p, q, swap);
            b[k] = _mm256_blendv_ps(q, p, swap);
        }
    }
}

/// Components `0..C` (`C` is 3 or 4) of the items `items[idx[l]]`, lane by lane: the
/// vertices' screen positions (`C = 4`) and their colours, normals or positions
/// (`C = 3`), by [`load_lanes`].
///
/// # Safety
///
/// AVX2, and every index of `idx` below `items.len()`.
#[cfg(target_arch = "x86_64")]
#[inline(always)]
unsafe fn gather<const C: usize>(items: &[[f32; C]], idx: &[u32; LANES]) -> [__m256; C] {
    unsafe {
        let p = items.as_ptr().cast();
        if C == 3 && below(idx, items.len().wrapping_sub(1)) {
            load_lanes::<C, true>(p, C, idx)
        } else {
            load_lanes::<C, false>(p, C, idx)
        }
    }
}

/// Whether every index of `idx` is below `n` (false when `n` does not fit an `i32`
/// above 0, as for `usize::MAX`).
///
/// # Safety
///
/// AVX2.
#[cfg(target_arch = "x86_64")]
#[inline(always)]
unsafe fn below(idx: &[u32; LANES], n: usize) -> bool {
    unsafe {
        let Ok(n) = u32::try_from(n) else { return false };
        if n == 0 {
            return false;
        }
        let v = _mm256_loadu_si256(idx.as_ptr().cast());
        let last = _mm256_set1_epi32((n - 1) as i32);
        // Unsigned `v ≤ n − 1` ⇔ `max(v, n − 1) = n − 1`.
        _mm256_movemask_epi8(_mm256_cmpeq_epi32(_mm256_max_epu32(v, last), last)) == -1
    }
}

/// Floats `0..C` (`C ≤ 4`) of the items of `stride` (3 or 4) floats at `p + stride·idx[l]`,
/// lane by lane: what eight-lane gathers give, bit for bit, without them (they are slow
/// on the CPUs measured; on an AMD Zen 4 VM the Phong field of
/// `assets/scenes/lod_field_moving.toml` took 0.96 the time, one thread, with the
/// batches' corners loaded this way). Each item is one 16-byte load, the items `l` and
/// `l + 4` share a register, and a 4×4 transpose per half turns them into lanes. When
/// `stride` is 3 the load reads the float after the item too: with `WIDE` the caller
/// guarantees that float readable (the item is not its array's last), and the load is a
/// plain one; without, it is masked to 12 bytes, so the last item of an array reads
/// nothing past it. The masked load cost time: the view-volume kernel's masked loads
/// of the faces' vertex indices were its hottest instructions (perf), and with the
/// plain loads wherever an item is not its array's last (here, in the vertex lanes and
/// in the view-volume kernel) the 512x256 sphere at 640x480 took 0.924 the time and
/// the bunny 0.977 (one thread, 21 and 11 alternating rounds, AMD Zen 4 VM; the same
/// PNGs).
///
/// # Safety
///
/// AVX2, and every item `p + stride·idx[l] .. + stride` readable (`.. + 4` with `WIDE`).
#[cfg(target_arch = "x86_64")]
#[inline(always)]
pub(crate) unsafe fn load_lanes<const C: usize, const WIDE: bool>(
    p: *const f32,
    stride: usize,
    idx: &[u32; LANES],
) -> [__m256; C] {
    const { assert!(C <= 4) };
    unsafe {
        let pair = |k| pair::<WIDE>(p, idx, k, stride);
        let (r0, r1) = (pair(0), pair(1));
        let (r2, r3) = (pair(2), pair(3));
        let all = transpose4(r0, r1, r2, r3);
        let mut out = [_mm256_setzero_ps(); C];
        out.copy_from_slice(&all[..C]);
        out
    }
}

/// The 4×4 transpose of each 128-bit half of `a, b, c, d`: register `j` of the result
/// holds element `j` of `a, b, c, d` in each half. It is its own inverse, so it turns
/// items into lanes ([`load_lanes`]) and lanes into items.
///
/// # Safety
///
/// AVX.
#[cfg(target_arch = "x86_64")]
#[inline(always)]
pub(crate) unsafe fn transpose4(a: __m256, b: __m256, c: __m256, d: __m256) -> [__m256; 4] {
    unsafe {
        let (t0, t1) = (_mm256_unpacklo_ps(a, b), _mm256_unpackhi_ps(a, b));
        let (t2, t3) = (_mm256_unpacklo_ps(c, d), _mm256_unpackhi_ps(c, d));
        [
            _mm256_shuffle_ps::<0b01_00_01_00>(t0, t2),
            _mm256_shuffle_ps::<0b11_10_11_10>(t0, t2),
            _mm256_shuffle_ps::<0b01_00_01_00>(t1, t3),
            _mm256_shuffle_ps::<0b11_10_11_10>(t1, t3),
        ]
    }
}

/// Items `idx[k]` and `idx[k + 4]` of the `stride`-float items at `p`, in the low and
/// high halves of a register.
///
/// # Safety
///
/// AVX, and both items readable (16 bytes with `WIDE`).
#[cfg(target_arch = "x86_64")]
#[inline(always)]
unsafe fn pair<const WIDE: bool>(p: *const f32, idx: &[u32; LANES], k: usize, stride: usize) -> __m256 {
    unsafe {
        let lo = load_item::<WIDE>(p.add(idx[k] as usize * stride), stride);
        let hi = load_item::<WIDE>(p.add(idx[k + 4] as usize * stride), stride);
        _mm256_insertf128_ps::<1>(_mm256_castps128_ps256(lo), hi)
    }
}

/// The `stride` (3 or 4) floats at `p` in the low lanes of a register (when `stride` is
/// 3, the fourth is the next float with `WIDE`, else zero and not read).
///
/// # Safety
///
/// AVX, and `p` readable for `stride` floats (4 with `WIDE`).
#[cfg(target_arch = "x86_64")]
#[inline(always)]
unsafe fn load_item<const WIDE: bool>(p: *const f32, stride: usize) -> __m128 {
    unsafe {
        if stride == 4 || WIDE {
            _mm_loadu_ps(p)
        } else {
            _mm_maskload_ps(p, _mm_setr_epi32(-1, -1, -1, 0))
        }
    }
}

/// Corner `k` of the eight triangles: `[x, y, z, 1/w, r, g, b]` (colours in 8-bit
/// steps, times `1/w` with `PERSP`; zero, and not read, with `FLAT`) and the colours
/// without the `1/w`.
///
/// # Safety
///
/// AVX2, and every index of `idx` below `screen`'s and `colors`' lengths, which are at
/// most `i32::MAX / 4` and `i32::MAX / 3`.
#[cfg(target_arch = "x86_64")]
#[inline(always)]
unsafe fn corner<const FLAT: bool, const PERSP: bool>(
    idx: &[u32; LANES],
    screen: &[[f32; 4]],
    colors: &[[f32; 3]],
) -> ([__m256; 7], [__m256; 3]) {
    unsafe {
        let [x, y, z, w] = gather(screen, idx);
        if FLAT {
            let zero = _mm256_setzero_ps();
            return ([x, y, z, w, zero, zero, zero], [zero; 3]);
        }
        let steps = _mm256_set1_ps(255.0);
        let c = gather(colors, idx);
        let c = channels!(|k| _mm256_mul_ps(c[k], steps));
        let a = if PERSP {
            channels!(|k| _mm256_mul_ps(c[k], w))
        } else {
            c
        };
        ([x, y, z, w, a[0], a[1], a[2]], c)
    }
}

/// Corner `k` of the eight triangles for [`fill_points`]: `[x, y, z, 1/w, n…, p…]`,
/// the normal `n` from `normals` and (`N = 6`) the position `p` from `positions`,
/// each times `1/w` with `PERSP`; the lanes past `4 + N` are zero.
///
/// # Safety
///
/// AVX2, and every index of `idx` below the lengths of `screen`, `normals` and (`N =
/// 6`) `positions`, which are at most `i32::MAX / 4` and `i32::MAX / 3`.
#[cfg(target_arch = "x86_64")]
#[inline(always)]
unsafe fn corner_points<const N: usize, const PERSP: bool>(
    idx: &[u32; LANES],
    screen: &[[f32; 4]],
    normals: &[[f32; 3]],
    positions: &[[f32; 3]],
) -> [__m256; 10] {
    unsafe {
        let [x, y, z, w] = gather(screen, idx);
        let mut out = [_mm256_setzero_ps(); 10];
        out[..4].copy_from_slice(&[x, y, z, w]);
        out[4..7].copy_from_slice(&gather(normals, idx));
        if N == 6 {
            out[7..10].copy_from_slice(&gather(positions, idx));
        }
        if PERSP {
            for a in &mut out[4..4 + N] {
                *a = _mm256_mul_ps(*a, w);
            }
        }
        out
    }
}

/// `[∂q/∂x, ∂q/∂y]` of `plane_setup` for value `k` of the sorted corners.
#[cfg(target_arch = "x86_64")]
#[inline(always)]
unsafe fn gradient<const K: usize>(
    a: &[__m256; K],
    b: &[__m256; K],
    c: &[__m256; K],
    k: usize,
    e: [__m256; 4],
    inv: __m256,
) -> [__m256; 2] {
    unsafe {
        let [e1x, e1y, e2x, e2y] = e;
        let (d1, d2) = (_mm256_sub_ps(b[k], a[k]), _mm256_sub_ps(c[k], a[k]));
        [
            _mm256_mul_ps(_mm256_sub_ps(_mm256_mul_ps(d1, e2y), _mm256_mul_ps(d2, e1y)), inv),
            _mm256_mul_ps(_mm256_sub_ps(_mm256_mul_ps(d2, e1x), _mm256_mul_ps(d1, e2x)), inv),
        ]
    }
}

/// Stores eight lanes.
#[cfg(target_arch = "x86_64")]
#[inline(always)]
unsafe fn store_i(dst: &mut [i32; LANES], v: __m256i) {
    unsafe { _mm256_storeu_si256(dst.as_mut_ptr().cast(), v) }
}

/// Stores eight lanes.
#[cfg(target_arch = "x86_64")]
#[inline(always)]
unsafe fn store_f(dst: &mut [f32; LANES], v: __m256) {
    unsafe { _mm256_storeu_ps(dst.as_mut_ptr(), v) }
}

/// What the set-up of [`super::scan`]'s `begin` gives for eight sorted triangles, the
/// same for every kind of batch: the corners, the edges and their slopes, the rows and
/// padded columns, and which lanes draw.
#[cfg(target_arch = "x86_64")]
#[derive(Clone, Copy)]
struct Edges {
    x0: __m256,
    y0: __m256,
    x1: __m256,
    y1: __m256,
    /// `[e1x, e1y, e2x, e2y]`: corner 1 and corner 2 less corner 0.
    e: [__m256; 4],
    area: __m256,
    s01: __m256,
    s02: __m256,
    s12: __m256,
    split: __m256,
    right_long: __m256,
    row0: __m256,
    row1: __m256,
    col0: __m256,
    col1: __m256,
    live: __m256,
    /// `row0` less the band's first row, as integers.
    band_row: __m256i,
    /// Rows of the tallest triangle that draws.
    tallest: __m256,
}

/// Sorts the corners by `y` and sets up their walk ([`Edges`]).
///
/// # Safety
///
/// AVX2.
#[cfg(target_arch = "x86_64")]
#[inline(always)]
unsafe fn edges<const K: usize>(
    a: &mut [__m256; K],
    b: &mut [__m256; K],
    c: &mut [__m256; K],
    scissor: Scissor,
) -> Edges {
    unsafe {
        let (zero, half) = (_mm256_setzero_ps(), _mm256_set1_ps(0.5));
        sort_pair(a, b);
        sort_pair(b, c);
        sort_pair(a, b);
        let (x0, y0, x1, y1, x2, y2) = (a[0], a[1], b[0], b[1], c[0], c[1]);
        let (e1x, e1y) = (_mm256_sub_ps(x1, x0), _mm256_sub_ps(y1, y0));
        let (e2x, e2y) = (_mm256_sub_ps(x2, x0), _mm256_sub_ps(y2, y0));
        let area = _mm256_sub_ps(_mm256_mul_ps(e1x, e2y), _mm256_mul_ps(e2x, e1y));
        let magnitude = _mm256_castsi256_ps(_mm256_set1_epi32(i32::MAX));
        let abs_area = _mm256_and_ps(area, magnitude);
        let proper = _mm256_and_ps(
            _mm256_cmp_ps::<_CMP_GT_OQ>(abs_area, zero),
            _mm256_cmp_ps::<_CMP_LT_OQ>(abs_area, _mm256_set1_ps(f32::INFINITY)),
        );
        // `begin`: the rows, within the scissor, and the padded columns
        // (`column_range`).
        let row0 = _mm256_max_ps(
            _mm256_ceil_ps(_mm256_sub_ps(y0, half)),
            _mm256_set1_ps(scissor.row0 as f32),
        );
        let row1 = _mm256_min_ps(
            _mm256_ceil_ps(_mm256_sub_ps(y2, half)),
            _mm256_set1_ps(scissor.row1 as f32),
        );
        let w = _mm256_set1_ps(scissor.width as f32);
        let (xmin, xmax) = (
            _mm256_min_ps(x2, _mm256_min_ps(x1, x0)),
            _mm256_max_ps(x2, _mm256_max_ps(x1, x0)),
        );
        let m = _mm256_max_ps(_mm256_and_ps(xmin, magnitude), _mm256_and_ps(xmax, magnitude));
        let pad = _mm256_mul_ps(_mm256_set1_ps(1e-5), _mm256_add_ps(_mm256_set1_ps(1.0), m));
        let col0 = clamp8(
            _mm256_ceil_ps(_mm256_sub_ps(_mm256_sub_ps(xmin, pad), half)),
            zero,
            w,
        );
        let col1 = clamp8(
            _mm256_ceil_ps(_mm256_sub_ps(_mm256_add_ps(xmax, pad), half)),
            zero,
            w,
        );
        let live = _mm256_and_ps(
            proper,
            _mm256_and_ps(
                _mm256_cmp_ps::<_CMP_LT_OQ>(row0, row1),
                _mm256_cmp_ps::<_CMP_LT_OQ>(col0, col1),
            ),
        );
        // Edge slopes `dy > 0 ? dx / dy : 0`, each from its upper endpoint.
        let s02 = _mm256_and_ps(_mm256_div_ps(e2x, e2y), _mm256_cmp_ps::<_CMP_GT_OQ>(e2y, zero));
        let s01 = _mm256_and_ps(_mm256_div_ps(e1x, e1y), _mm256_cmp_ps::<_CMP_GT_OQ>(e1y, zero));
        let (e3x, e3y) = (_mm256_sub_ps(x2, x1), _mm256_sub_ps(y2, y1));
        let s12 = _mm256_and_ps(_mm256_div_ps(e3x, e3y), _mm256_cmp_ps::<_CMP_GT_OQ>(e3y, zero));
        Edges {
            x0,
            y0,
            x1,
            y1,
            e: [e1x, e1y, e2x, e2y],
            area,
            s01,
            s02,
            s12,
            split: _mm256_ceil_ps(_mm256_sub_ps(y1, half)),
            right_long: _mm256_cmp_ps::<_CMP_LT_OQ>(area, zero),
            row0,
            row1,
            col0,
            col1,
            live,
            band_row: _mm256_cvttps_epi32(_mm256_sub_ps(row0, _mm256_set1_ps(scissor.row0 as f32))),
            tallest: _mm256_and_ps(_mm256_sub_ps(row1, row0), live),
        }
    }
}

/// Row `k` of the eight triangles' walks.
#[cfg(target_arch = "x86_64")]
#[derive(Clone, Copy)]
struct RowSpans {
    /// `y_c − y0` of the row's centre.
    dy: __m256,
    /// The first column of each span.
    first: __m256i,
    /// Each span's length (0 past a triangle's last row, and where it draws nothing).
    len: __m256i,
    /// Where each span starts in the band: `(row − scissor.row0)·width + first`.
    at: __m256i,
    /// The longest span over the lanes.
    longest: i32,
}

/// Whether row `k` is one of the tallest triangle's (else no lane has it).
///
/// # Safety
///
/// AVX2.
#[cfg(target_arch = "x86_64")]
#[inline(always)]
unsafe fn has_row(e: &Edges, k: usize) -> bool {
    unsafe { _mm256_movemask_ps(_mm256_cmp_ps::<_CMP_LT_OQ>(_mm256_set1_ps(k as f32), e.tallest)) != 0 }
}

/// The spans of row `k` of the walks of `e` (`Walk::spans`).
///
/// # Safety
///
/// AVX2.
#[cfg(target_arch = "x86_64")]
#[inline(always)]
unsafe fn row_spans(e: &Edges, k: usize, scissor: Scissor) -> RowSpans {
    unsafe {
        let (zero, half) = (_mm256_setzero_ps(), _mm256_set1_ps(0.5));
        let col_end = _mm256_set1_ps(scissor.width as f32 + 0.5);
        let rows = _mm256_add_ps(e.row0, _mm256_set1_ps(k as f32));
        let yc = _mm256_add_ps(rows, half);
        let dy = _mm256_sub_ps(yc, e.y0);
        let long = _mm256_add_ps(e.x0, _mm256_mul_ps(dy, e.s02));
        let upper = _mm256_add_ps(e.x0, _mm256_mul_ps(dy, e.s01));
        let lower = _mm256_add_ps(e.x1, _mm256_mul_ps(_mm256_sub_ps(yc, e.y1), e.s12));
        let short = _mm256_blendv_ps(lower, upper, _mm256_cmp_ps::<_CMP_LT_OQ>(rows, e.split));
        let xl = _mm256_blendv_ps(long, short, e.right_long);
        let xr = _mm256_blendv_ps(short, long, e.right_long);
        // `column::<true>`: `⌈clamp(x, 0, width + ½) − ½⌉`.
        let b0 = _mm256_cvttps_epi32(_mm256_ceil_ps(_mm256_sub_ps(clamp8(xl, zero, col_end), half)));
        let b1 = _mm256_cvttps_epi32(_mm256_ceil_ps(_mm256_sub_ps(clamp8(xr, zero, col_end), half)));
        // Rows from `row1` on (and lanes that draw nothing) have empty spans.
        let on = _mm256_castps_si256(_mm256_and_ps(e.live, _mm256_cmp_ps::<_CMP_LT_OQ>(rows, e.row1)));
        let len = _mm256_max_epi32(
            _mm256_sub_epi32(_mm256_and_si256(b1, on), b0),
            _mm256_setzero_si256(),
        );
        let width = _mm256_set1_epi32(scissor.width as i32);
        let row_at = _mm256_mullo_epi32(_mm256_add_epi32(e.band_row, _mm256_set1_epi32(k as i32)), width);
        // The longest span of the row, over all lanes (the unused ones repeat lane 0).
        let longest = lane_extreme::<true>(len);
        RowSpans {
            dy,
            first: b0,
            len,
            at: _mm256_add_epi32(row_at, b0),
            longest,
        }
    }
}

/// Each triangle's walk bounds `[row0, row1, col0, col1]`, lane by lane.
///
/// # Safety
///
/// AVX2.
#[cfg(target_arch = "x86_64")]
#[inline(always)]
unsafe fn bounds(e: &Edges) -> [[i32; LANES]; 4] {
    let mut r = [[0i32; LANES]; 4];
    unsafe {
        store_i(&mut r[0], _mm256_cvttps_epi32(e.row0));
        store_i(&mut r[1], _mm256_cvttps_epi32(e.row1));
        store_i(&mut r[2], _mm256_cvttps_epi32(e.col0));
        store_i(&mut r[3], _mm256_cvttps_epi32(e.col1));
    }
    r
}

/// The checks every kernel makes before reading a vertex: `None` (draw one by one)
/// when the batch is empty, a buffer is short, an array or the scissor too large for
/// the lanes' `i32` offsets, or an index is outside `vertices`; else the indices with
/// the unused lanes repeating the first triangle (their pixels are not written). The
/// indices are checked and filled in lanes, a register a corner (a loop over the 24
/// had 6 % of the depth-tested Gouraud kernel's samples, the bunny at 640x480).
///
/// # Safety
///
/// AVX2.
#[cfg(target_arch = "x86_64")]
#[inline(always)]
unsafe fn checked_indices(
    batch: &Batch,
    vertices: usize,
    longest_array: usize,
    color: &[u32],
    depth: Option<&[f32]>,
    scissor: Scissor,
) -> Option<[[u32; LANES]; 3]> {
    let len = (scissor.row1 - scissor.row0) * scissor.width;
    if batch.len == 0
        || vertices == 0
        || vertices > longest_array
        || color.len() < len
        || depth.is_some_and(|d| d.len() < len)
        || longest_array > i32::MAX as usize / 4
        || scissor.width > 1 << 24
        || scissor.row1 > 1 << 24
    {
        return None;
    }
    let mut idx = [[0u32; LANES]; 3];
    // SAFETY: AVX2 (the caller's); `vertices − 1` fits a `u32` (below `longest_array`).
    unsafe {
        let used = _mm256_cmpgt_epi32(
            _mm256_set1_epi32(batch.len as i32),
            _mm256_setr_epi32(0, 1, 2, 3, 4, 5, 6, 7),
        );
        let last = _mm256_set1_epi32((vertices - 1) as u32 as i32);
        let mut inside = _mm256_set1_epi32(-1);
        for k in 0..3 {
            let given = _mm256_loadu_si256(batch.tris[k].as_ptr().cast());
            let v = _mm256_blendv_epi8(_mm256_set1_epi32(batch.tris[k][0] as i32), given, used);
            _mm256_storeu_si256(idx[k].as_mut_ptr().cast(), v);
            // Unsigned `v ≤ vertices − 1` ⇔ `max(v, vertices − 1) = vertices − 1`.
            inside = _mm256_and_si256(inside, _mm256_cmpeq_epi32(_mm256_max_epu32(v, last), last));
        }
        (_mm256_movemask_epi8(inside) == -1).then_some(idx)
    }
}

/// Adds triangle `l`'s `wrote` pixels and walk bounds (`r`, from [`bounds`]) to the
/// batch's count and rectangle.
#[inline(always)]
fn grow(pixels: &mut u64, rect: &mut [i32; 4], wrote: u32, r: &[[i32; LANES]; 4], l: usize) {
    if wrote > 0 {
        *pixels += u64::from(wrote);
        *rect = [
            rect[0].min(r[2][l]),
            rect[1].max(r[3][l]),
            rect[2].min(r[0][l]),
            rect[3].max(r[1][l]),
        ];
    }
}

/// What a batch's depth-tested scatters wrote ([`scatter_depth_tested`],
/// [`points_scattered`]): the pixels that passed, and bit `l` set where triangle `l`
/// wrote any.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
struct Passed {
    pixels: u32,
    lanes: u32,
}

/// [`grow`] for every triangle of `passed`: its pixels to the batch's count, the walk
/// bounds of each lane that wrote to the rectangle (in lanes: a loop over the lanes'
/// bits had 3.8 % of the depth-tested Gouraud kernel's samples, the bunny at 640x480).
///
/// # Safety
///
/// AVX2.
#[cfg(target_arch = "x86_64")]
#[inline(always)]
unsafe fn grow_passed(pixels: &mut u64, rect: &mut [i32; 4], passed: Passed, r: &[[i32; LANES]; 4]) {
    *pixels += u64::from(passed.pixels);
    if passed.lanes == 0 {
        return;
    }
    // SAFETY: AVX2 (the caller's).
    unsafe {
        let bits = _mm256_setr_epi32(1, 2, 4, 8, 16, 32, 64, 128);
        let on = _mm256_cmpeq_epi32(
            _mm256_and_si256(_mm256_set1_epi32(passed.lanes as i32), bits),
            bits,
        );
        let (low, high) = (_mm256_set1_epi32(i32::MAX), _mm256_set1_epi32(i32::MIN));
        // Lanes `on` of `r[k]`, `none` in the others.
        macro_rules! of {
            ($k:literal, $none:expr) => {
                _mm256_blendv_epi8($none, _mm256_loadu_si256(r[$k].as_ptr().cast()), on)
            };
        }
        *rect = [
            rect[0].min(lane_extreme::<false>(of!(2, low))),
            rect[1].max(lane_extreme::<true>(of!(3, high))),
            rect[2].min(lane_extreme::<false>(of!(0, low))),
            rect[3].max(lane_extreme::<true>(of!(1, high))),
        ];
    }
}

/// The least of eight lanes, or with `MAX` the greatest.
///
/// # Safety
///
/// AVX2.
#[cfg(target_arch = "x86_64")]
#[inline(always)]
unsafe fn lane_extreme<const MAX: bool>(v: __m256i) -> i32 {
    unsafe {
        let v4 = pick::<MAX>(_mm256_castsi256_si128(v), _mm256_extracti128_si256::<1>(v));
        let v2 = pick::<MAX>(v4, _mm_shuffle_epi32::<0b00_00_11_10>(v4));
        _mm_cvtsi128_si32(pick::<MAX>(v2, _mm_shuffle_epi32::<0b00_00_00_01>(v2)))
    }
}

/// The lanes' minima of `a` and `b`, or with `MAX` their maxima (a function, not a
/// closure, so that it takes its caller's instruction sets).
///
/// # Safety
///
/// SSE4.1.
#[cfg(target_arch = "x86_64")]
#[inline(always)]
unsafe fn pick<const MAX: bool>(a: __m128i, b: __m128i) -> __m128i {
    unsafe {
        if MAX {
            _mm_max_epi32(a, b)
        } else {
            _mm_min_epi32(a, b)
        }
    }
}

/// The batch's [`Filled::Done`] from its count and rectangle.
#[inline(always)]
fn done(pixels: u64, rect: [i32; 4]) -> Filled {
    let rect = if pixels > 0 {
        rect.map(|v| v as usize)
    } else {
        [0; 4]
    };
    Filled::Done(Written { pixels, rect })
}

/// The body of [`fill_gouraud`] and (`FLAT`: no vertex colours, `colors` unused)
/// [`fill_flat`]; without the depth test the pixels are written by [`scatter_spans`]
/// (by AVX-512 scatters with `SCATTER`), with it by [`scatter_depth_tested`] where it
/// can (with `SCATTER`) and otherwise triangle by triangle.
///
/// # Safety
///
/// AVX2 enabled in the caller, and AVX-512 F and VL with `SCATTER`, and CD too with
/// `SCATTER` and `DEPTH`.
#[cfg(target_arch = "x86_64")]
#[inline(always)]
unsafe fn fill_batch<const FLAT: bool, const PERSP: bool, const DEPTH: bool, const SCATTER: bool>(
    batch: &Batch,
    screen: &[[f32; 4]],
    colors: &[[f32; 3]],
    color: &mut [u32],
    depth: &mut [f32],
    scissor: Scissor,
) -> Filled {
    let count = batch.len;
    let nv = if FLAT {
        screen.len()
    } else {
        screen.len().min(colors.len())
    };
    let Some(idx) = checked_indices(
        batch,
        nv,
        screen.len().max(colors.len()),
        color,
        DEPTH.then_some(&*depth),
        scissor,
    ) else {
        return Filled::Fallback;
    };
    // SAFETY (the rest): AVX2 is enabled in the caller; the indices are in bounds.
    unsafe {
        let (zero, half) = (_mm256_setzero_ps(), _mm256_set1_ps(0.5));
        let (mut a, c0) = corner::<FLAT, PERSP>(&idx[0], screen, colors);
        let (mut b, c1) = corner::<FLAT, PERSP>(&idx[1], screen, colors);
        let (mut c, c2) = corner::<FLAT, PERSP>(&idx[2], screen, colors);
        // `GouraudShader::new`: `clamp(min(min(c0, c1), c2), 0, 255)` by compares
        // (`min_by_compare(a, b)` is `vminps(b, a)`).
        let bound = _mm256_set1_ps(255.0);
        let lo = channels!(|k| clamp8(_mm256_min_ps(c2[k], _mm256_min_ps(c1[k], c0[k])), zero, bound));
        let hi = channels!(|k| clamp8(_mm256_max_ps(c2[k], _mm256_max_ps(c1[k], c0[k])), zero, bound));
        let e = edges(&mut a, &mut b, &mut c, scissor);
        // `plane_setup`, relative to the top corner.
        let inv_area = _mm256_div_ps(_mm256_set1_ps(1.0), e.area);
        let [dzdx, dzdy] = gradient(&a, &b, &c, 2, e.e, inv_area);
        let [dwdx, dwdy] = gradient(&a, &b, &c, 3, e.e, inv_area);
        let attr = channels!(|k| gradient(&a, &b, &c, 4 + k, e.e, inv_area));
        let magic = _mm256_set1_ps(12_582_912.0);
        let byte = _mm256_set1_epi32(0xFF);
        // Where each row span starts in the band (`(row − row0)·width + first`), its
        // length, and the colours (and depths) of its pixels, `[row][pixel][lane]`.
        let mut at = [[0i32; LANES]; ROWS];
        let mut n = [[0i32; LANES]; ROWS];
        // The longest span of each row, and how many rows have spans.
        let mut longest = [0usize; ROWS];
        let mut rows = 0;
        // Not initialised: only the pixels of the spans are written, then read.
        let mut rgb = std::mem::MaybeUninit::<[[[u32; LANES]; COLS]; ROWS]>::uninit();
        let mut zs = std::mem::MaybeUninit::<[[[f32; LANES]; COLS]; ROWS]>::uninit();
        let (rgb, zs) = (rgb.as_mut_ptr(), zs.as_mut_ptr());
        // Rows: only as many as the tallest triangle has, and no more than `ROWS`.
        if _mm256_movemask_ps(_mm256_cmp_ps::<_CMP_GT_OQ>(
            e.tallest,
            _mm256_set1_ps(ROWS as f32),
        )) != 0
        {
            return Filled::Fallback;
        }
        for k in 0..ROWS {
            if !has_row(&e, k) {
                break;
            }
            let s = row_spans(&e, k, scissor);
            store_i(&mut at[k], s.at);
            store_i(&mut n[k], s.len);
            // The row's lines asked for now, ahead of the colours below, for the
            // depth test of the pixel loop.
            if DEPTH {
                prefetch_spans(&at[k], color, Some(&*depth));
            }
            if s.longest > COLS as i32 {
                return Filled::Fallback;
            }
            longest[k] = s.longest as usize;
            rows = k + 1;
            let dy = s.dy;
            // `Setup::row_attrs` and `row_plane` at `y_c`.
            let ar = channels!(|ch| _mm256_add_ps(a[4 + ch], _mm256_mul_ps(attr[ch][1], dy)));
            let zr = _mm256_add_ps(a[2], _mm256_mul_ps(dzdy, dy));
            let wr = _mm256_add_ps(a[3], _mm256_mul_ps(dwdy, dy));
            // Flat colours need no per-pixel work, nor, without the depth test, do
            // their pixels.
            let per_pixel = if FLAT && !DEPTH { 0 } else { s.longest as usize };
            for p in 0..per_pixel {
                // `pixel_offsets`: `(i + ½) − x0` for column `i = first + p`.
                let i = _mm256_add_epi32(s.first, _mm256_set1_epi32(p as i32));
                let x = _mm256_sub_ps(_mm256_add_ps(_mm256_cvtepi32_ps(i), half), e.x0);
                if DEPTH {
                    let z = _mm256_add_ps(zr, _mm256_mul_ps(dzdx, x));
                    _mm256_storeu_ps((&raw mut (*zs)[k][p]).cast(), z);
                }
                if FLAT {
                    continue;
                }
                let mut ch = channels!(|ch| _mm256_add_ps(ar[ch], _mm256_mul_ps(attr[ch][0], x)));
                if PERSP {
                    let inv = _mm256_div_ps(_mm256_set1_ps(1.0), _mm256_add_ps(wr, _mm256_mul_ps(dwdx, x)));
                    ch = channels!(|k| _mm256_mul_ps(ch[k], inv));
                }
                // `to_byte(clamp(a, lo, hi))`, packed `0x00RRGGBB`.
                let q = channels!(|k| {
                    _mm256_and_si256(
                        _mm256_castps_si256(_mm256_add_ps(clamp8(ch[k], lo[k], hi[k]), magic)),
                        byte,
                    )
                });
                let packed = _mm256_or_si256(
                    _mm256_or_si256(_mm256_slli_epi32::<16>(q[0]), _mm256_slli_epi32::<8>(q[1])),
                    q[2],
                );
                // `k < ROWS` and `p < longest <= COLS`: inside the arrays.
                _mm256_storeu_si256((&raw mut (*rgb)[k][p]).cast(), packed);
            }
        }
        let r = bounds(&e);
        let mut pixels = 0u64;
        let mut rect = [i32::MAX, 0, i32::MAX, 0];
        if !DEPTH {
            let flat = FLAT.then(|| _mm256_loadu_si256(batch.colors.as_ptr().cast()));
            let Some(wrote) = scatter_spans::<SCATTER>(color, &at, &n, rgb, flat, &longest[..rows], count)
            else {
                return Filled::Fallback;
            };
            for (l, &w) in wrote.iter().enumerate().take(count) {
                grow(&mut pixels, &mut rect, w as u32, &r, l);
            }
            return done(pixels, rect);
        }
        // With AVX-512 (`SCATTER`), the batch's pixels by gathers and scatters where no
        // two are one pixel.
        if SCATTER {
            let flat = FLAT.then(|| _mm256_loadu_si256(batch.colors.as_ptr().cast()));
            let spans = Spans {
                at: &at,
                n: &n,
                longest: &longest[..rows],
                count,
            };
            if let Some(passed) = scatter_depth_tested(color, depth, &spans, rgb, zs, flat) {
                grow_passed(&mut pixels, &mut rect, passed, &r);
                return done(pixels, rect);
            }
        }
        // The pixels, triangle by triangle in the batch's order.
        for l in 0..count {
            let mut wrote = 0u32;
            for k in 0..rows {
                let len = n[k][l] as usize;
                if len == 0 {
                    continue;
                }
                let at = at[k][l] as usize;
                let c = &mut color[at..at + len];
                // The lanes read were written above: pixel `p < len` of row `k`,
                // `len` at most that row's longest span.
                if DEPTH {
                    let d = &mut depth[at..at + len];
                    for p in 0..len {
                        let z = (*zs)[k][p][l];
                        // NaN never passes.
                        if z < d[p] {
                            d[p] = z;
                            c[p] = if FLAT { batch.colors[l] } else { (*rgb)[k][p][l] };
                            wrote += 1;
                        }
                    }
                } else if FLAT {
                    c.fill(batch.colors[l]);
                    wrote += len as u32;
                } else {
                    for (p, c) in c.iter_mut().enumerate() {
                        *c = (*rgb)[k][p][l];
                    }
                    wrote += len as u32;
                }
            }
            grow(&mut pixels, &mut rect, wrote, &r, l);
        }
        done(pixels, rect)
    }
}

/// Asks for the colour line (and the depth line, with `depth`) where each lane's span of
/// a row starts, `at[l]` pixels into the band. A lane without a span may name a place
/// outside the buffers: a prefetch does not fault, and the addresses are only formed
/// (`wrapping_add`), never read.
#[cfg(target_arch = "x86_64")]
#[inline(always)]
fn prefetch_spans(at: &[i32; LANES], color: &[u32], depth: Option<&[f32]>) {
    use std::arch::x86_64::{_mm_prefetch, _MM_HINT_T0};
    for &at in at {
        let at = at as usize;
        if let Some(depth) = depth {
            // SAFETY: SSE (x86-64's baseline); a prefetch reads nothing.
            unsafe { _mm_prefetch::<_MM_HINT_T0>(depth.as_ptr().wrapping_add(at).cast()) };
        }
        // SAFETY: as above.
        unsafe { _mm_prefetch::<_MM_HINT_T0>(color.as_ptr().wrapping_add(at).cast()) };
    }
}

/// Writes the spans of the batch's first `count` triangles (row `k`'s span of lane `l`:
/// `n[k][l]` pixels from `color[at[k][l]]`, their colours `rgb[k][p][l]`, or lane `l` of
/// `flat` for flat faces, whose `rgb` is not read) by one AVX-512 (`K`)
/// scatter per row and pixel column `p < longest[k]`, the lanes whose span reaches `p`
/// (without `K`, eight scalar stores in its place, each lane's to its pixel or, for a
/// lane whose span does not reach `p`, to a slot on the stack: no branch on a span's
/// length);
/// returns each lane's pixel count, or `None`, having written nothing, if a span is not
/// inside `color` (which `checked_indices` and the walk rule out; checked here because
/// a scatter, unlike a slice, is not). The order in which the triangles' pixels land is
/// not the batch's, which only the depth-less fill may take: there the frame has one
/// convex mesh, whose front faces share no pixel (a pixel centre is in one triangle
/// only), so every order writes the same image. The scalar writes it replaces are one
/// short loop per triangle and row (the 512x256 sphere at 640x480 draws 1.6 pixels a
/// triangle), whose trip counts vary from one triangle to the next.
///
/// # Safety
///
/// AVX2, with `K` AVX-512 F and VL; `rgb` written for every lane of rows
/// `k < longest.len()` and pixels `p < longest[k]`.
#[cfg(target_arch = "x86_64")]
#[inline(always)]
unsafe fn scatter_spans<const K: bool>(
    color: &mut [u32],
    at: &[[i32; LANES]; ROWS],
    n: &[[i32; LANES]; ROWS],
    rgb: *const [[[u32; LANES]; COLS]; ROWS],
    flat: Option<__m256i>,
    longest: &[usize],
    count: usize,
) -> Option<[i32; LANES]> {
    unsafe {
        let lanes = ((1u32 << count) - 1) as __mmask8;
        // Every span with pixels within `0..color.len()` (signed: the lengths fit).
        let end = _mm256_set1_epi32(i32::try_from(color.len()).ok()?);
        let zero = _mm256_setzero_si256();
        for k in 0..longest.len() {
            let (at, n) = (
                _mm256_loadu_si256(at[k].as_ptr().cast()),
                _mm256_loadu_si256(n[k].as_ptr().cast()),
            );
            let out = _mm256_or_si256(
                _mm256_cmpgt_epi32(zero, at),
                _mm256_cmpgt_epi32(_mm256_add_epi32(at, n), end),
            );
            let used = _mm256_and_si256(_mm256_cmpgt_epi32(n, zero), out);
            if _mm256_movemask_epi8(used) & lane_bytes(count) != 0 {
                return None;
            }
        }
        let base = color.as_mut_ptr().cast::<i32>();
        let mut total = _mm256_setzero_si256();
        if !K {
            // Where the lanes whose span does not reach a column store.
            let mut slot = 0u32;
            let slot: *mut u32 = &raw mut slot;
            let mut solid = [0u32; LANES];
            if let Some(c) = flat {
                _mm256_storeu_si256(solid.as_mut_ptr().cast(), c);
            }
            let base = base.cast::<u32>();
            for (k, &len) in longest.iter().enumerate() {
                total = _mm256_add_epi32(total, _mm256_loadu_si256(n[k].as_ptr().cast()));
                let reach: [usize; LANES] =
                    std::array::from_fn(|l| if l < count { n[k][l].max(0) as usize } else { 0 });
                for p in 0..len {
                    // `p < longest[k]`: a row of `rgb` written for every lane.
                    let v = if flat.is_some() { &solid } else { &(*rgb)[k][p] };
                    for l in 0..LANES {
                        // Inside `color` where `p < n` (checked above).
                        let dst = if p < reach[l] {
                            base.wrapping_add(at[k][l] as usize + p)
                        } else {
                            slot
                        };
                        dst.write(v[l]);
                    }
                }
            }
            let mut wrote = [0i32; LANES];
            _mm256_storeu_si256(wrote.as_mut_ptr().cast(), total);
            return Some(wrote);
        }
        for (k, &len) in longest.iter().enumerate() {
            let (at, n) = (
                _mm256_loadu_si256(at[k].as_ptr().cast()),
                _mm256_loadu_si256(n[k].as_ptr().cast()),
            );
            total = _mm256_add_epi32(total, n);
            for p in 0..len {
                let pv = _mm256_set1_epi32(p as i32);
                let m = _mm256_mask_cmpgt_epi32_mask(lanes, n, pv);
                let v = match flat {
                    Some(c) => c,
                    None => _mm256_loadu_si256((&raw const (*rgb)[k][p]).cast()),
                };
                _mm256_mask_i32scatter_epi32::<4>(base, m, _mm256_add_epi32(at, pv), v);
            }
        }
        let mut wrote = [0i32; LANES];
        _mm256_storeu_si256(wrote.as_mut_ptr().cast(), total);
        Some(wrote)
    }
}

/// A batch's spans: row `k`'s span of lane `l` is `n[k][l]` pixels from `at[k][l]` in the
/// band, for the first `count` lanes and the rows `k < longest.len()`, whose longest span
/// is `longest[k]`.
#[derive(Clone, Copy)]
struct Spans<'a> {
    at: &'a [[i32; LANES]; ROWS],
    n: &'a [[i32; LANES]; ROWS],
    longest: &'a [usize],
    count: usize,
}

/// The pixels a batch gathers and scatters at most ([`scatter_depth_tested`]): eight
/// 512-bit registers (the bunny's batches at 1080p hold up to about 112; module notes).
const SCATTERED: usize = 16 * 8;

/// Depth-tests and writes the spans of the batch's first `count` triangles (as
/// [`scatter_spans`] names them, with the depths `zs[k][p][l]` and the colours
/// `rgb[k][p][l]`, or lane `l` of `flat` for flat faces) by AVX-512 gathers of the
/// depths and scatters of depths and colours, 16 pixels at a time, where the spans hold
/// at most [`SCATTERED`] pixels and no pixel twice: then each pixel is tested against
/// the depth the batch found, which is what the triangle-by-triangle writes in the
/// batch's order give, in any order. Returns the pixels that passed and the lanes
/// they came from ([`Passed`]), or `None`, having written nothing, where a span leaves
/// the buffers, the spans hold more pixels, or a pixel twice (two triangles of the
/// batch over one pixel).
///
/// # Safety
///
/// AVX2 and AVX-512 F, VL and CD; `rgb` and `zs` written for every lane of rows
/// `k < longest.len()` and pixels `p < longest[k]`.
#[cfg(target_arch = "x86_64")]
#[inline(always)]
unsafe fn scatter_depth_tested(
    color: &mut [u32],
    depth: &mut [f32],
    spans: &Spans<'_>,
    rgb: *const [[[u32; LANES]; COLS]; ROWS],
    zs: *const [[[f32; LANES]; COLS]; ROWS],
    flat: Option<__m256i>,
) -> Option<Passed> {
    let Spans {
        at,
        n,
        longest,
        count,
    } = *spans;
    unsafe {
        let lanes = ((1u32 << count) - 1) as __mmask8;
        let len = color.len().min(depth.len());
        if !scatterable(spans, len) {
            return None;
        }
        // The pixels in a row, each row and column's lanes compressed after the last,
        // and their colours at the same offsets.
        let mut list = PixelList::new();
        // Not initialised: read under the pass masks only, as the list (`PixelList`).
        let mut rgbs = MaybeUninit::<[u32; SCATTERED + LANES]>::uninit();
        let rgbs = rgbs.as_mut_ptr().cast::<u32>();
        for (k, &len) in longest.iter().enumerate() {
            let (atk, nk) = (
                _mm256_loadu_si256(at[k].as_ptr().cast()),
                _mm256_loadu_si256(n[k].as_ptr().cast()),
            );
            for p in 0..len {
                let pv = _mm256_set1_epi32(p as i32);
                let m = _mm256_mask_cmpgt_epi32_mask(lanes, nk, pv);
                let zv = _mm256_loadu_ps((&raw const (*zs)[k][p]).cast());
                let off = list.push(m, _mm256_add_epi32(atk, pv), zv)?;
                let v = match flat {
                    Some(c) => c,
                    None => _mm256_loadu_si256((&raw const (*rgb)[k][p]).cast()),
                };
                // `off ≤ SCATTERED` (`push`): eight lanes from there fit the array.
                _mm256_storeu_si256(rgbs.add(off).cast(), _mm256_maskz_compress_epi32(m, v));
            }
        }
        if list.named_twice() {
            return None;
        }
        let (pass, passed) = list.depth_test(depth);
        let (where_, total) = (list.places(), list.total);
        let cbase = color.as_mut_ptr();
        for (r, &pass) in pass.iter().enumerate().take(total.div_ceil(16)) {
            let at = _mm512_maskz_loadu_epi32(pass, where_.add(16 * r));
            let v = _mm512_maskz_loadu_epi32(pass, rgbs.add(16 * r).cast());
            _mm512_mask_i32scatter_epi32::<4>(cbase.cast(), pass, at, v);
        }
        Some(passed)
    }
}

/// The lines of a batch of per-pixel Phong triangles ([`points_body`]): each row's
/// first column, `[z, 1/w, attributes…]` at each row's centre line, and per triangle
/// `[x₀, ∂z/∂x, ∂(1/w)/∂x]` and the attributes' `x` gradients, lane by lane.
#[cfg(target_arch = "x86_64")]
struct Lines<'a> {
    first: &'a [[i32; LANES]; ROWS],
    rows: *const [[[f32; LANES]; 8]; ROWS],
    dx: &'a [[f32; LANES]; 3],
    dadx: &'a [[f32; LANES]; 6],
}

/// [`scatter_depth_tested`] for per-pixel Phong batches: each pixel's depth and
/// attributes computed by the operations of [`points_body`]'s loop (the same bits),
/// lane by lane for each row and column, the pixels compressed into a list, tested for
/// a pixel named twice, depth-tested by gathers and scatters, and those that pass
/// shaded [`LANES`] at a time and written. Returns what passed ([`Passed`]), or
/// `None`, having written nothing, as [`scatter_depth_tested`] does.
///
/// # Safety
///
/// AVX2 and AVX-512 F, VL and CD enabled in the caller; the rows of `lines.rows` written
/// for every `k < spans.longest.len()` with a span.
#[cfg(target_arch = "x86_64")]
#[inline(always)]
unsafe fn points_scattered<const N: usize, const PERSP: bool, S: PointColors<N>>(
    color: &mut [u32],
    depth: &mut [f32],
    spans: &Spans<'_>,
    lines: &Lines<'_>,
    shader: &S,
) -> Option<Passed> {
    let Spans {
        at,
        n,
        longest,
        count,
    } = *spans;
    unsafe {
        let lanes = ((1u32 << count) - 1) as __mmask8;
        if !scatterable(spans, color.len().min(depth.len())) {
            return None;
        }
        // Every pixel, compressed row by row and column by column, and its attributes
        // at the same offsets.
        let mut list = PixelList::new();
        // Not initialised: read under the pass masks only, as the list (`PixelList`).
        let mut attrs = MaybeUninit::<[[f32; SCATTERED + LANES]; N]>::uninit();
        let attrs = attrs.as_mut_ptr();
        let (x0, dz, dw) = (
            _mm256_loadu_ps(lines.dx[0].as_ptr()),
            _mm256_loadu_ps(lines.dx[1].as_ptr()),
            _mm256_loadu_ps(lines.dx[2].as_ptr()),
        );
        let mut d = [_mm256_setzero_ps(); N];
        for ch in 0..N {
            d[ch] = _mm256_loadu_ps(lines.dadx[ch].as_ptr());
        }
        for (k, &len) in longest.iter().enumerate() {
            let (atk, nk) = (
                _mm256_loadu_si256(at[k].as_ptr().cast()),
                _mm256_loadu_si256(n[k].as_ptr().cast()),
            );
            if len == 0 {
                continue;
            }
            // Written: row `k` has a span.
            let row = &(*lines.rows)[k];
            let first = _mm256_loadu_si256(lines.first[k].as_ptr().cast());
            let (zr, wr) = (_mm256_loadu_ps(row[0].as_ptr()), _mm256_loadu_ps(row[1].as_ptr()));
            let mut ar = [_mm256_setzero_ps(); N];
            for ch in 0..N {
                ar[ch] = _mm256_loadu_ps(row[2 + ch].as_ptr());
            }
            for p in 0..len {
                let pv = _mm256_set1_epi32(p as i32);
                let m = _mm256_mask_cmpgt_epi32_mask(lanes, nk, pv);
                // `(i + ½) − x0`, then `z` and the attributes as `points_body` has them.
                let x = _mm256_sub_ps(
                    _mm256_add_ps(
                        _mm256_cvtepi32_ps(_mm256_add_epi32(first, pv)),
                        _mm256_set1_ps(0.5),
                    ),
                    x0,
                );
                let q = if PERSP {
                    _mm256_div_ps(_mm256_set1_ps(1.0), _mm256_add_ps(wr, _mm256_mul_ps(dw, x)))
                } else {
                    _mm256_set1_ps(1.0)
                };
                let zv = _mm256_add_ps(zr, _mm256_mul_ps(dz, x));
                let off = list.push(m, _mm256_add_epi32(atk, pv), zv)?;
                // `off ≤ SCATTERED` (`push`): eight lanes from there fit the arrays.
                for ch in 0..N {
                    let mut v = _mm256_add_ps(ar[ch], _mm256_mul_ps(d[ch], x));
                    if PERSP {
                        v = _mm256_mul_ps(v, q);
                    }
                    _mm256_storeu_ps(
                        (&raw mut (*attrs)[ch]).cast::<f32>().add(off),
                        _mm256_maskz_compress_ps(m, v),
                    );
                }
            }
        }
        if list.named_twice() {
            return None;
        }
        // The depth test; the pixels that pass compressed again (where and attributes),
        // to be shaded.
        let (pass, written) = list.depth_test(depth);
        let (where_, total) = (list.places(), list.total);
        // Not initialised: the first `passed` are written (by the compressed stores)
        // before they are read.
        let mut shade_at = MaybeUninit::<[i32; SCATTERED + 16]>::uninit();
        let mut shade_a = MaybeUninit::<[[f32; SCATTERED + 16]; N]>::uninit();
        let (shade_at, shade_a) = (shade_at.as_mut_ptr(), shade_a.as_mut_ptr());
        let mut passed = 0usize;
        for (r, &pass) in pass.iter().enumerate().take(total.div_ceil(16)) {
            let at = _mm512_maskz_loadu_epi32(pass, where_.add(16 * r));
            // `passed ≤ 16·r`: sixteen lanes from there fit the arrays.
            _mm512_storeu_si512(
                shade_at.cast::<i32>().add(passed).cast(),
                _mm512_maskz_compress_epi32(pass, at),
            );
            for ch in 0..N {
                let v = _mm512_maskz_loadu_ps(pass, (&raw const (*attrs)[ch]).cast::<f32>().add(16 * r));
                _mm512_storeu_ps(
                    (&raw mut (*shade_a)[ch]).cast::<f32>().add(passed),
                    _mm512_maskz_compress_ps(pass, v),
                );
            }
            passed += pass.count_ones() as usize;
        }
        // Shaded `LANES` at a time; the lanes past the last pixel repeat the group's
        // first (shaded, not written), as the queue of `points_body` does.
        // A group's attributes by one masked load and a blend each, its colours by one
        // masked scatter (the pixels are distinct, and inside `color`: `scatterable`).
        for g in (0..passed).step_by(LANES) {
            let group = ((1u32 << (passed - g).min(LANES)) - 1) as __mmask8;
            let mut a = [[0f32; LANES]; N];
            for ch in 0..N {
                let from = (&raw const (*shade_a)[ch]).cast::<f32>().add(g);
                let v =
                    _mm256_mask_blend_ps(group, _mm256_set1_ps(*from), _mm256_maskz_loadu_ps(group, from));
                _mm256_storeu_ps(a[ch].as_mut_ptr(), v);
            }
            let c = shader.point_colors(&a);
            let at = _mm256_maskz_loadu_epi32(group, shade_at.cast::<i32>().add(g));
            _mm256_mask_i32scatter_epi32::<4>(
                color.as_mut_ptr().cast(),
                group,
                at,
                _mm256_loadu_si256(c.as_ptr().cast()),
            );
        }
        Some(written)
    }
}

/// A batch's pixels as a list ([`scatter_depth_tested`], [`points_scattered`]): their
/// places in the band (`where_`), depths and lanes (`who`, lane `l` as the bit `1 << l`),
/// the first `total` in use. Room for [`SCATTERED`] pixels and the 8 lanes a
/// compressed store may write past them. Not initialised: only the first `total` lanes
/// are read, by masked loads (zeroing the three arrays had 7 % of the depth-tested
/// Gouraud kernel's samples, the bunny at 640x480).
#[cfg(target_arch = "x86_64")]
struct PixelList {
    where_: MaybeUninit<[i32; SCATTERED + LANES]>,
    z: MaybeUninit<[f32; SCATTERED + LANES]>,
    who: MaybeUninit<[i32; SCATTERED + LANES]>,
    total: usize,
}

#[cfg(target_arch = "x86_64")]
impl PixelList {
    /// No pixels.
    #[inline(always)]
    fn new() -> Self {
        PixelList {
            where_: MaybeUninit::uninit(),
            z: MaybeUninit::uninit(),
            who: MaybeUninit::uninit(),
            total: 0,
        }
    }

    /// The places of the list (`where_`), the first `total` written.
    #[inline(always)]
    fn places(&self) -> *const i32 {
        self.where_.as_ptr().cast()
    }

    /// The mask of the lanes of register `r` (pixels `16·r..16·r + 16`) in the list.
    #[inline(always)]
    fn valid(&self, r: usize) -> u16 {
        ((1u32 << self.total.saturating_sub(16 * r).min(16)) - 1) as u16
    }

    /// Appends the lanes of `m` (their places and depths compressed, in lane order)
    /// and returns the offset of the first, so that a caller stores its own lanes there
    /// (`off ≤ SCATTERED`); `None`, appending nothing, where they would pass
    /// [`SCATTERED`] pixels.
    ///
    /// # Safety
    ///
    /// AVX2 and AVX-512 F and VL enabled in the caller.
    #[inline(always)]
    unsafe fn push(&mut self, m: __mmask8, places: __m256i, z: __m256) -> Option<usize> {
        let (off, c) = (self.total, m.count_ones() as usize);
        if off + c > SCATTERED {
            return None;
        }
        // SAFETY: the caller's instruction sets; `off ≤ SCATTERED`, so eight lanes from
        // there fit the arrays.
        unsafe {
            let lane = _mm256_setr_epi32(1, 2, 4, 8, 16, 32, 64, 128);
            _mm256_storeu_si256(
                self.where_.as_mut_ptr().cast::<i32>().add(off).cast(),
                _mm256_maskz_compress_epi32(m, places),
            );
            _mm256_storeu_ps(
                self.z.as_mut_ptr().cast::<f32>().add(off),
                _mm256_maskz_compress_ps(m, z),
            );
            _mm256_storeu_si256(
                self.who.as_mut_ptr().cast::<i32>().add(off).cast(),
                _mm256_maskz_compress_epi32(m, lane),
            );
        }
        self.total = off + c;
        Some(off)
    }

    /// Whether a place is in the list twice ([`named_twice`]).
    ///
    /// # Safety
    ///
    /// AVX2 and AVX-512 F, VL and CD enabled in the caller.
    #[inline(always)]
    unsafe fn named_twice(&self) -> bool {
        // SAFETY: the caller's instruction sets.
        unsafe { named_twice(self.places(), self.total) }
    }

    /// Depth-tests the list against `depth`, 16 pixels at a time: one gather, an
    /// ordered `z < depth` (NaN never passes), the depths that pass scattered (no two
    /// places the same: [`PixelList::named_twice`] is false). Returns each register's
    /// mask of the pixels that passed, and how many passed and whose (the `who` bits of
    /// the pixels that passed, or-ed: one masked `or` a register, where a count per
    /// lane took a compare, a mask and a count per lane and register).
    ///
    /// # Safety
    ///
    /// AVX2 and AVX-512 F and VL enabled in the caller; every place inside `depth`.
    #[inline(always)]
    unsafe fn depth_test(&self, depth: &mut [f32]) -> ([u16; SCATTERED / 16], Passed) {
        let total = self.total;
        // SAFETY: the caller's instruction sets and places; `total ≤ SCATTERED`, so
        // each 16-lane load from `16·r < total` fits the arrays.
        unsafe {
            let zbase = depth.as_mut_ptr();
            let mut passes = [0u16; SCATTERED / 16];
            let mut pixels = 0u32;
            let mut who = _mm512_setzero_si512();
            for (r, passes) in passes.iter_mut().enumerate().take(total.div_ceil(16)) {
                let valid = self.valid(r);
                let at = _mm512_maskz_loadu_epi32(valid, self.places().add(16 * r));
                let old = _mm512_mask_i32gather_ps::<4>(_mm512_setzero_ps(), valid, at, zbase.cast_const());
                let zv = _mm512_maskz_loadu_ps(valid, self.z.as_ptr().cast::<f32>().add(16 * r));
                let pass = _mm512_mask_cmp_ps_mask::<_CMP_LT_OQ>(valid, zv, old);
                _mm512_mask_i32scatter_ps::<4>(zbase, pass, at, zv);
                let w = _mm512_maskz_loadu_epi32(valid, self.who.as_ptr().cast::<i32>().add(16 * r));
                who = _mm512_mask_or_epi32(who, pass, who, w);
                pixels += pass.count_ones();
                *passes = pass;
            }
            let lanes = _mm512_reduce_or_epi32(who) as u32;
            (passes, Passed { pixels, lanes })
        }
    }
}

/// Whether the batch's spans may go to [`scatter_depth_tested`] or [`points_scattered`]:
/// every span with pixels within the first `len` pixels of the band (signed: the
/// lengths fit), and at most [`SCATTERED`] pixels in all.
///
/// # Safety
///
/// AVX2 and AVX-512 F and VL enabled in the caller.
#[cfg(target_arch = "x86_64")]
#[inline(always)]
unsafe fn scatterable(spans: &Spans<'_>, len: usize) -> bool {
    let Spans {
        at,
        n,
        longest,
        count,
    } = *spans;
    unsafe {
        let lanes = ((1u32 << count) - 1) as __mmask8;
        let Ok(len) = i32::try_from(len) else {
            return false;
        };
        let end = _mm256_set1_epi32(len);
        let zero = _mm256_setzero_si256();
        let mut sum = zero;
        for k in 0..longest.len() {
            let (at, n) = (
                _mm256_loadu_si256(at[k].as_ptr().cast()),
                _mm256_loadu_si256(n[k].as_ptr().cast()),
            );
            sum = _mm256_add_epi32(sum, _mm256_maskz_max_epi32(lanes, n, zero));
            let out = _mm256_or_si256(
                _mm256_cmpgt_epi32(zero, at),
                _mm256_cmpgt_epi32(_mm256_add_epi32(at, n), end),
            );
            let used = _mm256_and_si256(_mm256_cmpgt_epi32(n, zero), out);
            if _mm256_movemask_epi8(used) & lane_bytes(count) != 0 {
                return false;
            }
        }
        let s4 = _mm_add_epi32(_mm256_castsi256_si128(sum), _mm256_extracti128_si256::<1>(sum));
        let s2 = _mm_add_epi32(s4, _mm_shuffle_epi32::<0b00_00_11_10>(s4));
        _mm_cvtsi128_si32(_mm_add_epi32(s2, _mm_shuffle_epi32::<0b00_00_00_01>(s2))) <= SCATTERED as i32
    }
}

/// Whether two of the first `total` pixel indices of `where_` are one pixel: the
/// indices in registers of 16 lanes, each register's, and each pair of halves (8 lanes)
/// of two registers, tested by conflict detection (lane `i`'s conflict bits name the
/// earlier lanes with its value; a later half's lanes are tested, in the upper lanes).
///
/// # Safety
///
/// AVX2 and AVX-512 F, VL and CD enabled in the caller; `total ≤ SCATTERED`.
#[cfg(target_arch = "x86_64")]
#[inline(always)]
unsafe fn named_twice(where_: *const i32, total: usize) -> bool {
    unsafe {
        let lanes_of = |from: usize, width: usize| total.saturating_sub(from).min(width);
        let ones = _mm512_set1_epi32(-1);
        let mut conflict = 0u16;
        for r in 0..total.div_ceil(16) {
            let m = ((1u32 << lanes_of(16 * r, 16)) - 1) as u16;
            let v = _mm512_maskz_loadu_epi32(m, where_.add(16 * r));
            conflict |= _mm512_test_epi32_mask(_mm512_maskz_conflict_epi32(m, v), ones);
        }
        for h in 2..total.div_ceil(8) {
            let m = (((1u32 << lanes_of(8 * h, 8)) - 1) << 8) as u16;
            let y = _mm256_maskz_loadu_epi32((m >> 8) as u8, where_.add(8 * h));
            // Whole halves: `8·g + 8 ≤ 8·h < total`.
            for g in 0..(h & !1) {
                let x = _mm256_loadu_si256(where_.add(8 * g).cast());
                let pair = _mm512_inserti64x4::<1>(_mm512_castsi256_si512(x), y);
                conflict |= _mm512_test_epi32_mask(_mm512_maskz_conflict_epi32(m, pair), ones);
            }
        }
        conflict != 0
    }
}

/// The bits of `_mm256_movemask_epi8` that belong to lanes `0..count` (4 per lane).
#[inline(always)]
fn lane_bytes(count: usize) -> i32 {
    ((1u64 << (4 * count)) - 1) as u32 as i32
}

/// The colours of [`LANES`] points of a surface from their interpolated attributes
/// (`a[attribute][lane]`, after the perspective division), for [`fill_points`]: the
/// per-pixel shading of the fill's per-pixel Phong rows, which must give the same bits
/// lane by lane as those rows give pixel by pixel.
pub trait PointColors<const N: usize> {
    /// The packed colours (`0x00RRGGBB`) of the points `a`.
    fn point_colors(&self, a: &[[f32; LANES]; N]) -> [u32; LANES];
}

/// Fills the triangles of `batch` (in their order) shaded per pixel by `shader`, whose
/// vertex `v` has the screen position `screen[v]` and the attributes `normals[v]` and
/// (`N = 6`) `positions[v]`, interpolated as the masked writers' per-pixel Phong rows
/// interpolate them (with `PERSP`, times `1/w` at the corners and divided by the
/// interpolated `1/w` at the pixel): the same pixels, colours and depths as
/// [`super::masked::fill_triangle`] with those rows gives for each triangle in turn.
/// The pixels that pass the depth test wait in a queue of [`LANES`] and are shaded
/// together, so the shading's lanes are full whatever the triangles' shapes; with the
/// depth test and AVX-512 CD, a batch with no pixel twice is tested and written by
/// gathers and scatters ([`points_scattered`]).
///
/// # Safety
///
/// The CPU must support AVX2 ([`super::masked::available`]).
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
#[allow(clippy::too_many_arguments)]
pub unsafe fn fill_points<const N: usize, const PERSP: bool, const DEPTH: bool, S: PointColors<N>>(
    batch: &Batch,
    screen: &[[f32; 4]],
    normals: &[[f32; 3]],
    positions: &[[f32; 3]],
    shader: &S,
    color: &mut [u32],
    depth: &mut [f32],
    scissor: Scissor,
) -> Filled {
    // SAFETY: AVX2 is enabled here, AVX-512 F, VL and CD where `avx512cd` found them.
    unsafe {
        if DEPTH && avx512cd() {
            fill_points_scattered::<N, PERSP, S>(
                batch, screen, normals, positions, shader, color, depth, scissor,
            )
        } else {
            points_body::<N, PERSP, DEPTH, false, S>(
                batch, screen, normals, positions, shader, color, depth, scissor,
            )
        }
    }
}

/// [`fill_points`] with the depth test, a batch's pixels depth-tested and written by
/// AVX-512 gathers and scatters where no two are one pixel ([`points_scattered`]).
///
/// # Safety
///
/// The CPU must support AVX2 and AVX-512 F, VL and CD ([`avx512cd`]).
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,avx512f,avx512vl,avx512cd")]
#[allow(clippy::too_many_arguments)]
unsafe fn fill_points_scattered<const N: usize, const PERSP: bool, S: PointColors<N>>(
    batch: &Batch,
    screen: &[[f32; 4]],
    normals: &[[f32; 3]],
    positions: &[[f32; 3]],
    shader: &S,
    color: &mut [u32],
    depth: &mut [f32],
    scissor: Scissor,
) -> Filled {
    // SAFETY: AVX2, AVX-512 F, VL and CD are enabled here.
    unsafe {
        points_body::<N, PERSP, true, true, S>(
            batch, screen, normals, positions, shader, color, depth, scissor,
        )
    }
}

/// The body of [`fill_points`] (with `SCATTER`, of [`fill_points_scattered`]).
///
/// # Safety
///
/// AVX2 enabled in the caller, and with `SCATTER` AVX-512 F, VL and CD.
#[cfg(target_arch = "x86_64")]
#[inline(always)]
#[allow(clippy::too_many_arguments)]
unsafe fn points_body<
    const N: usize,
    const PERSP: bool,
    const DEPTH: bool,
    const SCATTER: bool,
    S: PointColors<N>,
>(
    batch: &Batch,
    screen: &[[f32; 4]],
    normals: &[[f32; 3]],
    positions: &[[f32; 3]],
    shader: &S,
    color: &mut [u32],
    depth: &mut [f32],
    scissor: Scissor,
) -> Filled {
    const { assert!(N == 3 || N == 6) };
    let count = batch.len;
    let mut nv = screen.len().min(normals.len());
    let mut longest_array = screen.len().max(normals.len());
    if N == 6 {
        nv = nv.min(positions.len());
        longest_array = longest_array.max(positions.len());
    }
    let Some(idx) = checked_indices(batch, nv, longest_array, color, DEPTH.then_some(&*depth), scissor)
    else {
        return Filled::Fallback;
    };
    // SAFETY (the rest): AVX2 is enabled here; the indices are in bounds.
    unsafe {
        let mut a = corner_points::<N, PERSP>(&idx[0], screen, normals, positions);
        let mut b = corner_points::<N, PERSP>(&idx[1], screen, normals, positions);
        let mut c = corner_points::<N, PERSP>(&idx[2], screen, normals, positions);
        let e = edges(&mut a, &mut b, &mut c, scissor);
        if _mm256_movemask_ps(_mm256_cmp_ps::<_CMP_GT_OQ>(
            e.tallest,
            _mm256_set1_ps(ROWS as f32),
        )) != 0
        {
            return Filled::Fallback;
        }
        // `plane_setup`, relative to the top corner: the `x` gradients per triangle,
        // and per row the values at the row's centre line (`row_attrs`, `row_plane`).
        let inv_area = _mm256_div_ps(_mm256_set1_ps(1.0), e.area);
        let [dzdx, dzdy] = gradient(&a, &b, &c, 2, e.e, inv_area);
        let [dwdx, dwdy] = gradient(&a, &b, &c, 3, e.e, inv_area);
        let mut dx = [[0.0f32; LANES]; 3];
        store_f(&mut dx[0], e.x0);
        store_f(&mut dx[1], dzdx);
        store_f(&mut dx[2], dwdx);
        let mut dady = [_mm256_setzero_ps(); 6];
        let mut dadx = [[0.0f32; LANES]; 6];
        for ch in 0..N {
            let [gx, gy] = gradient(&a, &b, &c, 4 + ch, e.e, inv_area);
            dady[ch] = gy;
            store_f(&mut dadx[ch], gx);
        }
        // Per row: the spans, and `[z, 1/w, attributes…]` at the row's centre line.
        let mut at = [[0i32; LANES]; ROWS];
        let mut n = [[0i32; LANES]; ROWS];
        let mut first = [[0i32; LANES]; ROWS];
        let mut longest = [0usize; ROWS];
        // Not initialised: a row's values are read only where its span is not empty,
        // which only the rows written below have.
        let mut rowv = std::mem::MaybeUninit::<[[[f32; LANES]; 8]; ROWS]>::uninit();
        let rowv = rowv.as_mut_ptr();
        let mut rows = 0;
        for k in 0..ROWS {
            if !has_row(&e, k) {
                break;
            }
            rows = k + 1;
            let s = row_spans(&e, k, scissor);
            if s.longest > COLS as i32 {
                return Filled::Fallback;
            }
            store_i(&mut at[k], s.at);
            store_i(&mut n[k], s.len);
            store_i(&mut first[k], s.first);
            longest[k] = s.longest as usize;
            let row = &mut (*rowv)[k];
            store_f(&mut row[0], _mm256_add_ps(a[2], _mm256_mul_ps(dzdy, s.dy)));
            store_f(&mut row[1], _mm256_add_ps(a[3], _mm256_mul_ps(dwdy, s.dy)));
            for ch in 0..N {
                store_f(
                    &mut row[2 + ch],
                    _mm256_add_ps(a[4 + ch], _mm256_mul_ps(dady[ch], s.dy)),
                );
            }
        }
        // The depth and colour lines of every span asked for ahead of the pixel loop
        // (whose depth test otherwise waits on each new line).
        for at in &at[..rows] {
            prefetch_spans(at, color, DEPTH.then_some(&*depth));
        }
        let r = bounds(&e);
        let mut pixels = 0u64;
        let mut rect = [i32::MAX, 0, i32::MAX, 0];
        if SCATTER {
            let spans = Spans {
                at: &at,
                n: &n,
                longest: &longest[..rows],
                count,
            };
            let lines = Lines {
                first: &first,
                rows: rowv,
                dx: &dx,
                dadx: &dadx,
            };
            if let Some(passed) = points_scattered::<N, PERSP, S>(color, depth, &spans, &lines, shader) {
                grow_passed(&mut pixels, &mut rect, passed, &r);
                return done(pixels, rect);
            }
        }
        // The pixels, triangle by triangle in the batch's order: each depth-tested
        // (and its depth written) at once, its colour queued, the queue shaded and
        // written whenever it is full and at the end, in the order of the queue (so a
        // pixel written twice keeps the later triangle's colour).
        let mut queue = Queue::<N>::new();
        for l in 0..count {
            let mut wrote = 0u32;
            let (x0, dz, dw) = (dx[0][l], dx[1][l], dx[2][l]);
            let d: [f32; N] = std::array::from_fn(|ch| dadx[ch][l]);
            for k in 0..rows {
                let len = n[k][l] as usize;
                if len == 0 {
                    continue;
                }
                let (at, i0) = (at[k][l] as usize, first[k][l]);
                // Written above: row `k` has a span.
                let row = &(*rowv)[k];
                let (zr, wr) = (row[0][l], row[1][l]);
                let ar: [f32; N] = std::array::from_fn(|ch| row[2 + ch][l]);
                for p in 0..len {
                    // `pixel_offsets`: `(i + ½) − x0`.
                    let x = ((i0 + p as i32) as f32 + 0.5) - x0;
                    if DEPTH {
                        let z = zr + dz * x;
                        // NaN never passes.
                        if !(z < depth[at + p]) {
                            continue;
                        }
                        depth[at + p] = z;
                    }
                    let mut v: [f32; N] = std::array::from_fn(|ch| ar[ch] + d[ch] * x);
                    if PERSP {
                        let q = 1.0 / (wr + dw * x);
                        for v in &mut v {
                            *v *= q;
                        }
                    }
                    wrote += 1;
                    if queue.push(at + p, v) {
                        queue.shade(shader, color);
                    }
                }
            }
            grow(&mut pixels, &mut rect, wrote, &r, l);
        }
        queue.shade(shader, color);
        done(pixels, rect)
    }
}

/// Pixels waiting to be shaded together by [`fill_points`]: where each goes, and its
/// attributes, lane by lane.
struct Queue<const N: usize> {
    at: [usize; LANES],
    a: [[f32; LANES]; N],
    len: usize,
}

impl<const N: usize> Queue<N> {
    #[inline(always)]
    fn new() -> Self {
        Queue {
            at: [0; LANES],
            a: [[0.0; LANES]; N],
            len: 0,
        }
    }

    /// Adds a pixel; returns whether the queue is now full.
    #[inline(always)]
    fn push(&mut self, at: usize, a: [f32; N]) -> bool {
        let k = self.len;
        self.at[k] = at;
        for ch in 0..N {
            self.a[ch][k] = a[ch];
        }
        self.len += 1;
        self.len == LANES
    }

    /// Shades the waiting pixels and writes their colours in their order; empties the
    /// queue. The lanes past the last pixel repeat the first and are not written.
    #[inline(always)]
    fn shade<S: PointColors<N>>(&mut self, shader: &S, color: &mut [u32]) {
        let n = self.len;
        if n == 0 {
            return;
        }
        for ch in 0..N {
            for k in n..LANES {
                self.a[ch][k] = self.a[ch][0];
            }
        }
        let c = shader.point_colors(&self.a);
        for k in 0..n {
            color[self.at[k]] = c[k];
        }
        self.len = 0;
    }
}

#[cfg(all(test, target_arch = "x86_64"))]
mod tests {
    use super::*;
    use crate::raster::masked::tests::{Flat, Gouraud, SENTINEL};
    use crate::raster::masked::{self, RowChunks, WIDE};
    use crate::raster::span::GouraudShader;
    use crate::raster::test_floats::{float64_in, float_in};
    use crate::raster::ScreenVertex;
    use proptest::prelude::*;

    /// The corners' loads give every item's floats, lane by lane, whether an index is
    /// the array's last (12-byte masked loads) or none is (16-byte loads), for items of
    /// 3 and of 4 floats, and `below` bounds the indices exactly.
    #[cfg(target_arch = "x86_64")]
    #[test]
    fn loaded_lanes_are_the_items_with_and_without_the_last() {
        if !std::arch::is_x86_feature_detected!("avx2") {
            return;
        }
        let three: Vec<[f32; 3]> = (0..9).map(|i| [i as f32, 10.0 + i as f32, -(i as f32)]).collect();
        let four: Vec<[f32; 4]> = (0..9).map(|i| [i as f32, 1.5, 2.5 * i as f32, -3.0]).collect();
        for idx in [
            [0, 1, 2, 3, 4, 5, 6, 7],
            [8, 0, 8, 3, 2, 1, 7, 8],
            [7, 7, 7, 7, 0, 0, 0, 1],
        ] {
            // SAFETY: AVX2 was detected; every index is below 9.
            unsafe {
                assert_eq!(below(&idx, 8), !idx.contains(&8));
                assert!(below(&idx, 9));
                assert!(!below(&idx, 0));
                let g3 = gather(&three, &idx).map(|v| std::mem::transmute::<__m256, [f32; 8]>(v));
                let g4 = gather(&four, &idx).map(|v| std::mem::transmute::<__m256, [f32; 8]>(v));
                for (l, &i) in idx.iter().enumerate() {
                    for c in 0..3 {
                        assert_eq!(g3[c][l], three[i as usize][c], "{idx:?} lane {l} float {c}");
                    }
                    for c in 0..4 {
                        assert_eq!(g4[c][l], four[i as usize][c], "{idx:?} lane {l} float {c}");
                    }
                }
            }
        }
    }

    /// The scattered writes (AVX-512's scatters, and AVX2's stores in their place) refuse
    /// spans outside the colour rows, writing nothing, and write the ones inside, of the
    /// batch's first lanes only.
    #[cfg(target_arch = "x86_64")]
    #[test]
    fn scattered_spans_stay_inside_the_rows() {
        if !masked::available() {
            return;
        }
        for scatter in [false, true] {
            if scatter && !masked::avx512() {
                continue;
            }
            let mut at = [[0i32; LANES]; ROWS];
            let mut n = [[0i32; LANES]; ROWS];
            let rgb = [[[7u32; LANES]; COLS]; ROWS];
            (at[0][1], n[0][1]) = (10, 2);
            // Lane 5 is past the batch's 3 triangles: never written.
            (at[0][5], n[0][5]) = (0, 2);
            for (place, len, ok) in [(14, 2, true), (15, 2, false), (-1, 1, false), (99, 0, true)] {
                (at[1][2], n[1][2]) = (place, len);
                let mut color = vec![0u32; 16];
                // SAFETY: AVX2 (and with `scatter` AVX-512 F and VL) were detected; `rgb`
                // is initialised.
                let wrote = unsafe {
                    if scatter {
                        scatter_spans::<true>(&mut color, &at, &n, &rgb, None, &[2, 2], 3)
                    } else {
                        scatter_spans::<false>(&mut color, &at, &n, &rgb, None, &[2, 2], 3)
                    }
                };
                assert_eq!(wrote.is_some(), ok, "span at {place}, {len} pixels");
                let written: Vec<usize> = (0..16).filter(|&i| color[i] == 7).collect();
                if ok {
                    let mut want = vec![10, 11];
                    want.extend((place.max(0) as usize..).take(len as usize));
                    assert_eq!(written, want, "scatter {scatter}");
                    assert_eq!(wrote.unwrap()[..3], [0, 2, len]);
                } else {
                    assert!(written.is_empty());
                }
            }
        }
    }

    /// The depth-tested scatters write a batch's pixels, tested against the depths
    /// before the batch, where no pixel is in two spans and they hold at most
    /// [`SCATTERED`]; otherwise (and for a span outside the rows) they write nothing and
    /// leave the batch to the writes in order.
    #[cfg(target_arch = "x86_64")]
    #[test]
    fn depth_tested_scatters_take_distinct_pixels_only() {
        if !avx512cd() {
            return;
        }
        const PIXELS: usize = 4096;
        let mut rgb = [[[0u32; LANES]; COLS]; ROWS];
        let mut zs = [[[0f32; LANES]; COLS]; ROWS];
        for k in 0..ROWS {
            for p in 0..COLS {
                for l in 0..LANES {
                    rgb[k][p][l] = 1 + l as u32;
                    // Lane 1 is behind the depths already there (1.0); lane 3 NaN.
                    zs[k][p][l] = [0.5, 2.0, 0.25, f32::NAN][l % 4];
                }
            }
        }
        let run = |spans: &[(usize, usize, i32, i32)], count: usize, flat: bool| {
            let (mut at, mut n) = ([[0i32; LANES]; ROWS], [[0i32; LANES]; ROWS]);
            let mut longest = [0usize; ROWS];
            for &(k, l, place, len) in spans {
                (at[k][l], n[k][l]) = (place, len);
                longest[k] = longest[k].max(len as usize);
            }
            let rows = longest.iter().rposition(|&m| m > 0).map_or(0, |k| k + 1);
            let (mut color, mut depth) = (vec![0u32; PIXELS], vec![1.0f32; PIXELS]);
            let spans = Spans {
                at: &at,
                n: &n,
                longest: &longest[..rows],
                count,
            };
            // SAFETY: AVX2 and AVX-512 F, VL and CD were detected; `rgb` and `zs` are
            // initialised.
            let wrote = unsafe {
                let flat = flat.then(|| _mm256_set1_epi32(9));
                scatter_depth_tested(&mut color, &mut depth, &spans, &rgb, &zs, flat)
            };
            (wrote, color, depth)
        };
        // Three lanes, one row each, no pixel shared: lane 0 passes, lane 1 fails, lane
        // 2 passes on the second row; lane 4 (past the batch) is never written.
        let ok = [(0, 0, 5, 3), (0, 1, 20, 2), (1, 2, 30, 1), (0, 4, 40, 2)];
        for flat in [false, true] {
            let (wrote, color, depth) = run(&ok, 3, flat);
            assert_eq!(
                wrote,
                Some(Passed {
                    pixels: 4,
                    lanes: 0b101
                })
            );
            let c = |l: u32| if flat { 9 } else { l };
            for i in 0..PIXELS {
                let (want_c, want_z) = match i {
                    5..=7 => (c(1), 0.5),
                    30 => (c(3), 0.25),
                    _ => (0, 1.0),
                };
                assert_eq!((color[i], depth[i]), (want_c, want_z), "pixel {i}, flat {flat}");
            }
        }
        // A NaN depth never passes.
        let (wrote, color, _) = run(&[(0, 3, 8, 2)], 4, false);
        assert_eq!(wrote, Some(Passed { pixels: 0, lanes: 0 }));
        assert!(color.iter().all(|&c| c == 0));
        // Every lane's span of `len` pixels on rows `0..rows`, each in a place of its own.
        let spread = |rows: usize, len: i32| -> Vec<(usize, usize, i32, i32)> {
            (0..rows)
                .flat_map(|k| (0..LANES).map(move |l| (k, l, 16 * (LANES * k + l) as i32, len)))
                .collect()
        };
        // As many pixels as the registers hold: accepted where distinct, lanes 0, 2, 4
        // and 6 passing (lanes 1 and 5 are behind, 3 and 7 NaN).
        let (rows, len) = (2, (SCATTERED / (2 * LANES)) as i32);
        let full = spread(rows, len);
        let (wrote, color, _) = run(&full, LANES, false);
        let passed = 2 * len;
        assert_eq!(
            wrote,
            Some(Passed {
                pixels: 4 * passed as u32,
                lanes: 0b0101_0101
            })
        );
        assert_eq!(color.iter().filter(|&&c| c != 0).count(), 4 * passed as usize);
        // Refused, nothing written: a pixel in two spans (lane 2's row over lane 0's),
        // a pixel of the last register also in the first, one pixel more than the
        // registers hold, a span past the rows.
        let shared = vec![(0, 0, 5, 3), (1, 2, 7, 1)];
        let mut far = full.clone();
        far.last_mut().unwrap().2 = 3;
        let many = spread(rows, len + 1);
        let past = vec![(0, 0, PIXELS as i32 - 2, 3)];
        for (spans, count) in [(shared, 3), (far, LANES), (many, LANES), (past, 1)] {
            let (wrote, color, depth) = run(&spans, count, false);
            assert!(wrote.is_none(), "{spans:?}");
            assert!(color.iter().all(|&c| c == 0) && depth.iter().all(|&z| z == 1.0));
        }
    }

    /// Triangles `0..n` one after the other by `draw(t, color, depth)`, each through
    /// the masked writers: colour rows, depth rows, pixels and the union of the
    /// rectangles.
    fn sequential(
        n: usize,
        mut color: Vec<u32>,
        mut depth: Vec<f32>,
        mut draw: impl FnMut(usize, &mut [u32], &mut [f32]) -> Written,
    ) -> (Vec<u32>, Vec<f32>, u64, [usize; 4]) {
        let (mut pixels, mut rect) = (0, [usize::MAX, 0, usize::MAX, 0]);
        for t in 0..n {
            let w = draw(t, &mut color, &mut depth);
            if w.pixels > 0 {
                pixels += w.pixels;
                rect = [
                    rect[0].min(w.rect[0]),
                    rect[1].max(w.rect[1]),
                    rect[2].min(w.rect[2]),
                    rect[3].max(w.rect[3]),
                ];
            }
        }
        (color, depth, pixels, if pixels > 0 { rect } else { [0; 4] })
    }

    /// The screen vertex of corner `v` with attributes `attrs`.
    fn at<const N: usize>(screen: &[[f32; 4]], v: u32, attrs: [f32; N]) -> ScreenVertex<N> {
        let [x, y, z, inv_w] = screen[v as usize];
        ScreenVertex {
            x,
            y,
            z,
            inv_w,
            attrs,
        }
    }

    /// The Gouraud batch triangle by triangle, with the vertices the fill builds for
    /// the masked writers.
    fn one_by_one<const PERSP: bool, const DEPTH: bool>(
        tris: &[[u32; 3]],
        screen: &[[f32; 4]],
        colors: &[[f32; 3]],
        color: Vec<u32>,
        depth: Vec<f32>,
        s: Scissor,
    ) -> (Vec<u32>, Vec<f32>, u64, [usize; 4]) {
        sequential(tris.len(), color, depth, |t, color, depth| {
            let tri = tris[t];
            let c = tri.map(|v| colors[v as usize].map(|c| c * 255.0));
            let v: [ScreenVertex<3>; 3] = std::array::from_fn(|k| {
                let inv_w = screen[tri[k] as usize][3];
                at(screen, tri[k], if PERSP { c[k].map(|a| a * inv_w) } else { c[k] })
            });
            let rows = Gouraud::<PERSP>(GouraudShader::new(c));
            // SAFETY: the caller checked for AVX2.
            unsafe { masked::fill_triangle::<3, WIDE, DEPTH, _>(&v, color, depth, s, &rows) }.unwrap()
        })
    }

    /// The flat batch (`colors[t]` for triangle `t`) triangle by triangle.
    fn flat_one_by_one<const DEPTH: bool>(
        tris: &[[u32; 3]],
        screen: &[[f32; 4]],
        colors: &[u32],
        color: Vec<u32>,
        depth: Vec<f32>,
        s: Scissor,
    ) -> (Vec<u32>, Vec<f32>, u64, [usize; 4]) {
        sequential(tris.len(), color, depth, |t, color, depth| {
            let v = tris[t].map(|v| at(screen, v, []));
            // SAFETY: the caller checked for AVX2.
            unsafe { masked::fill_triangle::<0, WIDE, DEPTH, _>(&v, color, depth, s, &Flat(colors[t])) }
                .unwrap()
        })
    }

    /// A coordinate near `base`: anywhere within `±reach`, or on the quarter-pixel grid
    /// (centres and ties of `⌈x − ½⌉`).
    fn near(reach: f32) -> impl Strategy<Value = f32> {
        prop_oneof![
            3 => float_in(-reach, reach),
            1 => (-(4.0 * reach) as i32..=(4.0 * reach) as i32).prop_map(|q| q as f32 * 0.25),
        ]
    }

    /// How far the corners of a generated triangle lie from its base point: most
    /// triangles fit a batch ([`fits`]), some are too wide or too tall.
    const REACH_X: f32 = 0.49 * COLS as f32;
    const REACH_Y: f32 = 0.6 * ROWS as f32;

    /// What the batch tests draw: one to eight triangles over `screen` (with colours
    /// `colors`, also read as normals and positions), in a band `scissor` of an image
    /// `height` rows tall, against the depths `depth` (none without the depth test).
    #[derive(Debug, Clone)]
    struct Scene {
        tris: Vec<[u32; 3]>,
        screen: Vec<[f32; 4]>,
        colors: Vec<[f32; 3]>,
        scissor: Scissor,
        height: usize,
        depth: Vec<f32>,
        persp: bool,
    }

    /// One to eight small triangles (both windings, slivers, shared and repeated
    /// corners, partly outside the band or the image, corners on pixel centres,
    /// colours outside `[0, 1]`, equal depths), orthographic or perspective, with or
    /// without random depths to test against.
    fn scene() -> impl Strategy<Value = Scene> {
        (
            prop::collection::vec(
                (
                    (float_in(-8.0, 76.0), float_in(-8.0, 56.0)),
                    prop::collection::vec((near(REACH_X), near(REACH_Y)), 3),
                ),
                1..=LANES,
            ),
            prop::collection::vec(
                (
                    float_in(0.0, 1.0),
                    float_in(0.2, 3.0),
                    (float_in(-0.2, 1.3), float_in(0.0, 1.0), float_in(0.0, 1.2)),
                ),
                24,
            ),
            prop::collection::vec(0usize..40, 24),
            (
                (1usize..70, 1usize..50),
                (float64_in(0.0, 1.0), float64_in(0.0, 1.0)),
            ),
            prop::collection::vec(float_in(0.0, 1.0), 1..40),
            (any::<bool>(), any::<bool>(), any::<bool>()),
        )
            .prop_filter_map(
                "an empty band",
                |(tris, corners, share, ((w, h), band), z, (depth_test, persp, level))| {
                    // Corner `3t + k` of triangle `t`; some triangles take an earlier
                    // corner instead (a shared vertex, or a repeated one: a degenerate
                    // triangle).
                    let mut screen = Vec::new();
                    let mut colors = Vec::new();
                    for (t, ((bx, by), offsets)) in tris.iter().enumerate() {
                        for (k, &(dx, dy)) in offsets.iter().enumerate() {
                            let (zc, inv_w, c) = corners[3 * t + k];
                            let zc = if level { z[0] } else { zc };
                            screen.push([bx + dx, by + dy, zc, if persp { inv_w } else { 1.0 }]);
                            colors.push([c.0, c.1, c.2]);
                        }
                    }
                    let tris: Vec<[u32; 3]> = (0..tris.len())
                        .map(|t| {
                            std::array::from_fn(|k| {
                                let own = 3 * t + k;
                                let other = share[own];
                                (if other < own { other } else { own }) as u32
                            })
                        })
                        .collect();
                    let (a, b) = ((band.0 * h as f64) as usize, (band.1 * h as f64) as usize);
                    let scissor = Scissor {
                        width: w,
                        row0: a.min(b),
                        row1: a.max(b).max(a.min(b) + 1).min(h),
                    };
                    if scissor.row0 >= scissor.row1 {
                        return None;
                    }
                    let len = (scissor.row1 - scissor.row0) * w;
                    let depth = if depth_test {
                        (0..len).map(|k| z[k % z.len()]).collect()
                    } else {
                        Vec::new()
                    };
                    Some(Scene {
                        tris,
                        screen,
                        colors,
                        scissor,
                        height: h,
                        depth,
                        persp,
                    })
                },
            )
    }

    /// Checks what a kernel did against what the masked writers did one by one:
    /// the same colours, depth bits, pixel count and rectangle where it wrote the
    /// batch, and nothing at all, only for a triangle that does not fit, where it
    /// declined.
    fn same_as_one_by_one(
        sc: &Scene,
        filled: Filled,
        got: (&[u32], &[f32]),
        expected: &(Vec<u32>, Vec<f32>, u64, [usize; 4]),
    ) -> Result<(), TestCaseError> {
        let bits = |d: &[f32]| d.iter().map(|d| d.to_bits()).collect::<Vec<_>>();
        match filled {
            Filled::Done(written) => {
                prop_assert_eq!(got.0, &expected.0[..]);
                prop_assert_eq!(bits(got.1), bits(&expected.1));
                prop_assert_eq!(written.pixels, expected.2);
                prop_assert_eq!(written.rect, expected.3);
            }
            Filled::Fallback => {
                prop_assert!(got.0.iter().all(|&c| c == SENTINEL));
                prop_assert_eq!(bits(got.1), bits(&sc.depth));
                let declined = sc.tris.iter().any(|t| {
                    let ys = t.map(|v| sc.screen[v as usize][1]);
                    let lo = ys[0].min(ys[1]).min(ys[2]);
                    let hi = ys[0].max(ys[1]).max(ys[2]);
                    !fits(
                        crate::raster::row_range(lo, hi, sc.height),
                        t.map(|v| sc.screen[v as usize][0]),
                    )
                });
                prop_assert!(declined);
            }
        }
        Ok(())
    }

    /// [`same_as_one_by_one`] for writes in any order of the triangles (`singles[t]`:
    /// triangle `t` alone on a clear image): the same pixel count and rectangle, every
    /// pixel that one triangle covers its colour, and one covered by several one of
    /// theirs.
    fn same_up_to_order(
        sc: &Scene,
        filled: Filled,
        got: &[u32],
        expected: &(Vec<u32>, Vec<f32>, u64, [usize; 4]),
        singles: &[Vec<u32>],
    ) -> Result<(), TestCaseError> {
        let Filled::Done(written) = filled else {
            return same_as_one_by_one(sc, filled, (got, &[]), expected);
        };
        prop_assert_eq!(written.pixels, expected.2);
        prop_assert_eq!(written.rect, expected.3);
        for (i, &c) in got.iter().enumerate() {
            let mut covering = singles
                .iter()
                .map(|one| one[i])
                .filter(|&c| c != SENTINEL)
                .peekable();
            if covering.peek().is_none() {
                prop_assert_eq!(c, SENTINEL, "pixel {}", i);
            } else {
                prop_assert!(covering.any(|t| t == c), "pixel {}: {:06x}", i, c);
            }
        }
        Ok(())
    }

    /// The Phong batch triangle by triangle through the masked writers with `rows`:
    /// vertex `v`'s attributes are `attrs(v)`, times `1/w` with `PERSP`, as the fill
    /// builds them.
    fn points_one_by_one<const N: usize, const PERSP: bool, const DEPTH: bool, R>(
        sc: &Scene,
        attrs: impl Fn(u32) -> [f32; N],
        rows: &R,
    ) -> (Vec<u32>, Vec<f32>, u64, [usize; 4])
    where
        R: RowChunks<N, { crate::optics::one_light::LANES }>,
    {
        let len = sc
            .depth
            .len()
            .max((sc.scissor.row1 - sc.scissor.row0) * sc.scissor.width);
        sequential(
            sc.tris.len(),
            vec![SENTINEL; len],
            sc.depth.clone(),
            |t, color, depth| {
                let v = sc.tris[t].map(|v| {
                    let inv_w = sc.screen[v as usize][3];
                    at(&sc.screen, v, attrs(v).map(|a| if PERSP { a * inv_w } else { a }))
                });
                // SAFETY: the caller checked for AVX2.
                unsafe {
                    masked::fill_triangle::<N, { crate::optics::one_light::LANES }, DEPTH, _>(
                        &v, color, depth, sc.scissor, rows,
                    )
                }
                .unwrap()
            },
        )
    }

    /// A light rig with directional and point lights and a viewer at the eye (or at
    /// infinity, `eye = false`, for the one-light model with `one`).
    fn rig(eye: bool, one: bool) -> crate::optics::LightRig {
        use crate::optics::{DirectionalLight, LightRig, PointLight};
        use glam::Vec3;
        LightRig {
            ambient: Vec3::new(0.5, 0.45, 0.4),
            directional: vec![DirectionalLight {
                to_light: crate::math::unit(Vec3::new(-1.0, 1.0, 1.0)),
                radiance: Vec3::new(0.9, 0.8, 1.0),
            }],
            point: if one {
                vec![]
            } else {
                vec![PointLight {
                    position: Vec3::new(1.5, 1.0, 0.5),
                    radiance: Vec3::new(0.4, 0.5, 0.2),
                }]
            },
            eye: eye.then_some(Vec3::ZERO),
        }
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(3000))]

        /// Per-pixel Phong batches ([`fill_points`]): the one-light model
        /// (orthographic, normals only) and the general one (normals, and with `N = 6`
        /// view-space positions; orthographic or perspective), with and without the
        /// depth test: the batch writes exactly what the masked writers write with the
        /// fill's per-pixel Phong rows triangle by triangle, or nothing.
        #[test]
        fn a_phong_batch_writes_what_the_masked_writers_write_one_by_one(
            sc in scene(),
            kind in 0usize..3,
        ) {
            use crate::optics::one_light::PhongOneLight;
            use crate::optics::power::IntPower;
            use crate::optics::rig_lanes::{RigLanes, RigRows};
            prop_assume!(masked::available());
            let m = crate::optics::Material::default();
            // Colours as signed normals, and as positions in front of the eye.
            let normal = |v: u32| sc.colors[v as usize].map(|c| 2.0 * c - 1.0);
            let position = |v: u32| {
                let c = sc.colors[v as usize];
                [c[0] * 2.0 - 1.0, c[1] - 0.5, -1.0 - 3.0 * c[2]]
            };
            let attrs6 = |v: u32| {
                let (n, p) = (normal(v), position(v));
                [n[0], n[1], n[2], p[0], p[1], p[2]]
            };
            let normals: Vec<[f32; 3]> = (0..sc.colors.len() as u32).map(normal).collect();
            let positions: Vec<[f32; 3]> = (0..sc.colors.len() as u32).map(position).collect();
            let mut batch = Batch::default();
            for &t in &sc.tris {
                batch.push(t);
            }
            let depth_test = !sc.depth.is_empty();
            let len = (sc.scissor.row1 - sc.scissor.row0) * sc.scissor.width;
            let (mut color_b, mut depth_b) = (vec![SENTINEL; len], sc.depth.clone());
            let one = PhongOneLight::new(&m, &rig(false, true), IntPower(4));
            let lanes = RigLanes::new(&m, &rig(true, false), IntPower(4)).unwrap();
            let s = sc.scissor;
            macro_rules! run {
                ($n:literal, $p:literal, $d:literal, $shader:expr, $rows:expr, $attrs:expr) => {
                    (
                        fill_points::<$n, $p, $d, _>(&batch, &sc.screen, &normals, &positions, $shader, &mut color_b, &mut depth_b, s),
                        points_one_by_one::<$n, $p, $d, _>(&sc, $attrs, $rows),
                    )
                };
            }
            // SAFETY: AVX2 is available (assumed above).
            let (filled, expected) = unsafe {
                match (kind, sc.persp, depth_test) {
                    // The one-light model is orthographic only (its rows never divide).
                    (0, _, false) => run!(3, false, false, &one, &one, normal),
                    (0, _, true) => run!(3, false, true, &one, &one, normal),
                    (1, false, false) => run!(3, false, false, &lanes, &RigRows::<false, _>(&lanes), normal),
                    (1, false, true) => run!(3, false, true, &lanes, &RigRows::<false, _>(&lanes), normal),
                    (1, true, false) => run!(3, true, false, &lanes, &RigRows::<true, _>(&lanes), normal),
                    (1, true, true) => run!(3, true, true, &lanes, &RigRows::<true, _>(&lanes), normal),
                    (_, false, false) => run!(6, false, false, &lanes, &RigRows::<false, _>(&lanes), attrs6),
                    (_, false, true) => run!(6, false, true, &lanes, &RigRows::<false, _>(&lanes), attrs6),
                    (_, true, false) => run!(6, true, false, &lanes, &RigRows::<true, _>(&lanes), attrs6),
                    (_, true, true) => run!(6, true, true, &lanes, &RigRows::<true, _>(&lanes), attrs6),
                }
            };
            same_as_one_by_one(&sc, filled, (&color_b, &depth_b), &expected)?;
        }

        /// Gouraud (orthographic and perspective) and flat batches, with and without
        /// the depth test against random depths: the batch writes exactly what the
        /// masked writers write triangle by triangle in the batch's order (colours,
        /// depth bits, the pixel count and the rectangle), or, where it declines the
        /// batch, nothing at all.
        #[test]
        fn a_batch_writes_what_the_masked_writers_write_one_by_one(
            sc in scene(),
            flat in any::<bool>(),
        ) {
            prop_assume!(masked::available());
            let Scene { tris, screen, colors, scissor: s, depth, persp, .. } = &sc;
            let (s, persp, depth_test) = (*s, *persp, !depth.is_empty());
            let len = (s.row1 - s.row0) * s.width;
            let mut batch = Batch::default();
            let face_colors: Vec<u32> = (0..tris.len() as u32).map(|t| 0x10_2030 * (t + 1)).collect();
            for (&t, &c) in tris.iter().zip(&face_colors) {
                if flat {
                    batch.push_flat(t, c);
                } else {
                    batch.push(t);
                }
            }
            let (mut color_b, mut depth_b) = (vec![SENTINEL; len], depth.clone());
            // SAFETY: AVX2 is available (assumed above).
            let (filled, expected) = unsafe {
                macro_rules! both {
                    ($p:literal, $d:literal) => {
                        (
                            fill_gouraud::<$p, $d>(&batch, screen, colors, &mut color_b, &mut depth_b, s),
                            one_by_one::<$p, $d>(tris, screen, colors, vec![SENTINEL; len], depth.clone(), s),
                        )
                    };
                }
                match (persp, depth_test) {
                    _ if flat && depth_test => (
                        fill_flat::<true>(&batch, screen, &mut color_b, &mut depth_b, s),
                        flat_one_by_one::<true>(tris, screen, &face_colors, vec![SENTINEL; len], depth.clone(), s),
                    ),
                    _ if flat => (
                        fill_flat::<false>(&batch, screen, &mut color_b, &mut depth_b, s),
                        flat_one_by_one::<false>(tris, screen, &face_colors, vec![SENTINEL; len], depth.clone(), s),
                    ),
                    (false, false) => both!(false, false),
                    (false, true) => both!(false, true),
                    (true, false) => both!(true, false),
                    (true, true) => both!(true, true),
                }
            };
            if !depth_test {
                // The scattered writes (`scatter_spans`) land in another order: where
                // triangles overlap, a pixel may hold any of their colours.
                let singles: Vec<Vec<u32>> = tris
                    .iter()
                    .zip(&face_colors)
                    .map(|(t, &c)| {
                        let clear = vec![SENTINEL; len];
                        if flat {
                            flat_one_by_one::<false>(&[*t], screen, &[c], clear, vec![], s).0
                        } else if persp {
                            one_by_one::<true, false>(&[*t], screen, colors, clear, vec![], s).0
                        } else {
                            one_by_one::<false, false>(&[*t], screen, colors, clear, vec![], s).0
                        }
                    })
                    .collect();
                same_up_to_order(&sc, filled, &color_b, &expected, &singles)?;
            } else {
                same_as_one_by_one(&sc, filled, (&color_b, &depth_b), &expected)?;
            }
        }
    }
}
