//! Textured spheres against the exact answer (issue 15, point 5): the textured seed
//! sphere in Phong mode at 640x480, tessellated 256x128, a smooth 256x128 texture
//! (magnified about 3 times at the centre, so the filter matters little) sampled
//! bilinearly, within RMSE 1.0 of the exact answer (the analytic sphere, the same UV
//! formula, the same bilinear lookup: `reference::ExactScene`) in orthographic and
//! perspective views; a checkerboard shows no seam at `u = 0` and does not swim as the
//! sphere turns.

mod common;

use phong_raster::prelude::*;
use phong_raster::reference::{compare_interior, ExactScene};
use phong_raster::texture::{self, Filter, Texture, TextureImage};

/// The seed world (frame `frame`, mode `mode`) with the sphere textured.
fn textured_seed(slices: u32, stacks: u32, mode: ShadingMode, frame: f64, tex: Texture) -> World {
    textured_seed_in(slices, stacks, mode, frame, tex, Vec3::ONE, Vec3::ONE)
}

/// [`textured_seed`] with the material's colour and specular colour.
fn textured_seed_in(
    slices: u32,
    stacks: u32,
    mode: ShadingMode,
    frame: f64,
    tex: Texture,
    color: Vec3,
    specular: Vec3,
) -> World {
    let opts = SceneOptions {
        mode,
        frame,
        material: Material {
            color,
            specular,
            ..Default::default()
        },
    };
    let (mut world, e) = scene::seed(3, 2, &opts).unwrap();
    let mesh = MeshRef::new(Mesh::uv_sphere_textured(slices, stacks).unwrap());
    world.insert(e, (mesh, tex)).unwrap();
    world
}

fn render(world: &mut World, w: u32, h: u32) -> Framebuffer {
    let mut fb = Framebuffer::new(w, h).unwrap();
    Renderer::new().render(world, &mut fb).unwrap();
    fb
}

#[test]
fn textured_phong_sphere_is_within_rmse_1_of_the_exact_answer() {
    let tex = Texture::new(texture::smooth(256, 128).unwrap(), Filter::Bilinear);
    for persp in [false, true] {
        for frame in [0.0, 17.0] {
            let mut world = textured_seed(256, 128, ShadingMode::Phong, frame, tex.clone());
            if persp {
                common::perspective(&mut world);
            }
            let fb = render(&mut world, 640, 480);
            let exact = ExactScene::from_world(&world, 640, 480).unwrap();
            let acc = compare_interior(&exact, fb.color(), 2.0);
            eprintln!("perspective {persp} frame {frame}: {acc:?}");
            assert!(
                acc.rmse <= 1.0 && acc.iou > 0.99,
                "perspective {persp} frame {frame}: {acc:?}"
            );
        }
    }
}

