//! `(agent (unum N)(team T) ...)`, `(select ...)`, `(kill ...)`, `(repos ...)`.

use physics::Vec3;
use sexp::List;

use super::{TrainerContext, numbers};
use crate::agent::AgentSlot;
use crate::ids::AgentId;
use protocol::Side;

/// The agent a command names by `(unum N)(team Left|Right)`, as far as the command says.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct Named {
    /// Both unum and team were given and read: the player asked for.
    player: Option<(i32, Side)>,
    /// The command has a `(unum ...)` or a `(team ...)` at all.
    mentioned: bool,
}

impl Named {
    pub(crate) fn parse(list: &List<'_, '_>) -> Self {
        let player = (|| {
            let unum = list.value_of("unum")?.as_i32()?;
            let side = Side::from_trainer_name(list.value_of("team")?.as_str()?)??;
            Some((unum, side))
        })();
        Named {
            player,
            mentioned: list.child("unum").is_some() || list.child("team").is_some(),
        }
    }

    /// The agent a `kill` or `repos` acts on, as the original's trainer parser picks it: the named
    /// player when unum and team are both given (none if no such player is on the field: never the
    /// selected one in its place), else the selected agent.
    fn target(&self, agents: &[AgentSlot], selected: Option<AgentId>) -> Option<AgentId> {
        if self.player.is_some() {
            self.find(agents)
        } else {
            selected
        }
    }

    /// The connected agent with a robot it names, if any.
    fn find(&self, agents: &[AgentSlot]) -> Option<AgentId> {
        let (unum, side) = self.player?;
        agents
            .iter()
            .find(|a| a.side == Some(side) && a.unum as i32 == unum && a.body.is_some())
            .map(|a| a.id)
    }
}

/// `(agent ...)`: a named agent, and where to put it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct MoveAgent {
    named: Named,
    /// `(pos x y z)`: translate every body so that the torso is there.
    pos: Option<[f64; 3]>,
    /// `(move x y z yaw)`: upright at a world yaw (degrees), velocities zeroed.
    mv: Option<[f64; 4]>,
}

impl MoveAgent {
    pub(crate) fn parse(list: &List<'_, '_>) -> Self {
        MoveAgent {
            named: Named::parse(list),
            pos: numbers::<3>(list.child("pos")),
            mv: numbers::<4>(list.child("move")),
        }
    }

    /// Moves the agent. `battery` and `temperature` have no effect on a NAO (the original even
    /// routes temperature to the battery). Without unum and team only the selection is cleared.
    pub(crate) fn apply(self, ctx: &mut TrainerContext<'_>) {
        let Some(id) = self.named.find(ctx.agents) else {
            if !self.named.mentioned {
                *ctx.selected = None;
            } else {
                ctx.warn("agent command names no connected agent");
            }
            return;
        };
        let world = &mut *ctx.world;
        let Some(body) = ctx
            .agents
            .iter()
            .find(|a| a.id == id)
            .and_then(|a| a.body.as_ref())
        else {
            return;
        };
        let robot = &body.robot;
        if let Some([x, y, z]) = self.pos {
            robot.move_to(world, Vec3::new(x, y, z));
        }
        if let Some([x, y, z, yaw]) = self.mv {
            robot.move_upright(world, Vec3::new(x, y, z), yaw.to_radians());
        }
    }
}

/// `(select ...)`: a named agent, `(unum -1)` to clear, or the next agent.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct Select {
    clear: bool,
    named: Named,
}

impl Select {
    pub(crate) fn parse(list: &List<'_, '_>) -> Self {
        Select {
            clear: list.value_of("unum").and_then(|a| a.as_i32()) == Some(-1),
            named: Named::parse(list),
        }
    }

    /// Selects the named agent, clears the selection with `(unum -1)`, or selects the next agent.
    pub(crate) fn apply(self, ctx: &mut TrainerContext<'_>) {
        if self.clear {
            *ctx.selected = None;
            return;
        }
        if self.named.player.is_some() {
            // A named player that is not on the field: the original logs it and keeps the
            // selection as it was; the next agent is selected only when no player is named.
            match self.named.find(ctx.agents) {
                Some(id) => *ctx.selected = Some(id),
                None => ctx.warn("select names no agent on the field"),
            }
            return;
        }
        let with_robot: Vec<AgentId> = ctx
            .agents
            .iter()
            .filter(|a| a.body.is_some())
            .map(|a| a.id)
            .collect();
        let next = match ctx
            .selected
            .and_then(|s| with_robot.iter().position(|id| *id == s))
        {
            Some(i) => with_robot.get((i + 1) % with_robot.len().max(1)).copied(),
            None => with_robot.first().copied(),
        };
        *ctx.selected = next;
    }
}

/// `(kill ...)`: removes the named agent (unum and team), or without them the selected one, as if it
/// had disconnected.
pub(crate) fn kill(named: Named, ctx: &mut TrainerContext<'_>) {
    match named.target(ctx.agents, *ctx.selected) {
        Some(id) => {
            if let Some(agent) = ctx.agents.iter_mut().find(|a| a.id == id) {
                agent.disconnected = true;
            }
            if *ctx.selected == Some(id) {
                *ctx.selected = None;
            }
        }
        None => ctx.warn("kill names no agent on the field, or none is selected"),
    }
}

/// `(repos ...)`: moves the named (or selected) agent to a spot clear of the ball:
/// FreeKickMoveDist from it, on the agent's own side.
pub(crate) fn repos(named: Named, ctx: &mut TrainerContext<'_>) {
    let Some(id) = named.target(ctx.agents, *ctx.selected) else {
        ctx.warn("repos names no agent on the field, or none is selected");
        return;
    };
    let config = ctx.config;
    let world = &mut *ctx.world;
    let ball = world.body_pose(ctx.ball.body).translation.vector;
    let Some(agent) = ctx.agents.iter().find(|a| a.id == id) else {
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
