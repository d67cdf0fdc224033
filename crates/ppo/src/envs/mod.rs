//! Built-in control tasks, written to match Gymnasium's definitions, used to prove the learner works.

mod cartpole;
mod pendulum;

pub use cartpole::{CARTPOLE_MAX_STEPS, CartPole, cartpole_v1};
pub use pendulum::{PENDULUM_MAX_STEPS, Pendulum, pendulum_v1};
