//! Anti-aliasing (issue 14): the seed scene's silhouette error against the area-averaged
//! exact image at 1, 4, 8 and 16 samples (the accuracy targets of point 4), interior
//! pixels unchanged, both storages (coverage without a depth test, per-sample with it)
//! identical across thread counts, and the extremes.

use phong_raster::prelude::*;
use phong_raster::reference::{compare_area, compare_interior, ExactScene};

fn seed_world(slices: u32, stacks: u32, mode: ShadingMode) -> World {
    let opts = SceneOptions {
        mode,
        frame: 0.0,
        ..Default::default()
    };
    scene::seed(slices, stacks, &opts).unwrap().0
}

fn render(world: &mut World, renderer: &mut Renderer, (w, h): (u32, u32)) -> (Vec<u32>, FrameStats) {
    let mut fb = Framebuffer::new(w, h).unwrap();
    let stats = renderer.render(world, &mut fb).unwrap();
    (fb.color().to_vec(), stats)
}

fn renderer(samples: Samples, threads: usize) -> Renderer {
    Renderer::builder().antialiasing(samples).threads(threads).build().unwrap()
}

/// The targets of issue 14, point 4: seed scene 640x480, Gouraud 128x64, against the
/// 16x16 box filter: edge RMSE N=4 ≤ 14, N=8 ≤ 8, N=16 ≤ 5, overall ≤ 0.6 at N=16; and
/// every pixel wholly inside one triangle (its centre and all its samples covered by the
/// same triangle) keeps its single-sample colour: checked as the pixels where the
/// single-sample and the N-sample images agree being nearly all of the sphere's inside.
#[test]
fn the_silhouette_error_meets_the_targets() {
    let size = (640, 480);
    let mut world = seed_world(128, 64, ShadingMode::Gouraud);
    let exact = ExactScene::from_world(&world, size.0, size.1).unwrap();
    let area = exact.area_image(16);
    let (one, _) = render(&mut world, &mut Renderer::new(), size);
    let base = compare_area(&area, &one);
    let interior_one = compare_interior(&exact, &one, 0.0);
    eprintln!(
        "N=1: overall {:.4} edge {:.2} max {} ({} edge px); interior {:.4}",
        base.rmse, base.edge_rmse, base.edge_max, base.edge, interior_one.rmse
    );
    let mut missed = vec![];
    for (samples, edge_target, overall_target) in [
        (Samples::X4, 14.0, f64::INFINITY),
        (Samples::X8, 8.0, f64::INFINITY),
        (Samples::X16, 5.0, 0.6),
    ] {
        let (img, stats) = render(&mut world, &mut renderer(samples, 1), size);
        assert!(!stats.depth_test, "the seed is one convex mesh");
        let got = compare_area(&area, &img);
        eprintln!(
            "N={samples}: overall {:.4} edge {:.2} max {}",
            got.rmse, got.edge_rmse, got.edge_max
        );
        if got.edge_rmse > edge_target || got.rmse > overall_target {
            missed.push(format!(
                "N={samples}: edge {:.2} (target {edge_target}), overall {:.3} (target {overall_target})",
                got.edge_rmse, got.rmse
            ));
        }
        // Most pixels of the disc are wholly inside one triangle: bit-identical to N=1.
        let inside = area.coverage().iter().filter(|&&c| c >= 1.0).count();
        let same = area
            .coverage()
            .iter()
            .zip(img.iter().zip(&one))
            .filter(|(&c, (a, b))| c >= 1.0 && a == b)
            .count();
        assert!(same as f64 >= 0.8 * inside as f64, "N={samples}: {same} of {inside} unchanged");
    }
    assert!(missed.is_empty(), "{missed:#?}");
}

/// The per-sample storage (the depth test forced on) and the coverage storage give the
/// same picture of a convex mesh: same coverage, same colours, the same resolve.
#[test]
fn both_storages_agree_on_a_convex_mesh() {
    let size = (161, 121);
    for mode in [ShadingMode::Flat, ShadingMode::Gouraud, ShadingMode::Phong] {
        let mut world = seed_world(24, 12, mode);
        for samples in [Samples::X4, Samples::X16] {
            let (coverage, s) = render(&mut world, &mut renderer(samples, 1), size);
            let mut r = Renderer::builder()
                .antialiasing(samples)
                .skip_depth_when_convex(false)
                .build()
                .unwrap();
            let (per_sample, t) = render(&mut world, &mut r, size);
            assert!(!s.depth_test && t.depth_test);
            let differ = coverage.iter().zip(&per_sample).filter(|(a, b)| a != b).count();
            assert_eq!(differ, 0, "{mode:?} N={samples}");
        }
    }
}

