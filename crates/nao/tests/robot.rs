//! The builder and the Robot view: what a built robot looks like in the world and how its effectors and
//! sensors behave. No recordings needed.

use nao::{BEAM_HEIGHT, Robot, robot_model, upright};
use physics::{CollisionGroup, GeomDesc, Iso3, Point3, SurfaceParams, Vec3, World, WorldParams};

/// The plane z = 0 with the field's surface (the soccer crate's ground; nao cannot depend on it).
fn add_ground(world: &mut World) {
    let mut ground = GeomDesc::static_geom(physics::Shape::Plane {
        normal: Vec3::z(),
        d: 0.0,
    });
    ground.surface = SurfaceParams::rcss_ground();
    world.add_geom(ground);
}

fn world_with_robot(robot_type: u8, yaw: f64, height: f64) -> (World, Robot) {
    let mut world = World::new(WorldParams::default());
    add_ground(&mut world);
    let pose = Iso3::from_parts(Vec3::new(1.0, -2.0, height).into(), upright(yaw));
    let robot = Robot::build(
        &mut world,
        robot_model(robot_type).unwrap(),
        pose,
        CollisionGroup(7),
    );
    (world, robot)
}

#[test]
fn built_robots_have_the_model_mass_and_joint_layout() {
    for t in 0..5u8 {
        let yaw = 0.3 * f64::from(t) - 0.5;
        let (world, robot) = world_with_robot(t, yaw, 1.0);
        let model = robot.model();
        let mass: f64 = robot.bodies().iter().map(|&b| world.body_mass(b)).sum();
        assert!((mass - 4.6071).abs() < 1e-6, "type {t}: {mass}");
        assert_eq!(world.joint_count(), model.joints().len());
        let torso = robot.torso_pose(&world);
        for (i, j) in model.joints().iter().enumerate() {
            let desc = world.hinge_desc(robot.joints()[i]).unwrap();
            let anchor = torso.inverse_transform_point(&desc.anchor);
            let expected = Point3::new(j.anchor[0], j.anchor[1], j.anchor[2]);
            assert!(
                (anchor - expected).norm() < 1e-12,
                "type {t} {}",
                j.perceptor
            );
            let axis = torso.rotation.inverse() * world.hinge_axis(robot.joints()[i]);
            let [ax, ay, az] = j.unit_axis();
            assert!(
                (axis - Vec3::new(ax, ay, az)).norm() < 1e-9,
                "type {t} {}",
                j.perceptor
            );
            assert_eq!(desc.body_a, robot.bodies()[j.child]);
            assert_eq!(desc.body_b, Some(robot.bodies()[j.parent]));
            assert_eq!((desc.lo_stop, desc.hi_stop), (j.min_rad(), j.max_rad()));
            assert_eq!(
                (desc.max_force, desc.cfm, desc.stop_erp, desc.stop_cfm),
                (10.0, 1e-8, 0.8, 1e-8)
            );
            assert_eq!(desc.fudge_factor, 1e-5);
            assert_eq!(robot.joint_angle_deg(&world, i), 0.0);
        }
        for (b, part) in robot.bodies().iter().zip(model.bodies()) {
            let local =
                torso.inverse_transform_point(&world.body_pose(*b).translation.vector.into());
            let p = part.position;
            assert!(
                (local - Point3::new(p[0], p[1], p[2])).norm() < 1e-12,
                "type {t} {}",
                part.name
            );
        }
    }
}

#[test]
fn commands_are_clamped_and_ignored_at_the_stops() {
    let (mut world, mut robot) = world_with_robot(0, 0.0, 1.0);
    let model = robot.model();
    let he1 = model.joint_by_effector("he1").unwrap();
    assert!(robot.command_effector(&mut world, "he1", 100.0));
    assert_eq!(robot.motor_velocity(he1), model.joints()[he1].max_speed);
    assert!(robot.command_effector(&mut world, "he1", f64::NAN));
    assert_eq!(robot.motor_velocity(he1), 0.0);
    assert!(!robot.command_effector(&mut world, "nosuch", 1.0));
    // rle4 (knee) has its high stop at 1 degree: drive it there, then a new command is ignored.
    let knee = model.joint_by_effector("rle4").unwrap();
    assert!(robot.command_joint_velocity(&mut world, knee, 1.0));
    // The stop bounces (ODE bounce 1, as in the original), so catch the knee while it is at the stop.
    let at_stop = (0..50).any(|_| {
        world.step(0.02).unwrap();
        robot.joint_angle_deg(&world, knee) >= 1.0
    });
    assert!(at_stop, "the knee never reached its stop");
    assert!(!robot.command_joint_velocity(&mut world, knee, -1.0));
    assert_eq!(robot.motor_velocity(knee), 1.0);
    assert_eq!(world.hinge_velocity(robot.joints()[knee]), 1.0);
}

