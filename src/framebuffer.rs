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

/// Colour and depth buffers of one size.
#[derive(Debug, Clone)]
pub struct Framebuffer {
    width: usize,
    height: usize,
    color: Vec<u32>,
    depth: Vec<f32>,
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
        Ok(())
    }

    /// Width in pixels.
    #[inline]
    pub fn width(&self) -> usize {
        self.width
    }

    /// Height in pixels.
    #[inline]
    pub fn height(&self) -> usize {
        self.height
    }

    /// Sets every pixel to `color` and every depth to +∞.
    pub fn clear(&mut self, color: u32) {
        self.color.fill(color);
        self.depth.fill(f32::INFINITY);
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

    /// Both buffers, mutably, for the rasterizer.
    #[inline]
    pub fn buffers_mut(&mut self) -> (&mut [u32], &mut [f32]) {
        (&mut self.color, &mut self.depth)
    }

    /// The pixel at column `x`, row `y` (row 0 at the top), or `None` outside.
    #[inline]
    pub fn pixel(&self, x: usize, y: usize) -> Option<u32> {
        (x < self.width && y < self.height).then(|| self.color[y * self.width + x])
    }

    /// The pixel at `(x, y)` as `[r, g, b]` bytes.
    #[inline]
    pub fn rgb(&self, x: usize, y: usize) -> Option<[u8; 3]> {
        self.pixel(x, y).map(unpack)
    }

    /// The colour buffer as packed RGB bytes, row-major.
    pub fn to_rgb8(&self) -> Vec<u8> {
        self.color.iter().flat_map(|&c| unpack(c)).collect()
    }

    /// Writes the colour buffer as an 8-bit RGB PNG.
    pub fn save_png(&self, path: &Path) -> Result<(), FramebufferError> {
        save_png(path, self.width as u32, self.height as u32, &self.color)
    }
}

/// `0x00RRGGBB` as `[r, g, b]`.
#[inline]
pub fn unpack(c: u32) -> [u8; 3] {
    [(c >> 16) as u8, (c >> 8) as u8, c as u8]
}

/// Writes `0x00RRGGBB` pixels (`width·height` of them) as an 8-bit RGB PNG.
pub fn save_png(path: &Path, width: u32, height: u32, pixels: &[u32]) -> Result<(), FramebufferError> {
    let bytes: Vec<u8> = pixels.iter().flat_map(|&c| unpack(c)).collect();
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
