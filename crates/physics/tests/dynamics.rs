//! Free bodies, resting contact and the ball's roll and bounce.

mod common;

use common::*;
use physics::{BodyDesc, GeomDesc, MassProps, Shape, SurfaceParams, Vec3, World, WorldParams, na};

#[test]
fn free_fall_follows_the_semi_implicit_closed_form() {
    let mut world = World::new(awake_params());
    let body = world.add_body(BodyDesc::new(
        na::Isometry3::translation(0.0, 0.0, 10.0),
        MassProps::sphere(1.0, 0.1),
    ));
    let (h, g) = (0.02, 9.81);
    for n in 1..=50u32 {
        world.step(h).unwrap();
        let n = f64::from(n);
        // v_n = -g h n, z_n = z_0 - g h^2 n (n + 1) / 2 (velocity first, then position).
        let v = world.body_linvel(body).z;
        let z = world.body_pose(body).translation.z;
        assert!((v + g * h * n).abs() < 1e-12, "v at step {n}: {v}");
        assert!((z - (10.0 - g * h * h * n * (n + 1.0) / 2.0)).abs() < 1e-11);
    }
    // Within h g t / 2 of the continuous solution.
    let t = 1.0;
    let z = world.body_pose(body).translation.z;
    assert!((z - (10.0 - 0.5 * g * t * t)).abs() <= 0.5 * g * h * t + 1e-9);
}

#[test]
fn spinning_free_body_keeps_a_unit_quaternion_and_angular_momentum_direction() {
    let mut world = World::new(awake_params());
    let body = world.add_body(BodyDesc::new(
        na::Isometry3::identity(),
        MassProps::cuboid(1.0, Vec3::new(0.1, 0.2, 0.3)),
    ));
    world.set_body_velocity(body, Vec3::zeros(), Vec3::new(0.0, 0.0, 3.0));
    for _ in 0..100 {
        world.step(0.01).unwrap();
    }
    // Spin about a principal axis stays about that axis (the gyroscopic term vanishes there).
    let w = world.body_angvel(body);
    assert!((w - Vec3::new(0.0, 0.0, 3.0)).norm() < 1e-9, "{w}");
    let q = world.body_pose(body).rotation;
    // 1 s at 3 rad/s about z: yaw 3 rad (first-order quaternion update, renormalised each step).
    let (roll, pitch, yaw) = q.euler_angles();
    assert!(roll.abs() < 1e-12 && pitch.abs() < 1e-12);
    assert!((yaw - 3.0).abs() < 1e-2, "yaw {yaw}");
    assert!((q.quaternion().norm() - 1.0).abs() < 1e-12);
}

#[test]
fn box_rests_on_the_plane_with_its_weight_and_erp_cfm_penetration() {
    let mut world = World::new(awake_params());
    let mut ground = GeomDesc::static_geom(Shape::Plane {
        normal: Vec3::z(),
        d: 0.0,
    });
    ground.surface = SurfaceParams::rcss_ground();
    world.add_geom(ground);
    let (m, half) = (2.0, Vec3::new(0.1, 0.15, 0.05));
    let body = world.add_body(BodyDesc::new(
        na::Isometry3::translation(0.0, 0.0, half.z + 0.01),
        MassProps::cuboid(m, half),
    ));
    let mut g = GeomDesc::attached(body, Shape::Box { half_extents: half });
    g.surface = SurfaceParams::rcss_robot();
    let geom = world.add_geom(g);
    for _ in 0..200 {
        world.step(0.02).unwrap();
    }
    let contacts: Vec<_> = world.geom_contacts(geom).collect();
    assert_eq!(contacts.len(), 4, "four corners touch");
    let total: Vec3 = contacts.iter().map(|c| c.force).sum();
    let weight = m * 9.81;
    assert!(
        (total.z - weight).abs() < 1e-6 * weight,
        "normal force {total}"
    );
    assert!(total.x.abs() < 1e-9 && total.y.abs() < 1e-9);
    // At rest J v = 0 = erp (depth - layer) / h - cfm lambda, per corner with lambda = m g / 4.
    let (erp, cfm, layer, h) = (0.4, 1e-4, 0.001, 0.02);
    let expected_depth = layer + cfm * (weight / 4.0) * h / erp;
    let depth = half.z - world.body_pose(body).translation.z;
    assert!(
        (depth - expected_depth).abs() < 1e-7,
        "depth {depth} expected {expected_depth}"
    );
}

