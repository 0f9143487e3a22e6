//! Textures: an image that gives the surface colour `C_s` per pixel, decoded once
//! (PNG or JPEG through the `image` crate), mip-mapped once at load, and sampled with a
//! [`Filter`] chosen per entity.
//!
//! Conventions (issue 15):
//! - texel bytes are used as *linear* values, `c = byte / 255`, as the rest of the
//!   pipeline is (no sRGB decoding): a texel of 255 is the material's `Kd` colour, which
//!   multiplies it as MTL defines (`C_s = Kd ⊙ texel`);
//! - texel `(i, j)` of a `w × h` image has its centre at `u = (i + ½)/w`,
//!   `v = (j + ½)/h`; row 0 is `v = 0` (the top of the image, the sphere's north pole);
//! - `u` wraps (`u − ⌊u⌋`), `v` clamps to `[0, 1]`; a coordinate that is NaN or
//!   infinite reads as 0 (defined, never a panic), and one far outside `[0, 1]` wraps
//!   or clamps like any other;
//! - [`Filter::Nearest`] takes the texel whose cell holds `(u, v)`, [`Filter::Bilinear`]
//!   blends the four texels around it (level 0 only, whatever the size on screen),
//!   [`Filter::Trilinear`] blends two bilinear lookups in the mip levels around
//!   `λ = log₂ ρ`, with `ρ = max(|∂(u,v)/∂x|, |∂(u,v)/∂y|)` in level-0 texels per pixel
//!   (the OpenGL rule), clamped to the chain.
//!
//! Mip level `k + 1` is the 2×2 box average of level `k` (a side of odd length keeps
//! its last texel in the last cell), down to 1×1. Texels are stored packed
//! `0x00RRGGBB`, 4 bytes each, so a 256×128 texture is 128 KiB (170 KiB with its
//! mips) and stays in the L2 cache; bilinear lookups read a padded copy of level 0
//! (`(w + 2) × (h + 2)` texels, another 130 KiB here), whose columns and rows around the
//! image repeat the wrapped columns and clamped rows, so that a footprint is one index.
//!
//! Design notes (bilinear Gouraud, sphere 128x64 at 1920x1080, 2 threads, 5 rounds
//! alternating with the untextured frame and main d46a95d on a loaded machine):
//! - the padded level 0 and the cells in SSE2 (`cvttps2dq` instead of Rust's saturating
//!   casts, scalar selects per lane): textured 18.96 → 16.54 ms (median; faster in all 5
//!   rounds), textured/untextured 10.4 → 7.3 (the same bits);
//!   a second set of 5 rounds: 13.05 → 12.25 ms (4 of 5 rounds faster), over the 10
//!   rounds 15.10 → 13.42 ms, per-round ratio 8.7 → 7.1;
//! - lost: the blend per pixel with the three channels in one SSE register (two 8-byte
//!   loads per pixel, then a transpose to lanes): 18.9 → 23.5 ms;
//! - lost: the padded texels read unchecked (the clamp keeps every index in range):
//!   12.4 → 15.2 ms against the checked reads, 5 alternating rounds.
//! - bilinear lookups of 4 and 8 lanes on CPUs with AVX2 in one function of AVX2
//!   registers (`level0_avx2`: the wrap, the clamp, the cells, the two texel
//!   pairs of each lane by 8-byte loads, the blends), where the portable code had the
//!   wrap and the clamp lane by lane in scalar registers and 16 checked loads per 4
//!   pixels; flat and Gouraud rows 8 lanes wide. On an AMD EPYC (Zen 4) VM, 2 threads,
//!   5 alternating rounds: Gouraud textured/untextured 3.42 → 2.85, Phong 2.18 → 1.94,
//!   the same bits (PNGs compared). Lost on the way: the four corners by AVX2 gathers
//!   (Gouraud 3.42 → 3.64: gathers are slow on this CPU too).
//! - inlined into the packed fill (`bilinear_level0_lanes`, its pieces in `avx2`
//!   as functions, not closures, so that they take the caller's instruction set):
//!   see `systems::fill_textured`'s notes. Lost again, with the lookup inlined: each
//!   row's texel pairs by two 4-lane gathers of 8-byte pairs
//!   (`_mm256_i32gather_epi64`) in place of eight 8-byte loads, the same pixels: one
//!   thread, five alternating rounds at 1920x1080, Gouraud 1.023, Phong 0.974 (noise).
//! - nearest lookups of 4 and 8 lanes in AVX2 registers too (`nearest_level0_lanes`:
//!   the same wrap, clamp and cells, one 4-byte load per lane), where they had been
//!   left to the portable code and nearest cost more than bilinear: textured Gouraud
//!   seed at 1920x1080, two threads, 5 alternating rounds, nearest 4.32 → 2.72 ms
//!   (per-round ratio 0.625; 0.863 of bilinear's time, where it had been 1.25x), the
//!   same pixels (PNGs of every mode, perspective, `--aa 4` and the checkerboard).
//! - the 16-lane bilinear lookups (`level0_zmm`) of a magnified triangle read its
//!   `WindowZmm`: 8×8 texels of the padded level 0 around the cells of its corners,
//!   loaded once per triangle into four AVX-512 registers and looked up by two
//!   permutations and a blend per corner of the footprint, where the four gathers of
//!   8-byte pairs and their four permutations had taken 22 % of the textured Gouraud
//!   fill's samples. Each chunk checks that its live lanes' footprints lie in the
//!   window and takes the gathers otherwise (a minified texture, the seam, a texture
//!   under 6 texels a side), so the texels are the same. Zen 5 VM, two threads, 5
//!   alternating rounds at 1920x1080 against the gathers, with the set-up hoist of
//!   `raster::packed_zmm` (noisy): textured Gouraud 0.88 of the time, flat 0.84, Phong
//!   0.94, spot with the checkerboard 0.90; against main 5a973db, Gouraud 0.81, Phong
//!   0.89, one thread 0.91, the untextured frames 1.00 and 0.99. Nearest lookups read
//!   the same window (texel `(i, j)` is the padded level's `(i + 1, j + 1)`): perf put
//!   21 % of the textured Gouraud fill's samples (nearest, one thread) just after its
//!   one gather, 0.4 % after the change; the timings of that session were too noisy
//!   to show it (an A/A run of one binary against its copy gave 0.88).
//! - a triangle whose footprints' cells lie within 4×4 texels (the seed sphere's, two
//!   texels a side at 256x128) takes `WindowZmm::Planes`: the 16 texels unpacked once
//!   per triangle into one register per channel, so that each corner's channel is one
//!   `vpermps`, where the 8×8 window took two permutations, a blend and the unpacking
//!   (shift, mask, conversion, scale) per corner and chunk: perf had put 9.4 % of the
//!   textured Gouraud frame's samples on that unpacking, 1.9 % on the permutations. The
//!   same bits (the unpacking is the same operations on the same texels). Zen 5 VM,
//!   `bench --size 1920x1080 --texture assets/textures/smooth.png`, with
//!   `raster::packed_zmm`'s held chunks (since dropped: they measured as noise), against
//!   the build before both: one thread, 7
//!   alternating rounds, per-round ratio 0.862 (fastest frames 0.884); two threads, 9
//!   rounds, textured/untextured Gouraud 2.33 → 1.95x (per-round medians; 2.78 → 2.52 ms
//!   against 1.19 ms), textured Phong 2.66 → 2.34 ms against 1.64 ms untextured Phong
//!   (1.62 → 1.43x of the medians). Very noisy: the rounds ranged 1.65–2.60x.
//!   Then the planes' lookup first in `level0_zmm`, with the level's size kept in the
//!   window (a chunk had loaded it, bounds-checked, from the image after every
//!   scatter, which may alias it) and the cells without the clamps that change nothing
//!   after the wrap (`WindowZmm::planes`): one thread, 7 rounds, 0.989 (fastest frames
//!   0.978); two threads, 9 rounds against the build before both steps: textured
//!   Gouraud 2.29 → 2.03 ms against 0.88 ms untextured (per-round 2.46 → 2.43x, the
//!   rounds 1.3–3.1x), textured Phong 2.36 → 1.96 ms against 1.36 ms untextured Phong
//!   (per-round 1.71 → 1.50x; fastest frames 1.67 → 1.46x).
//!   Each texel's difference to its right neighbour is made once per triangle too
//!   (`b − a` of every footprint whose top-left texel it is; the same bits), which
//!   leaves a corner's horizontal blend a multiply and an add. Measured together with
//!   the grey Gouraud faces (`systems::fill_textured` notes).

use glam::Vec3;
use std::fmt;
use std::path::{Path, PathBuf};
use std::str::FromStr;
use std::sync::Arc;

/// The largest side a texture may have, in texels (larger images are refused).
pub const MAX_SIDE: u32 = 16384;

/// How a texture is sampled (see the module documentation).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default)]
pub enum Filter {
    /// The nearest texel of level 0.
    Nearest,
    /// The four texels of level 0 around the point, blended (the default).
    #[default]
    Bilinear,
    /// Bilinear in the two mip levels around the level the screen-space derivatives
    /// of `u, v` ask for, blended.
    Trilinear,
}

impl Filter {
    /// Every filter, cheapest first.
    pub const ALL: [Filter; 3] = [Filter::Nearest, Filter::Bilinear, Filter::Trilinear];

    /// The name the command line and scene files use.
    pub fn name(self) -> &'static str {
        match self {
            Filter::Nearest => "nearest",
            Filter::Bilinear => "bilinear",
            Filter::Trilinear => "trilinear",
        }
    }
}

impl fmt::Display for Filter {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

impl FromStr for Filter {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        match s.to_ascii_lowercase().as_str() {
            "nearest" => Ok(Filter::Nearest),
            "bilinear" => Ok(Filter::Bilinear),
            "trilinear" => Ok(Filter::Trilinear),
            _ => Err(format!(
                "unknown texture filter {s:?} (expected nearest, bilinear or trilinear)"
            )),
        }
    }
}

/// Why a texture could not be made.
#[derive(Debug, thiserror::Error)]
pub enum TextureError {
    /// The file could not be read or decoded.
    #[error("texture {}: {message}", path.display())]
    Decode {
        /// The file.
        path: PathBuf,
        /// What the decoder said.
        message: String,
    },
    /// A side of zero texels.
    #[error("texture {name}: the image is {width}x{height}, a side of 0 texels")]
    Empty {
        /// The file or a description.
        name: String,
        /// Width.
        width: u32,
        /// Height.
        height: u32,
    },
    /// A side above [`MAX_SIDE`].
    #[error("texture {name}: the image is {width}x{height}, a side above the {MAX_SIDE} texels allowed")]
    TooLarge {
        /// The file or a description.
        name: String,
        /// Width.
        width: u32,
        /// Height.
        height: u32,
    },
    /// The texel buffer does not hold `width × height` texels.
    #[error("texture {name}: {len} bytes for {width}x{height} RGB texels")]
    Size {
        /// A description.
        name: String,
        /// Width.
        width: u32,
        /// Height.
        height: u32,
        /// Bytes given.
        len: usize,
    },
}

/// One level of a mip chain: `width × height` packed texels, row 0 first, at `offset`
/// in [`TextureImage`]'s one texel array.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Level {
    width: u32,
    height: u32,
    offset: u32,
}

/// The lanes of a chunk of pixels sampled together (the fill's chunk width).
pub const LANES: usize = 4;

/// `[r, g, b]` of `W` texels ([`LANES`] unless named), each channel an array of lanes.
pub type Texels<const W: usize = LANES> = [[f32; W]; 3];

/// `v` as an index in `0..=max` (`v` already in `[0, max + 1)` but for rounding; NaN
/// gives 0): a float compare and a truncation, which vectorize.
#[inline(always)]
fn index(v: f32, max: u32) -> u32 {
    let m = max as f32;
    let v = if v > 0.0 { v } else { 0.0 };
    let v = if v < m { v } else { m };
    v as u32
}

/// The linear colour `byte / 255` of a packed texel.
#[inline(always)]
fn unpack(t: u32) -> Vec3 {
    const K: f32 = 1.0 / 255.0;
    Vec3::new(
        ((t >> 16) & 0xff) as f32 * K,
        ((t >> 8) & 0xff) as f32 * K,
        (t & 0xff) as f32 * K,
    )
}

