//! Bad input at the extremes (issue 4): degenerate triangles, NaN and infinite
//! positions, normals, transforms, cameras and lights, malformed OBJ text, and the
//! replay of the fuzzer's seeds and of every input it found crashing.

mod common;

use common::{flat_world, render, sphere_world};
use phong_raster::components::MIN_VIEW;
use phong_raster::prelude::*;

/// Zero-area, collinear and repeated-vertex triangles, and zero-length normals: no pixel
/// from them, counted, and the valid triangle beside them draws exactly as alone.
#[test]
fn degenerate_triangles_draw_nothing_and_are_counted() {
    let p = vec![
        Vec3::new(-0.5, -0.5, 0.0),
        Vec3::new(0.5, -0.5, 0.0),
        Vec3::new(0.0, 0.5, 0.0),
        Vec3::new(1.0, -1.0, 0.0), // unused
        Vec3::new(0.25, 0.25, 0.0),
        Vec3::new(0.75, 0.75, 0.0),
        // A triangle of non-zero but tiny area: a front face with no screen area.
        Vec3::new(0.0, 0.0, 0.0),
        Vec3::new(1e-20, 0.0, 0.0),
        Vec3::new(0.0, 1e-20, 0.0),
    ];
    let valid = [0u32, 1, 2];
    let degenerate = vec![
        [0, 0, 1], // repeated vertex
        [2, 2, 2], // a point
        [0, 4, 5], // collinear: (-0.5,-0.5), (0.25,0.25), (0.75,0.75)
    ];
    let zero_normals = vec![Vec3::ZERO; p.len()];
    for mode in ShadingMode::ALL {
        let mut tris = vec![valid];
        tris.extend(&degenerate);
        tris.push([6, 7, 8]);
        let mesh = Mesh::new(p.clone(), zero_normals.clone(), tris).unwrap();
        assert!(mesh.normals().iter().all(|n| (n.length() - 1.0).abs() < 1e-6));
        let (fb, stats) = render(&mut flat_world(mesh, mode), 64, 64);
        let alone = Mesh::new(p.clone(), zero_normals.clone(), vec![valid]).unwrap();
        let (fb_alone, stats_alone) = render(&mut flat_world(alone, mode), 64, 64);
        common::assert_identical(
            &fb,
            &fb_alone,
            ("extremes_input", &format!("degenerate-{mode}")),
            format_args!("{mode}: degenerate triangles changed the image"),
        );
        assert_eq!(stats.pixels_written, stats_alone.pixels_written, "{mode}");
        assert_eq!(stats.triangles_degenerate, 3, "{mode}: {stats:?}");
        // The 1e-20 triangle has a (subnormal) non-zero area in NDC and none on screen: it
        // draws nothing (checked above); whether it is counted as degenerate on screen
        // depends on where the fill looks, so only "at most once" is asserted.
        assert!(stats.triangles_degenerate_screen <= 1, "{mode}: {stats:?}");
    }
}

