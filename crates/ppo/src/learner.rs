//! The PPO learner: collect a rollout from the vectorised environments, then run clipped-surrogate
//! minibatch updates on it. Every algorithmic detail is in this file, in the order it happens.

use crate::config::{ActionScaling, PpoConfig};
use crate::distribution::{
    categorical_entropy, categorical_log_prob, gaussian_entropy, gaussian_log_prob,
    sample_categorical, sample_gaussian,
};
use crate::env::{ActionSpace, Env};
use crate::gae::{GaeInput, compute_gae};
use crate::normalize::{ObsNormalizer, RewardScaler};
use crate::optim::{Adam, clip_grad_norm, l2_norm};
use crate::policy::{ActorCritic, Head, HostActor, NetSpec};
use crate::vec_env::{EpisodeSummary, VecEnv, VecEnvError};
use candle_core::{Device, Tensor};
use rand::SeedableRng;
use rand::seq::SliceRandom;
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};
use std::collections::VecDeque;
use std::sync::Arc;
use std::time::Instant;

/// How many finished episodes the running mean return averages over.
pub const RECENT_EPISODES: usize = 100;

/// Errors of the learner.
#[derive(Debug, thiserror::Error)]
pub enum PpoError {
    /// The configuration is unusable.
    #[error(transparent)]
    Config(#[from] crate::config::ConfigError),
    /// The environments failed.
    #[error(transparent)]
    Env(#[from] VecEnvError),
    /// A tensor operation failed.
    #[error("tensor operation failed: {0}")]
    Tensor(#[from] candle_core::Error),
    /// The thread pool for the update could not be started.
    #[error("cannot start the update thread pool: {0}")]
    ThreadPool(String),
    /// A call that the learner's mode does not allow (e.g. `iterate` on an ask/tell learner, `tell`
    /// without an `ask`, or a slice of the wrong length).
    #[error("{0}")]
    Usage(String),
    /// The number of environments given differs from the configuration's `n_envs`.
    #[error("the configuration asks for {expected} environments, {got} were given")]
    EnvCount {
        /// `n_envs` of the configuration.
        expected: usize,
        /// Environments supplied.
        got: usize,
    },
}

/// Progress counters, saved in checkpoints so that a resumed run continues its curve.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct Counters {
    /// Environment steps taken so far (over all environments).
    pub global_step: u64,
    /// Rollout/update iterations completed.
    pub iteration: u64,
    /// Episodes finished.
    pub episodes: u64,
}

/// What one iteration did and measured.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct IterationStats {
    /// Counters after the iteration.
    pub counters: Counters,
    /// Mean undiscounted return of the last [`RECENT_EPISODES`] finished episodes (None before the first).
    pub mean_return: Option<f64>,
    /// Mean length of the same episodes.
    pub mean_length: Option<f64>,
    /// Clipped-surrogate policy loss, averaged over minibatches.
    pub policy_loss: f64,
    /// Value loss (with the 0.5 factor), averaged over minibatches.
    pub value_loss: f64,
    /// Policy entropy, averaged over minibatches.
    pub entropy: f64,
    /// Approximate KL divergence `mean((r - 1) - ln r)`, averaged over minibatches.
    pub approx_kl: f64,
    /// Fraction of samples whose ratio left the clipping range, averaged over minibatches.
    pub clip_fraction: f64,
    /// `1 - Var(returns - values) / Var(returns)` over the rollout.
    pub explained_variance: f64,
    /// Learning rate used in this iteration.
    pub learning_rate: f64,
    /// Largest `|ratio - 1|` on the first minibatch of the first epoch (0 when the bookkeeping is right).
    pub first_minibatch_ratio_deviation: f64,
    /// Mean global gradient norm before clipping.
    pub grad_norm: f64,
    /// Largest global gradient norm after clipping.
    pub max_clipped_grad_norm: f64,
    /// Wall time spent collecting the rollout.
    pub acting_seconds: f64,
    /// Wall time spent in the update (with `overlap_update`: only the part of the update that outlasted
    /// the rollout it overlapped, so that acting plus learning is the iteration's wall time).
    pub learning_seconds: f64,
    /// Wall time of the update itself, overlapped or not.
    pub update_seconds: f64,
}

impl IterationStats {
    /// Environment steps per second of wall time in this iteration (acting plus learning).
    pub fn steps_per_second(&self, batch: usize) -> f64 {
        batch as f64 / (self.acting_seconds + self.learning_seconds).max(1e-12)
    }
}

/// The saved random stream of the learner (sampling and shuffling).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RngState {
    /// The 32-byte ChaCha seed.
    pub seed: Vec<u8>,
    /// The stream number.
    pub stream: u64,
    /// The position in the stream, as a decimal string (it is 128 bits wide).
    pub word_pos: String,
}

impl RngState {
    /// Captures a generator's state.
    pub fn capture(rng: &ChaCha8Rng) -> Self {
        Self {
            seed: rng.get_seed().to_vec(),
            stream: rng.get_stream(),
            word_pos: rng.get_word_pos().to_string(),
        }
    }

    /// Rebuilds the generator; None if the state is malformed.
    pub fn restore(&self) -> Option<ChaCha8Rng> {
        let seed: [u8; 32] = self.seed.as_slice().try_into().ok()?;
        let mut rng = ChaCha8Rng::from_seed(seed);
        rng.set_stream(self.stream);
        rng.set_word_pos(self.word_pos.parse().ok()?);
        Some(rng)
    }
}

/// Everything a checkpoint restores besides the environments.
#[derive(Debug, Clone)]
pub struct LearnerState {
    /// The configuration of the run.
    pub config: PpoConfig,
    /// Progress counters.
    pub counters: Counters,
    /// The learner's random stream.
    pub rng: RngState,
    /// Observation statistics, if normalising.
    pub obs_norm: Option<ObsNormalizer>,
    /// Return statistics, if scaling rewards.
    pub reward_scaler: Option<RewardScaler>,
    /// Returns of the most recent episodes (for the running mean).
    pub recent_returns: Vec<f64>,
    /// Lengths of the most recent episodes.
    pub recent_lengths: Vec<f64>,
    /// Flat network parameters.
    pub params: Vec<f32>,
    /// Optimiser state.
    pub adam: Adam,
    /// An ask/tell learner's rollout in progress (None for a learner over environments, whose checkpoints
    /// fall between iterations).
    pub pending: Option<PendingRollout>,
}

/// The part-collected rollout of an ask/tell learner, saved so that a resumed run continues exactly.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PendingRollout {
    rollout: Rollout,
    awaiting_tell: bool,
    episodes: Vec<(f64, u32)>,
}

