//! A NAO-like robot (type 0 layout) standing and moving on the ground.

mod common;

use common::nao_like::{self, STANDING_TORSO_Z};
use common::*;
use physics::{Vec3, World};

#[test]
fn nao_like_robot_stands_still_on_its_feet_with_its_weight_on_the_soles() {
    let mut world = World::new(awake_params());
    add_ground(&mut world);
    let robot = nao_like::build(&mut world, Vec3::new(0.0, 0.0, STANDING_TORSO_Z + 0.005), 1);
    assert!((nao_like::total_mass() - 4.6071).abs() < 1e-9);
    for _ in 0..100 {
        world.step(0.02).unwrap();
    }
    let torso = world.body_pose(robot.bodies[0]).translation;
    assert!(
        (torso.z - (STANDING_TORSO_Z - 0.001)).abs() < 0.002,
        "torso z {}",
        torso.z
    );
    assert!(
        torso.x.abs() < 1e-3 && torso.y.abs() < 2e-3,
        "torso {torso}"
    );
    for &j in &robot.joints {
        assert!(
            world.hinge_angle(j).abs() < 0.2f64.to_radians(),
            "joint drift"
        );
    }
    let weight = nao_like::total_mass() * 9.81;
    let on_soles: f64 = robot
        .feet
        .iter()
        .flat_map(|&f| world.geom_contacts(f))
        .map(|c| c.force.z)
        .sum();
    assert!(
        (on_soles - weight).abs() < 0.01 * weight,
        "sole force {on_soles} vs {weight}"
    );
    assert_eq!(world.stats().capped, 0);
}

#[test]
fn commanded_knee_bend_moves_the_joint_at_the_commanded_rate() {
    let mut world = World::new(awake_params());
    add_ground(&mut world);
    let robot = nao_like::build(&mut world, Vec3::new(0.0, 0.0, STANDING_TORSO_Z + 0.002), 1);
    for _ in 0..20 {
        world.step(0.02).unwrap();
    }
    // Unloaded: an elbow yaw tracks the velocity command.
    let elbow = robot.joints[5];
    world.set_hinge_velocity(elbow, 1.0);
    world.step(0.02).unwrap();
    let a0 = world.hinge_angle(elbow);
    for _ in 0..10 {
        world.step(0.02).unwrap();
    }
    let rate = (world.hinge_angle(elbow) - a0) / 0.2;
    assert!((rate - 1.0).abs() < 0.01, "elbow rate {rate}");
}

#[test]
fn deep_mirror_symmetric_start_splits_the_load_evenly_between_the_feet() {
    // Soles 2.2 cm inside the ground, deeper than the foot is thick: as in ODE's box-plane test only
    // the bottom face's corners touch, so the contact sets are mirror images and the unique LCP
    // solution loads both feet alike (the original: 69.67 N each for type 1 beamed at z = 0.4).
    let mut world = World::new(awake_params());
    add_ground(&mut world);
    let robot = nao_like::build(&mut world, Vec3::new(0.0, 0.0, STANDING_TORSO_Z - 0.022), 1);
    for _ in 0..3 {
        world.step(0.02).unwrap();
        let f: Vec<f64> = robot
            .feet
            .iter()
            .map(|&g| world.geom_contacts(g).map(|c| c.force.z).sum())
            .collect();
        assert!(f[0] > 1.0, "feet pushed out: {f:?}");
        assert!(
            (f[0] - f[1]).abs() < 1e-6 * f[0].max(1.0),
            "uneven split {f:?}"
        );
        for &g in &robot.feet {
            assert_eq!(world.geom_contacts(g).count(), 4);
        }
    }
}
