//! `(hear TEAM T self MSG)` and `(hear TEAM T DIR MSG)`: messages said this cycle.

use physics::Vec3;

use super::{PerceptSink, WorldView};
use crate::agent::AgentSlot;
use crate::ids::AgentId;
use protocol::Side;

/// Listeners farther than this from the speaker's torso hear nothing (m).
pub const AUDIO_CUT_DISTANCE: f64 = 50.0;
/// A heard message costs this much of a listener's budget for its category.
const MESSAGE_COST: u32 = 2;

/// A message said this cycle.
#[derive(Clone, Debug, PartialEq)]
pub struct Heard {
    /// Who said it.
    pub speaker: AgentId,
    /// The speaker's side.
    pub side: Side,
    /// The speaker's team name.
    pub team: String,
    /// The speaker's torso position.
    pub position: Vec3,
    /// The text.
    pub text: String,
}

/// Direction (degrees) from `listener` to `speaker` in the listener team's field frame (the
/// original's DIR: not relative to the listener's body or head).
pub fn hear_direction(listener: Vec3, listener_side: Side, speaker: Vec3) -> f64 {
    let delta = (speaker - listener) * listener_side.sign();
    delta.y.atan2(delta.x).to_degrees()
}

/// Writes up to three hear predicates (self, one teammate, one opponent), first come first served,
/// and updates the listener's budgets.
pub fn write(out: &mut impl PerceptSink, view: &WorldView<'_>, agent: &mut AgentSlot) {
    let (Some(side), Some(body)) = (agent.side, agent.body.as_ref()) else {
        return;
    };
    let me = view.world.body_pose(body.robot.torso()).translation.vector;
    let mut delivered = [false, false];
    for message in view.heard {
        let team_label = view.config.label_messages.then_some(message.team.as_str());
        if message.speaker == agent.id {
            write_one(out, team_label, view.game.game_time, None, &message.text);
            continue;
        }
        let category = usize::from(message.side != side);
        if delivered[category]
            || agent.hear_capacity[category] < MESSAGE_COST
            || (message.position - me).norm() > AUDIO_CUT_DISTANCE
        {
            continue;
        }
        agent.hear_capacity[category] -= MESSAGE_COST;
        delivered[category] = true;
        let direction = hear_direction(me, side, message.position);
        write_one(
            out,
            team_label,
            view.game.game_time,
            Some(direction),
            &message.text,
        );
    }
    for capacity in agent.hear_capacity.iter_mut() {
        *capacity = (*capacity + 1).min(MESSAGE_COST);
    }
}

fn write_one(
    out: &mut impl PerceptSink,
    team: Option<&str>,
    time: f64,
    direction: Option<f64>,
    text: &str,
) {
    out.hear(team, time as f32, direction.map(|d| d as f32), text);
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn direction_is_in_the_team_frame() {
        let a = Vec3::new(-3.0, 0.0, 0.4);
        let b = Vec3::new(-2.0, 1.0, 0.4);
        assert!((hear_direction(a, Side::Left, b) - 45.0).abs() < 1e-9);
        assert!((hear_direction(a, Side::Right, b) - -135.0).abs() < 1e-9);
    }
}
