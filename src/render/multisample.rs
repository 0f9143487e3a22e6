//! The renderer's multisample buffers ([`SampleBuffers`]): allocated the first time a
//! frame needs them, kept and reused (a steady view allocates nothing), and handed to
//! the bands as disjoint row ranges ([`FrameSamples::split`]), so each band owns the
//! samples of its rows as it owns the rows, and the image is the same at every thread
//! count.
//!
//! Memory, per pixel of the image, only for the storage the frame uses (see
//! [`crate::raster::multisample`]): the coverage storage (no depth test: one convex
//! mesh) 8 bytes whatever the sample count (16.6 MB at 1920x1080) plus a list of the
//! band's partial pixels (4 bytes per edge pixel); the per-sample storage (depth test)
//! `8·S` bytes (66 MB at 1920x1080 and 4 samples, 265 MB at 16). The per-sample storage
//! is refused beyond [`MAX_SAMPLE_BYTES`] with [`RenderError::SampleMemory`], which
//! states what it would take (8192x8192 at 16 samples: 8.6 GB).

use super::RenderError;
use crate::raster::multisample::{
    mark_silhouette, resolve_coverage, resolve_samples, tile_count, words, Accum, CoverageRows, Multisample,
    SampleRows, Storage,
};
use crate::raster::Scissor;
use crate::samples::Samples;
use crate::systems::RenderCache;
use hecs::World;

/// The largest per-sample storage (colour and depth of every sample) a frame may take:
/// 2 GiB.
pub const MAX_SAMPLE_BYTES: u64 = 2 << 30;

/// The bytes of per-sample storage an image of `width × height` takes at `samples`.
pub fn sample_bytes(width: u32, height: u32, samples: Samples) -> u64 {
    u64::from(width) * u64::from(height) * u64::from(samples.count()) * 8
}

/// The buffers, kept by the renderer from frame to frame.
#[derive(Debug, Clone, Default)]
pub(super) struct SampleBuffers {
    /// The coverage accumulators, all zero between frames.
    acc: Vec<Accum>,
    /// One list of marked pixels per band, empty between frames.
    partial: Vec<Vec<u32>>,
    /// One tile map per band (each for the whole image), all zero between frames.
    tiles: Vec<Vec<u8>>,
    /// One mark bitmap per band (each for the whole image), all zero between frames.
    bits: Vec<Vec<u64>>,
    /// Sample colours, `clean.1` between frames.
    color: Vec<u32>,
    /// Sample depths, +∞ between frames.
    depth: Vec<f32>,
    /// `(samples, background)` the sample buffers were cleared for.
    clean: (usize, u32),
}

/// One frame's share of the buffers: what the bands split among them.
#[derive(Debug)]
pub(super) struct FrameSamples<'a> {
    samples: Samples,
    width: usize,
    storage: FrameStorage<'a>,
}

#[derive(Debug)]
enum FrameStorage<'a> {
    Coverage {
        acc: &'a mut [Accum],
        partial: &'a mut [Vec<u32>],
        tiles: &'a mut [Vec<u8>],
        bits: &'a mut [Vec<u64>],
        background: u32,
    },
    Samples {
        color: &'a mut [u32],
        depth: &'a mut [f32],
        background: u32,
    },
}

impl SampleBuffers {
    /// The buffers of a frame of `width × height` at `samples` (`None` for one sample),
    /// in the storage `depth_test` asks for, for `bands` bands, allocating (once) what
    /// is missing. Fails, allocating nothing, when the per-sample storage would exceed
    /// [`MAX_SAMPLE_BYTES`].
    pub(super) fn frame(
        &mut self,
        samples: Samples,
        depth_test: bool,
        (width, height): (usize, usize),
        background: u32,
        bands: usize,
    ) -> Result<Option<FrameSamples<'_>>, RenderError> {
        if samples == Samples::X1 {
            return Ok(None);
        }
        let pixels = width * height;
        let storage = if depth_test {
            let bytes = sample_bytes(width as u32, height as u32, samples);
            if bytes > MAX_SAMPLE_BYTES {
                return Err(RenderError::SampleMemory {
                    samples: samples.count(),
                    width: width as u32,
                    height: height as u32,
                    bytes,
                });
            }
            let n = pixels * samples.count() as usize;
            if self.color.len() != n || self.clean != (samples.count() as usize, background) {
                self.color.clear();
                self.color.resize(n, background);
                self.depth.clear();
                self.depth.resize(n, f32::INFINITY);
                self.clean = (samples.count() as usize, background);
            }
            FrameStorage::Samples {
                color: &mut self.color,
                depth: &mut self.depth,
                background,
            }
        } else {
            if self.acc.len() != pixels {
                self.acc.clear();
                self.acc.resize(pixels, [0; 4]);
            }
            if self.partial.len() != bands.max(1) {
                // Room for a silhouette several times the image's perimeter, so that a
                // steady view does not grow the lists.
                let room = 8 * (width + height);
                self.partial
                    .resize_with(bands.max(1), || Vec::with_capacity(room));
            }
            let tiles = tile_count(width, height);
            if self.tiles.len() != bands.max(1) || self.tiles.iter().any(|t| t.len() != tiles) {
                self.tiles.clear();
                self.tiles.resize_with(bands.max(1), || vec![0; tiles]);
            }
            let bits = words(width) * height;
            if self.bits.len() != bands.max(1) || self.bits.iter().any(|b| b.len() != bits) {
                self.bits.clear();
                self.bits.resize_with(bands.max(1), || vec![0; bits]);
            }
            FrameStorage::Coverage {
                acc: &mut self.acc,
                partial: &mut self.partial,
                tiles: &mut self.tiles,
                bits: &mut self.bits,
                background,
            }
        };
        Ok(Some(FrameSamples {
            samples,
            width,
            storage,
        }))
    }
}

