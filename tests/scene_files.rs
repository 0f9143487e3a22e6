//! Scene files: the example scenes in `assets/scenes/` (`seed.toml` pixel for pixel the
//! built-in preset), every kind of bad input (an error naming file, line and column, a
//! non-zero exit, never a panic), the documented warnings, what the command line
//! overrides, and the extremes.
#![cfg(feature = "scene-file")]

mod common;

use phong_raster::prelude::*;
use phong_raster::scene::file::{self, Scene, SceneFileError};
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

const BIN: &str = env!("CARGO_BIN_EXE_phong-raster");

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

fn example(name: &str) -> PathBuf {
    root().join("assets/scenes").join(name)
}

fn data(name: &str) -> PathBuf {
    root().join("tests/data/scenes").join(name)
}

fn temp(name: &str) -> PathBuf {
    let dir = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join("scene_files");
    std::fs::create_dir_all(&dir).unwrap();
    dir.join(name)
}

fn render(world: &mut World, background: Vec3, width: u32, height: u32) -> Vec<u32> {
    let mut fb = Framebuffer::new(width, height).unwrap();
    Renderer::builder()
        .background(background)
        .build()
        .unwrap()
        .render(world, &mut fb)
        .unwrap();
    fb.color().to_vec()
}

fn render_scene(scene: &mut Scene) -> (Vec<u32>, u32, u32) {
    let (w, h) = scene.size.unwrap_or((640, 480));
    (render(&mut scene.world, scene.background, w, h), w, h)
}

fn run(args: &[&str]) -> Output {
    Command::new(BIN).args(args).output().expect("the binary runs")
}

fn png_rgb(path: &Path) -> (Vec<u8>, u32, u32) {
    let img = image::open(path)
        .unwrap_or_else(|e| panic!("{}: {e}", path.display()))
        .to_rgb8();
    let (w, h) = img.dimensions();
    (img.into_raw(), w, h)
}

fn rgb(c: u32) -> [u8; 3] {
    [(c >> 16) as u8, (c >> 8) as u8, c as u8]
}

// ---------------------------------------------------------------------------------------
// seed.toml is the preset
// ---------------------------------------------------------------------------------------

#[test]
fn seed_toml_renders_the_seed_preset_pixel_for_pixel() {
    let mut scene = file::load(example("seed.toml")).unwrap();
    assert!(scene.warnings.is_empty(), "{:?}", scene.warnings);
    assert_eq!(scene.size, Some((640, 480)));
    assert_eq!(scene.camera, scene::seed_camera());
    for mode in ShadingMode::ALL {
        scene.set_mode(mode);
        for frame in [0.0, 1.0, 2.0, 17.0, 59.0, 60.0, 119.0, 240.0, -3.0] {
            scene.set_frame(frame);
            let opts = SceneOptions {
                mode,
                frame,
                ..Default::default()
            };
            let (mut seed, sphere) = scene::seed(128, 64, &opts).unwrap();
            let want_rotation = seed.get::<&Transform>(sphere).unwrap().rotation;
            let got_rotation = scene
                .world
                .get::<&Transform>(scene.entities[0].entity)
                .unwrap()
                .rotation;
            assert_eq!(got_rotation, want_rotation, "{mode} frame {frame}");
            let want = render(&mut seed, Vec3::ZERO, 640, 480);
            let (got, _, _) = render_scene(&mut scene);
            let differ = want.iter().zip(&got).filter(|(a, b)| a != b).count();
            assert_eq!(differ, 0, "{mode} frame {frame}: {differ} pixels differ");
        }
    }
}

#[test]
fn seed_toml_through_the_command_line_equals_render() {
    for (mode, frame) in [("gouraud", "0"), ("phong", "37")] {
        let a = temp(&format!("preset-{mode}.png"));
        let b = temp(&format!("seed-toml-{mode}.png"));
        let out = run(&[
            "render",
            "--mode",
            mode,
            "--frame",
            frame,
            "--out",
            a.to_str().unwrap(),
        ]);
        assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
        let seed = example("seed.toml");
        let out = run(&[
            "render",
            "--scene-file",
            seed.to_str().unwrap(),
            "--mode",
            mode,
            "--frame",
            frame,
            "--out",
            b.to_str().unwrap(),
        ]);
        assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
        assert_eq!(png_rgb(&a), png_rgb(&b), "{mode} frame {frame}");
    }
}

