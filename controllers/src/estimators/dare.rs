//! The discrete algebraic Riccati equation, solved by the structure-preserving
//! doubling algorithm (SDA; Chu, Fan & Lin, 2005).
//!
//! Hand-written because no maintained nalgebra-based crate solves the DARE,
//! and nalgebra has no ordered Schur form for the usual symplectic-pencil
//! method. SDA needs only products and inverses of N×N matrices and converges
//! quadratically. The result is checked against SciPy's
//! `solve_discrete_are` in `tests/kalman_gain.rs`.

use nalgebra::{DMatrix, DVector, SMatrix};
use thiserror::Error;

#[derive(Debug, Clone, PartialEq, Error)]
pub enum DareError {
    #[error("the Riccati iteration met a singular matrix; check that R is positive definite")]
    Singular,
    #[error("the Riccati iteration did not converge in {0} doublings; is (A, C) detectable and (A, G) stabilisable?")]
    NoConvergence(usize),
    #[error("the Riccati solution leaves a residual of {0:e}; the model is ill-posed")]
    Residual(f64),
}

const MAX_DOUBLINGS: usize = 100;

/// Solves `X = Aᵀ·X·(I + G·X)⁻¹·A + H` for the stabilising `X`, where
/// `G = B·R⁻¹·Bᵀ` and `H = Q` give the control form
/// `X = AᵀXA − AᵀXB(R + BᵀXB)⁻¹BᵀXA + Q`.
pub fn solve_sda<const N: usize>(
    a: &SMatrix<f64, N, N>,
    g: &SMatrix<f64, N, N>,
    h: &SMatrix<f64, N, N>,
) -> Result<SMatrix<f64, N, N>, DareError> {
    let eye = SMatrix::<f64, N, N>::identity();
    let (mut ak, mut gk, mut hk) = (*a, *g, *h);
    for _ in 0..MAX_DOUBLINGS {
        let w_inv = (eye + gk * hk).try_inverse().ok_or(DareError::Singular)?;
        let a_next = ak * w_inv * ak;
        let g_next = gk + ak * w_inv * gk * ak.transpose();
        let h_next = hk + ak.transpose() * hk * w_inv * ak;
        if !h_next.iter().all(|v| v.is_finite()) {
            return Err(DareError::Singular);
        }
        let change = (h_next - hk).norm();
        let scale = h_next.norm().max(f64::MIN_POSITIVE);
        ak = a_next;
        gk = (g_next + g_next.transpose()) * 0.5;
        hk = (h_next + h_next.transpose()) * 0.5;
        if change <= 1e-15 * scale {
            return Ok(hk);
        }
    }
    Err(DareError::NoConvergence(MAX_DOUBLINGS))
}

/// The steady-state covariance and gains of a discrete Kalman filter, in the
/// form MATLAB's `kalman` returns them for `x[k+1] = Ax + Bu + Gw`,
/// `y = Cx + v`, `E[wwᵀ] = Qn`, `E[vvᵀ] = Rn`, no cross-covariance.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct SteadyStateGains<const N: usize> {
    /// Prior covariance `P = E[(x − x̂[k|k−1])(…)ᵀ]`, MATLAB's `P`.
    pub p: SMatrix<f64, N, N>,
    /// Filter gain `L = A·P·Cᵀ·(C·P·Cᵀ + Rn)⁻¹` of the one-step predictor
    /// `x̂[k+1|k] = A·x̂[k|k−1] + B·u + L·(y − C·x̂[k|k−1])`, MATLAB's `L`.
    pub l: SMatrix<f64, N, N>,
    /// Innovation gain `M = P·Cᵀ·(C·P·Cᵀ + Rn)⁻¹` of the update
    /// `x̂[k|k] = x̂[k|k−1] + M·(y − C·x̂[k|k−1])`, MATLAB's `M`.
    pub m: SMatrix<f64, N, N>,
    /// Innovation covariance `S = C·P·Cᵀ + Rn`.
    pub s: SMatrix<f64, N, N>,
}

