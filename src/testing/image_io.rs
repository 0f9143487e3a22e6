//! Reading references: PNG files into [`Framebuffer`]s, with a stated rule for every colour
//! type, and frames made from pixels.

use super::TestingError;
use crate::framebuffer::{check_size, Framebuffer};
use image::DynamicImage;
use std::path::Path;

/// Reads a PNG file as a [`Framebuffer`] (its colour buffer; the depth buffer is +∞).
///
/// Colour types, and how each becomes the framebuffer's 8-bit RGB (`0x00RRGGBB`):
///
/// | PNG colour type | rule |
/// |---|---|
/// | RGB, 8-bit | as is |
/// | RGBA, 8-bit | accepted when every pixel is opaque (alpha 255); the alpha is dropped |
/// | grey (and grey + alpha), 8-bit | `r = g = b = grey` (alpha as for RGBA) |
/// | any of these, 16-bit | accepted when every sample is an 8-bit value written as 16 bits (`v · 257`, as converters widen 8-bit images), which it becomes; alpha must be 65535 |
/// | anything else (palette images are expanded by the decoder; 32-bit float) | an error |
///
/// An image that breaks its rule (a transparent pixel, a 16-bit sample with no 8-bit
/// equivalent) is a [`TestingError::ColorType`] naming the first offending pixel: a frame has
/// no alpha and no more than 8 bits, so such a reference cannot be what a frame was compared
/// with. Every other problem is an error too, never a panic: [`TestingError::Missing`] (with a
/// note when the directory is missing as well), [`TestingError::Read`],
/// [`TestingError::Decode`] (corrupt, truncated or not a PNG), [`TestingError::Size`].
///
/// ```
/// use phong_raster::prelude::*;
/// use phong_raster::testing::load_png;
///
/// let dir = std::env::temp_dir().join(format!("load-png-doc-{}", std::process::id()));
/// std::fs::create_dir_all(&dir).unwrap();
/// let mut fb = Framebuffer::new(4, 3).unwrap();
/// fb.clear(0x00_12_34_56);
/// fb.save_png(dir.join("a.png")).unwrap();
/// let back = load_png(dir.join("a.png")).unwrap();
/// assert_eq!(back.color(), fb.color());
/// // A missing file is an error that says so.
/// let err = load_png(dir.join("nope/b.png")).unwrap_err().to_string();
/// assert!(err.contains("does not exist") && err.contains("directory"), "{err}");
/// # std::fs::remove_dir_all(&dir).ok();
/// ```
pub fn load_png(path: impl AsRef<Path>) -> Result<Framebuffer, TestingError> {
    let path = path.as_ref();
    let bytes = match crate::input_file::read(path) {
        Ok(b) => b,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => {
            return Err(TestingError::Missing {
                path: path.to_path_buf(),
            })
        }
        Err(source) => {
            return Err(TestingError::Read {
                path: path.to_path_buf(),
                source,
            })
        }
    };
    let img = image::load_from_memory_with_format(&bytes, image::ImageFormat::Png).map_err(|source| {
        TestingError::Decode {
            path: path.to_path_buf(),
            source,
        }
    })?;
    let (width, height) = (img.width(), img.height());
    check_size(width, height).map_err(|source| TestingError::Size {
        path: path.to_path_buf(),
        source,
    })?;
    let pixels = to_rgb8(&img).map_err(|reason| TestingError::ColorType {
        path: path.to_path_buf(),
        reason,
    })?;
    Framebuffer::from_pixels(width, height, &pixels)
}

/// The decoded image as `0x00RRGGBB` pixels, by the rules of [`load_png`].
fn to_rgb8(img: &DynamicImage) -> Result<Vec<u32>, String> {
    let w = img.width() as usize;
    match img {
        DynamicImage::ImageRgb8(b) => convert(b.as_raw(), 3, w, "8-bit RGB", Some),
        DynamicImage::ImageRgba8(b) => convert(b.as_raw(), 4, w, "8-bit RGBA", Some),
        DynamicImage::ImageLuma8(b) => convert(b.as_raw(), 1, w, "8-bit grey", Some),
        DynamicImage::ImageLumaA8(b) => convert(b.as_raw(), 2, w, "8-bit grey with alpha", Some),
        DynamicImage::ImageRgb16(b) => convert(b.as_raw(), 3, w, "16-bit RGB", narrow),
        DynamicImage::ImageRgba16(b) => convert(b.as_raw(), 4, w, "16-bit RGBA", narrow),
        DynamicImage::ImageLuma16(b) => convert(b.as_raw(), 1, w, "16-bit grey", narrow),
        DynamicImage::ImageLumaA16(b) => convert(b.as_raw(), 2, w, "16-bit grey with alpha", narrow),
        other => Err(format!(
            "the colour type {:?} is not supported: a reference must be 8- or 16-bit RGB, RGBA or grey",
            other.color()
        )),
    }
}

