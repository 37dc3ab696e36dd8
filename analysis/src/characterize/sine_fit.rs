//! The least-squares sine `err = A·sin(ω·θ_deg + φ) + c` of the encoder
//! error against the angle, robot-balance paper Eq. 24 (§4.1, Fig. 4.5; the
//! paper used Matlab's cftool).

use nalgebra::{DMatrix, DVector, Matrix4, Vector4};
use serde::Serialize;

#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SineFit {
    /// A > 0, degrees.
    pub amplitude_deg: f64,
    /// ω > 0, radians per degree of angle.
    pub frequency_per_deg: f64,
    /// φ in (−π, π].
    pub phase_rad: f64,
    /// c, degrees.
    pub offset_deg: f64,
    /// √(Σr²/n), degrees.
    pub residual_rms_deg: f64,
    /// One-sigma standard errors of A, ω, φ, c from the residuals and the
    /// Jacobian at the optimum (s²·(JᵀJ)⁻¹ with s² = Σr²/(n − 4)).
    pub std_errors: [f64; 4],
    /// The parameter correlation matrix's largest off-diagonal |value|, and
    /// which pair it is (indices into A, ω, φ, c).
    pub max_correlation: f64,
    pub max_correlation_pair: [usize; 2],
    /// Condition number of the Jacobian with unit-norm columns: how far the
    /// four parameters are told apart by the angles the data covers.
    pub condition_number: f64,
    /// ω·(θ_max − θ_min) / 2π: the periods of the sine the data spans.
    pub periods_covered: f64,
    pub points: usize,
    pub iterations: usize,
}

impl SineFit {
    pub fn eval(&self, theta_deg: f64) -> f64 {
        self.amplitude_deg * (self.frequency_per_deg * theta_deg + self.phase_rad).sin() + self.offset_deg
    }
}

#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum FitError {
    #[error("{0} points; a sine of four parameters needs at least 5 (steps at 5 or more angles)")]
    TooFewPoints(usize),
    #[error("the angles span nothing (all equal); a sine against angle needs a spread of angles")]
    NoSpread,
    #[error("the fit did not converge to finite parameters")]
    Diverged,
}

