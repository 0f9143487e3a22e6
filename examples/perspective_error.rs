//! The interior RMSE of one sphere under a perspective camera at distances 2 to 50 (its
//! radius 1, the field of view set so that it fills 80 % of a 640x480 view, as the seed's
//! does), on the view axis and off it, for the perspective factor of
//! `phong_raster::budget::perspective_factor`.
//!
//! `cargo run --release --example perspective_error`

use phong_raster::prelude::*;
use phong_raster::reference::{compare_interior, ExactScene};
fn main() {
    for (mode, s) in [
        (ShadingMode::Gouraud, 32u32),
        (ShadingMode::Gouraud, 64),
        (ShadingMode::Phong, 32),
        (ShadingMode::Flat, 64),
    ] {
        for d in [2.0f64, 3.0, 4.0, 6.0, 12.0, 50.0] {
            for x in [0.0f64, -0.45] {
                let mut world = World::new();
                let fov = 2.0 * (1.2 / d).atan() as f32; // the sphere fills 80% as the seed
                world.spawn((Camera::perspective(fov).look_at(DVec3::ZERO, DVec3::new(0.0, 0.0, -1.0)),));
                world.spawn((Light::directional(scene::seed_light_direction()),));
                world.spawn((
                    MeshRef::new(Mesh::uv_sphere(s, s / 2).unwrap()),
                    Transform {
                        translation: DVec3::new(x * d / 3.0, 0.0, -d),
                        rotation: scene::seed_rotation(0.0),
                        ..Default::default()
                    },
                    Material::default(),
                    mode,
                ));
                let (w, h) = (640, 480);
                let exact = ExactScene::from_world(&world, w, h).unwrap();
                let mut fb = Framebuffer::new(w, h).unwrap();
                Renderer::new().render(&mut world, &mut fb).unwrap();
                let a = compare_interior(&exact, fb.color(), 2.0);
                println!("{mode} {s} D {d} x {x}: rmse {:.3} over {}", a.rmse, a.measured);
            }
        }
    }
}