fn rolling_ball(v0: f64) -> (World, physics::BodyId) {
    let mut world = World::new(WorldParams::default());
    add_ground(&mut world);
    let (ball, _) = add_ball(&mut world, Vec3::new(0.0, 0.0, BALL_RADIUS));
    for _ in 0..30 {
        world.step(0.02).unwrap();
    }
    world.set_body_pose(ball, na::Isometry3::translation(0.0, 0.0, BALL_RADIUS));
    world.set_body_velocity(ball, Vec3::new(v0, 0.0, 0.0), Vec3::zeros());
    (world, ball)
}

#[test]
fn rolling_ball_loses_speed_to_rolling_then_decays_with_drag() {
    let (mut world, ball) = rolling_ball(2.0);
    world.step(0.02).unwrap();
    world.step(0.02).unwrap();
    // Sliding with near-infinite friction turns into rolling: a solid sphere keeps 5/7 of its speed
    // (the original loses 28%: mean speed 1.436 m/s over the first 0.04 s).
    let x = world.body_pose(ball).translation.x;
    let mean = x / 0.04;
    assert!(
        (mean - 1.436).abs() < 0.03,
        "mean speed over 0.04 s: {mean}"
    );
    let v = world.body_linvel(ball).x;
    let w = world.body_angvel(ball).y;
    assert!(
        (w * BALL_RADIUS - v).abs() < 0.02 * v,
        "rolling: v {v} w r {}",
        w * BALL_RADIUS
    );
    // Then v = v0' exp(-k t), k from drag on a rolling sphere: (c + c_ang / r^2) / (7/5 m).
    let v_a = world.body_linvel(ball).x;
    for _ in 0..50 {
        world.step(0.02).unwrap();
    }
    let v_b = world.body_linvel(ball).x;
    let k = (v_a / v_b).ln() / 1.0;
    let k_expected = (0.01 + 0.00005 / (BALL_RADIUS * BALL_RADIUS)) / (1.4 * BALL_MASS);
    assert!(
        (k - k_expected).abs() < 0.02 * k_expected,
        "decay {k} vs {k_expected}"
    );
    assert!(
        (k - 1.062).abs() < 0.03,
        "the original's decay is 1.062/s, we get {k}"
    );
}

#[test]
fn rolling_ball_stops_where_the_original_stops() {
    let (mut world, ball) = rolling_ball(2.0);
    for _ in 0..500 {
        world.step(0.02).unwrap();
    }
    let p = world.body_pose(ball).translation;
    assert!((p.x - 1.354).abs() < 0.05 * 1.354, "stops at {}", p.x);
    // Resting depth from the ball-ground ERP/CFM: 0.001 + 0.05 m g h / 0.35 = 1.73 mm (original 1.7).
    let sink = BALL_RADIUS - p.z;
    assert!((sink - 0.00173).abs() < 0.0002, "sinks {sink}");
}

#[test]
fn ball_dropped_from_one_metre_bounces_like_the_original() {
    let mut world = World::new(WorldParams::default());
    add_ground(&mut world);
    let (ball, _) = add_ball(&mut world, Vec3::new(0.0, 0.0, 1.0));
    let mut peaks = Vec::new();
    let mut prev = 0.0;
    for _ in 0..120 {
        world.step(0.02).unwrap();
        let v = world.body_linvel(ball).z;
        if prev > 0.0 && v <= 0.0 {
            peaks.push(world.body_pose(ball).translation.z);
        }
        prev = v;
    }
    assert!(peaks.len() >= 3, "peaks {peaks:?}");
    // Original: 0.387, 0.188, 0.0995 (restitution well under the configured 0.8 from the soft CFM).
    assert!(
        (peaks[0] - 0.387).abs() < 0.1 * 0.387,
        "first peak {}",
        peaks[0]
    );
    assert!(
        (peaks[1] - 0.188).abs() < 0.15 * 0.188,
        "second peak {}",
        peaks[1]
    );
    assert!(
        peaks[0] < 0.8 * 0.8 * 1.0,
        "softer than the configured restitution"
    );
}

