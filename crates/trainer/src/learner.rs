//! DDRL's learner: the ppo crate's PPO (preset `ppo2`, as the paper's stable-baselines PPO2) driven one
//! decision at a time through its ask/tell form, and the factory a run uses to make or reload one.
//!
//! One environment (`n_envs = 1`): every decision is a one-step episode that terminates when told, so
//! PPO's returns are the (scaled) trainer rewards themselves. The observation is the grid of eq. 1 (one
//! value per cell), the action a point of the box `[-1, 1]^2`; with the preset's `action_scaling = none`
//! PPO clips its Gaussian samples to the box, which is what makes border hits (paper V.C) happen.
//! Candle runs on one thread (`compute_threads = 1`) so that runs can share the cores.

use crate::run::LearnerFactory;
use crate::strategy::ddrl::{LearnerError, PolicyLearner};
use crate::trainer::TrainerError;
use ppo::learner::Feedback;
use ppo::{ActionSpace, Ppo, PpoConfig, Preset};
use std::path::Path;

/// The PPO configuration of DDRL's trainer for a given seed: preset `ppo2` with one environment.
pub fn ddrl_ppo_config(seed: u64) -> PpoConfig {
    PpoConfig {
        seed,
        n_envs: 1,
        env_threads: 1,
        compute_threads: 1,
        ..PpoConfig::preset(Preset::Ppo2)
    }
}

/// The action box: two coordinates in `[-1, 1]`.
fn action_space() -> ActionSpace {
    ActionSpace::Box {
        low: vec![-1.0; 2],
        high: vec![1.0; 2],
    }
}

/// PPO as a [`PolicyLearner`].
pub struct PpoLearner {
    ppo: Ppo,
    cells: usize,
}

fn learner_error(e: impl std::fmt::Display) -> LearnerError {
    LearnerError(e.to_string())
}

impl PpoLearner {
    /// A fresh learner over `cells` observations.
    pub fn new(config: PpoConfig, cells: usize) -> Result<PpoLearner, LearnerError> {
        Ok(PpoLearner {
            ppo: Ppo::external(config, cells, action_space()).map_err(learner_error)?,
            cells,
        })
    }

    /// The learner saved at `path` (by [`PolicyLearner::save`]), continuing exactly where it was.
    pub fn load(path: &Path, cells: usize) -> Result<PpoLearner, LearnerError> {
        let state = ppo::checkpoint::load(path).map_err(learner_error)?;
        Ok(PpoLearner {
            ppo: Ppo::external_from_state(state, cells, action_space()).map_err(learner_error)?,
            cells,
        })
    }

    /// PPO's counters (steps, iterations).
    pub fn counters(&self) -> ppo::Counters {
        self.ppo.counters()
    }
}

impl PolicyLearner for PpoLearner {
    fn ask(&mut self, observation: &[f32]) -> Result<Vec<f32>, LearnerError> {
        if observation.len() != self.cells {
            return Err(LearnerError(format!(
                "observation of {} values for a learner of {} cells",
                observation.len(),
                self.cells
            )));
        }
        let asked = self.ppo.ask(observation).map_err(learner_error)?;
        if let Some(stats) = asked.update {
            tracing::debug!(?stats, "DDRL trainer's PPO update");
        }
        Ok(asked.actions)
    }

    fn tell(&mut self, reward: Option<f64>, next_observation: &[f32]) -> Result<(), LearnerError> {
        let feedback = match reward {
            Some(reward) => Feedback {
                reward,
                terminated: true,
                truncated: false,
                final_obs: None,
            },
            // No task of the decision was rewarded: cut short, PPO bootstraps from its value.
            None => Feedback {
                reward: 0.0,
                terminated: false,
                truncated: true,
                final_obs: Some(next_observation),
            },
        };
        self.ppo.tell(&[feedback]).map_err(learner_error)
    }

    fn save(&self, path: &Path) -> Result<(), LearnerError> {
        ppo::checkpoint::save(&self.ppo.state(), path).map_err(learner_error)
    }
}

/// Makes PPO learners for DDRL runs.
#[derive(Debug, Clone, Copy, Default)]
pub struct PpoFactory;

impl LearnerFactory for PpoFactory {
    fn fresh(
        &self,
        rows: usize,
        columns: usize,
        seed: u64,
    ) -> Result<Box<dyn PolicyLearner>, TrainerError> {
        Ok(Box::new(PpoLearner::new(
            ddrl_ppo_config(seed),
            rows * columns,
        )?))
    }

    fn load(
        &self,
        path: &Path,
        rows: usize,
        columns: usize,
    ) -> Result<Box<dyn PolicyLearner>, TrainerError> {
        Ok(Box::new(PpoLearner::load(path, rows * columns)?))
    }
}

/// The learner factory of this build.
pub fn factory() -> Box<dyn LearnerFactory> {
    Box::new(PpoFactory)
}