/// One rollout's storage, step-major (`index = t * n_envs + env`).
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
struct Rollout {
    obs: Vec<f32>,
    actions: Vec<f32>,
    rewards: Vec<f32>,
    terminated: Vec<bool>,
    done: Vec<bool>,
    /// (transition index, normalised final observation) for every transition that ended an episode.
    final_obs: Vec<(usize, Vec<f32>)>,
}

/// Minibatch losses and diagnostics pulled back to the host.
struct MinibatchStats {
    policy_loss: f64,
    value_loss: f64,
    entropy: f64,
    approx_kl: f64,
    clip_fraction: f64,
    max_ratio_deviation: f64,
}

/// How a learner gets its transitions.
enum Stepper {
    /// It steps its own vectorised environments ([`Ppo::iterate`]).
    Envs(VecEnv),
    /// The caller steps the environments and drives the learner one decision at a time ([`Ppo::ask`],
    /// [`Ppo::tell`]).
    External(External),
}

/// The bookkeeping of an ask/tell learner.
#[derive(Default)]
struct External {
    rollout: Rollout,
    /// An `ask` has handed out actions whose outcome has not been told yet.
    awaiting_tell: bool,
    /// The running (return, length) of each environment's current episode.
    episodes: Vec<(f64, u32)>,
    /// When the current rollout's first `ask` came (for the acting time of its iteration).
    since: Option<Instant>,
}

/// What [`Ppo::ask`] returns.
#[derive(Debug, Clone, PartialEq)]
pub struct Asked {
    /// One action per environment, `n_envs x action_len`, ready for the environments (clipped and scaled
    /// as configured; a discrete choice as its index).
    pub actions: Vec<f32>,
    /// The update this call ran first because the rollout was complete, if it did.
    pub update: Option<IterationStats>,
}

/// The outcome of one environment's step, told to an ask/tell learner.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Feedback<'a> {
    /// The reward of the transition.
    pub reward: f64,
    /// The episode reached a terminal state (no bootstrapping past it).
    pub terminated: bool,
    /// The episode was cut short from outside; the learner bootstraps from `final_obs`.
    pub truncated: bool,
    /// The raw last observation of a truncated episode (the next `ask` brings the new episode's first).
    pub final_obs: Option<&'a [f32]>,
}

/// A PPO learner: over its own vectorised environments ([`Ppo::new`], [`Ppo::iterate`]) or driven one
/// decision at a time by a caller that steps the environments itself ([`Ppo::external`], [`Ppo::ask`],
/// [`Ppo::tell`]). Both run the same sampling, bookkeeping and update.
pub struct Ppo {
    config: PpoConfig,
    net: ActorCritic,
    adam: Adam,
    stepper: Stepper,
    obs_size: usize,
    action_space: ActionSpace,
    obs_norm: Option<ObsNormalizer>,
    reward_scaler: Option<RewardScaler>,
    rng: ChaCha8Rng,
    counters: Counters,
    /// Current observations, normalised if normalisation is on.
    obs: Vec<f32>,
    recent: VecDeque<(f64, f64)>,
    /// The pool candle's matrix products run on during updates (`compute_threads` threads).
    pool: Arc<rayon::ThreadPool>,
    /// With `overlap_update`: the rollout collected last, whose update runs during the next rollout.
    waiting: Option<Waiting>,
}

/// A collected rollout waiting for its update (`overlap_update`).
struct Waiting {
    rollout: Rollout,
    /// The (normalised) observations after its last step, to bootstrap from.
    next_obs: Vec<f32>,
}

/// The acting side of a learner: everything collecting transitions reads and changes (the policy it
/// acts with is handed in, so that an update may change the networks meanwhile).
struct Acting<'a> {
    config: &'a PpoConfig,
    action_space: &'a ActionSpace,
    obs_size: usize,
    rng: &'a mut ChaCha8Rng,
    obs_norm: &'a mut Option<ObsNormalizer>,
    reward_scaler: &'a mut Option<RewardScaler>,
    counters: &'a mut Counters,
    recent: &'a mut VecDeque<(f64, f64)>,
    /// Current observations, normalised if normalisation is on.
    obs: &'a mut Vec<f32>,
}

/// The learning side of a learner: the networks and the optimiser an update changes.
struct Learning<'a> {
    config: &'a PpoConfig,
    action_space: &'a ActionSpace,
    obs_size: usize,
    net: &'a mut ActorCritic,
    adam: &'a mut Adam,
}

/// A learner's fields split into the parts that may run side by side.
struct Parts<'a> {
    acting: Acting<'a>,
    learning: Learning<'a>,
    stepper: &'a mut Stepper,
    pool: &'a rayon::ThreadPool,
}

/// The shuffling stream of the update at `iteration` with `overlap_update` (the sampling stream is busy
/// with the next rollout meanwhile, so the update draws from a stream of its own).
fn overlap_update_rng(seed: u64, iteration: u64) -> ChaCha8Rng {
    let mut rng = ChaCha8Rng::seed_from_u64(seed ^ iteration.wrapping_mul(0xD1B5_4A32_D192_ED03));
    rng.set_stream(u64::MAX);
    rng
}

/// The seed of the environments' streams for a run (re)started at `iteration`.
fn env_seed(seed: u64, iteration: u64) -> u64 {
    seed ^ iteration.wrapping_mul(0x9E37_79B9_7F4A_7C15)
}

