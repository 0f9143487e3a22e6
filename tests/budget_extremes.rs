//! The error budget at the extremes (issue 13): a 1x1 image, entities behind the camera
//! or far outside the view (no level is chosen or built for them), a sphere a billion
//! pixels across (clipped: the finest level, counted as unmet), and a budget no level
//! meets (the finest level, said once in `FrameStats::budget_unmet`).

use phong_raster::budget::Budget;
use phong_raster::lod::{self, Detail, SPHERE_LADDER};
use phong_raster::prelude::*;

fn budget(e: f32) -> Budget {
    Budget::new(e, 0.5).unwrap()
}

#[test]
fn a_one_pixel_image() {
    let (mut world, ball) = scene::seed(128, 64, &SceneOptions::default()).unwrap();
    lod::apply_budget(&mut world, budget(1.0));
    let mut fb = Framebuffer::new(1, 1).unwrap();
    let stats = Renderer::new().render(&mut world, &mut fb).unwrap();
    assert_eq!(stats.budget_unmet, 0);
    let (_, slices, _) = world.get::<&Detail>(ball).unwrap().chosen().unwrap();
    assert!(slices <= 64, "{slices}");
}

#[test]
fn entities_behind_or_far_outside_the_view_get_no_level() {
    let mut world = World::new();
    world.spawn((Camera::perspective(1.0).look_at(DVec3::ZERO, DVec3::NEG_Z),));
    world.spawn((Light::directional(Vec3::Z),));
    let ball = MeshRef::new(Mesh::uv_sphere(20, 10).unwrap());
    let at = |x: f64, z: f64| Transform {
        translation: DVec3::new(x, 0.0, z),
        ..Default::default()
    };
    let behind = world.spawn((ball.clone(), at(0.0, 5.0), ShadingMode::Gouraud));
    let aside = world.spawn((ball.clone(), at(1e6, -5.0), ShadingMode::Gouraud));
    let seen = world.spawn((ball.clone(), at(0.0, -5.0), ShadingMode::Gouraud));
    lod::apply_budget(&mut world, budget(1.0));
    let mut fb = Framebuffer::new(64, 48).unwrap();
    Renderer::new().render(&mut world, &mut fb).unwrap();
    for e in [behind, aside] {
        assert!(world.get::<&Detail>(e).unwrap().chosen().is_none());
        // The mesh it was given, untouched: nothing was built for it.
        assert!(std::sync::Arc::ptr_eq(
            &world.get::<&MeshRef>(e).unwrap().0,
            &ball.0
        ));
    }
    assert!(world.get::<&Detail>(seen).unwrap().chosen().is_some());
}

#[test]
fn a_sphere_a_billion_pixels_across_takes_the_finest_level() {
    let (mut world, ball) = scene::seed(16, 8, &SceneOptions::default()).unwrap();
    world.get::<&mut Transform>(ball).unwrap().scale = Vec3::splat(2.6e7);
    // A radius of 2.6e7 units is 5e8 pixels (19.2 px a unit): 1e9 across. Its top just
    // below the view centre.
    world.get::<&mut Transform>(ball).unwrap().translation = DVec3::new(0.0, -2.6e7 - 1.0, 0.0);
    lod::apply_budget(&mut world, budget(1.0));
    let mut fb = Framebuffer::new(64, 48).unwrap();
    let stats = Renderer::new().render(&mut world, &mut fb).unwrap();
    let d = world.get::<&Detail>(ball).unwrap();
    let c = d.choice().unwrap();
    assert!(!c.meets && c.level == SPHERE_LADDER.len() - 1, "{c:?}");
    assert_eq!(stats.budget_unmet, 1);
}

#[test]
fn an_unmeetable_budget_draws_the_finest_level_and_says_so() {
    let (mut world, ball) = scene::seed(128, 64, &SceneOptions::default()).unwrap();
    lod::apply_budget(&mut world, budget(1e-4));
    let mut fb = Framebuffer::new(32, 24).unwrap();
    let mut r = Renderer::new();
    for _ in 0..3 {
        let stats = r.render(&mut world, &mut fb).unwrap();
        assert_eq!(stats.budget_unmet, 1);
    }
    let (mode, slices, _) = world.get::<&Detail>(ball).unwrap().chosen().unwrap();
    assert_eq!(
        (mode, slices),
        (ShadingMode::Phong, *SPHERE_LADDER.last().unwrap())
    );
}
