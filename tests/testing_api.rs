//! `phong_raster::testing` as a user meets it: golden images blessed into a directory of
//! their own, failures that write the actual and diff images, `CI=true` refusing to bless,
//! bad references, exact references, the `compare` command; and one test for each
//! determinism promise of the module's documentation.

use phong_raster::prelude::*;
use phong_raster::testing::{
    check_exact, compare, compare_exact, compare_interior, load_png, Bless, ExactScene, FailureKind, Golden,
    Outcome, TestingError, Tolerance,
};
use phong_raster::{Ambient, RendererBuilder};
use std::path::{Path, PathBuf};

/// A fresh, empty directory for one test, inside the target directory.
fn scratch(name: &str) -> PathBuf {
    let dir = PathBuf::from(env!("CARGO_TARGET_TMPDIR"))
        .join("testing_api")
        .join(name);
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

fn render_with(world: &mut World, builder: RendererBuilder, w: u32, h: u32) -> Framebuffer {
    let mut fb = Framebuffer::new(w, h).unwrap();
    builder.build().unwrap().render(world, &mut fb).unwrap();
    fb
}

fn render(world: &mut World, w: u32, h: u32) -> Framebuffer {
    render_with(world, Renderer::builder(), w, h)
}

fn seed(mode: ShadingMode, frame: f64) -> World {
    let opts = SceneOptions {
        mode,
        frame,
        ..Default::default()
    };
    scene::seed(128, 64, &opts).unwrap().0
}

/// A perspective scene of two spheres that overlap on screen and meet in space, a point and
/// a coloured directional light, an ambient, two materials other than the seed's (one with a
/// fractional shininess).
fn two_spheres(mode: ShadingMode, slices: u32, stacks: u32) -> World {
    let mut world = World::new();
    world
        .spawn((Camera::perspective(50f32.to_radians())
            .look_at(DVec3::new(0.4, 0.9, 4.2), DVec3::new(0.1, 0.0, 0.0)),));
    world.spawn((Light::directional(Vec3::new(-1.0, 1.0, 0.8))
        .with_color(Vec3::new(1.0, 0.95, 0.85))
        .with_intensity(0.6),));
    world.spawn((Light::point(DVec3::new(2.5, 2.0, 2.5))
        .with_color(Vec3::new(0.85, 0.9, 1.0))
        .with_intensity(0.7),));
    world.spawn((Ambient(Vec3::new(0.25, 0.25, 0.3)),));
    let mesh = MeshRef::new(Mesh::uv_sphere(slices, stacks).unwrap());
    let a = Material {
        color: Vec3::new(0.9, 0.35, 0.2),
        ka: 0.3,
        kd: 0.7,
        ks: 0.5,
        shininess: 12.0,
        specular: Vec3::ONE,
    };
    let b = Material {
        color: Vec3::new(0.2, 0.55, 0.95),
        ka: 0.35,
        kd: 0.65,
        ks: 0.6,
        shininess: 7.5,
        specular: Vec3::new(0.9, 0.9, 1.0),
    };
    for (at, r, m) in [
        (DVec3::new(-0.45, 0.0, 0.0), 1.0, a),
        (DVec3::new(0.55, 0.25, 0.45), 0.55, b),
    ] {
        world.spawn((
            mesh.clone(),
            Transform {
                translation: at,
                scale: Vec3::splat(r),
                ..Default::default()
            },
            m,
            mode,
        ));
    }
    world
}

/// The panic message of `f`.
fn panic_message(f: impl FnOnce() + std::panic::UnwindSafe) -> String {
    let err = std::panic::catch_unwind(f).expect_err("expected a panic");
    err.downcast_ref::<String>()
        .cloned()
        .or_else(|| err.downcast_ref::<&str>().map(|s| s.to_string()))
        .unwrap_or_default()
}

// ---------------------------------------------------------------------------------------
// Golden images

#[test]
fn a_golden_test_blesses_its_reference_then_matches_it() {
    let dir = scratch("bless_then_match");
    let reference = dir.join("golden").join("seed.png");
    let fb = render(&mut seed(ShadingMode::Phong, 3.0), 160, 120);
    let golden = Golden::new(&reference).bless(Bless::Missing);
    // First run: the reference (and its directory) is written.
    assert_eq!(golden.check(&fb).unwrap(), Outcome::Blessed(reference.clone()));
    assert_eq!(load_png(&reference).unwrap().color(), fb.color());
    // Later runs compare with it, bit for bit.
    match golden.check(&fb).unwrap() {
        Outcome::Matched(f) => assert!(f.identical() && f.psnr == f64::INFINITY, "{f}"),
        other => panic!("{other:?}"),
    }
    // `assert` returns what happened.
    assert!(matches!(
        Golden::new(&reference).bless(Bless::Never).assert(&fb),
        Outcome::Matched(_)
    ));
}

#[test]
fn a_failing_golden_test_writes_the_actual_and_diff_images_and_names_them() {
    let dir = scratch("failure_artefacts");
    let reference = dir.join("seed.png");
    let gouraud = render(&mut seed(ShadingMode::Gouraud, 0.0), 160, 120);
    Golden::new(&reference).bless(Bless::Missing).assert(&gouraud);
    let phong = render(&mut seed(ShadingMode::Phong, 0.0), 160, 120);
    let golden = Golden::new(&reference).bless(Bless::Never);
    let failure = golden.check(&phong).unwrap_err();
    assert_eq!(failure.kind(), FailureKind::Mismatch);
    let (actual, diff) = (dir.join("seed.actual.png"), dir.join("seed.diff.png"));
    assert_eq!(failure.actual_path(), Some(actual.as_path()));
    assert_eq!(failure.diff_path(), Some(diff.as_path()));
    assert_eq!(load_png(&actual).unwrap().color(), phong.color());
    // The diff: same size, red where the colours differ, no coverage colours (same
    // silhouette), dim grey elsewhere.
    let d = load_png(&diff).unwrap();
    assert_eq!((d.width(), d.height()), (160, 120));
    let red = d
        .color()
        .iter()
        .filter(|&&c| c & 0x00ff_ffff == c & 0x00ff_0000 && c >= 0x40_0000)
        .count();
    let f = *failure.figures().unwrap();
    assert_eq!(red, f.over, "one red pixel for each differing one");
    assert!(d.color().iter().all(|&c| c != 0x00ff00 && c != 0x0060ff));
    assert!(f.max >= 1 && f.iou == 1.0 && f.over > 0, "{f}");
    // The message: what failed, the figures, the paths, how to bless.
    let msg = failure.to_string();
    for want in [
        "does not match",
        "rmse",
        "psnr",
        "iou",
        actual.to_str().unwrap(),
        diff.to_str().unwrap(),
        "PHONG_RASTER_BLESS=1",
    ] {
        assert!(msg.contains(want), "{want} missing from:\n{msg}");
    }
    println!("{msg}");
    // `assert` panics with that message.
    let panic = panic_message(|| {
        golden.assert(&phong);
    });
    assert_eq!(panic, msg);
    // A tolerance that allows the difference passes, and clears the old artefacts.
    let loose = Tolerance::new().rmse(f.rmse).max(f.max);
    assert!(matches!(
        golden.clone().tolerance(loose).check(&phong),
        Ok(Outcome::Matched(_))
    ));
    assert!(!actual.exists() && !diff.exists());
}

#[test]
fn blessing_all_replaces_a_failing_or_unreadable_reference() {
    let dir = scratch("bless_all");
    let reference = dir.join("seed.png");
    let flat = render(&mut seed(ShadingMode::Flat, 0.0), 96, 72);
    let phong = render(&mut seed(ShadingMode::Phong, 0.0), 96, 72);
    Golden::new(&reference).bless(Bless::Missing).assert(&flat);
    // Missing only: a failing reference stays and fails.
    assert!(Golden::new(&reference)
        .bless(Bless::Missing)
        .check(&phong)
        .is_err());
    // All: replaced (and the failure's artefacts removed).
    assert_eq!(
        Golden::new(&reference).bless(Bless::All).check(&phong).unwrap(),
        Outcome::Blessed(reference.clone())
    );
    assert!(!dir.join("seed.actual.png").exists() && !dir.join("seed.diff.png").exists());
    assert_eq!(load_png(&reference).unwrap().color(), phong.color());
    // A corrupt reference too.
    std::fs::write(&reference, b"not a png").unwrap();
    assert!(Golden::new(&reference).bless(Bless::All).check(&phong).is_ok());
    assert!(Golden::new(&reference).bless(Bless::Never).check(&phong).is_ok());
}

/// Run by `the_environment_blesses_but_never_in_ci` in a child process (ignored otherwise):
/// a golden test as a user writes it, blessing as the environment says.
#[test]
#[ignore = "run by the_environment_blesses_but_never_in_ci with its environment"]
fn child_golden_test_from_the_environment() {
    let Some(dir) = std::env::var_os("PHONG_RASTER_TEST_DIR") else {
        return;
    };
    let fb = render(&mut seed(ShadingMode::Gouraud, 9.0), 64, 48);
    phong_raster::testing::assert_golden(&fb, Path::new(&dir).join("child.png"), &Tolerance::exact());
}

#[test]
fn the_environment_blesses_but_never_in_ci() {
    let dir = scratch("environment");
    let reference = dir.join("child.png");
    let run = |vars: &[(&str, &str)]| {
        let mut cmd = std::process::Command::new(std::env::current_exe().unwrap());
        cmd.args([
            "--exact",
            "child_golden_test_from_the_environment",
            "--ignored",
            "--nocapture",
            "--test-threads=1",
        ])
        .env("PHONG_RASTER_TEST_DIR", &dir)
        .env_remove("CI")
        .env_remove("PHONG_RASTER_BLESS");
        for (k, v) in vars {
            cmd.env(k, v);
        }
        let out = cmd.output().unwrap();
        let text = String::from_utf8_lossy(&out.stdout).to_string() + &String::from_utf8_lossy(&out.stderr);
        (out.status.success(), text)
    };
    // No reference, nothing asked: a failure that says how to bless; the actual is written.
    let (ok, text) = run(&[]);
    assert!(
        !ok && text.contains("does not exist") && text.contains("PHONG_RASTER_BLESS=1"),
        "{text}"
    );
    assert!(!reference.exists() && dir.join("child.actual.png").exists());
    // In CI, asking changes nothing: still a failure, and it says why.
    for ci in ["true", "1"] {
        let (ok, text) = run(&[("CI", ci), ("PHONG_RASTER_BLESS", "1")]);
        assert!(!ok && text.contains("CI is set"), "CI={ci}: {text}");
        assert!(!reference.exists());
    }
    // A value that is not understood is not a yes.
    let (ok, text) = run(&[("PHONG_RASTER_BLESS", "please")]);
    assert!(!ok && text.contains("not understood"), "{text}");
    // Outside CI it writes the reference...
    let (ok, text) = run(&[("PHONG_RASTER_BLESS", "1"), ("CI", "false")]);
    assert!(ok && text.contains("blessed"), "{text}");
    assert!(reference.exists() && !dir.join("child.actual.png").exists());
    // ...which CI then holds the frame to.
    let (ok, text) = run(&[("CI", "true")]);
    assert!(ok, "{text}");
}

// ---------------------------------------------------------------------------------------
// Bad input

/// Writes `bytes` (of colour type `color`) as a PNG.
fn write_png(path: &Path, w: u32, h: u32, bytes: &[u8], color: image::ExtendedColorType) {
    image::save_buffer_with_format(path, bytes, w, h, color, image::ImageFormat::Png).unwrap();
}

#[test]
fn references_of_other_colour_types_are_converted_by_the_rule_or_refused() {
    use image::ExtendedColorType as C;
    let dir = scratch("colour_types");
    let fb = Framebuffer::from_pixels(2, 1, &[0x00_10_20_30, 0x00_80_80_80]).unwrap();
    let path = |n: &str| dir.join(n);
    // Opaque RGBA: the same frame.
    write_png(
        &path("rgba.png"),
        2,
        1,
        &[0x10, 0x20, 0x30, 255, 0x80, 0x80, 0x80, 255],
        C::Rgba8,
    );
    assert_eq!(load_png(path("rgba.png")).unwrap().color(), fb.color());
    // 16-bit of 8-bit values (v·257): the same frame. (PNG stores 16-bit samples big-endian;
    // the encoder takes them in native order.)
    let wide: Vec<u8> = [0x10u16, 0x20, 0x30, 0x80, 0x80, 0x80]
        .iter()
        .flat_map(|v| (v * 257).to_ne_bytes())
        .collect();
    write_png(&path("rgb16.png"), 2, 1, &wide, C::Rgb16);
    assert_eq!(load_png(path("rgb16.png")).unwrap().color(), fb.color());
    // Grey: r = g = b.
    write_png(&path("grey.png"), 2, 1, &[0x10, 0x80], C::L8);
    assert_eq!(load_png(path("grey.png")).unwrap().color(), &[0x101010, 0x808080]);
    // Grey + alpha, 16-bit: [g, a, g, a].
    let ga: Vec<u8> = [0x10u16 * 257, 65535, 0x80 * 257, 65535]
        .iter()
        .flat_map(|v| v.to_ne_bytes())
        .collect();
    write_png(&path("greya16.png"), 2, 1, &ga, C::La16);
    assert_eq!(
        load_png(path("greya16.png")).unwrap().color(),
        &[0x101010, 0x808080]
    );
    // Refused, naming the file and the pixel: a transparent pixel, a 16-bit sample with no
    // 8-bit equivalent.
    write_png(&path("clear.png"), 2, 1, &[0, 0, 0, 255, 9, 9, 9, 0], C::Rgba8);
    let err = load_png(path("clear.png")).unwrap_err();
    let msg = err.to_string();
    assert!(matches!(err, TestingError::ColorType { .. }), "{msg}");
    assert!(
        msg.contains("clear.png") && msg.contains("(1, 0)") && msg.contains("opaque"),
        "{msg}"
    );
    let odd: Vec<u8> = [0x1234u16, 0, 0, 0, 0, 0]
        .iter()
        .flat_map(|v| v.to_ne_bytes())
        .collect();
    write_png(&path("odd16.png"), 2, 1, &odd, C::Rgb16);
    let msg = load_png(path("odd16.png")).unwrap_err().to_string();
    assert!(
        msg.contains("16-bit") && msg.contains("4660") && msg.contains("(0, 0)"),
        "{msg}"
    );
    // A golden check against such a reference fails (never panics), writing the actual.
    let failure = Golden::new(path("clear.png"))
        .bless(Bless::Never)
        .check(&fb)
        .unwrap_err();
    assert_eq!(failure.kind(), FailureKind::BadReference);
    assert!(path("clear.actual.png").exists());
}

#[test]
fn corrupt_missing_and_misplaced_references_are_clear_errors() {
    let dir = scratch("bad_files");
    let fb = render(&mut seed(ShadingMode::Flat, 0.0), 64, 48);
    // Corrupt: random bytes, and a PNG cut short.
    std::fs::write(dir.join("junk.png"), b"\x89PNG\r\n\x1a\nnonsense").unwrap();
    fb.save_png(dir.join("whole.png")).unwrap();
    let bytes = std::fs::read(dir.join("whole.png")).unwrap();
    std::fs::write(dir.join("cut.png"), &bytes[..bytes.len() / 2]).unwrap();
    for name in ["junk.png", "cut.png"] {
        let err = load_png(dir.join(name)).unwrap_err();
        assert!(matches!(err, TestingError::Decode { .. }), "{name}: {err}");
        assert!(err.to_string().contains(name), "{err}");
        let failure = Golden::new(dir.join(name))
            .bless(Bless::Never)
            .check(&fb)
            .unwrap_err();
        assert_eq!(failure.kind(), FailureKind::BadReference);
        assert!(failure.actual_path().unwrap().exists());
    }
    // A directory is not a file.
    assert!(matches!(load_png(&dir), Err(TestingError::Read { .. })));
    // A missing directory: the message says so, and the actual goes to the fallback.
    let lost = dir.join("no").join("such").join("dir").join("ref.png");
    let failure = Golden::new(&lost).bless(Bless::Never).check(&fb).unwrap_err();
    assert_eq!(failure.kind(), FailureKind::Missing);
    let msg = failure.to_string();
    assert!(
        msg.contains("does not exist") && msg.contains("nor does its directory"),
        "{msg}"
    );
    let fallback = failure.actual_path().unwrap();
    assert!(
        fallback.starts_with(std::env::temp_dir()) && fallback.exists(),
        "{msg}"
    );
    assert!(msg.contains("instead"), "{msg}");
    // Blessing makes the directory.
    assert!(Golden::new(&lost).bless(Bless::Missing).check(&fb).is_ok());
    assert!(lost.exists());
    // A reference under a file: unreadable, and when blessed, unwritable.
    let blocked = dir.join("whole.png").join("ref.png");
    let failure = Golden::new(&blocked)
        .bless(Bless::Missing)
        .check(&fb)
        .unwrap_err();
    assert_eq!(failure.kind(), FailureKind::BadReference, "{failure}");
    let failure = Golden::new(&blocked).bless(Bless::All).check(&fb).unwrap_err();
    assert_eq!(failure.kind(), FailureKind::Write);
    assert!(failure.to_string().contains("cannot"), "{failure}");
}

#[test]
fn a_reference_of_another_size_fails_with_a_diff_over_both() {
    let dir = scratch("other_size");
    let reference = dir.join("small.png");
    let small = render(&mut seed(ShadingMode::Phong, 0.0), 80, 60);
    Golden::new(&reference).bless(Bless::Missing).assert(&small);
    let big = render(&mut seed(ShadingMode::Phong, 0.0), 100, 50);
    let failure = Golden::new(&reference)
        .bless(Bless::Never)
        .check(&big)
        .unwrap_err();
    assert_eq!(failure.kind(), FailureKind::SizeMismatch);
    assert!(failure.figures().is_none());
    let msg = failure.to_string();
    assert!(msg.contains("100x50") && msg.contains("80x60"), "{msg}");
    // The diff covers both sizes; where only one image has pixels it is magenta.
    let d = load_png(failure.diff_path().unwrap()).unwrap();
    assert_eq!((d.width(), d.height()), (100, 60));
    assert_eq!(d.pixel(99, 0), Some(0xff00ff));
    assert_eq!(d.pixel(0, 59), Some(0xff00ff));
    // And `compare` says the same without writing anything.
    assert!(matches!(
        compare(&big, &small, &Tolerance::exact()),
        Err(TestingError::SizeMismatch {
            actual: (100, 50),
            reference: (80, 60)
        })
    ));
}

// ---------------------------------------------------------------------------------------
// Exact references and tolerances

#[test]
fn frames_are_held_to_the_exact_answer() {
    let dir = scratch("exact");
    let (w, h) = (640, 480);
    let exact = ExactScene::from_world(&two_spheres(ShadingMode::Phong, 8, 4), w, h).unwrap();
    for (mode, rmse) in [(ShadingMode::Phong, 0.15), (ShadingMode::Gouraud, 0.4)] {
        let fb = render(&mut two_spheres(mode, 256, 128), w, h);
        let t = Tolerance::new().rmse(rmse).iou(0.999).margin(2.0);
        let f = check_exact(&fb, &exact, &t, dir.join(format!("{mode}.png"))).unwrap();
        println!("{mode} against the exact answer: {f}");
        // The figures are those of reference::compare_interior, to the last digit.
        let a = compare_interior(&exact, fb.color(), 2.0);
        assert_eq!((f.rmse, f64::from(f.max), f.iou), (a.rmse, a.max, a.iou));
        assert_eq!(
            (f.both, f.measured, f.actual_only, f.reference_only),
            (a.both, a.measured, a.frame_only, a.exact_only)
        );
        assert_eq!(compare_exact(&fb, &exact, &t).unwrap(), f);
    }
    // A coarse sphere fails, and the three images are written.
    let coarse = render(&mut two_spheres(ShadingMode::Gouraud, 12, 6), w, h);
    let at = dir.join("coarse.png");
    let failure = check_exact(&coarse, &exact, &Tolerance::new().rmse(0.4).margin(2.0), &at).unwrap_err();
    for p in ["coarse.actual.png", "coarse.exact.png", "coarse.diff.png"] {
        assert!(dir.join(p).exists(), "{p}");
    }
    let shown = load_png(dir.join("coarse.exact.png")).unwrap();
    assert_eq!(shown.color(), &exact.image().0[..]);
    let msg = failure.to_string();
    assert!(
        msg.contains("exact reference") && msg.contains("coarse.diff.png"),
        "{msg}"
    );
}

#[test]
fn a_reference_frame_in_memory_fails_with_three_images() {
    let dir = scratch("in_memory");
    let gouraud = render(&mut seed(ShadingMode::Gouraud, 0.0), 120, 90);
    let phong = render(&mut seed(ShadingMode::Phong, 0.0), 120, 90);
    let at = dir.join("out").join("modes.png");
    let failure = phong_raster::testing::check_frame(&phong, &gouraud, &Tolerance::exact(), &at).unwrap_err();
    assert_eq!(failure.kind(), FailureKind::Mismatch);
    for (p, fb) in [("modes.actual.png", &phong), ("modes.expected.png", &gouraud)] {
        assert_eq!(
            load_png(dir.join("out").join(p)).unwrap().color(),
            fb.color(),
            "{p}"
        );
    }
    assert!(dir.join("out/modes.diff.png").exists());
    let msg = failure.to_string();
    assert!(
        msg.starts_with("reference frame (artefacts") && msg.contains("expected:"),
        "{msg}"
    );
    // Passing clears them.
    assert!(phong_raster::testing::check_frame(&phong, &phong, &Tolerance::exact(), &at).is_ok());
    assert!(!dir.join("out/modes.actual.png").exists() && !dir.join("out/modes.expected.png").exists());
}

#[test]
fn tolerances_read_and_write_as_text() {
    for t in [
        Tolerance::exact(),
        Tolerance::new(),
        Tolerance::across_machines(),
        Tolerance::new()
            .rmse(0.25)
            .max(7)
            .iou(0.995)
            .over(2, 0.0005)
            .margin(1.5)
            .background(0x102030),
    ] {
        assert_eq!(t.to_string().parse::<Tolerance>().unwrap(), t, "{t}");
    }
    assert_eq!(
        "machines".parse::<Tolerance>().unwrap(),
        Tolerance::across_machines()
    );
    assert_eq!(
        "machines,margin=2".parse::<Tolerance>().unwrap(),
        Tolerance::across_machines().margin(2.0)
    );
    assert_eq!("over=2:0.1%".parse::<Tolerance>().unwrap().over_share, 0.001);
    for bad in [
        "rmse=-1",
        "rmse=x",
        "max=256",
        "iou=1.5",
        "over=2",
        "over=2:200%",
        "margin=NaN",
        "background=red",
        "fast",
    ] {
        let err = bad.parse::<Tolerance>().unwrap_err().to_string();
        assert!(err.contains(bad), "{bad}: {err}");
    }
}

#[test]
fn the_coverage_margin_between_frames_leaves_out_the_outline() {
    // A frame one pixel wider than its reference: beyond a 1.5 px margin only the colours
    // inside count.
    let a = render(&mut seed(ShadingMode::Phong, 0.0), 160, 120);
    let mut world = seed(ShadingMode::Phong, 0.0);
    for t in world.query_mut::<&mut Transform>() {
        t.scale = Vec3::splat(1.01);
    }
    let b = render(&mut world, 160, 120);
    let whole = compare(&b, &a, &Tolerance::exact()).unwrap();
    let inside = compare(&b, &a, &Tolerance::exact().margin(1.5)).unwrap();
    assert!(
        whole.actual_only > 0 && inside.measured < whole.measured,
        "{whole} / {inside}"
    );
    assert_eq!(whole.iou, inside.iou);
    println!("scaled 1 %: all {whole}\n  inside 1.5 px: {inside}");
}

// ---------------------------------------------------------------------------------------
// The command line

#[cfg(feature = "cli")]
mod command_line {
    use super::*;
    use std::process::Command;

    const BIN: &str = env!("CARGO_BIN_EXE_phong-raster");

    fn compare_cmd(args: &[&str]) -> (i32, String, String) {
        let out = Command::new(BIN).arg("compare").args(args).output().unwrap();
        (
            out.status.code().unwrap_or(-1),
            String::from_utf8_lossy(&out.stdout).into_owned(),
            String::from_utf8_lossy(&out.stderr).into_owned(),
        )
    }

    #[test]
    fn compare_prints_one_line_or_json_and_exits_by_the_tolerance() {
        let dir = scratch("cli");
        let p = |n: &str| dir.join(n).to_string_lossy().into_owned();
        render(&mut seed(ShadingMode::Gouraud, 0.0), 160, 120)
            .save_png(p("g.png"))
            .unwrap();
        render(&mut seed(ShadingMode::Phong, 0.0), 160, 120)
            .save_png(p("p.png"))
            .unwrap();
        render(&mut seed(ShadingMode::Phong, 0.0), 80, 60)
            .save_png(p("small.png"))
            .unwrap();
        // Identical: 0, one line.
        let (code, out, _) = compare_cmd(&[&p("g.png"), &p("g.png")]);
        assert_eq!(code, 0, "{out}");
        assert_eq!(out.lines().count(), 1);
        assert!(out.contains("rmse 0.0000") && out.ends_with(": ok\n"), "{out}");
        // Beyond the default (exact): 1, with the limits broken, and the diff written.
        let (code, out, _) = compare_cmd(&[&p("p.png"), &p("g.png"), "--diff", &p("d.png")]);
        assert_eq!(code, 1, "{out}");
        assert!(out.contains("FAIL (rmse") && out.contains("max"), "{out}");
        assert_eq!(load_png(p("d.png")).unwrap().width(), 160);
        // Within a tolerance: 0; JSON with the same figures as the library's.
        let (code, out, _) = compare_cmd(&[
            &p("p.png"),
            &p("g.png"),
            "--tolerance",
            "rmse=1,iou=0.99",
            "--json",
        ]);
        assert_eq!(code, 0, "{out}");
        let f = compare(
            &load_png(p("p.png")).unwrap(),
            &load_png(p("g.png")).unwrap(),
            &"rmse=1,iou=0.99".parse().unwrap(),
        )
        .unwrap();
        let inner = f.to_json();
        assert!(out.trim().starts_with('{') && out.trim().ends_with('}'), "{out}");
        assert!(out.contains(&inner[1..inner.len() - 1]), "{out}");
        assert!(
            out.contains("\"pass\":true") && out.contains("\"violations\":[]"),
            "{out}"
        );
        // Bad input: 2, a clear message; the diff still written for another size.
        let (code, _, err) = compare_cmd(&[&p("p.png"), &p("small.png"), "--diff", &p("d2.png")]);
        assert_eq!(code, 2);
        assert!(err.contains("differ in size"), "{err}");
        assert_eq!(load_png(p("d2.png")).unwrap().width(), 160);
        let (code, out, err) = compare_cmd(&[&p("p.png"), &p("missing.png"), "--json"]);
        assert_eq!(code, 2);
        assert!(
            err.contains("does not exist") && out.contains("\"error\":"),
            "{err} {out}"
        );
        std::fs::write(p("junk.png"), b"junk").unwrap();
        let (code, _, err) = compare_cmd(&[&p("junk.png"), &p("p.png")]);
        assert!(code == 2 && err.contains("not a readable PNG"), "{err}");
        let (code, _, err) = compare_cmd(&[&p("p.png"), &p("g.png"), "--tolerance", "rmse=fast"]);
        assert!(code != 0 && err.contains("rmse"), "{err}");
    }
}

// ---------------------------------------------------------------------------------------
// Determinism: one test for each promise of the module's documentation

/// The scenes the promises are tested on: the seed in every mode (one convex mesh, one
/// directional light seen from infinity: the folded one-light paths), the two spheres in
/// perspective in every mode (depth test, several lights, per-point view vectors, `powf`),
/// and a sphere cut by the near plane and the image edges.
fn scenes() -> Vec<(String, World)> {
    let mut out = Vec::new();
    for mode in ShadingMode::ALL {
        out.push((format!("seed {mode}"), seed(mode, 17.0)));
        out.push((format!("two spheres {mode}"), two_spheres(mode, 96, 48)));
        let mut near = seed(mode, 5.0);
        for cam in near.query_mut::<&mut Camera>() {
            *cam = Camera::perspective(1.1)
                .with_depth(0.6, 50.0)
                .look_at(DVec3::new(0.3, 0.0, 1.5), DVec3::ZERO);
        }
        out.push((format!("near cut {mode}"), near));
    }
    out
}

const SIZE: (u32, u32) = (333, 247);

/// `a` and `b` bit for bit; on failure the actual, expected and diff images are written
/// under the target directory and named in the message.
fn assert_identical(a: &Framebuffer, b: &Framebuffer, case: &str) {
    let name: String = case
        .chars()
        .map(|c| if c.is_ascii_alphanumeric() { c } else { '_' })
        .collect();
    let at = PathBuf::from(env!("CARGO_TARGET_TMPDIR"))
        .join("testing_api/determinism")
        .join(format!("{name}.png"));
    let f = phong_raster::testing::assert_frame(a, b, &Tolerance::exact(), at);
    assert!(f.identical(), "{case}: {f}");
}

#[test]
fn identical_at_every_thread_count() {
    let most = std::thread::available_parallelism().map_or(4, |n| n.get()).max(4);
    for (name, mut world) in scenes() {
        let one = render(&mut world, SIZE.0, SIZE.1);
        for threads in (2..=most).chain([7, 16]) {
            let fb = render_with(&mut world, Renderer::builder().threads(threads), SIZE.0, SIZE.1);
            assert_identical(&fb, &one, &format!("{name}, {threads} threads"));
        }
    }
}

#[test]
fn identical_on_repeated_runs() {
    for (name, mut world) in scenes() {
        let first = render(&mut world, SIZE.0, SIZE.1);
        // One renderer, one framebuffer, frame after frame (the caches reused, the clear
        // limited to what the last frame wrote), on threads whose band shares it learns.
        let mut r = Renderer::builder().threads(3).build().unwrap();
        let mut fb = Framebuffer::new(SIZE.0, SIZE.1).unwrap();
        for k in 0..6 {
            r.render(&mut world, &mut fb).unwrap();
            assert_identical(&fb, &first, &format!("{name}, frame {k} of one renderer"));
        }
        // Even shares.
        let even = render_with(
            &mut world,
            Renderer::builder().threads(3).adaptive_bands(false),
            SIZE.0,
            SIZE.1,
        );
        assert_identical(&even, &first, &format!("{name}, even bands"));
        // A fresh world built the same way.
        let again = scenes().into_iter().find(|(n, _)| *n == name).unwrap().1;
        let mut again = again;
        assert_identical(
            &render(&mut again, SIZE.0, SIZE.1),
            &first,
            &format!("{name}, rebuilt"),
        );
    }
}

#[test]
fn identical_with_and_without_avx2() {
    #[cfg(target_arch = "x86_64")]
    let avx2 = std::arch::is_x86_feature_detected!("avx2");
    #[cfg(not(target_arch = "x86_64"))]
    let avx2 = false;
    println!(
        "AVX2 {}: the masked row writers are {}",
        if avx2 { "present" } else { "absent" },
        if avx2 {
            "compared with the span writers"
        } else {
            "not used, both renderers take the span writers (this proves nothing more here)"
        }
    );
    for (name, mut world) in scenes() {
        for threads in [1, 3] {
            let spans = render_with(
                &mut world,
                Renderer::builder().threads(threads).masked_rows(false),
                SIZE.0,
                SIZE.1,
            );
            let masked = render_with(&mut world, Renderer::builder().threads(threads), SIZE.0, SIZE.1);
            assert_identical(&masked, &spans, &format!("{name}, {threads} threads"));
        }
    }
}

#[test]
fn identical_with_and_without_the_depth_shortcut() {
    for (name, mut world) in scenes() {
        let with = render_with(
            &mut world,
            Renderer::builder().skip_depth_when_convex(false),
            SIZE.0,
            SIZE.1,
        );
        let without = render(&mut world, SIZE.0, SIZE.1);
        assert_identical(&with, &without, &name);
    }
}

/// FNV-1a over the pixels, as little-endian `u32`s.
fn fingerprint(fb: &Framebuffer) -> u64 {
    let mut h = 0xcbf2_9ce4_8422_2325u64;
    for p in fb.color() {
        for b in p.to_le_bytes() {
            h = (h ^ u64::from(b)).wrapping_mul(0x0100_0000_01b3);
        }
    }
    h
}

/// Frames of the seed and of the two spheres, hashed: recorded on the development machine
/// (x86-64, Intel Xeon with AVX2 and FMA, Debian glibc 2.36, rustc 1.95), and checked on every
/// x86-64 Linux machine that runs the suite, with or without AVX2 (the masked and span
/// writers are both hashed). A change to the renderer that changes any pixel changes them:
/// if it is intended, put the printed values here.
#[test]
#[cfg(all(target_arch = "x86_64", target_os = "linux"))]
fn fingerprints_on_x86_64_linux() {
    let recorded: [(&str, u64); 6] = [
        ("seed flat", 0x8c143737cfaeaab0),
        ("seed gouraud", 0xaaa550749c4b3147),
        ("seed phong", 0xf0a460bf036a6451),
        ("two spheres flat", 0xf5763bf8a99cb53f),
        ("two spheres gouraud", 0xf032d4c3bc4f86dd),
        ("two spheres phong", 0x58ed9cb9c99c09f9),
    ];
    let mut now = Vec::new();
    for two in [false, true] {
        for mode in ShadingMode::ALL {
            let (name, mut world) = if two {
                (format!("two spheres {mode}"), two_spheres(mode, 128, 64))
            } else {
                (format!("seed {mode}"), seed(mode, 7.0))
            };
            let masked = render(&mut world, 320, 240);
            let spans = render_with(&mut world, Renderer::builder().masked_rows(false), 320, 240);
            assert_identical(&masked, &spans, &name);
            now.push((name, fingerprint(&masked)));
        }
    }
    let listing: String = now
        .iter()
        .map(|(n, h)| format!("        (\"{n}\", {h:#018x}),\n"))
        .collect();
    println!("fingerprints here:\n{listing}");
    for (name, hash) in &now {
        let want = recorded.iter().find(|(n, _)| n == name).unwrap().1;
        assert_eq!(
            *hash, want,
            "{name}: the frame differs from the one recorded; if intended:\n{listing}"
        );
    }
}

/// The module documentation's user test (the README's), with its reference in a scratch
/// directory: it blesses on the first run, matches on the second, and the frame is within
/// the project's tolerance of the exact answer.
#[test]
fn the_documented_user_test_passes() {
    let dir = scratch("user_test");
    for run in 0..2 {
        let mut world = World::new();
        world.spawn((Camera::perspective(0.9).look_at(DVec3::new(0.0, 1.0, 4.0), DVec3::ZERO),));
        world.spawn((Light::point(DVec3::new(2.0, 2.0, 2.0)),));
        let red = Material {
            color: Vec3::new(1.0, 0.1, 0.1),
            ..Default::default()
        };
        world.spawn((
            MeshRef::new(Mesh::uv_sphere(256, 128).unwrap()),
            Transform::default(),
            red,
            ShadingMode::Phong,
        ));
        let mut fb = Framebuffer::new(320, 240).unwrap();
        Renderer::new().render(&mut world, &mut fb).unwrap();
        let outcome = Golden::new(dir.join("red_ball.png"))
            .bless(Bless::Missing)
            .assert(&fb);
        assert_eq!(matches!(outcome, Outcome::Blessed(_)), run == 0);
        let exact = ExactScene::from_world(&world, 320, 240).unwrap();
        let t = Tolerance::new().rmse(0.15).iou(0.999).margin(2.0);
        let f = phong_raster::testing::assert_exact(&fb, &exact, &t, dir.join("failures/red_ball.png"));
        println!("red ball against the exact answer: {f}");
    }
}
