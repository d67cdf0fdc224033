//! Perceptors: the agent's message, one file per predicate, written in the original's order:
//! `time GS [hear] GYR ACC HJ(hj1) HJ(hj2) [See] HJ(arms) HJ(legs with FRP before the joint of the
//! foot or toe it sits on)`.

mod frp;
mod game_state;
mod hear;
mod inertial;
mod joints;
mod time;
pub mod vision;

pub use hear::{Heard, hear_direction};
pub use vision::{PlayerView, VisionNoise};

use physics::{Vec3, World};
use rand_chacha::ChaCha8Rng;
use sexp::Writer;

use crate::agent::AgentSlot;
use crate::config::SimConfig;
use crate::field::FieldMarks;
use crate::game::GameState;

/// Vision is sent in every third perceptor cycle, starting with the first.
pub const VISION_INTERVAL: u64 = 3;

/// What every agent's perceptors read this cycle.
pub struct WorldView<'a> {
    /// The physics world after the step.
    pub world: &'a World,
    /// Simulation time after the step (s).
    pub time: f64,
    /// The game.
    pub game: &'a GameState,
    /// The configuration.
    pub config: &'a SimConfig,
    /// Landmarks and lines.
    pub marks: &'a FieldMarks,
    /// Ball centre.
    pub ball: Vec3,
    /// The players others can see.
    pub players: &'a [PlayerView],
    /// This cycle's messages.
    pub heard: &'a [Heard],
}

/// Writes the message for `agent` into `out` (cleared first). Agents without a robot get nothing.
pub fn write_percept(
    view: &WorldView<'_>,
    agent: &mut AgentSlot,
    rng: &mut ChaCha8Rng,
    out: &mut Writer,
) {
    out.clear();
    if agent.body.is_none() {
        return;
    }
    time::write(out, view.time);
    game_state::write(out, view, agent);
    hear::write(out, view, agent);
    let Some(body) = agent.body.as_ref() else {
        return;
    };
    let robot = &body.robot;
    let model = robot.model();
    inertial::write(out, view.world, robot);
    let with_vision = agent.perceptor_cycle.is_multiple_of(VISION_INTERVAL);
    let head = model.body_index("head");
    for (index, joint) in model.joints().iter().enumerate() {
        for (frp_index, sensor) in model.frps().iter().enumerate() {
            if sensor.body == joint.child {
                frp::write(out, robot, frp_index);
            }
        }
        joints::write(out, view.world, robot, index);
        if with_vision && Some(joint.child) == head {
            vision::write(out, view, agent.id, agent.side, body, rng);
        }
    }
}
