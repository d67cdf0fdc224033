//! Absolute learning progress per cell, a discrete form of Portelas et al.'s ALP teachers (ALP-GMM, 2019):
//! a baseline the paper lacks.
//!
//! Each time a cell receives a student reward `r` and it had one before, `r_prev`, its progress sample is
//! `|r - r_prev|`; the cell's ALP is the mean of its last `window` progress samples (0 until it has one). A
//! pick is uniform with probability `uniform_share` (20%, as Portelas et al.'s random bootstrap share) and
//! otherwise in proportion to the cells' ALP (uniform while every ALP is 0). The absolute value makes a cell
//! the student is forgetting as interesting as one it is learning.

use rand::Rng;
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};
use std::collections::VecDeque;

/// ALP's parameters.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct AlpConfig {
    /// Share of uniform picks, in [0, 1].
    pub uniform_share: f64,
    /// How many progress samples a cell's ALP averages (at least 1).
    pub window: usize,
}

impl Default for AlpConfig {
    fn default() -> Self {
        AlpConfig {
            uniform_share: 0.2,
            window: 4,
        }
    }
}

/// ALP's per-cell memory.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Alp {
    config: AlpConfig,
    /// The last reward of each cell (meaningful where `rewarded`).
    last_reward: Vec<f64>,
    rewarded: Vec<bool>,
    progress: Vec<VecDeque<f64>>,
}

impl Alp {
    /// ALP over `cells` cells.
    pub fn new(cells: usize, config: AlpConfig) -> Alp {
        Alp {
            config,
            last_reward: vec![0.0; cells],
            rewarded: vec![false; cells],
            progress: vec![VecDeque::new(); cells],
        }
    }

    /// Records a student reward for `cell`.
    pub fn record(&mut self, cell: usize, reward: f64) {
        if self.rewarded[cell] {
            let previous = self.last_reward[cell];
            let samples = &mut self.progress[cell];
            if samples.len() == self.config.window.max(1) {
                samples.pop_front();
            }
            samples.push_back((reward - previous).abs());
        }
        self.last_reward[cell] = reward;
        self.rewarded[cell] = true;
    }

    /// The ALP of every cell.
    pub fn progress(&self) -> Vec<f64> {
        self.progress
            .iter()
            .map(|s| {
                if s.is_empty() {
                    0.0
                } else {
                    s.iter().sum::<f64>() / s.len() as f64
                }
            })
            .collect()
    }

    /// The probability of each cell at the next pick.
    pub fn probabilities(&self) -> Vec<f64> {
        let cells = self.last_reward.len();
        let alp = self.progress();
        let total: f64 = alp.iter().sum();
        let uniform = 1.0 / cells as f64;
        if total <= 0.0 {
            return vec![uniform; cells];
        }
        let share = self.config.uniform_share;
        alp.iter()
            .map(|a| share * uniform + (1.0 - share) * a / total)
            .collect()
    }

    /// Draws the next cell.
    pub fn pick(&self, rng: &mut ChaCha8Rng) -> usize {
        let cells = self.last_reward.len();
        if rng.random::<f64>() < self.config.uniform_share {
            return super::sample_uniform(cells, rng);
        }
        super::sample_weighted(&self.progress(), rng)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;

    #[test]
    fn alp_on_a_known_sequence() {
        let mut alp = Alp::new(3, AlpConfig::default());
        assert_eq!(alp.probabilities(), vec![1.0 / 3.0; 3]);
        // Cell 0 learns: 10, 30, 40 -> progress 20, 10 -> ALP 15.
        for r in [10.0, 30.0, 40.0] {
            alp.record(0, r);
        }
        // Cell 1 forgets: 50, 45 -> progress 5 -> ALP 5. Cell 2 is seen once: ALP 0.
        alp.record(1, 50.0);
        alp.record(1, 45.0);
        alp.record(2, 70.0);
        assert_eq!(alp.progress(), vec![15.0, 5.0, 0.0]);
        let p = alp.probabilities();
        let u = 0.2 / 3.0;
        for (got, want) in p.iter().zip([u + 0.8 * 0.75, u + 0.8 * 0.25, u]) {
            assert!((got - want).abs() < 1e-12, "{got} vs {want}");
        }
        assert!((p.iter().sum::<f64>() - 1.0).abs() < 1e-12);
        // The window forgets old progress: four samples of 1 replace the 20 and 10.
        for r in [41.0, 40.0, 41.0, 40.0] {
            alp.record(0, r);
        }
        assert_eq!(alp.progress()[0], 1.0);
    }

    #[test]
    fn picks_follow_the_probabilities() {
        let mut alp = Alp::new(3, AlpConfig::default());
        for (cell, r) in [(0, 10.0), (0, 40.0), (1, 50.0), (1, 60.0)] {
            alp.record(cell, r);
        }
        let p = alp.probabilities();
        let mut rng = ChaCha8Rng::seed_from_u64(9);
        let mut counts = [0usize; 3];
        for _ in 0..50_000 {
            counts[alp.pick(&mut rng)] += 1;
        }
        for cell in 0..3 {
            let share = counts[cell] as f64 / 50_000.0;
            assert!(
                (share - p[cell]).abs() < 0.01,
                "cell {cell}: {share} vs {}",
                p[cell]
            );
        }
    }
}
