//! [`KickEnv`]: the kick episode as a `ppo::Env`, over any [`KickTransport`].
//!
//! An episode: the task source names the task; the robot stands, the ball is placed; the policy
//! drives the 14 leg joints, one action a cycle, for `kick_cycles` cycles; then the fixed stand
//! controller holds the robot (the policy no longer acts) until it falls or `episode_cycles`
//! cycles after the kick began. The reward (the only non-zero one, at the last decision) is the
//! paper's, from where the ball will come to rest. A fall during the kick ends the episode at
//! once.

use std::sync::Arc;
use std::sync::Mutex;
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};

use ppo::{Action, ActionSpace, Deferred, DeferredOutcome, Env, EnvRng, StepOutcome};
use rand::Rng;
use trainer::{Task, TaskSource};

use super::observation::{OBS_SIZE, Observer, stand_velocities};
use super::percept::{KickPercept, LEG_JOINTS};
use super::reward::{kick_reward, miss};
use super::scripted::scripted_kick;
use super::settings::KickSettings;
use super::transport::{KickTransport, TransportError};

/// The largest joint speed of the NAO's legs (rad/s); the effectors clamp at it.
pub const MAX_JOINT_SPEED: f64 = 6.1395;

/// How one episode ended.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct KickOutcome {
    /// The task.
    pub task: Task,
    /// Where the ball comes to rest relative to its start (robot frame, m).
    pub rest: [f64; 2],
    /// d: its distance from the desired position (m).
    pub miss: f64,
    /// s: cycles the robot stayed up since the kick began (out of `episode_cycles`).
    pub survived: u32,
    /// The robot fell.
    pub fell: bool,
    /// The reward.
    pub reward: f64,
}

/// Counters shared by every environment of a run.
#[derive(Debug, Default)]
pub struct KickCounters {
    /// Simulated cycles (policy and stand controller).
    pub cycles: AtomicU64,
    /// Policy decisions.
    pub decisions: AtomicU64,
    /// A transport failed (the run should stop).
    pub failed: AtomicBool,
    /// Episodes finished since the last [`KickCounters::take_episodes`], in the order they
    /// finished (which varies with the threads' timing).
    pub episodes: Mutex<Vec<(EpisodeOrder, KickOutcome)>>,
}

impl KickCounters {
    /// The episodes finished since the last call, in the run's order ([`EpisodeOrder`]): the same
    /// on every run of a seed, whichever thread finished which episode first.
    pub fn take_episodes(&self) -> Vec<KickOutcome> {
        let mut episodes = self
            .episodes
            .lock()
            .map(|mut e| std::mem::take(&mut *e))
            .unwrap_or_default();
        episodes.sort_by_key(|(order, _)| *order);
        episodes.into_iter().map(|(_, outcome)| outcome).collect()
    }

    fn push(&self, order: EpisodeOrder, outcome: KickOutcome) {
        if let Ok(mut episodes) = self.episodes.lock() {
            episodes.push((order, outcome));
        }
    }
}

/// Where an episode stands in a training run: the environment step that ended its kick, then the
/// environment's index ([`KickEnv::set_index`]). Every environment steps once a round, so this is
/// the order in which the kicks ended, independent of the threads that ran them.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, PartialOrd, Ord)]
pub struct EpisodeOrder {
    /// `Env::step` calls of the environment so far, that step included.
    pub step: u64,
    /// The environment's index in its run.
    pub env: usize,
}

/// The kick problem as a reinforcement-learning environment.
pub struct KickEnv {
    settings: KickSettings,
    transport: Box<dyn KickTransport>,
    source: Box<dyn TaskSource>,
    task: Task,
    state: EpisodeState,
    counters: Arc<KickCounters>,
    last: Option<KickOutcome>,
    errors_logged: u32,
    /// Defer each episode's end (stand phase and reward) in `Env::step` to a spare simulation.
    defer: bool,
    /// Spare transports, handed back by finished endings.
    spares: Arc<Mutex<Vec<Box<dyn KickTransport>>>>,
    /// The ending the last step left for later.
    ending: Option<Ending>,
    /// This environment's index in its run, and its `Env::step` calls so far (they order the
    /// finished episodes it reports).
    index: usize,
    steps: u64,
}

