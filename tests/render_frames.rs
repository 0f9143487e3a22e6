//! Whole frames rendered headlessly: coverage (each pixel exactly once), culling,
//! normals under non-uniform scale against the exact ellipsoid, and real models.

mod common;

use common::Rng;
use phong_raster::internals::raster::ScreenVertex;
use phong_raster::prelude::*;
use phong_raster::testing::{assert_frame, Tolerance};

fn sv(x: f32, y: f32) -> ScreenVertex<0> {
    common::sv(x, y, 0.5, 1.0, [])
}

use common::coverage_counts as counts;

#[test]
fn fan_covers_its_polygon_exactly_once() {
    // A fan of 37 triangles around an off-grid centre, rim on a circle of radius 40.
    let (cx, cy, r) = (50.3f32, 49.7f32, 40.0f32);
    let n = 37;
    let rim: Vec<(f32, f32)> = (0..n)
        .map(|k| {
            let a = k as f32 / n as f32 * std::f32::consts::TAU;
            (cx + r * a.cos(), cy + r * a.sin())
        })
        .collect();
    let tris: Vec<_> = (0..n)
        .map(|k| {
            let (a, b) = (rim[k], rim[(k + 1) % n]);
            [sv(cx, cy), sv(a.0, a.1), sv(b.0, b.1)]
        })
        .collect();
    let c = counts(&tris, 100, 100);
    assert!(c.iter().all(|&k| k <= 1), "a pixel was written twice");
    // Every pixel centre safely inside the rim polygon is covered.
    let inner = r * (std::f32::consts::PI / n as f32).cos() - 0.01;
    for j in 0..100 {
        for i in 0..100 {
            let (x, y) = (i as f32 + 0.5 - cx, j as f32 + 0.5 - cy);
            if (x * x + y * y).sqrt() < inner {
                assert_eq!(c[j * 100 + i], 1, "pinhole at {i},{j}");
            }
            if (x * x + y * y).sqrt() > r + 0.01 {
                assert_eq!(c[j * 100 + i], 0, "outside write at {i},{j}");
            }
        }
    }
}

#[test]
fn jittered_grid_covers_its_square_exactly_once() {
    // A 12x12 grid of quads over [8, 120]², interior vertices jittered, split along
    // alternating diagonals, both windings mixed.
    let n = 12;
    let (x0, size) = (8.0f32, 112.0f32);
    let mut rng = Rng(0x9E3779B97F4A7C15);
    let mut p = vec![(0.0f32, 0.0f32); (n + 1) * (n + 1)];
    for j in 0..=n {
        for i in 0..=n {
            let mut x = x0 + size * i as f32 / n as f32;
            let mut y = x0 + size * j as f32 / n as f32;
            if i > 0 && i < n {
                x += (rng.next() - 0.5) * 6.0;
            }
            if j > 0 && j < n {
                y += (rng.next() - 0.5) * 6.0;
            }
            p[j * (n + 1) + i] = (x, y);
        }
    }
    let v = |i: usize, j: usize| {
        let (x, y) = p[j * (n + 1) + i];
        sv(x, y)
    };
    let mut tris = vec![];
    for j in 0..n {
        for i in 0..n {
            let (a, b, c, d) = (v(i, j), v(i + 1, j), v(i + 1, j + 1), v(i, j + 1));
            if (i + j) % 2 == 0 {
                tris.push([a, b, c]);
                tris.push([a, d, c]); // the other winding
            } else {
                tris.push([a, b, d]);
                tris.push([b, c, d]);
            }
        }
    }
    let c = counts(&tris, 128, 128);
    for j in 0..128 {
        for i in 0..128 {
            let inside = (8..120).contains(&i) && (8..120).contains(&j);
            assert_eq!(c[j * 128 + i], inside as u32, "pixel {i},{j}");
        }
    }
}

#[test]
fn sphere_pixels_are_written_exactly_once() {
    for mode in ShadingMode::ALL {
        let opts = SceneOptions {
            mode,
            frame: 11.0,
            ..Default::default()
        };
        let (mut world, _) = scene::seed(128, 64, &opts).unwrap();
        let mut fb = Framebuffer::new(640, 480).unwrap();
        let stats = Renderer::new().render(&mut world, &mut fb).unwrap();
        let covered = fb.color().iter().filter(|&&c| c != 0).count() as u64;
        // Each pixel belongs to exactly one front face: a second write of the same pixel
        // would count in pixels_written without adding a covered pixel.
        assert_eq!(stats.pixels_written, covered, "{mode}");
        assert_eq!(stats.triangles_in, 16128);
        assert_eq!(stats.triangles_front(), 16128 - stats.triangles_back);
    }
}