/// `u − ⌊u⌋` in `[0, 1)`, and 0 for NaN and infinities (compares and selects only,
/// which vectorize over lanes).
#[inline(always)]
pub fn wrap(u: f32) -> f32 {
    let t = u - u.floor();
    // NaN fails `t > 0`; `t` may round to 1 for a tiny negative `u`.
    let t = if t > 0.0 { t } else { 0.0 };
    if t < 1.0 {
        t
    } else {
        0.0
    }
}

/// `v` clamped to `[0, 1]`, and 0 for NaN.
#[inline(always)]
pub fn clamp_v(v: f32) -> f32 {
    if v > 0.0 {
        if v < 1.0 {
            v
        } else {
            1.0
        }
    } else {
        0.0
    }
}

/// A decoded, mip-mapped texture image (immutable; share it with an [`Arc`]).
///
/// ```
/// use phong_raster::texture::{Filter, TextureImage};
/// // A 2×1 image: red and blue. Texel centres at u = 1/4 and 3/4.
/// let t = TextureImage::from_rgb8(2, 1, &[255, 0, 0, 0, 0, 255], "two").unwrap();
/// assert_eq!(t.sample(Filter::Nearest, 0.25, 0.5, 0.0).to_array(), [1.0, 0.0, 0.0]);
/// // Half way between the centres, bilinear blends them; u wraps.
/// assert_eq!(t.sample(Filter::Bilinear, 0.5, 0.5, 0.0).to_array(), [0.5, 0.0, 0.5]);
/// assert_eq!(t.sample(Filter::Bilinear, 1.0, 0.5, 0.0), t.sample(Filter::Bilinear, 0.0, 0.5, 0.0));
/// assert_eq!(t.levels(), 2);
/// ```
#[derive(Debug, Clone, PartialEq)]
pub struct TextureImage {
    /// Every level's texels, level 0 first.
    texels: Vec<u32>,
    /// Level 0 padded for bilinear lookups ([`pad_level0`]): `(w + 2) × (h + 2)`.
    padded: Vec<u32>,
    levels: Vec<Level>,
    name: String,
}

impl TextureImage {
    /// Decodes a PNG or JPEG file (the format from its content). Errors name the file:
    /// unreadable or undecodable, a side of 0 or above [`MAX_SIDE`] texels.
    pub fn load(path: impl AsRef<Path>) -> Result<TextureImage, TextureError> {
        let path = path.as_ref();
        let decode = |message: String| TextureError::Decode {
            path: path.to_owned(),
            message,
        };
        // Read through `input_file` (a stream is read up to its limit, never forever),
        // then decoded from memory.
        let bytes = crate::input_file::read(path).map_err(|e| decode(e.to_string()))?;
        let open = || image::ImageReader::new(std::io::Cursor::new(&bytes[..])).with_guessed_format();
        let mut reader = open().map_err(|e| decode(e.to_string()))?;
        let name = path.display().to_string();
        let mut limits = image::Limits::default();
        limits.max_image_width = Some(MAX_SIDE);
        limits.max_image_height = Some(MAX_SIDE);
        reader.limits(limits);
        let img = reader.decode().map_err(|e| match e {
            image::ImageError::Limits(_) => match open()
                .map_err(image::ImageError::IoError)
                .and_then(|r| r.into_dimensions())
            {
                Ok((width, height)) if width > MAX_SIDE || height > MAX_SIDE => TextureError::TooLarge {
                    name: name.clone(),
                    width,
                    height,
                },
                // Both sides allowed: the decoder's memory limit (the image crate's
                // default, 512 MiB) is what the image passes.
                Ok((width, height)) => decode(format!(
                    "the image is {width}x{height}, more than the {} MiB the decoder may allocate",
                    image::Limits::default().max_alloc.unwrap_or(0) >> 20
                )),
                Err(e) => decode(e.to_string()),
            },
            e => decode(e.to_string()),
        })?;
        let rgb = img.to_rgb8();
        TextureImage::from_rgb8(rgb.width(), rgb.height(), rgb.as_raw(), &name)
    }

    /// A texture from `width × height` RGB bytes, row 0 first; `name` for messages.
    pub fn from_rgb8(width: u32, height: u32, rgb: &[u8], name: &str) -> Result<TextureImage, TextureError> {
        check_size(width, height, name)?;
        if rgb.len() as u64 != 3 * u64::from(width) * u64::from(height) {
            return Err(TextureError::Size {
                name: name.to_owned(),
                width,
                height,
                len: rgb.len(),
            });
        }
        let texels = rgb
            .chunks_exact(3)
            .map(|c| (u32::from(c[0]) << 16) | (u32::from(c[1]) << 8) | u32::from(c[2]))
            .collect();
        Ok(TextureImage::from_level(width, height, texels, name))
    }

    /// A texture whose texel `(i, j)` is `f(i, j)`, linear RGB in `[0, 1]`, stored as
    /// `round(255·c)` (clamped; NaN as 0).
    pub fn from_fn(
        width: u32,
        height: u32,
        name: &str,
        mut f: impl FnMut(u32, u32) -> [f32; 3],
    ) -> Result<TextureImage, TextureError> {
        check_size(width, height, name)?;
        let mut texels = Vec::with_capacity(width as usize * height as usize);
        for j in 0..height {
            for i in 0..width {
                texels.push(crate::optics::pack(Vec3::from(f(i, j))));
            }
        }
        Ok(TextureImage::from_level(width, height, texels, name))
    }

    /// The chain from level 0.
    fn from_level(width: u32, height: u32, texels: Vec<u32>, name: &str) -> TextureImage {
        let mut levels = vec![Level {
            width,
            height,
            offset: 0,
        }];
        let mut texels = texels;
        loop {
            let l = *levels.last().expect("level 0");
            if l.width == 1 && l.height == 1 {
                break;
            }
            let (w, h) = ((l.width / 2).max(1), (l.height / 2).max(1));
            let offset = texels.len() as u32;
            let at = |i: u32, j: u32| texels[(l.offset + j * l.width + i) as usize];
            let mut next = Vec::with_capacity(w as usize * h as usize);
            for j in 0..h {
                for i in 0..w {
                    let (i0, j0) = (2 * i, 2 * j);
                    let (i1, j1) = ((2 * i + 1).min(l.width - 1), (2 * j + 1).min(l.height - 1));
                    let mut sum = [0u32; 3];
                    for t in [at(i0, j0), at(i1, j0), at(i0, j1), at(i1, j1)] {
                        sum[0] += (t >> 16) & 0xff;
                        sum[1] += (t >> 8) & 0xff;
                        sum[2] += t & 0xff;
                    }
                    // Rounded to nearest (+2 before the division by 4).
                    let s = sum.map(|s| (s + 2) / 4);
                    next.push((s[0] << 16) | (s[1] << 8) | s[2]);
                }
            }
            texels.extend_from_slice(&next);
            levels.push(Level {
                width: w,
                height: h,
                offset,
            });
        }
        TextureImage {
            padded: pad_level0(&texels[..width as usize * height as usize], width, height),
            texels,
            levels,
            name: name.to_owned(),
        }
    }

    /// The file (or description) it was made from.
    pub fn name(&self) -> &str {
        &self.name
    }

    /// `[width, height]` of level 0.
    pub fn size(&self) -> [u32; 2] {
        [self.levels[0].width, self.levels[0].height]
    }

    /// The number of mip levels (down to 1×1).
    pub fn levels(&self) -> usize {
        self.levels.len()
    }

    /// Texel `(i, j)` of mip level `level`, linear RGB (`None` outside).
    pub fn texel(&self, level: usize, i: u32, j: u32) -> Option<[f32; 3]> {
        let l = self.levels.get(level)?;
        (i < l.width && j < l.height)
            .then(|| unpack(self.texels[(l.offset + j * l.width + i) as usize]).to_array())
    }

    /// The colour at `(u, v)` with `filter`; `rho` is the footprint of a pixel in
    /// level-0 texels (`max(|∂(u,v)/∂x|, |∂(u,v)/∂y|)` scaled by the size), which only
    /// [`Filter::Trilinear`] reads. Linear RGB in `[0, 1]`. The same numbers as the
    /// fill's [`TextureImage::sample_lanes`] (it is that, for one lane).
    pub fn sample(&self, filter: Filter, u: f32, v: f32, rho: f32) -> Vec3 {
        let t = self.sample_lanes(filter, [u; LANES], [v; LANES], [rho; LANES]);
        Vec3::new(t[0][0], t[1][0], t[2][0])
    }

    /// [`TextureImage::sample`] at `W` points at once (any `W`; the fill uses [`LANES`]
    /// and, for flat and Gouraud rows, 8), as arrays of lanes (structure of arrays, so
    /// the arithmetic vectorizes). Every lane is the same function of its own
    /// coordinates, whatever `W`.
    #[inline(always)]
    pub fn sample_lanes<const W: usize>(
        &self,
        filter: Filter,
        u: [f32; W],
        v: [f32; W],
        rho: [f32; W],
    ) -> Texels<W> {
        self.sample_lanes_on(crate::raster::masked::available(), filter, u, v, rho)
    }

    /// [`TextureImage::sample_lanes`] with the AVX2 check made by the caller (once per
    /// entity in the fill, not once per chunk of lanes): `avx2` must be
    /// [`crate::raster::masked::available`]'s answer.
    #[inline(always)]
    pub(crate) fn sample_lanes_on<const W: usize>(
        &self,
        avx2: bool,
        filter: Filter,
        u: [f32; W],
        v: [f32; W],
        rho: [f32; W],
    ) -> Texels<W> {
        #[cfg(target_arch = "x86_64")]
        if (W == 8 || W == 4) && filter != Filter::Trilinear && avx2 {
            // Four lanes are looked up twice over (an 8-lane register costs no more).
            let (u8, v8) = (
                std::array::from_fn(|k| u[k % W]),
                std::array::from_fn(|k| v[k % W]),
            );
            let bilinear = filter == Filter::Bilinear;
            // SAFETY: AVX2 is available. At 8 lanes (the packed fill, whose
            // instruction set has AVX2) inlined; at 4 (the portable rows) called.
            let t = unsafe {
                match (W == 8, bilinear) {
                    (true, true) => self.bilinear_level0_lanes(u8, v8),
                    (true, false) => self.nearest_level0_lanes(u8, v8),
                    (false, _) => self.level0_avx2(bilinear, u8, v8),
                }
            };
            return t.map(|c| std::array::from_fn(|k| c[k % 8]));
        }
        let u = u.map(wrap);
        let v = v.map(clamp_v);
        match filter {
            Filter::Nearest => {
                let l = self.levels[0];
                let (w, h) = (l.width as f32, l.height as f32);
                let at: [u32; W] = std::array::from_fn(|k| {
                    let i = index(u[k] * w, l.width - 1);
                    let j = index(v[k] * h, l.height - 1);
                    j * l.width + i
                });
                self.fetch(at)
            }
            Filter::Bilinear => self.bilinear_level0(u, v),
            Filter::Trilinear => {
                let last = (self.levels.len() - 1) as f32;
                // λ = log₂ ρ clamped to the chain; NaN (no footprint) is level 0.
                let lambda = rho.map(|r| {
                    let l = r.log2();
                    let l = if l > 0.0 { l } else { 0.0 };
                    if l < last {
                        l
                    } else {
                        last
                    }
                });
                let k0 = lambda.map(|l| l as usize);
                let t: [f32; W] = std::array::from_fn(|k| lambda[k] - k0[k] as f32);
                let top = self.levels.len() - 1;
                let a = self.bilinear(k0.map(|k| self.levels[k]), u, v);
                if t.iter().all(|&t| t == 0.0) {
                    return a;
                }
                let b = self.bilinear(k0.map(|k| self.levels[(k + 1).min(top)]), u, v);
                std::array::from_fn(|c| std::array::from_fn(|k| a[c][k] + (b[c][k] - a[c][k]) * t[k]))
            }
        }
    }