impl Ppo {
    /// A fresh learner for `config` over `envs` (`config.n_envs` of them).
    pub fn new<E: Env + 'static>(config: PpoConfig, envs: Vec<E>) -> Result<Self, PpoError> {
        config.validate()?;
        if envs.len() != config.n_envs {
            return Err(PpoError::EnvCount {
                expected: config.n_envs,
                got: envs.len(),
            });
        }
        let obs_dim = envs[0].observation_size();
        let action_space = envs[0].action_space();
        let (envs, raw_obs) = VecEnv::new(envs, config.env_threads, env_seed(config.seed, 0))?;
        let mut ppo = Self::build(config, obs_dim, action_space, Stepper::Envs(envs))?;
        ppo.parts().acting.observe_into(raw_obs);
        Ok(ppo)
    }

    /// A fresh ask/tell learner for `config.n_envs` environments that the caller steps: observations of
    /// `obs_size` values, actions from `action_space`.
    pub fn external(
        config: PpoConfig,
        obs_size: usize,
        action_space: ActionSpace,
    ) -> Result<Self, PpoError> {
        config.validate()?;
        if obs_size == 0 || action_space.action_len() == 0 {
            return Err(VecEnvError::EmptySpace.into());
        }
        let external = External {
            episodes: vec![(0.0, 0); config.n_envs],
            ..External::default()
        };
        Self::build(config, obs_size, action_space, Stepper::External(external))
    }

    fn build(
        config: PpoConfig,
        obs_dim: usize,
        action_space: ActionSpace,
        stepper: Stepper,
    ) -> Result<Self, PpoError> {
        let head = match action_space {
            ActionSpace::Box { .. } => Head::Gaussian,
            ActionSpace::Discrete(_) => Head::Categorical,
        };
        let spec = NetSpec {
            obs_dim,
            hidden: config.hidden_sizes.clone(),
            outputs: action_space.policy_outputs(),
            head,
        };
        let mut rng = ChaCha8Rng::seed_from_u64(config.seed);
        let mut net = ActorCritic::new(spec, config.init_log_std as f32, &mut rng)?;
        if let Some([lo, hi]) = config.log_std_range {
            net.clamp_log_std(lo as f32, hi as f32)?;
        }
        let adam = Adam::new(net.params().len(), config.adam_eps);
        let obs_norm = config
            .norm_obs
            .then(|| ObsNormalizer::new(obs_dim, config.clip_obs));
        let reward_scaler = config
            .norm_reward
            .then(|| RewardScaler::new(config.n_envs, config.gamma, config.clip_reward));
        if config.compute_threads == 1 {
            // candle asks gemm for as many threads as RAYON_NUM_THREADS (default: every core) and gemm
            // splits any product above its size threshold; raising the threshold keeps every product on
            // the calling thread. This setting is process-wide.
            gemm_common::gemm::set_threading_threshold(usize::MAX);
        }
        // The exact update computes the policy's and the value network's halves of each minibatch side by
        // side (they share no weights), so its pool has a second thread even with one compute thread: the
        // environment threads are idle meanwhile. The overlapped update runs beside the environments and
        // keeps to `compute_threads`.
        let update_threads = if config.overlap_update {
            config.compute_threads
        } else {
            config.compute_threads.max(2)
        };
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(update_threads)
            .thread_name(|i| format!("ppo-compute-{i}"))
            .build()
            .map_err(|e| PpoError::ThreadPool(e.to_string()))?;
        Ok(Self {
            config,
            net,
            adam,
            stepper,
            obs_size: obs_dim,
            action_space,
            obs_norm,
            reward_scaler,
            rng,
            counters: Counters::default(),
            obs: Vec::new(),
            recent: VecDeque::new(),
            pool: Arc::new(pool),
            waiting: None,
        })
    }

    /// Rebuilds a learner from a saved state over fresh `envs`. The environments start new episodes from a
    /// stream derived from the seed and the saved iteration, so a resumed run is itself reproducible.
    pub fn from_state<E: Env + 'static>(
        state: LearnerState,
        envs: Vec<E>,
    ) -> Result<Self, PpoError> {
        let mut ppo = Self::new(state.config.clone(), envs)?;
        if state.pending.is_some() {
            return Err(PpoError::Usage(
                "this checkpoint holds an ask/tell learner's rollout: load it with Ppo::external_from_state"
                    .into(),
            ));
        }
        ppo.restore_common(state)?;
        let Stepper::Envs(envs) = &mut ppo.stepper else {
            unreachable!("Ppo::new builds a learner over environments")
        };
        let mut obs = envs.reset(env_seed(ppo.config.seed, ppo.counters.iteration))?;
        if let Some(scaler) = &mut ppo.reward_scaler {
            scaler.returns.iter_mut().for_each(|r| *r = 0.0);
        }
        // Normalise with the restored statistics without adding these first observations to them, so that a
        // checkpoint loaded and saved again carries the same statistics.
        if let Some(norm) = &ppo.obs_norm {
            norm.normalize(&mut obs);
        }
        ppo.obs = obs;
        Ok(ppo)
    }

    /// Rebuilds an ask/tell learner from a saved state, with its rollout in progress: the calls that
    /// follow continue exactly as they would have without the save.
    pub fn external_from_state(
        state: LearnerState,
        obs_size: usize,
        action_space: ActionSpace,
    ) -> Result<Self, PpoError> {
        let mut ppo = Self::external(state.config.clone(), obs_size, action_space)?;
        let pending = state.pending.clone();
        ppo.restore_common(state)?;
        if let (Some(p), Stepper::External(ext)) = (pending, &mut ppo.stepper) {
            if p.episodes.len() != ppo.config.n_envs {
                return Err(PpoError::Usage(
                    "the saved rollout is for a different number of environments".into(),
                ));
            }
            ext.rollout = p.rollout;
            ext.awaiting_tell = p.awaiting_tell;
            ext.episodes = p.episodes;
        }
        Ok(ppo)
    }

    /// Restores weights, optimiser, random stream, counters and statistics from `state`.
    fn restore_common(&mut self, state: LearnerState) -> Result<(), PpoError> {
        let ppo = self;
        if state.params.len() != ppo.net.params().len()
            || state.adam.m.len() != state.params.len()
            || state.adam.v.len() != state.params.len()
        {
            return Err(PpoError::Tensor(candle_core::Error::Msg(
                "checkpoint parameters do not fit this network".into(),
            )));
        }
        ppo.net.set_params(&state.params)?;
        ppo.adam = state.adam;
        ppo.rng = state
            .rng
            .restore()
            .ok_or_else(|| candle_core::Error::Msg("malformed RNG state in checkpoint".into()))?;
        ppo.counters = state.counters;
        ppo.obs_norm = state.obs_norm;
        ppo.reward_scaler = state.reward_scaler;
        ppo.recent = state
            .recent_returns
            .into_iter()
            .zip(state.recent_lengths)
            .collect();
        Ok(())
    }

    /// A snapshot of everything a checkpoint needs.
    pub fn state(&self) -> LearnerState {
        LearnerState {
            config: self.config.clone(),
            counters: self.counters,
            rng: RngState::capture(&self.rng),
            obs_norm: self.obs_norm.clone(),
            reward_scaler: self.reward_scaler.clone(),
            recent_returns: self.recent.iter().map(|r| r.0).collect(),
            recent_lengths: self.recent.iter().map(|r| r.1).collect(),
            params: self.net.params().to_vec(),
            adam: self.adam.clone(),
            pending: match &self.stepper {
                Stepper::Envs(_) => None,
                Stepper::External(ext) => Some(PendingRollout {
                    rollout: ext.rollout.clone(),
                    awaiting_tell: ext.awaiting_tell,
                    episodes: ext.episodes.clone(),
                }),
            },
        }
    }

    /// The configuration.
    pub fn config(&self) -> &PpoConfig {
        &self.config
    }

    /// Progress counters.
    pub fn counters(&self) -> Counters {
        self.counters
    }

    /// The networks.
    pub fn net(&self) -> &ActorCritic {
        &self.net
    }

    /// Observation normaliser, if on.
    pub fn obs_normalizer(&self) -> Option<&ObsNormalizer> {
        self.obs_norm.as_ref()
    }

    /// Mean return of the last [`RECENT_EPISODES`] finished episodes.
    pub fn mean_recent_return(&self) -> Option<f64> {
        (!self.recent.is_empty())
            .then(|| self.recent.iter().map(|r| r.0).sum::<f64>() / self.recent.len() as f64)
    }

    /// Number of finished episodes in the running-mean window (at most [`RECENT_EPISODES`]).
    pub fn recent_episode_count(&self) -> usize {
        self.recent.len()
    }

    /// Whether the step budget is used up.
    pub fn finished(&self) -> bool {
        self.counters.global_step >= self.config.total_timesteps
    }

    /// Deterministic actions for raw observations (`rows x obs_dim`): the Gaussian mean clipped to the
    /// bounds, or the most likely choice. Uses the saved normaliser statistics without updating them.
    pub fn act_deterministic(&self, raw_obs: &[f32]) -> Vec<f32> {
        let mut obs = raw_obs.to_vec();
        if let Some(norm) = &self.obs_norm {
            norm.normalize(&mut obs);
        }
        let mut out = Vec::new();
        self.policy_output_host(&obs, &mut out);
        match &self.action_space {
            ActionSpace::Box { low, high } => {
                for row in out.chunks_exact_mut(low.len()) {
                    to_env_action(self.config.action_scaling, low, high, row);
                }
                out
            }
            ActionSpace::Discrete(n) => out
                .chunks_exact(*n)
                .map(|row| {
                    row.iter()
                        .enumerate()
                        .fold(
                            (0, f32::NEG_INFINITY),
                            |b, (i, &v)| if v > b.1 { (i, v) } else { b },
                        )
                        .0 as f32
                })
                .collect(),
        }
    }

    /// The learning rate of the coming iteration (linear decay to 0 over the budget when annealing).
    fn learning_rate(&self) -> f64 {
        if !self.config.anneal_lr {
            return self.config.learning_rate;
        }
        let total = self.config.num_iterations().max(1) as f64;
        let frac = 1.0 - self.counters.iteration as f64 / total;
        self.config.learning_rate * frac.max(0.0)
    }

    /// The policy network's output for (normalised) observations: Gaussian means (after `tanh` when so
    /// configured) or logits.
    fn policy_output_host(&self, obs: &[f32], out: &mut Vec<f32>) {
        policy_output(
            &self.net,
            squashes_mean(&self.config, &self.action_space),
            obs,
            out,
        );
    }

    /// The learner's fields, split into the parts that can work side by side.
    fn parts(&mut self) -> Parts<'_> {
        let Ppo {
            config,
            net,
            adam,
            stepper,
            obs_size,
            action_space,
            obs_norm,
            reward_scaler,
            rng,
            counters,
            obs,
            recent,
            pool,
            ..
        } = self;
        let (config, action_space, obs_size) = (&*config, &*action_space, *obs_size);
        Parts {
            acting: Acting {
                config,
                action_space,
                obs_size,
                rng,
                obs_norm,
                reward_scaler,
                counters,
                recent,
                obs,
            },
            learning: Learning {
                config,
                action_space,
                obs_size,
                net,
                adam,
            },
            stepper,
            pool,
        }
    }

    /// Collects one rollout from the learner's environments and updates the networks on it. With
    /// `overlap_update`, the update of the previous rollout runs on its own thread while this one is
    /// collected with the weights from before that update (one iteration of policy lag); the first call
    /// collects a rollout first without overlap. The statistics are those of the update that ran.
    pub fn iterate(&mut self) -> Result<IterationStats, PpoError> {
        if !matches!(self.stepper, Stepper::Envs(_)) {
            return Err(PpoError::Usage(
                "iterate needs a learner over environments (this one is ask/tell)".into(),
            ));
        }
        if self.config.overlap_update {
            return self.iterate_overlapped();
        }
        let started = Instant::now();
        let rollout = self.collect_from_envs()?;
        self.run_update(rollout, started.elapsed().as_secs_f64())
    }

    /// One rollout from the learner's environments with the current weights (`iterate` checked that
    /// the learner has environments).
    fn collect_from_envs(&mut self) -> Result<Rollout, PpoError> {
        let Parts {
            mut acting,
            learning,
            stepper,
            ..
        } = self.parts();
        let Stepper::Envs(envs) = stepper else {
            unreachable!("checked by iterate")
        };
        acting.collect_rollout(envs, &*learning.net)
    }

    fn iterate_overlapped(&mut self) -> Result<IterationStats, PpoError> {
        let started = Instant::now();
        if self.waiting.is_none() {
            let rollout = self.collect_from_envs()?;
            self.waiting = Some(Waiting {
                rollout,
                next_obs: self.obs.clone(),
            });
        }
        let Some(waiting) = self.waiting.take() else {
            unreachable!("filled above")
        };
        let lr = self.learning_rate();
        let mut shuffle = overlap_update_rng(self.config.seed, self.counters.iteration);
        // The rollout that overlaps the update acts with the weights from before it.
        let policy = self.net.actor_snapshot();
        let Parts {
            mut acting,
            mut learning,
            stepper,
            pool,
        } = self.parts();
        let Stepper::Envs(envs) = stepper else {
            unreachable!("checked by iterate")
        };
        let (collected, learned, acting_seconds) = std::thread::scope(|scope| {
            let update = std::thread::Builder::new()
                .name("ppo-update".into())
                .spawn_scoped(scope, || {
                    let t = Instant::now();
                    let stats = pool.install(|| {
                        learning.update(&waiting.rollout, &waiting.next_obs, lr, &mut shuffle)
                    });
                    (stats, t.elapsed().as_secs_f64())
                });
            let update = match update {
                Ok(handle) => handle,
                Err(e) => return (None, Err(PpoError::ThreadPool(e.to_string())), 0.0),
            };
            let collected = acting.collect_rollout(envs, &policy);
            let acting_seconds = started.elapsed().as_secs_f64();
            let learned = match update.join() {
                Ok((Ok(stats), seconds)) => Ok((stats, seconds)),
                Ok((Err(e), _)) => Err(e),
                Err(_) => Err(PpoError::ThreadPool("the update thread panicked".into())),
            };
            (Some(collected), learned, acting_seconds)
        });
        let (mut stats, update_seconds) = learned?;
        let rollout = collected.ok_or_else(|| PpoError::ThreadPool("no rollout".into()))??;
        self.waiting = Some(Waiting {
            rollout,
            next_obs: self.obs.clone(),
        });
        stats.acting_seconds = acting_seconds;
        stats.learning_seconds = (started.elapsed().as_secs_f64() - acting_seconds).max(0.0);
        stats.update_seconds = update_seconds;
        Ok(self.count_update(stats))
    }

    /// The actions for the environments' current raw observations (`n_envs x obs_size`), sampled from the
    /// policy. When the rollout is complete (`n_steps` told transitions), it first runs the update, using
    /// these observations to bootstrap, and returns its statistics too. Every `ask` must be followed by a
    /// [`Ppo::tell`] before the next. (`overlap_update` does not apply: ask/tell is always exact.)
    pub fn ask(&mut self, raw_obs: &[f32]) -> Result<Asked, PpoError> {
        let expected = self.config.n_envs * self.obs_size;
        let Stepper::External(ext) = &mut self.stepper else {
            return Err(PpoError::Usage(
                "ask/tell needs a learner built with Ppo::external".into(),
            ));
        };
        if ext.awaiting_tell {
            return Err(PpoError::Usage(
                "ask called twice: tell the outcome of the last actions first".into(),
            ));
        }
        if raw_obs.len() != expected {
            return Err(PpoError::Usage(format!(
                "ask expects {expected} observation values, got {}",
                raw_obs.len()
            )));
        }
        let full = ext.rollout.rewards.len() >= self.config.batch_size();
        let since = *ext.since.get_or_insert_with(Instant::now);
        if full {
            ext.since = Some(Instant::now());
        }
        let mut rollout = std::mem::take(&mut ext.rollout);
        self.parts().acting.observe_into(raw_obs.to_vec());
        let update = if full {
            let complete = std::mem::take(&mut rollout);
            Some(self.run_update(complete, since.elapsed().as_secs_f64())?)
        } else {
            None
        };
        let mut actions = vec![0.0f32; self.config.n_envs * self.action_space.action_len()];
        let Parts {
            mut acting,
            learning,
            stepper,
            ..
        } = self.parts();
        acting.sample_actions(&*learning.net, &mut rollout, &mut actions);
        if let Stepper::External(ext) = stepper {
            ext.rollout = rollout;
            ext.awaiting_tell = true;
        }
        Ok(Asked { actions, update })
    }

    /// The outcome of the last [`Ppo::ask`]'s actions, one [`Feedback`] per environment. An environment
    /// whose episode ended starts its next one at the next `ask`.
    pub fn tell(&mut self, feedback: &[Feedback<'_>]) -> Result<(), PpoError> {
        let n_envs = self.config.n_envs;
        let obs_size = self.obs_size;
        let Stepper::External(ext) = &mut self.stepper else {
            return Err(PpoError::Usage(
                "ask/tell needs a learner built with Ppo::external".into(),
            ));
        };
        if !ext.awaiting_tell {
            return Err(PpoError::Usage("tell called without an ask".into()));
        }
        if feedback.len() != n_envs {
            return Err(PpoError::Usage(format!(
                "tell expects {n_envs} outcomes, got {}",
                feedback.len()
            )));
        }
        if feedback
            .iter()
            .any(|f| f.final_obs.is_some_and(|o| o.len() != obs_size))
        {
            return Err(PpoError::Usage(format!(
                "a final observation must have {obs_size} values"
            )));
        }
        let mut episodes = Vec::new();
        for (env, (f, acc)) in feedback.iter().zip(&mut ext.episodes).enumerate() {
            acc.0 += f.reward;
            acc.1 += 1;
            if f.terminated || f.truncated {
                episodes.push(EpisodeSummary {
                    env,
                    total_reward: acc.0,
                    length: acc.1,
                    tag: None,
                });
                *acc = (0.0, 0);
            }
        }
        let mut rollout = std::mem::take(&mut ext.rollout);
        ext.awaiting_tell = false;
        let rewards = feedback.iter().map(|f| f.reward).collect();
        let terminated: Vec<bool> = feedback.iter().map(|f| f.terminated).collect();
        let truncated: Vec<bool> = feedback.iter().map(|f| f.truncated).collect();
        // A terminated episode never bootstraps, so only a truncated one's last observation matters.
        let final_obs = feedback
            .iter()
            .map(|f| {
                (f.terminated || f.truncated).then(|| {
                    f.final_obs
                        .map_or_else(|| vec![0.0; obs_size], <[f32]>::to_vec)
                })
            })
            .collect();
        let mut acting = self.parts().acting;
        acting.record_transition(&mut rollout, rewards, &terminated, &truncated, final_obs);
        acting.record_episodes(&episodes);
        if let Stepper::External(ext) = &mut self.stepper {
            ext.rollout = rollout;
        }
        Ok(())
    }

    /// Updates the networks on a complete rollout (bootstrapping from the current observations) and counts
    /// the iteration.
    fn run_update(
        &mut self,
        rollout: Rollout,
        acting_seconds: f64,
    ) -> Result<IterationStats, PpoError> {
        let learn_start = Instant::now();
        let lr = self.learning_rate();
        // candle's gemm splits work with rayon over the current pool; inside this pool it uses exactly
        // `compute_threads` threads (with 1, it runs in place).
        let Parts {
            acting,
            mut learning,
            pool,
            ..
        } = self.parts();
        let (next_obs, rng) = (&*acting.obs, acting.rng);
        let mut stats = pool.install(|| learning.update(&rollout, next_obs, lr, rng))?;
        stats.learning_seconds = learn_start.elapsed().as_secs_f64();
        stats.update_seconds = stats.learning_seconds;
        stats.acting_seconds = acting_seconds;
        Ok(self.count_update(stats))
    }

    /// Counts a finished update and completes its statistics.
    fn count_update(&mut self, mut stats: IterationStats) -> IterationStats {
        self.counters.iteration += 1;
        stats.counters = self.counters;
        stats.mean_return = self.mean_recent_return();
        stats.mean_length = (!self.recent.is_empty())
            .then(|| self.recent.iter().map(|r| r.1).sum::<f64>() / self.recent.len() as f64);
        stats
    }
}

