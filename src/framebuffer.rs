//! The offscreen target: a colour buffer of `0x00RRGGBB` pixels (the layout minifb
//! presents directly) and a depth buffer, row 0 at the top, plus PNG output.
//!
//! A framebuffer is allocated once and reused: [`Framebuffer::resize`] keeps the
//! allocation when the size does not grow, so a window or a benchmark renders frame
//! after frame without allocating.

use std::path::{Path, PathBuf};

/// The largest number of pixels a framebuffer may hold (2²⁸, 2 GiB of colour and depth).
pub const MAX_PIXELS: usize = 1 << 28;
/// The largest width or height.
pub const MAX_DIMENSION: u32 = 1 << 16;

/// Why a framebuffer could not be made or written.
#[derive(Debug, thiserror::Error)]
pub enum FramebufferError {
    /// Zero width or height.
    #[error("the image size {width}x{height} is empty: width and height must be at least 1")]
    Empty {
        /// Requested width.
        width: u32,
        /// Requested height.
        height: u32,
    },
    /// Too large to allocate.
    #[error("the image size {width}x{height} is too large (at most {MAX_DIMENSION} per side and {MAX_PIXELS} pixels)")]
    TooLarge {
        /// Requested width.
        width: u32,
        /// Requested height.
        height: u32,
    },
    /// Writing the PNG failed.
    #[error("cannot write {path}: {source}")]
    Write {
        /// The file.
        path: PathBuf,
        /// What went wrong.
        source: image::ImageError,
    },
}

// The frame's bookkeeping of which pixels were written: the renderer's, public only
// with the `internals` feature.
#[cfg(feature = "internals")]
pub use dirty::{PendingClear, Rect};
#[cfg(not(feature = "internals"))]
pub(crate) use dirty::{PendingClear, Rect};

mod dirty {
    /// A rectangle of pixels, columns `x0..x1` and rows `y0..y1` (empty when either range
    /// is).
    #[derive(Debug, Clone, Copy, PartialEq, Eq)]
    pub struct Rect {
        /// First column.
        pub x0: usize,
        /// First row.
        pub y0: usize,
        /// End column (exclusive).
        pub x1: usize,
        /// End row (exclusive).
        pub y1: usize,
    }

    impl Rect {
        /// The empty rectangle.
        pub const EMPTY: Rect = Rect {
            x0: usize::MAX,
            y0: usize::MAX,
            x1: 0,
            y1: 0,
        };

        /// Whether it holds no pixel.
        #[inline]
        pub fn is_empty(&self) -> bool {
            self.x0 >= self.x1 || self.y0 >= self.y1
        }

        /// The smallest rectangle holding both.
        #[inline]
        pub fn union(self, o: Rect) -> Rect {
            Rect {
                x0: self.x0.min(o.x0),
                y0: self.y0.min(o.y0),
                x1: self.x1.max(o.x1),
                y1: self.y1.max(o.y1),
            }
        }

        /// Grows to hold the span of row `y`, columns `x0..x1`.
        #[inline(always)]
        pub fn add_span(&mut self, y: usize, x0: usize, x1: usize) {
            self.x0 = self.x0.min(x0);
            self.x1 = self.x1.max(x1);
            self.y0 = self.y0.min(y);
            self.y1 = self.y1.max(y + 1);
        }
    }

    /// What a frame must clear before drawing: the colour rectangle to `color`, the depth
    /// rectangle to +∞ (empty rectangles for nothing).
    #[derive(Debug, Clone, Copy, PartialEq, Eq)]
    pub struct PendingClear {
        /// The background colour.
        pub color: u32,
        /// Pixels to set to `color`.
        pub color_rect: Rect,
        /// Depths to set to +∞.
        pub depth_rect: Rect,
    }

    impl PendingClear {
        /// Clears the part of the pending rectangles that lies in rows `row0..row1`, held by
        /// `color` (and `depth`, unless it is empty) starting at row `row0`, `width` pixels
        /// a row.
        pub fn apply(&self, color: &mut [u32], depth: &mut [f32], width: usize, row0: usize, row1: usize) {
            let rows = |r: Rect| (r.y0.max(row0), r.y1.min(row1));
            let r = self.color_rect;
            let (y0, y1) = rows(r);
            if !r.is_empty() && y0 < y1 {
                for row in color[(y0 - row0) * width..(y1 - row0) * width].chunks_exact_mut(width) {
                    fill_u32(&mut row[r.x0..r.x1], self.color);
                }
            }
            let r = self.depth_rect;
            let (y0, y1) = rows(r);
            if !r.is_empty() && y0 < y1 && !depth.is_empty() {
                for row in depth[(y0 - row0) * width..(y1 - row0) * width].chunks_exact_mut(width) {
                    row[r.x0..r.x1].fill(f32::INFINITY);
                }
            }
        }
    }

