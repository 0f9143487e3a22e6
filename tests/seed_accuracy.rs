//! The seed scene against its exact answer (SEED_SCENE.md), computed in f64 by
//! `phong_raster::testing::ExactScene`: RMSE and maximum error over the pixels both cover,
//! in 8-bit steps, and the silhouette intersection-over-union. A frame beyond its limits
//! writes its actual, exact and diff images (named in the failure).

mod common;

use phong_raster::prelude::*;
use phong_raster::testing::{check_exact, ExactScene, Failure, Figures, Tolerance};

/// The seed scene (`slices`×`stacks`, `frame`) drawn with `mode` at `w`×`h` against its
/// exact answer, held to `limits`; prints the figures either way.
fn accuracy(
    mode: ShadingMode,
    (w, h): (u32, u32),
    (slices, stacks): (u32, u32),
    frame: f64,
    limits: &Tolerance,
) -> Result<Figures, Failure> {
    let opts = SceneOptions {
        mode,
        frame,
        ..Default::default()
    };
    let (mut world, _) = scene::seed(slices, stacks, &opts).unwrap();
    let mut fb = Framebuffer::new(w, h).unwrap();
    Renderer::new().render(&mut world, &mut fb).unwrap();
    let exact = ExactScene::from_world(&world, w, h).unwrap();
    let name = format!("{mode}-{w}x{h}-{slices}x{stacks}-frame-{frame}");
    let result = check_exact(&fb, &exact, limits, common::artefacts("seed_accuracy", &name));
    if let Some(f) = result.as_ref().map_or_else(Failure::figures, Some) {
        eprintln!(
            "{mode} {w}x{h} {slices}x{stacks} frame {frame}: rmse {:.4} max {:.1} psnr {:.2} iou {:.5}",
            f.rmse,
            f64::from(f.max),
            f.psnr,
            f.iou
        );
    }
    result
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
        // llvmpipe's figure is below the limit in every mode, so matching it
        // meets the limit too: one assertion, naming both.
        assert!(llvmpipe <= limit);
        let limits = Tolerance::new().rmse(llvmpipe).iou(0.999);
        if let Err(failure) = accuracy(mode, (640, 480), (128, 64), 0.0, &limits) {
            panic!("{mode}: not as good as llvmpipe's rmse {llvmpipe} (the limit is {limit}): {failure}");
        }
    }
}

#[test]
fn every_frame_of_a_turn_stays_within_the_limits() {
    // The exact image does not depend on the frame; the tessellated one does a little.
    for frame in [1.0, 7.0, 15.0, 29.0, 44.5, 60.0, 97.0] {
        for (mode, limit, _) in LIMITS {
            let limits = Tolerance::new().rmse(limit).iou(0.999);
            if let Err(failure) = accuracy(mode, (640, 480), (128, 64), frame, &limits) {
                panic!("{mode} frame {frame}: {failure}");
            }
        }
    }
}

#[test]
fn finer_tessellation_is_more_accurate() {
    let figures = |mode, tess| accuracy(mode, (320, 240), tess, 0.0, &Tolerance::new()).unwrap();
    for (mode, _, _) in LIMITS {
        let coarse = figures(mode, (16, 8));
        let fine = figures(mode, (64, 32));
        assert!(
            fine.rmse < coarse.rmse,
            "{mode}: {} !< {}",
            fine.rmse,
            coarse.rmse
        );
        assert!(fine.iou > coarse.iou, "{mode}");
    }
}
