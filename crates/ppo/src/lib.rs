//! PPO (proximal policy optimisation) on candle, CPU only, generic over an environment trait.
//!
//! * [`env`]: the [`Env`] trait (continuous observations; box or discrete actions) and [`TimeLimit`].
//! * [`vec_env`]: `n` environments stepped on worker threads with automatic reset.
//! * [`learner`]: the algorithm ([`Ppo`]): rollout, GAE, clipped surrogate, value clipping, entropy bonus,
//!   gradient clipping, Adam, normalisation.
//! * [`config`]: hyper-parameters with the `ppo2` and `cleanrl` presets and TOML overrides.
//! * [`checkpoint`]: atomic save and exact resume.
//! * [`log`]: the per-run CSV; [`run`]: a training loop with a progress bar, logs and checkpoints.
//! * [`threads`]: running a binary with candle's thread count set explicitly.
//! * [`envs`]: CartPole-v1 and Pendulum-v1 as Gymnasium defines them.

pub mod activation;
pub mod checkpoint;
pub mod config;
pub mod distribution;
pub mod env;
pub mod envs;
pub mod gae;
pub mod init;
pub mod learner;
pub mod log;
pub mod normalize;
pub mod optim;
pub mod policy;
pub mod run;
pub mod threads;
pub mod vec_env;

pub use config::{ActionScaling, ConfigError, PpoConfig, Preset};
pub use env::{
    Action, ActionSpace, Deferred, DeferredOutcome, Env, EnvRng, StepOutcome, TimeLimit,
};
pub use learner::{Asked, Counters, Feedback, IterationStats, PendingRollout, Ppo, PpoError};