impl std::fmt::Debug for KickEnv {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("KickEnv")
            .field("task", &self.task)
            .field("cycle", &self.state.cycle)
            .finish_non_exhaustive()
    }
}

impl KickEnv {
    /// An environment over `transport`, asking `source` for each episode's task.
    pub fn new(
        settings: KickSettings,
        transport: Box<dyn KickTransport>,
        source: Box<dyn TaskSource>,
        counters: Arc<KickCounters>,
    ) -> KickEnv {
        KickEnv {
            settings,
            transport,
            source,
            task: Task {
                cell: 0,
                distance: 1.0,
                direction_deg: 0.0,
                rel_x: trainer::grid::DEFAULT_REL.0,
                rel_y: trainer::grid::DEFAULT_REL.1,
            },
            state: EpisodeState::default(),
            counters,
            last: None,
            errors_logged: 0,
            defer: false,
            spares: Arc::new(Mutex::new(Vec::new())),
            ending: None,
            index: 0,
            steps: 0,
        }
    }

    /// Sets this environment's index in its run (default 0), which orders the episodes it reports
    /// to [`KickCounters`] among those of the other environments.
    pub fn set_index(&mut self, index: usize) {
        self.index = index;
    }

    fn order(&self) -> EpisodeOrder {
        EpisodeOrder {
            step: self.steps,
            env: self.index,
        }
    }

    /// With `on`, a training step that ends the kick hands the episode's end (the stand phase, the
    /// ball's rest, the reward) to `Env::take_deferred` on the simulation it ran in, and the next
    /// episode starts at once on a spare one ([`KickTransport::spare`]; a transport without spares
    /// ends episodes in place). The simulation evolves exactly as in place, so the rewards are the
    /// same; but the task source hears no reward (use it only with sources that ignore them, as the
    /// uniform one does) and [`KickEnv::last_outcome`] does not change.
    pub fn defer_endings(&mut self, on: bool) {
        self.defer = on;
    }

    /// The current episode's task.
    pub fn task(&self) -> &Task {
        &self.task
    }

    /// How the last finished episode ended.
    pub fn last_outcome(&self) -> Option<&KickOutcome> {
        self.last.as_ref()
    }

    /// What the agent knows now.
    pub fn observer(&self) -> &Observer {
        &self.state.observer
    }

    /// The transport (for tests and tools).
    pub fn transport(&self) -> &dyn KickTransport {
        self.transport.as_ref()
    }

    /// Starts an episode of `task` with the game's noise seeded by `seed`; writes the first
    /// observation.
    pub fn begin(&mut self, task: Task, seed: u64, obs: &mut [f32]) -> Result<(), TransportError> {
        self.task = task;
        self.state.cycle = 0;
        let ball = [-task.rel_x, -task.rel_y];
        self.transport.begin(ball, seed, &mut self.state.percept)?;
        self.state.observer.start(&self.state.percept, ball);
        self.state
            .observer
            .write(&self.task, 0, self.settings.kick_cycles, obs);
        Ok(())
    }

    /// One kick-phase cycle with `action` (policy units, clipped to -1..1); `Some(outcome)` when
    /// the episode ended (after the stand phase).
    pub fn kick_cycle(
        &mut self,
        action: &[f32],
        obs: &mut [f32],
    ) -> Result<Option<KickOutcome>, TransportError> {
        let ended = self.act(action)?;
        self.end_in_place(ended, obs)
    }

    /// After a cycle: the episode's end in place if the kick is over (`Some(fallen)`), and the
    /// observation.
    fn end_in_place(
        &mut self,
        ended: Option<bool>,
        obs: &mut [f32],
    ) -> Result<Option<KickOutcome>, TransportError> {
        let outcome = match ended {
            Some(fallen) => Some(self.finish(fallen)?),
            None => None,
        };
        self.state
            .observer
            .write(&self.task, self.state.cycle, self.settings.kick_cycles, obs);
        Ok(outcome)
    }

