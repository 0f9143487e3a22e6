//! Scene files held to their exact answers: the renders of scenes of spheres under other
//! cameras and lights than the seed's (perspective and orthographic, directional and
//! point lights, several, coloured), against `reference::ExactScene` (ray-traced in
//! f64), over the pixels at least 2 pixels from every silhouette, and their silhouettes
//! by IoU over all pixels.
//!
//! `cargo test --release --test scene_accuracy -- --nocapture` prints the figures.
#![cfg(feature = "scene-file")]

use phong_raster::optics::pack;
use phong_raster::prelude::*;
use phong_raster::reference::{compare_interior, Accuracy, ExactScene, ExactSphere};
use phong_raster::scene::file::{self, Scene};
use std::path::PathBuf;

/// Colour error is measured this far from every silhouette, in pixels.
const MARGIN: f64 = 2.0;

fn path(p: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join(p)
}

fn load(p: &str) -> Scene {
    file::load(path(p)).unwrap_or_else(|e| panic!("{e}"))
}

/// The scene rendered at its size and compared with its exact answer.
fn accuracy(scene: &mut Scene, what: &str) -> Accuracy {
    let (w, h) = scene.size.unwrap_or((640, 480));
    let mut fb = Framebuffer::new(w, h).unwrap();
    let mut renderer = scene.renderer_builder().threads(2).build().unwrap();
    renderer.render(&mut scene.world, &mut fb).unwrap();
    let exact = ExactScene::from_world(&scene.world, w, h)
        .unwrap_or_else(|e| panic!("{what}: {e}"))
        .with_background(pack(scene.background));
    let acc = compare_interior(&exact, fb.color(), MARGIN);
    println!(
        "{what:<44} rmse {:.3}  max {:>3}  iou {:.5}  ({} pixels measured of {} covered)",
        acc.rmse, acc.max, acc.iou, acc.measured, acc.both
    );
    assert!(
        acc.measured > 1000,
        "{what}: only {} pixels measured",
        acc.measured
    );
    acc
}

#[test]
fn the_issues_perspective_scene_of_two_overlapping_spheres() {
    // 640x480, 256x128 spheres, perspective, the spheres overlap on screen and meet in
    // space, a point and a directional light, materials that are not the seed's.
    let mut scene = load("tests/data/scenes/accuracy.toml");
    assert!(matches!(scene.camera.projection, Projection::Perspective { .. }));
    assert_eq!(scene.size, Some((640, 480)));
    for (mode, limit) in [(ShadingMode::Phong, 0.15), (ShadingMode::Gouraud, 0.4)] {
        scene.set_mode(mode);
        for frame in [0.0, 45.0] {
            scene.set_frame(frame);
            let acc = accuracy(&mut scene, &format!("accuracy.toml {mode} frame {frame}"));
            assert!(
                acc.rmse <= limit,
                "{mode} frame {frame}: RMSE {} > {limit}",
                acc.rmse
            );
            assert!(acc.iou >= 0.999, "{mode} frame {frame}: IoU {}", acc.iou);
        }
    }
}

#[test]
fn the_depth_test_decides_where_the_spheres_meet() {
    // The exact answer sees both spheres, and the nearer one where they overlap; so does
    // the render (a wrong order would cost far more than the limits above).
    let scene = load("tests/data/scenes/accuracy.toml");
    let exact = ExactScene::from_world(&scene.world, 640, 480).unwrap();
    let seen: std::collections::BTreeSet<Entity> = (0..480)
        .flat_map(|j| (0..640).map(move |i| (i, j)))
        .filter_map(|(i, j)| exact.entity_at(i, j))
        .collect();
    assert_eq!(seen.len(), 2);
}

#[test]
fn an_orthographic_scene_under_three_coloured_lights() {
    let mut scene = load("tests/data/scenes/accuracy_ortho.toml");
    assert!(matches!(scene.camera.projection, Projection::Orthographic { .. }));
    for (mode, limit) in [(ShadingMode::Phong, 0.15), (ShadingMode::Gouraud, 0.4)] {
        scene.set_mode(mode);
        let acc = accuracy(&mut scene, &format!("accuracy_ortho.toml {mode}"));
        assert!(acc.rmse <= limit, "{mode}: RMSE {}", acc.rmse);
        assert!(acc.iou >= 0.999, "{mode}: IoU {}", acc.iou);
    }
}

#[test]
fn seed_toml_has_the_seed_scenes_exact_answer() {
    let scene = load("assets/scenes/seed.toml");
    let exact = ExactScene::from_world(&scene.world, 640, 480).unwrap();
    assert_eq!(exact.image(), ExactSphere::seed(640, 480).image());
}

#[test]
fn the_three_modes_side_by_side_converge_to_one_answer() {
    // modes.toml at the tessellation of the issue's accuracy figures: every sphere in
    // Phong shading at 256x128 is within the Phong limit, and the three spheres are the
    // same image (orthographic, one directional light).
    let mut scene = load("assets/scenes/modes.toml");
    scene.set_sphere_tessellation(256, 128).unwrap();
    scene.set_mode(ShadingMode::Phong);
    let acc = accuracy(&mut scene, "modes.toml, all Phong at 256x128");
    assert!(acc.rmse <= 0.15 && acc.iou >= 0.999, "{acc:?}");
    // The file as it is (32x16): flat, Gouraud and Phong each against the same answer.
    let mut scene = load("assets/scenes/modes.toml");
    let (w, h) = scene.size.unwrap();
    let mut fb = Framebuffer::new(w, h).unwrap();
    Renderer::new().render(&mut scene.world, &mut fb).unwrap();
    let exact = ExactScene::from_world(&scene.world, w, h).unwrap();
    let interior = exact.interior(MARGIN);
    let mut err = [0.0f64; 3];
    let mut count = [0usize; 3];
    for j in 0..h {
        for i in 0..w {
            let p = (j * w + i) as usize;
            let (Some(e), Some(c)) = (exact.entity_at(i, j), exact.shade(i, j)) else {
                continue;
            };
            if !interior[p] {
                continue;
            }
            let k = scene.entities.iter().position(|s| s.entity == e).unwrap();
            let got = fb.rgb(i, j).unwrap();
            for (g, x) in got.iter().zip(c) {
                err[k] += (f64::from(*g) - (255.0 * x).round()).powi(2);
            }
            count[k] += 3;
        }
    }
    let rmse: Vec<f64> = (0..3).map(|k| (err[k] / count[k] as f64).sqrt()).collect();
    println!(
        "modes.toml at 32x16: flat {:.2}, gouraud {:.2}, phong {:.2}",
        rmse[0], rmse[1], rmse[2]
    );
    // The lecture's order: flat worst, Phong best.
    assert!(rmse[0] > rmse[1] && rmse[1] > rmse[2], "{rmse:?}");
}

#[test]
fn the_field_of_a_thousand_spheres() {
    // Perspective, a directional and a point light, 1000 spheres that hide one another,
    // in Phong shading at 128x64 (the file's 32x16 Gouraud measured RMSE 4.3, IoU 0.993 at
    // 640x360: its polygons' silhouettes lie inside the true ones).
    let mut scene = load("assets/scenes/field.toml");
    scene.size = Some((480, 270));
    scene.set_mode(ShadingMode::Phong);
    scene.set_sphere_tessellation(128, 64).unwrap();
    let acc = accuracy(&mut scene, "field.toml in Phong at 128x64");
    assert!(acc.iou >= 0.999, "{acc:?}");
    assert!(acc.rmse <= 0.15, "{acc:?}");
}