    /// The texels at `at` (indices into the texel array, in range by construction:
    /// every index is a level's offset plus a row below its height times its width plus
    /// a column below its width).
    ///
    /// Design: one load per lane and texel. AVX2 gathers (one instruction per texel of
    /// the 2×2 footprint) measured slower here: bilinear Gouraud at 1080p, one thread,
    /// 9.3 → 11.6 ms (this Xeon's gathers are microcoded), and on a Zen 4 as well
    /// (module notes).
    #[inline(always)]
    fn fetch<const W: usize>(&self, at: [u32; W]) -> Texels<W> {
        unpack_lanes(at.map(|a| self.texels[a as usize]))
    }

    /// [`TextureImage::bilinear`] in level 0 for every lane, the same numbers with the
    /// indices computed on whole arrays of lanes (integer selects, minima and maxima,
    /// which vectorize).
    #[inline(always)]
    fn bilinear_level0<const W: usize>(&self, u: [f32; W], v: [f32; W]) -> Texels<W> {
        let Level { width, height, .. } = self.levels[0];
        let (w, h) = (width as f32, height as f32);
        // x = u·w + ½ in [½, w + ½), y in [½, h + ½] (u, v wrapped and clamped), their
        // cells fx = ⌊clamp(x, 0, w)⌋ (the clamp keeps the conversion in range whatever
        // the rounding) and weights tx = x − fx.
        let (fx, fy, tx, ty) = cells(u, v, w, h);
        // The padded level 0: column fx holds texel fx − 1 (wrapped), row fy row
        // fy − 1 (clamped), so the footprint is the 2×2 block at fy·(w + 2) + fx.
        let stride = width as usize + 2;
        let base: [usize; W] = std::array::from_fn(|k| fy[k] as usize * stride + fx[k] as usize);
        let [a, b, c, d] = footprint(&self.padded, base, stride);
        std::array::from_fn(|ch| {
            std::array::from_fn(|k| {
                let top = a[ch][k] + (b[ch][k] - a[ch][k]) * tx[k];
                let bottom = c[ch][k] + (d[ch][k] - c[ch][k]) * tx[k];
                top + (bottom - top) * ty[k]
            })
        })
    }

    /// [`TextureImage::sample_lanes`] with [`Filter::Bilinear`] at 8 lanes in AVX2
    /// registers: [`wrap`], [`clamp_v`] and [`TextureImage::bilinear_level0`] by the same
    /// operations lane by lane, in the same order (no fused multiply-adds), so the same
    /// bits; the footprint's two texel pairs by two 8-byte loads per lane. With
    /// `bilinear` false, [`Filter::Nearest`] ([`TextureImage::nearest_level0_lanes`]).
    ///
    /// # Safety
    ///
    /// The CPU must support AVX2.
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2")]
    #[inline]
    unsafe fn level0_avx2(&self, bilinear: bool, u: [f32; 8], v: [f32; 8]) -> Texels<8> {
        // SAFETY: AVX2 is enabled here.
        unsafe {
            if bilinear {
                self.bilinear_level0_lanes(u, v)
            } else {
                self.nearest_level0_lanes(u, v)
            }
        }
    }

    /// The body of [`TextureImage::level0_avx2`]'s bilinear lookup, to be inlined into
    /// a caller with AVX2 (the packed fill, where the call was otherwise left out of line and
    /// its lanes passed through memory). No closures inside: a closure does not take
    /// its caller's instruction set, so each intrinsic in it would be a call.
    ///
    /// # Safety
    ///
    /// AVX2 enabled in the caller.
    #[cfg(target_arch = "x86_64")]
    #[inline(always)]
    pub(crate) unsafe fn bilinear_level0_lanes(&self, u: [f32; 8], v: [f32; 8]) -> Texels<8> {
        use std::arch::x86_64::*;
        let Level { width, height, .. } = self.levels[0];
        let (w, h) = (width as f32, height as f32);
        let stride = width as usize + 2;
        // SAFETY (whole block): AVX2 is enabled in the caller; loads and stores are of
        // 8-lane arrays, unaligned, and the texel loads are in range (below).
        unsafe {
            let (u, v) = avx2::wrap_clamp(u, v);
            let (fx, tx) = avx2::cell(u, w);
            let (fy, ty) = avx2::cell(v, h);
            // In range: fx ≤ w and fy ≤ h, so the last corner, base + stride + 1, is at
            // most (h + 1)(w + 2) + w + 1 < (w + 2)(h + 2), the padded length (below
            // 2³¹ for sides up to MAX_SIDE); the minimum makes it so whatever happened
            // before, without a branch.
            let last = (self.padded.len() - 1 - (stride + 1)) as i32;
            let base = _mm256_min_epi32(
                _mm256_add_epi32(_mm256_mullo_epi32(fy, _mm256_set1_epi32(stride as i32)), fx),
                _mm256_set1_epi32(last),
            );
            let src = self.padded.as_ptr();
            let mut at = [0i32; 8];
            _mm256_storeu_si256(at.as_mut_ptr().cast::<__m256i>(), base);
            let (ta, tb) = avx2::row(src, &at, 0);
            let (tc, td) = avx2::row(src, &at, stride);
            let (a, b, c, d) = (avx2::ch(ta), avx2::ch(tb), avx2::ch(tc), avx2::ch(td));
            let mut out = [[0.0f32; 8]; 3];
            for ch in 0..3 {
                let top = avx2::lerp(a[ch], b[ch], tx);
                let bottom = avx2::lerp(c[ch], d[ch], tx);
                _mm256_storeu_ps(out[ch].as_mut_ptr(), avx2::lerp(top, bottom, ty));
            }
            out
        }
    }

    /// [`TextureImage::sample_lanes`] with [`Filter::Nearest`] at 8 lanes in AVX2
    /// registers: the portable lookup's [`wrap`], [`clamp_v`] and cell (`⌊u·w⌋` clamped
    /// to `0..w`, the same for `v`) by the same operations lane by lane, so the same bits;
    /// one 4-byte load per lane. Inlined into a caller with AVX2 (the packed fill), as
    /// [`TextureImage::bilinear_level0_lanes`] is; called through
    /// [`TextureImage::level0_avx2`] otherwise.
    ///
    /// # Safety
    ///
    /// AVX2 enabled in the caller.
    #[cfg(target_arch = "x86_64")]
    #[inline(always)]
    pub(crate) unsafe fn nearest_level0_lanes(&self, u: [f32; 8], v: [f32; 8]) -> Texels<8> {
        use std::arch::x86_64::*;
        let Level {
            width,
            height,
            offset,
        } = self.levels[0];
        // SAFETY (whole block): AVX2 is enabled in the caller; the stores are of an
        // 8-lane array, and the texel loads are in range (below).
        unsafe {
            let (u, v) = avx2::wrap_clamp(u, v);
            let (i, j) = (avx2::nearest_cell(u, width), avx2::nearest_cell(v, height));
            // In range: i < w and j < h, so j·w + i < w·h, level 0's length (below 2³¹
            // for sides up to MAX_SIDE); the minimum makes it so without a branch.
            let at = _mm256_min_epi32(
                _mm256_add_epi32(_mm256_mullo_epi32(j, _mm256_set1_epi32(width as i32)), i),
                _mm256_set1_epi32((width * height - 1) as i32),
            );
            let mut k = [0i32; 8];
            _mm256_storeu_si256(k.as_mut_ptr().cast::<__m256i>(), at);
            let src = self.texels.as_ptr().add(offset as usize);
            let t = _mm256_setr_epi32(
                *src.add(k[0] as usize) as i32,
                *src.add(k[1] as usize) as i32,
                *src.add(k[2] as usize) as i32,
                *src.add(k[3] as usize) as i32,
                *src.add(k[4] as usize) as i32,
                *src.add(k[5] as usize) as i32,
                *src.add(k[6] as usize) as i32,
                *src.add(k[7] as usize) as i32,
            );
            let c = avx2::ch(t);
            let mut out = [[0.0f32; 8]; 3];
            for ch in 0..3 {
                _mm256_storeu_ps(out[ch].as_mut_ptr(), c[ch]);
            }
            out
        }
    }

    /// The [`WindowZmm`] of the padded level 0 around the bilinear footprints (or with
    /// `bilinear` false the nearest texels) of a triangle with texture coordinates `uv`
    /// at its corners (a [`WindowZmm::Planes`] window where 4×4 texels hold them, else a
    /// [`WindowZmm::Packed`] one): `None` when their cells are more than 6 apart
    /// (a minified texture) or the window would leave the level (a texture under 2
    /// texels a side, or under 6 for cells more than 2 apart).
    ///
    /// # Safety
    ///
    /// AVX2 and AVX-512 F enabled in the caller.
    #[cfg(target_arch = "x86_64")]
    #[inline(always)]
    pub(crate) unsafe fn window_zmm(&self, bilinear: bool, uv: [[f32; 2]; 3]) -> Option<WindowZmm> {
        use std::arch::x86_64::*;
        let Level { width, height, .. } = self.levels[0];
        let (w, h) = (width as f32, height as f32);
        // The cells in the padded level as `cells` (bilinear) and `nearest_cell` (the
        // texel, one column and row in) compute them, NaN and infinities wrapped or
        // clamped into range; a guess only, since each chunk checks its own lanes.
        // (Loops and functions, not closures and `map`: a closure does not take the
        // caller's instruction set, and these had been left out of line, `floor` a
        // call into libm: 12 % of a small-triangle frame's samples.)
        let (mut fx, mut fy) = ([0i32; 3], [0i32; 3]);
        for (k, [u, v]) in uv.into_iter().enumerate() {
            fx[k] = window_cell(bilinear, wrap(u), w);
            fy[k] = window_cell(bilinear, clamp_v(v), h);
        }
        let stride = width as i32 + 2;
        let src = self.padded.as_ptr();
        let small = WindowZmm::SMALL as i32;
        if let (Some(x0), Some(y0)) = (
            window_origin(fx, stride, small),
            window_origin(fy, height as i32 + 2, small),
        ) {
            // In range: x0 + 4 <= w + 2 and y0 + 4 <= h + 2, so every row's four texels
            // lie in the padded level.
            debug_assert!(((y0 + small - 1) * stride + x0 + small) as usize <= self.padded.len());
            // SAFETY: the caller's AVX-512 F; the loads are in range (above).
            unsafe {
                // (Plain loads, not a closure: a closure does not take the caller's
                // instruction set.)
                let mut row = [_mm_setzero_si128(); 4];
                for (q, row) in row.iter_mut().enumerate() {
                    *row = _mm_loadu_si128(src.add(((y0 + q as i32) * stride + x0) as usize).cast());
                }
                let t = _mm512_inserti32x4::<3>(
                    _mm512_inserti32x4::<2>(
                        _mm512_inserti32x4::<1>(_mm512_castsi128_si512(row[0]), row[1]),
                        row[2],
                    ),
                    row[3],
                );
                let planes = avx512::ch(t);
                // Each texel's right neighbour less it, `b − a` of the footprints whose
                // top-left texel it is (lanes 3, 7, 11 and 15, at a row's end, are
                // never one).
                let next = _mm512_setr_epi32(1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 13, 14, 15, 15);
                let mut right = [_mm512_setzero_ps(); 3];
                for (r, p) in right.iter_mut().zip(planes) {
                    *r = _mm512_sub_ps(_mm512_permutexvar_ps(next, p), p);
                }
                return Some(WindowZmm::Planes {
                    origin: [x0, y0],
                    size: [w, h],
                    planes,
                    right,
                });
            }
        }
        let side = WindowZmm::SIDE as i32;
        let (x0, y0) = (
            window_origin(fx, stride, side)?,
            window_origin(fy, height as i32 + 2, side)?,
        );
        // In range: x0 + 8 <= w + 2 and y0 + 8 <= h + 2, so every row's eight texels lie in
        // the padded level.
        debug_assert!(((y0 + side - 1) * stride + x0 + side) as usize <= self.padded.len());
        // SAFETY: the caller's AVX-512 F; the loads are in range (above).
        unsafe {
            let mut rows = [_mm512_setzero_si512(); 4];
            // (A loop, not `from_fn`: a closure does not take the caller's instruction set.)
            for (q, row) in rows.iter_mut().enumerate() {
                let at = ((y0 + 2 * q as i32) * stride + x0) as usize;
                *row = _mm512_inserti64x4::<1>(
                    _mm512_castsi256_si512(_mm256_loadu_si256(src.add(at).cast())),
                    _mm256_loadu_si256(src.add(at + stride as usize).cast()),
                );
            }
            Some(WindowZmm::Packed {
                origin: [x0, y0],
                rows,
            })
        }
    }

