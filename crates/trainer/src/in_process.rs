//! The trainer linked into the student's process: one shared [`Trainer`] and one [`LocalSource`] per runner,
//! with the same rules as over TCP but no socket.

use crate::grid::Task;
use crate::source::{TaskSource, TaskSourceError};
use crate::trainer::{Issued, Reported, RunnerId, Trainer, TrainerError};
use std::sync::{Arc, Mutex, MutexGuard};

/// A trainer shared by the runners of one process.
#[derive(Debug, Clone)]
pub struct SharedTrainer(Arc<Mutex<Trainer>>);

impl SharedTrainer {
    /// Shares `trainer`.
    pub fn new(trainer: Trainer) -> SharedTrainer {
        SharedTrainer(Arc::new(Mutex::new(trainer)))
    }

    /// The next task for `runner`.
    pub fn next_task(&self, runner: RunnerId) -> Result<Issued, TrainerError> {
        self.lock().next_task(runner)
    }

    /// Reports `reward` for task `task_id` of `runner`.
    pub fn report(
        &self,
        runner: RunnerId,
        task_id: u64,
        reward: f64,
    ) -> Result<Reported, TrainerError> {
        self.lock().report(runner, task_id, reward)
    }

    /// `runner` leaves (its open task is abandoned).
    pub fn disconnect(&self, runner: RunnerId) {
        self.lock().disconnect(runner);
    }

    /// A task source for one more runner.
    pub fn runner(&self) -> LocalSource {
        let runner = self.lock().connect();
        LocalSource {
            shared: self.clone(),
            runner,
            outstanding: None,
        }
    }

    /// The trainer, locked (a runner that panicked while holding it does not make it unusable: its state
    /// is only changed after every check passed).
    pub fn lock(&self) -> MutexGuard<'_, Trainer> {
        self.0
            .lock()
            .unwrap_or_else(|poisoned| poisoned.into_inner())
    }
}

/// One runner's handle on a [`SharedTrainer`].
#[derive(Debug)]
pub struct LocalSource {
    shared: SharedTrainer,
    runner: RunnerId,
    outstanding: Option<(u64, Task)>,
}

impl LocalSource {
    /// This runner's id in the trainer.
    pub fn runner_id(&self) -> RunnerId {
        self.runner
    }
}

impl TaskSource for LocalSource {
    fn next_task(&mut self) -> Result<Task, TaskSourceError> {
        let issued = self
            .shared
            .next_task(self.runner)
            .map_err(|e| TaskSourceError::Protocol(e.to_string()))?;
        self.outstanding = Some((issued.id, issued.task));
        Ok(issued.task)
    }

    fn report(&mut self, task: &Task, reward: f64) -> Result<(), TaskSourceError> {
        let Some((id, held)) = self.outstanding else {
            return Err(TaskSourceError::Protocol(
                "report without an outstanding task".into(),
            ));
        };
        if held.cell != task.cell {
            return Err(TaskSourceError::Protocol(format!(
                "report for cell {} but the outstanding task is cell {}",
                task.cell, held.cell
            )));
        }
        self.shared
            .report(self.runner, id, reward)
            .map_err(|e| TaskSourceError::Protocol(e.to_string()))?;
        self.outstanding = None;
        Ok(())
    }
}

impl Drop for LocalSource {
    fn drop(&mut self) {
        self.shared.disconnect(self.runner);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::grid::TaskGrid;
    use crate::reward::RewardKind;
    use crate::trainer::{StrategyConfig, TrainerConfig};

    #[test]
    fn runners_share_one_trainer() {
        let config = TrainerConfig::new(StrategyConfig::Random, RewardKind::Friendly, 100, 3);
        let shared =
            SharedTrainer::new(Trainer::new(TaskGrid::distance_direction(), config).unwrap());
        let mut a = shared.runner();
        let mut b = shared.runner();
        let ta = a.next_task().unwrap();
        let tb = b.next_task().unwrap();
        b.report(&tb, 10.0).unwrap();
        a.report(&ta, 20.0).unwrap();
        assert!(a.report(&ta, 20.0).is_err(), "a second report of one task");
        assert_eq!(shared.lock().counters().reported, 2);
        let _open = a.next_task().unwrap();
        drop(a);
        assert_eq!(shared.lock().counters().abandoned, 1);
        let boxed: Box<dyn TaskSource> = Box::new(b);
        drop(boxed);
    }
}