    /// `dst.fill(value)`, through `memset` when the four bytes of `value` are equal (black,
    /// white, any grey `0xGGGGGGGG`), which the C library does faster than a store loop.
    #[inline]
    fn fill_u32(dst: &mut [u32], value: u32) {
        if value == value.rotate_left(8) {
            // SAFETY: `dst` is valid for `dst.len()` u32, which are any bytes' worth.
            unsafe { std::ptr::write_bytes(dst.as_mut_ptr(), value as u8, dst.len()) }
        } else {
            dst.fill(value);
        }
    }
}

/// Colour and depth buffers of one size.
///
/// The framebuffer remembers which pixels the renderer wrote since its last clear, so
/// the next frame clears only those rows and columns;
/// handing out the buffers mutably (to the renderer's internals) forgets that, and the
/// next clear is a full one.
///
/// ```
/// use phong_raster::prelude::*;
/// let mut fb = Framebuffer::new(4, 2).unwrap();
/// assert_eq!((fb.width(), fb.height(), fb.color().len()), (4, 2, 8));
/// fb.clear(0x00_ff_80_00);
/// assert_eq!(fb.pixel(3, 1), Some(0x00_ff_80_00));
/// assert_eq!(fb.rgb(3, 1), Some([255, 128, 0]));
/// assert_eq!(fb.pixel(4, 0), None); // outside
/// assert!(Framebuffer::new(0, 10).is_err()); // empty sizes are an error
/// ```
#[derive(Debug, Clone)]
pub struct Framebuffer {
    width: usize,
    height: usize,
    color: Vec<u32>,
    depth: Vec<f32>,
    /// The colour every pixel outside `color_dirty` holds, if known.
    color_known: Option<u32>,
    /// Pixels that may differ from `color_known`.
    color_dirty: Rect,
    /// Pixels whose depth may differ from +∞ (all others are +∞).
    depth_dirty: Rect,
}

/// Checks a size against the limits.
pub fn check_size(width: u32, height: u32) -> Result<(), FramebufferError> {
    if width == 0 || height == 0 {
        return Err(FramebufferError::Empty { width, height });
    }
    if width > MAX_DIMENSION || height > MAX_DIMENSION || width as usize * height as usize > MAX_PIXELS {
        return Err(FramebufferError::TooLarge { width, height });
    }
    Ok(())
}

impl Framebuffer {
    /// A black framebuffer with the depth buffer at +∞.
    pub fn new(width: u32, height: u32) -> Result<Self, FramebufferError> {
        check_size(width, height)?;
        let n = width as usize * height as usize;
        Ok(Framebuffer {
            width: width as usize,
            height: height as usize,
            color: vec![0; n],
            depth: vec![f32::INFINITY; n],
            color_known: Some(0),
            color_dirty: Rect::EMPTY,
            depth_dirty: Rect::EMPTY,
        })
    }

    /// Changes the size, keeping the allocation where it is large enough. The contents
    /// are cleared to black and +∞.
    pub fn resize(&mut self, width: u32, height: u32) -> Result<(), FramebufferError> {
        check_size(width, height)?;
        self.width = width as usize;
        self.height = height as usize;
        let n = self.width * self.height;
        self.color.clear();
        self.color.resize(n, 0);
        self.depth.clear();
        self.depth.resize(n, f32::INFINITY);
        self.color_known = Some(0);
        self.color_dirty = Rect::EMPTY;
        self.depth_dirty = Rect::EMPTY;
        Ok(())
    }

    fn full(&self) -> Rect {
        Rect {
            x0: 0,
            y0: 0,
            x1: self.width,
            y1: self.height,
        }
    }