/// NaN and infinite positions or normals: rejected with the vertex's index (API) or
/// file, line and vertex number (OBJ); a non-finite transform, camera or light never
/// panics nor draws a wrong pixel.
#[test]
fn non_finite_input_is_rejected_or_skipped() {
    // API: positions.
    for bad in [f32::NAN, f32::INFINITY, f32::NEG_INFINITY] {
        let p = vec![Vec3::ZERO, Vec3::X, Vec3::new(0.0, bad, 0.0)];
        let e = Mesh::with_computed_normals(p.clone(), vec![[0, 1, 2]]).unwrap_err();
        assert!(e.to_string().contains("vertex 2"), "{e}");
        let e = Mesh::new(p, vec![Vec3::Z; 3], vec![[0, 1, 2]]).unwrap_err();
        assert!(e.to_string().contains("vertex 2"), "{e}");
    }
    // API: non-finite normals are replaced by computed ones.
    let m = Mesh::new(
        vec![Vec3::ZERO, Vec3::X, Vec3::Y],
        vec![Vec3::NAN, Vec3::splat(f32::INFINITY), Vec3::Z],
        vec![[0, 1, 2]],
    )
    .unwrap();
    assert!(m.normals().iter().all(|n| *n == Vec3::Z), "{:?}", m.normals());
    // OBJ: the error names the file, the line and the vertex.
    for (text, want) in [
        (
            "v 0 0 0\nv 1 0 0\nv nan 1 0\nf 1 2 3\n",
            ["bad.obj:3", "vertex 3"],
        ),
        (
            "v 0 0 0\nv inf 0 0\nv 0 1 0\nf 1 2 3\n",
            ["bad.obj:2", "vertex 2"],
        ),
        (
            "v 0 0 0\nv 1 0 0\nv 0 -1e39 0\nf 1 2 3\n",
            ["bad.obj:3", "vertex 3"],
        ),
        (
            "v 0 0 0\nv 1 0 0\nv 0 1 0\nvn 0 0 1\nvn NaN 0 1\nf 1//1 2//2 3//1\n",
            ["bad.obj:5", "normal 2"],
        ),
    ] {
        let e = Mesh::from_obj_str(text, "bad.obj").unwrap_err().to_string();
        for w in want {
            assert!(e.contains(w), "error {e:?} should mention {w:?}");
        }
    }
    // Transforms: NaN, infinite, or singular: the entity is skipped and counted.
    for t in [
        Transform {
            translation: DVec3::new(f64::NAN, 0.0, 0.0),
            ..Default::default()
        },
        Transform {
            scale: Vec3::new(1.0, f32::INFINITY, 1.0),
            ..Default::default()
        },
        Transform {
            scale: Vec3::ZERO,
            ..Default::default()
        },
        Transform {
            rotation: Quat::from_xyzw(f32::NAN, 0.0, 0.0, 1.0),
            ..Default::default()
        },
    ] {
        let mut world = sphere_world(ShadingMode::Phong, Material::default());
        for tr in world.query_mut::<&mut Transform>() {
            *tr = t;
        }
        let (fb, stats) = render(&mut world, 32, 32);
        assert_eq!(stats.entities_nonfinite, 1, "{t:?}: {stats:?}");
        assert_eq!(stats.pixels_written, 0);
        assert!(fb.color().iter().all(|&c| c == 0));
    }
    // Camera: a clear error.
    let mut world = sphere_world(ShadingMode::Phong, Material::default());
    for c in world.query_mut::<&mut Camera>() {
        c.position.x = f64::NAN;
    }
    let mut fb = Framebuffer::new(8, 8).unwrap();
    let e = Renderer::new().render(&mut world, &mut fb).unwrap_err();
    assert!(matches!(e, RenderError::BadCamera(_)), "{e}");
    // A view magnified past what the clip coordinates hold: an error, not a picture
    // missing half its pixels; at the smallest view allowed the sphere fills it all.
    for (projection, filled) in [
        (Projection::Orthographic { half_extent: 1e-20 }, None),
        (Projection::Perspective { fov: 1e-20 }, None),
        (
            Projection::Orthographic {
                half_extent: MIN_VIEW,
            },
            Some(64),
        ),
        (Projection::Perspective { fov: MIN_VIEW }, Some(64)),
    ] {
        let mut world = sphere_world(ShadingMode::Gouraud, Material::default());
        for c in world.query_mut::<&mut Camera>() {
            c.projection = projection;
        }
        let mut fb = Framebuffer::new(8, 8).unwrap();
        match (Renderer::new().render(&mut world, &mut fb), filled) {
            (Err(e), None) => assert!(matches!(e, RenderError::BadCamera(_)), "{e}"),
            (Ok(stats), Some(n)) => assert_eq!(stats.pixels_written, n, "{projection:?}"),
            (r, _) => panic!("{projection:?}: {r:?}"),
        }
    }
    // Light: a NaN direction or radiance is ignored, as if absent.
    let (dark, _) = {
        let mut w = sphere_world(ShadingMode::Phong, Material::default());
        let lights: Vec<Entity> = w.query::<Entity>().with::<&Light>().iter().collect();
        for e in lights {
            w.despawn(e).unwrap();
        }
        render(&mut w, 32, 32)
    };
    for (k, l) in [
        Light::directional(Vec3::new(f32::NAN, 1.0, 1.0)),
        Light {
            intensity: f32::INFINITY,
            ..Light::directional(Vec3::Z)
        },
        Light::point(DVec3::new(0.0, f64::INFINITY, 0.0)),
    ]
    .into_iter()
    .enumerate()
    {
        let mut w = sphere_world(ShadingMode::Phong, Material::default());
        for x in w.query_mut::<&mut Light>() {
            *x = l;
        }
        let (fb, _) = render(&mut w, 32, 32);
        common::assert_identical(
            &fb,
            &dark,
            ("extremes_input", &format!("non-finite-light-{k}")),
            format_args!("{l:?}"),
        );
    }
}