/// Whether box-action means are squashed by tanh.
fn squashes_mean(config: &PpoConfig, action_space: &ActionSpace) -> bool {
    config.action_scaling == ActionScaling::Tanh && matches!(action_space, ActionSpace::Box { .. })
}

/// The policy's output for (normalised) observations: Gaussian means (after `tanh` when `squash`) or
/// logits.
fn policy_output<P: HostActor + ?Sized>(policy: &P, squash: bool, obs: &[f32], out: &mut Vec<f32>) {
    policy.forward(obs, out);
    if squash {
        out.iter_mut().for_each(|m| *m = m.tanh());
    }
}

impl Acting<'_> {
    /// Updates the observation statistics with a batch of raw observations and makes them, normalised,
    /// the current observations.
    fn observe_into(&mut self, mut raw: Vec<f32>) {
        if let Some(norm) = self.obs_norm.as_mut() {
            norm.update(&raw);
            norm.normalize(&mut raw);
        }
        *self.obs = raw;
    }

    fn collect_rollout<P: HostActor + ?Sized>(
        &mut self,
        envs: &mut VecEnv,
        policy: &P,
    ) -> Result<Rollout, PpoError> {
        let n_envs = self.config.n_envs;
        let obs_dim = self.obs_size;
        let action_len = self.action_space.action_len();
        let batch = self.config.batch_size();
        let mut r = Rollout {
            obs: Vec::with_capacity(batch * obs_dim),
            actions: Vec::with_capacity(batch * action_len),
            rewards: Vec::with_capacity(batch),
            terminated: Vec::with_capacity(batch),
            done: Vec::with_capacity(batch),
            final_obs: Vec::new(),
        };
        let mut env_actions = vec![0.0f32; n_envs * action_len];
        // Rewards, ends and finished episodes of each step, recorded after the rollout's deferred steps
        // are settled (the reward scaler and the episode statistics take them in step order).
        let mut steps = Vec::with_capacity(self.config.n_steps);
        for _ in 0..self.config.n_steps {
            self.sample_actions(policy, &mut r, &mut env_actions);
            let step = envs.step(&env_actions)?;
            let done = self.record_step(&mut r, &step.terminated, &step.truncated, step.final_obs);
            steps.push((step.rewards, done, step.episodes));
            self.observe_into(step.obs);
        }
        let settled = envs.settle()?;
        for s in settled {
            let (rewards, _, episodes) = steps.get_mut(s.step).ok_or(VecEnvError::WorkerGone)?;
            *rewards.get_mut(s.env).ok_or(VecEnvError::WorkerGone)? = s.reward;
            episodes.push(s.episode);
            // A deferred step ended its episode: its final observation is normalised now, with the
            // statistics at the end of the rollout (only a truncated episode's final observation is
            // bootstrapped from, and a deferring environment's episodes end by termination).
            let mut f = s.final_obs;
            if let Some(norm) = self.obs_norm.as_ref() {
                norm.normalize(&mut f);
            }
            r.final_obs.push((s.step * n_envs + s.env, f));
        }
        // Stable: the final observations in transition order, as if none had been deferred.
        r.final_obs.sort_by_key(|(i, _)| *i);
        for (mut rewards, done, mut episodes) in steps {
            if let Some(scaler) = self.reward_scaler.as_mut() {
                scaler.scale(&mut rewards, &done);
            }
            r.rewards.extend(rewards.iter().map(|&x| x as f32));
            episodes.sort_by_key(|e| e.env);
            self.record_episodes(&episodes);
        }
        Ok(r)
    }

    /// Stores one step of every environment in the rollout except its rewards (final observations
    /// normalised), counts the steps, and returns which environments' episodes ended.
    fn record_step(
        &mut self,
        r: &mut Rollout,
        terminated: &[bool],
        truncated: &[bool],
        final_obs: Vec<Option<Vec<f32>>>,
    ) -> Vec<bool> {
        let done: Vec<bool> = terminated
            .iter()
            .zip(truncated)
            .map(|(a, b)| *a || *b)
            .collect();
        let base = r.terminated.len();
        for (e, final_obs) in final_obs.into_iter().enumerate() {
            if let Some(mut f) = final_obs {
                if let Some(norm) = self.obs_norm.as_ref() {
                    norm.normalize(&mut f);
                }
                r.final_obs.push((base + e, f));
            }
        }
        r.terminated.extend_from_slice(terminated);
        r.done.extend_from_slice(&done);
        self.counters.global_step += self.config.n_envs as u64;
        done
    }

    /// Samples one action per environment for the current observations: the policy's own sample (what its
    /// log-probability refers to) goes into the rollout, the environments' version into `env_actions`.
    fn sample_actions<P: HostActor + ?Sized>(
        &mut self,
        policy: &P,
        r: &mut Rollout,
        env_actions: &mut [f32],
    ) {
        let action_len = self.action_space.action_len();
        let outputs = self.action_space.policy_outputs();
        // One batched forward over all environments.
        let mut policy_out = Vec::with_capacity(self.config.n_envs * outputs);
        policy_output(
            policy,
            squashes_mean(self.config, self.action_space),
            self.obs,
            &mut policy_out,
        );
        r.obs.extend_from_slice(self.obs);
        let log_std = policy.log_std();
        for (e, row) in policy_out.chunks_exact(outputs).enumerate() {
            let out = &mut env_actions[e * action_len..(e + 1) * action_len];
            match self.action_space {
                ActionSpace::Box { low, high } => {
                    sample_gaussian(row, log_std, &mut *self.rng, out);
                    r.actions.extend_from_slice(out);
                    to_env_action(self.config.action_scaling, low, high, out);
                }
                ActionSpace::Discrete(_) => {
                    out[0] = sample_categorical(row, &mut *self.rng) as f32;
                    r.actions.push(out[0]);
                }
            }
        }
    }

    /// Stores one step of every environment in the rollout (rewards scaled if configured, final
    /// observations normalised) and counts the steps.
    fn record_transition(
        &mut self,
        r: &mut Rollout,
        mut rewards: Vec<f64>,
        terminated: &[bool],
        truncated: &[bool],
        final_obs: Vec<Option<Vec<f32>>>,
    ) {
        let done: Vec<bool> = terminated
            .iter()
            .zip(truncated)
            .map(|(a, b)| *a || *b)
            .collect();
        if let Some(scaler) = self.reward_scaler.as_mut() {
            scaler.scale(&mut rewards, &done);
        }
        let base = r.rewards.len();
        for (e, final_obs) in final_obs.into_iter().enumerate() {
            if let Some(mut f) = final_obs {
                if let Some(norm) = self.obs_norm.as_ref() {
                    norm.normalize(&mut f);
                }
                r.final_obs.push((base + e, f));
            }
        }
        r.rewards.extend(rewards.iter().map(|&x| x as f32));
        r.terminated.extend_from_slice(terminated);
        r.done.extend_from_slice(&done);
        self.counters.global_step += self.config.n_envs as u64;
    }

    fn record_episodes(&mut self, episodes: &[EpisodeSummary]) {
        for ep in episodes {
            self.counters.episodes += 1;
            self.recent
                .push_back((ep.total_reward, f64::from(ep.length)));
            if self.recent.len() > RECENT_EPISODES {
                self.recent.pop_front();
            }
        }
    }
}

