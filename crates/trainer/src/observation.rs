//! The trainer's memory of the student (paper eq. 1): per cell, the mean student reward of the last time
//! the cell was trained, and how often each cell was picked and reported.
//!
//! In the paper one trainer step gives one task to all `n` runner threads, and the observation of a cell is
//! the mean of those `n` rewards. Here each runner asks on its own, so a cell's observation is the mean of the
//! last `window` rewards reported for it; with `window = n` runners training in lockstep this is eq. 1.

use serde::{Deserialize, Serialize};
use std::collections::VecDeque;

/// Per-cell statistics of a run.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct CellTable {
    window: usize,
    initial: f64,
    recent: Vec<VecDeque<f64>>,
    picks: Vec<u64>,
    reports: Vec<u64>,
}

impl CellTable {
    /// A table for `cells` cells whose observation averages the last `window` (at least 1) rewards; cells
    /// never trained observe `initial`.
    pub fn new(cells: usize, window: usize, initial: f64) -> CellTable {
        CellTable {
            window: window.max(1),
            initial,
            recent: vec![VecDeque::new(); cells],
            picks: vec![0; cells],
            reports: vec![0; cells],
        }
    }

    /// Number of cells.
    pub fn cells(&self) -> usize {
        self.picks.len()
    }

    /// Eq. 1 for one cell: the mean of its last `window` student rewards, or the initial value if never trained.
    pub fn observation(&self, cell: usize) -> f64 {
        let recent = &self.recent[cell];
        if recent.is_empty() {
            self.initial
        } else {
            recent.iter().sum::<f64>() / recent.len() as f64
        }
    }

    /// Eq. 1 for every cell, in cell order.
    pub fn observations(&self) -> Vec<f64> {
        (0..self.cells()).map(|c| self.observation(c)).collect()
    }

    /// Counts a task of `cell` handed out.
    pub fn record_pick(&mut self, cell: usize) {
        self.picks[cell] += 1;
    }

    /// Records a student reward for `cell`.
    pub fn record_report(&mut self, cell: usize, reward: f64) {
        let recent = &mut self.recent[cell];
        if recent.len() == self.window {
            recent.pop_front();
        }
        recent.push_back(reward);
        self.reports[cell] += 1;
    }

    /// How many tasks of each cell were handed out (the paper's exploration counts, figs. 6 and 8).
    pub fn picks(&self) -> &[u64] {
        &self.picks
    }

    /// How many rewards each cell received.
    pub fn reports(&self) -> &[u64] {
        &self.reports
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_cell_observes_the_mean_of_its_last_window_rewards() {
        let mut table = CellTable::new(3, 2, 0.0);
        assert_eq!(table.observations(), vec![0.0; 3]);
        table.record_report(1, 10.0);
        assert_eq!(table.observation(1), 10.0);
        table.record_report(1, 20.0);
        assert_eq!(table.observation(1), 15.0);
        table.record_report(1, 50.0); // 10 leaves the window
        assert_eq!(table.observation(1), 35.0);
        assert_eq!(table.observation(0), 0.0);
        assert_eq!(table.reports(), &[0, 3, 0]);
        table.record_pick(2);
        assert_eq!(table.picks(), &[0, 0, 1]);
    }
}
