//! Double deep reinforcement learning (paper section III): the trainer is itself a reinforcement learner.
//! Its observation is the grid of eq. 1 (one number per cell), its action a point in `[-1, 1]^2` that names
//! a cell, its reward the trainer reward of the episode it chose.
//!
//! The learner sits behind [`PolicyLearner`], an ask/tell interface: `ask` returns an action for an
//! observation and a ticket, `tell` hands the reward for that ticket back later (several tickets may be
//! outstanding at once, one per runner). Each trainer step is a one-step episode for the learner.
//!
//! The mapping from an action to a cell cuts `[-1, 1]` into `len` equal intervals per axis; the point 1 itself
//! belongs to the last interval. PPO's Gaussian samples are clipped to the box, so a sample beyond a bound
//! lands exactly on it: such a *border hit* is counted per axis, the problem the paper reports in V.C.

use serde::{Deserialize, Serialize};

/// A learner failed.
#[derive(Debug, thiserror::Error)]
#[error("DDRL learner: {0}")]
pub struct LearnerError(pub String);

/// The reinforcement learner DDRL drives (PPO in the paper, preset `ppo2`).
pub trait PolicyLearner: Send {
    /// An action (length 2, not yet clipped) for `observation`, and a ticket to tell its reward under.
    fn ask(&mut self, observation: &[f32]) -> Result<(u64, Vec<f32>), LearnerError>;
    /// The reward of the action asked under `ticket` (the end of its one-step episode).
    fn tell(&mut self, ticket: u64, reward: f64) -> Result<(), LearnerError>;
    /// The action under `ticket` will never be rewarded (its runner went away).
    fn forget(&mut self, ticket: u64);
    /// Writes the learner's whole state (network, optimiser, pending steps) to `path`, atomically.
    fn save(&self, path: &std::path::Path) -> Result<(), LearnerError>;
}

/// The cell an action names, and whether each coordinate sat on a border (at or beyond -1 or 1).
pub fn action_to_cell(action: &[f32], rows: usize, columns: usize) -> (usize, [bool; 2]) {
    let (row, row_border) = axis_index(action.first().copied().unwrap_or(0.0), rows);
    let (column, column_border) = axis_index(action.get(1).copied().unwrap_or(0.0), columns);
    (row * columns + column, [row_border, column_border])
}

/// One coordinate's interval index among `len` and whether it is on a border.
fn axis_index(value: f32, len: usize) -> (usize, bool) {
    // A NaN from a diverged network is treated as the centre, not a border.
    let value = if value.is_nan() { 0.0 } else { value };
    let clipped = value.clamp(-1.0, 1.0);
    let border = clipped <= -1.0 || clipped >= 1.0;
    let index = (((f64::from(clipped) + 1.0) / 2.0) * len as f64).floor() as usize;
    (index.min(len - 1), border)
}

/// DDRL's parameters.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct DdrlConfig {
    /// The observation handed to the learner is eq. 1 divided by this (student rewards are ~0..100).
    pub observation_scale: f64,
    /// The learner's reward is the trainer reward divided by this.
    pub reward_scale: f64,
}

impl Default for DdrlConfig {
    fn default() -> Self {
        DdrlConfig {
            observation_scale: 100.0,
            reward_scale: 100.0,
        }
    }
}

/// How often DDRL's actions hit the border of the action box.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct BorderCounts {
    /// Actions taken.
    pub actions: u64,
    /// Actions with the row coordinate on a border.
    pub row: u64,
    /// Actions with the column coordinate on a border.
    pub column: u64,
    /// Actions with either coordinate on a border.
    pub any: u64,
}

impl BorderCounts {
    /// Counts one action's border flags.
    pub fn add(&mut self, border: [bool; 2]) {
        self.actions += 1;
        self.row += u64::from(border[0]);
        self.column += u64::from(border[1]);
        self.any += u64::from(border[0] || border[1]);
    }

    /// Share of actions with either coordinate on a border (0 before any action).
    pub fn any_share(&self) -> f64 {
        if self.actions == 0 {
            0.0
        } else {
            self.any as f64 / self.actions as f64
        }
    }
}

/// DDRL: a learner and its counters.
pub struct Ddrl {
    /// Parameters.
    pub config: DdrlConfig,
    learner: Box<dyn PolicyLearner>,
    /// Border statistics.
    pub borders: BorderCounts,
}

