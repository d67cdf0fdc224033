//! Running statistics for observation normalisation and reward scaling (as Gymnasium's
//! `NormalizeObservation` and `NormalizeReward` wrappers do it), kept in f64 and saved in checkpoints.

use serde::{Deserialize, Serialize};

/// Small constant added to variances before taking square roots.
const VAR_EPSILON: f64 = 1e-8;
/// Initial pseudo-count, so the first batch does not divide by zero.
const INITIAL_COUNT: f64 = 1e-4;

/// Per-dimension running mean and variance, merged batch by batch (Chan et al.'s parallel update).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RunningMeanStd {
    /// Running mean per dimension.
    pub mean: Vec<f64>,
    /// Running (population) variance per dimension.
    pub var: Vec<f64>,
    /// Number of samples seen (starts at a tiny pseudo-count).
    pub count: f64,
}

impl RunningMeanStd {
    /// Statistics for `dim`-dimensional samples: mean 0, variance 1.
    pub fn new(dim: usize) -> Self {
        Self {
            mean: vec![0.0; dim],
            var: vec![1.0; dim],
            count: INITIAL_COUNT,
        }
    }

    /// Merges a batch of samples laid out row by row (`batch.len()` a multiple of the dimension).
    pub fn update(&mut self, batch: &[f64]) {
        let dim = self.mean.len();
        if dim == 0 || batch.len() < dim {
            return;
        }
        let rows = batch.len() / dim;
        let n = rows as f64;
        for d in 0..dim {
            let column = || batch.chunks_exact(dim).map(move |row| row[d]);
            let batch_mean = column().sum::<f64>() / n;
            let batch_var = column().map(|x| (x - batch_mean).powi(2)).sum::<f64>() / n;
            let delta = batch_mean - self.mean[d];
            let total = self.count + n;
            let m2 =
                self.var[d] * self.count + batch_var * n + delta * delta * self.count * n / total;
            self.mean[d] += delta * n / total;
            self.var[d] = m2 / total;
        }
        self.count += n;
    }

    /// Standard deviation per dimension (with the small epsilon inside the root).
    pub fn std(&self, d: usize) -> f64 {
        (self.var[d] + VAR_EPSILON).sqrt()
    }
}

/// Normalises observations by running mean and standard deviation, then clips them.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ObsNormalizer {
    /// The statistics of raw observations.
    pub stats: RunningMeanStd,
    /// Normalised values are clipped to `[-clip, clip]`.
    pub clip: f64,
}

impl ObsNormalizer {
    /// A normaliser for `dim`-dimensional observations.
    pub fn new(dim: usize, clip: f64) -> Self {
        Self {
            stats: RunningMeanStd::new(dim),
            clip,
        }
    }

    /// Adds a batch of raw observations (row-major) to the statistics.
    pub fn update(&mut self, batch: &[f32]) {
        let as_f64: Vec<f64> = batch.iter().map(|&x| f64::from(x)).collect();
        self.stats.update(&as_f64);
    }

    /// Normalises raw observations (row-major, any number of rows) in place.
    pub fn normalize(&self, obs: &mut [f32]) {
        let dim = self.stats.mean.len();
        if dim == 0 {
            return;
        }
        for row in obs.chunks_exact_mut(dim) {
            for (d, x) in row.iter_mut().enumerate() {
                let z = (f64::from(*x) - self.stats.mean[d]) / self.stats.std(d);
                *x = z.clamp(-self.clip, self.clip) as f32;
            }
        }
    }
}

/// Scales rewards by the running standard deviation of the discounted return, then clips them.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RewardScaler {
    /// Statistics of the per-environment discounted returns.
    pub stats: RunningMeanStd,
    /// The discounted return accumulated so far in each environment's current episode.
    pub returns: Vec<f64>,
    /// Discount factor of the tracked return.
    pub gamma: f64,
    /// Scaled rewards are clipped to `[-clip, clip]`.
    pub clip: f64,
}

impl RewardScaler {
    /// A scaler for `n_envs` parallel environments.
    pub fn new(n_envs: usize, gamma: f64, clip: f64) -> Self {
        Self {
            stats: RunningMeanStd::new(1),
            returns: vec![0.0; n_envs],
            gamma,
            clip,
        }
    }

    /// Scales one step's rewards (one per environment) in place, updating the statistics first; an
    /// environment whose episode ended (`done`) starts a fresh discounted return on its next step.
    pub fn scale(&mut self, rewards: &mut [f64], done: &[bool]) {
        for (ret, &r) in self.returns.iter_mut().zip(rewards.iter()) {
            *ret = *ret * self.gamma + r;
        }
        self.stats.update(&self.returns);
        let std = self.stats.std(0);
        for r in rewards.iter_mut() {
            *r = (*r / std).clamp(-self.clip, self.clip);
        }
        for (ret, &d) in self.returns.iter_mut().zip(done) {
            if d {
                *ret = 0.0;
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn batched_updates_agree_with_direct_moments() {
        let data: Vec<f64> = (0..40)
            .map(|i| ((i * 37) % 11) as f64 * 0.3 - 1.0)
            .collect();
        let mut rms = RunningMeanStd::new(2);
        for chunk in data.chunks(8) {
            rms.update(chunk);
        }
        for d in 0..2 {
            let col: Vec<f64> = data.chunks(2).map(|r| r[d]).collect();
            let mean = col.iter().sum::<f64>() / col.len() as f64;
            let var = col.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / col.len() as f64;
            // The initial pseudo-count (variance 1, mean 0) perturbs the result only slightly.
            assert!((rms.mean[d] - mean).abs() < 1e-4);
            assert!((rms.var[d] - var).abs() < 1e-4);
        }
    }

    #[test]
    fn normalised_observations_are_clipped() {
        let mut norm = ObsNormalizer::new(1, 2.0);
        norm.update(&[0.0, 1.0, 0.0, 1.0]);
        let mut obs = [100.0f32, 0.5];
        norm.normalize(&mut obs);
        assert_eq!(obs[0], 2.0);
        assert!(obs[1].abs() < 1e-3);
    }

    #[test]
    fn reward_scale_resets_return_at_episode_end() {
        let mut scaler = RewardScaler::new(2, 0.5, 10.0);
        let mut r = [1.0, 2.0];
        scaler.scale(&mut r, &[true, false]);
        assert_eq!(scaler.returns, vec![0.0, 2.0]);
        let mut r = [1.0, 2.0];
        scaler.scale(&mut r, &[false, false]);
        assert_eq!(scaler.returns, vec![1.0, 3.0]);
    }
}