/// A 16-bit sample that is an 8-bit value widened (`v · 257`) as that value.
fn narrow(v: u16) -> Option<u8> {
    v.is_multiple_of(257).then_some((v / 257) as u8)
}

/// Packs `channels`-sample pixels (1 grey, 2 grey + alpha, 3 RGB, 4 RGBA) of an image `w`
/// pixels wide, each sample narrowed to 8 bits by `to8`; alpha must be the largest value.
fn convert<T: Copy + Into<u32> + std::fmt::Display>(
    samples: &[T],
    channels: usize,
    w: usize,
    what: &str,
    to8: impl Fn(T) -> Option<u8>,
) -> Result<Vec<u32>, String> {
    let opaque: u32 = if std::mem::size_of::<T>() == 1 { 255 } else { 65535 };
    let at = |k: usize| format!("({}, {})", k % w.max(1), k / w.max(1));
    let mut out = Vec::with_capacity(samples.len() / channels);
    let mut transparent = 0usize;
    let mut first_transparent = None;
    for (k, px) in samples.chunks_exact(channels).enumerate() {
        let colour = &px[..if channels >= 3 { 3 } else { 1 }];
        if channels == 2 || channels == 4 {
            let a = px[channels - 1];
            if a.into() != opaque {
                transparent += 1;
                first_transparent.get_or_insert((k, a.to_string()));
            }
        }
        let mut rgb = [0u8; 3];
        for (c, &v) in colour.iter().enumerate() {
            rgb[c] = to8(v).ok_or_else(|| {
                format!(
                    "{what}: the sample {v} at pixel {} is not an 8-bit value widened to 16 bits \
                     (a multiple of 257), so it has no exact 8-bit equivalent",
                    at(k)
                )
            })?;
        }
        if colour.len() == 1 {
            rgb = [rgb[0]; 3];
        }
        out.push((u32::from(rgb[0]) << 16) | (u32::from(rgb[1]) << 8) | u32::from(rgb[2]));
    }
    if let Some((k, a)) = first_transparent {
        return Err(format!(
            "{what}: {transparent} pixels are not opaque (the first at {}, alpha {a}); a frame has \
             no alpha, so a reference must be opaque",
            at(k)
        ));
    }
    Ok(out)
}

impl Framebuffer {
    /// A framebuffer holding `pixels` (row-major, `0x00RRGGBB`, the top byte cleared), depth
    /// +∞: a reference image made in memory, such as an
    /// [`ExactScene::image`](crate::reference::ExactScene::image). (Feature `testing`.)
    ///
    /// ```
    /// use phong_raster::Framebuffer;
    /// let fb = Framebuffer::from_pixels(2, 1, &[0x00ff_0000, 0x0000_00ff]).unwrap();
    /// assert_eq!(fb.rgb(1, 0), Some([0, 0, 255]));
    /// assert!(Framebuffer::from_pixels(2, 2, &[0; 3]).is_err());
    /// ```
    pub fn from_pixels(width: u32, height: u32, pixels: &[u32]) -> Result<Framebuffer, TestingError> {
        if pixels.len() != width as usize * height as usize {
            return Err(TestingError::PixelCount {
                width,
                height,
                got: pixels.len(),
            });
        }
        let mut fb = Framebuffer::new(width, height).map_err(|source| TestingError::Size {
            path: "(pixels)".into(),
            source,
        })?;
        for (d, &s) in fb.buffers_mut().0.iter_mut().zip(pixels) {
            *d = s & 0x00ff_ffff;
        }
        Ok(fb)
    }

    /// Reads a PNG file: [`load_png`] (the colour types it accepts, its errors). (Feature
    /// `testing`.)
    pub fn from_png(path: impl AsRef<Path>) -> Result<Framebuffer, TestingError> {
        load_png(path)
    }
}