#[test]
fn the_preset_as_a_scene_is_the_preset() {
    // What the command line draws without a scene file.
    for frame in [0.0, 5.0, 119.0] {
        let opts = SceneOptions {
            mode: ShadingMode::Phong,
            frame,
            ..Default::default()
        };
        let mut scene = Scene::seed(64, 32, &opts).unwrap();
        let (mut seed, _) = scene::seed(64, 32, &opts).unwrap();
        let (got, _, _) = render_scene(&mut scene);
        assert_eq!(got, render(&mut seed, Vec3::ZERO, 640, 480), "frame {frame}");
    }
}

// ---------------------------------------------------------------------------------------
// The example scenes
// ---------------------------------------------------------------------------------------

/// Renders `name` and compares it with its committed picture `assets/scenes/<name>.png`
/// (at most 0.1 % of the pixels more than 2 steps off, so that the picture in the README
/// shows what the file says).
fn matches_its_picture(name: &str) -> Scene {
    let mut scene = file::load(example(&format!("{name}.toml"))).unwrap_or_else(|e| panic!("{e}"));
    assert!(scene.warnings.is_empty(), "{name}: {:?}", scene.warnings);
    let (got, w, h) = render_scene(&mut scene);
    let (want, pw, ph) = png_rgb(&example(&format!("{name}.png")));
    assert_eq!((pw, ph), (w, h), "{name}: picture size");
    let off = got
        .iter()
        .zip(want.chunks_exact(3))
        .filter(|(c, p)| rgb(**c).iter().zip(p.iter()).any(|(a, b)| a.abs_diff(*b) > 2))
        .count();
    assert!(
        off as f64 <= 1e-3 * f64::from(w * h),
        "{name}: {off} pixels differ from assets/scenes/{name}.png"
    );
    scene
}

#[test]
fn the_seed_picture() {
    matches_its_picture("seed");
}

#[test]
fn the_three_modes_side_by_side() {
    let scene = matches_its_picture("modes");
    let modes: Vec<ShadingMode> = scene
        .entities
        .iter()
        .map(|e| *scene.world.get::<&ShadingMode>(e.entity).unwrap())
        .collect();
    assert_eq!(modes, ShadingMode::ALL.to_vec());
    assert_eq!(scene.world.query::<&Light>().iter().count(), 1);
    assert_eq!(scene.summary.meshes, 1, "the three spheres share one mesh");
}

#[test]
fn a_model_under_a_point_light_in_perspective() {
    // Skips without the shared models, but fails under CI (common::models_dir).
    let Some(models) = common::models_dir("a_model_under_a_point_light_in_perspective") else {
        return;
    };
    assert!(
        models.join("teapot.obj").is_file(),
        "{} has no teapot.obj",
        models.display()
    );
    let scene = matches_its_picture("teapot");
    assert!(matches!(scene.camera.projection, Projection::Perspective { .. }));
    let points = scene
        .world
        .query::<&Light>()
        .iter()
        .filter(|l| matches!(l.kind, LightKind::Point { .. }))
        .count();
    assert_eq!(points, 1);
}

#[test]
fn a_field_of_a_thousand_spheres_sharing_one_mesh() {
    let scene = matches_its_picture("field");
    assert_eq!(scene.summary.entities, 1000);
    assert_eq!((scene.summary.meshes, scene.summary.mesh_triangles), (1, 960));
    assert_eq!(scene.summary.triangles, 960_000);
    let meshes: Vec<*const Mesh> = scene
        .world
        .query::<&MeshRef>()
        .iter()
        .map(|m| std::sync::Arc::as_ptr(&m.0))
        .collect();
    assert_eq!(meshes.len(), 1000);
    assert!(meshes.iter().all(|&m| m == meshes[0]));
    // One mesh, and no handle to it but the entities'.
    let first = scene.world.get::<&MeshRef>(scene.entities[0].entity).unwrap();
    assert_eq!(std::sync::Arc::strong_count(&first.0), 1000);
}

