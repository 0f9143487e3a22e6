//! Numerical stability at the extremes (issue 4): optics, degenerate and non-finite
//! geometry, scale and distance from the origin, raster extremes, resolutions,
//! interpolation drift, and the replay of every input the fuzzer found crashing.
//!
//! Each test prints its figures with `eprintln!` (see them with `--nocapture`).

#![allow(clippy::needless_range_loop)]

mod common;

use common::Rng;
use glam::{DVec3, Quat, Vec3, Vec4};
use phong_raster::components::{Camera, Light, Material, MeshRef, Projection, ShadingMode, Transform};
use phong_raster::framebuffer::Framebuffer;
use phong_raster::math::unit;
use phong_raster::mesh::Mesh;
use phong_raster::optics::{self, diffuse, spec_power, specular, DirectionalLight, LightRig};
use phong_raster::raster::{
    clip_triangle, gouraud_span, scan_triangle, shade_span, to_screen, ClipVertex, Clipped, GouraudShader,
    PixelShader, Scissor, ScreenVertex,
};
use phong_raster::render::{RenderError, Renderer};
use phong_raster::scene::{self, SceneOptions};
use phong_raster::systems::FrameStats;
use std::cell::RefCell;

// ---------------------------------------------------------------------------------------
// Helpers

fn render(world: &mut hecs::World, w: u32, h: u32) -> (Framebuffer, FrameStats) {
    let mut fb = Framebuffer::new(w, h).unwrap();
    let stats = Renderer::new().render(world, &mut fb).unwrap();
    (fb, stats)
}

fn channels(c: u32) -> [i32; 3] {
    [(c >> 16) as i32 & 255, (c >> 8) as i32 & 255, c as i32 & 255]
}

/// Pixels covered in one image and not the other, and the largest channel difference
/// over the pixels both cover.
fn image_diff(a: &[u32], b: &[u32]) -> (usize, i32, usize, usize) {
    let mut coverage = 0;
    let mut off = 0;
    let mut max = 0;
    let mut at = 0;
    for (k, (&x, &y)) in a.iter().zip(b).enumerate() {
        if (x == 0) != (y == 0) {
            coverage += 1;
        } else {
            let d = channels(x)
                .iter()
                .zip(channels(y))
                .map(|(p, q)| (p - q).abs())
                .max()
                .unwrap();
            off += (d > 2) as usize;
            for (p, q) in channels(x).iter().zip(channels(y)) {
                if (p - q).abs() > max {
                    max = (p - q).abs();
                    at = k;
                }
            }
        }
    }
    (coverage, max, at, off)
}

fn sphere_world(mode: ShadingMode, material: Material) -> hecs::World {
    scene::seed(
        64,
        32,
        &SceneOptions {
            mode,
            material,
            ..Default::default()
        },
    )
    .unwrap()
    .0
}

/// Only the specular term, white: the pixel's green channel is `255·max(R·V, 0)^n`.
fn specular_only(shininess: f32) -> Material {
    Material {
        color: Vec3::ZERO,
        ka: 0.0,
        kd: 0.0,
        ks: 1.0,
        shininess,
        specular: Vec3::ONE,
    }
}

const SHININESS: [f32; 7] = [0.0, 1e-3, 1.0, 4.0, 200.0, 1e4, 1e6];

// ---------------------------------------------------------------------------------------
// Optics