    /// The level-0 lookup of 16 lanes in AVX-512 registers: [`Filter::Bilinear`], or
    /// with `bilinear` false [`Filter::Nearest`], by the operations of
    /// [`TextureImage::bilinear_level0_lanes`] and [`TextureImage::nearest_level0_lanes`]
    /// lane by lane (the same bits). The texels come from `window` (made for the same
    /// filter) when every lane of `live` has its footprint in it (permutations of
    /// registers), otherwise by two gathers of eight 8-byte pairs per row of the
    /// bilinear footprint, or one gather of the nearest texels. Returns the channels
    /// `[r, g, b]` of the texels at `(u, v)`.
    ///
    /// # Safety
    ///
    /// AVX-512 F enabled in the caller; `window` made by this image's
    /// [`TextureImage::window_zmm`].
    #[cfg(target_arch = "x86_64")]
    #[inline(always)]
    pub(crate) unsafe fn level0_zmm(
        &self,
        bilinear: bool,
        window: Option<&WindowZmm>,
        live: u16,
        u: std::arch::x86_64::__m512,
        v: std::arch::x86_64::__m512,
    ) -> [std::arch::x86_64::__m512; 3] {
        use std::arch::x86_64::*;
        // SAFETY (whole block): AVX-512 F in the caller; the texel reads are in range
        // (below).
        unsafe {
            let (u, v) = avx512::wrap_clamp(u, v);
            if let Some(&WindowZmm::Planes {
                origin,
                size,
                ref planes,
                ref right,
            }) = window
            {
                if let Some(out) = WindowZmm::planes(bilinear, origin, size, [planes, right], live, u, v) {
                    return out;
                }
            }
            if bilinear {
                let Level { width, height, .. } = self.levels[0];
                let stride = width as usize + 2;
                let (fx, tx) = avx512::cell(u, width as f32);
                let (fy, ty) = avx512::cell(v, height as f32);
                // In range as in `bilinear_level0_lanes`: the last corner,
                // base + stride + 1, is inside the padded level.
                let last = (self.padded.len() - 1 - (stride + 1)) as i32;
                let base = _mm512_min_epi32(
                    _mm512_add_epi32(_mm512_mullo_epi32(fy, _mm512_set1_epi32(stride as i32)), fx),
                    _mm512_set1_epi32(last),
                );
                // (A `Planes` window was tried above.)
                let hit = match window {
                    Some(&WindowZmm::Packed { origin, rows }) if WindowZmm::holds(origin, fx, fy, live) => {
                        Some((origin, rows))
                    }
                    _ => None,
                };
                let (ta, tb, tc, td) = if let Some((origin, rows)) = hit {
                    // The footprint's corners at dy·8 + dx, + 1, + 8 and + 9.
                    let k = WindowZmm::index::<3>(origin, fx, fy);
                    let side = _mm512_set1_epi32(WindowZmm::SIDE as i32);
                    let right = _mm512_add_epi32(k, _mm512_set1_epi32(1));
                    (
                        WindowZmm::texels(&rows, k),
                        WindowZmm::texels(&rows, right),
                        WindowZmm::texels(&rows, _mm512_add_epi32(k, side)),
                        WindowZmm::texels(&rows, _mm512_add_epi32(right, side)),
                    )
                } else {
                    let src = self.padded.as_ptr();
                    let (ta, tb) = avx512::pairs(src, base);
                    let (tc, td) = avx512::pairs(src.add(stride), base);
                    (ta, tb, tc, td)
                };
                let (a, b, c, d) = (avx512::ch(ta), avx512::ch(tb), avx512::ch(tc), avx512::ch(td));
                let mut out = [_mm512_setzero_ps(); 3];
                for ch in 0..3 {
                    let top = avx512::lerp(a[ch], b[ch], tx);
                    let bottom = avx512::lerp(c[ch], d[ch], tx);
                    out[ch] = avx512::lerp(top, bottom, ty);
                }
                out
            } else {
                let Level {
                    width,
                    height,
                    offset,
                } = self.levels[0];
                let (i, j) = (
                    avx512::nearest_cell(u, width as f32),
                    avx512::nearest_cell(v, height as f32),
                );
                // Texel (i, j) is the padded level's (i + 1, j + 1).
                let one = _mm512_set1_epi32(1);
                let (pi, pj) = (_mm512_add_epi32(i, one), _mm512_add_epi32(j, one));
                if let Some(&WindowZmm::Packed { origin, rows }) = window {
                    if WindowZmm::holds(origin, pi, pj, live) {
                        return avx512::ch(WindowZmm::texels(&rows, WindowZmm::index::<3>(origin, pi, pj)));
                    }
                }
                // In range: j·w + i < w·h, level 0's length; the minimum makes it so
                // without a branch.
                let at = _mm512_min_epi32(
                    _mm512_add_epi32(_mm512_mullo_epi32(j, _mm512_set1_epi32(width as i32)), i),
                    _mm512_set1_epi32((width * height - 1) as i32),
                );
                let src = self.texels.as_ptr().add(offset as usize);
                avx512::ch(_mm512_i32gather_epi32::<4>(at, src.cast()))
            }
        }
    }

    /// Bilinear lookups, lane `k` in level `l[k]` (see the module docs): `x = u·w − ½`,
    /// texels `⌊x⌋` and `⌊x⌋ + 1` wrapped, weight `x − ⌊x⌋`; rows likewise, clamped.
    #[inline(always)]
    fn bilinear<const W: usize>(&self, l: [Level; W], u: [f32; W], v: [f32; W]) -> Texels<W> {
        let mut i0 = [0u32; W];
        let mut i1 = [0u32; W];
        let mut r0 = [0u32; W];
        let mut r1 = [0u32; W];
        let mut tx = [0f32; W];
        let mut ty = [0f32; W];
        for k in 0..W {
            let Level {
                width,
                height,
                offset,
            } = l[k];
            // x in [−½, w − ½): ⌊x + 1⌋ − 1 is −1 (wrapped to w − 1) up to w − 1.
            let x = u[k] * width as f32 + 0.5;
            let y = v[k] * height as f32 + 0.5;
            let (fx, fy) = (index(x, width), index(y, height));
            tx[k] = x - fx as f32;
            ty[k] = y - fy as f32;
            // fx in 0..=w: texel fx − 1 (wrapped) and fx (wrapped).
            i0[k] = if fx == 0 { width - 1 } else { fx - 1 };
            i1[k] = if fx >= width { 0 } else { fx };
            // fy in 0..=h: rows fy − 1 and fy, clamped.
            let j0 = if fy == 0 { 0 } else { fy - 1 };
            let j1 = if fy >= height { height - 1 } else { fy };
            r0[k] = offset + j0 * width;
            r1[k] = offset + j1 * width;
        }
        let a = self.fetch::<W>(std::array::from_fn(|k| r0[k] + i0[k]));
        let b = self.fetch::<W>(std::array::from_fn(|k| r0[k] + i1[k]));
        let c = self.fetch::<W>(std::array::from_fn(|k| r1[k] + i0[k]));
        let d = self.fetch::<W>(std::array::from_fn(|k| r1[k] + i1[k]));
        std::array::from_fn(|ch| {
            std::array::from_fn(|k| {
                let top = a[ch][k] + (b[ch][k] - a[ch][k]) * tx[k];
                let bottom = c[ch][k] + (d[ch][k] - c[ch][k]) * tx[k];
                top + (bottom - top) * ty[k]
            })
        })
    }
}

/// The texels of the padded level 0 around a magnified triangle's bilinear footprints
/// (or nearest texels), in AVX-512 registers, looked up by permutations instead of
/// gathers ([`TextureImage::window_zmm`]).
#[cfg(target_arch = "x86_64")]
#[derive(Debug, Clone, Copy)]
pub(crate) enum WindowZmm {
    /// Four rows of four texels (rows `origin[1]..+ 4`, columns `origin[0]..+ 4`),
    /// unpacked into one register per channel (texel `(dx, dy)` in lane `dy·4 + dx`):
    /// each corner's channel is one permutation.
    Planes {
        origin: [i32; 2],
        /// The level's width and height, `[w, h]` (kept here, in the caller's
        /// registers, so that a chunk does not load them again after each scatter).
        size: [f32; 2],
        planes: [std::arch::x86_64::__m512; 3],
        /// Per channel, each texel's right neighbour less it.
        right: [std::arch::x86_64::__m512; 3],
    },
    /// Eight rows of eight texels (rows `origin[1]..+ 8`, columns `origin[0]..+ 8`) in
    /// four registers, register `q` holding rows `2q` and `2q + 1`.
    Packed {
        origin: [i32; 2],
        rows: [std::arch::x86_64::__m512i; 4],
    },
}

#[cfg(target_arch = "x86_64")]
impl WindowZmm {
    /// The side in texels of a [`WindowZmm::Planes`] window.
    const SMALL: usize = 4;
    /// The side in texels of a [`WindowZmm::Packed`] window.
    const SIDE: usize = 8;

    /// Whether every lane of `live` with footprint cell `(fx, fy)` has its 2×2 block in
    /// the [`WindowZmm::Packed`] window at `origin`: `0 <= fx − x0 <= SIDE − 2`, the
    /// same for `y` (unsigned compares; a nearest texel, one cell, is held a fortiori).
    ///
    /// # Safety
    ///
    /// AVX-512 F enabled in the caller.
    #[inline(always)]
    unsafe fn holds(
        origin: [i32; 2],
        fx: std::arch::x86_64::__m512i,
        fy: std::arch::x86_64::__m512i,
        live: u16,
    ) -> bool {
        // SAFETY: the caller's AVX-512 F.
        unsafe { Self::held(origin, Self::SIDE, fx, fy, live) }
    }

    /// [`WindowZmm::holds`] for a window at `origin` of side `side` (`Planes` and
    /// `Packed`).
    ///
    /// # Safety
    ///
    /// AVX-512 F enabled in the caller.
    #[inline(always)]
    unsafe fn held(
        origin: [i32; 2],
        side: usize,
        fx: std::arch::x86_64::__m512i,
        fy: std::arch::x86_64::__m512i,
        live: u16,
    ) -> bool {
        use std::arch::x86_64::*;
        // SAFETY: the caller's AVX-512 F.
        unsafe {
            let slack = _mm512_set1_epi32(side as i32 - 2);
            let dx = _mm512_sub_epi32(fx, _mm512_set1_epi32(origin[0]));
            let dy = _mm512_sub_epi32(fy, _mm512_set1_epi32(origin[1]));
            (_mm512_mask_cmpgt_epu32_mask(live, dx, slack) | _mm512_mask_cmpgt_epu32_mask(live, dy, slack))
                == 0
        }
    }

    /// Each lane's top-left footprint texel in a window at `origin` whose rows are
    /// `2^SHIFT` texels long: `(fy − y0)·2^SHIFT + (fx − x0)`.
    ///
    /// # Safety
    ///
    /// AVX-512 F enabled in the caller.
    #[inline(always)]
    unsafe fn index<const SHIFT: u32>(
        origin: [i32; 2],
        fx: std::arch::x86_64::__m512i,
        fy: std::arch::x86_64::__m512i,
    ) -> std::arch::x86_64::__m512i {
        use std::arch::x86_64::*;
        // SAFETY: the caller's AVX-512 F.
        unsafe {
            let dx = _mm512_sub_epi32(fx, _mm512_set1_epi32(origin[0]));
            let dy = _mm512_sub_epi32(fy, _mm512_set1_epi32(origin[1]));
            _mm512_add_epi32(_mm512_slli_epi32::<SHIFT>(dy), dx)
        }
    }