/// No swimming, defined: a texel-aligned feature stays on its surface point as the
/// surface turns. A square (two triangles, `u, v` from corner to corner, row 0 at the
/// top) with a 16x16 texture, grey but for one red cell of 4x4 texels, unlit (`ka = 1`,
/// `kd = ks = 0`, nearest filter: a pixel is the texel its surface point holds), turned
/// from −60° to +60° about Y in front of a perspective camera: the red pixels are exactly
/// those whose centre's ray meets the square inside the cell (ray-cast in f64), but for
/// a handful on its outline, and their centroid stays within 0.1 px of the exact one.
/// Interpolating `u, v` linearly on screen (without the division by `1/w`) would make
/// the cell slide across each triangle as it turns.
#[test]
fn a_texel_aligned_feature_does_not_swim() {
    let image = TextureImage::from_fn(16, 16, "marked", |i, j| {
        if (9..13).contains(&i) && (3..7).contains(&j) {
            [1.0, 0.0, 0.0]
        } else {
            [0.5; 3]
        }
    })
    .unwrap();
    let corners = [[-1.0, -1.0], [1.0, -1.0], [1.0, 1.0], [-1.0, 1.0]];
    let positions = corners.iter().map(|&[x, y]| Vec3::new(x, y, 0.0)).collect();
    let uvs = corners
        .iter()
        .map(|&[x, y]| glam::Vec2::new((x + 1.0) / 2.0, (1.0 - y) / 2.0))
        .collect();
    let square = Mesh::with_computed_normals(positions, vec![[0, 1, 2], [0, 2, 3]])
        .unwrap()
        .with_uvs(uvs)
        .unwrap();
    let square = MeshRef::new(square);
    let unlit = Material {
        color: Vec3::ONE,
        ka: 1.0,
        kd: 0.0,
        ks: 0.0,
        ..Default::default()
    };
    let (w, h) = (320u32, 240u32);
    let fov = 50f64.to_radians();
    let eye = DVec3::new(0.0, 0.0, 2.6);
    let mut worst = (0usize, 0.0f64);
    for step in 0..=12 {
        let angle = (-60.0 + 10.0 * f64::from(step)).to_radians();
        let rotation = DQuat::from_rotation_y(angle) * DQuat::from_rotation_x(0.3);
        let mut world = World::new();
        world.spawn((Camera::perspective(fov as f32).look_at(eye, DVec3::ZERO),));
        world.spawn((
            square.clone(),
            Transform {
                rotation: rotation.as_quat(),
                ..Default::default()
            },
            unlit,
            ShadingMode::Flat,
            Texture::new(image.clone(), Filter::Nearest),
        ));
        let fb = render(&mut world, w, h);
        // The exact cell: the ray through each pixel centre meets the plane z = 0 of the
        // model at (x, y); u = (x + 1)/2, v = (1 − y)/2.
        let k = 2.0 * (fov / 2.0).tan() / f64::from(w.min(h));
        let model_from_world = rotation.inverse();
        let (mut exact, mut drawn) = (Vec::new(), Vec::new());
        for j in 0..h {
            for i in 0..w {
                let sx = (f64::from(i) + 0.5 - f64::from(w) / 2.0) * k;
                let sy = (f64::from(h) / 2.0 - (f64::from(j) + 0.5)) * k;
                let (o, d) = (
                    model_from_world * eye,
                    model_from_world * DVec3::new(sx, sy, -1.0),
                );
                let t = -o.z / d.z;
                let p = o + t * d;
                let (u, v) = ((p.x + 1.0) / 2.0, (1.0 - p.y) / 2.0);
                let inside = t > 0.0
                    && (9.0 / 16.0..13.0 / 16.0).contains(&u)
                    && (3.0 / 16.0..7.0 / 16.0).contains(&v);
                if inside {
                    exact.push((i, j));
                }
                let c = fb.color()[(j * w + i) as usize];
                if c == 0xff0000 {
                    drawn.push((i, j));
                }
            }
        }
        let centroid = |v: &[(u32, u32)]| {
            let n = v.len().max(1) as f64;
            let sx: f64 = v.iter().map(|p| f64::from(p.0)).sum();
            let sy: f64 = v.iter().map(|p| f64::from(p.1)).sum();
            [sx / n, sy / n]
        };
        let differ = exact.iter().filter(|p| !drawn.contains(p)).count()
            + drawn.iter().filter(|p| !exact.contains(p)).count();
        let (c, c0) = (centroid(&drawn), centroid(&exact));
        let off = (c[0] - c0[0]).hypot(c[1] - c0[1]);
        worst = (worst.0.max(differ), worst.1.max(off));
        assert!(
            exact.len() > 150,
            "{angle}: the cell is in view ({} px)",
            exact.len()
        );
        assert!(
            differ * 50 <= exact.len() && off < 0.1,
            "turned {:.0}°: {differ} of {} pixels differ, the centroid is {off:.3} px off",
            angle.to_degrees(),
            exact.len()
        );
    }
    eprintln!("worst: {} pixels differ, centroid {:.4} px off", worst.0, worst.1);
}

/// No seam at `u = 0`: a checkerboard (16x8 cells on 256x128 texels) on the seed
/// sphere at frame 0, whose seam (model +Z) faces the viewer: the pixels within one
/// texel of the seam (by the exact `u` of the surface point they see) are as close to
/// the exact answer as those within one texel of the next cell boundaries, `u = 1/16`
/// and `15/16`.
/// A triangle that wrapped `u` inside it would draw the whole texture squeezed into it.
#[test]
fn a_checkerboard_shows_no_seam_at_u_0() {
    let tex = Texture::new(
        texture::checkerboard(256, 128, [16, 8], [1.0; 3], [0.1; 3]).unwrap(),
        Filter::Bilinear,
    );
    for mode in [ShadingMode::Flat, ShadingMode::Gouraud, ShadingMode::Phong] {
        for frame in [0.0, 0.5] {
            let mut world = textured_seed(64, 32, mode, frame, tex.clone());
            let (w, h) = (640u32, 480u32);
            let fb = render(&mut world, w, h);
            let exact = ExactScene::from_world(&world, w, h).unwrap();
            let (img, covered) = exact.image();
            let interior = exact.interior(2.0);
            // The model-space point of each pixel: N = (x, y, √(1 − x² − y²)) turned back.
            let r = 0.8 * f64::from(w.min(h)) / 2.0;
            let rot = phong_raster::scene::seed_rotation(frame).as_dquat().inverse();
            let (mut seam, mut other) = (Vec::new(), Vec::new());
            for j in 0..h {
                for i in 0..w {
                    let k = (j * w + i) as usize;
                    if !(covered[k] && interior[k]) {
                        continue;
                    }
                    let x = (f64::from(i) + 0.5 - f64::from(w) / 2.0) / r;
                    let y = (f64::from(h) / 2.0 - (f64::from(j) + 0.5)) / r;
                    let m = rot * DVec3::new(x, y, (1.0 - x * x - y * y).sqrt());
                    let [u, v] = phong_raster::reference::sphere_uv(m);
                    if !(0.15..0.85).contains(&v) {
                        continue;
                    }
                    let d = |a: u32, b: u32| {
                        let c = |p: u32, s: u32| ((p >> s) & 0xff) as f64;
                        [16, 8, 0]
                            .map(|s| (c(a, s) - c(b, s)).powi(2))
                            .iter()
                            .sum::<f64>()
                            / 3.0
                    };
                    let e = d(fb.color()[k], img[k]);
                    let du = (u - u.round()).abs();
                    if du < 1.0 / 256.0 {
                        seam.push(e);
                    } else if (u - 1.0 / 16.0).abs() < 1.0 / 256.0 || (u - 15.0 / 16.0).abs() < 1.0 / 256.0 {
                        other.push(e);
                    }
                }
            }
            let rmse = |v: &[f64]| (v.iter().sum::<f64>() / v.len() as f64).sqrt();
            let (rs, ro) = (rmse(&seam), rmse(&other));
            eprintln!(
                "{mode:?} frame {frame}: seam {} px rmse {rs:.3}, u = ±1/16 {} px rmse {ro:.3}",
                seam.len(),
                other.len()
            );
            assert!(seam.len() > 100 && other.len() > 100);
            assert!(
                rs <= 1.25 * ro + 1.0,
                "{mode:?} frame {frame}: seam rmse {rs} against {ro} at u = ±1/16"
            );
        }
    }
}