/// No NaN or infinity from the light rig for any shininess, over a dense sweep of normals
/// (including zero and grazing ones), and the specular factor is monotone in `n`.
#[test]
fn shininess_sweep_is_finite_and_monotone() {
    let rig = LightRig {
        ambient: Vec3::ONE,
        directional: vec![DirectionalLight {
            to_light: scene::seed_light_direction(),
            radiance: Vec3::ONE,
        }],
        point: vec![],
        eye: Some(Vec3::new(0.0, 0.0, 5.0)),
    };
    let mut cases = 0;
    for &n in &SHININESS {
        let m = Material {
            shininess: n,
            ..Material::default()
        };
        for k in 0..2000 {
            let t = k as f32 * 0.013;
            let normal = match k {
                0 => Vec3::ZERO,
                1 => scene::seed_light_direction(),
                _ => unit(Vec3::new(t.sin(), (t * 1.7).cos(), (t * 0.3).sin())),
            };
            let c = rig.shade(&m, normal, Vec3::new(t.cos(), 0.0, 0.0));
            assert!(c.is_finite(), "shininess {n}, normal {normal:?}: {c:?}");
            cases += 1;
        }
    }
    for k in 0..=1000 {
        let cos = k as f32 / 1000.0;
        let s: Vec<f32> = SHININESS.iter().map(|&n| spec_power(cos, n)).collect();
        assert!(
            s.windows(2).all(|p| p[1] <= p[0]),
            "cos {cos}: specular not monotone in n: {s:?}"
        );
    }
    eprintln!("shininess sweep: {cases} shading cases, all finite");
}

/// Rendered per pixel, the highlight (pixels at half the peak or more) shrinks as `n`
/// grows; `n = 0` makes the whole lit side uniformly specular (`max(R·V, 0)^0 = 1`) and
/// the unlit side (N·L ≤ 0) black.
#[test]
fn highlight_area_shrinks_as_shininess_grows() {
    let mut areas = vec![];
    for &n in &SHININESS {
        let (fb, _) = render(&mut sphere_world(ShadingMode::Phong, specular_only(n)), 160, 160);
        let area = fb.color().iter().filter(|&&c| channels(c)[1] >= 128).count();
        areas.push(area);
    }
    eprintln!("highlight area (pixels >= 128) by shininess {SHININESS:?}: {areas:?}");
    assert!(
        areas.windows(2).all(|a| a[1] <= a[0]),
        "highlight area not monotone: {areas:?}"
    );
    assert!(areas[0] > areas[3] && areas[3] > areas[4], "{areas:?}");
    // n = 0: every lit pixel is exactly white, every pixel with N·L <= 0 black.
    let (fb, stats) = render(
        &mut sphere_world(ShadingMode::Phong, specular_only(0.0)),
        160,
        160,
    );
    let drawn = stats.pixels_written as usize;
    let white = fb.color().iter().filter(|&&c| c == 0x00FF_FFFF).count();
    let other = fb.color().iter().filter(|&&c| c != 0 && c != 0x00FF_FFFF).count();
    assert_eq!(other, 0, "n = 0 gives a flat specular term: only white or black");
    assert!(white > drawn / 3 && white < drawn, "lit {white} of {drawn}");
}

/// A light behind the surface gives no highlight anywhere, in every mode.
#[test]
fn no_specular_from_a_light_behind_the_surface() {
    // Gouraud is left out on the sphere: it lights at the vertices, and a silhouette
    // triangle that faces the camera can have a vertex whose normal faces the light.
    // Phong likewise: it lights pixels whose *interpolated* normal faces the light.
    for mode in [ShadingMode::Flat] {
        let mut world = sphere_world(mode, specular_only(4.0));
        for l in world.query_mut::<&mut Light>() {
            // Seen from the camera (+Z), the visible hemisphere faces away from it.
            *l = Light::directional(Vec3::new(0.0, 0.0, -1.0));
        }
        let (fb, stats) = render(&mut world, 96, 96);
        assert!(stats.pixels_written > 0);
        let lit = fb.color().iter().filter(|&&c| c != 0).count();
        assert_eq!(lit, 0, "{mode}: {lit} pixels lit by a light behind the surface");
    }
    // A plane facing the camera, lit from behind and from just below its horizon: black
    // in every mode, every shininess.
    let quad = tri_mesh(
        vec![
            Vec3::new(-1.0, -1.0, 0.0),
            Vec3::new(1.0, -1.0, 0.0),
            Vec3::new(1.0, 1.0, 0.0),
            Vec3::new(-1.0, 1.0, 0.0),
        ],
        vec![[0, 1, 2], [0, 2, 3]],
    );
    for mode in ShadingMode::ALL {
        for &n in &SHININESS {
            for towards in [
                Vec3::NEG_Z,
                Vec3::new(1.0, 0.0, -1e-6),
                Vec3::new(-0.3, 0.2, -1e-3),
            ] {
                let mut world = flat_world(quad.clone(), mode);
                for e in world.query_mut::<&mut Material>() {
                    *e = specular_only(n);
                }
                for l in world.query_mut::<&mut Light>() {
                    *l = Light::directional(towards);
                }
                let (fb, stats) = render(&mut world, 32, 32);
                assert!(stats.pixels_written > 0);
                assert!(
                    fb.color().iter().all(|&c| c == 0),
                    "{mode}, n = {n}, light towards {towards}"
                );
            }
        }
    }
    // Where R·V > 0 but N·L < 0 (just below the horizon), the term is 0.
    for e in [1e-7f32, 1e-3, 0.1] {
        let l = unit(Vec3::new(1.0, 0.0, -e));
        let v = unit(Vec3::new(-1.0, 0.0, -e));
        assert_eq!(specular(Vec3::Z, l, v, 4.0), 0.0, "e = {e}");
        assert_eq!(specular(Vec3::Z, l, v, 0.0), 0.0, "e = {e}, n = 0");
    }
}

