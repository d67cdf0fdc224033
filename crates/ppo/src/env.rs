//! The environment interface the learner trains against.
//!
//! An environment is a plain synchronous state machine: `reset` starts an episode, `step` applies one
//! action. It owns no randomness of its own; the caller hands it a seeded generator so that a run is
//! reproducible from its seed no matter how environments are spread over threads.

use rand_chacha::ChaCha8Rng;

/// The random number generator every environment draws from (one independent stream per environment).
pub type EnvRng = ChaCha8Rng;

/// The set of actions an environment accepts.
#[derive(Debug, Clone, PartialEq)]
pub enum ActionSpace {
    /// A box of real vectors; the learner clips its samples to `[low, high]` (no squashing).
    Box {
        /// Lower bound per action dimension.
        low: Vec<f32>,
        /// Upper bound per action dimension.
        high: Vec<f32>,
    },
    /// One of `n` choices, numbered `0..n`.
    Discrete(usize),
}

impl ActionSpace {
    /// Number of policy outputs: the action dimension for a box, the number of choices for discrete.
    pub fn policy_outputs(&self) -> usize {
        match self {
            ActionSpace::Box { low, .. } => low.len(),
            ActionSpace::Discrete(n) => *n,
        }
    }

    /// Number of numbers that describe one action: the dimension for a box, 1 for discrete.
    pub fn action_len(&self) -> usize {
        match self {
            ActionSpace::Box { low, .. } => low.len(),
            ActionSpace::Discrete(_) => 1,
        }
    }
}

/// One action handed to [`Env::step`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Action<'a> {
    /// A point in a box action space, already clipped to its bounds.
    Continuous(&'a [f32]),
    /// The index of a discrete choice.
    Discrete(usize),
}

/// What one step of an environment produced (the new observation is written into the caller's buffer).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StepOutcome {
    /// Reward for this transition.
    pub reward: f64,
    /// The episode reached a terminal state of the task (no bootstrapping past it).
    pub terminated: bool,
    /// The episode was cut short from outside the task (a time limit): the learner bootstraps from the value
    /// of the last observation.
    pub truncated: bool,
}

impl StepOutcome {
    /// Whether the episode is over for either reason.
    pub fn done(&self) -> bool {
        self.terminated || self.truncated
    }
}

/// A reinforcement-learning task with continuous observations.
pub trait Env: Send {
    /// Length of the observation vector.
    fn observation_size(&self) -> usize;
    /// The actions this environment accepts.
    fn action_space(&self) -> ActionSpace;
    /// Starts a new episode and writes its first observation into `obs` (length [`Env::observation_size`]).
    fn reset(&mut self, rng: &mut EnvRng, obs: &mut [f32]);
    /// Applies `action`, writes the next observation into `obs` and reports reward and episode end.
    fn step(&mut self, action: Action<'_>, rng: &mut EnvRng, obs: &mut [f32]) -> StepOutcome;
    /// A label of the episode that just ended (for example the task-grid cell it trained), read by
    /// [`crate::vec_env::VecEnv`] after the last step and before the automatic reset, and carried in its
    /// [`crate::vec_env::EpisodeSummary`]. `None` for environments without tasks.
    fn episode_tag(&self) -> Option<u64> {
        None
    }
    /// The expected cost of the next [`Env::step`] relative to a typical one (default 1), read after every
    /// step and reset. [`crate::vec_env::VecEnv`] starts the dearest environments first so that its worker
    /// threads finish a round together; it never changes results, only how long a round takes. An
    /// environment whose next step runs many simulation cycles (the kick's stand phase) says so here.
    fn next_step_cost(&self) -> f64 {
        1.0
    }
    /// Right after a step that ended the episode: the rest of that step, if the environment left it
    /// for later ([`Deferred`]). The step's outcome then says only how the episode ended; its reward is
    /// replaced by the deferred one, and the final observation too. [`crate::vec_env::VecEnv`] runs the
    /// work on a worker thread whenever one has nothing else to do (while the environment goes on with
    /// its next episode, and while the learner computes actions), and all of it before a rollout
    /// ends, so results do not change, only when the work happens. The learner normalises a deferred
    /// final observation with the statistics at the end of the rollout, so defer only steps that
    /// terminate (nothing is bootstrapped from their final observation), not truncated ones. Default:
    /// nothing deferred.
    fn take_deferred(&mut self) -> Option<Box<dyn Deferred>> {
        None
    }
}

/// The rest of an environment's step that ended an episode ([`Env::take_deferred`]): pure computation
/// on state the environment handed over (the kick's stand phase and reward on a simulation of its own).
pub trait Deferred: Send {
    /// Advances the work by about `budget` units of the environment's own measure (the kick: simulated
    /// cycles), so that a worker can turn to new steps in between; `Some` when finished.
    fn advance(&mut self, budget: u32) -> Option<DeferredOutcome>;
}

/// What finished [`Deferred`] work gives: the step's reward and the episode's final observation.
#[derive(Debug, Clone, PartialEq)]
pub struct DeferredOutcome {
    /// The step's reward.
    pub reward: f64,
    /// The observation the episode ended in.
    pub final_obs: Vec<f32>,
}

/// Cuts episodes of the wrapped environment after a fixed number of steps, reporting them as truncated
/// (like Gymnasium's `TimeLimit`).
#[derive(Debug, Clone)]
pub struct TimeLimit<E> {
    inner: E,
    max_steps: u32,
    elapsed: u32,
}

impl<E: Env> TimeLimit<E> {
    /// Wraps `inner` so that no episode lasts more than `max_steps` steps.
    pub fn new(inner: E, max_steps: u32) -> Self {
        Self {
            inner,
            max_steps,
            elapsed: 0,
        }
    }

    /// The wrapped environment.
    pub fn inner(&self) -> &E {
        &self.inner
    }

    /// Steps taken in the current episode.
    pub fn elapsed(&self) -> u32 {
        self.elapsed
    }
}

impl<E: Env> Env for TimeLimit<E> {
    fn observation_size(&self) -> usize {
        self.inner.observation_size()
    }

    fn action_space(&self) -> ActionSpace {
        self.inner.action_space()
    }

    fn reset(&mut self, rng: &mut EnvRng, obs: &mut [f32]) {
        self.elapsed = 0;
        self.inner.reset(rng, obs);
    }

    fn step(&mut self, action: Action<'_>, rng: &mut EnvRng, obs: &mut [f32]) -> StepOutcome {
        let mut outcome = self.inner.step(action, rng, obs);
        self.elapsed += 1;
        if self.elapsed >= self.max_steps {
            outcome.truncated = true;
        }
        outcome
    }

    fn episode_tag(&self) -> Option<u64> {
        self.inner.episode_tag()
    }

    fn next_step_cost(&self) -> f64 {
        self.inner.next_step_cost()
    }

    fn take_deferred(&mut self) -> Option<Box<dyn Deferred>> {
        self.inner.take_deferred()
    }
}
