//! Determinism, non-finite detection and collision filtering.

mod common;

use common::nao_like::{self, STANDING_TORSO_Z};
use common::*;
use physics::{
    BodyDesc, CollisionGroup, GeomDesc, MassProps, PhysicsError, Shape, Vec3, World, WorldParams,
    na,
};

fn scene() -> (World, nao_like::NaoLike, physics::BodyId) {
    let mut world = World::new(WorldParams::default());
    add_ground(&mut world);
    let robot = nao_like::build(&mut world, Vec3::new(0.0, 0.0, STANDING_TORSO_Z + 0.003), 1);
    let (ball, _) = add_ball(&mut world, Vec3::new(0.05, 0.25, 0.3));
    (world, robot, ball)
}

fn drive(world: &mut World, robot: &nao_like::NaoLike, steps: usize, t0: usize) {
    for s in t0..t0 + steps {
        for (k, &j) in robot.joints.iter().enumerate() {
            let v = ((s as f64) * 0.07 * (1.0 + k as f64 * 0.13)).sin() * 1.5;
            world.set_hinge_velocity(j, v);
        }
        world.step(0.02).unwrap();
    }
}

fn fingerprint(world: &World) -> Vec<u64> {
    (0..world.body_count())
        .flat_map(|i| {
            let b = physics::BodyId::from_index(i);
            let p = world.body_pose(b);
            let v = world.body_linvel(b);
            let mut out: Vec<u64> = p.translation.vector.iter().map(|x| x.to_bits()).collect();
            out.extend(p.rotation.coords.iter().map(|x| x.to_bits()));
            out.extend(v.iter().map(|x| x.to_bits()));
            out
        })
        .collect()
}

#[test]
fn identical_runs_and_clones_are_bit_identical() {
    let (mut a, ra, _) = scene();
    let (mut b, rb, _) = scene();
    drive(&mut a, &ra, 60, 0);
    drive(&mut b, &rb, 60, 0);
    assert_eq!(fingerprint(&a), fingerprint(&b));
    let mut c = a.clone();
    drive(&mut a, &ra, 40, 60);
    drive(&mut c, &ra, 40, 60);
    assert_eq!(fingerprint(&a), fingerprint(&c));
    // The scene did something: the ball fell and the robot moved.
    assert!(a.contacts().len() > 2);
}

#[test]
fn non_finite_velocity_is_reported_and_the_world_refuses_to_step() {
    let (mut world, robot, ball) = scene();
    world.step(0.02).unwrap();
    world.set_body_velocity(ball, Vec3::new(f64::NAN, 0.0, 0.0), Vec3::zeros());
    assert!(matches!(world.step(0.02), Err(PhysicsError::NonFinite(_))));
    assert!(world.is_poisoned());
    assert_eq!(world.step(0.02), Err(PhysicsError::Poisoned));
    // An infinite force and an infinite motor command are caught the same way.
    let (mut world, robot2, _) = scene();
    world.add_force(robot2.bodies[0], Vec3::new(0.0, f64::INFINITY, 0.0));
    assert!(matches!(world.step(0.02), Err(PhysicsError::NonFinite(_))));
    let (mut world, _, _) = scene();
    world.set_hinge_velocity(robot.joints[3], f64::NAN);
    assert!(matches!(world.step(0.02), Err(PhysicsError::NonFinite(_))));
    let (mut world, _, _) = scene();
    assert!(matches!(
        world.step(f64::NAN),
        Err(PhysicsError::InvalidStep(_))
    ));
    assert!(matches!(
        world.step(-0.02),
        Err(PhysicsError::InvalidStep(_))
    ));
    assert!(
        world.step(0.02).is_ok(),
        "a rejected step size does not poison the world"
    );
}

