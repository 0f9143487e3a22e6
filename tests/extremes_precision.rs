//! Precision at the extremes (issue 4): interpolated colours that stay inside their
//! vertices' range, incremental stepping over 8192-pixel spans against f64, and scenes
//! tiny, huge or far from the origin against the same scene at the origin.
//!
//! Each test prints its figures with `eprintln!` (see them with `--nocapture`).

#![allow(clippy::needless_range_loop)]

mod common;

use common::{channels, render, sv, Rng};
use phong_raster::internals::raster::{
    gouraud_span, scan_triangle, shade_span, GouraudShader, PixelShader, Scissor, ScreenVertex,
};
use phong_raster::prelude::*;
use phong_raster::testing::{check_frame, Tolerance};
use std::cell::RefCell;

/// A shader that records the interpolated attributes of each pixel.
struct Recorder<const N: usize>(RefCell<Vec<[f32; N]>>);

impl<const N: usize> PixelShader<N> for Recorder<N> {
    fn shade(&self, a: &[f32; N]) -> u32 {
        self.0.borrow_mut().push(*a);
        0
    }
}

/// Gouraud colours stay inside the range of the triangle's vertex colours (±1 step), on
/// random triangles including thin and huge ones.
#[test]
fn gouraud_stays_inside_the_vertex_colour_range() {
    let mut rng = Rng(0x9E37_79B9_7F4A_7C15);
    let (w, h) = (256usize, 256usize);
    let mut color = vec![0u32; w * h];
    let mut depth = vec![f32::INFINITY; w * h];
    let mut pixels = 0u64;
    for case in 0..3000 {
        let scale = [1.0, 30.0, 300.0, 3e4][case % 4];
        let mut p = || (rng.next() * scale - scale * 0.4, 0.0);
        let pts: Vec<(f32, f32)> = (0..3).map(|_| (p().0, p().0)).collect();
        let cols: Vec<[f32; 3]> = (0..3)
            .map(|_| [rng.next() * 1.4 - 0.2, rng.next(), rng.next() * 2.0])
            .collect();
        // The renderer's Gouraud path: vertex colours in 8-bit steps, `gouraud_span`.
        let steps: Vec<[f32; 3]> = cols.iter().map(|c| c.map(|v| v * 255.0)).collect();
        let t = [0, 1, 2].map(|k| sv(pts[k].0, pts[k].1, 0.5, 1.0, steps[k]));
        let shader = GouraudShader::new([steps[0], steps[1], steps[2]]);
        let q = |c: f32| (c.clamp(0.0, 1.0) * 255.0).round() as i32;
        let lo: Vec<i32> = (0..3)
            .map(|k| q(cols[0][k].min(cols[1][k]).min(cols[2][k])))
            .collect();
        let hi: Vec<i32> = (0..3)
            .map(|k| q(cols[0][k].max(cols[1][k]).max(cols[2][k])))
            .collect();
        depth.fill(f32::INFINITY);
        scan_triangle(
            &t,
            Scissor {
                width: w,
                row0: 0,
                row1: h,
            },
            |s, j, i0, i1| {
                let r = j * w;
                pixels += u64::from(gouraud_span::<false, true>(
                    s,
                    j,
                    [i0, i1],
                    &mut color[r..r + w],
                    &mut depth[r..r + w],
                    &shader,
                ));
                for (k, &c) in color[r + i0..r + i1].iter().enumerate() {
                    let ch = channels(c);
                    for n in 0..3 {
                        assert!(
                            ch[n] >= lo[n] - 1 && ch[n] <= hi[n] + 1,
                            "case {case}, pixel ({}, {j}) channel {n} = {} outside [{}, {}]",
                            i0 + k,
                            ch[n],
                            lo[n],
                            hi[n]
                        );
                    }
                }
            },
        );
    }
    eprintln!("gouraud range: 3000 triangles, {pixels} pixels checked");
    assert!(pixels > 10_000);
}

