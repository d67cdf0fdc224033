//! The curriculum trainer of the paper "Double Deep Reinforcement Learning": it picks each episode's task
//! for the kick student and learns from the rewards the student reports.
//!
//! - [`grid`]: task grids as data (distance x direction, or the robot's position relative to the ball).
//! - [`source`]: the [`TaskSource`] a student's runner asks for its next task and tells each episode's
//!   reward, and [`UniformSource`], the random baseline without a trainer process.

pub mod grid;
pub mod source;

pub use grid::{GridError, Task, TaskGrid};
pub use source::{TaskSource, TaskSourceError, UniformSource};
