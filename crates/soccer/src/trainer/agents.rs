//! `(agent (unum N)(team T) ...)`, `(select ...)`, `(kill ...)`, `(repos ...)`.

use physics::{Iso3, Vec3};
use sexp::List;

use super::numbers;
use crate::SimConfig;
use crate::ids::AgentId;
use crate::play_mode::Side;
use crate::simulation::SimState;

/// The agent named by `(unum N)(team Left|Right)` in `list`, if both are given and it exists.
fn named_agent(state: &SimState, list: &List<'_, '_>) -> Option<AgentId> {
    let unum = list.value_of("unum")?.as_i32()?;
    let side = Side::from_trainer_name(list.value_of("team")?.as_str()?)??;
    state
        .agents
        .iter()
        .find(|a| a.side == Some(side) && a.unum as i32 == unum && a.body.is_some())
        .map(|a| a.id)
}

/// Moves an agent: `pos` translates every body, `move` puts it upright at a world yaw (degrees)
/// with velocities zeroed. `battery` and `temperature` have no effect on a NAO (the original even
/// routes temperature to the battery). Without unum and team only the selection is cleared.
pub fn agent(state: &mut SimState, list: &List<'_, '_>) {
    let Some(id) = named_agent(state, list) else {
        if list.child("unum").is_none() && list.child("team").is_none() {
            state.selected = None;
        } else {
            tracing::warn!("agent command names no connected agent");
        }
        return;
    };
    let pos = numbers::<3>(list.child("pos"));
    let mv = numbers::<4>(list.child("move"));
    let SimState { world, agents, .. } = state;
    let Some(body) = agents
        .iter()
        .find(|a| a.id == id)
        .and_then(|a| a.body.as_ref())
    else {
        return;
    };
    let robot = &body.robot;
    if let Some([x, y, z]) = pos {
        let torso = robot.torso_pose(world).translation.vector;
        let shift = Vec3::new(x, y, z) - torso;
        for &b in robot.bodies() {
            let pose = Iso3::translation(shift.x, shift.y, shift.z) * world.body_pose(b);
            world.set_body_pose(b, pose);
        }
    }
    if let Some([x, y, z, yaw]) = mv {
        robot.move_upright(world, Vec3::new(x, y, z), yaw.to_radians());
    }
}

/// Selects the named agent, clears the selection with `(unum -1)`, or selects the next agent.
pub fn select(state: &mut SimState, list: &List<'_, '_>) {
    if list.value_of("unum").and_then(|a| a.as_i32()) == Some(-1) {
        state.selected = None;
        return;
    }
    if let Some(id) = named_agent(state, list) {
        state.selected = Some(id);
        return;
    }
    let with_robot: Vec<AgentId> = state
        .agents
        .iter()
        .filter(|a| a.body.is_some())
        .map(|a| a.id)
        .collect();
    let next = match state
        .selected
        .and_then(|s| with_robot.iter().position(|id| *id == s))
    {
        Some(i) => with_robot.get((i + 1) % with_robot.len().max(1)).copied(),
        None => with_robot.first().copied(),
    };
    state.selected = next;
}

/// Removes the named (or selected) agent, as if it had disconnected.
pub fn kill(state: &mut SimState, list: &List<'_, '_>) {
    let target = named_agent(state, list).or(state.selected);
    match target {
        Some(id) => {
            if let Some(agent) = state.agents.iter_mut().find(|a| a.id == id) {
                agent.disconnected = true;
            }
            if state.selected == Some(id) {
                state.selected = None;
            }
        }
        None => tracing::warn!("kill names no agent and none is selected"),
    }
}

/// Moves the named (or selected) agent to a spot clear of the ball: FreeKickMoveDist from it, on the
/// agent's own side.
pub fn repos(state: &mut SimState, config: &SimConfig, list: &List<'_, '_>) {
    let Some(id) = named_agent(state, list).or(state.selected) else {
        tracing::warn!("repos names no agent and none is selected");
        return;
    };
    let ball = state.world.body_pose(state.ball.body).translation.vector;
    let SimState { world, agents, .. } = state;
    let Some(agent) = agents.iter().find(|a| a.id == id) else {
        return;
    };
    let (Some(body), Some(side)) = (agent.body.as_ref(), agent.side) else {
        return;
    };
    let x = (ball.x - side.sign() * config.free_kick_move_dist)
        .clamp(-config.field_length / 2.0, config.field_length / 2.0);
    let yaw = if side == Side::Left { -90.0f64 } else { 90.0 };
    body.robot.move_upright(
        world,
        Vec3::new(x, ball.y, config.agent_radius),
        yaw.to_radians(),
    );
}
