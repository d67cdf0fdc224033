//! Statistic curriculum learning (paper section III): no network, a random draw whose probabilities grow
//! with each cell's trainer reward.
//!
//! The rule (the paper states only that the probability grows with the last trainer reward; this is ours):
//! `p(c) = exp(r(c) / T) / sum_k exp(r(k) / T)`, where `r(c)` is the trainer reward function applied to cell
//! `c`'s observation (eq. 1, the mean student reward the last time `c` was trained) and `T` is the temperature
//! in student-reward points. For Friendly and Adversarial, `r(c)` is exactly the last trainer reward the cell
//! earned; for Dynamic it is re-evaluated with the current sign, so after the switch every cell is judged
//! adversarially (not only those trained since). Untrained cells observe the table's initial value (0).

use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};

/// The default temperature: 10 student-reward points (the student's reward spans about -25..100, so a cell
/// 10 points better is e = 2.7 times as likely).
pub const DEFAULT_TEMPERATURE: f64 = 10.0;

/// SCL's only parameter.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct SclConfig {
    /// Softmax temperature in student-reward points (positive).
    pub temperature: f64,
}

impl Default for SclConfig {
    fn default() -> Self {
        SclConfig {
            temperature: DEFAULT_TEMPERATURE,
        }
    }
}

/// The softmax probabilities of the cells for their trainer rewards.
pub fn probabilities(trainer_rewards: &[f64], temperature: f64) -> Vec<f64> {
    let max = trainer_rewards
        .iter()
        .copied()
        .fold(f64::NEG_INFINITY, f64::max);
    // Subtracting the maximum keeps exp() in range; the probabilities are unchanged.
    let weights: Vec<f64> = trainer_rewards
        .iter()
        .map(|r| ((r - max) / temperature).exp())
        .collect();
    let total: f64 = weights.iter().sum();
    weights.into_iter().map(|w| w / total).collect()
}

/// Draws a cell for the given trainer rewards.
pub fn pick(trainer_rewards: &[f64], config: &SclConfig, rng: &mut ChaCha8Rng) -> usize {
    super::sample_weighted(&probabilities(trainer_rewards, config.temperature), rng)
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;

    #[test]
    fn probabilities_for_a_known_reward_table() {
        // Rewards 0, 10, 20 at T = 10: weights 1, e, e^2 over 1 + e + e^2.
        let p = probabilities(&[0.0, 10.0, 20.0], 10.0);
        let e = std::f64::consts::E;
        let z = 1.0 + e + e * e;
        for (got, want) in p.iter().zip([1.0 / z, e / z, e * e / z]) {
            assert!((got - want).abs() < 1e-12, "{got} vs {want}");
        }
        // Equal rewards: uniform. A huge temperature: nearly uniform. A tiny one: the best cell.
        assert_eq!(probabilities(&[5.0; 4], 10.0), vec![0.25; 4]);
        let flat = probabilities(&[0.0, 100.0], 1e9);
        assert!((flat[0] - 0.5).abs() < 1e-6);
        let sharp = probabilities(&[0.0, 100.0, 99.0], 0.01);
        assert!(sharp[1] > 0.999_999);
        // Extreme rewards do not overflow.
        let p = probabilities(&[1e6, -1e6], 1.0);
        assert_eq!(p, vec![1.0, 0.0]);
    }

    #[test]
    fn adversarial_rewards_favour_the_weak_cell() {
        // Student rewards 80, 20: adversarial trainer rewards -80, -20; the weak cell gets e^6 times the weight.
        let config = SclConfig::default();
        let mut rng = ChaCha8Rng::seed_from_u64(3);
        let mut weak = 0;
        for _ in 0..10_000 {
            if pick(&[-80.0, -20.0], &config, &mut rng) == 1 {
                weak += 1;
            }
        }
        let expected = 1.0 / (1.0 + (-6.0f64).exp());
        assert!((weak as f64 / 10_000.0 - expected).abs() < 0.01);
    }
}
