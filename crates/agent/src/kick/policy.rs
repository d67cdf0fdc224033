//! The learned kick as a deterministic policy, read from a ppo checkpoint: the observation
//! normaliser's saved statistics, then the policy network's mean action (through `tanh` when the
//! run squashed its actions), clipped to -1..1.

use std::path::Path;

use ppo::learner::LearnerState;
use ppo::normalize::ObsNormalizer;
use ppo::policy::{ActorCritic, Head, NetSpec};
use rand::SeedableRng;

use super::observation::OBS_SIZE;
use super::percept::LEG_JOINTS;

/// A policy that cannot be used.
#[derive(Debug, thiserror::Error)]
pub enum PolicyError {
    /// The checkpoint could not be read.
    #[error(transparent)]
    Checkpoint(#[from] ppo::checkpoint::CheckpointError),
    /// The checkpoint is not a kick policy.
    #[error("the checkpoint is not a kick policy of this observation layout: {0}")]
    Shape(String),
}

/// The mean action of a trained kick policy.
pub struct KickPolicy {
    net: ActorCritic,
    norm: Option<ObsNormalizer>,
    squash: bool,
    buffer: Vec<f32>,
    out: Vec<f32>,
}

impl std::fmt::Debug for KickPolicy {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("KickPolicy")
            .field("hidden", &self.net.spec().hidden)
            .finish_non_exhaustive()
    }
}

impl KickPolicy {
    /// Reads the policy from a checkpoint file.
    pub fn load(path: &Path) -> Result<KickPolicy, PolicyError> {
        KickPolicy::from_state(&ppo::checkpoint::load(path)?)
    }

    /// The policy of a learner's state.
    pub fn from_state(state: &LearnerState) -> Result<KickPolicy, PolicyError> {
        let spec = NetSpec {
            obs_dim: OBS_SIZE,
            hidden: state.config.hidden_sizes.clone(),
            outputs: LEG_JOINTS,
            head: Head::Gaussian,
        };
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(0);
        let mut net = ActorCritic::new(spec, state.config.init_log_std as f32, &mut rng)
            .map_err(|e| PolicyError::Shape(e.to_string()))?;
        if net.params().len() != state.params.len() {
            return Err(PolicyError::Shape(format!(
                "{} parameters, a kick network of hidden sizes {:?} has {}",
                state.params.len(),
                state.config.hidden_sizes,
                net.params().len()
            )));
        }
        if let Some(norm) = &state.obs_norm
            && norm.stats.mean.len() != OBS_SIZE
        {
            return Err(PolicyError::Shape(format!(
                "its observation normaliser has {} dimensions, the kick observation {OBS_SIZE}",
                norm.stats.mean.len()
            )));
        }
        net.set_params(&state.params)
            .map_err(|e| PolicyError::Shape(e.to_string()))?;
        Ok(KickPolicy {
            net,
            norm: state.obs_norm.clone(),
            squash: state.config.action_scaling == ppo::ActionScaling::Tanh,
            buffer: Vec::with_capacity(OBS_SIZE),
            out: Vec::with_capacity(LEG_JOINTS),
        })
    }

    /// The action for one observation (length [`OBS_SIZE`]).
    pub fn act(&mut self, obs: &[f32]) -> Vec<f32> {
        self.buffer.clear();
        self.buffer.extend_from_slice(obs);
        if let Some(norm) = &self.norm {
            norm.normalize(&mut self.buffer);
        }
        self.net.actor_forward_host(&self.buffer, &mut self.out);
        let squash = self.squash;
        self.out
            .iter()
            .map(|&a| if squash { a.tanh() } else { a }.clamp(-1.0, 1.0))
            .collect()
    }
}