/// Cosines exactly 0, ±1e-7, and above 1 from rounding: never NaN, never above the
/// exact limit (1 for the specular factor, kd for diffuse).
#[test]
fn grazing_and_rounded_cosines_stay_in_range() {
    for &n in &SHININESS {
        for cos in [
            0.0f32,
            1e-7,
            -1e-7,
            1.0,
            1.0000001,
            1.0 + f32::EPSILON * 4.0,
            -0.0,
        ] {
            let s = spec_power(cos, n);
            assert!(s.is_finite() && (0.0..=1.0).contains(&s), "{cos}^{n} = {s}");
        }
    }
    // N·L exactly 0, +1e-7 and -1e-7.
    for (nl, lit) in [(0.0f32, false), (1e-7, true), (-1e-7, false)] {
        let l = Vec3::new((1.0 - nl * nl).sqrt(), 0.0, nl);
        let d = diffuse(Vec3::Z, l, 0.6);
        let s = specular(Vec3::Z, l, Vec3::Z, 1e-3);
        assert!(d.is_finite() && s.is_finite());
        assert_eq!(d > 0.0, lit, "N·L = {nl}: diffuse {d}");
        assert_eq!(s > 0.0 || nl > 0.0, lit, "N·L = {nl}: specular {s}");
    }
    // Light, normal and viewer equal after rounding: R·V may come out as 1 + ε.
    let mut above = 0;
    for k in 0..20000 {
        let t = k as f32 * 0.37;
        let n = unit(Vec3::new(t.sin(), t.cos() * 0.7, (t * 3.1).sin() + 0.01));
        let rv = optics::specular(n, n, n, 1.0);
        if n.dot(n) > 1.0 || optics::specular(n, n, n, 1e6) > 1.0 {
            above += 1;
        }
        for &m in &SHININESS {
            let s = specular(n, n, n, m);
            assert!(s.is_finite() && s <= 1.0, "n = {m}, N = {n:?}: {s}");
        }
        assert!(rv <= 1.0, "R·V = {rv}");
        assert!(diffuse(n, n, 0.6) <= 0.6, "N·N = {}: diffuse above kd", n.dot(n));
        let c = LightRig {
            ambient: Vec3::ZERO,
            directional: vec![DirectionalLight {
                to_light: n,
                radiance: Vec3::ONE,
            }],
            point: vec![],
            eye: None,
        }
        .shade(
            &Material {
                color: Vec3::ONE,
                ka: 0.0,
                kd: 0.6,
                ks: 0.0,
                ..Material::default()
            },
            n,
            Vec3::ZERO,
        );
        assert!(c.max_element() <= 0.6, "rig diffuse {c:?} above kd");
    }
    eprintln!("rounded cosines: {above} of 20000 unit vectors have N·N > 1, all clamped");
}

