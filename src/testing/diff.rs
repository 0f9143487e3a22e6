//! The diff image: where two frames differ, at a glance.

use crate::framebuffer::{unpack, Framebuffer};

/// What the colours of a [`diff_image`] mean, for messages.
pub const DIFF_LEGEND: &str = "dim grey: equal; red: colour differs (brighter: more, 64 + 12 per step); \
     green: only the actual covers; blue: only the reference covers; magenta: outside one of the images";

/// An image of where `actual` and `reference` differ, of the larger width and height of the
/// two (so that references of another size still get one; the actual's size if that would
/// be beyond the framebuffer's limits), `background` telling covered
/// pixels (not the background) from uncovered ones:
///
/// * equal pixels: the reference's luminance at a quarter, a dim picture to find one's way;
/// * both cover, colours differ: red `min(255, 64 + 12·d)` with `d` the largest channel
///   difference in steps (a 1-step difference is plainly visible, 16 steps saturate);
/// * only the actual covers: green; only the reference covers: blue;
/// * outside one of the two images: magenta.
///
/// ```
/// use phong_raster::Framebuffer;
/// use phong_raster::testing::diff_image;
/// let a = Framebuffer::from_pixels(3, 1, &[0x808080, 0x808080, 0]).unwrap();
/// let b = Framebuffer::from_pixels(2, 1, &[0x808080, 0x808081]).unwrap();
/// let d = diff_image(&a, &b, 0);
/// assert_eq!(d.color(), &[0x202020, 0x4c0000, 0xff00ff]);
/// ```
pub fn diff_image(actual: &Framebuffer, reference: &Framebuffer, background: u32) -> Framebuffer {
    let (mut w, mut h) = (
        actual.width().max(reference.width()),
        actual.height().max(reference.height()),
    );
    if crate::framebuffer::check_size(w, h).is_err() {
        // Two thin images crossed (65536x1 and 1x65536): the actual's size.
        (w, h) = (actual.width(), actual.height());
    }
    let bg = background & 0x00ff_ffff;
    let mut out = vec![0u32; w as usize * h as usize];
    for y in 0..h {
        for x in 0..w {
            let c = match (actual.pixel(x, y), reference.pixel(x, y)) {
                (Some(a), Some(r)) => {
                    let (a, r) = (a & 0x00ff_ffff, r & 0x00ff_ffff);
                    match (a != bg, r != bg) {
                        (true, false) => 0x0000_ff00,
                        (false, true) => 0x0000_60ff,
                        _ if a == r => {
                            let [cr, cg, cb] = unpack(r).map(u32::from);
                            let y = (77 * cr + 150 * cg + 29 * cb) >> 10;
                            (y << 16) | (y << 8) | y
                        }
                        _ => {
                            let d = unpack(a)
                                .iter()
                                .zip(unpack(r))
                                .map(|(p, q)| u32::from(p.abs_diff(q)))
                                .max()
                                .unwrap_or(0);
                            (64 + 12 * d).min(255) << 16
                        }
                    }
                }
                _ => 0x00ff_00ff,
            };
            out[(y * w + x) as usize] = c;
        }
    }
    // The size is at most that of one of two valid framebuffers.
    Framebuffer::from_pixels(w, h, &out).unwrap_or_else(|_| actual.clone())
}
