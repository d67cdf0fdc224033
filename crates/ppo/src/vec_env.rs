//! `n` copies of an environment stepped on worker threads, with automatic reset.
//!
//! Each worker owns a contiguous chunk of the environments and their random streams, so results do not
//! depend on how many workers there are. When an episode ends, the worker records its final observation
//! (needed to bootstrap a truncated episode), resets the environment and returns the new episode's first
//! observation in its place.

use crate::env::{Action, ActionSpace, Env, EnvRng, StepOutcome};
use rand::SeedableRng;
use std::sync::mpsc::{Receiver, Sender, channel};
use std::thread::JoinHandle;

/// Failures of the vectorised environment.
#[derive(Debug, thiserror::Error)]
pub enum VecEnvError {
    /// No environments were given.
    #[error("a vectorised environment needs at least one environment")]
    Empty,
    /// The environments disagree on observation size or action space.
    #[error("environment {0} has a different observation size or action space than environment 0")]
    Mismatch(usize),
    /// Observations or actions have no components, or a box's bounds differ in length.
    #[error(
        "environments need at least one observation value and one action (matching box bounds)"
    )]
    EmptySpace,
    /// The action slice has the wrong length.
    #[error("expected {expected} action values, got {got}")]
    ActionLength {
        /// Required length.
        expected: usize,
        /// Supplied length.
        got: usize,
    },
    /// A worker thread stopped (an environment panicked).
    #[error("an environment worker thread stopped unexpectedly")]
    WorkerGone,
    /// The operating system refused to start a worker thread.
    #[error("could not start an environment worker thread: {0}")]
    Spawn(#[from] std::io::Error),
}

/// A finished episode.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct EpisodeSummary {
    /// Index of the environment it ran in.
    pub env: usize,
    /// Undiscounted sum of raw rewards.
    pub total_reward: f64,
    /// Number of steps.
    pub length: u32,
    /// The environment's label for the episode ([`Env::episode_tag`]), e.g. its task cell.
    pub tag: Option<u64>,
}

/// The result of stepping every environment once.
#[derive(Debug, Clone, Default)]
pub struct VecStep {
    /// Next observations, `n_envs x obs_size` (the first observation of a new episode where one ended).
    pub obs: Vec<f32>,
    /// Raw rewards.
    pub rewards: Vec<f64>,
    /// Terminal-state flags.
    pub terminated: Vec<bool>,
    /// Time-limit flags.
    pub truncated: Vec<bool>,
    /// For each environment whose episode ended: its last observation before the reset.
    pub final_obs: Vec<Option<Vec<f32>>>,
    /// Episodes that ended in this step.
    pub episodes: Vec<EpisodeSummary>,
}

enum Command {
    Reset(u64),
    Step(Vec<f32>),
}

struct ChunkStep {
    obs: Vec<f32>,
    outcomes: Vec<StepOutcome>,
    final_obs: Vec<Option<Vec<f32>>>,
    episodes: Vec<EpisodeSummary>,
}

struct Worker {
    commands: Option<Sender<Command>>,
    replies: Receiver<ChunkStep>,
    count: usize,
    handle: Option<JoinHandle<()>>,
}

/// Environments stepped in parallel on worker threads; one learner drives them.
pub struct VecEnv {
    workers: Vec<Worker>,
    n_envs: usize,
    obs_size: usize,
    action_space: ActionSpace,
}

/// The random stream of environment `index` for a given seed.
fn env_rng(seed: u64, index: usize) -> EnvRng {
    let mut rng = EnvRng::seed_from_u64(seed);
    rng.set_stream(index as u64 + 1);
    rng
}

struct Slot<E> {
    env: E,
    rng: EnvRng,
    index: usize,
    episode_reward: f64,
    episode_length: u32,
}

