//! The RoboCup 3D soccer game of rcssserver3d, pure and synchronous: field, ball, play modes,
//! effectors, perceptors and trainer commands, over the `physics` engine and the `nao` robots.
//!
//! [`Simulation`] is the only place where the game happens; it has no sockets, clocks or
//! threads, and it is deterministic given [`SimConfig::seed`]. Feed it the frames agents and
//! trainers send ([`Simulation::push_agent_message`], [`Simulation::push_monitor_message`]), call
//! [`Simulation::step`] once per cycle, and send each agent [`Simulation::percept`]: the same
//! bytes rcssserver3d would send.
//!
//! ```
//! use soccer::{SimConfig, Simulation};
//! let mut sim = Simulation::new(SimConfig::default());
//! let agent = sim.connect_agent();
//! sim.push_agent_message(agent, b"(scene rsg/agent/nao/nao_hetero.rsg 4)");
//! sim.step(); // the robot is imported, its first percept is written
//! sim.step(); // ... and becomes the message to send now (built after the first step)
//! let message = sim.percept(agent).unwrap();
//! assert!(message.starts_with(b"(time (now 0.02))(GS (sl 0) (sr 0) (t 0.00) (pm BeforeKickOff))"));
//! ```

// The public surface is what the server, the agent, the viewer, the trainer and the tests use:
// the re-exports below. The other modules are the crate's own; their public types are reached
// through `Simulation` and `SimState` (fields and methods), not by path. (`config`, `monitor` and
// `perceptors` stay public for now: their dead public items are their owners' to remove. `ball` and
// `field` are public for the fidelity crate and the kick student's ball model, which build a world
// of the ground and the ball alone.)
mod agent;
pub mod ball;
pub mod config;
mod direct;
mod effectors;
pub mod field;
mod game;
mod ids;
mod log_limit;
pub mod monitor;
pub mod perceptors;
mod referee;
mod robots;
mod self_collision;
mod simulation;
mod trainer;

pub use agent::PerceptForm;
pub use config::{ConfigError, ConfigLayers, SimConfig};
pub use game::{FoulKind, FoulRecord, GameState};
pub use ids::{AgentId, MonitorId};
pub use protocol::{ALL_PLAY_MODES, PlayMode, Side};
pub use simulation::{CYCLE, SimModel, SimState, Simulation};