/// A ball resting on the ground for 40 steps, by then asleep (ODE's auto-disable: idle for ten steps).
fn sleeping_ball() -> (World, physics::BodyId, physics::GeomId) {
    let mut world = World::new(WorldParams::default());
    add_ground(&mut world);
    let (ball, geom) = add_ball(&mut world, Vec3::new(0.0, 0.0, BALL_RADIUS));
    for _ in 0..40 {
        world.step(0.02).unwrap();
    }
    assert!(!world.body_enabled(ball), "resting ball sleeps");
    (world, ball, geom)
}

#[test]
fn auto_disable_freezes_a_resting_ball_but_never_one_in_mid_air() {
    // On the ground: idle for ten steps -> asleep, velocities zeroed; a push wakes it.
    let (mut world, ball, _) = sleeping_ball();
    world.set_body_velocity(ball, Vec3::new(1.0, 0.0, 0.0), Vec3::zeros());
    assert!(world.body_enabled(ball));
    world.step(0.02).unwrap();
    assert!(world.body_pose(ball).translation.x > 0.01);
    // Without gravity and without contact, a still body floats awake (ODE's mid-air rule).
    let mut world = World::new(WorldParams {
        gravity: Vec3::zeros(),
        ..WorldParams::default()
    });
    let (ball, _) = add_ball(&mut world, Vec3::new(0.0, 0.0, 1.0));
    for _ in 0..40 {
        world.step(0.02).unwrap();
    }
    assert!(
        world.body_enabled(ball),
        "a body touching nothing is never frozen"
    );
}

#[test]
fn placing_a_sleeping_body_leaves_it_asleep_where_it_is_put() {
    // ODE's dBodySetPosition wakes nothing: a ball at rest moved into the air hangs there, frozen, while
    // set_body_pose (which also enables it, like dBodyEnable) lets it fall.
    let (mut world, ball, geom) = sleeping_ball();
    let up = physics::Iso3::translation(1.0, 0.0, 0.5);
    world.place_body(ball, up);
    world.stop_body(ball);
    assert_eq!(
        world.geom_pose(geom).translation,
        up.translation,
        "its geom follows"
    );
    for _ in 0..20 {
        world.step(0.02).unwrap();
    }
    assert!(!world.body_enabled(ball), "placing woke the ball");
    assert_eq!(
        world.body_pose(ball).translation.z,
        0.5,
        "the sleeping ball moved"
    );
    world.set_body_pose(ball, up);
    world.step(0.02).unwrap();
    assert!(world.body_enabled(ball));
    assert!(
        world.body_pose(ball).translation.z < 0.5,
        "a woken ball falls"
    );
}

#[test]
fn a_ball_dropped_onto_a_resting_ball_stays_on_it() {
    // Apart, each ball is its own island (touching only the static ground); once they touch, one
    // island holds both, and the contact between them carries the upper ball's weight.
    let mut world = World::new(awake_params());
    let ground = add_ground(&mut world);
    let (lower, lower_geom) = add_ball(&mut world, Vec3::new(0.0, 0.0, BALL_RADIUS));
    let (upper, upper_geom) = add_ball(&mut world, Vec3::new(0.0, 0.0, 3.0 * BALL_RADIUS + 0.02));
    let between = |world: &World| {
        world.contacts().iter().any(|c| {
            let pair = [c.geom_a, c.geom_b];
            pair.contains(&lower_geom) && pair.contains(&upper_geom)
        })
    };
    let mut touched = false;
    for _ in 0..100 {
        world.step(0.02).unwrap();
        touched |= between(&world);
    }
    assert!(touched, "the balls must touch");
    assert!(between(&world), "the upper ball must end on the lower one");
    let gap = world.body_pose(upper).translation.z - world.body_pose(lower).translation.z;
    assert!(
        (gap - 2.0 * BALL_RADIUS).abs() < 2e-3,
        "centre distance {gap} (two radii {})",
        2.0 * BALL_RADIUS
    );
    assert!(world.body_linvel(upper).norm() < 1e-2);
    assert!(world.geom_contacts(ground).count() > 0);
}
