//! `render --frames A..B`: a folder of PNG files, an animated PNG and an animated GIF,
//! each frame the scene's frame rendered on its own (deterministic), read back and
//! compared with the library's render.
#![cfg(feature = "cli")]

use phong_raster::prelude::*;
use phong_raster::scene::file;
use std::path::{Path, PathBuf};
use std::process::Command;

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

fn temp(name: &str) -> PathBuf {
    let dir = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join("animation");
    std::fs::create_dir_all(&dir).unwrap();
    let p = dir.join(name);
    let _ = std::fs::remove_dir_all(&p);
    let _ = std::fs::remove_file(&p);
    p
}

fn render_frames(scene: &str, size: &str, frames: &str, out: &Path) -> String {
    let o = Command::new(env!("CARGO_BIN_EXE_phong-raster"))
        .args(["render", "--scene-file"])
        .arg(root().join(scene))
        .args(["--size", size, "--frames", frames, "--out"])
        .arg(out)
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&o.stderr).into_owned();
    assert!(o.status.success(), "{stderr}");
    stderr
}

/// Frame `f` of the scene file rendered by the library, RGB.
fn expected(scene: &str, width: u32, height: u32, f: i64) -> Vec<u8> {
    let mut scene = file::load(root().join(scene)).unwrap();
    scene.set_frame(f as f64);
    let mut fb = Framebuffer::new(width, height).unwrap();
    scene
        .renderer_builder()
        .build()
        .unwrap()
        .render(&mut scene.world, &mut fb)
        .unwrap();
    fb.to_rgb8()
}

#[test]
fn a_folder_of_numbered_pngs() {
    let dir = temp("frames");
    let msg = render_frames("assets/scenes/modes.toml", "240x60", "5..=8", &dir);
    assert!(msg.contains("4 frames"), "{msg}");
    for f in 5..=8 {
        let img = image::open(dir.join(format!("frame-{f:04}.png")))
            .unwrap()
            .to_rgb8();
        assert_eq!(
            img.into_raw(),
            expected("assets/scenes/modes.toml", 240, 60, f),
            "frame {f}"
        );
    }
    assert!(!dir.join("frame-0004.png").exists() && !dir.join("frame-0009.png").exists());
}

#[test]
fn an_animated_png_holds_every_frame_exactly() {
    let out = temp("spin.png");
    render_frames("assets/scenes/seed.toml", "80x60", "0..6", &out);
    let decoder = png::Decoder::new(std::io::BufReader::new(std::fs::File::open(&out).unwrap()));
    let mut reader = decoder.read_info().unwrap();
    let actl = reader.info().animation_control.expect("an animated PNG");
    assert_eq!((actl.num_frames, actl.num_plays), (6, 0));
    let mut buf = vec![0; reader.output_buffer_size().unwrap()];
    for f in 0..6 {
        let info = reader.next_frame(&mut buf).unwrap();
        assert_eq!((info.width, info.height), (80, 60));
        let fc = reader.info().frame_control.unwrap();
        assert_eq!((fc.delay_num, fc.delay_den), (1000, 50_000), "50 frames a second");
        assert_eq!(
            &buf[..info.buffer_size()],
            &expected("assets/scenes/seed.toml", 80, 60, f)[..],
            "frame {f}"
        );
    }
}

#[test]
fn an_animated_gif_loops_and_stays_close_to_every_frame() {
    let out = temp("spin.gif");
    let (w, h) = (240u32, 60u32);
    render_frames("assets/scenes/modes.toml", &format!("{w}x{h}"), "0..12", &out);
    let mut options = gif::DecodeOptions::new();
    options.set_color_output(gif::ColorOutput::RGBA);
    let mut decoder = options.read_info(std::fs::File::open(&out).unwrap()).unwrap();
    assert_eq!((u32::from(decoder.width()), u32::from(decoder.height())), (w, h));
    // The frames are rectangles of changed pixels over the last: put them together.
    let mut canvas = vec![0u8; (w * h * 4) as usize];
    let mut f = 0;
    while let Some(frame) = decoder.read_next_frame().unwrap() {
        assert_eq!(frame.delay, 2, "50 frames a second, in hundredths");
        assert_eq!(frame.dispose, gif::DisposalMethod::Keep);
        let (left, top) = (u32::from(frame.left), u32::from(frame.top));
        for y in 0..u32::from(frame.height) {
            for x in 0..u32::from(frame.width) {
                let s = ((y * u32::from(frame.width) + x) * 4) as usize;
                let px = &frame.buffer[s..s + 4];
                if px[3] != 0 {
                    let d = (((top + y) * w + left + x) * 4) as usize;
                    canvas[d..d + 4].copy_from_slice(px);
                }
            }
        }
        let want = expected("assets/scenes/modes.toml", w, h, f);
        let mut worst = 0u8;
        let mut sum = 0u64;
        for (c, e) in canvas.chunks_exact(4).zip(want.chunks_exact(3)) {
            for k in 0..3 {
                let d = c[k].abs_diff(e[k]);
                worst = worst.max(d);
                sum += u64::from(d);
            }
        }
        let mean = sum as f64 / f64::from(w * h * 3);
        // 255 colours for the whole animation: close, not exact.
        assert!(
            worst <= 40 && mean < 1.5,
            "frame {f}: worst {worst}, mean {mean:.2}"
        );
        f += 1;
    }
    assert_eq!(f, 12);
    assert_eq!(decoder.repeat(), gif::Repeat::Infinite);
}

#[test]
fn bad_animation_options_are_errors() {
    let seed = root().join("assets/scenes/seed.toml");
    for (args, says) in [
        (vec!["--frames", "5..5"], "has no frames"),
        (vec!["--frames", "0..x"], "is not a frame range"),
        (
            vec!["--frames", "0..10", "--out", "spin.jpg"],
            "cannot write an animation as .jpg",
        ),
        (vec!["--frames", "0..10", "--frame", "3"], "cannot be used with"),
        (vec!["--frames", "0..2", "--fps", "0"], "not a finite number > 0"),
        (
            vec!["--frames", "0..2", "--out", "/nonexistent/dir/spin.gif"],
            "/nonexistent/dir/spin.gif",
        ),
    ] {
        let o = Command::new(env!("CARGO_BIN_EXE_phong-raster"))
            .args(["render", "--size", "16x16", "--scene-file"])
            .arg(&seed)
            .args(&args)
            .output()
            .unwrap();
        let stderr = String::from_utf8_lossy(&o.stderr);
        assert!(!o.status.success(), "{args:?}");
        assert!(stderr.contains(says), "{args:?}: {stderr}");
        assert!(!stderr.contains("panicked"), "{stderr}");
    }
}