/// The level-of-detail fields: the same 1000 spheres, standing still in `lod_field.toml`
/// and each turning about its own Y axis at 30°/s in `lod_field_moving.toml` (so the
/// renderer cannot reuse their per-vertex work), in the same places.
#[test]
fn the_level_of_detail_fields_are_one_field_still_and_turning() {
    let load = |name: &str| file::load(example(name)).unwrap_or_else(|e| panic!("{name}: {e}"));
    let (mut still, mut moving) = (load("lod_field.toml"), load("lod_field_moving.toml"));
    assert_eq!((still.summary.entities, moving.summary.entities), (1000, 1000));
    let transforms = |scene: &mut Scene, frame: f64| {
        scene.set_frame(frame);
        let mut t: Vec<Transform> = scene
            .entities
            .iter()
            .map(|e| *scene.world.get::<&Transform>(e.entity).unwrap())
            .collect();
        t.sort_by(|a, b| {
            a.translation
                .to_array()
                .partial_cmp(&b.translation.to_array())
                .unwrap()
        });
        t
    };
    let (s0, s1) = (transforms(&mut still, 0.0), transforms(&mut still, 60.0));
    let (m0, m1) = (transforms(&mut moving, 0.0), transforms(&mut moving, 60.0));
    for k in 0..1000 {
        assert_eq!(s0[k], s1[k], "a still sphere moved");
        assert_eq!(s0[k].translation, m0[k].translation);
        assert_eq!(
            m0[k].translation, m1[k].translation,
            "a turning sphere left its place"
        );
        // One second (frame 60) turns it by 30° about Y.
        let turn = m1[k].rotation * m0[k].rotation.inverse();
        let (axis, angle) = turn.to_axis_angle();
        assert!(
            (angle.to_degrees() - 30.0).abs() < 1e-3,
            "turned by {}°",
            angle.to_degrees()
        );
        assert!(axis.abs_diff_eq(Vec3::Y, 1e-5), "about {axis}");
    }
}

#[test]
fn equal_meshes_are_loaded_once() {
    let text = "[[light]]\ntowards = [0, 1, 1]\n\
                [mesh.a]\nsphere = [16, 8]\n[mesh.b]\nsphere = { slices = 16, stacks = 8 }\n\
                [[entity]]\nmesh = \"a\"\n[[entity]]\nmesh = \"b\"\ntranslation = [3, 0, 0]\n\
                [[entity]]\nmesh = { sphere = [16, 8] }\ntranslation = [-3, 0, 0]\n\
                [[entity]]\nmesh = { sphere = [16, 9] }\ntranslation = [0, 3, 0]\n\
                [[entity]]\nmesh = { obj = \"models/cube.obj\" }\ntranslation = [0, -3, 0]\n\
                [[entity]]\nmesh = { obj = \"models/../models/cube.obj\" }\ntranslation = [0, -6, 0]\n";
    let scene = file::parse(text, "shared.toml", &data("")).unwrap();
    // The sphere 16x8, the sphere 16x9 and the cube (3 parts, one mesh each, loaded once).
    assert_eq!(scene.summary.meshes, 3);
    assert_eq!(scene.summary.entities, 4 + 2 * 3);
    let ids: std::collections::BTreeSet<u64> =
        scene.world.query::<&MeshRef>().iter().map(|m| m.0.id()).collect();
    assert_eq!(ids.len(), 2 + 3);
}

#[test]
fn obj_paths_are_relative_to_the_scene_file() {
    let out = Command::new(BIN)
        .current_dir(std::env::temp_dir())
        .args(["render", "--scene-file"])
        .arg(data("cube.toml"))
        .arg("--out")
        .arg(temp("cube-elsewhere.png"))
        .output()
        .unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
}

#[test]
fn frames_are_independent_of_the_order_they_are_rendered_in() {
    let mut a = file::load(example("modes.toml")).unwrap();
    let mut b = file::load(example("modes.toml")).unwrap();
    a.set_frame(100.0);
    a.set_frame(7.0);
    b.set_frame(7.0);
    assert_eq!(render_scene(&mut a), render_scene(&mut b));
}

// ---------------------------------------------------------------------------------------
// Bad input
// ---------------------------------------------------------------------------------------