/// Across spans of 8192 pixels, the incremental stepping of colour, depth and normal in
/// `shade_span` stays within 1 step (colour), 1e-4 (normal) and 1e-6 (depth) of direct
/// barycentric evaluation in f64, orthographic and perspective.
#[test]
fn interpolation_drift_over_8192_pixels() {
    let w = 8192usize;
    let mut worst = [0.0f64; 3]; // colour steps, normal, depth
    let mut pixels = 0usize;
    for (case, persp) in [(0, false), (1, true), (2, false), (3, true)] {
        // colour (3), normal (3); a long thin triangle across the whole width.
        let attrs = |k: usize| -> [f32; 6] {
            let s = (k as f32 + case as f32) * 0.37;
            [
                (s.sin() * 0.5 + 0.5),
                (s * 1.3).cos() * 0.5 + 0.5,
                k as f32 * 0.5,
                s.cos(),
                (s * 2.1).sin(),
                -(s * 0.7).cos(),
            ]
        };
        // A right triangle whose first rows span (almost) all 8192 columns.
        let xy = [
            (0.1f32, 0.1f32 + 0.1 * case as f32),
            (8191.95, 0.3),
            (8191.95 - case as f32, 40_000.0),
        ];
        let inv_ws = if persp { [1.0f32, 0.02, 0.5] } else { [1.0; 3] };
        let zs = [0.1f32, 0.9, 0.45];
        let verts: Vec<ScreenVertex<6>> = (0..3)
            .map(|k| {
                let mut a = attrs(k);
                for v in &mut a {
                    *v *= inv_ws[k];
                }
                sv(xy[k].0, xy[k].1, zs[k], inv_ws[k], a)
            })
            .collect();
        let t = [verts[0], verts[1], verts[2]];
        let rows = 8;
        let mut color = vec![0u32; w * rows];
        let mut depth = vec![f32::INFINITY; w * rows];
        let rec = Recorder::<6>(RefCell::new(vec![]));
        // Barycentrics in f64.
        let [(x0, y0), (x1, y1), (x2, y2)] = xy.map(|(x, y)| (f64::from(x), f64::from(y)));
        let area = (x1 - x0) * (y2 - y0) - (x2 - x0) * (y1 - y0);
        let bary = |x: f64, y: f64| {
            let b1 = ((x - x0) * (y2 - y0) - (x2 - x0) * (y - y0)) / area;
            let b2 = ((x1 - x0) * (y - y0) - (x - x0) * (y1 - y0)) / area;
            [1.0 - b1 - b2, b1, b2]
        };
        let mut longest = 0;
        scan_triangle(
            &t,
            Scissor {
                width: w,
                row0: 0,
                row1: rows,
            },
            |s, j, i0, i1| {
                longest = longest.max(i1 - i0);
                rec.0.borrow_mut().clear();
                let r = j * w;
                if persp {
                    shade_span::<6, true, true, _>(
                        s,
                        j,
                        [i0, i1],
                        &mut color[r..r + w],
                        &mut depth[r..r + w],
                        &rec,
                    );
                } else {
                    shade_span::<6, false, true, _>(
                        s,
                        j,
                        [i0, i1],
                        &mut color[r..r + w],
                        &mut depth[r..r + w],
                        &rec,
                    );
                }
                let got = rec.0.borrow();
                assert_eq!(got.len(), i1 - i0);
                for (k, a) in got.iter().enumerate() {
                    let (x, y) = ((i0 + k) as f64 + 0.5, j as f64 + 0.5);
                    let b = bary(x, y);
                    let iw: f64 = (0..3).map(|v| b[v] * f64::from(inv_ws[v])).sum();
                    for n in 0..6 {
                        let num: f64 = (0..3)
                            .map(|v| b[v] * f64::from(inv_ws[v]) * f64::from(attrs(v)[n]))
                            .sum();
                        let exact = num / iw;
                        let err = (f64::from(a[n]) - exact).abs();
                        if n < 2 {
                            let step = ((f64::from(a[n]) * 255.0).round() - (exact * 255.0).round()).abs();
                            worst[0] = worst[0].max(step);
                        } else if n >= 3 {
                            worst[1] = worst[1].max(err);
                        }
                    }
                    let z: f64 = (0..3).map(|v| b[v] * f64::from(zs[v])).sum();
                    worst[2] = worst[2].max((f64::from(depth[r + i0 + k]) - z).abs());
                    pixels += 1;
                }
            },
        );
        assert!(longest >= 8190, "case {case}: longest span {longest}");
    }
    eprintln!(
        "drift over 8192-pixel spans ({pixels} pixels): colour {} steps, normal {:.3e}, depth {:.3e}",
        worst[0], worst[1], worst[2]
    );
    assert!(worst[0] <= 1.0, "colour drift {} steps", worst[0]);
    assert!(worst[1] <= 1e-4, "normal drift {:e}", worst[1]);
    assert!(worst[2] <= 1e-6, "depth drift {:e}", worst[2]);
}

