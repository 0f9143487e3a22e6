//! The seed scene against the exact image averaged over each pixel's area (issue 14, step 3):
//! a 16×16 box filter of the analytic sphere. The overall RMSE (every pixel either image
//! touches) and the edge RMSE (the pixels the exact silhouette crosses) of today's Gouraud
//! render, beside its interior figure, and of an exact 4×4 supersampling of the sphere.
//!
//! The figures are printed, not asserted (issue 14 quotes them: overall 3.45, twelve times the
//! interior 0.29; edge 31.2, max 129, over 1420 pixels; 4×4 supersampling 4.0 on the edge).
//! What is asserted is what must hold whatever the renderer: the edge is the partly covered
//! pixels, its error dwarfs the shading error, and a better answer scores better.

use phong_raster::prelude::*;
use phong_raster::reference::{compare_area, compare_interior, ExactScene};

#[test]
fn the_area_averaged_reference_measures_the_silhouette_error() {
    let (w, h) = (640, 480);
    let opts = SceneOptions {
        mode: ShadingMode::Gouraud,
        frame: 0.0,
        ..Default::default()
    };
    let (mut world, _) = scene::seed(128, 64, &opts).unwrap();
    let mut fb = Framebuffer::new(w, h).unwrap();
    Renderer::new().render(&mut world, &mut fb).unwrap();
    let exact = ExactScene::from_world(&world, w, h).unwrap();

    let t = std::time::Instant::now();
    let area = exact.area_image(16);
    eprintln!("16x16 area image: {:.2?}", t.elapsed());
    let interior = compare_interior(&exact, fb.color(), 0.0);
    let got = compare_area(&area, fb.color());
    eprintln!(
        "Gouraud 128x64: interior rmse {:.4}; overall rmse {:.4} over {} pixels ({:.1}x the interior); \
         edge rmse {:.2} max {} over {} pixels",
        interior.rmse,
        got.rmse,
        got.touched,
        got.rmse / interior.rmse,
        got.edge_rmse,
        got.edge_max,
        got.edge
    );

    // The edge pixels are those whose 16x16 coverage is strictly between 0 and 1.
    let crossing = area.coverage().iter().filter(|&&f| f > 0.0 && f < 1.0).count();
    assert_eq!(got.edge, crossing);
    assert_eq!(got.edge, area.edge_pixels());
    assert!(got.edge > 0);
    // At the silhouette the error is one of coverage, far above the shading error.
    assert!(
        got.edge_rmse >= 10.0 * interior.rmse,
        "edge {} !>= 10 x interior {}",
        got.edge_rmse,
        interior.rmse
    );

    // An exact 4x4 supersampling of the sphere is a better answer, and scores better.
    let t = std::time::Instant::now();
    let ss4 = exact.area_image(4).quantized();
    eprintln!("4x4 area image: {:.2?}", t.elapsed());
    let better = compare_area(&area, &ss4);
    eprintln!(
        "exact 4x4 supersampling: overall rmse {:.4} over {} pixels; edge rmse {:.2} max {} over {} pixels",
        better.rmse, better.touched, better.edge_rmse, better.edge_max, better.edge
    );
    assert_eq!(better.edge, got.edge);
    assert!(
        better.edge_rmse < got.edge_rmse,
        "4x4 supersampling {} !< renderer {}",
        better.edge_rmse,
        got.edge_rmse
    );
}
