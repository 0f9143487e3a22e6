//! The Phong model at its extremes (issue 4): shininess from 0 to 1e6, lights behind the
//! surface, grazing and rounded cosines, saturation and its count.
//!
//! Each test prints its figures with `eprintln!` (see them with `--nocapture`).

mod common;

use common::{channels, flat_world, render, specular_only, sphere_world, tri_mesh, SHININESS};
use phong_raster::math::unit;
use phong_raster::optics::{self, diffuse, spec_power, specular, DirectionalLight, LightRig};
use phong_raster::prelude::*;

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
    }
    // The model itself, once: above 1 in red and green, clamped when packed.
    let unclamped = optics::phong(&m, Vec3::Z, Vec3::Z, Vec3::Z);
    assert!(optics::saturates(unclamped));
    assert_eq!(optics::pack(unclamped), 0x00FF_FF40);
}

/// `Renderer::saturated_pixels` counts what the exact model says saturates (within 3 %),
/// restores the materials exactly, counts nothing when `ka + kd + ks <= 1`, and counts an
/// entity without a material as drawn in the default one.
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
        // An entity without a Material is drawn, and counted, in the default one; it is
        // left without one afterwards.
        world.remove_one::<Material>(e).unwrap();
        assert_eq!(r.saturated_pixels(&mut world, &mut fb).unwrap(), n, "{mode}");
        assert!(world.get::<&Material>(e).is_err(), "{mode}");
    }
}
