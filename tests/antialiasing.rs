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
    Renderer::builder()
        .antialiasing(samples)
        .threads(threads)
        .build()
        .unwrap()
}

/// The targets of issue 14, point 4: seed scene 640x480, Gouraud, against the 16x16 box
/// filter: edge RMSE N=4 ≤ 14, N=8 ≤ 8, N=16 ≤ 5, overall ≤ 0.6 at N=16.
///
/// At the 128x64 tessellation N=4 meets its target (13.7) but N=8 (8.8) and
/// N=16 (7.1) cannot: the mesh's silhouette is a polygon inscribed in the exact circle,
/// on average about 0.04 pixel inside it at 640x480, an error that no sampling of the
/// mesh removes (5.61 of the edge RMSE and 0.685 of the overall, whatever N: see
/// [`no_sampling_of_the_128x64_mesh_meets_the_16_sample_targets`]). With a 512x256
/// sphere, whose polygon is 16 times closer, the targets hold; both are asserted, the
/// 128x64 figures as the bounds they now are (so a regression fails), the 512x256 ones as
/// the targets. Also: pixels wholly inside the disc mostly keep their
/// single-sample colour exactly (the silhouette's neighbours aside).
#[test]
fn the_silhouette_error_meets_the_targets() {
    let size = (640, 480);
    let mut missed = vec![];
    for ((slices, stacks), targets) in [
        (
            (128, 64),
            [
                (Samples::X4, 14.0, 1.6),
                (Samples::X8, 8.9, 1.1),
                (Samples::X16, 7.1, 0.9),
            ],
        ),
        (
            (512, 256),
            [
                (Samples::X4, 14.0, f64::INFINITY),
                (Samples::X8, 8.0, f64::INFINITY),
                (Samples::X16, 5.0, 0.6),
            ],
        ),
    ] {
        let mut world = seed_world(slices, stacks, ShadingMode::Gouraud);
        let exact = ExactScene::from_world(&world, size.0, size.1).unwrap();
        let area = exact.area_image(16);
        let (one, _) = render(&mut world, &mut Renderer::new(), size);
        let base = compare_area(&area, &one);
        let interior_one = compare_interior(&exact, &one, 0.0);
        eprintln!(
            "{slices}x{stacks} N=1: overall {:.4} edge {:.2} max {} ({} edge px); interior {:.4}",
            base.rmse, base.edge_rmse, base.edge_max, base.edge, interior_one.rmse
        );
        let mut last = base.edge_rmse;
        for (samples, edge_target, overall_target) in targets {
            let (img, stats) = render(&mut world, &mut renderer(samples, 1), size);
            assert!(!stats.depth_test, "the seed is one convex mesh");
            let got = compare_area(&area, &img);
            eprintln!(
                "{slices}x{stacks} N={samples}: overall {:.4} edge {:.2} max {}",
                got.rmse, got.edge_rmse, got.edge_max
            );
            if got.edge_rmse > edge_target || got.rmse > overall_target || got.edge_rmse >= last {
                missed.push(format!(
                    "{slices}x{stacks} N={samples}: edge {:.2} (target {edge_target}), overall {:.3} (target {overall_target})",
                    got.edge_rmse, got.rmse
                ));
            }
            last = got.edge_rmse;
            let inside = area.coverage().iter().filter(|&&c| c >= 1.0).count();
            let same = area
                .coverage()
                .iter()
                .zip(img.iter().zip(&one))
                .filter(|(&c, (a, b))| c >= 1.0 && a == b)
                .count();
            assert!(
                same as f64 >= 0.98 * inside as f64,
                "N={samples}: {same} of {inside} unchanged"
            );
        }
    }
    assert!(missed.is_empty(), "{missed:#?}");
}

