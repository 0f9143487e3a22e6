//! The window with scene files and the camera options: `--frames N --screenshot` saves
//! frame N−1 of the scene's animation, equal pixel for pixel to `render --frame N-1`
//! of the same options.
//!
//! Needs an X server: without `DISPLAY` the tests print a skip note and pass, unless
//! `PHONG_RASTER_REQUIRE_DISPLAY=1` (CI sets it and runs Xvfb), when they fail.
#![cfg(feature = "window")]

mod common;

use std::path::PathBuf;
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

const BIN: &str = env!("CARGO_BIN_EXE_phong-raster");

fn temp(name: &str) -> PathBuf {
    let dir = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join("window_scenes");
    std::fs::create_dir_all(&dir).unwrap();
    dir.join(name)
}

/// Runs the binary, killing it after two minutes.
fn run(args: &[String]) -> String {
    let mut child = Command::new(BIN)
        .args(args)
        .stdin(Stdio::null())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let start = Instant::now();
    while child.try_wait().unwrap().is_none() {
        if start.elapsed() > Duration::from_secs(120) {
            let _ = child.kill();
            panic!("{args:?} did not finish");
        }
        std::thread::sleep(Duration::from_millis(20));
    }
    let out = child.wait_with_output().unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr).into_owned();
    assert!(out.status.success(), "{args:?}: {stderr}");
    assert!(!stderr.contains("panicked"), "{stderr}");
    String::from_utf8_lossy(&out.stdout).into_owned() + &stderr
}

fn window_equals_render(test: &str, options: &[&str]) {
    if !common::have_display(test) {
        return;
    }
    let shot = temp(&format!("{test}-window.png"));
    let still = temp(&format!("{test}-render.png"));
    let owned = |v: &[&str]| v.iter().map(|s| s.to_string()).collect::<Vec<_>>();
    let mut window = owned(&["--frames", "30", "--screenshot", shot.to_str().unwrap()]);
    window.extend(owned(options));
    let log = run(&window);
    let mut render = owned(&["render", "--frame", "29", "--out", still.to_str().unwrap()]);
    render.extend(owned(options));
    run(&render);
    let a = image::open(&shot).unwrap().to_rgb8();
    let b = image::open(&still).unwrap().to_rgb8();
    assert_eq!(a.dimensions(), b.dimensions(), "{log}");
    assert!(
        a == b,
        "{test}: the window's frame 29 differs from render --frame 29; {log}"
    );
    assert!(b.pixels().any(|p| p.0 != [0, 0, 0]));
}

fn scene(name: &str) -> String {
    format!("{}/assets/scenes/{name}", env!("CARGO_MANIFEST_DIR"))
}

#[test]
fn the_three_modes_scene_in_the_window() {
    window_equals_render(
        "modes",
        &["--scene-file", &scene("modes.toml"), "--size", "480x120"],
    );
}

#[test]
fn the_seed_scene_file_in_the_window() {
    window_equals_render(
        "seed",
        &[
            "--scene-file",
            &scene("seed.toml"),
            "--size",
            "320x240",
            "--mode",
            "phong",
        ],
    );
}

#[test]
fn a_perspective_camera_and_point_light_in_the_window() {
    window_equals_render(
        "perspective",
        &[
            "--size",
            "320x240",
            "--perspective",
            "35",
            "--eye",
            "2,1.5,3",
            "--point-light",
            "1,2,2",
            "--background",
            "#102030",
        ],
    );
}

#[test]
fn the_textured_spot_scene_in_the_window() {
    // The textured Spot and a checkerboard sphere (issue 15); the model is one of the
    // shared models, which CI requires.
    if common::models_dir("the_textured_spot_scene_in_the_window").is_none() {
        return;
    }
    window_equals_render(
        "spot",
        &["--scene-file", &scene("spot.toml"), "--size", "320x200"],
    );
}
