//! `n` copies of an environment stepped on worker threads, with automatic reset.
//!
//! Each environment owns its random stream and the workers share the environments out dynamically each
//! round, so results do not depend on how many workers there are or which one steps which environment. When an episode ends, the worker records its final observation
//! (needed to bootstrap a truncated episode), resets the environment and returns the new episode's first
//! observation in its place.

use crate::env::{Action, ActionSpace, Deferred, Env, EnvRng, StepOutcome};
use rand::SeedableRng;
use std::collections::VecDeque;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::mpsc::{Receiver, Sender, TryRecvError, channel};
use std::sync::{Arc, Mutex};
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
    /// Episodes that ended in this step (not those whose last step was deferred: [`VecEnv::settle`]
    /// gives them).
    pub episodes: Vec<EpisodeSummary>,
    /// Environments whose step ended the episode with the rest of the step deferred
    /// ([`Env::take_deferred`]): their reward here is a placeholder and their final observation absent
    /// until [`VecEnv::settle`].
    pub deferred: Vec<bool>,
}

/// A deferred step, finished ([`VecEnv::settle`]).
#[derive(Debug, Clone, PartialEq)]
pub struct SettledStep {
    /// Which [`VecEnv::step`] since the last settle (0 for the first).
    pub step: usize,
    /// The environment.
    pub env: usize,
    /// The step's reward.
    pub reward: f64,
    /// The observation the episode ended in.
    pub final_obs: Vec<f32>,
    /// The episode it ended, its total reward complete.
    pub episode: EpisodeSummary,
}

/// One round of work for every worker: they take environments from `order` through the shared cursor
/// `next` until none is left, so a worker never idles while another still has several queued.
struct Job {
    kind: JobKind,
    order: Vec<usize>,
    next: AtomicUsize,
    /// Steps since the last settle (the number deferred work of this round is filed under).
    step: usize,
}

enum JobKind {
    Reset(u64),
    Step(Vec<f32>),
    /// Finish every piece of deferred work.
    Settle,
}

/// Deferred work waiting for a worker, and what finished work gave.
#[derive(Default)]
struct Queue {
    pending: Mutex<VecDeque<Pending>>,
    finished: Mutex<Vec<(usize, usize, crate::env::DeferredOutcome)>>,
}

struct Pending {
    step: usize,
    env: usize,
    work: Box<dyn Deferred>,
}

/// Units of deferred work a worker does before it looks for new steps again (the kick: cycles).
const DEFERRED_CHUNK: u32 = 8;

/// What one environment produced in the last round.
#[derive(Default)]
struct Output {
    obs: Vec<f32>,
    outcome: Option<StepOutcome>,
    final_obs: Option<Vec<f32>>,
    episode: Option<EpisodeSummary>,
    cost: f64,
    /// The step's deferred rest, until the worker queues it.
    deferred: Option<Box<dyn Deferred>>,
    /// The step was deferred.
    was_deferred: bool,
}

struct Worker {
    commands: Option<Sender<Arc<Job>>>,
    /// One message per finished round; disconnected if the worker stopped (an environment panicked).
    done: Receiver<()>,
    handle: Option<JoinHandle<()>>,
}

/// Environments stepped in parallel on worker threads; one learner drives them.
///
/// Each round (a reset or a step of every environment) the workers share the environments dynamically:
/// a shared cursor over a list of environment indices, ordered by each environment's own estimate of its
/// next step's cost ([`Env::next_step_cost`], dearest first), so an environment that will take long starts
/// first and the cheap ones fill in around it. Every environment owns its state and random stream, so
/// which thread steps it changes nothing in the results.
pub struct VecEnv {
    workers: Vec<Worker>,
    slots: Shared,
    queue: Arc<Queue>,
    /// Steps since the last settle.
    steps: usize,
    /// Episodes whose last step is deferred, by (step, summary without that step's reward).
    held: Vec<(usize, EpisodeSummary)>,
    n_envs: usize,
    obs_size: usize,
    action_space: ActionSpace,
    costs: Vec<f64>,
}

/// The random stream of environment `index` for a given seed.
fn env_rng(seed: u64, index: usize) -> EnvRng {
    let mut rng = EnvRng::seed_from_u64(seed);
    rng.set_stream(index as u64 + 1);
    rng
}

/// The environments, each behind its own lock (taken by one worker per round, then by the learner).
type Shared = Arc<Vec<Mutex<Slot<Box<dyn DynEnv>>>>>;

