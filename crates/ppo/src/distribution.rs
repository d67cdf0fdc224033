//! Action distributions: a diagonal Gaussian with a state-independent log standard deviation (box actions)
//! and a categorical over logits (discrete actions). Sampling runs on plain slices for the acting loop;
//! log-probabilities and entropies run on candle tensors for the update.

use candle_core::{D, Result, Tensor};
use rand::Rng;
use rand_distr::StandardNormal;

/// `ln(2 pi) / 2`.
const HALF_LN_2PI: f64 = 0.918_938_533_204_672_7;

/// Draws `mean + exp(log_std) * N(0, 1)` per dimension into `out`.
pub fn sample_gaussian(mean: &[f32], log_std: &[f32], rng: &mut impl Rng, out: &mut [f32]) {
    for ((o, m), s) in out.iter_mut().zip(mean).zip(log_std) {
        let z: f32 = rng.sample(StandardNormal);
        *o = m + s.exp() * z;
    }
}

/// Draws an index with probability `softmax(logits)`.
pub fn sample_categorical(logits: &[f32], rng: &mut impl Rng) -> usize {
    let max = logits.iter().copied().fold(f32::NEG_INFINITY, f32::max);
    let weights: Vec<f64> = logits.iter().map(|&l| f64::from(l - max).exp()).collect();
    let total: f64 = weights.iter().sum();
    let mut u = rng.random::<f64>() * total;
    for (i, w) in weights.iter().enumerate() {
        if u < *w {
            return i;
        }
        u -= w;
    }
    logits.len().saturating_sub(1)
}

/// Log-density of `actions` (`[batch, dim]`) under `N(mean, exp(log_std)^2)` summed over dimensions:
/// shape `[batch]`. `log_std` has shape `[dim]`.
pub fn gaussian_log_prob(mean: &Tensor, log_std: &Tensor, actions: &Tensor) -> Result<Tensor> {
    let z = actions.sub(mean)?.broadcast_div(&log_std.exp()?)?;
    let per_dim = (z.sqr()? * -0.5)?.broadcast_sub(log_std)?;
    (per_dim.sum(D::Minus1)? - HALF_LN_2PI * log_std.dim(0)? as f64)?.contiguous()
}

/// Entropy of the diagonal Gaussian, `sum(log_std) + dim * (1 + ln 2 pi) / 2` (a scalar tensor).
pub fn gaussian_entropy(log_std: &Tensor) -> Result<Tensor> {
    log_std.sum_all()? + (0.5 + HALF_LN_2PI) * log_std.dim(0)? as f64
}

/// Log-probability of the chosen indices `actions` (`[batch]`, u32) under `softmax(logits)`: `[batch]`.
pub fn categorical_log_prob(logits: &Tensor, actions: &Tensor) -> Result<Tensor> {
    let log_p = candle_nn::ops::log_softmax(logits, D::Minus1)?;
    log_p.gather(&actions.unsqueeze(1)?, 1)?.squeeze(1)
}

/// Entropy of each row's categorical distribution: `[batch]`.
pub fn categorical_entropy(logits: &Tensor) -> Result<Tensor> {
    let log_p = candle_nn::ops::log_softmax(logits, D::Minus1)?;
    (log_p.exp()? * &log_p)?.sum(D::Minus1)?.neg()
}

#[cfg(test)]
mod tests {
    use super::*;
    use candle_core::Device;
    use rand::SeedableRng;

    #[test]
    fn gaussian_log_prob_and_entropy_match_closed_forms() -> Result<()> {
        let dev = Device::Cpu;
        let mean = Tensor::new(&[[0.5f32, -1.0], [0.0, 2.0]], &dev)?;
        let log_std_v = [0.3f32, -0.7];
        let log_std = Tensor::new(&log_std_v, &dev)?;
        let actions = Tensor::new(&[[1.0f32, -1.5], [-0.2, 2.0]], &dev)?;
        let got = gaussian_log_prob(&mean, &log_std, &actions)?.to_vec1::<f32>()?;
        let rows = [([0.5f64, -1.0], [1.0f64, -1.5]), ([0.0, 2.0], [-0.2, 2.0])];
        for (row, (m, a)) in rows.iter().enumerate() {
            let mut want = 0.0f64;
            for d in 0..2 {
                let s = f64::from(log_std_v[d]).exp();
                // density of a normal: exp(-(a-m)^2 / (2 s^2)) / (s sqrt(2 pi))
                want += (-(a[d] - m[d]).powi(2) / (2.0 * s * s)).exp().ln()
                    - (s * (2.0 * std::f64::consts::PI).sqrt()).ln();
            }
            assert!(
                (f64::from(got[row]) - want).abs() < 1e-5,
                "row {row}: {} vs {want}",
                got[row]
            );
        }
        let entropy = gaussian_entropy(&log_std)?.to_scalar::<f32>()?;
        let want: f64 = log_std_v
            .iter()
            .map(|&l| {
                0.5 * (2.0
                    * std::f64::consts::PI
                    * std::f64::consts::E
                    * f64::from(l).exp().powi(2))
                .ln()
            })
            .sum();
        assert!((f64::from(entropy) - want).abs() < 1e-5);
        Ok(())
    }

    #[test]
    fn categorical_log_prob_and_entropy_match_closed_forms() -> Result<()> {
        let dev = Device::Cpu;
        let logits = Tensor::new(&[[1.0f32, 2.0, 0.5]], &dev)?;
        let actions = Tensor::new(&[1u32], &dev)?;
        let e: Vec<f64> = [1.0f64, 2.0, 0.5].iter().map(|x| x.exp()).collect();
        let z: f64 = e.iter().sum();
        let p: Vec<f64> = e.iter().map(|x| x / z).collect();
        let lp = categorical_log_prob(&logits, &actions)?.to_vec1::<f32>()?;
        assert!((f64::from(lp[0]) - p[1].ln()).abs() < 1e-6);
        let h = categorical_entropy(&logits)?.to_vec1::<f32>()?;
        let want: f64 = -p.iter().map(|q| q * q.ln()).sum::<f64>();
        assert!((f64::from(h[0]) - want).abs() < 1e-6);
        Ok(())
    }

    #[test]
    fn samplers_follow_their_distributions() {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(9);
        let n = 20_000;
        let mut counts = [0usize; 3];
        for _ in 0..n {
            counts[sample_categorical(&[0.0, 1.0, -1.0], &mut rng)] += 1;
        }
        let e = [1.0f64, 1f64.exp(), (-1f64).exp()];
        let z: f64 = e.iter().sum();
        for i in 0..3 {
            assert!((counts[i] as f64 / n as f64 - e[i] / z).abs() < 0.015);
        }
        let mut sum = 0.0f64;
        let mut sq = 0.0f64;
        let mut out = [0.0f32];
        for _ in 0..n {
            sample_gaussian(&[1.0], &[0.5f32.ln()], &mut rng, &mut out);
            sum += f64::from(out[0]);
            sq += f64::from(out[0]).powi(2);
        }
        let mean = sum / n as f64;
        let var = sq / n as f64 - mean * mean;
        assert!((mean - 1.0).abs() < 0.02 && (var - 0.25).abs() < 0.02);
    }
}