#[test]
fn a_positive_command_raises_the_reported_angle() {
    let (mut world, mut robot) = world_with_robot(4, 1.0, 1.0);
    let neck = robot.model().joint_by_effector("he1").unwrap();
    robot.command_joint_velocity(&mut world, neck, 0.5);
    world.step(0.02).unwrap();
    // 0.5 rad/s for one unloaded step: 0.573 degrees, as the original reports.
    assert!((robot.joint_angle_deg(&world, neck) - 0.573).abs() < 0.01);
}

#[test]
fn standing_robot_senses_gravity_and_its_weight() {
    let (mut world, mut robot) = world_with_robot(0, 0.7, BEAM_HEIGHT);
    let gravity = world.params().gravity;
    robot.update_force_sensors(&world, &[]);
    assert_eq!(robot.frp(0), None, "no FRP before any contact");
    for _ in 0..100 {
        robot.update_accelerometer(&world, 0.02, gravity);
        world.step(0.02).unwrap();
        robot.update_force_sensors(&world, &[]);
    }
    assert!(
        (robot.accelerometer() - Vec3::new(0.0, 0.0, 9.81)).norm() < 0.05,
        "{}",
        robot.accelerometer()
    );
    assert!(robot.gyro_deg(&world).norm() < 0.05);
    let total: f64 = (0..2).map(|i| robot.frp(i).unwrap().force.z).sum();
    assert!((total - 4.6071 * 9.81).abs() < 0.5, "{total}");
    // The force centre lies on the sole, in the foot frame.
    let centre = robot.frp(0).unwrap().centre;
    assert!(
        (centre.z + 0.01).abs() < 0.002 && centre.y.abs() < 0.08,
        "{centre}"
    );
}

#[test]
fn move_upright_keeps_joint_angles_and_zeroes_velocities() {
    let (mut world, mut robot) = world_with_robot(1, 0.0, 1.0);
    let elbow = robot.model().joint_by_effector("lae3").unwrap();
    robot.command_joint_velocity(&mut world, elbow, 2.0);
    for _ in 0..10 {
        world.step(0.02).unwrap();
    }
    let before = robot.joint_angle_deg(&world, elbow);
    robot.move_upright(&mut world, Vec3::new(-3.0, 1.0, BEAM_HEIGHT), 2.0);
    let torso = robot.torso_pose(&world);
    assert!((torso.translation.vector - Vec3::new(-3.0, 1.0, BEAM_HEIGHT)).norm() < 1e-12);
    assert!((torso.rotation.angle_to(&upright(2.0))).abs() < 1e-12);
    assert!((robot.joint_angle_deg(&world, elbow) - before).abs() < 1e-9);
    for &b in robot.bodies() {
        assert_eq!(world.body_linvel(b), Vec3::zeros());
        assert_eq!(world.body_angvel(b), Vec3::zeros());
    }
}

/// Steps a robot under a fixed schedule of commands and returns all joint angles of every cycle.
fn scripted_run(world: &mut World, robot: &mut Robot, cycles: usize) -> Vec<f64> {
    let gravity = world.params().gravity;
    let mut angles = Vec::new();
    for step in 0..cycles {
        robot.update_accelerometer(world, 0.02, gravity);
        for j in 0..robot.joints().len() {
            let v = 1.5 * (0.3 * step as f64 + j as f64).sin();
            robot.command_joint_velocity(world, j, v);
        }
        world.step(0.02).unwrap();
        robot.update_force_sensors(world, &[]);
        angles.extend(robot.joint_angles_deg(world));
        angles.extend(robot.accelerometer().iter());
    }
    angles
}