    /// Prepares the buffers for a frame: the colour buffer becomes `color` everywhere
    /// and, with `depth`, the depth buffer +∞ everywhere, writing only the pixels that
    /// the last frames changed. Returns the colour and depth buffers (the depth slice
    /// is empty when `depth` is false: a frame without depth test must not touch it).
    #[cfg(test)]
    pub(crate) fn begin_frame(&mut self, color: u32, depth: bool) -> (&mut [u32], &mut [f32]) {
        let width = self.width;
        let height = self.height;
        let (c, d, clear) = self.begin_frame_deferred(color, depth);
        clear.apply(c, d, width, 0, height);
        (c, d)
    }

    /// `begin_frame` without the clearing: returns what must be cleared,
    /// so that threads owning bands of rows can each clear their own
    /// ([`PendingClear::apply`]) before drawing into them.
    pub(crate) fn begin_frame_deferred(
        &mut self,
        color: u32,
        depth: bool,
    ) -> (&mut [u32], &mut [f32], PendingClear) {
        let full = self.full();
        let color_rect = if self.color_known == Some(color) {
            self.color_dirty
        } else {
            full
        };
        let depth_rect = if depth { self.depth_dirty } else { Rect::EMPTY };
        self.color_known = Some(color);
        self.color_dirty = Rect::EMPTY;
        if depth {
            self.depth_dirty = Rect::EMPTY;
        }
        let clear = PendingClear {
            color,
            color_rect,
            depth_rect,
        };
        if depth {
            (&mut self.color, &mut self.depth, clear)
        } else {
            (&mut self.color, &mut [], clear)
        }
    }

    /// Records what a frame begun with [`Framebuffer::begin_frame`] wrote: the pixels
    /// in `written` (and, with `depth`, their depths).
    pub(crate) fn end_frame(&mut self, written: Rect, depth: bool) {
        self.color_dirty = self.color_dirty.union(written);
        if depth {
            self.depth_dirty = self.depth_dirty.union(written);
        }
    }

    /// Width in pixels.
    #[inline]
    pub fn width(&self) -> u32 {
        self.width as u32
    }

    /// Height in pixels.
    #[inline]
    pub fn height(&self) -> u32 {
        self.height as u32
    }

    /// Sets every pixel to `color` and every depth to +∞ (all of them).
    pub fn clear(&mut self, color: u32) {
        self.color.fill(color);
        self.depth.fill(f32::INFINITY);
        self.color_known = Some(color);
        self.color_dirty = Rect::EMPTY;
        self.depth_dirty = Rect::EMPTY;
    }

    /// The colour buffer, row-major, `0x00RRGGBB`.
    #[inline]
    pub fn color(&self) -> &[u32] {
        &self.color
    }

    /// The depth buffer (smaller is nearer, +∞ where nothing was drawn).
    #[inline]
    pub fn depth(&self) -> &[f32] {
        &self.depth
    }

    /// Both buffers, mutably. Whatever is written through them, the next frame clears
    /// everything.
    #[inline]
    pub(crate) fn buffers_mut(&mut self) -> (&mut [u32], &mut [f32]) {
        self.color_known = None;
        self.depth_dirty = self.full();
        (&mut self.color, &mut self.depth)
    }

    /// The pixel at column `x`, row `y` (row 0 at the top), or `None` outside.
    #[inline]
    pub fn pixel(&self, x: u32, y: u32) -> Option<u32> {
        let (x, y) = (x as usize, y as usize);
        (x < self.width && y < self.height).then(|| self.color[y * self.width + x])
    }

    /// The pixel at `(x, y)` as `[r, g, b]` bytes.
    #[inline]
    pub fn rgb(&self, x: u32, y: u32) -> Option<[u8; 3]> {
        self.pixel(x, y).map(unpack)
    }

    /// The colour buffer as packed RGB bytes, row-major.
    pub fn to_rgb8(&self) -> Vec<u8> {
        self.color.iter().flat_map(|&c| unpack(c)).collect()
    }

    /// Writes the colour buffer as an 8-bit RGB PNG.
    pub fn save_png(&self, path: impl AsRef<Path>) -> Result<(), FramebufferError> {
        save_png(path, self.width as u32, self.height as u32, &self.color)
    }
}

/// `0x00RRGGBB` as `[r, g, b]`.
#[inline]
pub fn unpack(c: u32) -> [u8; 3] {
    [(c >> 16) as u8, (c >> 8) as u8, c as u8]
}