/// What any box-filtered renderer of a mesh tends to as its samples grow: the mesh drawn
/// 16 times larger each way, one sample per pixel, and averaged over each 16x16 block,
/// which puts its 256 samples of a pixel exactly on the 16x16 area image's own sample
/// points, so that what is left is the mesh against the sphere (its polygon silhouette,
/// and its Gouraud colours), not sampling. For 128x64 at 640x480 that floor is above the
/// issue's 16-sample targets (edge 5.61 > 5, overall 0.685 > 0.6): no sample pattern
/// reaches them with that mesh, and at 8 samples (target 8) the pattern's own error would
/// have to be below √(8² − 5.61²) = 5.7, where the pattern in use (the best 8-rooks
/// pattern of all 8! by `samples::edge_error`) gives about √(8.82² − 5.61²) = 6.8 (its
/// 8.82 in the test above). The 512x256 mesh's floor is far below.
#[test]
fn no_sampling_of_the_128x64_mesh_meets_the_16_sample_targets() {
    let (w, h, k) = (640u32, 480u32, 16u32);
    let area = ExactScene::from_world(&seed_world(128, 64, ShadingMode::Gouraud), w, h)
        .unwrap()
        .area_image(k);
    for ((slices, stacks), floor_above) in [((128, 64), true), ((512, 256), false)] {
        let mut world = seed_world(slices, stacks, ShadingMode::Gouraud);
        let (big, _) = render(&mut world, &mut Renderer::new(), (w * k, h * k));
        let n = k * k;
        let mut out = vec![0u32; (w * h) as usize];
        for (p, o) in out.iter_mut().enumerate() {
            let (i, j) = (p as u32 % w, p as u32 / w);
            let mut sum = [0u32; 3];
            for y in 0..k {
                let row = ((j * k + y) * w * k + i * k) as usize;
                for &c in &big[row..row + k as usize] {
                    sum[0] += (c >> 16) & 0xff;
                    sum[1] += (c >> 8) & 0xff;
                    sum[2] += c & 0xff;
                }
            }
            let r = sum.map(|s| (s + n / 2) / n);
            *o = (r[0] << 16) | (r[1] << 8) | r[2];
        }
        let got = compare_area(&area, &out);
        eprintln!(
            "{slices}x{stacks} with {n} samples per pixel: edge {:.2} (max {}), overall {:.3}",
            got.edge_rmse, got.edge_max, got.rmse
        );
        if floor_above {
            assert!(got.edge_rmse > 5.0 && got.rmse > 0.6, "{got:?}");
        } else {
            assert!(got.edge_rmse < 1.0 && got.rmse < 0.2, "{got:?}");
        }
    }
}

/// The coverage storage (no depth test) against the per-sample storage (the depth test
/// forced on, true multisampling everywhere) on a convex mesh: they differ only on the
/// mesh's inner edges, where the coverage storage keeps the single-sample colour, so by
/// at most the colour step across an inner edge (small for Gouraud and Phong), and their
/// silhouettes score alike against the exact image.
#[test]
fn both_storages_agree_on_a_convex_mesh() {
    let size = (161, 121);
    for mode in [ShadingMode::Gouraud, ShadingMode::Phong] {
        let mut world = seed_world(48, 24, mode);
        let exact = ExactScene::from_world(&world, size.0, size.1).unwrap();
        let area = exact.area_image(16);
        for samples in [Samples::X4, Samples::X16] {
            let (coverage, s) = render(&mut world, &mut renderer(samples, 1), size);
            let mut r = Renderer::builder()
                .antialiasing(samples)
                .skip_depth_when_convex(false)
                .build()
                .unwrap();
            let (per_sample, t) = render(&mut world, &mut r, size);
            assert!(!s.depth_test && t.depth_test);
            let worst = coverage
                .iter()
                .zip(&per_sample)
                .map(|(&a, &b)| {
                    (0..3)
                        .map(|k| ((a >> (8 * k)) & 0xFF).abs_diff((b >> (8 * k)) & 0xFF))
                        .max()
                        .unwrap()
                })
                .max()
                .unwrap();
            assert!(worst <= 12, "{mode:?} N={samples}: {worst}");
            let (a, b) = (compare_area(&area, &coverage), compare_area(&area, &per_sample));
            assert!(
                (a.edge_rmse - b.edge_rmse).abs() < 1.0,
                "{mode:?} N={samples}: {} vs {}",
                a.edge_rmse,
                b.edge_rmse
            );
        }
    }
}

