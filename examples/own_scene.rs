//! A scene of one's own, rendered to a PNG: a perspective camera looking down on five
//! entities with their own materials and shading modes (a shiny red ball shaded per pixel,
//! a green Gouraud ball, a gold cube and a coarse blue ball shaded flat, which shows its
//! facets, on a floor shaded per pixel), lit by a white directional light from the front
//! left and a warm point light to the right (the red ball shows one highlight of each)
//! over a bluish ambient light.
//!
//! `cargo run --release --example own_scene -- own_scene.png`

use phong_raster::prelude::*;
use std::error::Error;
use std::process::ExitCode;

fn main() -> ExitCode {
    let out = std::env::args().nth(1).unwrap_or_else(|| "own_scene.png".into());
    match run(&out) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("own_scene: {e}");
            ExitCode::FAILURE
        }
    }
}

/// A cube of side 2 around the origin; flat shading lights each face by its own normal.
fn cube() -> Result<Mesh, MeshError> {
    let p = [-1.0f32, 1.0];
    let positions = (0..8)
        .map(|k| Vec3::new(p[k & 1], p[(k >> 1) & 1], p[k >> 2]))
        .collect();
    // Two counter-clockwise triangles per face, seen from outside.
    let quads = [
        [0, 4, 6, 2],
        [1, 3, 7, 5],
        [0, 1, 5, 4],
        [2, 6, 7, 3],
        [0, 2, 3, 1],
        [4, 5, 7, 6],
    ];
    let triangles = quads
        .iter()
        .flat_map(|&[a, b, c, d]| [[a, b, c], [a, c, d]])
        .collect();
    Mesh::with_computed_normals(positions, triangles)
}

/// A floor: the square of side `2·half` at height `y`, facing up.
fn floor(y: f32, half: f32) -> Result<Mesh, MeshError> {
    let corners = [(-half, half), (half, half), (half, -half), (-half, -half)];
    let positions = corners.iter().map(|&(x, z)| Vec3::new(x, y, z)).collect();
    Mesh::with_computed_normals(positions, vec![[0, 1, 2], [0, 2, 3]])
}

fn run(out: &str) -> Result<(), Box<dyn Error>> {
    let mut world = World::new();
    world.spawn((Camera::perspective(45f32.to_radians())
        .look_at(DVec3::new(0.0, 2.2, 6.5), DVec3::new(0.3, -0.3, -0.5))
        .with_depth(0.5, 50.0),));
    world.spawn((Light::directional(Vec3::new(-1.0, 2.0, 1.5)).with_intensity(0.55),));
    world.spawn((Light::point(DVec3::new(2.5, 3.0, 2.5))
        .with_color(Vec3::new(1.0, 0.85, 0.6))
        .with_intensity(0.6),));
    world.spawn((Ambient(Vec3::new(0.45, 0.5, 0.65)),));

    let ball = MeshRef::new(Mesh::uv_sphere(96, 48)?);
    let at = |x: f64, y: f64, z: f64, scale: f32| Transform {
        translation: DVec3::new(x, y, z),
        scale: Vec3::splat(scale),
        ..Default::default()
    };
    let material = |color: Vec3, ka: f32, kd: f32, ks: f32, shininess: f32| Material {
        color,
        ka,
        kd,
        ks,
        shininess,
        ..Default::default()
    };
    let red = material(Vec3::new(0.9, 0.08, 0.08), 0.15, 0.75, 0.6, 60.0);
    world.spawn((ball.clone(), at(-1.3, 0.0, 0.0, 1.0), red, ShadingMode::Phong));
    let green = material(Vec3::new(0.2, 0.8, 0.3), 0.15, 0.8, 0.3, 8.0);
    world.spawn((ball, at(1.3, -0.4, 0.8, 0.6), green, ShadingMode::Gouraud));
    let gold = material(Vec3::new(1.0, 0.72, 0.2), 0.2, 0.75, 0.2, 16.0);
    let cube_at = Transform {
        rotation: Quat::from_rotation_y(35f32.to_radians()),
        ..at(0.4, -0.55, -1.5, 0.45)
    };
    world.spawn((MeshRef::new(cube()?), cube_at, gold, ShadingMode::Flat));
    let blue = material(Vec3::new(0.3, 0.4, 1.0), 0.2, 0.7, 0.4, 20.0);
    let facets = MeshRef::new(Mesh::uv_sphere(12, 6)?);
    world.spawn((facets, at(2.6, 0.0, -2.2, 1.0), blue, ShadingMode::Flat));
    let grey = material(Vec3::new(0.75, 0.75, 0.7), 0.15, 0.7, 0.35, 24.0);
    world.spawn((
        MeshRef::new(floor(-1.0, 5.0)?),
        Transform::default(),
        grey,
        ShadingMode::Phong,
    ));

    let mut renderer = Renderer::builder()
        .threads(0)
        .background(Vec3::new(0.04, 0.05, 0.09))
        .build()?;
    let mut fb = Framebuffer::new(800, 500)?;
    let stats = renderer.render(&mut world, &mut fb)?;
    fb.save_png(out)?;
    println!(
        "own_scene: {} entities, {} of {} triangles in front, {} pixels written: {out}",
        stats.entities,
        stats.triangles_front(),
        stats.triangles_in,
        stats.pixels_written
    );
    Ok(())
}
