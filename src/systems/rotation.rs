//! The rotation system: spins entities by real elapsed time.

use crate::components::{Spin, Transform};
use glam::Quat;
use hecs::World;

/// Turns every entity with a [`Spin`] by `rate·dt` about its model-space axis:
/// `rotation ← normalize(rotation · R(axis, rate·dt))`. A zero or non-finite axis, rate or
/// `dt` leaves the rotation unchanged.
pub fn run(world: &mut World, dt: f32) {
    for (transform, spin) in world.query_mut::<(&mut Transform, &Spin)>() {
        let angle = spin.rate * dt;
        let Some(axis) = crate::math::try_unit(spin.axis) else {
            continue;
        };
        if !angle.is_finite() || angle == 0.0 {
            continue;
        }
        transform.rotation = (transform.rotation * Quat::from_axis_angle(axis, angle)).normalize();
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use glam::Vec3;

    #[test]
    fn spin_times_dt_in_the_model_frame() {
        let mut w = World::new();
        let tilt = Quat::from_rotation_x(20f32.to_radians());
        let e = w.spawn((
            Transform {
                rotation: tilt,
                ..Default::default()
            },
            Spin {
                axis: Vec3::Y,
                rate: 1.5,
            },
        ));
        for _ in 0..10 {
            run(&mut w, 0.1);
        }
        let r = w.get::<&Transform>(e).unwrap().rotation;
        let expect = tilt * Quat::from_rotation_y(1.5);
        assert!(
            r.abs_diff_eq(expect, 1e-5) || r.abs_diff_eq(-expect, 1e-5),
            "{r:?}"
        );
        run(&mut w, f32::NAN);
        assert_eq!(w.get::<&Transform>(e).unwrap().rotation, r);
    }
}
