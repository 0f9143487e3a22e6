//! The README's anti-aliasing pictures: the seed scene (640x480, Gouraud, 128x64) at 1, 4
//! and 16 samples per pixel, a 48x32 crop of the silhouette enlarged 8 times (nearest
//! neighbour, so every pixel shows), side by side in one PNG.
//!
//! ```sh
//! cargo run --release --example aa_crop -- assets/aa-crop.png
//! ```

use phong_raster::prelude::*;

const CROP: (u32, u32, u32, u32) = (160, 88, 48, 32); // x, y, width, height
const ZOOM: u32 = 8;
const GAP: u32 = 8;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let out = std::env::args().nth(1).unwrap_or_else(|| "aa-crop.png".into());
    let counts = [Samples::X1, Samples::X4, Samples::X16];
    let (cx, cy, cw, ch) = CROP;
    let (tile_w, tile_h) = (cw * ZOOM, ch * ZOOM);
    let width = counts.len() as u32 * tile_w + (counts.len() as u32 - 1) * GAP;
    let mut img = image::RgbImage::from_pixel(width, tile_h, image::Rgb([255, 255, 255]));
    for (k, &samples) in counts.iter().enumerate() {
        let opts = SceneOptions {
            mode: ShadingMode::Gouraud,
            frame: 0.0,
            ..Default::default()
        };
        let (mut world, _) = scene::seed(128, 64, &opts)?;
        let mut fb = Framebuffer::new(640, 480)?;
        Renderer::builder()
            .antialiasing(samples)
            .build()?
            .render(&mut world, &mut fb)?;
        let x0 = k as u32 * (tile_w + GAP);
        for y in 0..tile_h {
            for x in 0..tile_w {
                let [r, g, b] = fb
                    .rgb(cx + x / ZOOM, cy + y / ZOOM)
                    .ok_or("crop outside the image")?;
                img.put_pixel(x0 + x, y, image::Rgb([r, g, b]));
            }
        }
    }
    img.save(&out)?;
    println!("wrote {out}: 1, 4 and 16 samples, {cw}x{ch} pixels at ({cx}, {cy}) enlarged {ZOOM}x");
    Ok(())
}
