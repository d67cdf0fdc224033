//! A SYNTHETIC student: a toy learning model that stands in for the kick student so that the experiment
//! machinery (runs, resumes, statistics, reports) can be exercised and tested without the simulator.
//! Nothing it produces is a result about kicking or about the paper; every report that uses it says so.
//!
//! The model, per cell `c` of a grid with `R` rows and `C` columns (row `i`, column `j`):
//! - difficulty `h_c = 0.6 * |2 i / (R - 1) - 1| + 0.4 * j / (C - 1)` in `[0, 1]` (for the distance x
//!   direction grid: wide angles and long kicks are hard);
//! - ceiling `m_c = 1 - 0.4 h_c`, initial skill `s_c = 0.05 (1 - h_c)`;
//! - an episode on cell `c` moves every cell `k` towards its ceiling:
//!   `s_k += lr * exp(-|c - k|^2 / (2 sigma^2)) * (0.1 + s_k) * (m_k - s_k)` where `|c - k|` is the grid
//!   distance in cells (transfer to neighbours; `0.1 + s_k` makes a cell learn faster once it is partly
//!   learnt), then every cell forgets a little: `s_k -= forget * s_k`;
//! - the episode's reward is `100 s_c - 25 f + N(0, noise)` where the "fall" `f` is 1 with probability
//!   `0.3 (1 - s_c)`;
//! - quality (the paper's metric with infinitely many repetitions) is the mean over cells of the expected
//!   reward `100 s_c - 7.5 (1 - s_c)`.

use crate::grid::TaskGrid;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, Normal};
use serde::{Deserialize, Serialize};

/// The synthetic student's parameters.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct SyntheticConfig {
    /// Learning rate of the trained cell.
    pub lr: f64,
    /// Width of the transfer kernel, in cells.
    pub sigma: f64,
    /// Share of every cell's skill forgotten per episode.
    pub forget: f64,
    /// Standard deviation of the reward noise, in reward points.
    pub noise: f64,
}

impl Default for SyntheticConfig {
    fn default() -> Self {
        SyntheticConfig {
            lr: 0.02,
            sigma: 1.2,
            forget: 1e-4,
            noise: 5.0,
        }
    }
}

/// The synthetic student's state (serialisable, for checkpoints).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SyntheticStudent {
    config: SyntheticConfig,
    rows: usize,
    columns: usize,
    ceiling: Vec<f64>,
    skill: Vec<f64>,
    episodes: u64,
    rng: crate::checkpoint::RngState,
}

impl SyntheticStudent {
    /// A fresh student for `grid`, its noise drawn from `seed`.
    pub fn new(grid: &TaskGrid, config: SyntheticConfig, seed: u64) -> SyntheticStudent {
        let rows = grid.rows.values.len();
        let columns = grid.columns.values.len();
        let span = |n: usize| (n.max(2) - 1) as f64;
        let mut ceiling = Vec::with_capacity(rows * columns);
        let mut skill = Vec::with_capacity(rows * columns);
        for i in 0..rows {
            for j in 0..columns {
                let h = 0.6 * (2.0 * i as f64 / span(rows) - 1.0).abs()
                    + 0.4 * j as f64 / span(columns);
                ceiling.push(1.0 - 0.4 * h);
                skill.push(0.05 * (1.0 - h));
            }
        }
        // A stream apart from the trainer's (which uses the run seed as is).
        let rng = ChaCha8Rng::seed_from_u64(seed ^ 0x5354_5544_454e_5421);
        SyntheticStudent {
            config,
            rows,
            columns,
            ceiling,
            skill,
            episodes: 0,
            rng: crate::checkpoint::RngState::capture(&rng),
        }
    }

    /// Episodes trained.
    pub fn episodes(&self) -> u64 {
        self.episodes
    }

    /// The expected reward of each cell (the per-cell quality).
    pub fn cell_quality(&self) -> Vec<f64> {
        self.skill
            .iter()
            .map(|s| 100.0 * s - 7.5 * (1.0 - s))
            .collect()
    }

    /// The quality: the unweighted mean of [`SyntheticStudent::cell_quality`].
    pub fn quality(&self) -> f64 {
        let q = self.cell_quality();
        q.iter().sum::<f64>() / q.len() as f64
    }

    /// Trains one episode on `cell` and returns its reward.
    pub fn train(&mut self, cell: usize) -> f64 {
        let mut rng = self
            .rng
            .restore()
            .expect("the student's own random state is valid");
        let c = &self.config;
        let (ci, cj) = ((cell / self.columns) as f64, (cell % self.columns) as f64);
        let s = self.skill[cell];
        let fall = rng.random::<f64>() < 0.3 * (1.0 - s);
        let noise = Normal::new(0.0, c.noise.max(0.0))
            .map(|n| n.sample(&mut rng))
            .unwrap_or(0.0);
        let reward = (100.0 * s - if fall { 25.0 } else { 0.0 } + noise).clamp(-25.0, 100.0);
        let reach = (3.0 * c.sigma).ceil() as isize;
        for di in -reach..=reach {
            for dj in -reach..=reach {
                let (i, j) = (ci as isize + di, cj as isize + dj);
                if i < 0 || j < 0 || i >= self.rows as isize || j >= self.columns as isize {
                    continue;
                }
                let k = i as usize * self.columns + j as usize;
                let d2 = (di * di + dj * dj) as f64;
                let kernel = (-d2 / (2.0 * c.sigma * c.sigma)).exp();
                let sk = self.skill[k];
                self.skill[k] = sk + c.lr * kernel * (0.1 + sk) * (self.ceiling[k] - sk);
            }
        }
        for sk in &mut self.skill {
            *sk -= c.forget * *sk;
        }
        self.episodes += 1;
        self.rng = crate::checkpoint::RngState::capture(&rng);
        reward
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn training_a_cell_improves_it_and_its_neighbours_most() {
        let grid = TaskGrid::distance_direction();
        let mut student = SyntheticStudent::new(&grid, SyntheticConfig::default(), 1);
        let before = student.cell_quality();
        let cell = 9 * 14 + 3;
        for _ in 0..200 {
            student.train(cell);
        }
        let after = student.cell_quality();
        let gain = |c: usize| after[c] - before[c];
        assert!(gain(cell) > 30.0, "{}", gain(cell));
        assert!(gain(cell + 1) > 0.5 * gain(cell));
        // A far cell is not trained: it only forgets (a little).
        assert!(gain(0) <= 0.0 && gain(0) > -0.1, "{}", gain(0));
        assert!(
            student.quality()
                > SyntheticStudent::new(&grid, SyntheticConfig::default(), 1).quality()
        );
    }

    #[test]
    fn it_is_deterministic_and_resumes_from_a_copy() {
        let grid = TaskGrid::distance_direction();
        let mut a = SyntheticStudent::new(&grid, SyntheticConfig::default(), 5);
        let rewards: Vec<f64> = (0..50).map(|k| a.train(k * 5 % 252)).collect();
        let text = toml::to_string(&a).unwrap();
        let mut b: SyntheticStudent = toml::from_str(&text).unwrap();
        let mut fresh = SyntheticStudent::new(&grid, SyntheticConfig::default(), 5);
        let again: Vec<f64> = (0..50).map(|k| fresh.train(k * 5 % 252)).collect();
        assert_eq!(rewards, again);
        for k in 0..20 {
            assert_eq!(a.train(k), b.train(k));
        }
        assert_eq!(a, b);
    }
}