#[test]
fn replays_are_bit_identical_and_clones_continue_identically() {
    let (mut world_a, mut robot_a) = world_with_robot(4, 0.2, BEAM_HEIGHT);
    let (mut world_b, mut robot_b) = world_with_robot(4, 0.2, BEAM_HEIGHT);
    let a = scripted_run(&mut world_a, &mut robot_a, 60);
    let b = scripted_run(&mut world_b, &mut robot_b, 60);
    assert_eq!(a, b);
    let (mut world_c, mut robot_c) = (world_a.clone(), robot_a.clone());
    assert_eq!(
        scripted_run(&mut world_a, &mut robot_a, 20),
        scripted_run(&mut world_c, &mut robot_c, 20)
    );
}

#[test]
fn force_sensors_do_not_feel_the_geoms_they_are_told_not_to() {
    let (mut world, mut robot) = world_with_robot(0, 0.0, BEAM_HEIGHT);
    // Few enough steps that the robot is still awake (a sleeping body is not collided with static geoms).
    for _ in 0..5 {
        world.step(0.02).unwrap();
    }
    // A fixed sphere (a ball held in place) pressing 3 mm into the top of the right foot, away from its centre.
    let model = robot.model();
    let foot = robot.bodies()[model.body_index("rfoot").unwrap()];
    let top = world.body_pose(foot) * Point3::new(0.03, 0.04, 0.0);
    let radius = 0.042;
    let mut sphere = GeomDesc::static_geom(physics::Shape::Sphere { radius });
    sphere.offset = Iso3::translation(top.x, top.y, top.z + 0.01 + radius - 0.003);
    let ball = world.add_geom(sphere);
    world.step(0.02).unwrap();

    let foot_geom = robot.geoms()[model.body_index("rfoot").unwrap()].unwrap();
    let from_ball: Vec3 = world
        .geom_contacts(foot_geom)
        .filter(|c| c.other == ball)
        .map(|c| c.force)
        .sum();
    let from_rest: Vec3 = world
        .geom_contacts(foot_geom)
        .filter(|c| c.other != ball)
        .map(|c| c.force)
        .sum();
    assert!(
        from_ball.norm() > 1.0,
        "the sphere pushes the foot: {from_ball}"
    );

    let mut blind = robot.clone();
    robot.update_force_sensors(&world, &[]);
    blind.update_force_sensors(&world, &[ball]);
    let to_foot = world.body_pose(foot).rotation.inverse();
    let felt = robot.frp(0).unwrap().force;
    let unfelt = blind.frp(0).unwrap().force;
    assert!(
        (felt - to_foot * (from_ball + from_rest)).norm() < 1e-9,
        "{felt}"
    );
    assert!((unfelt - to_foot * from_rest).norm() < 1e-9, "{unfelt}");
}

/// `keep_torso_drag` before a placement: the torso's drag of its velocity before the move acts in the next
/// step (the original's scene order runs the torso's DragController before the effectors), so the robot's
/// momentum after that step differs from a plain placement by exactly the drag impulse, on the torso only.
#[test]
fn the_torso_keeps_its_drag_over_a_placement() {
    use nao::{Robot, robot_model};
    use physics::{CollisionGroup, Iso3, Vec3, World, WorldParams};
    let run = |keep: bool| {
        let mut world = World::new(WorldParams::default());
        let model = robot_model(0).unwrap();
        let robot = Robot::build(
            &mut world,
            model,
            Iso3::translation(0.0, 0.0, 5.0),
            CollisionGroup(1),
        );
        for &b in robot.bodies() {
            world.set_body_velocity(b, Vec3::new(0.0, 0.0, -1.0), Vec3::zeros());
        }
        if keep {
            robot.keep_torso_drag(&mut world);
        }
        robot.move_upright(&mut world, Vec3::new(0.0, 0.0, 5.0), 0.0);
        world.step(0.02).unwrap();
        let momentum: Vec3 = robot
            .bodies()
            .iter()
            .map(|&b| world.body_linvel(b) * world.body_mass(b))
            .sum();
        momentum
    };
    let drag = robot_model(0).unwrap().drag().linear;
    let extra = run(true) - run(false);
    assert!((extra.z - drag * 1.0 * 0.02).abs() < 1e-12, "{extra}");
    assert!(extra.x.abs() < 1e-15 && extra.y.abs() < 1e-15, "{extra}");
}