/// The step checks only the bodies changed since the last step (the others came out of a checked
/// step): a bad value is still caught before the step however late and however it is set.
#[test]
fn bad_values_set_between_steps_are_caught_before_the_step() {
    let before = |r: Result<(), PhysicsError>| matches!(r, Err(PhysicsError::NonFinite(m)) if m.contains("before the step"));
    // An infinite force on a robot body after some clean steps.
    let (mut world, robot, _) = scene();
    drive(&mut world, &robot, 5, 0);
    world.add_force(robot.bodies[3], Vec3::new(f64::INFINITY, 0.0, 0.0));
    assert!(before(world.step(0.02)));
    // A NaN velocity given to a body that is then put to sleep: a sleeping body's velocity does
    // not count (the step passes), but waking it has it checked before it moves.
    let (mut world, robot, ball) = scene();
    drive(&mut world, &robot, 5, 0);
    world.set_body_velocity(ball, Vec3::new(f64::NAN, 0.0, 0.0), Vec3::zeros());
    world.disable_body(ball);
    world.step(0.02).unwrap();
    world.enable_body(ball);
    assert!(before(world.step(0.02)));
    // A NaN pose after clean steps.
    let (mut world, robot, ball) = scene();
    drive(&mut world, &robot, 5, 0);
    let mut pose = world.body_pose(ball);
    pose.translation.vector.z = f64::NAN;
    world.set_body_pose(ball, pose);
    assert!(before(world.step(0.02)));
}

#[test]
fn invalid_mass_is_an_error_not_a_panic() {
    let mut world = World::new(WorldParams::default());
    world.add_body(BodyDesc::new(
        na::Isometry3::identity(),
        MassProps::sphere(0.0, 0.1),
    ));
    assert!(matches!(
        world.step(0.02),
        Err(PhysicsError::InvalidBody(_))
    ));
}

fn two_spheres(group_a: u32, group_b: u32, joined: bool) -> usize {
    let mut world = World::new(awake_params());
    let a = world.add_body(BodyDesc::new(
        na::Isometry3::translation(0.0, 0.0, 1.0),
        MassProps::sphere(1.0, 0.1),
    ));
    let b = world.add_body(BodyDesc::new(
        na::Isometry3::translation(0.15, 0.0, 1.0),
        MassProps::sphere(1.0, 0.1),
    ));
    for (body, group) in [(a, group_a), (b, group_b)] {
        let mut g = GeomDesc::attached(body, Shape::Sphere { radius: 0.1 });
        g.group = CollisionGroup(group);
        world.add_geom(g);
    }
    if joined {
        world.add_hinge(physics::HingeDesc::new(
            b,
            Some(a),
            na::Point3::new(0.075, 0.0, 1.0),
            Vec3::y(),
        ));
    }
    world.step(0.02).unwrap();
    world.contacts().len()
}

#[test]
fn collision_filtering_by_group_and_by_joint() {
    assert_eq!(two_spheres(0, 0, false), 1, "overlapping spheres touch");
    assert_eq!(two_spheres(1, 2, false), 1, "different groups touch");
    assert_eq!(two_spheres(3, 3, false), 0, "same group never collides");
    assert_eq!(two_spheres(0, 0, true), 0, "jointed bodies never collide");
}

#[test]
fn a_box_stack_rests_with_the_weight_passed_down() {
    let mut world = World::new(awake_params());
    add_ground(&mut world);
    let half = Vec3::new(0.1, 0.1, 0.05);
    let mut geoms = Vec::new();
    for k in 0..2 {
        let z = 0.05 + 0.1 * k as f64 + 0.001;
        let body = world.add_body(BodyDesc::new(
            na::Isometry3::translation(0.0, 0.0, z),
            MassProps::cuboid(1.0, half),
        ));
        let mut g = GeomDesc::attached(body, Shape::Box { half_extents: half });
        g.surface = physics::SurfaceParams::rcss_robot();
        geoms.push(world.add_geom(g));
    }
    for _ in 0..100 {
        world.step(0.02).unwrap();
    }
    let on_bottom_from_ground: f64 = world
        .contacts()
        .iter()
        .filter(|c| c.geom_b == geoms[0] || c.geom_a == geoms[0])
        .filter(|c| c.geom_a.index() == 0 || c.geom_b.index() == 0)
        .map(|c| c.force_on_a.z.abs())
        .sum();
    let on_top: f64 = world.geom_contacts(geoms[1]).map(|c| c.force.z).sum();
    assert!(
        (on_top - 9.81).abs() < 1e-3,
        "top box carries its weight: {on_top}"
    );
    assert!(
        (on_bottom_from_ground - 2.0 * 9.81).abs() < 1e-3,
        "ground carries both"
    );
    let top_contacts = world.geom_contacts(geoms[1]).count();
    assert_eq!(top_contacts, 4, "face-face manifold of four points");
}