impl<'a> FrameSamples<'a> {
    /// Splits off the first `rows` rows (and, for the coverage storage, the lists of the
    /// first `bands` bands).
    pub(super) fn split(self, rows: usize, bands: usize) -> (FrameSamples<'a>, FrameSamples<'a>) {
        let FrameSamples {
            samples,
            width,
            storage,
        } = self;
        let at = rows * width;
        let (a, b) = match storage {
            FrameStorage::Coverage {
                acc,
                partial,
                tiles,
                bits,
                background,
            } => {
                let (a0, a1) = acc.split_at_mut(at);
                let (p0, p1) = partial.split_at_mut(bands.min(partial.len()));
                let (t0, t1) = tiles.split_at_mut(bands.min(tiles.len()));
                let (b0, b1) = bits.split_at_mut(bands.min(bits.len()));
                (
                    FrameStorage::Coverage {
                        acc: a0,
                        partial: p0,
                        tiles: t0,
                        bits: b0,
                        background,
                    },
                    FrameStorage::Coverage {
                        acc: a1,
                        partial: p1,
                        tiles: t1,
                        bits: b1,
                        background,
                    },
                )
            }
            FrameStorage::Samples {
                color,
                depth,
                background,
            } => {
                let s = samples.count() as usize;
                let (c0, c1) = color.split_at_mut(at * s);
                let (d0, d1) = depth.split_at_mut(at * s);
                (
                    FrameStorage::Samples {
                        color: c0,
                        depth: d0,
                        background,
                    },
                    FrameStorage::Samples {
                        color: c1,
                        depth: d1,
                        background,
                    },
                )
            }
        };
        let part = |storage| FrameSamples {
            samples,
            width,
            storage,
        };
        (part(a), part(b))
    }

    /// Whether this is the coverage storage (a single-sample pass first, then the
    /// silhouette's).
    pub(super) fn is_coverage(&self) -> bool {
        matches!(self.storage, FrameStorage::Coverage { .. })
    }

    /// The storage of the band `scissor` for the fill (its rows are all of this
    /// share's); the coverage storage with the silhouette of `world`'s visible entities
    /// marked.
    pub(super) fn band(&mut self, world: &World, scissor: Scissor) -> Multisample<'_> {
        let storage = match &mut self.storage {
            FrameStorage::Coverage {
                acc,
                partial,
                tiles,
                bits,
                background,
            } => {
                let rows = scissor.row1 - scissor.row0;
                let mut cov = CoverageRows {
                    acc,
                    partial: &mut partial[0],
                    tiles: &mut tiles[0][..tile_count(scissor.width, rows)],
                    bits: &mut bits[0][..words(scissor.width) * rows],
                    background: *background,
                };
                for prep in world.query::<&RenderCache>().iter().filter(|p| p.visible) {
                    mark_silhouette(&prep.silhouette, &mut cov, scissor);
                }
                Storage::Coverage(cov)
            }
            FrameStorage::Samples {
                color,
                depth,
                background,
            } => Storage::Samples(SampleRows {
                color,
                depth,
                background: *background,
            }),
        };
        Multisample {
            samples: self.samples,
            storage,
        }
    }
}

/// Resolves a band's samples into its colour rows `color` (rows `scissor.row0..`):
/// the coverage storage's marked pixels, or the per-sample storage over `touched`
/// (absolute rows).
pub(super) fn resolve(
    ms: Multisample<'_>,
    color: &mut [u32],
    scissor: Scissor,
    touched: crate::framebuffer::Rect,
) {
    let s = ms.samples.count();
    match ms.storage {
        Storage::Coverage(mut cov) => {
            resolve_coverage(color, &mut cov, s);
        }
        Storage::Samples(mut t) => {
            if !touched.is_empty() {
                let y0 = touched.y0.max(scissor.row0) - scissor.row0;
                let y1 = touched.y1.min(scissor.row1).max(scissor.row0) - scissor.row0;
                let x1 = touched.x1.min(scissor.width);
                resolve_samples(color, &mut t, scissor.width, s as usize, [touched.x0, x1, y0, y1]);
            }
        }
    }
}