    /// The lookup of [`TextureImage::level0_zmm`] (bilinear, or nearest with `bilinear`
    /// false) through a [`WindowZmm::Planes`] window at `origin` of a `size[0] ×
    /// size[1]` level (`planes`: its texels' channels and their differences to the
    /// right), for `u, v` already wrapped and clamped; `None` when a lane of
    /// `live` has its footprint outside the window.
    ///
    /// # Safety
    ///
    /// AVX-512 F enabled in the caller.
    #[inline(always)]
    unsafe fn planes(
        bilinear: bool,
        origin: [i32; 2],
        size: [f32; 2],
        planes: [&[std::arch::x86_64::__m512; 3]; 2],
        live: u16,
        u: std::arch::x86_64::__m512,
        v: std::arch::x86_64::__m512,
    ) -> Option<[std::arch::x86_64::__m512; 3]> {
        use std::arch::x86_64::*;
        // SAFETY: the caller's AVX-512 F.
        unsafe {
            let small = _mm512_set1_epi32(Self::SMALL as i32);
            if bilinear {
                let (fx, tx) = avx512::cell(u, size[0]);
                let (fy, ty) = avx512::cell(v, size[1]);
                if !Self::held(origin, Self::SMALL, fx, fy, live) {
                    return None;
                }
                // The footprint's top corners at dy·4 + dx, the bottom ones at + 4, each
                // channel's left texel and its difference to the right one a
                // permutation (`avx512::lerp`'s operations, its difference made once
                // per triangle).
                let [planes, right] = planes;
                let k = Self::index::<2>(origin, fx, fy);
                let below = _mm512_add_epi32(k, small);
                let mut out = [_mm512_setzero_ps(); 3];
                for ch in 0..3 {
                    let (p, d) = (planes[ch], right[ch]);
                    let top = _mm512_add_ps(
                        _mm512_permutexvar_ps(k, p),
                        _mm512_mul_ps(_mm512_permutexvar_ps(k, d), tx),
                    );
                    let bottom = _mm512_add_ps(
                        _mm512_permutexvar_ps(below, p),
                        _mm512_mul_ps(_mm512_permutexvar_ps(below, d), tx),
                    );
                    out[ch] = avx512::lerp(top, bottom, ty);
                }
                Some(out)
            } else {
                // Texel (i, j) is the padded level's (i + 1, j + 1).
                let one = _mm512_set1_epi32(1);
                let (i, j) = (avx512::nearest_cell(u, size[0]), avx512::nearest_cell(v, size[1]));
                let (pi, pj) = (_mm512_add_epi32(i, one), _mm512_add_epi32(j, one));
                if !Self::held(origin, Self::SMALL, pi, pj, live) {
                    return None;
                }
                let k = Self::index::<2>(origin, pi, pj);
                let [planes, _] = planes;
                Some([
                    _mm512_permutexvar_ps(k, planes[0]),
                    _mm512_permutexvar_ps(k, planes[1]),
                    _mm512_permutexvar_ps(k, planes[2]),
                ])
            }
        }
    }

    /// The texels at indices `k` of a [`WindowZmm::Packed`] window's `rows` (only their
    /// low 6 bits are read): two permutations of register pairs and a blend by bit 5.
    ///
    /// # Safety
    ///
    /// AVX-512 F enabled in the caller.
    #[inline(always)]
    unsafe fn texels(
        rows: &[std::arch::x86_64::__m512i; 4],
        k: std::arch::x86_64::__m512i,
    ) -> std::arch::x86_64::__m512i {
        use std::arch::x86_64::*;
        // SAFETY: the caller's AVX-512 F.
        unsafe {
            let lo = _mm512_permutex2var_epi32(rows[0], k, rows[1]);
            let hi = _mm512_permutex2var_epi32(rows[2], k, rows[3]);
            _mm512_mask_blend_epi32(_mm512_test_epi32_mask(k, _mm512_set1_epi32(32)), lo, hi)
        }
    }
}

/// The cell of texture coordinate `t` (wrapped or clamped) on an axis of `s` texels,
/// in the padded level 0: the bilinear footprint's first cell as `avx512::cell` computes
/// it, or the nearest texel (one column or row in) as `avx512::nearest_cell` does.
#[cfg(target_arch = "x86_64")]
#[inline(always)]
fn window_cell(bilinear: bool, t: f32, s: f32) -> i32 {
    if bilinear {
        (t * s + 0.5).clamp(0.0, s) as i32
    } else {
        (t * s).clamp(0.0, s - 1.0) as i32 + 1
    }
}

/// The first cell along an axis of a [`WindowZmm`] of side `side` holding cells `f`
/// (inside an axis of `size` cells; its slack, how far apart the footprints' first
/// cells may lie, is `side − 2`, so that their 2×2 blocks end inside it): the cells
/// centred in the slack, then moved inside the axis, where it must still hold them;
/// `None` when it cannot.
#[cfg(target_arch = "x86_64")]
#[inline(always)]
fn window_origin(f: [i32; 3], size: i32, side: i32) -> Option<i32> {
    let slack = side - 2;
    let (lo, hi) = (f[0].min(f[1]).min(f[2]), f[0].max(f[1]).max(f[2]));
    let o = (lo - (slack - (hi - lo)) / 2).min(size - side).max(0);
    (hi - lo <= slack && size >= side && lo >= o && hi <= o + slack).then_some(o)
}

/// Level 0 of a `w × h` image padded for bilinear lookups: `(w + 2) × (h + 2)` texels,
/// texel `(p, q)` the image's `((p − 1) mod w, clamp(q − 1, 0, h − 1))`. A lookup whose
/// cell is `(fx, fy)` (`x = u·w + ½`, `fx = ⌊x⌋` in `0..=w`, and `fy` in `0..=h` the same
/// way) reads texels `fx − 1` and `fx` wrapped of rows `fy − 1` and `fy` clamped, which
/// here are the four neighbours at `fy·(w + 2) + fx`: one index per pixel, two adjacent
/// texels per row (one 8-byte load).
fn pad_level0(t: &[u32], w: u32, h: u32) -> Vec<u32> {
    let (w, h) = (w as usize, h as usize);
    let mut out = Vec::with_capacity((w + 2) * (h + 2));
    for q in 0..h + 2 {
        let j = q.saturating_sub(1).min(h - 1);
        for p in 0..w + 2 {
            out.push(t[j * w + (p + w - 1) % w]);
        }
    }
    out
}

/// The cells and weights of [`TextureImage::bilinear_level0`]: `x = u·w + ½`,
/// `fx = ⌊clamp(x, 0, w)⌋`, `tx = x − fx` (and `y`, `fy`, `ty` from `v`, `h`).
///
/// Design: on x86_64 in SSE2 registers, because Rust's saturating `as i32` (NaN to 0,
/// out of range to the bounds) compiles to a compare and selects per lane, which the
/// clamp has already made unnecessary; `cvttps2dq` is that conversion for values in
/// range. The portable version is the same numbers.
#[inline(always)]
fn cells<const W: usize>(
    u: [f32; W],
    v: [f32; W],
    w: f32,
    h: f32,
) -> ([i32; W], [i32; W], [f32; W], [f32; W]) {
    let (mut fx, mut fy) = ([0i32; W], [0i32; W]);
    let (mut tx, mut ty) = ([0f32; W], [0f32; W]);
    #[cfg(target_arch = "x86_64")]
    if W.is_multiple_of(4) {
        use std::arch::x86_64::*;
        // SAFETY: SSE2 is part of the x86_64 baseline; the loads and stores read and
        // write 4 lanes at `k..k + 4`, inside arrays of `W` (a multiple of 4) lanes, and
        // need no alignment.
        unsafe {
            let one = |t: &[f32; W], s: f32, f: &mut [i32; W], d: &mut [f32; W], k: usize| {
                let x = _mm_add_ps(
                    _mm_mul_ps(_mm_loadu_ps(t.as_ptr().add(k)), _mm_set1_ps(s)),
                    _mm_set1_ps(0.5),
                );
                // max then min: `clamp`'s `v > lo`, `v < hi` selects.
                let c = _mm_min_ps(_mm_max_ps(x, _mm_setzero_ps()), _mm_set1_ps(s));
                let i = _mm_cvttps_epi32(c);
                _mm_storeu_si128(f.as_mut_ptr().add(k).cast::<__m128i>(), i);
                _mm_storeu_ps(d.as_mut_ptr().add(k), _mm_sub_ps(x, _mm_cvtepi32_ps(i)));
            };
            for k in (0..W).step_by(4) {
                one(&u, w, &mut fx, &mut tx, k);
                one(&v, h, &mut fy, &mut ty, k);
            }
        }
        return (fx, fy, tx, ty);
    }
    use crate::raster::span::clamp;
    for k in 0..W {
        let x = u[k] * w + 0.5;
        let y = v[k] * h + 0.5;
        fx[k] = clamp(x, 0.0, w) as i32;
        fy[k] = clamp(y, 0.0, h) as i32;
        tx[k] = x - fx[k] as f32;
        ty[k] = y - fy[k] as f32;
    }
    (fx, fy, tx, ty)
}

/// The four texels of each lane's bilinear footprint in the padded level 0 `padded`:
/// `[base, base + 1, base + stride, base + stride + 1]`, unpacked (one checked load per
/// lane and corner).
#[inline(always)]
fn footprint<const W: usize>(padded: &[u32], base: [usize; W], stride: usize) -> [Texels<W>; 4] {
    let one = |off: usize| unpack_lanes(std::array::from_fn(|k| padded[base[k] + off]));
    [one(0), one(1), one(stride), one(stride + 1)]
}

/// Packed texels as linear channels, lane by lane.
#[inline(always)]
fn unpack_lanes<const W: usize>(t: [u32; W]) -> Texels<W> {
    const K: f32 = 1.0 / 255.0;
    [
        t.map(|t| ((t >> 16) & 0xff) as f32 * K),
        t.map(|t| ((t >> 8) & 0xff) as f32 * K),
        t.map(|t| (t & 0xff) as f32 * K),
    ]
}

fn check_size(width: u32, height: u32, name: &str) -> Result<(), TextureError> {
    let name = name.to_owned();
    if width == 0 || height == 0 {
        return Err(TextureError::Empty { name, width, height });
    }
    if width > MAX_SIDE || height > MAX_SIDE {
        return Err(TextureError::TooLarge { name, width, height });
    }
    Ok(())
}

/// The texture component: an entity with one (and a mesh with texture coordinates,
/// [`crate::Mesh::uvs`]) takes its surface colour from the image, `C_s = color ⊙ texel`
/// with the [`Material`](crate::Material)'s `color` (MTL's `Kd`). Cloning shares the
/// image. Entities without one pay nothing for textures.
///
/// The shading modes with a texture (the fill of `fill_textured`):
/// - **flat**: the face's lighting split as `C = C_s ⊙ M + S` (`M` the ambient and diffuse
///   factor, `S` the additive specular), each once per face, the texel per pixel;
/// - **Gouraud**: `M` and `S` per vertex, interpolated (perspective-correct), the texel
///   per pixel modulates `M` and `S` is added;
/// - **Phong**: the whole model per pixel with the texel as `C_s`.
///
/// An entity whose mesh has no texture coordinates ([`crate::Mesh::uvs`] is `None`: the
/// plain [`crate::Mesh::uv_sphere`], an OBJ without `vt`) is drawn untextured, in its
/// material's colour, whatever its texture; [`crate::Mesh::uv_sphere_textured`] and
/// [`crate::Mesh::with_uvs`] give meshes that have them.
#[derive(Debug, Clone)]
pub struct Texture {
    /// The decoded image and its mip levels.
    pub image: Arc<TextureImage>,
    /// How it is sampled.
    pub filter: Filter,
}

impl Texture {
    /// A texture component of `image` sampled with `filter`.
    pub fn new(image: TextureImage, filter: Filter) -> Texture {
        Texture {
            image: Arc::new(image),
            filter,
        }
    }

    /// The same image with another filter.
    pub fn with_filter(&self, filter: Filter) -> Texture {
        Texture {
            image: self.image.clone(),
            filter,
        }
    }
}

