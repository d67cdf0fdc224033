//! The kick student (the paper's sections III-V): a NAO type 4 kicks the ball to a requested
//! distance and direction, its 14 leg joints driven by a PPO policy.
//!
//! - [`settings`]: what an episode is and the game it is played in (TOML).
//! - [`percept`]: the part of a message the student reads; [`observation`]: its vector.
//! - [`reward`]: the paper's reward; [`ball_model`]: where the ball comes to rest.
//! - [`transport`]: the door to a simulation, [`in_process`] (reading typed percepts through
//!   [`typed`]) or [`tcp`].
//! - [`env`]: [`KickEnv`], a `ppo::Env`; [`policy`]: a trained kick from a checkpoint.
//! - [`train`], [`eval`], [`play`]: the `spark-agent train-kick`, `eval-kick` and `kick` commands.
//! - [`monitor_ball`]: the ball in a monitor message (the TCP door's trainer view).
//! - [`scripted`]: a scripted kick (the base of the residual mode).

#[cfg(feature = "in-process")]
pub mod ball_model;
pub mod env;
#[cfg(all(feature = "in-process", feature = "cli"))]
pub mod eval;
#[cfg(feature = "in-process")]
pub mod in_process;
pub mod monitor_ball;
pub mod observation;
pub mod percept;
#[cfg(all(feature = "in-process", feature = "cli"))]
pub mod play;
pub mod policy;
pub mod reward;
pub mod scripted;
pub mod settings;
#[cfg(feature = "in-process")]
pub mod tcp;
#[cfg(all(feature = "in-process", feature = "cli"))]
pub mod train;
pub mod transport;
#[cfg(feature = "in-process")]
pub mod typed;

pub use env::{EpisodeOrder, KickCounters, KickEnv, KickOutcome};
pub use observation::{LAYOUT, OBS_SIZE};
pub use settings::{GameSettings, KickSettings};
pub use transport::{KickTransport, TransportError};
