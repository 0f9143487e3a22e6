//! The seed scene against its exact answer (SEED_SCENE.md), computed in f64 by
//! `phong_raster::reference`: RMSE and maximum error over the pixels both cover, in
//! 8-bit steps, and the silhouette intersection-over-union.

use phong_raster::prelude::*;
use phong_raster::reference::{compare_nonblack, Accuracy, ExactSphere};

fn accuracy(mode: ShadingMode, w: u32, h: u32, slices: u32, stacks: u32, frame: f64) -> Accuracy {
    let opts = SceneOptions {
        mode,
        frame,
        ..Default::default()
    };
    let (mut world, _) = scene::seed(slices, stacks, &opts).unwrap();
    let mut fb = Framebuffer::new(w, h).unwrap();
    Renderer::new().render(&mut world, &mut fb).unwrap();
    let acc = compare_nonblack(&ExactSphere::seed(w, h), fb.color());
    eprintln!(
        "{mode} {w}x{h} {slices}x{stacks} frame {frame}: rmse {:.4} max {:.1} psnr {:.2} iou {:.5}",
        acc.rmse, acc.max, acc.psnr, acc.iou
    );
    acc
}

/// The limits of the issue, and Mesa llvmpipe's figures on the same scene, which we
/// must match or beat.
const LIMITS: [(ShadingMode, f64, f64); 3] = [
    (ShadingMode::Flat, 2.2, 1.98),
    (ShadingMode::Gouraud, 0.45, 0.40),
    (ShadingMode::Phong, 0.16, 0.14),
];

#[test]
fn seed_scene_640x480_128x64_meets_the_error_limits() {
    for (mode, limit, llvmpipe) in LIMITS {
        let acc = accuracy(mode, 640, 480, 128, 64, 0.0);
        // llvmpipe's figure is below the limit in every mode, so matching it
        // meets the limit too: one assertion, naming both.
        assert!(llvmpipe <= limit);
        assert!(
            acc.rmse <= llvmpipe,
            "{mode}: rmse {} worse than llvmpipe's {llvmpipe} (the limit is {limit})",
            acc.rmse
        );
        assert!(acc.iou >= 0.999, "{mode}: iou {}", acc.iou);
    }
}

#[test]
fn every_frame_of_a_turn_stays_within_the_limits() {
    // The exact image does not depend on the frame; the tessellated one does a little.
    for frame in [1.0, 7.0, 15.0, 29.0, 44.5, 60.0, 97.0] {
        for (mode, limit, _) in LIMITS {
            let acc = accuracy(mode, 640, 480, 128, 64, frame);
            assert!(acc.rmse <= limit, "{mode} frame {frame}: rmse {}", acc.rmse);
            assert!(acc.iou >= 0.999, "{mode} frame {frame}: iou {}", acc.iou);
        }
    }
}

#[test]
fn finer_tessellation_is_more_accurate() {
    for (mode, _, _) in LIMITS {
        let coarse = accuracy(mode, 320, 240, 16, 8, 0.0);
        let fine = accuracy(mode, 320, 240, 64, 32, 0.0);
        assert!(
            fine.rmse < coarse.rmse,
            "{mode}: {} !< {}",
            fine.rmse,
            coarse.rmse
        );
        assert!(fine.iou > coarse.iou, "{mode}");
    }
}