/// In the coverage storage every pixel the silhouette does not cross keeps its
/// single-sample colour exactly: the anti-aliased image differs from the plain one only
/// next to the silhouette (within two pixels of a pixel the exact silhouette crosses).
/// (Gouraud and Phong: a flat-shaded mesh takes the per-sample storage, below.)
#[test]
fn only_the_silhouette_changes_without_a_depth_test() {
    let size = (320, 240);
    for mode in [ShadingMode::Gouraud, ShadingMode::Phong] {
        let mut world = seed_world(64, 32, mode);
        let area = ExactScene::from_world(&world, size.0, size.1)
            .unwrap()
            .area_image(16);
        let (one, _) = render(&mut world, &mut Renderer::new(), size);
        let (w, h) = (size.0 as usize, size.1 as usize);
        let edge = |i: usize, j: usize| {
            (j.saturating_sub(2)..(j + 3).min(h)).any(|y| {
                (i.saturating_sub(2)..(i + 3).min(w)).any(|x| {
                    let c = area.coverage()[y * w + x];
                    c > 0.0 && c < 1.0
                })
            })
        };
        for samples in [Samples::X4, Samples::X8, Samples::X16] {
            let (img, _) = render(&mut world, &mut renderer(samples, 2), size);
            let mut changed = 0;
            for j in 0..h {
                for i in 0..w {
                    if img[j * w + i] != one[j * w + i] {
                        changed += 1;
                        assert!(
                            edge(i, j),
                            "{mode:?} N={samples}: pixel ({i}, {j}) changed off the silhouette"
                        );
                    }
                }
            }
            assert!(changed > 100, "{mode:?} N={samples}: {changed}");
        }
    }
}