/// Solves the filter DARE `P = APAᵀ − APCᵀ(CPCᵀ + R)⁻¹CPAᵀ + Q̄` with
/// `Q̄ = G·Qn·Gᵀ`, the dual of the control form with `A → Aᵀ`, `B → Cᵀ`.
pub fn kalman_steady_state<const N: usize>(
    a: &SMatrix<f64, N, N>,
    c: &SMatrix<f64, N, N>,
    q_bar: &SMatrix<f64, N, N>,
    r: &SMatrix<f64, N, N>,
) -> Result<SteadyStateGains<N>, DareError> {
    let r_inv = r.try_inverse().ok_or(DareError::Singular)?;
    let g = c.transpose() * r_inv * c;
    let mut p = solve_sda(&a.transpose(), &g, q_bar)?;
    // Doubling reaches the solution to a few parts in 1e8 when the filter has
    // a pole near the unit circle, as the paper's nearly noise-free ZMP mode
    // does. Newton steps on the residual (Hewer's iteration) polish it to
    // rounding: each solves the Stein equation ΔP − F·ΔP·Fᵀ = residual(P)
    // for the closed-loop F = A − L·C.
    let residual_of = |p: &SMatrix<f64, N, N>| -> Result<(SMatrix<f64, N, N>, SMatrix<f64, N, N>), DareError> {
        let s_inv = (c * p * c.transpose() + r).try_inverse().ok_or(DareError::Singular)?;
        let l = a * p * c.transpose() * s_inv;
        let res = a * p * a.transpose() - l * c * p * a.transpose() + q_bar - p;
        Ok((res, a - l * c))
    };
    let tolerance = |p: &SMatrix<f64, N, N>| 1e-13 * p.norm().max(q_bar.norm()).max(1e-300);
    for _ in 0..4 {
        let (res, f) = residual_of(&p)?;
        if res.norm() <= tolerance(&p) {
            break;
        }
        let kron = DMatrix::from_fn(N * N, N * N, |i, j| f[(i % N, j % N)] * f[(i / N, j / N)]);
        let lhs = DMatrix::identity(N * N, N * N) - kron;
        let rhs = DVector::from_column_slice(res.as_slice());
        let dp = lhs.lu().solve(&rhs).ok_or(DareError::Singular)?;
        let dp = SMatrix::<f64, N, N>::from_column_slice(dp.as_slice());
        p += (dp + dp.transpose()) * 0.5;
    }
    let (res, _) = residual_of(&p)?;
    if res.norm().is_nan() || res.norm() > 1e3 * tolerance(&p) {
        return Err(DareError::Residual(res.norm()));
    }
    let s = c * p * c.transpose() + r;
    let s_inv = s.try_inverse().ok_or(DareError::Singular)?;
    let m = p * c.transpose() * s_inv;
    let l = a * m;
    Ok(SteadyStateGains { p, l, m, s })
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::Matrix2;

    #[test]
    fn matches_the_mathworks_dare_example() {
        // The example of MathWorks' `dare` documentation page, whose printed
        // solution is X = [4.7687 0.9438; 0.9438 3.2369].
        let a = Matrix2::new(-0.9, -0.3, 0.7, 0.1);
        let b = nalgebra::Vector2::new(1.0, 1.0);
        let q = Matrix2::new(1.0, 0.0, 0.0, 3.0);
        let r = 0.1;
        let g = b * b.transpose() / r;
        let x = solve_sda(&a, &g, &q).unwrap();
        let expected = Matrix2::new(4.7687, 0.9438, 0.9438, 3.2369);
        assert!((x - expected).abs().max() < 1e-4, "{x}");
    }

    #[test]
    fn agrees_with_plain_riccati_iteration() {
        let a = Matrix2::new(1.02, 0.1, 0.0, 0.97);
        let c = Matrix2::new(1.0, 0.0, 0.0, 0.0);
        let mut r = Matrix2::identity();
        r[(0, 0)] = 0.04;
        let q = Matrix2::new(1e-4, 0.0, 0.0, 1e-3);
        let gains = kalman_steady_state(&a, &c, &q, &r).unwrap();
        let mut p = Matrix2::identity();
        for _ in 0..20_000 {
            let s = c * p * c.transpose() + r;
            p = a * p * a.transpose() - a * p * c.transpose() * s.try_inverse().unwrap() * c * p * a.transpose() + q;
        }
        assert!((gains.p - p).abs().max() < 1e-12 * p.abs().max(), "{} vs {}", gains.p, p);
    }
}