#[test]
fn sphere_through_the_raster_has_no_double_writes_or_pinholes() {
    // The sphere's front faces projected by hand (seed camera: r = 192 px at 640x480)
    // into an additive count buffer.
    let mesh = Mesh::uv_sphere(128, 64).unwrap();
    let rot = scene::seed_rotation(5.0);
    let (w, h, r) = (640usize, 480usize, 192.0f32);
    let mut tris = vec![];
    for (t, n) in mesh.triangles().iter().zip(mesh.face_normals()) {
        if (rot * *n).z <= 0.0 {
            continue;
        }
        let s = t.map(|i| {
            let p = rot * mesh.positions()[i as usize];
            sv(w as f32 / 2.0 + p.x * r, h as f32 / 2.0 - p.y * r)
        });
        tris.push(s);
    }
    let c = counts(&tris, w, h);
    assert!(c.iter().all(|&k| k <= 1), "a pixel was written twice");
    for j in 0..h {
        for i in 0..w {
            let x = (i as f32 + 0.5 - w as f32 / 2.0) / r;
            let y = (h as f32 / 2.0 - (j as f32 + 0.5)) / r;
            // Well inside the tessellated outline (cos(pi/128) of the radius).
            if x * x + y * y < 0.995 {
                assert_eq!(c[j * w + i], 1, "pinhole at {i},{j}");
            }
        }
    }
}

fn one_triangle_world(winding_ccw: bool) -> World {
    let p = if winding_ccw {
        vec![
            Vec3::new(-0.5, -0.5, 0.0),
            Vec3::new(0.5, -0.5, 0.0),
            Vec3::new(0.0, 0.5, 0.0),
        ]
    } else {
        vec![
            Vec3::new(-0.5, -0.5, 0.0),
            Vec3::new(0.0, 0.5, 0.0),
            Vec3::new(0.5, -0.5, 0.0),
        ]
    };
    let mesh = Mesh::with_computed_normals(p, vec![[0, 1, 2]]).unwrap();
    scene::model(
        mesh,
        &SceneOptions {
            frame: 0.0,
            ..Default::default()
        },
    )
    .0
}

#[test]
fn back_faces_write_nothing() {
    let mut fb = Framebuffer::new(64, 64).unwrap();
    for ccw in [true, false] {
        let mut world = one_triangle_world(ccw);
        // Face the camera exactly (no seed tilt).
        for t in world.query_mut::<&mut Transform>() {
            t.rotation = Quat::IDENTITY;
        }
        let stats = Renderer::new().render(&mut world, &mut fb).unwrap();
        let lit = fb.color().iter().filter(|&&c| c != 0).count();
        if ccw {
            assert!(lit > 300, "front face drew {lit} pixels");
            assert_eq!(stats.triangles_back, 0);
        } else {
            assert_eq!(lit, 0, "back face drew pixels");
            assert_eq!(stats.pixels_written, 0);
            assert_eq!(stats.triangles_back, 1);
        }
    }
}

/// The exact image of the ellipsoid `x²/a² + y²/b² + z²/c² = 1` turned by `angle` about
/// Z, seen by the seed camera, Phong-lit in f64 with the seed material and light: each
/// covered pixel `round(255·c)`, the rest black (a covered pixel is never black: the
/// ambient term alone is 0.4 on green and blue).
fn exact_ellipsoid(w: u32, h: u32, axes: DVec3, angle: f64) -> Framebuffer {
    let r = 0.8 * f64::from(w.min(h)) / 2.0;
    let l = DVec3::new(-1.0, 1.0, 1.0).normalize();
    let (s, c) = angle.sin_cos();
    let mut out = vec![0u32; (w * h) as usize];
    for j in 0..h {
        for i in 0..w {
            let x = (f64::from(i) + 0.5 - f64::from(w) / 2.0) / r;
            let y = (f64::from(h) / 2.0 - (f64::from(j) + 0.5)) / r;
            // Into model space (rotation about Z keeps the view ray along Z).
            let (mx, my) = (c * x + s * y, -s * x + c * y);
            let q = 1.0 - (mx / axes.x).powi(2) - (my / axes.y).powi(2);
            if q <= 0.0 {
                continue;
            }
            let mz = axes.z * q.sqrt();
            let nm = DVec3::new(mx / axes.x.powi(2), my / axes.y.powi(2), mz / axes.z.powi(2));
            let n = DVec3::new(c * nm.x - s * nm.y, s * nm.x + c * nm.y, nm.z).normalize();
            let nl = n.dot(l);
            let rv = (2.0 * nl * n - l).z;
            let spec = if nl > 0.0 { rv.clamp(0.0, 1.0).powi(4) } else { 0.0 };
            let d = 0.6 * nl.max(0.0) + 0.4;
            let [r8, g8, b8] = [0.7 * spec, d + 0.7 * spec, d + 0.7 * spec]
                .map(|v| (255.0 * v.clamp(0.0, 1.0)).round() as u32);
            out[(j * w + i) as usize] = (r8 << 16) | (g8 << 8) | b8;
        }
    }
    Framebuffer::from_pixels(w, h, &out).unwrap()
}