/// kd + ka + ks > 1 clamps per channel: no wrap-around, each channel independently; a
/// saturated channel does not bleed into the others.
#[test]
fn saturation_clamps_per_channel() {
    let m = Material {
        color: Vec3::new(1.0, 0.5, 0.0),
        ka: 1.0,
        kd: 1.0,
        ks: 1.0,
        shininess: 4.0,
        specular: Vec3::new(0.0, 0.0, 0.25),
    };
    for mode in ShadingMode::ALL {
        let (fb, stats) = render(&mut sphere_world(mode, m), 96, 96);
        let mut saturated = 0;
        for &c in fb.color() {
            if c == 0 {
                continue;
            }
            let [r, g, b] = channels(c);
            // r = 1·(kd·N·L + ka) >= 1 everywhere: always clamped to 255.
            assert_eq!(r, 255, "{mode}: red not clamped: {c:06x}");
            // g = 0.5·(kd·N·L + ka) ∈ [0.5, 1]: never wraps, never more than 255.
            assert!((127..=255).contains(&g), "{mode}: green {g}");
            // b = 0.25·spec ≤ 0.25 only.
            assert!(b <= 64, "{mode}: blue {b}");
            saturated += 1;
        }
        assert_eq!(saturated as u64, stats.pixels_written, "{mode}");
        let unclamped = optics::phong(&m, Vec3::Z, Vec3::Z, Vec3::Z);
        assert!(optics::saturates(unclamped));
        assert_eq!(optics::pack(unclamped), 0x00FF_FF40);
    }
}

/// A shader that records the interpolated attributes of each pixel.
struct Recorder<const N: usize>(RefCell<Vec<[f32; N]>>);

impl<const N: usize> PixelShader<N> for Recorder<N> {
    fn shade(&self, a: &[f32; N]) -> u32 {
        self.0.borrow_mut().push(*a);
        0
    }
}