impl Learning<'_> {
    /// Log-probabilities of `actions` and the mean entropy under the current policy, for `obs`.
    fn log_prob_and_entropy(
        &self,
        obs: &Tensor,
        actions: &[f32],
    ) -> candle_core::Result<(Tensor, Tensor)> {
        let mut out = self.net.actor_forward(obs)?;
        if squashes_mean(self.config, self.action_space) {
            out = out.tanh()?;
        }
        let rows = out.dim(0)?;
        match self.net.log_std_var() {
            Some(log_std) => {
                let a = Tensor::from_slice(
                    actions,
                    (rows, self.action_space.action_len()),
                    &Device::Cpu,
                )?;
                Ok((
                    gaussian_log_prob(&out, log_std.as_tensor(), &a)?,
                    gaussian_entropy(log_std.as_tensor())?,
                ))
            }
            None => {
                let idx: Vec<u32> = actions.iter().map(|&a| a as u32).collect();
                let a = Tensor::from_vec(idx, rows, &Device::Cpu)?;
                Ok((
                    categorical_log_prob(&out, &a)?,
                    categorical_entropy(&out)?.mean_all()?,
                ))
            }
        }
    }

    /// One update on the complete rollout `r`, bootstrapping from `next_obs` (the normalised observations
    /// after its last step), shuffling with `rng`, at learning rate `lr`.
    fn update(
        &mut self,
        r: &Rollout,
        next_obs: &[f32],
        lr: f64,
        rng: &mut ChaCha8Rng,
    ) -> Result<IterationStats, PpoError> {
        let cfg = self.config;
        let n_envs = cfg.n_envs;
        let obs_dim = self.obs_size;
        let action_len = self.action_space.action_len();
        let batch = r.rewards.len();
        let dev = Device::Cpu;

        // Values and log-probabilities of the rollout under the policy that collected it, computed by the
        // same candle graph as the minibatches so that the first ratio is exactly 1.
        let obs_t = Tensor::from_slice(&r.obs, (batch, obs_dim), &dev)?;
        let mut extra = next_obs.to_vec();
        for (_, f) in &r.final_obs {
            extra.extend_from_slice(f);
        }
        let extra_rows = extra.len() / obs_dim;
        let extra_t = Tensor::from_vec(extra, (extra_rows, obs_dim), &dev)?;
        // The two networks are independent: the value network's passes run beside the policy's (on the
        // update pool's second thread when it has one; the numbers are the same either way).
        let (old_log_prob, critic_out) = rayon::join(
            || -> candle_core::Result<Vec<f32>> {
                self.log_prob_and_entropy(&obs_t, &r.actions)?
                    .0
                    .to_vec1::<f32>()
            },
            || -> candle_core::Result<(Vec<f32>, Vec<f32>)> {
                Ok((
                    self.net.critic_forward(&obs_t)?.to_vec1::<f32>()?,
                    self.net.critic_forward(&extra_t)?.to_vec1::<f32>()?,
                ))
            },
        );
        let old_log_prob = old_log_prob?;
        let (values, extra_values) = critic_out?;
        let mut next_values = vec![0.0f32; batch];
        for i in 0..batch {
            if i + n_envs < batch {
                next_values[i] = values[i + n_envs];
            } else {
                next_values[i] = extra_values[i + n_envs - batch];
            }
        }
        for (k, (i, _)) in r.final_obs.iter().enumerate() {
            next_values[*i] = extra_values[n_envs + k];
        }
        let (advantages, returns) = compute_gae(
            &GaeInput {
                n_envs,
                rewards: &r.rewards,
                values: &values,
                next_values: &next_values,
                terminated: &r.terminated,
                done: &r.done,
            },
            cfg.gamma as f32,
            cfg.gae_lambda as f32,
        );

        let mut stats = IterationStats {
            learning_rate: lr,
            explained_variance: explained_variance(&values, &returns),
            ..Default::default()
        };
        let mut indices: Vec<usize> = (0..batch).collect();
        let minibatch = cfg.minibatch_size();
        let mut n_minibatches = 0usize;
        let mut grads = vec![0.0f32; self.net.params().len()];
        for epoch in 0..cfg.n_epochs {
            indices.shuffle(rng);
            for (mb_index, mb) in indices.chunks(minibatch).enumerate() {
                let mb_stats = self.minibatch_step(
                    mb,
                    r,
                    &old_log_prob,
                    &advantages,
                    &returns,
                    &values,
                    obs_dim,
                    action_len,
                    lr,
                    &mut grads,
                    &mut stats,
                )?;
                if epoch == 0 && mb_index == 0 {
                    stats.first_minibatch_ratio_deviation = mb_stats.max_ratio_deviation;
                }
                stats.policy_loss += mb_stats.policy_loss;
                stats.value_loss += mb_stats.value_loss;
                stats.entropy += mb_stats.entropy;
                stats.approx_kl += mb_stats.approx_kl;
                stats.clip_fraction += mb_stats.clip_fraction;
                n_minibatches += 1;
            }
        }
        let n = n_minibatches.max(1) as f64;
        stats.policy_loss /= n;
        stats.value_loss /= n;
        stats.entropy /= n;
        stats.approx_kl /= n;
        stats.clip_fraction /= n;
        stats.grad_norm /= n;
        Ok(stats)
    }

    /// The policy's half of a minibatch: the clipped surrogate minus the entropy bonus, and its gradients
    /// (the policy network's and the log-std's).
    fn policy_half(
        &self,
        mb_obs: &Tensor,
        mb_actions: &[f32],
        mb_adv: Vec<f32>,
        mb_old_lp: Vec<f32>,
    ) -> candle_core::Result<PolicyHalf> {
        let dev = Device::Cpu;
        let m = mb_adv.len();
        let clip = self.config.clip_range;
        let mb_adv = Tensor::from_vec(mb_adv, m, &dev)?;
        let mb_old_lp = Tensor::from_vec(mb_old_lp, m, &dev)?;
        let (new_lp, entropy) = self.log_prob_and_entropy(mb_obs, mb_actions)?;
        let log_ratio = (&new_lp - &mb_old_lp)?;
        let ratio = log_ratio.exp()?;
        let surrogate = (&mb_adv * &ratio)?;
        let surrogate_clipped = (&mb_adv * ratio.clamp(1.0 - clip, 1.0 + clip)?)?;
        let policy_loss = surrogate.minimum(&surrogate_clipped)?.mean_all()?.neg()?;
        let loss = (&policy_loss - (&entropy * self.config.ent_coef)?)?;
        Ok(PolicyHalf {
            grads: loss.backward()?,
            policy_loss: f64::from(policy_loss.to_scalar::<f32>()?),
            entropy: f64::from(entropy.to_scalar::<f32>()?),
            ratio: ratio.to_vec1::<f32>()?,
            log_ratio: log_ratio.to_vec1::<f32>()?,
        })
    }

    /// The value network's half of a minibatch: `vf_coef` times the (optionally clipped) value loss, and
    /// its gradients.
    fn value_half(
        &self,
        mb_obs: &Tensor,
        mb_ret: Vec<f32>,
        mb_old_v: Vec<f32>,
    ) -> candle_core::Result<ValueHalf> {
        let dev = Device::Cpu;
        let m = mb_ret.len();
        let clip = self.config.clip_range;
        let mb_ret = Tensor::from_vec(mb_ret, m, &dev)?;
        let mb_old_v = Tensor::from_vec(mb_old_v, m, &dev)?;
        let new_v = self.net.critic_forward(mb_obs)?;
        let unclipped = (&new_v - &mb_ret)?.sqr()?;
        let value_loss = if self.config.clip_value_loss {
            let v_clipped = (&mb_old_v + (&new_v - &mb_old_v)?.clamp(-clip, clip)?)?;
            let clipped = (v_clipped - &mb_ret)?.sqr()?;
            (unclipped.maximum(&clipped)?.mean_all()? * 0.5)?
        } else {
            (unclipped.mean_all()? * 0.5)?
        };
        let loss = (&value_loss * self.config.vf_coef)?;
        Ok(ValueHalf {
            grads: loss.backward()?,
            value_loss: f64::from(value_loss.to_scalar::<f32>()?),
        })
    }

    #[allow(clippy::too_many_arguments)]
    fn minibatch_step(
        &mut self,
        mb: &[usize],
        r: &Rollout,
        old_log_prob: &[f32],
        advantages: &[f32],
        returns: &[f32],
        values: &[f32],
        obs_dim: usize,
        action_len: usize,
        lr: f64,
        grads: &mut [f32],
        stats: &mut IterationStats,
    ) -> Result<MinibatchStats, PpoError> {
        let cfg = self.config;
        let dev = Device::Cpu;
        let m = mb.len();
        let gather = |src: &[f32], width: usize| -> Vec<f32> {
            let mut out = Vec::with_capacity(m * width);
            for &i in mb {
                out.extend_from_slice(&src[i * width..(i + 1) * width]);
            }
            out
        };
        let mb_obs = Tensor::from_vec(gather(&r.obs, obs_dim), (m, obs_dim), &dev)?;
        let mb_actions = gather(&r.actions, action_len);
        let mut mb_adv = gather(advantages, 1);
        if cfg.norm_adv && m > 1 {
            let mean = mb_adv.iter().map(|&a| f64::from(a)).sum::<f64>() / m as f64;
            let var = mb_adv
                .iter()
                .map(|&a| (f64::from(a) - mean).powi(2))
                .sum::<f64>()
                / m as f64;
            let std = var.sqrt() + 1e-8;
            for a in &mut mb_adv {
                *a = ((f64::from(*a) - mean) / std) as f32;
            }
        }
        let mb_old_lp = gather(old_log_prob, 1);
        let mb_ret = gather(returns, 1);
        let mb_old_v = gather(values, 1);

        // The loss is (policy loss - ent_coef * entropy) + vf_coef * value loss, and the two terms share no
        // weights, so each half's gradients are those of the whole loss: the halves run side by side.
        let (policy, value) = rayon::join(
            || self.policy_half(&mb_obs, &mb_actions, mb_adv, mb_old_lp),
            || self.value_half(&mb_obs, mb_ret, mb_old_v),
        );
        let (policy, value) = (policy?, value?);
        let clip = cfg.clip_range;

        // Gradients to the host, global-norm clipping, Adam.
        for (b, var) in self.net.blocks().iter().zip(self.net.vars()) {
            let slot = &mut grads[b.offset..b.offset + b.len()];
            match policy
                .grads
                .get(var.as_tensor())
                .or_else(|| value.grads.get(var.as_tensor()))
            {
                Some(g) => slot.copy_from_slice(&g.flatten_all()?.to_vec1::<f32>()?),
                None => slot.fill(0.0),
            }
        }
        stats.grad_norm += clip_grad_norm(grads, cfg.max_grad_norm);
        stats.max_clipped_grad_norm = stats.max_clipped_grad_norm.max(l2_norm(grads));
        self.adam.update(self.net.params_mut(), grads, lr);
        if let Some([lo, hi]) = cfg.log_std_range {
            self.net.clamp_log_std(lo as f32, hi as f32)?;
        }
        self.net.sync_vars()?;

        let mut kl = 0.0f64;
        let mut clipped = 0usize;
        let mut max_dev = 0.0f64;
        for (&q, &lq) in policy.ratio.iter().zip(&policy.log_ratio) {
            let dev = f64::from(q) - 1.0;
            kl += dev - f64::from(lq);
            if dev.abs() > clip {
                clipped += 1;
            }
            max_dev = max_dev.max(dev.abs());
        }
        Ok(MinibatchStats {
            policy_loss: policy.policy_loss,
            value_loss: value.value_loss,
            entropy: policy.entropy,
            approx_kl: kl / m as f64,
            clip_fraction: clipped as f64 / m as f64,
            max_ratio_deviation: max_dev,
        })
    }
}