#[test]
fn non_uniform_scale_is_lit_as_the_exact_ellipsoid() {
    let (w, h) = (400u32, 400u32);
    let axes = DVec3::new(1.2, 0.6, 0.9);
    let angle = 30f64.to_radians();
    let exact = exact_ellipsoid(w, h, axes, angle);
    for (mode, limit) in [(ShadingMode::Phong, 0.15), (ShadingMode::Gouraud, 0.3)] {
        let (mut world, e) = scene::model(
            Mesh::uv_sphere(256, 128).unwrap(),
            &SceneOptions {
                mode,
                ..Default::default()
            },
        );
        *world.get::<&mut Transform>(e).unwrap() = Transform {
            translation: DVec3::ZERO,
            rotation: Quat::from_rotation_z(angle as f32),
            scale: axes.as_vec3(),
        };
        let mut fb = Framebuffer::new(w, h).unwrap();
        Renderer::new().render(&mut world, &mut fb).unwrap();
        // RMSE over the pixels both cover, IoU of the covered (non-black) pixels.
        let f = assert_frame(
            &fb,
            &exact,
            &Tolerance::new().rmse(limit).iou(0.998),
            common::artefacts("render_frames", &format!("ellipsoid-{mode}")),
        );
        eprintln!("ellipsoid {mode}: rmse {:.3}, iou {:.5}", f.rmse, f.iou);
    }
}

/// The shared models the README names: its commands load spot and suzanne, its speed
/// section times the bunny and the teapot.
const README_MODELS: [&str; 4] = ["spot.obj", "suzanne.obj", "stanford-bunny.obj", "teapot.obj"];

/// The models of `../shared/models` the README's text names by path
/// (`../shared/models/NAME.obj`), besides [`README_MODELS`].
fn models_in_the_readme() -> Vec<String> {
    let readme = std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/README.md")).unwrap();
    let mut names: Vec<String> = readme
        .split("shared/models/")
        .skip(1)
        .map(|rest| {
            let end = rest.find(|c: char| !(c.is_ascii_alphanumeric() || "._-".contains(c)));
            rest[..end.unwrap_or(rest.len())]
                .trim_end_matches('.')
                .to_string()
        })
        .filter(|name| name.ends_with(".obj"))
        .chain(README_MODELS.map(String::from))
        .collect();
    names.sort();
    names.dedup();
    names
}

/// Every model of `../shared/models` loads, framed, and renders in every mode. Without the
/// folder the test is skipped with a note, except in CI (`CI=true`) or with
/// `PHONG_RASTER_REQUIRE_MODELS=1`, where it fails.
#[test]
fn every_shared_model_loads_and_renders_in_every_mode() {
    let Some(dir) = common::models_dir("every_shared_model_loads_and_renders_in_every_mode") else {
        return;
    };
    let mut files: Vec<_> = std::fs::read_dir(&dir)
        .unwrap()
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.extension().is_some_and(|x| x == "obj"))
        .collect();
    files.sort();
    assert!(
        files.len() >= 7,
        "expected the 7 shared models, found {}",
        files.len()
    );
    let found: Vec<String> = files
        .iter()
        .map(|p| p.file_name().unwrap().to_string_lossy().into_owned())
        .collect();
    for name in models_in_the_readme() {
        assert!(
            found.contains(&name),
            "the README names {name}, which is not in {}: {found:?}",
            dir.display()
        );
    }
    let mut fb = Framebuffer::new(160, 120).unwrap();
    for path in files {
        let mesh = Mesh::from_obj_file(&path)
            .unwrap_or_else(|e| panic!("{e}"))
            .normalized();
        let tris = mesh.triangles().len();
        let (mut world, e) = scene::model(mesh, &SceneOptions::default());
        for mode in ShadingMode::ALL {
            *world.get::<&mut ShadingMode>(e).unwrap() = mode;
            let stats = Renderer::new().render(&mut world, &mut fb).unwrap();
            let lit = fb.color().iter().filter(|&&c| c != 0).count();
            eprintln!("{}: {tris} triangles, {mode}: {lit} pixels", path.display());
            assert!(lit > 500, "{} {mode}: only {lit} pixels", path.display());
            assert!(stats.triangles_front() > 0);
        }
    }
}

#[test]
fn many_entities_share_one_mesh() {
    let mesh = MeshRef::new(Mesh::uv_sphere(24, 12).unwrap());
    let (mut world, _) = scene::seed(8, 4, &SceneOptions::default()).unwrap();
    for k in 0..1000 {
        let (x, y) = ((k % 40) as f64 * 0.06 - 1.2, (k / 40) as f64 * 0.09 - 1.1);
        world.spawn((
            mesh.clone(),
            Transform {
                translation: DVec3::new(x, y, -1.0),
                scale: Vec3::splat(0.03),
                ..Default::default()
            },
            Material::default(),
            ShadingMode::Gouraud,
        ));
    }
    assert_eq!(std::sync::Arc::strong_count(&mesh.0), 1001);
    let mut fb = Framebuffer::new(320, 240).unwrap();
    let stats = Renderer::new().render(&mut world, &mut fb).unwrap();
    assert_eq!(stats.entities, 1001);
    assert!(stats.pixels_written > 5000);
}
