//! The scan conversion at its extremes (issue 4): sub-pixel triangles, slivers, triangles
//! spanning 1e8 pixels or beyond the integer range, vertices on pixel centres and edges,
//! the near plane, and image sizes from 1x1 to 16384x16 and 8192x8192.
//!
//! Each test prints its figures with `eprintln!` (see them with `--nocapture`).

mod common;

use common::{flat_world, render, sphere_world, sv, tri_mesh, Rng};
use phong_raster::glam::Vec4;
use phong_raster::internals::raster::{
    clip_triangle, scan_triangle, to_screen, ClipVertex, Clipped, Scissor, ScreenVertex,
};
use phong_raster::prelude::*;

/// How many of the clip-space `tris` cover each pixel, through what the fill system does
/// with them (clip, divide, fan the cut polygons, scan).
fn count_buffer<const PERSP: bool>(tris: &[[Vec4; 3]], w: usize, h: usize) -> Vec<u8> {
    let mut count = vec![0u8; w * h];
    let (hw, hh) = (w as f32 * 0.5, h as f32 * 0.5);
    let scissor = Scissor {
        width: w,
        row0: 0,
        row1: h,
    };
    for t in tris {
        let cv = t.map(|pos| ClipVertex::<0> { pos, attrs: [] });
        let mut scan = |s: &[ScreenVertex<0>; 3]| {
            scan_triangle(s, scissor, |_, j, i0, i1| {
                for c in &mut count[j * w + i0..j * w + i1] {
                    *c += 1;
                }
            });
        };
        match clip_triangle(&cv) {
            Clipped::Inside => scan(&cv.map(|v| to_screen::<0, PERSP>(&v, hw, hh))),
            Clipped::Outside => {}
            Clipped::Cut(poly) => {
                let v = poly.vertices();
                for k in 1..v.len() - 1 {
                    scan(&[v[0], v[k], v[k + 1]].map(|v| to_screen::<0, PERSP>(&v, hw, hh)));
                }
            }
        }
    }
    count
}

/// How many of the screen-space `tris` cover each pixel.
fn screen_count(tris: &[[(f32, f32); 3]], w: usize, h: usize) -> Vec<u32> {
    let tris: Vec<_> = tris
        .iter()
        .map(|t| t.map(|(x, y)| sv::<0>(x, y, 0.5, 1.0, [])))
        .collect();
    common::coverage_counts(&tris, w, h)
}

/// Sub-pixel triangles cover a pixel exactly when they hold its centre.
#[test]
fn sub_pixel_triangles_cover_only_their_centres() {
    // Misses every centre.
    assert!(screen_count(&[[(2.1, 2.1), (2.4, 2.1), (2.1, 2.4)]], 8, 8)
        .iter()
        .all(|&c| c == 0));
    // Holds the centre (2.5, 2.5) of pixel (2, 2).
    let c = screen_count(&[[(2.4, 2.4), (2.7, 2.45), (2.45, 2.7)]], 8, 8);
    assert_eq!(c.iter().map(|&x| x as usize).sum::<usize>(), 1);
    assert_eq!(c[2 * 8 + 2], 1);
    // Many random tiny triangles: coverage agrees with an f64 inside test.
    let mut rng = Rng(12345);
    let mut hits = 0;
    for _ in 0..20000 {
        let (cx, cy) = (rng.next() * 6.0 + 1.0, rng.next() * 6.0 + 1.0);
        let t: [(f32, f32); 3] =
            [0, 1, 2].map(|_| (cx + rng.next() * 0.8 - 0.4, cy + rng.next() * 0.8 - 0.4));
        let c = screen_count(&[t], 8, 8);
        let area = |a: (f32, f32), b: (f32, f32), p: (f64, f64)| {
            (f64::from(b.0) - f64::from(a.0)) * (p.1 - f64::from(a.1))
                - (p.0 - f64::from(a.0)) * (f64::from(b.1) - f64::from(a.1))
        };
        for j in 0..8 {
            for i in 0..8 {
                let p = (i as f64 + 0.5, j as f64 + 0.5);
                let e = [area(t[0], t[1], p), area(t[1], t[2], p), area(t[2], t[0], p)];
                let strictly_in = e.iter().all(|&x| x > 1e-9) || e.iter().all(|&x| x < -1e-9);
                let strictly_out = e.iter().any(|&x| x > 1e-9) && e.iter().any(|&x| x < -1e-9);
                let got = c[j * 8 + i];
                assert!(got <= 1);
                if strictly_in {
                    assert_eq!(got, 1, "{t:?} should cover pixel ({i}, {j})");
                    hits += 1;
                }
                if strictly_out {
                    assert_eq!(got, 0, "{t:?} should not cover pixel ({i}, {j})");
                }
            }
        }
    }
    assert!(hits > 1000, "{hits}");
}