/// An [`Env`] behind a box (so the worker pool is not generic).
/// (Its methods have names of their own, so that code with both traits in scope stays unambiguous.)
trait DynEnv: Send {
    fn dyn_reset(&mut self, rng: &mut EnvRng, obs: &mut [f32]);
    fn dyn_step(&mut self, action: Action<'_>, rng: &mut EnvRng, obs: &mut [f32]) -> StepOutcome;
    fn dyn_episode_tag(&self) -> Option<u64>;
    fn dyn_next_step_cost(&self) -> f64;
    fn dyn_take_deferred(&mut self) -> Option<Box<dyn Deferred>>;
}

impl<E: Env> DynEnv for E {
    fn dyn_reset(&mut self, rng: &mut EnvRng, obs: &mut [f32]) {
        self.reset(rng, obs);
    }
    fn dyn_step(&mut self, action: Action<'_>, rng: &mut EnvRng, obs: &mut [f32]) -> StepOutcome {
        self.step(action, rng, obs)
    }
    fn dyn_episode_tag(&self) -> Option<u64> {
        self.episode_tag()
    }
    fn dyn_next_step_cost(&self) -> f64 {
        self.next_step_cost()
    }
    fn dyn_take_deferred(&mut self) -> Option<Box<dyn Deferred>> {
        self.take_deferred()
    }
}

struct Slot<E> {
    env: E,
    rng: EnvRng,
    index: usize,
    episode_reward: f64,
    episode_length: u32,
    out: Output,
}

impl Slot<Box<dyn DynEnv>> {
    fn run(&mut self, kind: &JobKind, obs_size: usize, action_len: usize, discrete: bool) {
        let out = &mut self.out;
        out.obs.resize(obs_size, 0.0);
        out.final_obs = None;
        out.episode = None;
        out.outcome = None;
        out.deferred = None;
        out.was_deferred = false;
        match kind {
            JobKind::Reset(seed) => {
                self.rng = env_rng(*seed, self.index);
                self.episode_reward = 0.0;
                self.episode_length = 0;
                self.env.dyn_reset(&mut self.rng, &mut out.obs);
            }
            JobKind::Step(actions) => {
                let a = &actions[self.index * action_len..(self.index + 1) * action_len];
                let action = if discrete {
                    Action::Discrete(if a[0].is_finite() && a[0] > 0.0 {
                        a[0] as usize
                    } else {
                        0
                    })
                } else {
                    Action::Continuous(a)
                };
                let outcome = self.env.dyn_step(action, &mut self.rng, &mut out.obs);
                // Only a step that ended its episode may be deferred; its reward comes at the settle.
                out.deferred = if outcome.done() {
                    self.env.dyn_take_deferred()
                } else {
                    None
                };
                out.was_deferred = out.deferred.is_some();
                if !out.was_deferred {
                    self.episode_reward += outcome.reward;
                }
                self.episode_length += 1;
                if outcome.done() {
                    if !out.was_deferred {
                        out.final_obs = Some(out.obs.clone());
                    }
                    out.episode = Some(EpisodeSummary {
                        env: self.index,
                        total_reward: self.episode_reward,
                        length: self.episode_length,
                        tag: self.env.dyn_episode_tag(),
                    });
                    self.episode_reward = 0.0;
                    self.episode_length = 0;
                    self.env.dyn_reset(&mut self.rng, &mut out.obs);
                }
                out.outcome = Some(outcome);
            }
            JobKind::Settle => {}
        }
        let cost = self.env.dyn_next_step_cost();
        out.cost = if cost.is_finite() { cost } else { 1.0 };
    }
}

fn run_worker(
    slots: Shared,
    queue: Arc<Queue>,
    obs_size: usize,
    action_len: usize,
    discrete: bool,
    commands: Receiver<Arc<Job>>,
    done: Sender<()>,
) {
    // Deferred work this worker has started (kept across rounds, finished between them).
    let mut current: Option<Pending> = None;
    loop {
        let job = match commands.try_recv() {
            Ok(job) => job,
            Err(TryRecvError::Disconnected) => return,
            Err(TryRecvError::Empty) => {
                // Nothing to step: advance deferred work a little, then look again.
                if current.is_none() {
                    current = queue.pending.lock().ok().and_then(|mut q| q.pop_front());
                }
                if let Some(mut p) = current.take() {
                    match p.work.advance(DEFERRED_CHUNK) {
                        Some(outcome) => finish(&queue, p, outcome),
                        None => current = Some(p),
                    }
                    continue;
                }
                match commands.recv() {
                    Ok(job) => job,
                    Err(_) => return,
                }
            }
        };
        if matches!(job.kind, JobKind::Settle) {
            loop {
                if current.is_none() {
                    current = queue.pending.lock().ok().and_then(|mut q| q.pop_front());
                }
                let Some(mut p) = current.take() else { break };
                let outcome = loop {
                    if let Some(outcome) = p.work.advance(u32::MAX) {
                        break outcome;
                    }
                };
                finish(&queue, p, outcome);
            }
        }
        loop {
            let k = job.next.fetch_add(1, Ordering::Relaxed);
            let Some(&index) = job.order.get(k) else {
                break;
            };
            // Each index is taken by exactly one worker per round, so the lock is never contended; a
            // poisoned lock (an environment panicked) stops this worker, which the learner reports.
            let Ok(mut slot) = slots[index].lock() else {
                return;
            };
            slot.run(&job.kind, obs_size, action_len, discrete);
            if let Some(work) = slot.out.deferred.take() {
                let Ok(mut pending) = queue.pending.lock() else {
                    return;
                };
                pending.push_back(Pending {
                    step: job.step,
                    env: index,
                    work,
                });
            }
        }
        drop(job);
        if done.send(()).is_err() {
            return;
        }
    }
}

/// Files finished deferred work.
fn finish(queue: &Queue, p: Pending, outcome: crate::env::DeferredOutcome) {
    if let Ok(mut finished) = queue.finished.lock() {
        finished.push((p.step, p.env, outcome));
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
        let action_len = action_space.action_len();
        let slots: Shared = Arc::new(
            envs.into_iter()
                .enumerate()
                .map(|(index, env)| {
                    Mutex::new(Slot {
                        env: Box::new(env) as Box<dyn DynEnv>,
                        rng: env_rng(seed, index),
                        index,
                        episode_reward: 0.0,
                        episode_length: 0,
                        out: Output::default(),
                    })
                })
                .collect(),
        );
        let queue = Arc::new(Queue::default());
        let mut workers = Vec::with_capacity(threads);
        for w in 0..threads {
            let (command_tx, command_rx) = channel();
            let (done, done_rx) = channel();
            let slots = Arc::clone(&slots);
            let queue = Arc::clone(&queue);
            let handle = std::thread::Builder::new()
                .name(format!("ppo-env-{w}"))
                .spawn(move || {
                    run_worker(
                        slots, queue, obs_size, action_len, discrete, command_rx, done,
                    )
                })?;
            workers.push(Worker {
                commands: Some(command_tx),
                done: done_rx,
                handle: Some(handle),
            });
        }
        let mut vec_env = Self {
            workers,
            slots,
            queue,
            steps: 0,
            held: Vec::new(),
            n_envs,
            obs_size,
            action_space,
            costs: vec![1.0; n_envs],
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

    /// Runs one round on the workers, dearest environments first, and waits for all of them.
    fn round(&mut self, kind: JobKind) -> Result<(), VecEnvError> {
        let mut order: Vec<usize> = (0..self.n_envs).collect();
        // Stable: equal costs keep index order.
        order.sort_by(|&a, &b| self.costs[b].total_cmp(&self.costs[a]));
        let settle = matches!(kind, JobKind::Settle);
        let job = Arc::new(Job {
            kind,
            order: if settle { Vec::new() } else { order },
            next: AtomicUsize::new(0),
            step: self.steps,
        });
        for w in &self.workers {
            w.commands
                .as_ref()
                .ok_or(VecEnvError::WorkerGone)?
                .send(Arc::clone(&job))
                .map_err(|_| VecEnvError::WorkerGone)?;
        }
        for w in &self.workers {
            w.done.recv().map_err(|_| VecEnvError::WorkerGone)?;
        }
        if !settle && job.next.load(Ordering::Relaxed) < self.n_envs {
            return Err(VecEnvError::WorkerGone);
        }
        Ok(())
    }

    /// Re-seeds every environment's random stream from `seed` and starts new episodes; returns the first
    /// observations.
    pub fn reset(&mut self, seed: u64) -> Result<Vec<f32>, VecEnvError> {
        // Work deferred from the episodes a reset abandons is finished and dropped.
        self.settle()?;
        self.round(JobKind::Reset(seed))?;
        let mut obs = Vec::with_capacity(self.n_envs * self.obs_size);
        for (slot, cost) in self.slots.iter().zip(&mut self.costs) {
            let slot = slot.lock().map_err(|_| VecEnvError::WorkerGone)?;
            obs.extend_from_slice(&slot.out.obs);
            *cost = slot.out.cost;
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
        self.round(JobKind::Step(actions.to_vec()))?;
        let mut out = VecStep {
            obs: Vec::with_capacity(self.n_envs * self.obs_size),
            rewards: Vec::with_capacity(self.n_envs),
            terminated: Vec::with_capacity(self.n_envs),
            truncated: Vec::with_capacity(self.n_envs),
            final_obs: Vec::with_capacity(self.n_envs),
            episodes: Vec::new(),
            deferred: Vec::with_capacity(self.n_envs),
        };
        for (slot, cost) in self.slots.iter().zip(&mut self.costs) {
            let mut slot = slot.lock().map_err(|_| VecEnvError::WorkerGone)?;
            let o = slot.out.outcome.ok_or(VecEnvError::WorkerGone)?;
            out.obs.extend_from_slice(&slot.out.obs);
            out.rewards.push(o.reward);
            out.terminated.push(o.terminated);
            out.truncated.push(o.truncated);
            out.final_obs.push(slot.out.final_obs.take());
            out.deferred.push(slot.out.was_deferred);
            match slot.out.episode.take() {
                Some(episode) if slot.out.was_deferred => self.held.push((self.steps, episode)),
                Some(episode) => out.episodes.push(episode),
                None => {}
            }
            *cost = slot.out.cost;
        }
        self.steps += 1;
        Ok(out)
    }

    /// Finishes all deferred work ([`Env::take_deferred`]) on the workers and returns it, ordered by
    /// step and environment; the step count starts again from 0. Returns at once when nothing was
    /// deferred.
    pub fn settle(&mut self) -> Result<Vec<SettledStep>, VecEnvError> {
        let steps = std::mem::take(&mut self.steps);
        if self.held.is_empty() {
            return Ok(Vec::new());
        }
        self.round(JobKind::Settle)?;
        let mut finished = std::mem::take(
            &mut *self
                .queue
                .finished
                .lock()
                .map_err(|_| VecEnvError::WorkerGone)?,
        );
        let held = std::mem::take(&mut self.held);
        if finished.len() != held.len() {
            return Err(VecEnvError::WorkerGone);
        }
        finished.sort_by_key(|(step, env, _)| (*step, *env));
        let mut held = held;
        held.sort_by_key(|(step, e)| (*step, e.env));
        let mut settled = Vec::with_capacity(held.len());
        for ((step, env, outcome), (held_step, mut episode)) in finished.into_iter().zip(held) {
            if (step, env) != (held_step, episode.env) || step >= steps {
                return Err(VecEnvError::WorkerGone);
            }
            episode.total_reward += outcome.reward;
            settled.push(SettledStep {
                step,
                env,
                reward: outcome.reward,
                final_obs: outcome.final_obs,
                episode,
            });
        }
        Ok(settled)
    }
}

impl Drop for VecEnv {
    fn drop(&mut self) {
        for w in &mut self.workers {
            // Closing the command channel ends the worker's loop.
            w.commands = None;
        }
        for w in &mut self.workers {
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

    /// CartPole whose steps claim changing costs (and sometimes a nonsense one), so that the workers take
    /// the environments in a different order each round.
    struct Uneven {
        inner: crate::TimeLimit<crate::envs::CartPole>,
        steps: u32,
    }

    impl Env for Uneven {
        fn observation_size(&self) -> usize {
            self.inner.observation_size()
        }
        fn action_space(&self) -> ActionSpace {
            self.inner.action_space()
        }
        fn reset(&mut self, rng: &mut EnvRng, obs: &mut [f32]) {
            self.inner.reset(rng, obs);
        }
        fn step(&mut self, a: Action<'_>, rng: &mut EnvRng, obs: &mut [f32]) -> StepOutcome {
            self.steps += 1;
            // Make the dear steps really slower, so that a wrong hand-off would show as reordering.
            if self.steps.is_multiple_of(3) {
                std::thread::sleep(std::time::Duration::from_micros(200));
            }
            self.inner.step(a, rng, obs)
        }
        fn next_step_cost(&self) -> f64 {
            match (self.steps + 1) % 3 {
                0 => 20.0,
                1 => f64::NAN,
                _ => 1.0,
            }
        }
    }

    #[test]
    fn cost_ordered_work_sharing_changes_nothing_in_the_results() {
        let run = |threads: usize, uneven: bool| {
            let n = 7;
            let (mut v, first) = if uneven {
                let envs = (0..n)
                    .map(|i| Uneven {
                        inner: cartpole_v1(),
                        steps: i as u32,
                    })
                    .collect();
                VecEnv::new(envs, threads, 9).unwrap()
            } else {
                VecEnv::new((0..n).map(|_| cartpole_v1()).collect(), threads, 9).unwrap()
            };
            let mut trace = first;
            let mut episodes = Vec::new();
            for t in 0..40 {
                let actions: Vec<f32> = (0..n).map(|e| ((e + t) % 2) as f32).collect();
                let s = v.step(&actions).unwrap();
                trace.extend(s.obs);
                trace.extend(s.rewards.iter().map(|&r| r as f32));
                episodes.extend(s.episodes);
            }
            (trace, episodes)
        };
        let reference = run(1, false);
        assert_eq!(run(2, true), reference);
        assert_eq!(run(3, true), reference);
        assert_eq!(run(7, false), reference);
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
