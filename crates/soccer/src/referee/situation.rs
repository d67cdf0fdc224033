//! What the referee is shown after each step, and what it orders in return. The referee never
//! touches the physics world: the simulation builds a [`Situation`] from it and carries out the
//! [`Order`]s, so every rule can be tested with hand-built situations.

use physics::Vec3;

use crate::ids::AgentId;
use protocol::Side;

/// One player on the field (an agent with a robot and a team).
#[derive(Clone, Debug, PartialEq)]
pub struct PlayerSnapshot {
    /// Its agent.
    pub agent: AgentId,
    /// Its team.
    pub side: Side,
    /// Its uniform number (1 is the goalie).
    pub unum: u32,
    /// Torso position (m).
    pub torso: Vec3,
    /// Torso velocity (m/s).
    pub velocity: Vec3,
}

impl PlayerSnapshot {
    /// A player at rest with its torso at (x, y, z), uniform number `unum` (hand-built
    /// situations in tests).
    #[cfg(test)]
    pub(crate) fn at_rest(id: u32, side: Side, unum: u32, x: f64, y: f64, z: f64) -> Self {
        PlayerSnapshot {
            agent: AgentId(id),
            side,
            unum,
            torso: Vec3::new(x, y, z),
            velocity: Vec3::zeros(),
        }
    }

    /// A standing player (torso at 0.35 m) whose uniform number is its agent number.
    #[cfg(test)]
    pub(crate) fn standing(id: u32, side: Side, x: f64, y: f64) -> Self {
        Self::at_rest(id, side, id, x, y, 0.35)
    }
}

/// The state of play after a step.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Situation {
    /// Ball centre (m).
    pub ball: Vec3,
    /// Ball velocity (m/s).
    pub ball_velocity: Vec3,
    /// The players, in connection order.
    pub players: Vec<PlayerSnapshot>,
    /// Players whose robot touched the ball in this step, in connection order.
    pub ball_touchers: Vec<AgentId>,
    /// Pairs of players whose robots touched each other in this step (each pair once).
    pub player_contacts: Vec<(AgentId, AgentId)>,
    /// Players who asked for a pass mode (`(pass)`) in this cycle.
    pub pass_requests: Vec<AgentId>,
    /// Players whose robot's parts interpenetrate, with the joints (model indices) those parts
    /// freeze as a penalty (only looked for while fouls are judged).
    pub self_collisions: Vec<(AgentId, Vec<usize>)>,
}

impl Situation {
    /// The snapshot of `agent`, if it is a player.
    pub fn player(&self, agent: AgentId) -> Option<&PlayerSnapshot> {
        self.players.iter().find(|p| p.agent == agent)
    }
}

/// What the referee asks the simulation to do.
#[derive(Clone, Debug, PartialEq)]
pub enum Order {
    /// Put the ball at rest at this point.
    PlaceBall(Vec3),
    /// Move a player's robot so that its torso is at this point, keeping its orientation and
    /// stopping it (clearing, holding a penalised player in the air).
    MovePlayer {
        /// The player.
        agent: AgentId,
        /// The torso's new position (m).
        torso: Vec3,
    },
    /// Stop a player's joints (commands count as 0) for `frozen_cycles`, then let the commands
    /// back in linearly over `thaw_cycles` (the self-collision penalty).
    FreezeJoints {
        /// The player.
        agent: AgentId,
        /// The joints, as indices into the robot model's joints.
        joints: Vec<usize>,
        /// Cycles fully frozen.
        frozen_cycles: u64,
        /// Cycles of thawing afterwards.
        thaw_cycles: u64,
    },
    /// Put a player's robot upright at this point, facing `yaw` (rad), at rest.
    Reposition {
        /// The player.
        agent: AgentId,
        /// The torso's new position (m).
        torso: Vec3,
        /// Heading in the world frame (rad).
        yaw: f64,
    },
}