#[test]
fn sphere_on_a_static_box_and_capsule_on_the_plane() {
    let mut world = World::new(awake_params());
    add_ground(&mut world);
    let mut goal = GeomDesc::static_geom(Shape::Box {
        half_extents: Vec3::new(0.5, 0.5, 0.4),
    });
    goal.offset = na::Isometry3::translation(2.0, 0.0, 0.4);
    world.add_geom(goal);
    let (ball, _) = add_ball(&mut world, Vec3::new(2.0, 0.0, 0.9));
    let capsule = world.add_body(BodyDesc::new(
        na::Isometry3::from_parts(
            na::Translation3::new(-1.0, 0.0, 0.05),
            na::UnitQuaternion::from_axis_angle(&Vec3::x_axis(), std::f64::consts::FRAC_PI_2),
        ),
        MassProps::capsule(0.05, 0.015, 0.04),
    ));
    let cg = world.add_geom(GeomDesc::attached(
        capsule,
        Shape::Capsule {
            radius: 0.015,
            half_length: 0.04,
        },
    ));
    for _ in 0..100 {
        world.step(0.02).unwrap();
    }
    // The ball rests on the box top (z = 0.8 + r, minus its soft sink).
    let z = world.body_pose(ball).translation.z;
    assert!(
        (z - (0.8 + BALL_RADIUS)).abs() < 0.003,
        "ball on the box at {z}"
    );
    // A lying capsule touches with both end caps.
    assert_eq!(world.geom_contacts(cg).count(), 2);
    let zc = world.body_pose(capsule).translation.z;
    assert!((zc - 0.015).abs() < 0.002, "capsule rests at {zc}");
}

#[test]
fn disabled_geoms_and_sleeping_bodies_take_a_robot_out_of_the_game() {
    let (mut world, robot, ball) = scene();
    for _ in 0..5 {
        world.step(0.02).unwrap();
    }
    // Park the robot: no collisions, not stepped.
    for g in 0..world.geom_count() {
        let g = physics::GeomId::from_index(g);
        if world
            .geom_body(g)
            .is_some_and(|b| robot.bodies.contains(&b))
        {
            world.set_geom_enabled(g, false);
        }
    }
    for &b in &robot.bodies {
        world.disable_body(b);
    }
    let torso = world.body_pose(robot.bodies[0]);
    // Drop the ball onto the parked robot's head: it must fall through to the ground.
    world.set_body_pose(ball, na::Isometry3::translation(0.0, 0.0, 0.7));
    world.set_body_velocity(ball, Vec3::zeros(), Vec3::zeros());
    for _ in 0..100 {
        world.step(0.02).unwrap();
    }
    assert_eq!(
        world.body_pose(robot.bodies[0]),
        torso,
        "a parked robot does not move"
    );
    assert!(
        world
            .contacts()
            .iter()
            .all(|c| world.geom_enabled(c.geom_a) && world.geom_enabled(c.geom_b))
    );
    let z = world.body_pose(ball).translation.z;
    assert!(
        z < 0.05,
        "the ball reached the ground: z {z}, awake {}",
        world.body_enabled(ball)
    );
}
