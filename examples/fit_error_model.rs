//! Fits the interior shading error model of `phong_raster::budget` to measurements:
//! the seed scene (frame 0, orthographic, its material and light) at 640x480, each mode
//! at `slices = 2·stacks ∈ {16 … 512}`, interior RMSE (2-pixel margin) against the exact
//! answer; least squares of `RMSE² = A·x² + b·x` (`x = Δ^p`, `A = a²`), each point
//! weighted by `1/RMSE²` so that every tessellation counts alike. Prints the constants
//! and the data, measured against modelled, as the module doc of `budget` holds them.
//!
//! `cargo run --release --example fit_error_model`

use phong_raster::budget::{fit, shading_error};
use phong_raster::prelude::*;
use phong_raster::reference::{compare_interior, ExactScene};

fn main() {
    let (w, h) = (640, 480);
    let slices = [16u32, 32, 64, 128, 256, 512];
    let mut table = vec![Vec::new(); slices.len()];
    for mode in ShadingMode::ALL {
        let p = fit(mode).p;
        let mut rows = Vec::new();
        for &s in &slices {
            let opts = SceneOptions {
                mode,
                ..Default::default()
            };
            let (mut world, _) = scene::seed(s, s / 2, &opts).expect("the seed scene");
            let exact = ExactScene::from_world(&world, w, h).expect("an exact answer");
            let mut fb = Framebuffer::new(w, h).expect("a framebuffer");
            Renderer::new().render(&mut world, &mut fb).expect("a frame");
            let rmse = compare_interior(&exact, fb.color(), 2.0).rmse;
            let step = std::f64::consts::TAU / f64::from(s);
            rows.push((step.powi(p), rmse));
        }
        // Weighted normal equations for (A, b).
        let (mut sxx, mut sxy, mut syy, mut rx, mut ry) = (0.0, 0.0, 0.0, 0.0, 0.0);
        for &(x, r) in &rows {
            let wgt = 1.0 / (r * r).powi(2);
            let (u, v, t) = (x * x, x, r * r);
            sxx += wgt * u * u;
            sxy += wgt * u * v;
            syy += wgt * v * v;
            rx += wgt * u * t;
            ry += wgt * v * t;
        }
        let det = sxx * syy - sxy * sxy;
        let a2 = (rx * syy - ry * sxy) / det;
        let b = (sxx * ry - sxy * rx) / det;
        println!("{mode:8} p {p}  a {:.3}  b {:.3}", a2.max(0.0).sqrt(), b);
        for (i, &(_, r)) in rows.iter().enumerate() {
            let step = std::f64::consts::TAU / f64::from(slices[i]);
            table[i].push((r, shading_error(mode, step, 1.0)));
        }
    }
    println!("\nslices  measured / modelled (flat, gouraud, phong; the modelled from budget::fit)");
    for (i, row) in table.iter().enumerate() {
        print!("{:6}", slices[i]);
        for (m, e) in row {
            print!("  {m:.3} / {e:.3}");
        }
        println!();
    }
}
