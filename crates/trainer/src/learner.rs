//! The DDRL learners this build can make: [`factory`] is what `spark-trainer` hands a run.
//!
//! DDRL's trainer is the ppo crate's PPO driven one decision at a time (its ask/tell form). Until that form is
//! in the ppo crate, [`factory`] returns a factory that refuses with a clear message.

use crate::run::LearnerFactory;
use crate::strategy::ddrl::PolicyLearner;
use crate::trainer::TrainerError;
use std::path::Path;

/// The learner factory of this build.
pub fn factory() -> Box<dyn LearnerFactory> {
    Box::new(Unavailable)
}

/// A factory that has no learner to make.
#[derive(Debug, Clone, Copy)]
pub struct Unavailable;

impl LearnerFactory for Unavailable {
    fn fresh(&self, _: usize, _: usize, _: u64) -> Result<Box<dyn PolicyLearner>, TrainerError> {
        Err(TrainerError::Config(
            "the ddrl strategy needs the ppo crate's ask/tell learner, which this build lacks"
                .into(),
        ))
    }

    fn load(&self, path: &Path) -> Result<Box<dyn PolicyLearner>, TrainerError> {
        Err(TrainerError::Config(format!(
            "cannot load the DDRL learner {}: this build lacks the ppo crate's ask/tell learner",
            path.display()
        )))
    }
}