    /// Runs one cycle with the policy's `action`; `Some(fallen)` when the kick is over.
    fn act(&mut self, action: &[f32]) -> Result<Option<bool>, TransportError> {
        let mut legs = [0.0f32; LEG_JOINTS];
        let base = if self.settings.residual_kick {
            scripted_kick(self.state.cycle, self.settings.kick_cycles)
        } else {
            [0.0; LEG_JOINTS]
        };
        for ((v, a), b) in legs.iter_mut().zip(action).zip(base) {
            let a = if a.is_finite() {
                a.clamp(-1.0, 1.0)
            } else {
                0.0
            };
            *v = (f64::from(b) + f64::from(a) * self.settings.action_scale)
                .clamp(-MAX_JOINT_SPEED, MAX_JOINT_SPEED) as f32;
        }
        self.run_cycle(&legs)?;
        self.counters.decisions.fetch_add(1, Ordering::Relaxed);
        let fallen = self.state.observer.fallen(self.settings.fall_up_z);
        Ok((fallen || self.state.cycle >= self.settings.kick_cycles).then_some(fallen))
    }

    fn run_cycle(&mut self, legs: &[f32; LEG_JOINTS]) -> Result<(), TransportError> {
        let mut episode = self.state.episode(self.transport.as_mut(), &self.counters);
        episode.cycle(legs)
    }

    /// The stand phase, then the reward.
    fn finish(&mut self, fallen_in_kick: bool) -> Result<KickOutcome, TransportError> {
        let mut fell = fallen_in_kick;
        let mut episode = self.state.episode(self.transport.as_mut(), &self.counters);
        episode.stand(&self.settings, &mut fell, u32::MAX)?;
        let outcome = episode.outcome(&self.settings, self.task, fell)?;
        if let Err(error) = self.source.report(&self.task, outcome.reward) {
            self.log_error(&format!("task source: {error}"));
        }
        self.last = Some(outcome);
        self.counters.push(self.order(), outcome);
        Ok(outcome)
    }

    /// Hands the episode's end to an [`Ending`] on the current simulation and moves this
    /// environment to a spare one; false (nothing changed) when there is no spare.
    fn defer_finish(&mut self, fallen_in_kick: bool) -> bool {
        let spare = self
            .spares
            .lock()
            .ok()
            .and_then(|mut s| s.pop())
            .or_else(|| self.transport.spare());
        let Some(spare) = spare else {
            return false;
        };
        let transport = std::mem::replace(&mut self.transport, spare);
        self.ending = Some(Ending {
            transport: Some(transport),
            state: EpisodeState {
                percept: KickPercept::default(),
                observer: self.state.observer.clone(),
                cycle: self.state.cycle,
            },
            settings: self.settings.clone(),
            task: self.task,
            fell: fallen_in_kick,
            counters: self.counters.clone(),
            spares: self.spares.clone(),
            order: self.order(),
        });
        true
    }

    /// Runs one whole episode of `task` with `policy` (observation to action).
    pub fn run_episode(
        &mut self,
        task: Task,
        seed: u64,
        mut policy: impl FnMut(&[f32]) -> Vec<f32>,
    ) -> Result<KickOutcome, TransportError> {
        let mut obs = vec![0.0f32; OBS_SIZE];
        self.begin(task, seed, &mut obs)?;
        loop {
            let action = policy(&obs);
            if let Some(outcome) = self.kick_cycle(&action, &mut obs)? {
                return Ok(outcome);
            }
        }
    }

    fn log_error(&mut self, message: &str) {
        // Rate-limited: the first few, then every 1000th.
        self.errors_logged += 1;
        if self.errors_logged <= 5 || self.errors_logged.is_multiple_of(1000) {
            tracing::error!(count = self.errors_logged, "kick episode: {message}");
        }
    }