/// A checkerboard of `cx × cy` cells over a `w × h` image, alternating `a` and `b`,
/// cell `(0, 0)` `a`: the seam and swimming test image.
pub fn checkerboard(
    w: u32,
    h: u32,
    [cx, cy]: [u32; 2],
    a: [f32; 3],
    b: [f32; 3],
) -> Result<TextureImage, TextureError> {
    TextureImage::from_fn(w, h, "checkerboard", |i, j| {
        // In u64: `i · cx` passes u32 for large cell counts (`cx = u32::MAX`).
        let cell = |i: u32, c: u32, side: u32| u64::from(i) * u64::from(c.max(1)) / u64::from(side);
        let (ci, cj) = (cell(i, cx, w), cell(j, cy, h));
        if (ci + cj) % 2 == 0 {
            a
        } else {
            b
        }
    })
}

/// A smooth test texture (the accuracy tests' and the demo's): low-frequency waves of
/// colour, periodic in `u` so it has no seam, `w × h` texels.
pub fn smooth(w: u32, h: u32) -> Result<TextureImage, TextureError> {
    use std::f32::consts::TAU;
    TextureImage::from_fn(w, h, "smooth", |i, j| {
        let u = (i as f32 + 0.5) / w as f32;
        let v = (j as f32 + 0.5) / h as f32;
        let r = 0.6 + 0.35 * (TAU * 2.0 * u).sin() * (std::f32::consts::PI * v).sin();
        let g = 0.6 + 0.35 * (TAU * (u + v)).cos();
        let b = 0.5 + 0.4 * (TAU * 3.0 * v).sin();
        [r, g, b]
    })
}

/// The pieces of [`TextureImage::bilinear_level0_lanes`], each inlined into its caller
/// (whose instruction set must include AVX2).
#[cfg(target_arch = "x86_64")]
mod avx2 {
    use std::arch::x86_64::*;

    /// [`super::wrap`] of `u` and [`super::clamp_v`] of `v`, lane by lane, the same bits.
    ///
    /// # Safety
    ///
    /// AVX2 enabled in the caller.
    #[inline(always)]
    pub(super) unsafe fn wrap_clamp(u: [f32; 8], v: [f32; 8]) -> (__m256, __m256) {
        // SAFETY: the caller's AVX2; the loads read 8-lane arrays.
        unsafe {
            let zero = _mm256_setzero_ps();
            let one = _mm256_set1_ps(1.0);
            // wrap: t = u − ⌊u⌋, then 0 unless 0 < t < 1 (NaN fails both).
            let u = _mm256_loadu_ps(u.as_ptr());
            let t = _mm256_sub_ps(u, _mm256_floor_ps(u));
            let t = _mm256_and_ps(t, _mm256_cmp_ps::<_CMP_GT_OQ>(t, zero));
            let u = _mm256_and_ps(t, _mm256_cmp_ps::<_CMP_LT_OQ>(t, one));
            // clamp_v: v < 1 ? v : 1, then 0 unless v > 0 (NaN fails).
            let v = _mm256_loadu_ps(v.as_ptr());
            let gt = _mm256_cmp_ps::<_CMP_GT_OQ>(v, zero);
            let v = _mm256_and_ps(_mm256_blendv_ps(one, v, _mm256_cmp_ps::<_CMP_LT_OQ>(v, one)), gt);
            (u, v)
        }
    }

    /// The nearest lookup's cell of coordinates `t` (wrapped or clamped) on a side of
    /// `side` texels, as `index` takes it: `t·side` clamped to `[0, side − 1]` (the
    /// maximum first, so NaN gives 0), then truncated.
    ///
    /// # Safety
    ///
    /// AVX2 enabled in the caller.
    #[inline(always)]
    pub(super) unsafe fn nearest_cell(t: __m256, side: u32) -> __m256i {
        // SAFETY: the caller's AVX2.
        unsafe {
            let x = _mm256_mul_ps(t, _mm256_set1_ps(side as f32));
            let c = _mm256_min_ps(
                _mm256_max_ps(x, _mm256_setzero_ps()),
                _mm256_set1_ps((side - 1) as f32),
            );
            _mm256_cvttps_epi32(c)
        }
    }

    /// The cell and weight of coordinates `t` on a side of `s` texels: `x = t·s + ½`,
    /// the cell `⌊x⌋` clamped to `0..=s` (by a truncation of the clamped value), the
    /// weight `x − cell`.
    ///
    /// # Safety
    ///
    /// AVX2 enabled in the caller.
    #[inline(always)]
    pub(super) unsafe fn cell(t: __m256, s: f32) -> (__m256i, __m256) {
        // SAFETY: the caller's AVX2.
        unsafe {
            let x = _mm256_add_ps(_mm256_mul_ps(t, _mm256_set1_ps(s)), _mm256_set1_ps(0.5));
            let c = _mm256_min_ps(_mm256_max_ps(x, _mm256_setzero_ps()), _mm256_set1_ps(s));
            let i = _mm256_cvttps_epi32(c);
            (i, _mm256_sub_ps(x, _mm256_cvtepi32_ps(i)))
        }
    }

    /// The three channels of packed texels `0x00RRGGBB` (the top byte 0, as every level
    /// stores them), each in `[0, 1]`.
    ///
    /// # Safety
    ///
    /// AVX2 enabled in the caller.
    #[inline(always)]
    pub(super) unsafe fn ch(t: __m256i) -> [__m256; 3] {
        // SAFETY: the caller's AVX2.
        unsafe {
            let k = _mm256_set1_ps(1.0 / 255.0);
            let mask = _mm256_set1_epi32(0xff);
            [
                // Red: the top byte of a texel is 0, so the shift alone isolates it.
                _mm256_mul_ps(_mm256_cvtepi32_ps(_mm256_srli_epi32::<16>(t)), k),
                _mm256_mul_ps(
                    _mm256_cvtepi32_ps(_mm256_and_si256(_mm256_srli_epi32::<8>(t), mask)),
                    k,
                ),
                _mm256_mul_ps(_mm256_cvtepi32_ps(_mm256_and_si256(t, mask)), k),
            ]
        }
    }

    /// The pair of texels at `src[i + off]`, `src[i + off + 1]` in the low half.
    ///
    /// # Safety
    ///
    /// AVX2 enabled in the caller; both texels inside the padded level.
    #[inline(always)]
    unsafe fn pair(src: *const u32, i: i32, off: usize) -> __m128i {
        // SAFETY: the caller's AVX2 and range.
        unsafe { _mm_loadl_epi64(src.add(i as usize + off).cast::<__m128i>()) }
    }

    /// The left and right texels of the footprints' row at `off` past `at` (lane by
    /// lane): lanes [0, 1 | 4, 5] and [2, 3 | 6, 7] of the pairs, so that one shuffle
    /// of the two splits them in order.
    ///
    /// # Safety
    ///
    /// AVX2 enabled in the caller; `at[k] + off + 1` inside the padded level.
    #[inline(always)]
    pub(super) unsafe fn row(src: *const u32, at: &[i32; 8], off: usize) -> (__m256i, __m256i) {
        // SAFETY: the caller's AVX2 and range.
        unsafe {
            let lo0 = _mm_unpacklo_epi64(pair(src, at[0], off), pair(src, at[1], off));
            let lo4 = _mm_unpacklo_epi64(pair(src, at[4], off), pair(src, at[5], off));
            let lo2 = _mm_unpacklo_epi64(pair(src, at[2], off), pair(src, at[3], off));
            let lo6 = _mm_unpacklo_epi64(pair(src, at[6], off), pair(src, at[7], off));
            let x = _mm256_castsi256_ps(_mm256_setr_m128i(lo0, lo4));
            let y = _mm256_castsi256_ps(_mm256_setr_m128i(lo2, lo6));
            (
                _mm256_castps_si256(_mm256_shuffle_ps::<0b10_00_10_00>(x, y)),
                _mm256_castps_si256(_mm256_shuffle_ps::<0b11_01_11_01>(x, y)),
            )
        }
    }

    /// `p + (q − p)·t`.
    ///
    /// # Safety
    ///
    /// AVX2 enabled in the caller.
    #[inline(always)]
    pub(super) unsafe fn lerp(p: __m256, q: __m256, t: __m256) -> __m256 {
        // SAFETY: the caller's AVX2.
        unsafe { _mm256_add_ps(p, _mm256_mul_ps(_mm256_sub_ps(q, p), t)) }
    }
}

/// The pieces of [`TextureImage::level0_zmm`]: [`avx2`]'s at 16 lanes, each
/// inlined into its caller (whose instruction set must include AVX-512 F).
#[cfg(target_arch = "x86_64")]
mod avx512 {
    use std::arch::x86_64::*;

    /// [`super::wrap`] of `u` and [`super::clamp_v`] of `v`, lane by lane, the same bits.
    ///
    /// # Safety
    ///
    /// AVX-512 F enabled in the caller.
    #[inline(always)]
    pub(super) unsafe fn wrap_clamp(u: __m512, v: __m512) -> (__m512, __m512) {
        // SAFETY: the caller's AVX-512 F.
        unsafe {
            let zero = _mm512_setzero_ps();
            let one = _mm512_set1_ps(1.0);
            // wrap: t = u − ⌊u⌋, then 0 unless 0 < t < 1 (NaN fails both).
            let t = _mm512_sub_ps(
                u,
                _mm512_roundscale_ps::<{ _MM_FROUND_TO_NEG_INF | _MM_FROUND_NO_EXC }>(u),
            );
            let inside = _mm512_cmp_ps_mask::<_CMP_GT_OQ>(t, zero) & _mm512_cmp_ps_mask::<_CMP_LT_OQ>(t, one);
            let u = _mm512_maskz_mov_ps(inside, t);
            // clamp_v: v < 1 ? v : 1, then 0 unless v > 0 (NaN fails).
            let below = _mm512_mask_blend_ps(_mm512_cmp_ps_mask::<_CMP_LT_OQ>(v, one), one, v);
            let v = _mm512_maskz_mov_ps(_mm512_cmp_ps_mask::<_CMP_GT_OQ>(v, zero), below);
            (u, v)
        }
    }

    /// [`super::avx2::nearest_cell`] at 16 lanes (`side` texels, as `f32`), for `t`
    /// already wrapped or clamped ([`wrap_clamp`]), so at least 0: its clamp below 0
    /// changes nothing and is left out (the one to `side − 1` is kept: `u·w` rounds to
    /// `w` for the largest `u` below 1, and `v` may be 1).
    ///
    /// # Safety
    ///
    /// AVX-512 F enabled in the caller.
    #[inline(always)]
    pub(super) unsafe fn nearest_cell(t: __m512, side: f32) -> __m512i {
        // SAFETY: the caller's AVX-512 F.
        unsafe {
            let x = _mm512_mul_ps(t, _mm512_set1_ps(side));
            _mm512_cvttps_epi32(_mm512_min_ps(x, _mm512_set1_ps(side - 1.0)))
        }
    }

    /// [`super::avx2::cell`] at 16 lanes, for `t` already wrapped or clamped
    /// ([`wrap_clamp`]: `0 <= u < 1`, `0 <= v <= 1`), where its clamp of `x = t·s + ½`
    /// to `[0, s]` changes nothing and is left out: `x` lies in `[½, s + ½]`, where
    /// `⌊x⌋ = ⌊min(x, s)⌋`, and the weight is `x − ⌊x⌋` either way.
    ///
    /// # Safety
    ///
    /// AVX-512 F enabled in the caller.
    #[inline(always)]
    pub(super) unsafe fn cell(t: __m512, s: f32) -> (__m512i, __m512) {
        // SAFETY: the caller's AVX-512 F.
        unsafe {
            let x = _mm512_add_ps(_mm512_mul_ps(t, _mm512_set1_ps(s)), _mm512_set1_ps(0.5));
            let i = _mm512_cvttps_epi32(x);
            (i, _mm512_sub_ps(x, _mm512_cvtepi32_ps(i)))
        }
    }

