//! The door between the kick environment and a simulation: in-process (a `soccer::Simulation`
//! owned by the environment's thread) or TCP (the agent port plus the monitor port's trainer
//! commands). The environment sees only what an agent's messages say ([`KickPercept`]: parsed from
//! the text over TCP, the same values typed in-process), and the kick's result.

use super::percept::{KickPercept, LEG_JOINTS};

/// A transport that failed (a server that went away, a robot that could not be set up).
#[derive(Debug, thiserror::Error)]
pub enum TransportError {
    /// The server connection failed.
    #[error(transparent)]
    Client(#[from] crate::error::ClientError),
    /// The server did not do what the episode needs.
    #[error("{0}")]
    Setup(String),
}

/// One robot's episodes in one simulation.
pub trait KickTransport: Send {
    /// Starts an episode: the robot stands at rest in its standing posture, the ball lies at
    /// `ball` (m, the robot's frame: x forward, y left, on the ground); the game's random stream
    /// restarts from `seed` where the door can do that. Puts what the first message the agent
    /// gets says into `percept`.
    fn begin(
        &mut self,
        ball: [f64; 2],
        seed: u64,
        percept: &mut KickPercept,
    ) -> Result<(), TransportError>;

    /// Sends this cycle's leg joint speeds (rad/s, left leg first), lets one cycle pass and puts
    /// what the next message says into `percept`.
    fn cycle(
        &mut self,
        legs: &[f32; LEG_JOINTS],
        percept: &mut KickPercept,
    ) -> Result<(), TransportError>;

    /// Where the ball comes to rest, relative to where [`KickTransport::begin`] placed it, in the
    /// robot's frame at that moment (m).
    fn ball_rest(&mut self) -> Result<[f64; 2], TransportError>;

    /// A second door to an identical simulation (the next [`KickTransport::begin`] of either starts
    /// the same episode), so that an episode's end can run on one while the next episode runs on the
    /// other; `None` where that cannot be (a server's robot).
    fn spare(&self) -> Option<Box<dyn KickTransport>> {
        None
    }
}
