//! What can go wrong when loading, comparing and writing images.

use crate::framebuffer::FramebufferError;
use crate::reference::ReferenceError;
use std::path::{Path, PathBuf};

/// Why an image could not be read, compared or written. Never a panic: every bad input
/// (a missing file or directory, a corrupt PNG, another size or colour type) is one of
/// these, naming the file.
#[derive(Debug, thiserror::Error)]
pub enum TestingError {
    /// The file does not exist.
    #[error("{} does not exist{}", .path.display(), missing_dir_note(.path))]
    Missing {
        /// The file.
        path: PathBuf,
    },
    /// The file exists but cannot be read.
    #[error("cannot read {}: {source}", .path.display())]
    Read {
        /// The file.
        path: PathBuf,
        /// What went wrong.
        source: std::io::Error,
    },
    /// The file is not a PNG the decoder can read (corrupt, truncated, another format).
    #[error("{} is not a readable PNG: {source}", .path.display())]
    Decode {
        /// The file.
        path: PathBuf,
        /// The decoder's complaint.
        source: image::ImageError,
    },
    /// The PNG holds pixels that have no exact 8-bit RGB equivalent (see
    /// [`load_png`](super::load_png) for the colour types that are accepted).
    #[error("{}: {reason}", .path.display())]
    ColorType {
        /// The file.
        path: PathBuf,
        /// Which colour type, and what in it cannot be converted.
        reason: String,
    },
    /// The image's size is empty or beyond the framebuffer's limits.
    #[error("{}: {source}", .path.display())]
    Size {
        /// The file.
        path: PathBuf,
        /// The size check that failed.
        source: FramebufferError,
    },
    /// `width × height` pixels were expected and another number was given.
    #[error("{width}x{height} needs {} pixels, got {got}", *.width as usize * *.height as usize)]
    PixelCount {
        /// The width.
        width: u32,
        /// The height.
        height: u32,
        /// How many pixels were given.
        got: usize,
    },
    /// The two images differ in size: there are no per-pixel figures.
    #[error(
        "the images differ in size: actual {}x{}, reference {}x{}",
        .actual.0, .actual.1, .reference.0, .reference.1
    )]
    SizeMismatch {
        /// The actual image's width and height.
        actual: (u32, u32),
        /// The reference's width and height.
        reference: (u32, u32),
    },
    /// A file could not be written (a reference being blessed, an actual or diff image).
    #[error("cannot write {}: {reason}", .path.display())]
    Write {
        /// The file.
        path: PathBuf,
        /// What went wrong.
        reason: String,
    },
    /// The world has no exact reference.
    #[error(transparent)]
    Reference(#[from] ReferenceError),
    /// A tolerance specification could not be parsed (see
    /// [`Tolerance`](super::Tolerance)'s `FromStr`).
    #[error("bad tolerance '{spec}': {reason}")]
    Tolerance {
        /// The text given.
        spec: String,
        /// What is wrong with it.
        reason: String,
    },
}

/// " (nor does its directory D)" when the parent directory of `path` is missing too.
fn missing_dir_note(path: &Path) -> String {
    match path.parent() {
        Some(dir) if !dir.as_os_str().is_empty() && !dir.is_dir() => {
            format!(" (nor does its directory {})", dir.display())
        }
        _ => String::new(),
    }
}
