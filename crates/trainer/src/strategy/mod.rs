//! The curriculum strategies: how the trainer picks the next cell.
//!
//! - [`Strategy::Random`]: uniform over the cells (the paper's baseline).
//! - [`scl`]: statistic curriculum learning, a softmax over each cell's trainer reward.
//! - [`alp`]: absolute learning progress per cell, sampled in proportion with a share of uniform picks.
//! - [`ddrl`]: a reinforcement learner (PPO) whose action, a point in `[-1, 1]^2`, names a cell.
//!
//! Every strategy draws its randomness from the trainer's seeded generator, so a run is reproducible.

pub mod alp;
pub mod ddrl;
pub mod scl;

use rand::Rng;
use rand_chacha::ChaCha8Rng;

/// A cell drawn with probability proportional to `weights` (non-negative, finite). Falls back to uniform
/// when they sum to zero.
pub fn sample_weighted(weights: &[f64], rng: &mut ChaCha8Rng) -> usize {
    let total: f64 = weights.iter().sum();
    if !(total.is_finite() && total > 0.0) {
        return rng.random_range(0..weights.len());
    }
    let mut target = rng.random::<f64>() * total;
    for (cell, weight) in weights.iter().enumerate() {
        if target < *weight {
            return cell;
        }
        target -= weight;
    }
    // Rounding left the target past the end: the last cell with weight.
    weights.iter().rposition(|w| *w > 0.0).unwrap_or(0)
}

/// A cell drawn uniformly.
pub fn sample_uniform(cells: usize, rng: &mut ChaCha8Rng) -> usize {
    rng.random_range(0..cells)
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;

    #[test]
    fn weighted_sampling_follows_the_weights() {
        let mut rng = ChaCha8Rng::seed_from_u64(1);
        let weights = [1.0, 0.0, 3.0];
        let mut counts = [0usize; 3];
        for _ in 0..40_000 {
            counts[sample_weighted(&weights, &mut rng)] += 1;
        }
        assert_eq!(counts[1], 0);
        let share = counts[2] as f64 / 40_000.0;
        assert!(
            (share - 0.75).abs() < 0.01,
            "share of the weight-3 cell {share}"
        );
        // All-zero weights: uniform.
        let mut seen = [false; 4];
        for _ in 0..200 {
            seen[sample_weighted(&[0.0; 4], &mut rng)] = true;
        }
        assert!(seen.iter().all(|s| *s));
    }
}
