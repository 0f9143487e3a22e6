//! A headless frame test: render the seed scene into an offscreen framebuffer, read
//! pixels back and check them against what the Phong model says they must be. No window,
//! no files: exits 0 when every check holds, and panics (exit code 101) when one fails.
//!
//! `cargo run --release --example headless_frame`

use phong_raster::prelude::*;

fn main() {
    let (w, h) = (320, 240);
    let opts = SceneOptions {
        mode: ShadingMode::Phong,
        ..Default::default()
    };
    let (mut world, _sphere) = scene::seed(128, 64, &opts).expect("the seed scene");
    let mut fb = Framebuffer::new(w, h).expect("a framebuffer");
    let stats = Renderer::new().render(&mut world, &mut fb).expect("a frame");

    // The sphere (radius 1) spans 80 % of the smaller side: radius 96 px, centred.
    let radius = 0.8 * h as f32 / 2.0;
    let (cx, cy) = (w / 2, h / 2);
    assert_eq!(fb.pixel(0, 0), Some(0), "the corner is background (black)");
    assert_eq!(
        fb.pixel(cx + 100, cy),
        Some(0),
        "outside the sphere is background"
    );
    assert_ne!(fb.pixel(cx + 90, cy), Some(0), "inside the sphere is drawn");
    let disc = std::f32::consts::PI * radius * radius;
    let covered = stats.pixels_written as f32;
    assert!(
        (covered - disc).abs() < 0.01 * disc,
        "{covered} pixels written, the disc has {disc}"
    );

    // The pixel in the middle, lit by the Phong model in the renderer's conventions: the
    // normal is the unit sphere's at the pixel's centre, the viewer looks along -Z
    // (orthographic), the light comes from L = normalize(-1, 1, 1), white, intensity 1,
    // under a white ambient light; the material is the lecture's (cyan, ka 0.4, kd 0.6,
    // ks 0.7, n 4, white highlights).
    let m = Material::default();
    let l = Vec3::new(-1.0, 1.0, 1.0).normalize();
    let (x, y) = (0.5 / radius, -0.5 / radius); // the centre of pixel (cx, cy)
    let n = Vec3::new(x, y, (1.0 - x * x - y * y).sqrt());
    let r = 2.0 * n.dot(l) * n - l;
    let spec = m.ks * r.dot(Vec3::Z).max(0.0).powf(m.shininess);
    let expect = m.color * (m.ka + m.kd * n.dot(l)) + m.specular * spec;
    // Stored as round(255 c) per channel after clamping to [0, 1].
    let expect = expect
        .to_array()
        .map(|c| (c.clamp(0.0, 1.0) * 255.0).round() as i32);
    let got = fb.rgb(cx, cy).unwrap().map(i32::from);
    for ch in 0..3 {
        assert!(
            (got[ch] - expect[ch]).abs() <= 1,
            "centre pixel {got:?}, the model gives {expect:?}"
        );
    }

    // The highlight is where N halves L and V: up and to the left of the centre, and
    // saturated (green and blue clamp at 255; red is the white highlight alone).
    let brightest = (0..w * h)
        .max_by_key(|&k| {
            let [r, g, b] = fb.rgb(k % w, k / w).unwrap();
            (u32::from(r), u32::from(g) + u32::from(b))
        })
        .unwrap();
    let (bx, by) = (brightest % w, brightest / w);
    let half = (l + Vec3::Z).normalize();
    let (hx, hy) = (cx as f32 + half.x * radius, cy as f32 - half.y * radius);
    assert!(
        (bx as f32 + 0.5 - hx).abs() < 3.0 && (by as f32 + 0.5 - hy).abs() < 3.0,
        "the highlight is at ({bx}, {by}), the model puts it at ({hx:.1}, {hy:.1})"
    );
    assert_eq!(
        fb.rgb(bx, by).unwrap()[1..],
        [255, 255],
        "the highlight saturates"
    );

    println!(
        "headless_frame: ok: {} pixels of {}x{}, centre {got:?} (model {expect:?}), highlight at ({bx}, {by})",
        stats.pixels_written, w, h
    );
}
