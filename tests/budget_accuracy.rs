//! The error budget held to the exact answer (issue 13 point 3): over image sizes from
//! 16x12 to 3840x2160, budgets of 0.1, 0.3, 1 and 3 steps (silhouette 0.5 px), the seed
//! scene and a perspective row of spheres at several distances, the interior RMSE
//! (2 px from the silhouettes) of what the budget chose, against
//! `reference::ExactScene`, is within the budget in at least 95 % of the cases and
//! within 1.5× of it in all; and the seed's silhouette (the distance from the exact
//! circle of every pixel whose coverage differs) within 1.5× of its budget.
//!
//! The 4K frames are drawn for the seed only at the two middle budgets (where a fine
//! level is needed for the silhouette, not for the colour); the rest of the grid covers
//! every regime. `cargo test --release --test budget_accuracy -- --nocapture` prints
//! the table of the README (predicted against measured); with `BUDGET_DEBUG=1` also each
//! entity's own figures.

use phong_raster::budget::Budget;
use phong_raster::lod::{self, Detail};
use phong_raster::prelude::*;
use phong_raster::reference::{compare_interior, ExactScene};

const MARGIN: f64 = 2.0;
const BUDGETS: [f32; 4] = [0.1, 0.3, 1.0, 3.0];

/// One measured case.
struct Case {
    what: String,
    budget: f32,
    predicted: f64,
    measured: f64,
    silhouette: Option<f64>,
    chosen: String,
}

/// A row of four unit spheres at distances 3 to 24 along the view, under the seed's light
/// and material, seen by a 50° perspective camera.
fn perspective_row() -> World {
    let mut world = World::new();
    world.spawn((Camera::perspective(50f32.to_radians())
        .look_at(DVec3::new(0.0, 0.0, 0.0), DVec3::new(0.0, 0.0, -1.0)),));
    world.spawn((Light::directional(scene::seed_light_direction()),));
    let ball = MeshRef::new(Mesh::uv_sphere(32, 16).unwrap());
    // Screen directions (tan of the angle off the axis) where no sphere hides another.
    let at = [
        (3.0, -0.35, 0.0),
        (6.0, 0.15, 0.1),
        (12.0, 0.42, -0.1),
        (24.0, 0.55, 0.2),
    ];
    for (z, sx, sy) in at {
        let at = Transform {
            translation: DVec3::new(sx * z, sy * z, -z),
            ..Default::default()
        };
        world.spawn((ball.clone(), at, Material::default(), ShadingMode::Gouraud));
    }
    world
}

fn measure(world: &mut World, w: u32, h: u32, budget: f32, what: &str, seed: bool) -> Case {
    lod::apply_budget(world, Budget::new(budget, 0.5).unwrap());
    let mut fb = Framebuffer::new(w, h).unwrap();
    let mut renderer = Renderer::builder().threads(2).build().unwrap();
    renderer.render(world, &mut fb).unwrap();
    let exact = ExactScene::from_world(world, w, h).unwrap();
    let acc = compare_interior(&exact, fb.color(), MARGIN);
    // The frame's predicted RMSE: the entities' predictions weighted by their pixels.
    let (mut sum, mut pixels) = (0.0, 0.0);
    let mut chosen = Vec::new();
    for d in world.query::<&Detail>().iter() {
        if let (Some(c), Some(seen), Some((m, s, t))) = (d.choice(), d.seen(), d.chosen()) {
            sum += seen.pixels * c.error * c.error;
            pixels += seen.pixels;
            chosen.push(format!("{m} {s}x{t}"));
        }
    }
    let predicted = (sum / pixels).sqrt();
    let silhouette = seed.then(|| seed_silhouette(&fb, w, h));
    if std::env::var("BUDGET_DEBUG").is_ok() {
        let interior = exact.interior(MARGIN);
        for (e, d) in world.query::<(Entity, &Detail)>().iter() {
            let (mut sum, mut n) = (0.0, 0usize);
            for j in 0..h {
                for i in 0..w {
                    let p = (j * w + i) as usize;
                    if !interior[p] || exact.entity_at(i, j) != Some(e) {
                        continue;
                    }
                    let c = exact.shade(i, j).unwrap();
                    let f = fb.rgb(i, j).unwrap();
                    for k in 0..3 {
                        let d = f64::from(f[k]) - (255.0 * c[k]).round();
                        sum += d * d;
                    }
                    n += 3;
                }
            }
            println!(
                "  {what} {w}x{h} {budget}: {:?} predicted {:.3} measured {:.3} over {}",
                d.chosen(),
                d.choice().unwrap().error,
                (sum / n as f64).sqrt(),
                n / 3
            );
        }
    }
    Case {
        what: format!("{what} {w}x{h}"),
        budget,
        predicted,
        measured: if acc.measured == 0 { 0.0 } else { acc.rmse },
        silhouette,
        chosen: chosen.join(", "),
    }
}

/// The seed's silhouette error: the largest distance from the exact circle (radius
/// `0.4·min(W, H)` about the centre) of a pixel centre whose coverage differs from it.
fn seed_silhouette(fb: &Framebuffer, w: u32, h: u32) -> f64 {
    let r = 0.4 * f64::from(w.min(h));
    let (cx, cy) = (f64::from(w) / 2.0, f64::from(h) / 2.0);
    let mut worst: f64 = 0.0;
    for j in 0..h {
        for i in 0..w {
            let (x, y) = (f64::from(i) + 0.5 - cx, f64::from(j) + 0.5 - cy);
            let d = (x * x + y * y).sqrt();
            let inside = d < r;
            let drawn = fb.pixel(i, j).is_some_and(|p| p != 0);
            if inside != drawn {
                worst = worst.max((d - r).abs());
            }
        }
    }
    worst
}

#[test]
fn the_budget_holds_against_the_exact_answer() {
    let mut cases = Vec::new();
    for (w, h) in [(16, 12), (160, 120), (640, 480), (1920, 1080), (3840, 2160)] {
        for b in BUDGETS {
            if w == 3840 && !(b == 0.3 || b == 1.0) {
                continue;
            }
            let (mut world, _) = scene::seed(128, 64, &SceneOptions::default()).unwrap();
            cases.push(measure(&mut world, w, h, b, "seed", true));
            if w < 3840 {
                let mut world = perspective_row();
                cases.push(measure(&mut world, w, h, b, "perspective", false));
            }
        }
    }
    println!(
        "{:<24} {:>6} {:>9} {:>9} {:>10}  chosen",
        "case", "budget", "predicted", "measured", "silhouette"
    );
    for c in &cases {
        println!(
            "{:<24} {:>6} {:>9.3} {:>9.3} {:>10}  {}",
            c.what,
            c.budget,
            c.predicted,
            c.measured,
            c.silhouette.map_or("-".into(), |s| format!("{s:.2}")),
            c.chosen
        );
    }
    let within = cases.iter().filter(|c| c.measured <= f64::from(c.budget)).count();
    println!("within the budget: {within} of {}", cases.len());
    for c in &cases {
        assert!(
            c.measured <= 1.5 * f64::from(c.budget),
            "{} budget {}: measured {:.3} ({})",
            c.what,
            c.budget,
            c.measured,
            c.chosen
        );
        if let Some(s) = c.silhouette {
            assert!(
                s <= 1.5 * 0.5,
                "{} budget {}: silhouette {s:.2} px",
                c.what,
                c.budget
            );
        }
    }
    assert!(
        within * 100 >= 95 * cases.len(),
        "only {within} of {} cases within the budget",
        cases.len()
    );
}
