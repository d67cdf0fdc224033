//! The tanh activation, shared by the candle graph and the plain-Rust acting forward.
//!
//! glibc's `tanhf` cost more than every matrix product together in a profile of CartPole training (the
//! networks are tiny; about 1.4 million activations per iteration). This version is branch-light and
//! accurate to a few 1e-7: an odd Taylor polynomial near 0, and `(e - 1) / (e + 1)` with `e = exp(2|x|)`
//! from a range-reduced polynomial elsewhere.

use candle_core::{CpuStorage, CustomOp1, CustomOp2, Layout, Result, Shape, Tensor};

/// Beyond this magnitude tanh rounds to ±1 in f32.
const SATURATION: f32 = 9.0;
/// Below this magnitude the Taylor series is used (its first omitted term is below 1e-9 here).
const SMALL: f32 = 0.25;
const LN2_HI: f32 = 0.693_145_75;
const LN2_LO: f32 = 1.428_606_8e-6;
const INV_LN2: f32 = std::f32::consts::LOG2_E;

/// `exp(y)` for `0 <= y <= 2 * SATURATION`: `2^k * exp(r)` with `|r| <= ln2 / 2` and a degree-7 Taylor
/// polynomial for `exp(r)` (relative error about 1e-8 before rounding).
#[inline]
fn exp_positive(y: f32) -> f32 {
    // Round y / ln2 to the nearest integer k with the 1.5 * 2^23 trick: after the addition the low mantissa
    // bits of `t` hold k (pure float and integer arithmetic, so the loop vectorises; `as i32` would not).
    const ROUND: f32 = 12_582_912.0;
    let t = y * INV_LN2 + ROUND;
    let kf = t - ROUND;
    let r = (y - kf * LN2_HI) - kf * LN2_LO;
    let p = 1.0
        + r * (1.0
            + r * (0.5
                + r * (1.0 / 6.0
                    + r * (1.0 / 24.0
                        + r * (1.0 / 120.0 + r * (1.0 / 720.0 + r * (1.0 / 5040.0)))))));
    // 2^k: the biased exponent k + 127 in the exponent field.
    let scale = f32::from_bits(t.to_bits().wrapping_sub(ROUND.to_bits()).wrapping_add(127) << 23);
    p * scale
}

/// Hyperbolic tangent (NaN stays NaN). Both branches are computed and one is selected, so loops over it
/// vectorise.
#[inline]
pub fn tanh(x: f32) -> f32 {
    let a = x.abs().min(SATURATION);
    // tanh a = a - a^3/3 + 2a^5/15 - 17a^7/315 + 62a^9/2835 - 1382a^11/155925 near 0
    let s = a * a;
    let series = a
        * (1.0
            + s * (-1.0 / 3.0
                + s * (2.0 / 15.0
                    + s * (-17.0 / 315.0 + s * (62.0 / 2835.0 + s * (-1382.0 / 155_925.0))))));
    let e = exp_positive(2.0 * a);
    let ratio = (e - 1.0) / (e + 1.0);
    let magnitude = if a < SMALL { series } else { ratio };
    let signed = magnitude.copysign(x);
    if x.is_nan() { x } else { signed }
}

/// Applies [`tanh`] to every element (vectorised with AVX2 where available; the results are the same
/// either way, since no operation is fused).
pub fn tanh_in_place(values: &mut [f32]) {
    pulp::Arch::new().dispatch(|| {
        for v in values.iter_mut() {
            *v = tanh(*v);
        }
    });
}

/// The candle operation: forward with [`tanh`], backward `grad * (1 - y^2)`.
struct FastTanh;

impl CustomOp1 for FastTanh {
    fn name(&self) -> &'static str {
        "fast-tanh"
    }

    fn cpu_fwd(&self, storage: &CpuStorage, layout: &Layout) -> Result<(CpuStorage, Shape)> {
        let CpuStorage::F32(data) = storage else {
            candle_core::bail!("fast-tanh supports f32 tensors only");
        };
        let Some((start, end)) = layout.contiguous_offsets() else {
            candle_core::bail!("fast-tanh needs a contiguous tensor");
        };
        let mut out = data[start..end].to_vec();
        tanh_in_place(&mut out);
        Ok((CpuStorage::F32(out), layout.shape().clone()))
    }

    fn bwd(&self, _arg: &Tensor, res: &Tensor, grad_res: &Tensor) -> Result<Option<Tensor>> {
        Ok(Some(
            grad_res
                .contiguous()?
                .apply_op2_no_bwd(&res.contiguous()?, &TanhGrad)?,
        ))
    }
}

/// The tanh backward in one pass: `grad * (1 - y^2)` from the output `y` (instead of three tensor ops).
struct TanhGrad;