    fn fail(&mut self, error: &TransportError) {
        self.counters.failed.store(true, Ordering::Relaxed);
        self.log_error(&error.to_string());
    }
}

impl Env for KickEnv {
    fn observation_size(&self) -> usize {
        OBS_SIZE
    }

    fn action_space(&self) -> ActionSpace {
        ActionSpace::Box {
            low: vec![-1.0; LEG_JOINTS],
            high: vec![1.0; LEG_JOINTS],
        }
    }

    fn reset(&mut self, rng: &mut EnvRng, obs: &mut [f32]) {
        let task = match self.source.next_task() {
            Ok(task) => task,
            Err(error) => {
                self.log_error(&format!("task source: {error}; the last task again"));
                self.task
            }
        };
        let seed = rng.random::<u64>();
        if let Err(error) = self.begin(task, seed, obs) {
            self.fail(&error);
            obs.iter_mut().for_each(|x| *x = 0.0);
        }
    }

    /// The task's grid cell, so the learner's episode summaries say which task each return was.
    fn episode_tag(&self) -> Option<u64> {
        Some(self.task.cell as u64)
    }

    /// The step that ends the kick also runs the stand phase (up to `episode_cycles - kick_cycles`
    /// simulated cycles): that many times a kick cycle, so the learner's workers start it first.
    fn next_step_cost(&self) -> f64 {
        if !self.defer && self.state.cycle + 1 >= self.settings.kick_cycles {
            f64::from(
                self.settings
                    .episode_cycles
                    .saturating_sub(self.state.cycle)
                    .max(1),
            )
        } else {
            1.0
        }
    }

    fn step(&mut self, action: Action<'_>, _rng: &mut EnvRng, obs: &mut [f32]) -> StepOutcome {
        self.steps += 1;
        let action = match action {
            Action::Continuous(a) => a,
            Action::Discrete(_) => &[],
        };
        let ended = match self.act(action) {
            Ok(ended) => ended,
            Err(error) => return self.step_outcome(Err(error)),
        };
        if let Some(fallen) = ended
            && self.defer
            && self.defer_finish(fallen)
        {
            // The ending gives the reward and the final observation; `obs` gets the next
            // episode's first observation at the reset that follows.
            return StepOutcome {
                reward: 0.0,
                terminated: true,
                truncated: false,
            };
        }
        let outcome = self.end_in_place(ended, obs);
        self.step_outcome(outcome)
    }

    fn take_deferred(&mut self) -> Option<Box<dyn Deferred>> {
        self.ending
            .take()
            .map(|ending| Box::new(ending) as Box<dyn Deferred>)
    }
}

impl KickEnv {
    fn step_outcome(
        &mut self,
        outcome: Result<Option<KickOutcome>, TransportError>,
    ) -> StepOutcome {
        match outcome {
            Ok(Some(outcome)) => StepOutcome {
                reward: outcome.reward,
                terminated: true,
                truncated: false,
            },
            Ok(None) => StepOutcome {
                reward: 0.0,
                terminated: false,
                truncated: false,
            },
            Err(error) => {
                self.fail(&error);
                StepOutcome {
                    reward: 0.0,
                    terminated: true,
                    truncated: false,
                }
            }
        }
    }
}

/// What an episode's cycles change, apart from the simulation: the last percept, what the agent
/// knows, and the cycles since the kick began (an environment's own, or an [`Ending`]'s).
#[derive(Default)]
struct EpisodeState {
    percept: KickPercept,
    observer: Observer,
    cycle: u32,
}

impl EpisodeState {
    /// The episode's cycles on `transport`.
    fn episode<'a>(
        &'a mut self,
        transport: &'a mut dyn KickTransport,
        counters: &'a KickCounters,
    ) -> Episode<'a> {
        Episode {
            transport,
            percept: &mut self.percept,
            observer: &mut self.observer,
            cycle: &mut self.cycle,
            counters,
        }
    }
}