/// Every file of `tests/data/scenes/bad`, the line and column its error names, and a
/// part of what the message says was expected.
const BAD: &[(&str, usize, usize, &str)] = &[
    ("bad_number.toml", 3, 16, "invalid float"),
    ("camera_inside.toml", 8, 1, "is inside this sphere"),
    ("camera_inside_ellipsoid.toml", 7, 1, "is inside this sphere"),
    ("deep_nesting.toml", 1, 85, "max recursion depth"),
    ("duplicate_key.toml", 4, 1, "duplicate key"),
    ("empty.toml", 1, 1, "the scene has no entities"),
    ("empty_file.toml", 1, 1, "the scene has no entities"),
    (
        "eye_at_target.toml",
        3,
        10,
        "expected a target apart from the eye",
    ),
    ("fov.toml", 2, 7, "expected a field of view in degrees"),
    ("huge_grid.toml", 3, 8, "drawable entities"),
    ("infinite.toml", 3, 19, "expected a finite number >= 0, found inf"),
    ("light_not_table.toml", 1, 9, "invalid type: integer `3`"),
    (
        "malformed_mtl.toml",
        2,
        7,
        "bad.mtl:5: cannot read \"oops\" as a number in Kd",
    ),
    (
        "malformed_obj.toml",
        2,
        7,
        "bad_line.obj:4: cannot read face corner \"x\"",
    ),
    ("material_string.toml", 3, 12, "expected a material table"),
    ("missing_obj.toml", 5, 16, "no-such-model.obj"),
    ("mtl_on_sphere.toml", 2, 33, "`mtl` is for obj meshes only"),
    ("nan.toml", 3, 15, "expected a finite number, found nan"),
    ("near_far.toml", 3, 7, "expected 0 < near < far"),
    ("negative_scale.toml", 3, 9, "expected a scale factor > 0"),
    ("no_mesh.toml", 1, 1, "missing field `mesh`"),
    ("not_toml.toml", 1, 6, "key with no value, expected `=`"),
    ("not_utf8.toml", 1, 1, "not UTF-8 text"),
    ("overflowing_grid.toml", 1, 1, "position is not finite"),
    ("short_colour.toml", 3, 22, "expected an array of three numbers"),
    ("short_rotation.toml", 3, 12, "expected an array of three numbers"),
    (
        "sphere_and_obj.toml",
        3,
        7,
        "expected only one of `sphere` and `obj`",
    ),
    (
        "sphere_too_coarse.toml",
        2,
        19,
        "expected at least 3 slices and 2 stacks",
    ),
    ("sphere_too_fine.toml", 2, 19, "more than 16777216 vertices"),
    (
        "two_light_kinds.toml",
        3,
        12,
        "either directional (`towards`) or a point (`position`)",
    ),
    (
        "two_placements.toml",
        3,
        12,
        "placed either by eye, target and up or by position and rotation",
    ),
    (
        "two_projections.toml",
        3,
        15,
        "either perspective (`fov`) or orthographic (`half_extent`)",
    ),
    ("undefined_mesh.toml", 2, 8, "no mesh is called \"ball\""),
    (
        "unknown_key.toml",
        3,
        1,
        "unknown field `zoom`, expected one of `fov`",
    ),
    ("unknown_mode.toml", 3, 8, "expected a shading mode"),
    ("up_along_view.toml", 3, 6, "expected an up direction across it"),
    ("wrong_type.toml", 1, 11, "expected a colour"),
    ("zero_grid.toml", 3, 18, "expected a count of at least 1"),
    ("zero_light.toml", 2, 11, "a light's direction must not be zero"),
    ("zero_scale.toml", 3, 9, "expected a scale: a number > 0"),
    ("zero_size.toml", 1, 8, "the image size 0x480 is empty"),
    ("zero_spin_axis.toml", 3, 17, "a spin axis must not be zero"),
];

#[test]
fn every_bad_scene_file_names_file_line_column_and_what_was_expected() {
    let dir = data("bad");
    let mut files: Vec<String> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    files.sort();
    let listed: Vec<&str> = BAD.iter().map(|c| c.0).collect();
    assert_eq!(
        files, listed,
        "every file in tests/data/scenes/bad has a row in BAD"
    );
    for &(name, line, column, expected) in BAD {
        let path = dir.join(name);
        let e: SceneFileError = match file::load(&path) {
            Ok(s) => panic!("{name}: loaded: {}", s.summary),
            Err(e) => e,
        };
        let msg = e.to_string();
        let at = format!("{}:{line}:{column}: ", path.display());
        assert!(
            msg.starts_with(&at),
            "{name}: {msg}\n  expected it to start with {at}"
        );
        assert!(
            msg.contains(expected),
            "{name}: {msg}\n  expected it to say {expected:?}"
        );
        assert_eq!((e.line(), e.column()), (Some(line), Some(column)), "{name}");
    }
}

#[test]
fn every_bad_scene_file_fails_the_command_line_without_a_panic() {
    for &(name, line, column, _) in BAD {
        let path = data("bad").join(name);
        for args in [
            vec![
                "render",
                "--scene-file",
                path.to_str().unwrap(),
                "--out",
                "/nonexistent/x.png",
            ],
            vec![
                "bench",
                "--scene-file",
                path.to_str().unwrap(),
                "--frames",
                "1",
                "--warmup",
                "0",
            ],
        ] {
            let out = run(&args);
            let stderr = String::from_utf8_lossy(&out.stderr);
            assert_eq!(out.status.code(), Some(1), "{name} {args:?}: {stderr}");
            assert!(!stderr.contains("panicked"), "{name}: {stderr}");
            let at = format!("error: {}:{line}:{column}: ", path.display());
            assert!(stderr.starts_with(&at), "{name}: {stderr}");
        }
    }
}

