//! For issue 13 point 4: per image size and budget on the seed scene, what the budget
//! chooses, and per mode the coarsest fixed UV-sphere level of the ladder whose
//! *measured* interior RMSE (against the exact answer, 2 px margin) and silhouette
//! (distance from the exact circle of the pixels whose coverage differs) are within the
//! budget: the best fixed setting of each mode, chosen afterwards. One line each,
//! `size budget what mode slices stacks measured`, for the timing script
//! (`scripts/budget_bench.sh`) to bench.
//!
//! `cargo run --release --example budget_cases`

use phong_raster::budget::Budget;
use phong_raster::lod::{self, Detail, SPHERE_LADDER};
use phong_raster::prelude::*;
use phong_raster::reference::{compare_interior, ExactScene};

fn silhouette(fb: &Framebuffer, w: u32, h: u32) -> f64 {
    let r = 0.4 * f64::from(w.min(h));
    let (cx, cy) = (f64::from(w) / 2.0, f64::from(h) / 2.0);
    let mut worst: f64 = 0.0;
    for j in 0..h {
        for i in 0..w {
            let (x, y) = (f64::from(i) + 0.5 - cx, f64::from(j) + 0.5 - cy);
            let d = (x * x + y * y).sqrt();
            if (d < r) != fb.pixel(i, j).is_some_and(|p| p != 0) {
                worst = worst.max((d - r).abs());
            }
        }
    }
    worst
}

fn main() {
    let budgets = [0.3f32, 1.0, 3.0];
    for (w, h) in [(160u32, 120u32), (640, 480), (1920, 1080)] {
        let mut measured = Vec::new();
        for mode in ShadingMode::ALL {
            for &s in &SPHERE_LADDER {
                let opts = SceneOptions {
                    mode,
                    ..Default::default()
                };
                let (mut world, _) = scene::seed(s, s / 2, &opts).unwrap();
                let exact = ExactScene::from_world(&world, w, h).unwrap();
                let mut fb = Framebuffer::new(w, h).unwrap();
                Renderer::new().render(&mut world, &mut fb).unwrap();
                let rmse = compare_interior(&exact, fb.color(), 2.0).rmse;
                measured.push((mode, s, rmse, silhouette(&fb, w, h)));
            }
        }
        for b in budgets {
            let (mut world, e) = scene::seed(128, 64, &SceneOptions::default()).unwrap();
            lod::apply_budget(&mut world, Budget::new(b, 0.5).unwrap());
            let mut fb = Framebuffer::new(w, h).unwrap();
            Renderer::new().render(&mut world, &mut fb).unwrap();
            let (m, s, t) = world.get::<&Detail>(e).unwrap().chosen().unwrap();
            println!("{w}x{h} {b} budget {m} {s} {t} -");
            for mode in ShadingMode::ALL {
                if let Some(&(_, s, rmse, _)) = measured
                    .iter()
                    .find(|(m, _, rmse, sil)| *m == mode && *rmse <= f64::from(b) && *sil <= 0.5)
                {
                    println!("{w}x{h} {b} fixed {mode} {s} {} {rmse:.3}", s / 2);
                }
            }
        }
    }
}