/// Writes `0x00RRGGBB` pixels (`width·height` of them) as an 8-bit RGB PNG.
pub fn save_png(
    path: impl AsRef<Path>,
    width: u32,
    height: u32,
    pixels: &[u32],
) -> Result<(), FramebufferError> {
    let path = path.as_ref();
    // The RGB copy may not fit (a 65536x4096 image needs 768 MiB of it): an error, not
    // an abort.
    let mut bytes: Vec<u8> = Vec::new();
    if bytes.try_reserve_exact(pixels.len().saturating_mul(3)).is_err() {
        return Err(FramebufferError::Write {
            path: path.to_path_buf(),
            source: image::ImageError::Limits(image::error::LimitError::from_kind(
                image::error::LimitErrorKind::InsufficientMemory,
            )),
        });
    }
    bytes.extend(pixels.iter().flat_map(|&c| unpack(c)));
    image::save_buffer_with_format(
        path,
        &bytes,
        width,
        height,
        image::ColorType::Rgb8,
        image::ImageFormat::Png,
    )
    .map_err(|source| FramebufferError::Write {
        path: path.to_path_buf(),
        source,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn zero_and_huge_sizes_are_errors() {
        assert!(matches!(
            Framebuffer::new(0, 0),
            Err(FramebufferError::Empty { .. })
        ));
        assert!(matches!(
            Framebuffer::new(5, 0),
            Err(FramebufferError::Empty { .. })
        ));
        assert!(matches!(
            Framebuffer::new(MAX_DIMENSION + 1, 1),
            Err(FramebufferError::TooLarge { .. })
        ));
        assert!(matches!(
            Framebuffer::new(MAX_DIMENSION, MAX_DIMENSION),
            Err(FramebufferError::TooLarge { .. })
        ));
        let msg = Framebuffer::new(0, 0).unwrap_err().to_string();
        assert!(msg.contains("0x0"), "{msg}");
    }

    #[test]
    fn resize_keeps_the_allocation_and_clears() {
        let mut fb = Framebuffer::new(64, 64).unwrap();
        fb.clear(0x123456);
        let cap = fb.color.capacity();
        fb.resize(32, 16).unwrap();
        assert_eq!(fb.color.capacity(), cap);
        assert_eq!((fb.width(), fb.height()), (32, 16));
        assert!(fb.color().iter().all(|&c| c == 0));
        assert!(fb.depth().iter().all(|&d| d == f32::INFINITY));
        assert_eq!(fb.pixel(32, 0), None);
    }

    #[test]
    fn frames_clear_only_what_they_wrote() {
        let mut fb = Framebuffer::new(8, 8).unwrap();
        {
            let (c, d) = fb.begin_frame(0, true);
            c[2 * 8 + 3] = 7;
            d[2 * 8 + 3] = 0.5;
        }
        let mut r = Rect::EMPTY;
        r.add_span(2, 3, 4);
        fb.end_frame(r, true);
        let (c, d) = fb.begin_frame(0, true);
        assert!(c.iter().all(|&v| v == 0) && d.iter().all(|&v| v == f32::INFINITY));
        // A foreign write through buffers_mut forces a full clear.
        fb.end_frame(Rect::EMPTY, true);
        fb.buffers_mut().0[63] = 9;
        fb.buffers_mut().1[0] = 1.0;
        let (c, d) = fb.begin_frame(0, true);
        assert_eq!((c[63], d[0]), (0, f32::INFINITY));
        // Without depth, the depth slice is empty and the depth buffer untouched.
        fb.end_frame(Rect::EMPTY, false);
        let (_, d) = fb.begin_frame(5, false);
        assert!(d.is_empty());
        assert!(fb.color().iter().all(|&v| v == 5));
    }

    #[test]
    fn png_round_trip() {
        let mut fb = Framebuffer::new(3, 2).unwrap();
        fb.clear(0x00FF8001);
        let path = std::env::temp_dir().join(format!("fb-{}.png", std::process::id()));
        fb.save_png(&path).unwrap();
        let img = image::open(&path).unwrap().to_rgb8();
        assert_eq!(img.dimensions(), (3, 2));
        assert_eq!(img.get_pixel(2, 1).0, [0xFF, 0x80, 0x01]);
        std::fs::remove_file(&path).ok();
        let bad = fb
            .save_png(Path::new("/nonexistent-dir/x.png"))
            .unwrap_err()
            .to_string();
        assert!(bad.contains("/nonexistent-dir/x.png"), "{bad}");
    }
}