fn run_worker<E: Env>(
    mut slots: Vec<Slot<E>>,
    obs_size: usize,
    discrete: bool,
    commands: Receiver<Command>,
    replies: Sender<ChunkStep>,
) {
    let action_len = if discrete {
        1
    } else {
        slots
            .first()
            .map_or(0, |s| s.env.action_space().action_len())
    };
    while let Ok(command) = commands.recv() {
        let mut obs = vec![0.0f32; slots.len() * obs_size];
        let mut outcomes = Vec::with_capacity(slots.len());
        let mut final_obs = Vec::with_capacity(slots.len());
        let mut episodes = Vec::new();
        match command {
            Command::Reset(seed) => {
                for (slot, o) in slots.iter_mut().zip(obs.chunks_exact_mut(obs_size)) {
                    slot.rng = env_rng(seed, slot.index);
                    slot.episode_reward = 0.0;
                    slot.episode_length = 0;
                    slot.env.reset(&mut slot.rng, o);
                }
            }
            Command::Step(actions) => {
                for ((slot, o), a) in slots
                    .iter_mut()
                    .zip(obs.chunks_exact_mut(obs_size))
                    .zip(actions.chunks_exact(action_len))
                {
                    let action = if discrete {
                        Action::Discrete(if a[0].is_finite() && a[0] > 0.0 {
                            a[0] as usize
                        } else {
                            0
                        })
                    } else {
                        Action::Continuous(a)
                    };
                    let outcome = slot.env.step(action, &mut slot.rng, o);
                    slot.episode_reward += outcome.reward;
                    slot.episode_length += 1;
                    if outcome.done() {
                        final_obs.push(Some(o.to_vec()));
                        episodes.push(EpisodeSummary {
                            env: slot.index,
                            total_reward: slot.episode_reward,
                            length: slot.episode_length,
                            tag: slot.env.episode_tag(),
                        });
                        slot.episode_reward = 0.0;
                        slot.episode_length = 0;
                        slot.env.reset(&mut slot.rng, o);
                    } else {
                        final_obs.push(None);
                    }
                    outcomes.push(outcome);
                }
            }
        }
        if replies
            .send(ChunkStep {
                obs,
                outcomes,
                final_obs,
                episodes,
            })
            .is_err()
        {
            return;
        }
    }
}

impl VecEnv {
    /// Spreads `envs` over `threads` worker threads (0: one per available core; never more than the number
    /// of environments) and resets them with `seed`. Returns the environments and the first observations.
    pub fn new<E: Env + 'static>(
        envs: Vec<E>,
        threads: usize,
        seed: u64,
    ) -> Result<(Self, Vec<f32>), VecEnvError> {
        let first = envs.first().ok_or(VecEnvError::Empty)?;
        let obs_size = first.observation_size();
        let action_space = first.action_space();
        let bounds_match = match &action_space {
            ActionSpace::Box { low, high } => low.len() == high.len(),
            ActionSpace::Discrete(_) => true,
        };
        if obs_size == 0 || action_space.policy_outputs() == 0 || !bounds_match {
            return Err(VecEnvError::EmptySpace);
        }
        if let Some(bad) = envs
            .iter()
            .position(|e| e.observation_size() != obs_size || e.action_space() != action_space)
        {
            return Err(VecEnvError::Mismatch(bad));
        }
        let n_envs = envs.len();
        let available = std::thread::available_parallelism().map_or(1, |n| n.get());
        let threads = if threads == 0 { available } else { threads }.clamp(1, n_envs);
        let discrete = matches!(action_space, ActionSpace::Discrete(_));
        let mut slots: Vec<Slot<E>> = envs
            .into_iter()
            .enumerate()
            .map(|(index, env)| Slot {
                env,
                rng: env_rng(seed, index),
                index,
                episode_reward: 0.0,
                episode_length: 0,
            })
            .collect();
        let mut workers = Vec::with_capacity(threads);
        for w in 0..threads {
            let remaining_workers = threads - w;
            let take = slots.len().div_ceil(remaining_workers);
            let chunk: Vec<Slot<E>> = slots.drain(..take).collect();
            let count = chunk.len();
            let (command_tx, command_rx) = channel();
            let (reply_tx, reply_rx) = channel();
            let handle = std::thread::Builder::new()
                .name(format!("ppo-env-{w}"))
                .spawn(move || run_worker(chunk, obs_size, discrete, command_rx, reply_tx))?;
            workers.push(Worker {
                commands: Some(command_tx),
                replies: reply_rx,
                count,
                handle: Some(handle),
            });
        }
        let mut vec_env = Self {
            workers,
            n_envs,
            obs_size,
            action_space,
        };
        let obs = vec_env.reset(seed)?;
        Ok((vec_env, obs))
    }

    /// Number of environments.
    pub fn n_envs(&self) -> usize {
        self.n_envs
    }

    /// Number of worker threads.
    pub fn n_threads(&self) -> usize {
        self.workers.len()
    }

    /// Observation length of each environment.
    pub fn obs_size(&self) -> usize {
        self.obs_size
    }

    /// The (shared) action space.
    pub fn action_space(&self) -> &ActionSpace {
        &self.action_space
    }

    /// Re-seeds every environment's random stream from `seed` and starts new episodes; returns the first
    /// observations.
    pub fn reset(&mut self, seed: u64) -> Result<Vec<f32>, VecEnvError> {
        for w in &self.workers {
            send(w, Command::Reset(seed))?;
        }
        let mut obs = Vec::with_capacity(self.n_envs * self.obs_size);
        for w in &self.workers {
            obs.extend(w.replies.recv().map_err(|_| VecEnvError::WorkerGone)?.obs);
        }
        Ok(obs)
    }

    /// Steps every environment with its action (`n_envs x action_len` values; a discrete action is its
    /// index as a number). Box actions must already be clipped to their bounds.
    pub fn step(&mut self, actions: &[f32]) -> Result<VecStep, VecEnvError> {
        let action_len = self.action_space.action_len();
        if actions.len() != self.n_envs * action_len {
            return Err(VecEnvError::ActionLength {
                expected: self.n_envs * action_len,
                got: actions.len(),
            });
        }
        let mut start = 0;
        for w in &self.workers {
            let end = start + w.count * action_len;
            send(w, Command::Step(actions[start..end].to_vec()))?;
            start = end;
        }
        let mut out = VecStep {
            obs: Vec::with_capacity(self.n_envs * self.obs_size),
            rewards: Vec::with_capacity(self.n_envs),
            terminated: Vec::with_capacity(self.n_envs),
            truncated: Vec::with_capacity(self.n_envs),
            final_obs: Vec::with_capacity(self.n_envs),
            episodes: Vec::new(),
        };
        for w in &self.workers {
            let chunk = w.replies.recv().map_err(|_| VecEnvError::WorkerGone)?;
            out.obs.extend(chunk.obs);
            for o in &chunk.outcomes {
                out.rewards.push(o.reward);
                out.terminated.push(o.terminated);
                out.truncated.push(o.truncated);
            }
            out.final_obs.extend(chunk.final_obs);
            out.episodes.extend(chunk.episodes);
        }
        Ok(out)
    }
}