impl std::fmt::Debug for Ddrl {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Ddrl")
            .field("config", &self.config)
            .field("borders", &self.borders)
            .finish_non_exhaustive()
    }
}

impl Ddrl {
    /// DDRL over `learner`.
    pub fn new(config: DdrlConfig, learner: Box<dyn PolicyLearner>) -> Ddrl {
        Ddrl {
            config,
            learner,
            borders: BorderCounts::default(),
        }
    }

    /// Asks the learner for a cell given the observation (eq. 1 per cell); returns the cell and the ticket.
    pub fn pick(
        &mut self,
        observation: &[f64],
        rows: usize,
        columns: usize,
    ) -> Result<(usize, u64), LearnerError> {
        let scaled: Vec<f32> = observation
            .iter()
            .map(|o| (o / self.config.observation_scale) as f32)
            .collect();
        let (ticket, action) = self.learner.ask(&scaled)?;
        let (cell, border) = action_to_cell(&action, rows, columns);
        self.borders.add(border);
        Ok((cell, ticket))
    }

    /// Tells the learner the trainer reward of the step under `ticket`.
    pub fn reward(&mut self, ticket: u64, trainer_reward: f64) -> Result<(), LearnerError> {
        self.learner
            .tell(ticket, trainer_reward / self.config.reward_scale)
    }

    /// The step under `ticket` will not be rewarded.
    pub fn forget(&mut self, ticket: u64) {
        self.learner.forget(ticket);
    }

    /// The learner, to checkpoint it.
    pub fn learner(&self) -> &dyn PolicyLearner {
        self.learner.as_ref()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn actions_map_to_cells_with_the_borders_in_the_end_cells() {
        // 18 rows x 14 columns, the paper's grid.
        assert_eq!(action_to_cell(&[-1.0, -1.0], 18, 14), (0, [true, true]));
        assert_eq!(action_to_cell(&[1.0, 1.0], 18, 14), (251, [true, true]));
        // Beyond the box: clipped onto the border.
        assert_eq!(action_to_cell(&[-7.0, 3.5], 18, 14), (13, [true, true]));
        assert_eq!(
            action_to_cell(&[2.0, -0.999], 18, 14),
            (17 * 14, [true, false])
        );
        // Just inside the borders: the end cells, not a border hit.
        assert_eq!(action_to_cell(&[-0.99, 0.99], 18, 14), (13, [false, false]));
        // The centre of an even axis is the first cell of its upper half; interval edges go up.
        assert_eq!(
            action_to_cell(&[0.0, 0.0], 18, 14),
            (9 * 14 + 7, [false, false])
        );
        // -1 + 2/14 is the start of column 1.
        let edge = -1.0 + 2.0 / 14.0 + 1e-6;
        assert_eq!(action_to_cell(&[-1.0, edge], 18, 14).0, 1);
        // NaN: the centre, no border.
        assert_eq!(
            action_to_cell(&[f32::NAN, f32::NAN], 3, 3),
            (4, [false, false])
        );
        // One-cell axis.
        assert_eq!(action_to_cell(&[1.0, 0.3], 1, 1), (0, [true, false]));
    }

    #[test]
    fn every_cell_is_reachable_and_intervals_are_equal() {
        let (rows, columns) = (18usize, 14usize);
        let mut hits = vec![0u32; rows * columns];
        let steps = 1800;
        for i in 0..steps {
            for j in 0..1400 {
                let a = -1.0 + 2.0 * (i as f32 + 0.5) / steps as f32;
                let b = -1.0 + 2.0 * (j as f32 + 0.5) / 1400.0;
                hits[action_to_cell(&[a, b], rows, columns).0] += 1;
            }
        }
        assert!(hits.iter().all(|h| *h == 100 * 100), "{hits:?}");
    }

    #[test]
    fn border_counts() {
        let mut counts = BorderCounts::default();
        counts.add([true, false]);
        counts.add([true, true]);
        counts.add([false, false]);
        counts.add([false, true]);
        assert_eq!(
            counts,
            BorderCounts {
                actions: 4,
                row: 2,
                column: 2,
                any: 3
            }
        );
        assert_eq!(counts.any_share(), 0.75);
    }
}