impl CustomOp2 for TanhGrad {
    fn name(&self) -> &'static str {
        "fast-tanh-grad"
    }

    fn cpu_fwd(
        &self,
        grad: &CpuStorage,
        grad_layout: &Layout,
        out: &CpuStorage,
        out_layout: &Layout,
    ) -> Result<(CpuStorage, Shape)> {
        let (CpuStorage::F32(g), CpuStorage::F32(y)) = (grad, out) else {
            candle_core::bail!("fast-tanh-grad supports f32 tensors only");
        };
        let (Some((gs, ge)), Some((ys, ye))) = (
            grad_layout.contiguous_offsets(),
            out_layout.contiguous_offsets(),
        ) else {
            candle_core::bail!("fast-tanh-grad needs contiguous tensors");
        };
        if ge - gs != ye - ys {
            candle_core::bail!("fast-tanh-grad: gradient and output differ in size");
        }
        let result: Vec<f32> = g[gs..ge]
            .iter()
            .zip(&y[ys..ye])
            .map(|(g, y)| g * (1.0 - y * y))
            .collect();
        Ok((CpuStorage::F32(result), grad_layout.shape().clone()))
    }
}

/// Differentiable tanh of a tensor (f32, CPU).
pub fn tanh_tensor(xs: &Tensor) -> Result<Tensor> {
    xs.contiguous()?.apply_op1(FastTanh)
}

/// Appends a column of ones to a `[rows, cols]` f32 matrix (so that a bias can ride in the weight matrix);
/// the backward drops that column.
struct AppendOnes;

impl CustomOp1 for AppendOnes {
    fn name(&self) -> &'static str {
        "append-ones"
    }

    fn cpu_fwd(&self, storage: &CpuStorage, layout: &Layout) -> Result<(CpuStorage, Shape)> {
        let CpuStorage::F32(data) = storage else {
            candle_core::bail!("append-ones supports f32 tensors only");
        };
        let (rows, cols) = layout.shape().dims2()?;
        let Some((start, end)) = layout.contiguous_offsets() else {
            candle_core::bail!("append-ones needs a contiguous tensor");
        };
        let mut out = Vec::with_capacity(rows * (cols + 1));
        for row in data[start..end].chunks_exact(cols.max(1)).take(rows) {
            out.extend_from_slice(&row[..cols]);
            out.push(1.0);
        }
        if cols == 0 {
            out.resize(rows, 1.0);
        }
        Ok((CpuStorage::F32(out), Shape::from((rows, cols + 1))))
    }

    fn bwd(&self, arg: &Tensor, _res: &Tensor, grad_res: &Tensor) -> Result<Option<Tensor>> {
        let cols = arg.dim(1)?;
        Ok(Some(grad_res.narrow(1, 0, cols)?.contiguous()?))
    }
}

/// `[x, 1]`: the matrix with a ones column appended (differentiable with respect to `x`).
pub fn append_ones(xs: &Tensor) -> Result<Tensor> {
    xs.contiguous()?.apply_op1(AppendOnes)
}

#[cfg(test)]
mod tests {
    use super::*;
    use candle_core::{Device, Var};

    #[test]
    fn agrees_with_std_tanh_everywhere() {
        let mut worst = 0.0f64;
        for i in -200_000..=200_000 {
            let x = i as f32 * 1e-4;
            let err = (f64::from(tanh(x)) - f64::from(x).tanh()).abs();
            worst = worst.max(err);
        }
        assert!(worst < 3e-7, "worst absolute error {worst}");
        for x in [1e-8f32, 1e-3, 0.2499, 0.2501] {
            let rel = (f64::from(tanh(x)) / f64::from(x).tanh() - 1.0).abs();
            assert!(rel < 3e-7, "relative error {rel} at {x}");
        }
        assert_eq!(tanh(50.0), 1.0);
        assert_eq!(tanh(-50.0), -1.0);
        assert!(tanh(f32::NAN).is_nan());
    }

    #[test]
    fn tensor_version_has_the_tanh_gradient() -> Result<()> {
        let x = Var::new(&[-1.5f32, 0.1, 2.0], &Device::Cpu)?;
        let y = tanh_tensor(x.as_tensor())?;
        let grads = y.sum_all()?.backward()?;
        let g = grads
            .get(x.as_tensor())
            .map(|g| g.to_vec1::<f32>())
            .transpose()?
            .unwrap_or_default();
        for (gi, xi) in g.iter().zip([-1.5f64, 0.1, 2.0]) {
            let want = 1.0 - xi.tanh().powi(2);
            assert!((f64::from(*gi) - want).abs() < 1e-6);
        }
        Ok(())
    }
}
