//! Hinge motors and stops, fixed joints, and a pendulum chain's energy.

mod common;

use common::*;
use physics::{BodyDesc, BodyId, HingeDesc, JointId, MassProps, Vec3, World, WorldParams, na};

/// A rod of `mass` and `length` hanging from a hinge at the origin about `axis`, its centre at `centre`.
fn rod_on_hinge(world: &mut World, centre: Vec3, axis: Vec3, mass: f64) -> (BodyId, JointId) {
    let body = world.add_body(BodyDesc::new(
        na::Isometry3::translation(centre.x, centre.y, centre.z),
        MassProps::cuboid(mass, Vec3::new(0.02, 0.02, 0.02)),
    ));
    let joint = world.add_hinge(HingeDesc::new(body, None, na::Point3::origin(), axis));
    (body, joint)
}

#[test]
fn hinge_motor_tracks_the_commanded_velocity() {
    let mut world = World::new(awake_params());
    // Vertical axis: gravity exerts no torque about it.
    let (_, j) = rod_on_hinge(&mut world, Vec3::new(0.3, 0.0, 0.0), Vec3::z(), 1.0);
    world.set_hinge_velocity(j, 2.0);
    world.step(0.02).unwrap();
    for _ in 0..10 {
        let before = world.hinge_angle(j);
        world.step(0.02).unwrap();
        let rate = world.hinge_rate(j);
        assert!((rate - 2.0).abs() < 1e-3, "rate {rate}");
        let advance = world.hinge_angle(j) - before;
        assert!((advance - 0.04).abs() < 1e-3, "advance {advance}");
    }
}

#[test]
fn hinge_motor_holds_a_light_load_and_yields_to_one_beyond_fmax() {
    // Horizontal axis, arm 0.5 m: torque m g 0.5 is 4.9 N m for 1 kg (below FMax 10), 24.5 for 5 kg.
    for (mass, holds) in [(1.0, true), (5.0, false)] {
        let mut world = World::new(awake_params());
        let (_, j) = rod_on_hinge(&mut world, Vec3::new(0.5, 0.0, 0.0), Vec3::y(), mass);
        for _ in 0..10 {
            world.step(0.02).unwrap();
        }
        let angle = world.hinge_angle(j);
        if holds {
            assert!(angle.abs() < 1e-3, "held load sagged to {angle}");
        } else {
            assert!(angle.abs() > 0.05, "overload did not move: {angle}");
        }
    }
}

#[test]
fn hinge_stops_hold_and_a_command_away_from_the_stop_moves_off_it() {
    let mut world = World::new(awake_params());
    let body = world.add_body(BodyDesc::new(
        na::Isometry3::translation(0.3, 0.0, 0.0),
        MassProps::cuboid(1.0, Vec3::new(0.02, 0.02, 0.02)),
    ));
    let mut desc = HingeDesc::new(body, None, na::Point3::origin(), Vec3::z());
    desc.lo_stop = -0.5;
    desc.hi_stop = 0.5;
    let j = world.add_hinge(desc);
    world.set_hinge_velocity(j, 3.0);
    let mut max_angle: f64 = 0.0;
    for _ in 0..50 {
        world.step(0.02).unwrap();
        max_angle = max_angle.max(world.hinge_angle(j));
    }
    assert!(max_angle < 0.5 + 0.07, "overshoot to {max_angle}");
    assert!(
        (world.hinge_angle(j) - 0.5).abs() < 0.01,
        "rests at {}",
        world.hinge_angle(j)
    );
    world.set_hinge_velocity(j, -3.0);
    for _ in 0..5 {
        world.step(0.02).unwrap();
    }
    assert!(
        (world.hinge_rate(j) + 3.0).abs() < 1e-2,
        "rate away {}",
        world.hinge_rate(j)
    );
    assert!(world.hinge_angle(j) < 0.4);
}

#[test]
fn fixed_joint_holds_a_body_against_gravity() {
    let mut world = World::new(awake_params());
    let body = world.add_body(BodyDesc::new(
        na::Isometry3::translation(0.0, 0.0, 1.0),
        MassProps::sphere(2.0, 0.1),
    ));
    world.add_fixed(body, None);
    for _ in 0..100 {
        world.step(0.02).unwrap();
    }
    let p = world.body_pose(body).translation.vector;
    // Sag from the soft constraint: cfm m g h / erp per step balance, well under a millimetre.
    assert!(
        (p - Vec3::new(0.0, 0.0, 1.0)).norm() < 1e-4,
        "drifted to {p}"
    );
    assert!(world.body_pose(body).rotation.angle() < 1e-6);
}