    /// [`super::avx2::ch`] at 16 lanes.
    ///
    /// # Safety
    ///
    /// AVX-512 F enabled in the caller.
    #[inline(always)]
    pub(super) unsafe fn ch(t: __m512i) -> [__m512; 3] {
        // SAFETY: the caller's AVX-512 F.
        unsafe {
            let k = _mm512_set1_ps(1.0 / 255.0);
            let mask = _mm512_set1_epi32(0xff);
            [
                // Red: the top byte of a texel is 0, so the shift alone isolates it.
                _mm512_mul_ps(_mm512_cvtepi32_ps(_mm512_srli_epi32::<16>(t)), k),
                _mm512_mul_ps(
                    _mm512_cvtepi32_ps(_mm512_and_si512(_mm512_srli_epi32::<8>(t), mask)),
                    k,
                ),
                _mm512_mul_ps(_mm512_cvtepi32_ps(_mm512_and_si512(t, mask)), k),
            ]
        }
    }

    /// The left and right texels `src[at[k]]`, `src[at[k] + 1]` of every lane, by two
    /// gathers of eight 8-byte pairs and two permutations that split them in order.
    ///
    /// # Safety
    ///
    /// AVX-512 F enabled in the caller; `src + at[k] + 1` inside the padded level.
    #[inline(always)]
    pub(super) unsafe fn pairs(src: *const u32, at: __m512i) -> (__m512i, __m512i) {
        // SAFETY: the caller's AVX-512 F and range.
        unsafe {
            let lo = _mm512_i32gather_epi64::<4>(_mm512_castsi512_si256(at), src.cast());
            let hi = _mm512_i32gather_epi64::<4>(_mm512_extracti64x4_epi64::<1>(at), src.cast());
            let even = _mm512_setr_epi32(0, 2, 4, 6, 8, 10, 12, 14, 16, 18, 20, 22, 24, 26, 28, 30);
            let odd = _mm512_setr_epi32(1, 3, 5, 7, 9, 11, 13, 15, 17, 19, 21, 23, 25, 27, 29, 31);
            (
                _mm512_permutex2var_epi32(lo, even, hi),
                _mm512_permutex2var_epi32(lo, odd, hi),
            )
        }
    }