/// Slivers 1e-4 pixels wide and 1e4 pixels long: no panic, at most the centres they
/// hold, and two slivers sharing their long edge never cover a pixel twice.
#[test]
fn slivers_are_exact_and_shared_edges_hold() {
    let (w, h) = (10_010usize, 24usize);
    let mut total = 0;
    for k in 0..50 {
        let y0 = 0.5 + k as f32 * 0.37 % 1.0;
        let (a, b) = ((0.5f32, y0), (10_000.5f32, y0 + 20.0 * (k as f32 / 50.0)));
        // Two slivers either side of a→b, each 1e-4 px wide at the far end.
        let c_up = (10_000.5, b.1 - 1e-4);
        let c_dn = (10_000.5, b.1 + 1e-3);
        let count = screen_count(&[[a, b, c_up], [a, c_dn, b]], w, h);
        assert!(
            count.iter().all(|&c| c <= 1),
            "sliver pair {k} covers a pixel twice"
        );
        let n: usize = count.iter().map(|&c| c as usize).sum();
        // A 1e-3-wide band holds very few centres (those on the shared line, at most one
        // per column where the line passes exactly through a centre).
        assert!(n <= 10_001, "sliver pair {k}: {n} pixels");
        total += n;
    }
    eprintln!("slivers: 50 pairs, {total} pixels in all");
}

/// Triangles spanning 1e8 pixels are clipped to the guard band without overflow: a quad
/// of two such triangles covers every pixel exactly once, in both projections and through
/// the whole renderer.
#[test]
fn huge_triangles_are_clipped_without_overflow() {
    let (w, h) = (64usize, 48usize);
    // Exact up to 1e12 NDC units (f64 clipping keeps the guard band crossing within a
    // pixel); beyond that the cut can be off, but never covers a pixel twice nor panics.
    for s in [1e4f32, 1e8, 1e10, 1e12, 1e20, 3e38, f32::INFINITY] {
        let exact = s <= 1e12;
        let (a, b, c, d) = (
            Vec4::new(-s, -s, 0.5, 1.0),
            Vec4::new(s, -s, 0.5, 1.0),
            Vec4::new(s, s, 0.5, 1.0),
            Vec4::new(-s, s, 0.5, 1.0),
        );
        for tris in [[[a, b, c], [a, c, d]], [[a, c, b], [a, d, c]]] {
            let o = count_buffer::<false>(&tris, w, h);
            let p = count_buffer::<true>(&tris, w, h);
            assert!(
                o.iter().chain(&p).all(|&x| x <= 1),
                "quad of {s} covers a pixel twice"
            );
            if exact {
                assert!(o.iter().all(|&x| x == 1), "ortho quad of {s}: {:?}", &o[..16]);
                assert!(p.iter().all(|&x| x == 1), "perspective quad of {s}");
            }
        }
        // The same skewed: one vertex far out, the others in view.
        let t = [[
            Vec4::new(-0.5, -0.5, 0.5, 1.0),
            Vec4::new(0.5, -0.5, 0.5, 1.0),
            Vec4::new(0.0, s, 0.5, 1.0),
        ]];
        let o = count_buffer::<false>(&t, w, h);
        assert!(o.iter().all(|&x| x <= 1), "skewed {s}");
        assert!(!exact || o.contains(&1), "skewed {s}");
    }
    // Whole renderer: a quad 1e8 world units across, orthographic, covers the image.
    let big = 1e8f32;
    let mesh = tri_mesh(
        vec![
            Vec3::new(-big, -big, 0.0),
            Vec3::new(big, -big, 0.0),
            Vec3::new(big, big, 0.0),
            Vec3::new(-big, big, 0.0),
        ],
        vec![[0, 1, 2], [0, 2, 3]],
    );
    for mode in ShadingMode::ALL {
        let (fb, stats) = render(&mut flat_world(mesh.clone(), mode), w as u32, h as u32);
        assert_eq!(stats.pixels_written, (w * h) as u64, "{mode}: {stats:?}");
        assert!(fb.color().iter().all(|&c| c == fb.color()[0] && c != 0), "{mode}");
    }
}

/// Screen coordinates far beyond the i64 range (reachable through the public
/// `scan_triangle`, not through the renderer, which clips to the guard band first): no
/// overflow, and the pixels the triangle holds are covered once.
#[test]
fn scan_coordinates_beyond_the_integer_range() {
    for big in [1e19f32, 1e30, 3e38] {
        let c = screen_count(&[[(0.0, 0.0), (big, 1.0), (0.0, 8.0)]], 8, 8);
        // At 3e38 twice the area overflows to +inf: degenerate by definition, drawn not.
        let want = u32::from(big < 1e37);
        assert!(c.iter().all(|&x| x == want), "{big}: {c:?}");
        let c = screen_count(&[[(0.0, 0.0), (8.0, -big), (8.0, 8.0)]], 8, 8);
        assert!(c.iter().all(|&x| x <= 1), "{big}: {c:?}");
    }
}