fn chain_energy(world: &World, bodies: &[BodyId], g: f64) -> f64 {
    bodies
        .iter()
        .map(|&b| {
            let m = world.body_mass(b);
            let v = world.body_linvel(b);
            let w = world.body_angvel(b);
            let i = 1.0 / 12.0 * m * (0.2 * 0.2 + 0.02 * 0.02);
            0.5 * m * v.norm_squared()
                + 0.5 * i * w.norm_squared()
                + m * g * world.body_pose(b).translation.z
        })
        .sum()
}

#[test]
fn pendulum_chain_without_drag_conserves_energy_approximately() {
    let params = WorldParams {
        auto_disable: None,
        ..WorldParams::default()
    };
    let mut world = World::new(params);
    let mut bodies = Vec::new();
    let mut parent = None;
    // Three 0.2 m links, horizontal along x, hinged about y.
    for k in 0..3 {
        let x0 = 0.2 * k as f64;
        let b = world.add_body(BodyDesc::new(
            na::Isometry3::translation(x0 + 0.1, 0.0, 0.0),
            MassProps::cuboid(0.5, Vec3::new(0.1, 0.01, 0.01)),
        ));
        let mut desc = HingeDesc::new(b, parent, na::Point3::new(x0, 0.0, 0.0), Vec3::y());
        desc.max_force = 0.0;
        world.add_hinge(desc);
        bodies.push(b);
        parent = Some(b);
    }
    let e0 = chain_energy(&world, &bodies, 9.81);
    let mut worst_loss: f64 = 0.0;
    let mut worst_gain: f64 = 0.0;
    for _ in 0..200 {
        world.step(0.005).unwrap();
        let e = chain_energy(&world, &bodies, 9.81);
        worst_loss = worst_loss.max(e0 - e);
        worst_gain = worst_gain.max(e - e0);
    }
    // Scale: the chain's potential energy range (drop of the centre of mass by ~0.3 m). The first-order
    // velocity-level scheme (ODE's) only dissipates: a few per cent over a second of wild swinging,
    // and it never gains energy.
    let scale = 1.5 * 9.81 * 0.3;
    assert!(
        worst_loss < 0.05 * scale,
        "energy loss {worst_loss} of {scale}"
    );
    assert!(
        worst_gain < 0.005 * scale,
        "energy gain {worst_gain} of {scale}"
    );
    // And it really swung.
    assert!(world.body_pose(bodies[2]).translation.z < -0.1);
}

#[test]
fn teleporting_a_body_updates_the_angles_of_its_hinges_only() {
    let mut world = World::new(awake_params());
    let (moved, turned) = rod_on_hinge(&mut world, Vec3::new(0.3, 0.0, 0.0), Vec3::z(), 1.0);
    let (_, untouched) = rod_on_hinge(&mut world, Vec3::new(0.0, 0.3, 0.0), Vec3::z(), 1.0);
    assert!(world.hinge_angle(turned).abs() < 1e-12);
    // Swing the first rod 0.5 rad about its hinge's axis, as a teleport.
    let rotation = na::UnitQuaternion::from_axis_angle(&Vec3::z_axis(), 0.5);
    let centre = rotation * Vec3::new(0.3, 0.0, 0.0);
    world.set_body_pose(
        moved,
        na::Isometry3::from_parts(na::Translation3::from(centre), rotation),
    );
    assert!(
        (world.hinge_angle(turned) - 0.5).abs() < 1e-9,
        "{}",
        world.hinge_angle(turned)
    );
    assert!(world.hinge_angle(untouched).abs() < 1e-12);
}

#[test]
fn a_motor_command_wakes_a_sleeping_body_but_does_not_reset_an_awake_ones_idle_count() {
    // ODE tests for auto-disable at the start of a step, and rcssserver3d's HingeEffector enables its
    // body only if it is disabled: a command given in the step in which a still body falls asleep is
    // lost, the next one wakes it.
    let build = || {
        let mut world = World::new(WorldParams::default());
        let (body, j) = rod_on_hinge(&mut world, Vec3::new(0.3, 0.0, 0.0), Vec3::z(), 1.0);
        (world, body, j)
    };
    let (mut world, body, _) = build();
    let mut awake_steps = 0;
    while world.body_enabled(body) {
        world.step(0.02).unwrap();
        awake_steps += 1;
        assert!(awake_steps < 100, "a still hinged body never sleeps");
    }
    // The same world, commanded in the step in which it falls asleep.
    let (mut world, body, j) = build();
    for _ in 0..awake_steps - 1 {
        world.step(0.02).unwrap();
    }
    assert!(world.body_enabled(body));
    // Not exactly zero: the alignment rows' CFM lets gravity's torque twist the rod a little while
    // it settles (ODE's too).
    let settled = world.hinge_angle(j);
    world.set_hinge_velocity(j, 2.0);
    world.step(0.02).unwrap();
    assert!(
        !world.body_enabled(body),
        "the command reset the idle count"
    );
    assert_eq!(world.hinge_angle(j), settled, "a sleeping body moved");
    world.set_hinge_velocity(j, 2.0);
    assert!(world.body_enabled(body), "a command wakes a sleeping body");
    world.step(0.02).unwrap();
    assert!((world.hinge_angle(j) - settled - 0.04).abs() < 1e-3);
}