#[test]
fn a_missing_scene_file_is_an_error_naming_it() {
    let e = file::load(data("no-such-scene.toml")).unwrap_err();
    assert!(matches!(e, SceneFileError::Io { .. }));
    assert!(
        e.to_string()
            .contains("no-such-scene.toml: cannot read the scene file"),
        "{e}"
    );
    let out = run(&["render", "--scene-file", "no-such-scene.toml"]);
    assert_eq!(out.status.code(), Some(1));
    // A folder is not a scene file either.
    assert!(matches!(file::load(data("bad")), Err(SceneFileError::Io { .. })));
}

#[test]
fn mutated_scene_files_never_panic_and_errors_point_into_the_file() {
    let text = std::fs::read_to_string(example("modes.toml")).unwrap();
    let lines = text.lines().count() + 1;
    let bytes = text.as_bytes();
    let mut rng = 0x2545_f491_4f6c_dd1du64;
    let mut next = || {
        rng ^= rng << 13;
        rng ^= rng >> 7;
        rng ^= rng << 17;
        rng
    };
    let replacements = b" \n=[]{}\",.-09xe#";
    let mut errors = 0;
    for _ in 0..3000 {
        let mut m = bytes.to_vec();
        for _ in 0..1 + next() % 3 {
            let i = (next() % m.len() as u64) as usize;
            m[i] = replacements[(next() % replacements.len() as u64) as usize];
        }
        let Ok(text) = String::from_utf8(m) else { continue };
        match file::parse(&text, "m.toml", &root()) {
            Ok(mut scene) => {
                // Whatever loads renders.
                let mut fb = Framebuffer::new(32, 8).unwrap();
                Renderer::new().render(&mut scene.world, &mut fb).unwrap();
            }
            Err(e) => {
                errors += 1;
                let line = e.line().unwrap();
                assert!((1..=lines).contains(&line), "{e}");
                assert!(e.to_string().starts_with("m.toml:"), "{e}");
            }
        }
    }
    assert!(errors > 500, "{errors}");
}

// ---------------------------------------------------------------------------------------
// Warnings
// ---------------------------------------------------------------------------------------

#[test]
fn documented_warnings() {
    let text = "[mesh.unused]\nsphere = [8, 4]\n\n[[entity]]\nmesh = { obj = \"models/missing_mtl.obj\" }\n";
    let scene = file::parse(text, "w.toml", &data("")).unwrap();
    let w: Vec<String> = scene.warnings.iter().map(|w| w.to_string()).collect();
    assert_eq!(w.len(), 3, "{w:?}");
    assert_eq!(
        w[0],
        "w.toml:1:1: the scene has no lights: only the ambient term shows"
    );
    assert!(
        w[1].starts_with("w.toml:5:16: ")
            && w[1].contains("missing_mtl.obj:3: cannot read the material library")
            && w[1].contains("no-such-library.mtl"),
        "{}",
        w[1]
    );
    assert_eq!(
        w[2],
        "w.toml:1:7: mesh \"unused\" is defined but no entity uses it; it is not loaded"
    );
    // The model is drawn in the default material.
    let m = *scene.world.get::<&Material>(scene.entities[0].entity).unwrap();
    assert_eq!(m, Material::default());
}

#[test]
fn the_command_line_prints_warnings_and_succeeds() {
    let out = run(&[
        "render",
        "--scene-file",
        data("missing_mtl.toml").to_str().unwrap(),
        "--out",
        temp("missing-mtl.png").to_str().unwrap(),
    ]);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "{stderr}");
    assert!(
        stderr.contains("warning: ") && stderr.contains("no-such-library.mtl"),
        "{stderr}"
    );
}

// ---------------------------------------------------------------------------------------
// The command line over a scene file
// ---------------------------------------------------------------------------------------