fn sv<const N: usize>(x: f32, y: f32, z: f32, inv_w: f32, attrs: [f32; N]) -> ScreenVertex<N> {
    ScreenVertex {
        x,
        y,
        z,
        inv_w,
        attrs,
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

// ---------------------------------------------------------------------------------------
// Geometry: degenerate and non-finite input

fn tri_mesh(positions: Vec<Vec3>, tris: Vec<[u32; 3]>) -> Mesh {
    Mesh::with_computed_normals(positions, tris).unwrap()
}

fn flat_world(mesh: Mesh, mode: ShadingMode) -> hecs::World {
    scene::model(
        mesh,
        &SceneOptions {
            mode,
            frame: 0.0,
            material: Material::default(),
        },
    )
    .0
    .tap(|w| {
        // No tilt: the mesh faces the camera as given.
        for t in w.query_mut::<&mut Transform>() {
            t.rotation = Quat::IDENTITY;
        }
    })
}

trait Tap: Sized {
    fn tap(mut self, f: impl FnOnce(&mut Self)) -> Self {
        f(&mut self);
        self
    }
}
impl<T> Tap for T {}

/// Zero-area, collinear and repeated-vertex triangles, and zero-length normals: no pixel
/// from them, counted, and the valid triangle beside them draws exactly as alone.
#[test]
fn degenerate_triangles_draw_nothing_and_are_counted() {
    let p = vec![
        Vec3::new(-0.5, -0.5, 0.0),
        Vec3::new(0.5, -0.5, 0.0),
        Vec3::new(0.0, 0.5, 0.0),
        Vec3::new(1.0, -1.0, 0.0), // unused
        Vec3::new(0.25, 0.25, 0.0),
        Vec3::new(0.75, 0.75, 0.0),
        // A triangle of non-zero but tiny area: a front face with no screen area.
        Vec3::new(0.0, 0.0, 0.0),
        Vec3::new(1e-20, 0.0, 0.0),
        Vec3::new(0.0, 1e-20, 0.0),
    ];
    let valid = [0u32, 1, 2];
    let degenerate = vec![
        [0, 0, 1], // repeated vertex
        [2, 2, 2], // a point
        [0, 4, 5], // collinear: (-0.5,-0.5), (0.25,0.25), (0.75,0.75)
    ];
    let zero_normals = vec![Vec3::ZERO; p.len()];
    for mode in ShadingMode::ALL {
        let mut tris = vec![valid];
        tris.extend(&degenerate);
        tris.push([6, 7, 8]);
        let mesh = Mesh::new(p.clone(), zero_normals.clone(), tris).unwrap();
        assert!(mesh.normals().iter().all(|n| (n.length() - 1.0).abs() < 1e-6));
        let (fb, stats) = render(&mut flat_world(mesh, mode), 64, 64);
        let alone = Mesh::new(p.clone(), zero_normals.clone(), vec![valid]).unwrap();
        let (fb_alone, stats_alone) = render(&mut flat_world(alone, mode), 64, 64);
        assert_eq!(
            fb.color(),
            fb_alone.color(),
            "{mode}: degenerate triangles changed the image"
        );
        assert_eq!(stats.pixels_written, stats_alone.pixels_written, "{mode}");
        assert_eq!(stats.triangles_degenerate, 3, "{mode}: {stats:?}");
        // The 1e-20 triangle has a (subnormal) non-zero area in NDC and none on screen: it
        // draws nothing (checked above); whether it is counted as degenerate on screen
        // depends on where the fill looks, so only "at most once" is asserted.
        assert!(stats.triangles_degenerate_screen <= 1, "{mode}: {stats:?}");
    }
}

/// NaN and infinite positions or normals: rejected with the vertex's index (API) or
/// file, line and vertex number (OBJ); a non-finite transform, camera or light never
/// panics nor draws a wrong pixel.
#[test]
fn non_finite_input_is_rejected_or_skipped() {
    // API: positions.
    for bad in [f32::NAN, f32::INFINITY, f32::NEG_INFINITY] {
        let p = vec![Vec3::ZERO, Vec3::X, Vec3::new(0.0, bad, 0.0)];
        let e = Mesh::with_computed_normals(p.clone(), vec![[0, 1, 2]]).unwrap_err();
        assert!(e.to_string().contains("vertex 2"), "{e}");
        let e = Mesh::new(p, vec![Vec3::Z; 3], vec![[0, 1, 2]]).unwrap_err();
        assert!(e.to_string().contains("vertex 2"), "{e}");
    }
    // API: non-finite normals are replaced by computed ones.
    let m = Mesh::new(
        vec![Vec3::ZERO, Vec3::X, Vec3::Y],
        vec![Vec3::NAN, Vec3::splat(f32::INFINITY), Vec3::Z],
        vec![[0, 1, 2]],
    )
    .unwrap();
    assert!(m.normals().iter().all(|n| *n == Vec3::Z), "{:?}", m.normals());
    // OBJ: the error names the file, the line and the vertex.
    for (text, want) in [
        (
            "v 0 0 0\nv 1 0 0\nv nan 1 0\nf 1 2 3\n",
            ["bad.obj:3", "vertex 3"],
        ),
        (
            "v 0 0 0\nv inf 0 0\nv 0 1 0\nf 1 2 3\n",
            ["bad.obj:2", "vertex 2"],
        ),
        (
            "v 0 0 0\nv 1 0 0\nv 0 -1e39 0\nf 1 2 3\n",
            ["bad.obj:3", "vertex 3"],
        ),
        (
            "v 0 0 0\nv 1 0 0\nv 0 1 0\nvn 0 0 1\nvn NaN 0 1\nf 1//1 2//2 3//1\n",
            ["bad.obj:5", "normal 2"],
        ),
    ] {
        let e = phong_raster::obj::parse_obj(text, "bad.obj")
            .unwrap_err()
            .to_string();
        for w in want {
            assert!(e.contains(w), "error {e:?} should mention {w:?}");
        }
    }
    // Transforms: NaN, infinite, or singular: the entity is skipped and counted.
    for t in [
        Transform {
            translation: DVec3::new(f64::NAN, 0.0, 0.0),
            ..Default::default()
        },
        Transform {
            scale: Vec3::new(1.0, f32::INFINITY, 1.0),
            ..Default::default()
        },
        Transform {
            scale: Vec3::ZERO,
            ..Default::default()
        },
        Transform {
            rotation: Quat::from_xyzw(f32::NAN, 0.0, 0.0, 1.0),
            ..Default::default()
        },
    ] {
        let mut world = sphere_world(ShadingMode::Phong, Material::default());
        for tr in world.query_mut::<&mut Transform>() {
            *tr = t;
        }
        let (fb, stats) = render(&mut world, 32, 32);
        assert_eq!(stats.entities_nonfinite, 1, "{t:?}: {stats:?}");
        assert_eq!(stats.pixels_written, 0);
        assert!(fb.color().iter().all(|&c| c == 0));
    }
    // Camera: a clear error.
    let mut world = sphere_world(ShadingMode::Phong, Material::default());
    for c in world.query_mut::<&mut Camera>() {
        c.position.x = f64::NAN;
    }
    let mut fb = Framebuffer::new(8, 8).unwrap();
    let e = Renderer::new().render(&mut world, &mut fb).unwrap_err();
    assert!(matches!(e, RenderError::BadCamera(_)), "{e}");
    // Light: a NaN direction or radiance is ignored, as if absent.
    let (dark, _) = {
        let mut w = sphere_world(ShadingMode::Phong, Material::default());
        let lights: Vec<hecs::Entity> = w.query::<hecs::Entity>().with::<&Light>().iter().collect();
        for e in lights {
            w.despawn(e).unwrap();
        }
        render(&mut w, 32, 32)
    };
    for l in [
        Light::directional(Vec3::new(f32::NAN, 1.0, 1.0)),
        Light {
            intensity: f32::INFINITY,
            ..Light::directional(Vec3::Z)
        },
        Light::point(DVec3::new(0.0, f64::INFINITY, 0.0)),
    ] {
        let mut w = sphere_world(ShadingMode::Phong, Material::default());
        for x in w.query_mut::<&mut Light>() {
            *x = l;
        }
        let (fb, _) = render(&mut w, 32, 32);
        assert_eq!(fb.color(), dark.color(), "{l:?}");
    }
}

// ---------------------------------------------------------------------------------------
// Scale and distance from the origin

/// The seed sphere with every position scaled by `s`, and a camera scaled with it.
fn scaled_sphere_world(s: f32, mode: ShadingMode, offset: DVec3, persp: bool) -> hecs::World {
    let base = Mesh::uv_sphere(64, 32).unwrap();
    let mesh = Mesh::new(
        base.positions().iter().map(|p| *p * s).collect(),
        base.normals().to_vec(),
        base.triangles().to_vec(),
    )
    .unwrap();
    let mut world = hecs::World::new();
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
        rotation: glam::DQuat::IDENTITY,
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
/// at most 0.5 % of the covered pixels differ in coverage, and at most 0.1 % by more
/// than 2 steps in colour where both cover (a pixel centre within ~1e-5 px of an edge
/// between two flat faces may land on the other face: rounding the scaled vertices
/// moves edges by that much).
#[test]
fn tiny_huge_and_distant_scenes_match_the_origin() {
    let (w, h) = (160, 120);
    let mut worst = (0usize, 0usize, 0i32);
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
                let (cov, max, at, off) = image_diff(reference.color(), fb.color());
                if max > 0 {
                    eprintln!(
                        "  worst at pixel {at}: {:06x} vs {:06x}",
                        reference.color()[at],
                        fb.color()[at]
                    );
                }
                eprintln!(
                    "{name:>20} {mode:>8} persp {persp:>5}: coverage {cov:>3} px of {covered}, \
                     {off} px off by > 2 steps, max {max} steps"
                );
                worst = (worst.0.max(cov), worst.1.max(off), worst.2.max(max));
                assert!(
                    cov * 200 <= covered,
                    "{name}, {mode}, persp {persp}: {cov} of {covered} pixels differ in coverage"
                );
                assert!(
                    off * 1000 <= covered,
                    "{name}, {mode}, persp {persp}: {off} pixels differ by more than 2 steps (max {max})"
                );
            }
        }
    }
    eprintln!(
        "worst at the extremes of scale and offset: {} pixels of coverage, {} pixels off by > 2 steps, \
         max {} steps",
        worst.0, worst.1, worst.2
    );
}