    /// `p + (q − p)·t`.
    ///
    /// # Safety
    ///
    /// AVX-512 F enabled in the caller.
    #[inline(always)]
    pub(super) unsafe fn lerp(p: __m512, q: __m512, t: __m512) -> __m512 {
        // SAFETY: the caller's AVX-512 F.
        unsafe { _mm512_add_ps(p, _mm512_mul_ps(_mm512_sub_ps(q, p), t)) }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn close(a: Vec3, b: [f32; 3]) -> bool {
        (a - Vec3::from(b)).abs().max_element() < 1e-6
    }

    /// A texture coordinate for the lookup's properties: mostly in `[−1, 2)`, often on
    /// a texel centre or cell edge of a power-of-two texture (`k/512`), sometimes far
    /// outside, NaN, infinite or any bit pattern at all.
    fn coordinate() -> impl proptest::strategy::Strategy<Value = f32> {
        use crate::raster::test_floats::float_in;
        use proptest::prelude::*;
        prop_oneof![
            4 => float_in(-1.0, 2.0),
            2 => (0u32..=1024).prop_map(|k| k as f32 / 512.0),
            1 => prop::sample::select(vec![-0.0, -1e-9, 1.0 + 1e-7, 7.25, -3.75, 1e20, -1e20, f32::NAN,
                f32::INFINITY, f32::NEG_INFINITY]),
            1 => any::<f32>(),
        ]
    }

    proptest::proptest! {
        /// The AVX2 nearest and bilinear lookups are the portable ones, bit for bit, at 8
        /// lanes (called, and through `sample_lanes_on`) and at 4, on textures from 1×1
        /// to 256×128 (odd sides too, whose cells end off the powers of two).
        #[test]
        fn the_avx2_lookups_are_the_portable_ones(
            filter in proptest::sample::select(vec![Filter::Nearest, Filter::Bilinear]),
            (w, h) in proptest::sample::select(vec![(1u32, 1u32), (2, 1), (3, 2), (7, 5), (256, 128)]),
            u in proptest::array::uniform8(coordinate()),
            v in proptest::array::uniform8(coordinate()),
        ) {
            if crate::raster::masked::available() {
                let t = TextureImage::from_fn(w, h, "pattern", |i, j| {
                    [(i * 37 + j * 11) % 256, (i * 5 + j * 71) % 256, (i ^ j) * 3 % 256].map(|c| c as f32 / 255.0)
                })
                .unwrap();
                let bits = |t: Texels<8>| t.map(|c| c.map(f32::to_bits));
                let want = t.sample_lanes_on(false, filter, u, v, [0.0; 8]);
                if filter == Filter::Bilinear {
                    // The portable lookup is the padded level 0's.
                    proptest::prop_assert_eq!(bits(want), bits(t.bilinear_level0(u.map(wrap), v.map(clamp_v))));
                }
                // SAFETY: AVX2 is available (checked above).
                let got = unsafe { t.level0_avx2(filter == Filter::Bilinear, u, v) };
                proptest::prop_assert_eq!(bits(got), bits(want));
                proptest::prop_assert_eq!(bits(t.sample_lanes_on(true, filter, u, v, [0.0; 8])), bits(want));
                let (u4, v4) = ([u[0], u[1], u[2], u[3]], [v[0], v[1], v[2], v[3]]);
                let four = t.sample_lanes(filter, u4, v4, [0.0; 4]);
                let want4: Texels<4> = std::array::from_fn(|c| std::array::from_fn(|k| want[c][k]));
                proptest::prop_assert_eq!(four.map(|c| c.map(f32::to_bits)), want4.map(|c| c.map(f32::to_bits)));
            }
        }
    }

    /// The 16-lane lookup (bilinear or nearest) of `(u, v)` for the lanes of `live`,
    /// through the window of the triangle `tri` (where it has one) or by gathers, as
    /// bits; and which window was made (`"planes"`, `"packed"` or `"none"`).
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2,avx512f,avx512vl")]
    fn zmm_lookup(
        t: &TextureImage,
        bilinear: bool,
        tri: Option<[[f32; 2]; 3]>,
        u: [f32; 16],
        v: [f32; 16],
        live: u16,
    ) -> ([[u32; 16]; 3], &'static str) {
        use std::arch::x86_64::*;
        // SAFETY: the callers check AVX2, AVX-512 F and VL; the window is this image's.
        unsafe {
            let window = tri.and_then(|uv| t.window_zmm(bilinear, uv));
            let c = t.level0_zmm(
                bilinear,
                window.as_ref(),
                live,
                _mm512_loadu_ps(u.as_ptr()),
                _mm512_loadu_ps(v.as_ptr()),
            );
            let mut out = [[0u32; 16]; 3];
            for (o, c) in out.iter_mut().zip(c) {
                _mm512_storeu_ps(o.as_mut_ptr().cast(), c);
            }
            let kind = match window {
                Some(WindowZmm::Planes { .. }) => "planes",
                Some(WindowZmm::Packed { .. }) => "packed",
                None => "none",
            };
            (out, kind)
        }
    }

    #[cfg(target_arch = "x86_64")]
    fn zmm_available() -> bool {
        crate::raster::masked::available() && crate::raster::masked::avx512()
    }

    #[cfg(target_arch = "x86_64")]
    proptest::proptest! {
        /// The 16-lane lookups (bilinear and nearest) through a triangle's window of
        /// texels give the portable lookups' bits on every live lane, whether the lanes
        /// fall in the window (points of the triangle, a little outside it, or anywhere
        /// at all: those chunks go to the gathers) and whatever the texture's size.
        #[test]
        fn window_lookups_are_the_portable_ones(
            filter in proptest::sample::select(vec![Filter::Nearest, Filter::Bilinear]),
            (w, h) in proptest::sample::select(vec![(1u32, 1u32), (3, 2), (7, 5), (8, 6), (9, 9), (256, 128)]),
            corner in (coordinate(), coordinate()),
            spread in proptest::sample::select(vec![0.0f32, 0.5, 2.0, 6.0, 40.0]),
            offsets in proptest::array::uniform6(-1.0f32..1.0),
            mix in proptest::array::uniform32(0.0f32..1.0),
            stray in proptest::array::uniform16(proptest::option::weighted(0.05, (coordinate(), coordinate()))),
            live in proptest::num::u16::ANY,
        ) {
            if zmm_available() {
                let t = TextureImage::from_fn(w, h, "pattern", |i, j| {
                    [(i * 37 + j * 11) % 256, (i * 5 + j * 71) % 256, (i ^ j) * 3 % 256].map(|c| c as f32 / 255.0)
                })
                .unwrap();
                // A triangle `spread` texels across at `corner`, and points of it.
                let (du, dv) = (spread / w as f32, spread / h as f32);
                let tri: [[f32; 2]; 3] = std::array::from_fn(|k| {
                    [corner.0 + offsets[2 * k] * du, corner.1 + offsets[2 * k + 1] * dv]
                });
                let point = |k: usize| {
                    let (a, b) = (mix[2 * k], mix[2 * k + 1] * (1.0 - mix[2 * k]));
                    let at = |c: usize| tri[0][c] + (tri[1][c] - tri[0][c]) * a + (tri[2][c] - tri[0][c]) * b;
                    stray[k].unwrap_or((at(0), at(1)))
                };
                let (u, v): (Vec<f32>, Vec<f32>) = (0..16).map(point).unzip();
                let (u, v): ([f32; 16], [f32; 16]) = (u.try_into().unwrap(), v.try_into().unwrap());
                // The portable lookups, 8 lanes at a time.
                let half = |h: usize| {
                    let (u, v) = (std::array::from_fn(|k| u[8 * h + k]), std::array::from_fn(|k| v[8 * h + k]));
                    t.sample_lanes_on::<8>(false, filter, u, v, [0.0; 8])
                };
                let (lo, hi) = (half(0), half(1));
                let want: [[u32; 16]; 3] =
                    std::array::from_fn(|c| std::array::from_fn(|k| if k < 8 { lo[c][k] } else { hi[c][k - 8] }.to_bits()));
                for tri in [Some(tri), None] {
                    // SAFETY: checked above.
                    let (got, _) = unsafe { zmm_lookup(&t, filter == Filter::Bilinear, tri, u, v, live) };
                    for k in (0..16).filter(|k| live >> k & 1 == 1) {
                        for c in 0..3 {
                            proptest::prop_assert_eq!(got[c][k], want[c][k], "lane {} channel {}", k, c);
                        }
                    }
                }
            }
        }
    }

    /// A magnified triangle gets a window: its corners two texels apart the 4×4 planes,
    /// five apart the 8×8 packed texels; one spread over a tenth of the texture, one
    /// across the seam, or one on a texture too small for a window, gets none.
    #[cfg(target_arch = "x86_64")]
    #[test]
    fn magnified_triangles_get_a_window_and_minified_ones_do_not() {
        if !zmm_available() {
            return;
        }
        let t =
            TextureImage::from_fn(256, 128, "t", |i, j| [i as f32 / 255.0, j as f32 / 127.0, 0.5]).unwrap();
        let small = TextureImage::from_fn(4, 4, "s", |i, j| [i as f32 / 3.0, j as f32 / 3.0, 0.5]).unwrap();
        let one = TextureImage::from_fn(1, 1, "one", |_, _| [0.5; 3]).unwrap();
        let tri = |s: f32| [[0.3, 0.6], [0.3 + s / 256.0, 0.6], [0.3, 0.6 + s / 128.0]];
        let (u, v) = ([0.3 + 0.5 / 256.0; 16], [0.6 + 0.5 / 128.0; 16]);
        // SAFETY: checked above.
        for bilinear in [true, false] {
            // SAFETY: checked above.
            unsafe {
                assert_eq!(zmm_lookup(&t, bilinear, Some(tri(2.0)), u, v, 0xFFFF).1, "planes");
                assert_eq!(zmm_lookup(&t, bilinear, Some(tri(5.0)), u, v, 0xFFFF).1, "packed");
                // Across the seam, u = 1 wraps to 0: the cells are a texture apart.
                let seam = [[0.999, 0.0], [1.0, 0.0], [0.999, 0.01]];
                assert_eq!(zmm_lookup(&t, bilinear, Some(seam), u, v, 0xFFFF).1, "none");
                assert_eq!(zmm_lookup(&t, bilinear, Some(tri(25.6)), u, v, 0xFFFF).1, "none");
                // A 4×4 texture, padded to 6×6, holds the 4×4 planes, not the 8×8 texels.
                let mid = Some([[0.5, 0.5]; 3]);
                assert_eq!(zmm_lookup(&small, bilinear, mid, u, v, 0xFFFF).1, "planes");
                assert_eq!(
                    zmm_lookup(
                        &small,
                        bilinear,
                        Some([[0.0, 0.0], [0.9, 0.0], [0.0, 0.9]]),
                        u,
                        v,
                        0xFFFF
                    )
                    .1,
                    "none"
                );
                assert_eq!(zmm_lookup(&one, bilinear, mid, u, v, 0xFFFF).1, "none");
            }
        }
    }

    #[test]
    fn wrapping_and_clamping_are_defined_everywhere() {
        for (u, want) in [
            (0.25, 0.25),
            (1.25, 0.25),
            (-0.75, 0.25),
            (1e9, 0.0),
            (-1e-12, 0.0),
            (f32::NAN, 0.0),
            (f32::INFINITY, 0.0),
            (f32::NEG_INFINITY, 0.0),
        ] {
            let w = wrap(u);
            assert!((0.0..1.0).contains(&w), "{u} → {w}");
            assert!((w - want).abs() < 1e-6, "{u} → {w}");
        }
        assert_eq!(clamp_v(-3.0), 0.0);
        assert_eq!(clamp_v(7.0), 1.0);
        assert_eq!(clamp_v(f32::NAN), 0.0);
        assert_eq!(clamp_v(0.5), 0.5);
    }

    #[test]
    fn texel_centres_sample_their_texel_with_every_filter() {
        let t = TextureImage::from_fn(5, 3, "t", |i, j| [i as f32 / 4.0, j as f32 / 2.0, 0.5]).unwrap();
        for j in 0..3 {
            for i in 0..5 {
                let (u, v) = ((i as f32 + 0.5) / 5.0, (j as f32 + 0.5) / 3.0);
                let want = t.texel(0, i, j).unwrap();
                for f in Filter::ALL {
                    assert!(close(t.sample(f, u, v, 1.0), want), "{f} ({i}, {j})");
                }
            }
        }
    }

    #[test]
    fn bilinear_blends_wraps_in_u_and_clamps_in_v() {
        // 4×2: texel (i, j) has red i·85/255 and green 255·j.
        let t = TextureImage::from_fn(4, 2, "t", |i, j| [i as f32 * 85.0 / 255.0, j as f32, 0.0]).unwrap();
        // Half way between texels 0 and 1 of row 0.
        let c = t.sample(Filter::Bilinear, 0.25, 0.25, 0.0);
        assert!(close(c, [42.5 / 255.0, 0.0, 0.0]), "{c}");
        // u = 0: half way between the last texel (255) and the first (0), wrapped.
        let c = t.sample(Filter::Bilinear, 0.0, 0.25, 0.0);
        assert!(close(c, [0.5, 0.0, 0.0]), "{c}");
        assert_eq!(c, t.sample(Filter::Bilinear, 1.0, 0.25, 0.0));
        assert_eq!(c, t.sample(Filter::Bilinear, -3.0, 0.25, 0.0));
        // v between the rows' centres blends them; past the last centre it clamps.
        assert!(close(
            t.sample(Filter::Bilinear, 0.125, 0.5, 0.0),
            [0.0, 0.5, 0.0]
        ));
        assert!(close(
            t.sample(Filter::Bilinear, 0.125, 1.0, 0.0),
            [0.0, 1.0, 0.0]
        ));
        assert!(close(
            t.sample(Filter::Bilinear, 0.125, 9.0, 0.0),
            [0.0, 1.0, 0.0]
        ));
        assert!(close(
            t.sample(Filter::Bilinear, 0.125, -9.0, 0.0),
            [0.0, 0.0, 0.0]
        ));
        // Nearest: the cell that holds the point.
        assert!(close(t.sample(Filter::Nearest, 0.99, 0.99, 0.0), [1.0, 1.0, 0.0]));
        assert!(close(t.sample(Filter::Nearest, 1.0, 1.0, 0.0), [0.0, 1.0, 0.0]));
    }

    #[test]
    fn the_padded_level_0_blends_the_same_bits_as_the_levels() {
        // Odd and power-of-two sizes, 1×1 and 1×N; points everywhere, the wrap and the
        // clamp included (u, v outside [0, 1]).
        for (w, h) in [(5, 3), (256, 128), (1, 1), (1, 4), (7, 1)] {
            let t = TextureImage::from_fn(w, h, "t", |i, j| {
                [
                    (i * 37 % 256) as f32 / 255.0,
                    (j * 91 % 256) as f32 / 255.0,
                    ((i + j) % 3) as f32 / 2.0,
                ]
            })
            .unwrap();
            for n in 0..2000u32 {
                let s = |m: u32| ((n.wrapping_mul(m) % 4099) as f32 / 4099.0) * 1.4 - 0.2;
                let u: [f32; LANES] = std::array::from_fn(|k| s(7919 + k as u32 * 31));
                let v: [f32; LANES] = std::array::from_fn(|k| s(104_729 + k as u32 * 17));
                let (uw, vc) = (u.map(wrap), v.map(clamp_v));
                let want = t.bilinear([t.levels[0]; LANES], uw, vc);
                let got = t.bilinear_level0(uw, vc);
                assert_eq!(
                    got.map(|c| c.map(f32::to_bits)),
                    want.map(|c| c.map(f32::to_bits)),
                    "{w}x{h} {u:?} {v:?}"
                );
            }
        }
    }

    #[test]
    fn bad_coordinates_never_panic() {
        let t = checkerboard(8, 8, [2, 2], [1.0; 3], [0.0; 3]).unwrap();
        let bad = [
            f32::NAN,
            f32::INFINITY,
            f32::NEG_INFINITY,
            1e30,
            -1e30,
            f32::MAX,
            f32::MIN_POSITIVE,
        ];
        for f in Filter::ALL {
            for &u in &bad {
                for &v in &bad {
                    for rho in [f32::NAN, 0.0, -1.0, 1e30, f32::INFINITY] {
                        let c = t.sample(f, u, v, rho);
                        assert!(c.is_finite() && c.min_element() >= 0.0 && c.max_element() <= 1.0);
                    }
                }
            }
        }
    }

    #[test]
    fn mip_levels_average_down_to_one_texel() {
        let t = checkerboard(8, 4, [8, 4], [1.0; 3], [0.0; 3]).unwrap();
        assert_eq!(t.levels(), 4); // 8×4, 4×2, 2×1, 1×1
        for (k, want) in [(1, 0.5), (2, 0.5), (3, 0.5)] {
            let c = t.texel(k, 0, 0).unwrap();
            // 2×2 averages of 0 and 255: 127.5 rounds to 128.
            assert!(
                (c[0] - 128.0 / 255.0).abs() < 1e-6 || (c[0] - want).abs() < 0.01,
                "{k} {c:?}"
            );
        }
        assert_eq!(t.texel(3, 1, 0), None);
        // Odd sides: 3×1 → 1×1 keeps every texel in some cell.
        let t = TextureImage::from_fn(3, 1, "t", |i, _| [i as f32 / 2.0, 0.0, 0.0]).unwrap();
        assert_eq!(t.levels(), 2);
        // Cell 0 of level 1 averages texels 0 and 1 (each twice): (0 + 128 + 0 + 128)/4.
        assert!((t.texel(1, 0, 0).unwrap()[0] - 64.0 / 255.0).abs() < 1e-6);
        // 1×1 and 1×N images.
        assert_eq!(
            TextureImage::from_fn(1, 1, "t", |_, _| [0.5; 3])
                .unwrap()
                .levels(),
            1
        );
        assert_eq!(
            TextureImage::from_fn(1, 5, "t", |_, _| [0.5; 3])
                .unwrap()
                .levels(),
            3
        );
    }

    #[test]
    fn trilinear_picks_the_level_of_the_footprint() {
        // A fine checkerboard whose level 3 (1×1... here 16×16 → level 4 1×1) is grey.
        let t = checkerboard(16, 16, [16, 16], [1.0; 3], [0.0; 3]).unwrap();
        let (u, v) = (0.5 / 16.0, 0.5 / 16.0);
        // Magnified or one texel a pixel: level 0, the texel itself.
        assert!(close(t.sample(Filter::Trilinear, u, v, 0.5), [1.0; 3]));
        assert!(close(t.sample(Filter::Trilinear, u, v, 1.0), [1.0; 3]));
        // 16 texels a pixel: the 1×1 level, grey.
        let c = t.sample(Filter::Trilinear, u, v, 16.0);
        assert!((c.x - 0.5).abs() < 0.01, "{c}");
        // Past the chain it stays on the last level.
        assert_eq!(t.sample(Filter::Trilinear, u, v, 1e9), c);
        // In between, a blend of the two levels around λ = 0.5.
        let (a, b) = (
            t.sample(Filter::Trilinear, u, v, 1.0),
            t.sample(Filter::Trilinear, u, v, 2.0),
        );
        let m = t.sample(Filter::Trilinear, u, v, 2f32.sqrt());
        assert!((m - (a + b) / 2.0).abs().max_element() < 1e-5, "{a} {b} {m}");
        // Bilinear and nearest ignore the footprint.
        assert_eq!(
            t.sample(Filter::Bilinear, u, v, 16.0),
            t.sample(Filter::Bilinear, u, v, 0.0)
        );
    }

    #[test]
    fn checkerboards_of_any_cell_count_are_defined() {
        // `i · cx` passes u32 here: computed in u64, cell i is ⌊i · cx / w⌋.
        let t = checkerboard(64, 2, [u32::MAX, 1], [1.0; 3], [0.0; 3]).unwrap();
        for i in 0..64u32 {
            let cell = u64::from(i) * u64::from(u32::MAX) / 64;
            let want = if cell % 2 == 0 { [1.0; 3] } else { [0.0; 3] };
            assert_eq!(t.texel(0, i, 0), Some(want), "{i}");
        }
    }

    #[test]
    fn sizes_are_checked() {
        assert!(matches!(
            TextureImage::from_fn(0, 0, "z", |_, _| [0.0; 3]),
            Err(TextureError::Empty { .. })
        ));
        assert!(matches!(
            TextureImage::from_rgb8(65536, 1, &[0; 3 * 65536], "wide"),
            Err(TextureError::TooLarge { .. })
        ));
        assert!(matches!(
            TextureImage::from_rgb8(2, 2, &[0; 5], "short"),
            Err(TextureError::Size { .. })
        ));
        let e = TextureImage::from_rgb8(65536, 1, &[0; 3 * 65536], "wide.png")
            .unwrap_err()
            .to_string();
        assert!(e.contains("wide.png") && e.contains("65536x1"), "{e}");
    }

    #[test]
    fn files_that_are_missing_or_not_images_are_errors_naming_them() {
        let dir = std::env::temp_dir().join(format!("phong-tex-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let missing = dir.join("missing.png");
        let e = TextureImage::load(&missing).unwrap_err().to_string();
        assert!(e.contains("missing.png"), "{e}");
        let junk = dir.join("junk.png");
        std::fs::write(&junk, b"\x89PNG\r\n\x1a\nnot really").unwrap();
        let e = TextureImage::load(&junk).unwrap_err().to_string();
        assert!(e.contains("junk.png"), "{e}");
        // A real PNG round trip, and a 65536-wide one refused.
        let ok = dir.join("ok.png");
        image::RgbImage::from_fn(3, 2, |i, j| image::Rgb([i as u8 * 100, j as u8 * 200, 7]))
            .save(&ok)
            .unwrap();
        let t = TextureImage::load(&ok).unwrap();
        assert_eq!(t.size(), [3, 2]);
        let k = 1.0 / 255.0;
        assert_eq!(t.texel(0, 2, 1).unwrap(), [200.0 * k, 200.0 * k, 7.0 * k]);
        let wide = dir.join("wide.png");
        image::GrayImage::new(65536, 1).save(&wide).unwrap();
        let e = TextureImage::load(&wide).unwrap_err();
        assert!(matches!(e, TextureError::TooLarge { width: 65536, .. }), "{e}");
        std::fs::remove_dir_all(&dir).ok();
    }
}
