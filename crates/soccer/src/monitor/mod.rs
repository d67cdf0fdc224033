//! The monitor stream (port 3200) as rcssserver3d's `SparkMonitor` writes it: on connect and
//! after every scene change a full state `(<env>)(RSG 0 1)(<scene>)`, otherwise, every monitor
//! step (every second cycle), an update `(<predicates>)(RDS 0 1)(<diff>)`.
//!
//! The scene is the original's node for node (see [`field_scene`] and [`robot_scene`]): clients
//! such as RoboViz match update nodes by position, magmaChallenge finds the ball as top-level
//! node 35 and the agents from node 36. Each monitor has its own [`MonitorStream`], so every
//! update is relative to what that monitor was actually sent.

pub mod field_scene;
pub mod header;
pub mod robot_scene;
pub mod scene;

use physics::World;
use sexp::Writer;

use crate::config::SimConfig;
use crate::game::GameState;
use crate::ids::AgentId;
use crate::simulation::SimState;
use protocol::Side;

use header::GameReport;
use scene::{Node, WriteContext};

/// Cycles between two monitor messages (the original's monitor step of 0.04 s).
pub const MONITOR_INTERVAL: u64 = 2;

/// What makes an agent's part of the scene look different: a change sends a full state.
#[derive(Clone, Debug, PartialEq)]
struct AgentKey {
    id: AgentId,
    robot_type: Option<u8>,
    team: Option<(Side, u32)>,
}

/// One agent's subtree and what it was built from.
#[derive(Clone, Debug)]
struct AgentScene {
    key: AgentKey,
    node: Node,
}

/// What one monitor connection has been told: its scene copy (with the matrices and visibilities
/// last sent), the game predicates last sent, and the message for it after the last step.
#[derive(Clone, Debug)]
pub struct MonitorStream {
    field: Vec<Node>,
    agents: Vec<AgentScene>,
    /// The agents as of the last full state.
    sent_keys: Option<Vec<AgentKey>>,
    report: GameReport,
    writer: Writer,
    has_message: bool,
}

/// Everything a monitor message is written from.
#[derive(Clone, Copy)]
pub struct MonitorView<'a> {
    /// The rules and field.
    pub config: &'a SimConfig,
    /// Body poses.
    pub world: &'a World,
    /// The game.
    pub game: &'a GameState,
    /// The agents in connection order.
    pub agents: &'a [crate::agent::AgentSlot],
    /// The trainer's selected agent.
    pub selected: Option<AgentId>,
}

impl MonitorStream {
    /// A stream for a new connection to the simulation whose ball is `ball`.
    pub fn new(config: &SimConfig, ball: physics::BodyId) -> MonitorStream {
        MonitorStream {
            field: field_scene::field_nodes(config, ball),
            agents: Vec::new(),
            sent_keys: None,
            report: GameReport::default(),
            writer: Writer::with_capacity(16 * 1024),
            has_message: false,
        }
    }

    /// The message to send after the last step (or the full state after connecting), if any.
    pub fn message(&self) -> Option<&[u8]> {
        self.has_message.then(|| self.writer.as_bytes())
    }

    /// The last message was lost: the next one is a full state.
    pub fn resend_full_state(&mut self) {
        self.sent_keys = None;
    }

    /// No message this cycle.
    pub fn clear(&mut self) {
        self.has_message = false;
        self.writer.clear();
    }

    /// Writes this cycle's message: a full state when `full` is asked for or the scene changed
    /// since the last full state, otherwise an update.
    pub fn write(&mut self, view: &MonitorView<'_>, full: bool) {
        let keys = self.sync_agents(view);
        let full = full || self.sent_keys.as_ref() != Some(&keys);
        self.writer.clear();
        self.has_message = true;
        let w = &mut self.writer;
        w.open_bare();
        if full {
            self.report.reset();
            header::write_environment(view.config, w);
        }
        self.report.write(view.game, w);
        w.close();
        w.open(if full { "RSG" } else { "RDS" })
            .int(0)
            .int(1)
            .close();
        w.open_bare();
        let write_node = if full {
            scene::write_full
        } else {
            scene::write_update
        };
        let field_ctx = WriteContext {
            world: view.world,
            team: None,
            selected: false,
        };
        for node in &mut self.field {
            write_node(node, &field_ctx, w);
        }
        for agent in &mut self.agents {
            let ctx = WriteContext {
                world: view.world,
                team: agent.key.team,
                selected: view.selected == Some(agent.key.id),
            };
            write_node(&mut agent.node, &ctx, w);
        }
        w.close();
        if full {
            self.sent_keys = Some(keys);
        }
    }

    /// Brings the agents' subtrees in line with the simulation (new agents, robots imported or
    /// gone); subtrees that did not change keep what this monitor was sent.
    fn sync_agents(&mut self, view: &MonitorView<'_>) -> Vec<AgentKey> {
        let mut old = std::mem::take(&mut self.agents);
        for slot in view.agents {
            let key = AgentKey {
                id: slot.id,
                robot_type: slot.body.as_ref().map(|b| b.robot.model().robot_type()),
                team: slot.side.map(|side| (side, slot.unum)),
            };
            let kept = old
                .iter()
                .position(|a| a.key.id == key.id && a.key.robot_type == key.robot_type)
                .map(|k| old.swap_remove(k));
            let node = match kept {
                Some(agent) => agent.node,
                None => match &slot.body {
                    Some(body) => robot_scene::robot_agent(&body.robot),
                    None => robot_scene::empty_agent(),
                },
            };
            self.agents.push(AgentScene { key, node });
        }
        self.agents.iter().map(|a| a.key.clone()).collect()
    }
}

/// The monitor view of `state`.
pub fn view<'a>(state: &'a SimState, config: &'a SimConfig) -> MonitorView<'a> {
    MonitorView {
        config,
        world: &state.world,
        game: &state.game,
        agents: &state.agents,
        selected: state.selected,
    }
}

/// After a step: every monitor's message for this cycle (one every
/// [`SimConfig::monitor_interval`] cycles, [`MONITOR_INTERVAL`] by default;
/// a full state for all when a trainer sent `reqfullstate`).
pub fn prepare_messages(state: &mut SimState, config: &SimConfig) {
    let mut monitors = std::mem::take(&mut state.monitors);
    let due = state.cycle.is_multiple_of(config.monitor_interval());
    let requested = due && state.full_state_requested;
    if requested {
        state.full_state_requested = false;
    }
    {
        let view = view(state, config);
        for monitor in &mut monitors {
            monitor.stream.clear();
            if due {
                monitor.stream.write(&view, requested);
            }
        }
    }
    state.monitors = monitors;
}