fn send(worker: &Worker, command: Command) -> Result<(), VecEnvError> {
    worker
        .commands
        .as_ref()
        .ok_or(VecEnvError::WorkerGone)?
        .send(command)
        .map_err(|_| VecEnvError::WorkerGone)
}

impl Drop for VecEnv {
    fn drop(&mut self) {
        for w in &mut self.workers {
            // Closing the command channel ends the worker's loop.
            w.commands = None;
            if let Some(handle) = w.handle.take() {
                let _ = handle.join();
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::envs::cartpole_v1;

    #[test]
    fn results_do_not_depend_on_thread_count_and_episodes_auto_reset() {
        let run = |threads: usize| {
            let envs = (0..5).map(|_| cartpole_v1()).collect();
            let (mut v, first) = VecEnv::new(envs, threads, 42).unwrap();
            let mut trace = first;
            let mut episodes = Vec::new();
            for t in 0..60 {
                let actions: Vec<f32> = (0..5)
                    .map(|e| if e % 2 == 0 { 1.0 } else { (t % 2) as f32 })
                    .collect();
                let s = v.step(&actions).unwrap();
                for (e, f) in s.final_obs.iter().enumerate() {
                    assert_eq!(f.is_some(), s.terminated[e] || s.truncated[e]);
                }
                trace.extend(s.obs);
                episodes.extend(s.episodes);
            }
            (trace, episodes)
        };
        let (a, ea) = run(1);
        let (b, eb) = run(3);
        assert_eq!(a, b);
        assert_eq!(ea, eb);
        assert!(
            !ea.is_empty(),
            "alternating pushes should end some episodes in 60 steps"
        );
    }

    struct Degenerate;

    impl Env for Degenerate {
        fn observation_size(&self) -> usize {
            0
        }
        fn action_space(&self) -> ActionSpace {
            ActionSpace::Box {
                low: vec![],
                high: vec![],
            }
        }
        fn reset(&mut self, _rng: &mut EnvRng, _obs: &mut [f32]) {}
        fn step(&mut self, _a: Action<'_>, _rng: &mut EnvRng, _obs: &mut [f32]) -> StepOutcome {
            StepOutcome {
                reward: 0.0,
                terminated: false,
                truncated: false,
            }
        }
    }

    #[test]
    fn empty_spaces_are_rejected_instead_of_panicking_later() {
        assert!(matches!(
            VecEnv::new(vec![Degenerate], 1, 0),
            Err(VecEnvError::EmptySpace)
        ));
        assert!(matches!(
            VecEnv::new(Vec::<Degenerate>::new(), 1, 0),
            Err(VecEnvError::Empty)
        ));
    }

    #[test]
    fn wrong_action_length_is_an_error() {
        let (mut v, _) = VecEnv::new(vec![cartpole_v1(), cartpole_v1()], 1, 0).unwrap();
        assert!(matches!(
            v.step(&[1.0]),
            Err(VecEnvError::ActionLength { .. })
        ));
    }
}