// ---------------------------------------------------------------------------------------
// Raster extremes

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
        let mut world = hecs::World::new();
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

// ---------------------------------------------------------------------------------------
// Resolutions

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

// ---------------------------------------------------------------------------------------
// Fuzz regressions

/// Every input the fuzzer found crashing (`tests/data/fuzz-regressions/`) loads or
/// fails with a message naming the file, and renders without panicking.
#[test]
fn fuzz_regressions_replay() {
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/fuzz-regressions");
    let mut n = 0;
    for entry in std::fs::read_dir(&dir).unwrap() {
        let path = entry.unwrap().path();
        if path.extension().is_some_and(|e| e == "md") {
            continue;
        }
        let bytes = std::fs::read(&path).unwrap();
        let name = path.display().to_string();
        replay_obj(&bytes, &name);
        n += 1;
    }
    eprintln!("replayed {n} fuzz regressions");
}

/// What the fuzz target does with one input.
fn replay_obj(bytes: &[u8], name: &str) {
    let Ok(text) = std::str::from_utf8(bytes) else {
        return;
    };
    let mesh = match phong_raster::obj::parse_obj(text, name) {
        Ok(m) => m,
        Err(e) => {
            assert!(
                e.to_string().starts_with(name),
                "{name}: error without the file: {e}"
            );
            return;
        }
    };
    for (mode, persp) in [
        (ShadingMode::Flat, false),
        (ShadingMode::Gouraud, true),
        (ShadingMode::Phong, false),
        (ShadingMode::Phong, true),
    ] {
        for m in [mesh.normalized(), mesh.clone()] {
            let (mut world, _) = scene::model(
                m,
                &SceneOptions {
                    mode,
                    ..Default::default()
                },
            );
            if persp {
                for cam in world.query_mut::<&mut Camera>() {
                    cam.projection = Projection::Perspective { fov: 0.8 };
                }
            }
            render(&mut world, 24, 16);
        }
    }
}