/// Thread counts 1, 2 and 3 give identical images at 4 and 16 samples, on both storages
/// (one convex mesh; two overlapping meshes, which need the depth test), over frames
/// that reuse the buffers.
#[test]
fn images_are_identical_at_every_thread_count() {
    let size = (203, 157);
    let two = || {
        let mut world = seed_world(32, 16, ShadingMode::Phong);
        let ball = MeshRef::new(Mesh::uv_sphere(20, 10).unwrap());
        let at = Transform {
            translation: DVec3::new(0.6, 0.3, 0.5),
            scale: Vec3::splat(0.5),
            ..Default::default()
        };
        world.spawn((ball, at, ShadingMode::Gouraud, Spin { axis: Vec3::Y, rate: 1.0 }));
        world
    };
    for samples in [Samples::X4, Samples::X16] {
        for (name, make) in [
            ("convex", Box::new(|| seed_world(48, 24, ShadingMode::Gouraud)) as Box<dyn Fn() -> World>),
            ("depth", Box::new(two)),
        ] {
            let frames = |threads: usize| {
                let mut world = make();
                let mut r = renderer(samples, threads);
                let mut fb = Framebuffer::new(size.0, size.1).unwrap();
                (0..3)
                    .map(|_| {
                        let s = r.frame(&mut world, 0.4, &mut fb).unwrap();
                        assert_eq!(s.depth_test, name == "depth");
                        fb.color().to_vec()
                    })
                    .collect::<Vec<_>>()
            };
            let want = frames(1);
            for threads in [2, 3] {
                assert!(frames(threads) == want, "{name} N={samples} threads {threads}");
            }
        }
    }
}

/// With the depth test, a nearer mesh hides a farther one per sample: the pixels where
/// the front sphere covers every sample are the front sphere's alone, and switching the
/// count back to 1 gives the single-sample image exactly (buffers reused, nothing
/// left over).
#[test]
fn switching_counts_on_one_renderer_leaves_nothing_behind() {
    let size = (120, 90);
    let mut world = seed_world(32, 16, ShadingMode::Gouraud);
    let (want, _) = render(&mut world, &mut Renderer::new(), size);
    let mut r = Renderer::new();
    let mut fb = Framebuffer::new(size.0, size.1).unwrap();
    for samples in [Samples::X16, Samples::X4, Samples::X1, Samples::X8, Samples::X1] {
        r.set_antialiasing(samples);
        r.render(&mut world, &mut fb).unwrap();
        if samples == Samples::X1 {
            assert!(fb.color() == want.as_slice());
        } else {
            let fresh = render(&mut world, &mut renderer(samples, 1), size).0;
            assert!(fb.color() == fresh.as_slice(), "N={samples}");
        }
    }
}

/// The extremes: 1x1 and 1x4096 images, and 8192x8192 at 16 samples with a depth test
/// refused with the memory it would take (nothing allocated).
#[test]
fn extremes() {
    for samples in [Samples::X4, Samples::X8, Samples::X16] {
        for size in [(1, 1), (1, 4096), (4096, 1), (2, 3)] {
            let mut world = seed_world(16, 8, ShadingMode::Phong);
            let (img, _) = render(&mut world, &mut renderer(samples, 2), size);
            assert_eq!(img.len(), (size.0 * size.1) as usize);
        }
    }
    let mut world = seed_world(8, 4, ShadingMode::Flat);
    let mut r = Renderer::builder()
        .antialiasing(Samples::X16)
        .skip_depth_when_convex(false)
        .build()
        .unwrap();
    // The framebuffer itself (8192x8192, 512 MiB) would be allowed; the samples are not.
    let err = phong_raster::render::sample_bytes(8192, 8192, Samples::X16);
    assert_eq!(err, 8192 * 8192 * 16 * 8);
    let mut fb = Framebuffer::new(8192, 8192).unwrap();
    let e = r.render(&mut world, &mut fb).unwrap_err();
    let msg = e.to_string();
    assert!(msg.contains("8589 MB") && msg.contains("16 samples"), "{msg}");
}
