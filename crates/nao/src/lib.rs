//! The NAO robot of rcssserver3d 0.7.3 as data.
//!
//! The five hetero robot types (0..4) are model files of our own (`models/nao_type<N>.toml`), embedded at build
//! time and parsed once into an immutable [`RobotModel`] (model apart from state, DESIGN rule 2).

pub mod model;

pub use model::{
    BodyModel, Collider, DragParams, FrpModel, HingeParams, JointModel, ModelError,
    ROBOT_TYPE_COUNT, RobotModel, Shape, SurfaceModel, robot_model,
};
