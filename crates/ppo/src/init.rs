//! Orthogonal weight initialisation (Saxe et al.), as PyTorch's `orthogonal_` does it: a Gaussian matrix
//! orthonormalised, scaled by a gain.

use rand::Rng;
use rand_distr::StandardNormal;

/// A `rows x cols` row-major matrix whose rows (if `rows <= cols`) or columns (otherwise) are orthonormal,
/// times `gain`.
pub fn orthogonal(rows: usize, cols: usize, gain: f64, rng: &mut impl Rng) -> Vec<f32> {
    let (tall, short) = (rows.max(cols), rows.min(cols));
    // `short` vectors of length `tall`, orthonormalised by modified Gram-Schmidt (the sign convention of a
    // QR with positive diagonal, which is what PyTorch's sign correction produces).
    let mut vectors: Vec<Vec<f64>> = (0..short)
        .map(|_| {
            (0..tall)
                .map(|_| rng.sample::<f64, _>(StandardNormal))
                .collect()
        })
        .collect();
    for i in 0..short {
        for j in 0..i {
            let (done, rest) = vectors.split_at_mut(i);
            let dot: f64 = done[j].iter().zip(rest[0].iter()).map(|(a, b)| a * b).sum();
            for (x, q) in rest[0].iter_mut().zip(done[j].iter()) {
                *x -= dot * q;
            }
        }
        let norm = vectors[i]
            .iter()
            .map(|x| x * x)
            .sum::<f64>()
            .sqrt()
            .max(1e-12);
        for x in &mut vectors[i] {
            *x /= norm;
        }
    }
    let mut out = vec![0.0f32; rows * cols];
    for r in 0..rows {
        for c in 0..cols {
            let v = if rows <= cols {
                vectors[r][c]
            } else {
                vectors[c][r]
            };
            out[r * cols + c] = (v * gain) as f32;
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;

    fn gram(m: &[f32], rows: usize, cols: usize, by_rows: bool) -> Vec<f64> {
        let n = if by_rows { rows } else { cols };
        let at = |i: usize, k: usize| {
            if by_rows {
                m[i * cols + k]
            } else {
                m[k * cols + i]
            }
        };
        let len = if by_rows { cols } else { rows };
        let mut g = vec![0.0; n * n];
        for i in 0..n {
            for j in 0..n {
                g[i * n + j] = (0..len)
                    .map(|k| f64::from(at(i, k)) * f64::from(at(j, k)))
                    .sum();
            }
        }
        g
    }

    #[test]
    fn wide_and_tall_matrices_are_orthogonal_times_gain() {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(3);
        for (rows, cols, by_rows) in [(3, 7, true), (7, 3, false), (5, 5, true)] {
            let gain = 2.0f64.sqrt();
            let m = orthogonal(rows, cols, gain, &mut rng);
            let g = gram(&m, rows, cols, by_rows);
            let n = rows.min(cols);
            for i in 0..n {
                for j in 0..n {
                    let want = if i == j { gain * gain } else { 0.0 };
                    assert!(
                        (g[i * n + j] - want).abs() < 1e-5,
                        "{rows}x{cols} ({i},{j})"
                    );
                }
            }
        }
    }
}