/// A flat-shaded mesh's colour jumps at every inner edge, so its facet edges are
/// anti-aliased too (it takes the per-sample storage even without a depth test): pixels
/// far from the silhouette change, and each changed pixel is a blend of the facets
/// around it (every channel within the range of the single-sample colours of its 3x3
/// neighbourhood).
#[test]
fn flat_facet_edges_are_blended() {
    let size = (320, 240);
    let (w, h) = (size.0 as usize, size.1 as usize);
    let mut world = seed_world(32, 16, ShadingMode::Flat);
    let area = ExactScene::from_world(&world, size.0, size.1)
        .unwrap()
        .area_image(16);
    let (one, _) = render(&mut world, &mut Renderer::new(), size);
    let near_silhouette = |i: usize, j: usize| {
        (j.saturating_sub(3)..(j + 4).min(h)).any(|y| {
            (i.saturating_sub(3)..(i + 4).min(w)).any(|x| {
                let c = area.coverage()[y * w + x];
                c < 1.0
            })
        })
    };
    let channel = |c: u32, k: usize| (c >> (8 * k)) & 0xFF;
    for samples in [Samples::X4, Samples::X16] {
        let (img, stats) = render(&mut world, &mut renderer(samples, 2), size);
        assert!(!stats.depth_test);
        let mut inner = 0;
        for j in 1..h - 1 {
            for i in 1..w - 1 {
                let p = j * w + i;
                if img[p] == one[p] || near_silhouette(i, j) {
                    continue;
                }
                inner += 1;
                for k in 0..3 {
                    let around = (j - 1..=j + 1).flat_map(|y| (i - 1..=i + 1).map(move |x| y * w + x));
                    let (lo, hi) = around.fold((255, 0), |(lo, hi), q| {
                        let v = channel(one[q], k);
                        (v.min(lo), v.max(hi))
                    });
                    let v = channel(img[p], k);
                    assert!(
                        (lo..=hi).contains(&v),
                        "N={samples} ({i}, {j}) channel {k}: {v} outside {lo}..={hi}"
                    );
                }
            }
        }
        assert!(inner > 500, "N={samples}: only {inner} inner pixels blended");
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
        world.spawn((
            ball,
            at,
            ShadingMode::Gouraud,
            Spin {
                axis: Vec3::Y,
                rate: 1.0,
            },
        ));
        world
    };
    for samples in [Samples::X4, Samples::X16] {
        for (name, make) in [
            (
                "convex",
                Box::new(|| seed_world(48, 24, ShadingMode::Gouraud)) as Box<dyn Fn() -> World>,
            ),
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

/// A camera so close that the near plane cuts the sphere (faces to clip): the coverage
/// storage has no exact silhouette then, and the frame takes the per-sample storage; the
/// cut is drawn without panic and alike at every thread count.
#[test]
fn faces_crossing_the_near_plane() {
    let size = (96, 72);
    for samples in [Samples::X4, Samples::X16] {
        let frames = |threads: usize| {
            let mut world = seed_world(32, 16, ShadingMode::Gouraud);
            for cam in world.query_mut::<&mut Camera>() {
                *cam =
                    Camera::perspective(90f32.to_radians()).look_at(DVec3::new(0.3, 0.2, 1.02), DVec3::ZERO);
            }
            let (img, stats) = render(&mut world, &mut renderer(samples, threads), size);
            assert!(stats.triangles_clipped > 0, "{stats:?}");
            img
        };
        let want = frames(1);
        assert!(want.iter().any(|&c| c != 0));
        for threads in [2, 3] {
            assert!(frames(threads) == want, "N={samples} threads {threads}");
        }
    }
}

/// Textured entities are anti-aliased like the others (the textured colour rows go into
/// the band's multisampled storage): on the textured seed sphere (Phong and Gouraud, a
/// smooth texture) the silhouette's error against the exact area-averaged textured image
/// drops at 4 and 16 samples on both storages (coverage without a depth test,
/// per-sample with it), the interior stays within a step of the single-sample frame,
/// and 1 and 2 threads agree.
#[test]
fn textured_entities_are_anti_aliased() {
    use phong_raster::texture::{self, Filter, Texture};
    let size = (240, 180);
    let tex = Texture::new(texture::smooth(128, 64).unwrap(), Filter::Bilinear);
    for mode in [ShadingMode::Gouraud, ShadingMode::Phong] {
        let opts = SceneOptions {
            mode,
            frame: 5.0,
            material: Material {
                color: Vec3::ONE,
                ..Default::default()
            },
        };
        let (mut world, e) = scene::seed(3, 2, &opts).unwrap();
        let mesh = MeshRef::new(Mesh::uv_sphere_textured(96, 48).unwrap());
        world.insert(e, (mesh, tex.clone())).unwrap();
        let exact = ExactScene::from_world(&world, size.0, size.1).unwrap();
        let area = exact.area_image(16);
        let (one, _) = render(&mut world, &mut Renderer::new(), size);
        let base = compare_area(&area, &one);
        for skip_depth in [true, false] {
            for samples in [Samples::X4, Samples::X16] {
                let build = |threads| {
                    Renderer::builder()
                        .antialiasing(samples)
                        .skip_depth_when_convex(skip_depth)
                        .threads(threads)
                        .build()
                        .unwrap()
                };
                let (img, stats) = render(&mut world, &mut build(1), size);
                assert_eq!(stats.depth_test, !skip_depth);
                let (two, _) = render(&mut world, &mut build(2), size);
                assert!(img == two, "{mode:?} N={samples}: 1 and 2 threads differ");
                let got = compare_area(&area, &img);
                eprintln!(
                    "{mode:?} depth {} N={samples}: edge {:.2} (N=1 {:.2}), overall {:.3}",
                    !skip_depth, got.edge_rmse, base.edge_rmse, got.rmse
                );
                assert!(
                    got.edge_rmse < 0.6 * base.edge_rmse,
                    "{mode:?} depth {} N={samples}: edge {} against {} at N=1",
                    !skip_depth,
                    got.edge_rmse,
                    base.edge_rmse
                );
                assert!(
                    got.rmse < base.rmse,
                    "{mode:?} depth {} N={samples}: overall {} against {} at N=1",
                    !skip_depth,
                    got.rmse,
                    base.rmse
                );
                // Inside the disc (every pixel of a 5x5 block wholly covered) nothing is
                // lost: pixels keep their single-sample colour within a few steps, but for
                // the few at the poles, where the pole triangles' texture coordinates
                // differ widely and each is shaded at the pixel centre.
                let (w, h) = (size.0 as usize, size.1 as usize);
                let (mut inside, mut off) = (0, 0);
                for j in 2..h - 2 {
                    for i in 2..w - 2 {
                        if (j - 2..=j + 2).all(|y| (i - 2..=i + 2).all(|x| area.coverage()[y * w + x] >= 1.0))
                        {
                            inside += 1;
                            let (a, b) = (img[j * w + i], one[j * w + i]);
                            let d = (0..3)
                                .map(|k| ((a >> (8 * k)) & 0xFF).abs_diff((b >> (8 * k)) & 0xFF))
                                .max()
                                .unwrap();
                            off += usize::from(d > 8);
                        }
                    }
                }
                assert!(
                    off * 1000 < inside,
                    "{mode:?} depth {} N={samples}: {off} of {inside} interior pixels off",
                    !skip_depth
                );
            }
        }
    }
}
