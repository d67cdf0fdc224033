//! Where a student's runner gets each episode's task and where it reports the episode's reward.
//!
//! One [`TaskSource`] per runner (an environment thread): a remote trainer process over TCP, a strategy
//! linked in-process, or [`UniformSource`], the random baseline that needs no trainer at all.

use crate::grid::{Task, TaskGrid};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// A task source that failed (a trainer that went away, a malformed answer).
#[derive(Debug, thiserror::Error)]
pub enum TaskSourceError {
    /// The trainer could not be reached or the connection broke.
    #[error("trainer connection: {0}")]
    Io(#[from] std::io::Error),
    /// The trainer answered something this runner does not understand.
    #[error("trainer protocol: {0}")]
    Protocol(String),
}

/// The trainer as one runner sees it: ask for a task, run the episode, tell its reward.
pub trait TaskSource: Send {
    /// The task of the next episode.
    fn next_task(&mut self) -> Result<Task, TaskSourceError>;
    /// The student's reward for a finished episode of `task`.
    fn report(&mut self, task: &Task, reward: f64) -> Result<(), TaskSourceError>;
}

/// Tasks drawn uniformly over a grid's cells from a seeded stream (the paper's random baseline).
#[derive(Debug, Clone)]
pub struct UniformSource {
    grid: TaskGrid,
    rng: ChaCha8Rng,
}

impl UniformSource {
    /// A source over `grid`, reproducible from `seed`.
    pub fn new(grid: TaskGrid, seed: u64) -> UniformSource {
        UniformSource {
            grid,
            rng: ChaCha8Rng::seed_from_u64(seed),
        }
    }
}

impl TaskSource for UniformSource {
    fn next_task(&mut self) -> Result<Task, TaskSourceError> {
        let cell = self.rng.random_range(0..self.grid.cells());
        Ok(self.grid.task(cell))
    }

    fn report(&mut self, _task: &Task, _reward: f64) -> Result<(), TaskSourceError> {
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn uniform_tasks_are_reproducible_and_cover_the_grid() {
        let grid = TaskGrid::distance_direction();
        let draw = |seed| {
            let mut source = UniformSource::new(grid.clone(), seed);
            (0..5000)
                .map(|_| source.next_task().unwrap().cell)
                .collect::<Vec<_>>()
        };
        let a = draw(7);
        assert_eq!(a, draw(7));
        assert_ne!(a, draw(8));
        let mut seen = vec![false; grid.cells()];
        for cell in a {
            seen[cell] = true;
        }
        assert!(seen.iter().all(|s| *s), "5000 draws cover all 252 cells");
    }
}
