//! Helpers shared by the integration tests.
#![allow(dead_code)]

use phong_raster::framebuffer::Framebuffer;
use phong_raster::raster::{scan_triangle, Scissor, ScreenVertex};
use std::path::PathBuf;

/// Where a failing image test writes the actual image (printed in the failure message).
pub fn save_actual(fb: &Framebuffer, name: &str) -> PathBuf {
    let dir = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join("actual");
    let _ = std::fs::create_dir_all(&dir);
    let path = dir.join(format!("{name}.png"));
    let _ = fb.save_png(&path);
    path
}

/// `../shared/models`, if present.
pub fn models_dir() -> Option<PathBuf> {
    let dir = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../shared/models");
    dir.is_dir().then_some(dir)
}

/// Deterministic pseudo-random numbers in `[0, 1)` (xorshift), so failures reproduce.
pub struct Rng(pub u64);

impl Rng {
    /// The next number in `[0, 1)`.
    pub fn next(&mut self) -> f32 {
        self.0 ^= self.0 << 13;
        self.0 ^= self.0 >> 7;
        self.0 ^= self.0 << 17;
        (self.0 >> 40) as f32 / (1u64 << 24) as f32
    }
}

/// An additive count buffer (dEQP style): how many of `tris` (screen space) cover each
/// pixel of a `w × h` image, through the renderer's own scanline walk.
pub fn coverage_counts(tris: &[[ScreenVertex<0>; 3]], w: usize, h: usize) -> Vec<u32> {
    let mut count = vec![0u32; w * h];
    let scissor = Scissor {
        width: w,
        row0: 0,
        row1: h,
    };
    for t in tris {
        scan_triangle(t, scissor, |_, j, i0, i1| {
            for c in &mut count[j * w + i0..j * w + i1] {
                *c += 1;
            }
        });
    }
    count
}
