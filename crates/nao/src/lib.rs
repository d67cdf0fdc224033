//! The NAO robot of rcssserver3d 0.7.3: its five hetero types as data, and a builder that places them in a
//! `physics::World`.
//!
//! The types (0..4) are model files of our own (`models/nao_type<N>.toml`), embedded at build time and parsed
//! once into an immutable [`RobotModel`] (model apart from state, DESIGN rule 2). [`Robot::build`] turns a
//! model into bodies, colliders and hinges; the [`Robot`] view reads the sensors (HJ, ACC, GYR, FRP) and takes
//! the hinge commands with the original's rules. [`replay`] re-runs recorded sessions of the original server.

pub mod model;
pub mod replay;
pub mod robot;

pub use model::{
    BodyModel, Collider, DragParams, FrpModel, HingeParams, JointModel, ModelError,
    ROBOT_TYPE_COUNT, RobotModel, Shape, SurfaceModel, robot_model,
};
pub use robot::{BEAM_HEIGHT, FrpValue, Robot, upright};
