//! The error budget on the shared OBJ models (issue 13 points 2 and 3): each model in the
//! seed's place (orthographic camera, the seed's light and material), over image sizes
//! 40x30 to 1920x1080 and budgets of 0.3, 1 and 3 steps (silhouette 0.5 px), drawn with
//! the mode and level the budget chose, against the full-detail Phong render of the same
//! view: the interior RMSE (pixels whose 5x5 neighbourhood the reference covers, and that
//! the budget's frame covers too) is within the budget in at least 95 % of the cases and
//! within 1.5× of it in all; the bunny has simplified levels ready.
//!
//! `cargo test --release --test budget_models -- --nocapture` prints the table of the
//! README (predicted against measured).

mod common;

use phong_raster::budget::Budget;
use phong_raster::lod::{self, Detail};
use phong_raster::prelude::*;

const MARGIN: i64 = 2;
const BUDGETS: [f32; 3] = [0.3, 1.0, 3.0];
const SIZES: [(u32, u32); 4] = [(40, 30), (160, 120), (640, 480), (1920, 1080)];
const MODELS: [&str; 4] = ["stanford-bunny.obj", "teapot.obj", "spot.obj", "suzanne.obj"];

fn world(mesh: &MeshRef) -> World {
    let (world, e) = scene::model(Mesh::uv_sphere(4, 2).unwrap(), &SceneOptions::default());
    *world.get::<&mut MeshRef>(e).unwrap() = mesh.clone();
    *world.get::<&mut ShadingMode>(e).unwrap() = ShadingMode::Phong;
    world
}

fn frame(world: &mut World, w: u32, h: u32) -> Framebuffer {
    let mut fb = Framebuffer::new(w, h).unwrap();
    let mut renderer = Renderer::builder().threads(2).build().unwrap();
    renderer.render(world, &mut fb).unwrap();
    fb
}

/// RMSE (8-bit steps) of `fb` against `reference` over the interior, and its pixels.
fn interior_rmse(reference: &Framebuffer, fb: &Framebuffer) -> (f64, usize) {
    let (w, h) = (i64::from(reference.width()), i64::from(reference.height()));
    let covered = |f: &Framebuffer, x: i64, y: i64| {
        x >= 0 && y >= 0 && x < w && y < h && f.pixel(x as u32, y as u32).is_some_and(|p| p != 0)
    };
    let (mut sum, mut n) = (0.0, 0usize);
    for y in 0..h {
        for x in 0..w {
            let inside =
                (-MARGIN..=MARGIN).all(|dy| (-MARGIN..=MARGIN).all(|dx| covered(reference, x + dx, y + dy)));
            if !inside || !covered(fb, x, y) {
                continue;
            }
            let a = reference.rgb(x as u32, y as u32).unwrap();
            let b = fb.rgb(x as u32, y as u32).unwrap();
            for k in 0..3 {
                let d = f64::from(a[k]) - f64::from(b[k]);
                sum += d * d;
            }
            n += 1;
        }
    }
    if n == 0 {
        (0.0, 0)
    } else {
        ((sum / (3 * n) as f64).sqrt(), n)
    }
}

#[test]
fn the_budget_holds_on_the_shared_models() {
    let Some(dir) = common::models_dir("budget_models") else {
        return;
    };
    println!(
        "{:<30} {:>6} {:>9} {:>9} {:>9}  chosen",
        "case", "budget", "predicted", "measured", "triangles"
    );
    let (mut within, mut cases, mut coarser) = (0, 0, 0);
    for name in MODELS {
        let full = MeshRef::new(Mesh::from_obj_file(dir.join(name)).unwrap().normalized());
        let n = full.0.triangles().len();
        if name == "stanford-bunny.obj" {
            let levels = phong_raster::mesh_levels::levels_for(&full);
            assert!(levels.levels().len() >= 4, "{:?}", levels.levels());
        }
        for (w, h) in SIZES {
            let reference = frame(&mut world(&full), w, h);
            for b in BUDGETS {
                let mut world = world(&full);
                lod::apply_budget(&mut world, Budget::new(b, 0.5).unwrap());
                let fb = frame(&mut world, w, h);
                let (measured, pixels) = interior_rmse(&reference, &fb);
                let mut q = world.query::<(&Detail, &MeshRef)>();
                let (d, mesh) = q.iter().next().unwrap();
                let c = d.choice().unwrap();
                let t = mesh.0.triangles().len();
                println!(
                    "{:<30} {:>6} {:>9.3} {:>9.3} {:>9}  {} over {pixels} px",
                    format!("{name} {w}x{h}"),
                    b,
                    c.error,
                    measured,
                    t,
                    c.mode
                );
                assert!(
                    measured <= 1.5 * f64::from(b),
                    "{name} {w}x{h} budget {b}: measured {measured:.3} ({} {t} triangles)",
                    c.mode
                );
                cases += 1;
                within += usize::from(measured <= f64::from(b));
                coarser += usize::from(t < n);
            }
        }
    }
    println!("within the budget: {within} of {cases}; a coarser level in {coarser}");
    assert!(
        within * 100 >= 95 * cases,
        "only {within} of {cases} within the budget"
    );
}
