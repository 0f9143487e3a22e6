//! The seed scene's sphere turning in a window, by elapsed time.
//!
//! `cargo run --release --example spinning_sphere` (Esc closes it)
//!
//! The renderer draws into an offscreen [`Framebuffer`]; showing it is the application's
//! business. Here minifb does: its buffers are `0x00RRGGBB` pixels, row by row, which is
//! exactly what `Framebuffer::color()` holds. Without a display it says so and exits 1.

use minifb::{Key, Window, WindowOptions};
use phong_raster::prelude::*;
use std::error::Error;
use std::process::ExitCode;
use std::time::Instant;

fn main() -> ExitCode {
    match run() {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("spinning_sphere: {e}");
            ExitCode::FAILURE
        }
    }
}

fn run() -> Result<(), Box<dyn Error>> {
    let (w, h) = (640, 480);
    // The seed scene's sphere carries a Spin: π rad/s about its Y axis.
    let opts = SceneOptions {
        mode: ShadingMode::Phong,
        ..Default::default()
    };
    let (mut world, _sphere) = scene::seed(128, 64, &opts)?;
    let mut fb = Framebuffer::new(w, h)?;
    let mut renderer = Renderer::new();

    if cfg!(all(unix, not(target_os = "macos"))) && std::env::var_os("DISPLAY").is_none_or(|d| d.is_empty()) {
        return Err("cannot open a window: DISPLAY is not set (try the headless_frame example)".into());
    }
    let mut window = Window::new(
        "spinning sphere (Esc quits)",
        w as usize,
        h as usize,
        WindowOptions::default(),
    )
    .map_err(|e| format!("cannot open a window: {e}"))?;
    window.set_target_fps(60);

    let mut last = Instant::now();
    while window.is_open() && !window.is_key_down(Key::Escape) {
        let now = Instant::now();
        renderer.frame(&mut world, (now - last).as_secs_f32(), &mut fb)?;
        last = now;
        window.update_with_buffer(fb.color(), w as usize, h as usize)?;
    }
    Ok(())
}