/// What the policy's half of a minibatch step computed.
struct PolicyHalf {
    grads: candle_core::backprop::GradStore,
    policy_loss: f64,
    entropy: f64,
    ratio: Vec<f32>,
    log_ratio: Vec<f32>,
}

/// What the value network's half of a minibatch step computed.
struct ValueHalf {
    grads: candle_core::backprop::GradStore,
    value_loss: f64,
}

/// `1 - Var(returns - values) / Var(returns)`; NaN when the returns do not vary.
pub fn explained_variance(values: &[f32], returns: &[f32]) -> f64 {
    let var = |xs: &mut dyn Iterator<Item = f64>| {
        let v: Vec<f64> = xs.collect();
        let mean = v.iter().sum::<f64>() / v.len().max(1) as f64;
        v.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / v.len().max(1) as f64
    };
    let var_ret = var(&mut returns.iter().map(|&x| f64::from(x)));
    if var_ret == 0.0 {
        return f64::NAN;
    }
    let var_res = var(&mut returns
        .iter()
        .zip(values)
        .map(|(&r, &v)| f64::from(r) - f64::from(v)));
    1.0 - var_res / var_ret
}

/// Turns a policy sample (or mean) into what a box-action environment receives, in place.
fn to_env_action(scaling: ActionScaling, low: &[f32], high: &[f32], action: &mut [f32]) {
    for ((a, lo), hi) in action.iter_mut().zip(low).zip(high) {
        *a = match scaling {
            ActionScaling::None => a.clamp(*lo, *hi),
            ActionScaling::Unit | ActionScaling::Tanh => {
                lo + (a.clamp(-1.0, 1.0) + 1.0) * 0.5 * (hi - lo)
            }
        };
    }
}