fn render_cli(name: &str, args: &[&str]) -> (Vec<u8>, u32, u32) {
    let out_path = temp(&format!("{name}.png"));
    let mut all = vec!["render"];
    all.extend_from_slice(args);
    all.extend_from_slice(&["--threads", "1", "--out", out_path.to_str().unwrap()]);
    let out = run(&all);
    assert!(
        out.status.success(),
        "{args:?}: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    png_rgb(&out_path)
}

fn lib_image(scene: &mut Scene, w: u32, h: u32) -> Vec<u8> {
    render(&mut scene.world, scene.background, w, h)
        .into_iter()
        .flat_map(rgb)
        .collect()
}

#[test]
fn options_override_the_file() {
    let modes = example("modes.toml");
    let modes = modes.to_str().unwrap();
    // Without options: the file's size and modes.
    let (img, w, h) = render_cli("modes-plain", &["--scene-file", modes]);
    let mut scene = file::load(modes).unwrap();
    assert_eq!((w, h), (960, 240));
    assert_eq!(img, lib_image(&mut scene, w, h));
    // --size, --mode, --slices/--stacks and the material for every entity.
    let (img, w, h) = render_cli(
        "modes-overridden",
        &[
            "--scene-file",
            modes,
            "--size",
            "480x120",
            "--mode",
            "phong",
            "--slices",
            "64",
            "--stacks",
            "32",
            "--color",
            "1,0.5,0",
            "--ks",
            "0.2",
        ],
    );
    assert_eq!((w, h), (480, 120));
    let mut scene = file::load(modes).unwrap();
    scene.set_mode(ShadingMode::Phong);
    scene.set_sphere_tessellation(64, 32).unwrap();
    scene.override_materials(&scene::MaterialOverride {
        color: Some(Vec3::new(1.0, 0.5, 0.0)),
        ks: Some(0.2),
        ..Default::default()
    });
    assert_eq!(img, lib_image(&mut scene, 480, 120));
    // --quality is a budget (issue 13): exact is --max-error 0.1.
    let (img, _, _) = render_cli("modes-draft", &["--scene-file", modes, "--quality", "exact"]);
    let mut scene = file::load(modes).unwrap();
    scene.set_mode(ShadingMode::Phong);
    scene.set_sphere_tessellation(256, 128).unwrap();
    phong_raster::lod::apply_budget(
        &mut scene.world,
        phong_raster::budget::Budget::new(0.1, 0.5).unwrap(),
    );
    assert_eq!(img, lib_image(&mut scene, 960, 240));
}

#[test]
fn camera_and_light_options() {
    // The seed's own camera and light given explicitly change nothing.
    let (plain, _, _) = render_cli("seed-plain", &["--size", "160x120"]);
    let (same, _, _) = render_cli(
        "seed-explicit",
        &[
            "--size",
            "160x120",
            "--orthographic",
            "1.25",
            "--eye",
            "0,0,10",
            "--target",
            "0,0,0",
            "--light",
            "-1,1,1",
        ],
    );
    assert_eq!(plain, same);
    // Perspective, a point light and a background, against the library.
    let (img, _, _) = render_cli(
        "seed-perspective",
        &[
            "--size",
            "160x120",
            "--perspective",
            "30",
            "--eye",
            "3,2,4",
            "--point-light",
            "2,3,3",
            "--light",
            "0,1,0",
            "--background",
            "0.2,0.2,0.2",
            "--ambient",
            "0.5,0.5,0.5",
        ],
    );
    let opts = SceneOptions::default();
    let mut scene = Scene::seed(128, 64, &opts).unwrap();
    let camera = Camera::perspective(30f32.to_radians()).look_at(DVec3::new(3.0, 2.0, 4.0), DVec3::ZERO);
    scene.set_camera(camera);
    let lights: Vec<Entity> = scene
        .world
        .query::<(Entity, &Light)>()
        .iter()
        .map(|(e, _)| e)
        .collect();
    for e in lights {
        scene.world.despawn(e).unwrap();
    }
    scene.world.spawn((Light::directional(Vec3::Y),));
    scene.world.spawn((Light::point(DVec3::new(2.0, 3.0, 3.0)),));
    scene.world.spawn((Ambient(Vec3::splat(0.5)),));
    scene.background = Vec3::splat(0.2);
    assert_eq!(img, lib_image(&mut scene, 160, 120));
    assert_eq!(&img[..3], &[51, 51, 51], "the background");
    assert_ne!(img, plain);
    // The same options apply to a scene file.
    let (a, _, _) = render_cli(
        "modes-camera",
        &[
            "--scene-file",
            example("modes.toml").to_str().unwrap(),
            "--perspective",
            "60",
            "--eye",
            "0,4,8",
        ],
    );
    let (b, _, _) = render_cli(
        "modes-camera-plain",
        &["--scene-file", example("modes.toml").to_str().unwrap()],
    );
    assert_ne!(a, b);
}

#[test]
fn an_empty_picture_comes_with_its_reason() {
    let flat = temp("collinear.obj");
    std::fs::write(&flat, "v 0 0 0\nv 1 0 0\nv 2 0 0\nf 1 2 3\n").unwrap();
    let out_path = temp("empty.png");
    let out = out_path.to_str().unwrap();
    for (args, says) in [
        (vec!["--obj", flat.to_str().unwrap()], Some("zero area")),
        (
            vec!["--eye", "0,0,101"],
            Some("outside the view volume (depth from 0.1 to 100"),
        ),
        (vec!["--eye", "0,0,99"], None),
    ] {
        let mut all = vec!["render", "--size", "64x48", "--out", out];
        all.extend_from_slice(&args);
        let o = run(&all);
        let stderr = String::from_utf8_lossy(&o.stderr);
        assert!(o.status.success(), "{args:?}: {stderr}");
        let (pixels, _, _) = png_rgb(&out_path);
        match says {
            Some(says) => {
                assert!(pixels.iter().all(|&c| c == 0), "{args:?}");
                assert!(
                    stderr.contains("warning: nothing was drawn"),
                    "{args:?}: {stderr}"
                );
                assert!(stderr.contains(says), "{args:?}: {stderr}");
            }
            None => {
                assert!(pixels.iter().any(|&c| c != 0), "{args:?}");
                assert!(!stderr.contains("nothing was drawn"), "{args:?}: {stderr}");
            }
        }
    }
    // An output named for another format is still a PNG, and says so.
    let jpg = temp("named.jpg");
    let o = run(&["render", "--size", "8x8", "--out", jpg.to_str().unwrap()]);
    assert!(String::from_utf8_lossy(&o.stderr).contains("is written as a PNG image"));
    assert_eq!(&std::fs::read(&jpg).unwrap()[1..4], b"PNG");
}

#[test]
fn bad_camera_and_light_options_are_errors() {
    for (args, says) in [
        (vec!["--eye", "0,0,0.5"], "inside a sphere"),
        (vec!["--eye", "1,1,1", "--target", "1,1,1"], "same point"),
        (
            vec!["--eye", "0,5,0", "--up", "0,1,0"],
            "along the view direction",
        ),
        (vec!["--light", "0,0,0"], "must not be zero"),
        (vec!["--perspective", "180"], "field of view"),
        (vec!["--perspective", "1e-45"], "at least 5.7e-11"),
        (vec!["--orthographic", "1e-20"], "at least 1e-12"),
        (vec!["--ka", "-1"], "must be a finite number >= 0, got -1"),
        (vec!["--threads", "-1"], "not in 0..=256"),
        (
            vec!["--perspective", "40", "--orthographic", "1"],
            "cannot be used with",
        ),
        (vec!["--eye", "1,2"], "expected x,y,z"),
        (vec!["--light", "nan,1,1"], "not a finite number"),
        (vec!["--background", "2,0,0"], "[0, 1]"),
        (
            vec!["--scene-file", "x.toml", "--obj", "y.obj"],
            "cannot be used with",
        ),
    ] {
        let mut all = vec!["render", "--out", "/nonexistent/x.png"];
        all.extend_from_slice(&args);
        let out = run(&all);
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert!(!out.status.success(), "{args:?}");
        assert!(stderr.contains(says), "{args:?}: {stderr}");
        assert!(!stderr.contains("panicked"), "{args:?}: {stderr}");
    }
}

// ---------------------------------------------------------------------------------------
// Extremes
// ---------------------------------------------------------------------------------------

#[test]
fn ten_thousand_lights_render() {
    let mut text = String::from("[[entity]]\nmesh = { sphere = [16, 8] }\nmode = \"gouraud\"\n");
    for i in 0..10_000 {
        text.push_str(&format!(
            "[[light]]\ntowards = [{}, 1, 1]\nintensity = 0.0001\n",
            f64::from(i % 9) - 4.0
        ));
    }
    let mut scene = file::parse(&text, "lights.toml", &root()).unwrap();
    assert_eq!(scene.summary.lights, 10_000);
    let img = render(&mut scene.world, Vec3::ZERO, 64, 48);
    assert!(img[24 * 64 + 32] != 0);
}

#[test]
fn very_long_and_very_short_light_directions_are_directions() {
    // |d|² overflows (or underflows) f32 for these, which once read as a zero direction.
    let image = |towards: &str| {
        let text = format!("[[light]]\ntowards = {towards}\n[[entity]]\nmesh = {{ sphere = [16, 8] }}\n");
        let mut scene = file::parse(&text, "light.toml", &root()).unwrap();
        render(&mut scene.world, Vec3::ZERO, 64, 48)
    };
    let (diagonal, flat) = (image("[1, 1, 1]"), image("[1, 1, 0]"));
    assert_ne!(diagonal, flat);
    assert_eq!(image("[1e38, 1e38, 1e38]"), diagonal);
    assert_eq!(image("[1e300, 1e300, 1e300]"), diagonal);
    assert_eq!(image("[1e-30, 1e-30, 0]"), flat);
    assert_eq!(image("[1e-300, 1e-300, 0]"), flat);
    let cli = |name: &str, light: &str| render_cli(name, &["--size", "64x48", "--light", light]);
    let unit = cli("light-unit", "1,1,1");
    assert_eq!(cli("light-long", "1e20,1e20,1e20"), unit);
    assert_eq!(cli("light-huge", "1e300,1e300,1e300"), unit);
    assert_eq!(cli("light-short", "1e-30,0,1e-30"), cli("light-unit-xz", "1,0,1"));
}

#[test]
fn a_million_entities_render() {
    let text = "[camera]\nfov = 60\neye = [0, 800, 800]\nfar = 5000\n[[light]]\ntowards = [0, 1, 1]\n\
                [[entity]]\nmesh = { sphere = [3, 2] }\ngrid = { count = [1000, 1, 1000], spacing = [1, 0, 1] }\n";
    let mut scene = file::parse(text, "million.toml", &root()).unwrap();
    assert_eq!(scene.summary.entities, 1_000_000);
    assert_eq!(scene.summary.meshes, 1);
    let mut fb = Framebuffer::new(64, 48).unwrap();
    let stats = Renderer::builder()
        .threads(2)
        .build()
        .unwrap()
        .render(&mut scene.world, &mut fb)
        .unwrap();
    assert_eq!(stats.entities, 1_000_000);
    assert!(stats.pixels_written > 0);
}

#[test]
fn too_big_scenes_say_why() {
    // Past the entity limit.
    let text =
        "[[entity]]\nmesh = { sphere = [3, 2] }\ngrid = { count = [2000, 1, 2000], spacing = [1, 0, 1] }\n";
    let e = file::parse(text, "big.toml", &root()).unwrap_err();
    assert!(
        e.to_string()
            .starts_with("big.toml:3:8: the scene has more than 2000000"),
        "{e}"
    );
    // Past the working memory: 100 000 spheres of 512x256.
    let text = "[[entity]]\nmesh = { sphere = [512, 256] }\ngrid = { count = [100, 1, 1000], spacing = [3, 0, 3] }\n";
    let e = file::parse(text, "big.toml", &root()).unwrap_err();
    assert!(
        e.to_string()
            .starts_with("big.toml:1:1: the scene is too big to draw"),
        "{e}"
    );
    assert!(e.to_string().contains("GiB"), "{e}");
    // A zero-area image from the command line.
    let out = run(&[
        "render",
        "--scene-file",
        example("seed.toml").to_str().unwrap(),
        "--size",
        "0x0",
    ]);
    assert!(String::from_utf8_lossy(&out.stderr).contains("empty"));
    assert!(!out.status.success());
}

/// Issue 13: `[budget]` puts an error budget in the world; an entity's own `mode` stays
/// fixed under it, the others' modes and every sphere's tessellation are chosen; a budget
/// of 0, NaN or infinity is an error at its line.
#[test]
fn a_budget_table() {
    use phong_raster::lod::Detail;
    let text = "size = [320, 240]\n[[entity]]\nmesh = { sphere = [128, 64] }\ntranslation = [-0.6, 0, 0]\nscale = 0.5\nmode = \"flat\"\n[[entity]]\nmesh = { sphere = [128, 64] }\ntranslation = [0.6, 0, 0]\nscale = 0.5\n[budget]\nmax_error = 3\n";
    let mut scene = file::parse(text, "b.toml", &data("")).unwrap();
    let budget = phong_raster::lod::world_budget(&scene.world).unwrap();
    assert_eq!((budget.max_error(), budget.max_silhouette()), (3.0, 0.5));
    let mut fb = Framebuffer::new(320, 240).unwrap();
    Renderer::new().render(&mut scene.world, &mut fb).unwrap();
    let chosen: Vec<_> = scene
        .entities
        .iter()
        .map(|e| scene.world.get::<&Detail>(e.entity).unwrap().chosen().unwrap())
        .collect();
    assert_eq!(chosen[0].0, ShadingMode::Flat, "{chosen:?}");
    assert!(chosen.iter().all(|c| c.1 < 128), "{chosen:?}");
    for bad in ["0", "-1", "nan", "inf"] {
        let text = format!("[[entity]]\nmesh = {{ sphere = [8, 4] }}\n[budget]\nmax_error = {bad}\n");
        let err = file::parse(&text, "b.toml", &data("")).unwrap_err().to_string();
        assert!(
            err.starts_with("b.toml:3:1") && err.contains("max error"),
            "{bad}: {err}"
        );
    }
}
