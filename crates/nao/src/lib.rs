//! The NAO robot of rcssserver3d 0.7.3: its five hetero types as data, and a builder that places them in a
//! `physics::World`.
//!
//! The types (0..4) are model files of our own (`models/nao_type<N>.toml`), embedded at build time and parsed
//! once into an immutable [`RobotModel`] (model apart from state, DESIGN rule 2). [`Robot::build`] turns a
//! model into bodies, colliders and hinges; the [`Robot`] view reads the sensors (HJ, ACC, GYR, FRP) and takes
//! the hinge commands with the original's rules. (The replay of the original's recordings lives in the dev-only
//! `fidelity` crate; the ground and the ball are the `soccer` crate's.)
//!
//! ```
//! use nao::{BEAM_HEIGHT, Robot, robot_model, upright};
//! use physics::{CollisionGroup, GeomDesc, Iso3, SurfaceParams, Vec3, World, WorldParams};
//!
//! let mut world = World::new(WorldParams::default());
//! // A ground to stand on: the plane z = 0 with the field's surface.
//! let mut ground = GeomDesc::static_geom(physics::Shape::Plane { normal: Vec3::z(), d: 0.0 });
//! ground.surface = SurfaceParams::rcss_ground();
//! world.add_geom(ground);
//! let model = robot_model(4).unwrap();
//! let pose = Iso3::from_parts(Vec3::new(-3.0, 0.0, BEAM_HEIGHT).into(), upright(-std::f64::consts::FRAC_PI_2));
//! let mut robot = Robot::build(&mut world, model, pose, CollisionGroup(1));
//! let gravity = world.params().gravity;
//! for _ in 0..50 {
//!     robot.update_accelerometer(&world, 0.02, gravity); // before the effectors, as the original
//!     robot.command_effector(&mut world, "he1", 0.5); // turn the head at 0.5 rad/s
//!     world.step(0.02).unwrap();
//!     robot.update_force_sensors(&world, &[]);
//! }
//! let hj1 = model.joint_by_perceptor("hj1").unwrap();
//! assert!((robot.joint_angle_deg(&world, hj1) - 50.0 * 0.573).abs() < 1.0);
//! assert!(robot.frp(0).is_some(), "the right foot stands on the ground");
//! ```

pub mod model;
pub mod robot;
pub mod single;

pub use model::{
    BodyModel, Collider, DragParams, FrpModel, HingeParams, JointModel, ModelError, PerceptorKind,
    PerceptorModel, ROBOT_TYPE_COUNT, RobotModel, Shape, SurfaceModel, robot_model,
};
pub use robot::{BEAM_HEIGHT, FrpValue, Robot, upright};