/// An episode's cycles: its [`EpisodeState`], borrowed, and the simulation it runs in.
struct Episode<'a> {
    transport: &'a mut dyn KickTransport,
    percept: &'a mut KickPercept,
    observer: &'a mut Observer,
    /// Cycles since the kick began.
    cycle: &'a mut u32,
    counters: &'a KickCounters,
}

impl Episode<'_> {
    /// One simulated cycle with these leg speeds.
    fn cycle(&mut self, legs: &[f32; LEG_JOINTS]) -> Result<(), TransportError> {
        self.transport.cycle(legs, self.percept)?;
        self.observer.update(self.percept);
        *self.cycle += 1;
        self.counters.cycles.fetch_add(1, Ordering::Relaxed);
        Ok(())
    }

    /// Up to `budget` cycles of the stand phase; true when it is over (a fall, or `episode_cycles`).
    fn stand(
        &mut self,
        settings: &KickSettings,
        fell: &mut bool,
        budget: u32,
    ) -> Result<bool, TransportError> {
        let mut ran = 0u32;
        while !*fell && *self.cycle < settings.episode_cycles {
            if ran >= budget {
                return Ok(false);
            }
            let v = stand_velocities(
                self.observer.leg_angles(),
                self.observer.stand_pose(),
                settings.stand_gain,
                MAX_JOINT_SPEED,
            );
            self.cycle(&v)?;
            ran += 1;
            *fell = self.observer.fallen(settings.fall_up_z);
        }
        Ok(true)
    }

    /// How the episode ended, after the stand phase.
    fn outcome(
        &mut self,
        settings: &KickSettings,
        task: Task,
        fell: bool,
    ) -> Result<KickOutcome, TransportError> {
        let survived = if fell {
            self.cycle.saturating_sub(1)
        } else {
            settings.episode_cycles
        };
        let rest = self.transport.ball_rest()?;
        let d = miss(rest, task.distance, task.direction_deg);
        let reward = kick_reward(task.distance, d, survived, settings.episode_cycles);
        Ok(KickOutcome {
            task,
            rest,
            miss: d,
            survived,
            fell,
            reward,
        })
    }
}

/// An episode's end (stand phase, ball rest, reward) on the simulation it ran in, deferred by
/// [`KickEnv::defer_endings`]; it hands the transport back to its environment's spares when done.
struct Ending {
    transport: Option<Box<dyn KickTransport>>,
    state: EpisodeState,
    settings: KickSettings,
    task: Task,
    fell: bool,
    counters: Arc<KickCounters>,
    spares: Arc<Mutex<Vec<Box<dyn KickTransport>>>>,
    /// The episode's place in the run.
    order: EpisodeOrder,
}

impl Ending {
    /// Up to `budget` cycles; the outcome when the episode is over.
    fn run(&mut self, budget: u32) -> Result<Option<KickOutcome>, TransportError> {
        let Some(transport) = self.transport.as_mut() else {
            return Err(TransportError::Setup("the ending already ran".into()));
        };
        let mut episode = self.state.episode(transport.as_mut(), &self.counters);
        if !episode.stand(&self.settings, &mut self.fell, budget)? {
            return Ok(None);
        }
        episode
            .outcome(&self.settings, self.task, self.fell)
            .map(Some)
    }
}

impl Deferred for Ending {
    fn advance(&mut self, budget: u32) -> Option<DeferredOutcome> {
        let reward = match self.run(budget) {
            Ok(None) => return None,
            Ok(Some(outcome)) => {
                self.counters.push(self.order, outcome);
                outcome.reward
            }
            Err(error) => {
                // As a failed step in place: no reward, and the run stops.
                self.counters.failed.store(true, Ordering::Relaxed);
                tracing::error!("kick episode: {error}");
                0.0
            }
        };
        let mut final_obs = vec![0.0f32; OBS_SIZE];
        self.state.observer.write(
            &self.task,
            self.state.cycle,
            self.settings.kick_cycles,
            &mut final_obs,
        );
        if let (Some(transport), Ok(mut spares)) = (self.transport.take(), self.spares.lock()) {
            spares.push(transport);
        }
        Some(DeferredOutcome { reward, final_obs })
    }
}