/// Fits `y = A·sin(ω·x + φ) + c`. Start values come from a coarse grid over
/// ω, on which the model is linear in (A cos φ, A sin φ, c) and solved
/// exactly; the best grid point then seeds a Levenberg–Marquardt refinement
/// of all four. The grid runs from a quarter period over the data's span
/// (slower sines are indistinguishable from the offset) to the Nyquist
/// limit of the angle spacing.
pub fn fit_sine(x: &[f64], y: &[f64]) -> Result<SineFit, FitError> {
    let n = x.len().min(y.len());
    if n < 5 {
        return Err(FitError::TooFewPoints(n));
    }
    let (x, y) = (&x[..n], &y[..n]);
    let lo = x.iter().copied().fold(f64::INFINITY, f64::min);
    let hi = x.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    let span = hi - lo;
    // NaN counts as no spread.
    if span.is_nan() || span <= 0.0 {
        return Err(FitError::NoSpread);
    }
    let mut sorted = x.to_vec();
    sorted.sort_by(f64::total_cmp);
    sorted.dedup();
    let gaps: Vec<f64> = sorted.windows(2).map(|w| w[1] - w[0]).collect();
    let mut g = gaps.clone();
    g.sort_by(f64::total_cmp);
    let spacing = g[g.len() / 2];
    let (w_lo, w_hi) = (0.5 * std::f64::consts::PI / span, std::f64::consts::PI / spacing);
    let grid = 400;
    let mut best: Option<(f64, Vector4<f64>)> = None;
    for k in 0..=grid {
        let w = w_lo + (w_hi - w_lo) * k as f64 / grid as f64;
        let m = DMatrix::from_fn(n, 3, |i, j| match j {
            0 => (w * x[i]).sin(),
            1 => (w * x[i]).cos(),
            _ => 1.0,
        });
        let Ok(sol) = m.clone().svd(true, true).solve(&DVector::from_column_slice(y), 1e-12) else { continue };
        let ssr = (&m * &sol - DVector::from_column_slice(y)).norm_squared();
        if best.as_ref().is_none_or(|(s, _)| ssr < *s) {
            let (a, b) = (sol[0], sol[1]);
            best = Some((ssr, Vector4::new(a.hypot(b), w, b.atan2(a), sol[2])));
        }
    }
    let (_, mut p) = best.ok_or(FitError::Diverged)?;
    let residuals = |p: &Vector4<f64>| -> DVector<f64> {
        DVector::from_iterator(n, (0..n).map(|i| p[0] * (p[1] * x[i] + p[2]).sin() + p[3] - y[i]))
    };
    let jacobian = |p: &Vector4<f64>| -> DMatrix<f64> {
        DMatrix::from_fn(n, 4, |i, j| {
            let u = p[1] * x[i] + p[2];
            match j {
                0 => u.sin(),
                1 => p[0] * x[i] * u.cos(),
                2 => p[0] * u.cos(),
                _ => 1.0,
            }
        })
    };
    // Levenberg–Marquardt with Marquardt's diagonal scaling, which keeps ω
    // (per degree, ~1e-2) and the others (degrees, radians) on one footing.
    let mut lambda = 1e-3;
    let mut ssr = residuals(&p).norm_squared();
    let mut iterations = 0;
    for _ in 0..500 {
        iterations += 1;
        let j = jacobian(&p);
        let r = residuals(&p);
        let jtj: Matrix4<f64> = (j.transpose() * &j).fixed_view::<4, 4>(0, 0).into();
        let g: Vector4<f64> = (j.transpose() * &r).fixed_rows::<4>(0).into();
        let mut improved = false;
        while lambda < 1e12 {
            let mut a = jtj;
            for d in 0..4 {
                a[(d, d)] += lambda * jtj[(d, d)].max(1e-300);
            }
            let Some(step) = a.cholesky().map(|c| c.solve(&(-g))) else {
                lambda *= 10.0;
                continue;
            };
            let trial = p + step;
            let trial_ssr = residuals(&trial).norm_squared();
            if trial_ssr.is_finite() && trial_ssr <= ssr {
                let rel = step.component_div(&p.map(|v| v.abs().max(1e-12))).amax();
                p = trial;
                let gain = ssr - trial_ssr;
                ssr = trial_ssr;
                lambda = (lambda / 10.0).max(1e-15);
                improved = rel > 1e-13 && gain > 1e-30 * ssr.max(1e-300);
                break;
            }
            lambda *= 10.0;
        }
        if !improved {
            break;
        }
    }
    if !p.iter().all(|v| v.is_finite()) {
        return Err(FitError::Diverged);
    }
    // One parameter set per curve: A > 0, ω > 0, φ in (−π, π].
    if p[0] < 0.0 {
        p[0] = -p[0];
        p[2] += std::f64::consts::PI;
    }
    if p[1] < 0.0 {
        p[1] = -p[1];
        p[2] = std::f64::consts::PI - p[2];
    }
    p[2] = wrap_pi(p[2]);
    let j = jacobian(&p);
    let jtj: Matrix4<f64> = (j.transpose() * &j).fixed_view::<4, 4>(0, 0).into();
    let s2 = if n > 4 { ssr / (n - 4) as f64 } else { f64::NAN };
    let cov = jtj.try_inverse().map(|m| m * s2).unwrap_or(Matrix4::from_element(f64::NAN));
    let std_errors = [0, 1, 2, 3].map(|d| cov[(d, d)].sqrt());
    let (mut max_correlation, mut max_correlation_pair) = (0.0, [0, 1]);
    for a in 0..4 {
        for b in a + 1..4 {
            let c = (cov[(a, b)] / (cov[(a, a)] * cov[(b, b)]).sqrt()).abs();
            if c > max_correlation {
                (max_correlation, max_correlation_pair) = (c, [a, b]);
            }
        }
    }
    let mut scaled = j.clone();
    for mut col in scaled.column_iter_mut() {
        let norm = col.norm();
        if norm > 0.0 {
            col /= norm;
        }
    }
    let sv = scaled.singular_values();
    let condition_number = sv.max() / sv.min();
    Ok(SineFit {
        amplitude_deg: p[0],
        frequency_per_deg: p[1],
        phase_rad: p[2],
        offset_deg: p[3],
        residual_rms_deg: (ssr / n as f64).sqrt(),
        std_errors,
        max_correlation,
        max_correlation_pair,
        condition_number,
        periods_covered: p[1] * span / (2.0 * std::f64::consts::PI),
        points: n,
        iterations,
    })
}

