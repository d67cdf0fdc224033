//! Typed calls for a trainer that owns the simulation in-process (the kick student's fast reset):
//! snapshot and restore of the whole moving state, reseeding, and the trainer commands a kick
//! episode needs without a monitor connection (a held monitor costs a full scene message every
//! other step).
//!
//! A snapshot is a clone of [`SimState`] (physics world, game, agents, their outgoing messages and
//! the random stream); the model ([`crate::SimModel`]) is not copied. Restoring it and stepping
//! gives, bit for bit, the run that followed the moment it was taken.

use physics::Vec3;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

use crate::ids::AgentId;
use crate::simulation::{SimState, Simulation};
use crate::trainer;
use protocol::PlayMode;

impl Simulation {
    /// A copy of everything that moves (the model is shared, not copied).
    pub fn snapshot(&self) -> SimState {
        self.state().clone()
    }

    /// Puts the simulation back to `snapshot` (taken from this simulation or one built from the
    /// same model).
    pub fn restore(&mut self, snapshot: &SimState) {
        // Field by field into this state's buffers (`SimState::clone_from`); the world keeps its
        // physics stepper (buffers only, no state), warm.
        self.state_mut().clone_from(snapshot);
    }

    /// Restarts the game's random stream (beam and vision noise) from `seed`, so that episodes
    /// restored from one snapshot do not repeat the same noise.
    pub fn reseed(&mut self, seed: u64) {
        self.state_mut().rng = ChaCha8Rng::seed_from_u64(seed);
    }

    /// The trainer's `(ball (pos X Y Z) (vel VX VY VZ))` as a call: puts the ball at `position`
    /// with `velocity` and no spin, and wakes it.
    pub fn place_ball(&mut self, position: Vec3, velocity: Vec3) {
        let state = self.state_mut();
        trainer::place_ball(&mut state.world, &state.ball, position, velocity);
    }

    /// The trainer's `(playMode MODE)` as a call.
    pub fn set_play_mode(&mut self, mode: PlayMode) {
        self.state_mut().game.set_play_mode(mode);
    }

    /// The ball's linear and angular velocity.
    pub fn ball_velocity(&self) -> (Vec3, Vec3) {
        let state = self.state();
        (
            state.world.body_linvel(state.ball.body),
            state.world.body_angvel(state.ball.body),
        )
    }

    /// The joint effectors `(NAME V)` of one agent's message as a call, without writing or
    /// parsing text: `(joint index in the robot model, rad/s)` pairs, realised as the message
    /// would be (clamped to the joint's speed, ignored at a stop). `false` if the agent has no
    /// robot.
    pub fn set_joint_velocities(&mut self, agent: AgentId, velocities: &[(usize, f64)]) -> bool {
        let state = self.state_mut();
        let Some(body) = state
            .agents
            .iter_mut()
            .find(|a| a.id == agent)
            .and_then(|a| a.body.as_mut())
        else {
            return false;
        };
        for &(index, velocity) in velocities {
            body.robot
                .command_joint_velocity(&mut state.world, index, velocity);
        }
        true
    }
}