/// The seed sphere with every position scaled by `s`, and a camera scaled with it.
fn scaled_sphere_world(s: f32, mode: ShadingMode, offset: DVec3, persp: bool) -> World {
    let base = Mesh::uv_sphere(64, 32).unwrap();
    let mesh = Mesh::new(
        base.positions().iter().map(|p| *p * s).collect(),
        base.normals().to_vec(),
        base.triangles().to_vec(),
    )
    .unwrap();
    let mut world = World::new();
    let sd = f64::from(s);
    let projection = if persp {
        Projection::Perspective { fov: 0.5 }
    } else {
        Projection::Orthographic {
            half_extent: scene::SEED_HALF_EXTENT * s,
        }
    };
    world.spawn((Camera {
        position: offset + DVec3::new(0.0, 0.0, 3.0 * sd),
        rotation: DQuat::IDENTITY,
        projection,
        near: 0.1 * s,
        far: 100.0 * s,
    },));
    world.spawn((Light::directional(scene::seed_light_direction()),));
    world.spawn((
        MeshRef::new(mesh),
        Transform {
            translation: offset,
            rotation: scene::seed_rotation(5.0),
            ..Default::default()
        },
        Material::default(),
        mode,
    ));
    world
}

/// Spheres of radius 1e-6 and 1e6, each framed by its camera, and a unit sphere 1e6
/// units from the origin with the camera beside it, match the unit sphere at the origin:
/// at most 0.5 % of the pixels both cover differ in coverage (IoU ≥ 200/201), and at most
/// 0.1 % of them by more than 2 steps in colour (a pixel centre within ~1e-5 px of an edge
/// between two flat faces may land on the other face: rounding the scaled vertices moves
/// edges by that much).
#[test]
fn tiny_huge_and_distant_scenes_match_the_origin() {
    let (w, h) = (160, 120);
    // IoU = both / (both + changed) ≥ 200/201 exactly when changed ≤ both / 200.
    let tolerance = Tolerance::new().iou(200.0 / 201.0).over(2, 0.001);
    let mut worst = (0usize, 0usize, 0u8);
    for persp in [false, true] {
        for mode in ShadingMode::ALL {
            let (reference, stats) = render(&mut scaled_sphere_world(1.0, mode, DVec3::ZERO, persp), w, h);
            let covered = stats.pixels_written as usize;
            for (name, s, offset) in [
                ("radius 1e-6", 1e-6f32, DVec3::ZERO),
                ("radius 1e6", 1e6, DVec3::ZERO),
                ("1e6 from the origin", 1.0, DVec3::splat(1e6)),
                ("1e6 along x", 1.0, DVec3::new(-1e6, 0.0, 0.0)),
                ("radius 1e6 at 1e6", 1e6, DVec3::splat(1e6)),
            ] {
                let (fb, _) = render(&mut scaled_sphere_world(s, mode, offset, persp), w, h);
                let at = common::artefacts("extremes_precision", &format!("{name}-{mode}-persp-{persp}"));
                let f = check_frame(&fb, &reference, &tolerance, at)
                    .unwrap_or_else(|failure| panic!("{name}, {mode}, persp {persp}: {failure}"));
                let (cov, off, max) = (f.actual_only + f.reference_only, f.over, f.max);
                eprintln!(
                    "{name:>20} {mode:>8} persp {persp:>5}: coverage {cov:>3} px of {covered}, \
                     {off} px off by > 2 steps, max {max} steps"
                );
                worst = (worst.0.max(cov), worst.1.max(off), worst.2.max(max));
            }
        }
    }
    eprintln!(
        "worst at the extremes of scale and offset: {} pixels of coverage, {} pixels off by > 2 steps, \
         max {} steps",
        worst.0, worst.1, worst.2
    );
}