#[test]
fn saturated_pixels_are_counted_as_the_exact_model_predicts() {
    use phong_raster::reference::ExactSphere;
    // The seed scene saturates green and blue in its highlight (up to 1.7).
    let (w, h) = (320u32, 240u32);
    let exact = ExactSphere::seed(w, h);
    let mut expected = 0u64;
    for j in 0..h {
        for i in 0..w {
            if let Some(pixel) = exact.unclamped(i, j) {
                if pixel.iter().any(|&c| c > 1.0) {
                    expected += 1;
                }
            }
        }
    }
    for mode in [ShadingMode::Gouraud, ShadingMode::Phong] {
        let opts = SceneOptions {
            mode,
            ..Default::default()
        };
        let (mut world, e) = scene::seed(128, 64, &opts).unwrap();
        let mut fb = Framebuffer::new(w, h).unwrap();
        let mut r = Renderer::new();
        let n = r.saturated_pixels(&mut world, &mut fb).unwrap();
        let diff = (n as f64 - expected as f64).abs() / expected as f64;
        eprintln!("{mode}: {n} saturated pixels, exact model {expected}");
        assert!(expected > 100 && diff < 0.03, "{mode}: {n} against {expected}");
        // The materials are restored exactly.
        assert_eq!(*world.get::<&Material>(e).unwrap(), Material::default());
        // With ka + kd + ks <= 1 nothing saturates.
        *world.get::<&mut Material>(e).unwrap() = Material {
            ka: 0.3,
            kd: 0.5,
            ks: 0.2,
            ..Material::default()
        };
        assert_eq!(r.saturated_pixels(&mut world, &mut fb).unwrap(), 0, "{mode}");
    }
}