/// OBJ text that is not a mesh: an error naming the file, not a panic.
#[test]
fn malformed_obj_text_is_an_error_not_a_panic() {
    for text in [
        "",
        "v 0 0 0\nv 1 0 0\n",
        "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 4\n",
        "v 0 0 zero\nf 1 2 3\n",
        "v nan 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n",
        "\u{0}\u{1}garbage\u{ff}",
        "f 1 2 3\n",
    ] {
        let err = Mesh::from_obj_str(text, "bad.obj");
        assert!(err.is_err(), "accepted {text:?}");
        let msg = err.unwrap_err().to_string();
        assert!(msg.contains("bad.obj"), "{msg}");
    }
}

/// Where the fuzz target's inputs are kept, from the crate's root: the hand-written seeds
/// it starts from, and every input it found crashing (kept after the fix).
const FUZZ_INPUTS: [&str; 2] = ["fuzz/seeds/obj_render", "tests/data/fuzz-regressions"];

/// Every fuzz seed and every saved fuzz regression goes through what the fuzz target
/// does: it loads or fails with a message naming the file, and renders in every mode and
/// both projections without panicking and with consistent counts. Both folders must be
/// there, and the replay must have replayed something.
#[test]
fn fuzz_regressions_replay() {
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR"));
    let mut replayed = 0;
    for folder in FUZZ_INPUTS {
        let dir = root.join(folder);
        let entries = std::fs::read_dir(&dir).unwrap_or_else(|e| panic!("{}: {e}", dir.display()));
        let mut n = 0;
        for entry in entries {
            let path = entry.unwrap().path();
            let name = path.file_name().unwrap().to_string_lossy();
            // The folder's README and dot files (.gitkeep) are not inputs.
            if name.ends_with(".md") || name.starts_with('.') {
                continue;
            }
            replay_obj(&std::fs::read(&path).unwrap(), &path.display().to_string());
            n += 1;
        }
        eprintln!("replayed {n} inputs of {folder}");
        replayed += n;
    }
    assert!(replayed > 0, "no input replayed from {FUZZ_INPUTS:?}");
}

/// What the fuzz target (`fuzz/fuzz_targets/obj_render.rs`) does with one input.
fn replay_obj(bytes: &[u8], name: &str) {
    let Ok(text) = std::str::from_utf8(bytes) else {
        return;
    };
    let mesh = match Mesh::from_obj_str(text, name) {
        Ok(m) => m,
        Err(e) => {
            assert!(
                e.to_string().starts_with(name),
                "{name}: error without the file: {e}"
            );
            return;
        }
    };
    for (mode, persp) in [
        (ShadingMode::Flat, false),
        (ShadingMode::Gouraud, true),
        (ShadingMode::Phong, false),
        (ShadingMode::Phong, true),
    ] {
        for m in [mesh.normalized(), mesh.clone()] {
            let (mut world, _) = scene::model(
                m,
                &SceneOptions {
                    mode,
                    ..Default::default()
                },
            );
            if persp {
                for cam in world.query_mut::<&mut Camera>() {
                    cam.projection = Projection::Perspective { fov: 0.8 };
                }
            }
            let (_, stats) = render(&mut world, 24, 16);
            assert!(
                stats.pixels_written <= 24 * 16 * stats.triangles_in.max(1) * 9,
                "{name}, {mode}: {stats:?}"
            );
            assert!(
                stats.triangles_back + stats.triangles_skipped <= stats.triangles_in,
                "{name}, {mode}: {stats:?}"
            );
        }
    }
}