/// Vertices exactly on pixel centres and on pixel edges: the top-left rule decides, and
/// adjacent triangles split shared centres exactly.
#[test]
fn fill_rule_on_pixel_centres_and_edges() {
    // Square with corners on pixel edges: pixels 1..5 × 1..5.
    let sq =
        |x0: f32, y0: f32, x1: f32, y1: f32| [[(x0, y0), (x1, y0), (x1, y1)], [(x0, y0), (x1, y1), (x0, y1)]];
    let c = screen_count(&sq(1.0, 1.0, 5.0, 5.0), 8, 8);
    for j in 0..8 {
        for i in 0..8 {
            assert_eq!(
                c[j * 8 + i],
                ((1..5).contains(&i) && (1..5).contains(&j)) as u32,
                "edges ({i}, {j})"
            );
        }
    }
    // Corners on pixel centres: the top row and left column are in, bottom and right out.
    let c = screen_count(&sq(1.5, 1.5, 5.5, 5.5), 8, 8);
    for j in 0..8 {
        for i in 0..8 {
            assert_eq!(
                c[j * 8 + i],
                ((1..5).contains(&i) && (1..5).contains(&j)) as u32,
                "centres ({i}, {j})"
            );
        }
    }
    // A 4×4 block of such squares sharing every edge and vertex (on centres): each pixel
    // once, in both windings and all four diagonal choices.
    for flip in [false, true] {
        let mut tris = vec![];
        for by in 0..4 {
            for bx in 0..4 {
                let (x0, y0) = (0.5 + 3.0 * bx as f32, 0.5 + 3.0 * by as f32);
                for mut t in sq(x0, y0, x0 + 3.0, y0 + 3.0) {
                    if flip ^ ((bx + by) % 2 == 1) {
                        t.swap(1, 2);
                    }
                    tris.push(t);
                }
            }
        }
        let c = screen_count(&tris, 16, 16);
        for j in 0..16 {
            for i in 0..16 {
                assert_eq!(
                    c[j * 16 + i],
                    (i < 12 && j < 12) as u32,
                    "block flip {flip}: ({i}, {j})"
                );
            }
        }
    }
}

/// Triangles crossing the near plane in perspective: clipped, drawn where in front, and
/// every pixel of a floor seen from just above is covered at most once.
#[test]
fn triangles_crossing_the_near_plane() {
    for mode in ShadingMode::ALL {
        // A floor from behind the camera to far ahead, the camera 0.5 above it.
        let mesh = tri_mesh(
            vec![
                Vec3::new(-50.0, 0.0, 50.0),
                Vec3::new(50.0, 0.0, 50.0),
                Vec3::new(50.0, 0.0, -50.0),
                Vec3::new(-50.0, 0.0, -50.0),
            ],
            vec![[0, 1, 2], [0, 2, 3]],
        );
        let mut world = World::new();
        world.spawn((Camera::perspective(1.2)
            .look_at(DVec3::new(0.0, 0.5, 0.0), DVec3::new(0.0, 0.0, -5.0))
            .with_depth(0.1, 200.0),));
        world.spawn((Light::directional(Vec3::Y),));
        world.spawn((
            MeshRef::new(mesh),
            Transform::default(),
            Material::default(),
            mode,
        ));
        let (fb, stats) = render(&mut world, 64, 48);
        assert_eq!(stats.triangles_clipped, 2, "{mode}: {stats:?}");
        // The horizon is above the centre row; everything below it is floor.
        for j in 30..48 {
            for i in 0..64 {
                assert_ne!(fb.pixel(i, j), Some(0), "{mode}: floor pixel ({i}, {j}) missing");
            }
        }
        for i in 0..64 {
            assert_eq!(fb.pixel(i, 0), Some(0), "{mode}: sky pixel ({i}, 0) drawn");
        }
    }
}

/// 1x1, 1x4096, 4096x1, 16384x16 and 8192x8192 render the seed sphere; 0x0 is a clear
/// error.
#[test]
fn extreme_resolutions_render() {
    for (w, h) in [(1u32, 1u32), (1, 4096), (4096, 1), (16384, 16), (8192, 8192)] {
        let mut world = sphere_world(ShadingMode::Gouraud, Material::default());
        let (fb, stats) = render(&mut world, w, h);
        // The sphere covers 80 % of the smaller side around the centre.
        let min = w.min(h) as f64;
        if w % 2 == 1 && h % 2 == 1 || min >= 16.0 {
            // The pixel holding the image centre (1x1: the sphere's centre).
            let centre = fb.pixel(w / 2, h / 2).unwrap();
            assert_ne!(centre, 0, "{w}x{h}: centre pixel not drawn");
        } else {
            // 1 pixel wide: the sphere is 0.8 px across, centred on a row boundary, so it
            // holds no pixel centre.
            assert_eq!(stats.pixels_written, 0, "{w}x{h}");
        }
        let expect = std::f64::consts::PI * (0.4 * min).powi(2);
        let got = stats.pixels_written as f64;
        if min >= 16.0 {
            assert!(
                (got - expect).abs() < 0.05 * expect + 4.0 * min,
                "{w}x{h}: {got} pixels, expected ~{expect}"
            );
        }
        eprintln!("{w}x{h}: {} pixels written", stats.pixels_written);
    }
    for (w, h) in [(0, 0), (0, 16), (16, 0)] {
        let e = Framebuffer::new(w, h).unwrap_err().to_string();
        assert!(e.contains(&format!("{w}x{h}")) && e.contains("empty"), "{e}");
    }
}
