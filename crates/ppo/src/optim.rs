//! Adam over the flat host parameter vector, and global gradient-norm clipping.
//!
//! Kept on the host (not candle's optimiser) so that its moments are plain vectors that checkpoints save
//! and restore exactly, and so that one update costs a single pass over memory instead of many tensor ops.

use serde::{Deserialize, Serialize};

/// Adam's state and constants (PyTorch's update rule with bias correction; no weight decay).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Adam {
    /// First-moment estimates.
    pub m: Vec<f32>,
    /// Second-moment estimates.
    pub v: Vec<f32>,
    /// Number of updates applied.
    pub step: u64,
    /// Exponential decay of the first moment.
    pub beta1: f64,
    /// Exponential decay of the second moment.
    pub beta2: f64,
    /// Added to the root of the second moment.
    pub eps: f64,
}

impl Adam {
    /// Fresh state for `n` parameters.
    pub fn new(n: usize, eps: f64) -> Self {
        Self {
            m: vec![0.0; n],
            v: vec![0.0; n],
            step: 0,
            beta1: 0.9,
            beta2: 0.999,
            eps,
        }
    }

    /// Applies one update with learning rate `lr` to `params` given `grads` (same length).
    pub fn update(&mut self, params: &mut [f32], grads: &[f32], lr: f64) {
        self.step += 1;
        let t = self.step as i32;
        let bias1 = 1.0 - self.beta1.powi(t);
        let bias2_sqrt = (1.0 - self.beta2.powi(t)).sqrt();
        let step_size = (lr / bias1) as f32;
        let (b1, b2) = (self.beta1 as f32, self.beta2 as f32);
        let (inv_bias2_sqrt, eps) = ((1.0 / bias2_sqrt) as f32, self.eps as f32);
        for (((p, g), m), v) in params
            .iter_mut()
            .zip(grads)
            .zip(&mut self.m)
            .zip(&mut self.v)
        {
            *m = b1 * *m + (1.0 - b1) * g;
            *v = b2 * *v + (1.0 - b2) * g * g;
            *p -= step_size * *m / (v.sqrt() * inv_bias2_sqrt + eps);
        }
    }
}

/// Scales `grads` so that their global L2 norm is at most `max_norm`; returns the norm before clipping.
pub fn clip_grad_norm(grads: &mut [f32], max_norm: f64) -> f64 {
    let norm = grads
        .iter()
        .map(|&g| f64::from(g) * f64::from(g))
        .sum::<f64>()
        .sqrt();
    // PyTorch's rule: scale by max_norm / (norm + 1e-6) when that is below 1.
    let coef = max_norm / (norm + 1e-6);
    if coef < 1.0 {
        for g in grads.iter_mut() {
            *g = (f64::from(*g) * coef) as f32;
        }
    }
    norm
}

/// L2 norm of a vector.
pub fn l2_norm(values: &[f32]) -> f64 {
    values
        .iter()
        .map(|&g| f64::from(g) * f64::from(g))
        .sum::<f64>()
        .sqrt()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn clipped_gradient_norm_is_at_most_the_limit() {
        let mut g: Vec<f32> = (0..100).map(|i| (i as f32 - 40.0) * 0.3).collect();
        let before = clip_grad_norm(&mut g, 0.5);
        assert!(before > 0.5);
        assert!(l2_norm(&g) <= 0.5);
        assert!(l2_norm(&g) > 0.499);
        let mut small = vec![0.1f32, 0.1];
        clip_grad_norm(&mut small, 0.5);
        assert_eq!(small, vec![0.1, 0.1]);
    }

    #[test]
    fn first_adam_step_moves_each_parameter_by_about_lr() {
        let mut adam = Adam::new(3, 1e-8);
        let mut p = vec![1.0f32, 1.0, 1.0];
        adam.update(&mut p, &[0.5, -2.0, 0.0], 0.01);
        assert!((p[0] - 0.99).abs() < 1e-6);
        assert!((p[1] - 1.01).abs() < 1e-6);
        assert_eq!(p[2], 1.0);
        assert_eq!(adam.step, 1);
    }
}