/// The textured fill writes the same pixels with the masked AVX2 rows as with the
/// portable span writers, and at any thread count, in every mode, filter and
/// projection, and for a white material (Gouraud's lighting grey: its 16-lane chunks
/// interpolate four attributes), the seed's cyan under a white highlight (six) and an
/// orange one under a blue highlight (eight).
#[test]
fn textured_frames_are_the_same_through_both_row_writers_and_any_thread_count() {
    let image = texture::smooth(64, 32).unwrap();
    let materials = [
        (Vec3::ONE, Vec3::ONE),
        (Vec3::new(0.0, 1.0, 1.0), Vec3::ONE),
        (Vec3::new(1.0, 0.6, 0.2), Vec3::new(0.3, 0.5, 1.0)),
    ];
    for filter in Filter::ALL {
        for (mode, (color, specular)) in [ShadingMode::Flat, ShadingMode::Gouraud, ShadingMode::Phong]
            .into_iter()
            .flat_map(|m| materials.map(|c| (m, c)))
        {
            for persp in [false, true] {
                let mut frames = Vec::new();
                for (masked, threads) in [(true, 1), (false, 1), (true, 2)] {
                    let tex = Texture::new(image.clone(), filter);
                    let mut world = textured_seed_in(24, 12, mode, 7.0, tex, color, specular);
                    if persp {
                        common::perspective(&mut world);
                    }
                    let mut r = Renderer::builder()
                        .masked_rows(masked)
                        .threads(threads)
                        .build()
                        .unwrap();
                    let mut fb = Framebuffer::new(161, 121).unwrap();
                    r.render(&mut world, &mut fb).unwrap();
                    frames.push(fb.color().to_vec());
                }
                assert!(frames[0].iter().any(|&p| p != 0));
                assert!(
                    frames[0] == frames[1],
                    "{filter} {mode:?} {color} perspective {persp}: masked against spans"
                );
                assert!(
                    frames[0] == frames[2],
                    "{filter} {mode:?} {color} perspective {persp}: 1 against 2 threads"
                );
            }
        }
    }
}

/// Triangles cut by the view volume (a camera close enough that the sphere fills more
/// than the frame, and the near plane through it) keep their texture coordinates: the
/// clipped textured sphere is as close to the exact answer as the whole one.
#[test]
fn clipped_textured_triangles_keep_their_coordinates() {
    let tex = Texture::new(texture::smooth(256, 128).unwrap(), Filter::Bilinear);
    for (eye, near) in [(1.5, 0.1), (2.5, 1.8)] {
        let mut world = textured_seed(256, 128, ShadingMode::Phong, 11.0, tex.clone());
        let cam = Camera::perspective(60f32.to_radians())
            .look_at(DVec3::new(0.2, 0.3, eye), DVec3::ZERO)
            .with_depth(near, 100.0);
        common::set_camera(&mut world, cam);
        let fb = render(&mut world, 320, 240);
        let exact = ExactScene::from_world(&world, 320, 240).unwrap();
        let acc = compare_interior(&exact, fb.color(), 2.0);
        assert!(acc.measured > 2_000, "eye {eye}: {acc:?}");
        assert!(acc.rmse <= 1.0, "eye {eye} near {near}: {acc:?}");
    }
}