fn wrap_pi(a: f64) -> f64 {
    let two_pi = 2.0 * std::f64::consts::PI;
    let w = a.rem_euclid(two_pi);
    if w > std::f64::consts::PI { w - two_pi } else { w }
}

/// The parameter names, in the order of [`SineFit::std_errors`].
pub const PARAMETERS: [&str; 4] = ["A", "ω", "φ", "c"];

#[cfg(test)]
mod tests {
    use super::*;

    fn eq24(theta: f64) -> f64 {
        7.07 * (0.0350 * theta + 1.43).sin() - 6.23
    }

    #[test]
    fn recovers_eq_24_exactly_from_noise_free_steps() {
        let x: Vec<f64> = (0..19).map(|k| 90.0 - 10.0 * k as f64).collect();
        let y: Vec<f64> = x.iter().map(|t| eq24(*t)).collect();
        let f = fit_sine(&x, &y).unwrap();
        assert!((f.amplitude_deg - 7.07).abs() < 1e-6, "{f:?}");
        assert!((f.frequency_per_deg - 0.0350).abs() < 1e-9, "{f:?}");
        assert!((f.phase_rad - 1.43).abs() < 1e-6, "{f:?}");
        assert!((f.offset_deg + 6.23).abs() < 1e-6, "{f:?}");
        assert!(f.residual_rms_deg < 1e-8, "{f:?}");
        assert!((f.periods_covered - 0.0350 * 180.0 / std::f64::consts::TAU).abs() < 1e-6);
    }

    #[test]
    fn recovers_other_parameters_and_normalises_signs() {
        // A negative amplitude and frequency describe the same curve as
        // their positive counterparts: the fit reports A, ω > 0.
        let x: Vec<f64> = (0..37).map(|k| -180.0 + 10.0 * k as f64).collect();
        let y: Vec<f64> = x.iter().map(|t| -3.0 * (-0.02 * t - 0.5).sin() + 1.0).collect();
        let f = fit_sine(&x, &y).unwrap();
        let again: Vec<f64> = x.iter().map(|t| f.eval(*t)).collect();
        assert!(y.iter().zip(&again).all(|(a, b)| (a - b).abs() < 1e-8));
        assert!((f.amplitude_deg - 3.0).abs() < 1e-6 && (f.frequency_per_deg - 0.02).abs() < 1e-9, "{f:?}");
        // −3·sin(−u − 0.5) = 3·sin(u + 0.5)
        assert!((f.phase_rad - 0.5).abs() < 1e-6, "{f:?}");
    }

    #[test]
    fn quantized_data_gives_standard_errors_that_cover_the_truth() {
        // Eq. 24 read through 4096 counts/rev, as the rig's encoder does.
        let lsb = 360.0 / 4096.0;
        let x: Vec<f64> = (0..19).map(|k| 90.0 - 10.0 * k as f64).collect();
        let y: Vec<f64> = x.iter().map(|t| ((t + eq24(*t)) / lsb).round() * lsb - t).collect();
        let f = fit_sine(&x, &y).unwrap();
        let truth = [7.07, 0.0350, 1.43, -6.23];
        let got = [f.amplitude_deg, f.frequency_per_deg, f.phase_rad, f.offset_deg];
        for d in 0..4 {
            assert!((got[d] - truth[d]).abs() < 4.0 * f.std_errors[d], "{} {f:?}", PARAMETERS[d]);
        }
        assert!(f.residual_rms_deg < lsb / 2.0, "{f:?}");
    }

    #[test]
    fn refuses_too_few_points_and_no_spread() {
        assert_eq!(fit_sine(&[1.0, 2.0, 3.0, 4.0], &[0.0; 4]).unwrap_err(), FitError::TooFewPoints(4));
        assert_eq!(fit_sine(&[1.0; 6], &[0.0, 1.0, 2.0, 3.0, 4.0, 5.0]).unwrap_err(), FitError::NoSpread);
    }
}