/// Centre of mass of `bodies`.
fn centre_of_mass(world: &World, bodies: &[BodyId]) -> Vec3 {
    let mass: f64 = bodies.iter().map(|&b| world.body_mass(b)).sum();
    bodies
        .iter()
        .map(|&b| world.body_pose(b).translation.vector * world.body_mass(b))
        .sum::<Vec3>()
        / mass
}

#[test]
fn a_body_woken_through_its_island_keeps_its_idle_count_as_in_ode() {
    // Three rods hinged in a row float without gravity. Once asleep, a slow command on the first
    // hinge wakes its two bodies (dBodyEnable: their idle counts start over); the third is woken by
    // the island walk, which in ODE only clears its disabled flag. Still idle at the start of each
    // following step, it is frozen again (velocities zeroed) and woken again by the walk, so its
    // momentum is lost every step and the free chain's centre of mass, which an isolated system keeps,
    // drifts. (Restarting its idle count instead kept P4's robot a step late on every body that moved
    // slowly after waking: docs/fidelity-hiprec.md.)
    let mut world = World::new(WorldParams {
        gravity: Vec3::zeros(),
        ..WorldParams::default()
    });
    let rod = |world: &mut World, x: f64| {
        world.add_body(BodyDesc::new(
            na::Isometry3::translation(x, 0.0, 0.0),
            MassProps::cuboid(1.0, Vec3::new(0.2, 0.02, 0.02)),
        ))
    };
    let bodies = [
        rod(&mut world, 0.0),
        rod(&mut world, 0.2),
        rod(&mut world, 0.4),
    ];
    let first = world.add_hinge(HingeDesc::new(
        bodies[0],
        Some(bodies[1]),
        na::Point3::new(0.1, 0.0, 0.0),
        Vec3::z(),
    ));
    world.add_hinge(HingeDesc::new(
        bodies[1],
        Some(bodies[2]),
        na::Point3::new(0.3, 0.0, 0.0),
        Vec3::z(),
    ));
    let mut steps = 0;
    while bodies.iter().any(|&b| world.body_enabled(b)) {
        world.step(0.02).unwrap();
        steps += 1;
        assert!(steps < 100, "a still chain never sleeps");
    }
    let before = centre_of_mass(&world, &bodies);
    // 0.005 rad/s: every body stays below ODE's 0.01 m/s and 0.01 rad/s thresholds.
    world.set_hinge_velocity(first, 0.005);
    assert!(world.body_enabled(bodies[0]) && world.body_enabled(bodies[1]));
    assert!(
        !world.body_enabled(bodies[2]),
        "the command woke the third rod"
    );
    for _ in 0..5 {
        world.step(0.02).unwrap();
        assert!(bodies.iter().all(|&b| world.body_enabled(b)));
    }
    let drift = (centre_of_mass(&world, &bodies) - before).norm();
    assert!(drift > 1e-7, "centre of mass drifted only {drift} m");
    assert!(drift < 1e-4, "centre of mass drifted {drift} m");
}

#[test]
fn a_joint_added_between_steps_acts_though_the_islands_stay_the_same() {
    // Two falling bodies hinged together: one island before and after a fixed joint to the world is
    // added, so only the new joint set tells the stepper to group the joints anew.
    let mut world = World::new(awake_params());
    // Unpowered hinges (the default motor would hold the bodies).
    let free = |b: BodyId, parent: Option<BodyId>, anchor: na::Point3<f64>| HingeDesc {
        max_force: 0.0,
        ..HingeDesc::new(b, parent, anchor, Vec3::y())
    };
    let mass = MassProps::cuboid(1.0, Vec3::new(0.02, 0.02, 0.02));
    let a = world.add_body(BodyDesc::new(
        na::Isometry3::translation(0.3, 0.0, 0.0),
        mass,
    ));
    let b = world.add_body(BodyDesc::new(
        na::Isometry3::translation(0.6, 0.0, 0.0),
        mass,
    ));
    world.add_hinge(free(a, None, na::Point3::origin()));
    world.add_hinge(free(b, Some(a), na::Point3::new(0.45, 0.0, 0.0)));
    for _ in 0..5 {
        world.step(0.02).unwrap();
    }
    assert!(
        world.body_linvel(b).z < -0.1,
        "body b must fall before it is fixed"
    );
    world.add_fixed(b, None);
    for _ in 0..5 {
        world.step(0.02).unwrap();
    }
    let v = world.body_linvel(b);
    assert!(
        v.norm() < 1e-2,
        "the fixed joint holds body b, speed {}",
        v.norm()
    );
}
