//! The curriculum trainer of the paper "Double Deep Reinforcement Learning": it picks each episode's task
//! for the kick student and learns from the rewards the student reports.
//!
//! - [`grid`]: task grids as data (distance x direction, or the robot's position relative to the ball).
//! - [`source`]: the [`TaskSource`] a student's runner asks for its next task and tells each episode's
//!   reward, and [`UniformSource`], the random baseline without a trainer process.
//! - [`reward`]: the trainer rewards Friendly, Adversarial and Dynamic (paper eqs. 2-4).
//! - [`observation`]: the per-cell memory of the student (eq. 1) and exploration counts.
//! - [`strategy`]: Random, SCL, ALP and DDRL.
//! - [`trainer`]: the [`Trainer`] object that ties them together; [`in_process`]: runners in the same
//!   process share it.
//! - [`protocol`], [`server`], [`remote`]: the trainer <-> runner TCP protocol (`protocol/trainer.md`).
//! - [`checkpoint`]: atomic save and exact resume of the trainer's state.
//! - [`run`]: one experiment run (resumable); [`synthetic`]: a SYNTHETIC toy student for tests and dry runs.

pub mod checkpoint;
pub mod experiment;
pub mod figures;
pub mod grid;
pub mod in_process;
pub mod learner;
pub mod observation;
pub mod protocol;
pub mod remote;
pub mod report;
pub mod reward;
pub mod run;
pub mod server;
pub mod source;
pub mod stats;
pub mod strategy;
pub mod synthetic;
pub mod trainer;

pub use grid::{GridError, Task, TaskGrid};
pub use in_process::{LocalSource, SharedTrainer};
pub use remote::RemoteSource;
pub use reward::RewardKind;
pub use server::{ServerHandle, ServerOptions, TrainerServer};
pub use source::{TaskSource, TaskSourceError, UniformSource};
pub use trainer::{Issued, StrategyConfig, Trainer, TrainerConfig, TrainerError};
