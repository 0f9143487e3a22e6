//! The window, end to end: the built binary opens a real window, shows 60 frames, saves
//! the last one, and the PNG must equal the same frame rendered headlessly through the
//! library, pixel for pixel.
//!
//! Needs an X server: without `DISPLAY` the display tests print a skip note and pass,
//! unless `PHONG_RASTER_REQUIRE_DISPLAY=1` (CI sets it and runs Xvfb), when they fail.
//!
//! A frame that differs writes the actual, expected and diff images (named in the failure).
#![cfg(feature = "window")]

mod common;

use phong_raster::prelude::*;
use phong_raster::testing::{check_frame, load_png, Tolerance};
use std::path::{Path, PathBuf};
use std::process::{Command, Output, Stdio};
use std::time::{Duration, Instant};

const BIN: &str = env!("CARGO_BIN_EXE_phong-raster");
const FRAMES: u64 = 60;
/// `--frames N` shows seed frames 0 ..= N−1 and saves the last.
const SAVED_SEED_FRAME: f64 = (FRAMES - 1) as f64;

/// Runs the binary with `args`, killing it if it takes longer than `limit`.
fn run(cmd: &mut Command, limit: Duration) -> Output {
    let mut child = cmd
        .stdin(Stdio::null())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("the binary starts");
    let start = Instant::now();
    while child.try_wait().expect("wait").is_none() {
        if start.elapsed() > limit {
            let _ = child.kill();
            let out = child.wait_with_output().expect("output");
            panic!(
                "{cmd:?} did not finish in {limit:?}; stderr:\n{}",
                String::from_utf8_lossy(&out.stderr)
            );
        }
        std::thread::sleep(Duration::from_millis(20));
    }
    child.wait_with_output().expect("output")
}

fn temp_png(name: &str) -> PathBuf {
    std::env::temp_dir().join(format!("phong-raster-window-{}-{name}.png", std::process::id()))
}

/// The seed frame rendered headlessly through the library.
fn headless(mode: ShadingMode, width: u32, height: u32, frame: f64) -> Framebuffer {
    let opts = SceneOptions {
        mode,
        frame,
        ..Default::default()
    };
    let (mut world, _) = scene::seed(128, 64, &opts).expect("seed scene");
    let mut fb = Framebuffer::new(width, height).expect("framebuffer");
    Renderer::new().render(&mut world, &mut fb).expect("render");
    fb
}

/// The PNG the window saved equals `expect`, pixel for pixel (of the same size, an opaque
/// 8-bit image); on failure the actual, expected and diff images are written (`name`).
fn assert_same(png: &Path, expect: &Framebuffer, name: &str, log: &str) {
    let got = load_png(png).unwrap_or_else(|e| panic!("{e}; the window printed: {log}"));
    let at = common::artefacts("window", name);
    if let Err(failure) = check_frame(&got, expect, &Tolerance::exact(), at) {
        panic!(
            "{}: differs from the headless render: {failure}\nthe window printed: {log}",
            png.display()
        );
    }
    // The frame is not trivially empty: the sphere is there.
    assert!(expect.color().iter().any(|&c| c & 0x00ff_ffff != 0));
}

fn screenshot_matches_headless(mode: ShadingMode) {
    let test = format!("screenshot_matches_headless({mode})");
    if !common::have_display(&test) {
        return;
    }
    let (w, h) = (320, 240);
    let png = temp_png(mode.name());
    let _ = std::fs::remove_file(&png);
    let out = run(
        Command::new(BIN)
            .args(["--frames", &FRAMES.to_string(), "--screenshot"])
            .arg(&png)
            .args(["--size", &format!("{w}x{h}"), "--mode", mode.name()]),
        Duration::from_secs(120),
    );
    let stderr = String::from_utf8_lossy(&out.stderr);
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(
        out.status.success(),
        "{test}: exit {:?}, stdout:\n{stdout}\nstderr:\n{stderr}",
        out.status
    );
    assert!(!stderr.contains("panicked"), "{stderr}");
    let expect = headless(mode, w, h, SAVED_SEED_FRAME);
    assert_same(&png, &expect, &format!("screenshot-{mode}"), &stdout);
    // And not the frame after it: the window counts frames from seed frame 0.
    assert!(common::frames_differ(
        &expect,
        &headless(mode, w, h, SAVED_SEED_FRAME + 1.0)
    ));
    std::fs::remove_file(&png).ok();
}

#[test]
fn gouraud_screenshot_matches_the_headless_render() {
    screenshot_matches_headless(ShadingMode::Gouraud);
}

#[test]
fn phong_screenshot_matches_the_headless_render() {
    screenshot_matches_headless(ShadingMode::Phong);
}

fn assert_clear_failure(out: &Output) {
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(!out.status.success(), "exit {:?}, stderr:\n{stderr}", out.status);
    assert!(stderr.contains("cannot open a window"), "{stderr}");
    assert!(
        stderr.contains("render"),
        "the message should point to `render`: {stderr}"
    );
    assert!(!stderr.contains("panicked"), "{stderr}");
}

#[test]
fn without_a_display_it_says_so_and_fails() {
    let png = temp_png("nodisplay");
    let out = run(
        Command::new(BIN)
            .env_remove("DISPLAY")
            .env_remove("WAYLAND_DISPLAY")
            .args(["--frames", "1", "--screenshot"])
            .arg(&png),
        Duration::from_secs(30),
    );
    assert_clear_failure(&out);
    assert!(String::from_utf8_lossy(&out.stderr).contains("DISPLAY is not set"));
    assert!(!png.exists());
}

#[test]
fn an_unreachable_display_is_an_error_not_a_panic() {
    let out = run(
        Command::new(BIN).env("DISPLAY", ":64999").args(["--frames", "1"]),
        Duration::from_secs(30),
    );
    assert_clear_failure(&out);
}

/// What the window does frame after frame (one world, renderer and framebuffer reused,
/// the rotation set to each seed frame in turn) ends on the same image as one fresh
/// render of the last frame: nothing carries over from frame to frame. Needs no display.
#[test]
fn reused_state_gives_the_fresh_frame() {
    let (w, h) = (160, 120);
    for mode in ShadingMode::ALL {
        let opts = SceneOptions {
            mode,
            ..Default::default()
        };
        let (mut world, e) = scene::seed(128, 64, &opts).expect("seed scene");
        let mut fb = Framebuffer::new(w, h).expect("framebuffer");
        let mut renderer = Renderer::new();
        for k in 0..FRAMES {
            world.get::<&mut Transform>(e).expect("transform").rotation = scene::seed_rotation(k as f64);
            renderer.render(&mut world, &mut fb).expect("render");
        }
        let at = common::artefacts("window", &format!("reused-{mode}"));
        let fresh = headless(mode, w, h, SAVED_SEED_FRAME);
        if let Err(failure) = check_frame(&fb, &fresh, &Tolerance::exact(), at) {
            panic!("{mode}: frame {SAVED_SEED_FRAME} after {FRAMES} frames differs from a fresh render: {failure}");
        }
    }
}
