//! An OBJ viewer: the model framed to fill the view (`Mesh::normalized`), lit like the
//! seed scene and turning by elapsed time in a window; F / G / P switch the shading
//! mode, Esc closes it. With `--png out.png` it renders one frame headlessly instead and
//! writes it there (no display needed); `--frame F` turns the model by `F · 3°` about the
//! vertical first (as the seed scene's frame `F`).
//!
//! ```text
//! cargo run --release --example obj_viewer -- [model.obj] [--mode M] [--frame F] [--png out.png]
//! ```
//!
//! The model defaults to `../shared/models/spot.obj` beside this crate.

use minifb::{Key, KeyRepeat, Window, WindowOptions};
use phong_raster::prelude::*;
use std::error::Error;
use std::process::ExitCode;
use std::time::Instant;

const DEFAULT_MODEL: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/../shared/models/spot.obj");
const USAGE: &str = "usage: obj_viewer [model.obj] [--mode flat|gouraud|phong] [--frame F] [--png out.png]";

fn main() -> ExitCode {
    match run() {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("obj_viewer: {e}");
            ExitCode::FAILURE
        }
    }
}

fn run() -> Result<(), Box<dyn Error>> {
    let (mut model, mut png, mut mode, mut frame) = (None, None, ShadingMode::Gouraud, 0.0);
    let mut args = std::env::args().skip(1);
    while let Some(arg) = args.next() {
        match arg.as_str() {
            "--png" => png = Some(args.next().ok_or(USAGE)?),
            "--mode" => mode = args.next().ok_or(USAGE)?.parse()?,
            "--frame" => frame = args.next().ok_or(USAGE)?.parse()?,
            "-h" | "--help" => {
                println!("{USAGE}");
                return Ok(());
            }
            _ if arg.starts_with('-') || model.is_some() => return Err(format!("{arg:?}: {USAGE}").into()),
            _ => model = Some(arg),
        }
    }
    let path = model.unwrap_or_else(|| DEFAULT_MODEL.into());
    // The error names the file (and the line, for a malformed one).
    let mesh = Mesh::from_obj_file(&path)?.normalized();
    let triangles = mesh.triangles().len();
    let opts = SceneOptions {
        mode,
        frame,
        ..Default::default()
    };
    // The seed scene's camera, light and spin, around the model.
    let (mut world, model) = scene::model(mesh, &opts);
    let (w, h) = (640, 480);
    let mut fb = Framebuffer::new(w, h)?;
    let mut renderer = Renderer::new();

    if let Some(out) = png {
        let stats = renderer.render(&mut world, &mut fb)?;
        fb.save_png(&out)?;
        println!(
            "obj_viewer: {path}: {triangles} triangles, {mode}, {} pixels written: {out}",
            stats.pixels_written
        );
        return Ok(());
    }

    if cfg!(all(unix, not(target_os = "macos"))) && std::env::var_os("DISPLAY").is_none_or(|d| d.is_empty()) {
        return Err(
            "cannot open a window: DISPLAY is not set (use --png out.png to render headlessly)".into(),
        );
    }
    let mut window = Window::new("obj viewer", w as usize, h as usize, WindowOptions::default())
        .map_err(|e| format!("cannot open a window: {e} (use --png out.png to render headlessly)"))?;
    window.set_target_fps(60);
    println!("obj_viewer: {path}: {triangles} triangles; F / G / P: flat / Gouraud / Phong, Esc quits");

    let mut last = Instant::now();
    while window.is_open() && !window.is_key_down(Key::Escape) {
        for key in window.get_keys_pressed(KeyRepeat::No) {
            let pick = match key {
                Key::F => ShadingMode::Flat,
                Key::G => ShadingMode::Gouraud,
                Key::P => ShadingMode::Phong,
                _ => continue,
            };
            *world.get::<&mut ShadingMode>(model)? = pick;
        }
        let now = Instant::now();
        renderer.frame(&mut world, (now - last).as_secs_f32(), &mut fb)?;
        last = now;
        let mode = *world.get::<&ShadingMode>(model)?;
        window.set_title(&format!(
            "obj viewer: {triangles} triangles, {mode} (F / G / P, Esc)"
        ));
        window.update_with_buffer(fb.color(), w as usize, h as usize)?;
    }
    Ok(())
}
