//! Replaying conformance transcripts of the original server in our physics, and measuring the difference.
//!
//! [`Transcript`] reads a recorded session, [`Replay`] re-runs its robot with the original's timing and
//! [`compare`] measures joint, ACC, GYR and FRP errors. The server can reuse the timing rules and the field
//! helpers.

pub mod field;
pub mod harness;
pub mod metrics;
pub mod scenarios;
pub mod sexpr;
pub mod transcript;

pub use field::{Ball, add_ground};
pub use harness::{
    BallPlacement, BeamPose, COMMAND_LATENCY, CYCLE, Replay, ReplayError, ReplayOptions, SimPercept,
};
pub use metrics::{Fidelity, compare, max_joint_error};
pub use transcript::{Command, FrpReading, Percept, Transcript, TranscriptError};
