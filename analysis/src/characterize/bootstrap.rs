//! Bootstrap of the regression slope of the per-step error std against the
//! angle, robot-balance paper §4.1 (Fig. 4.7): 1000 resamples "with some
//! (random) data points repeated and others missing", one line fitted to
//! each. The paper's slopes centre on 0 at ~1e-4 (degree of std per degree).

use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::Serialize;

use super::ols_slope;

#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Bootstrap {
    pub seed: u64,
    pub resamples: usize,
    /// The slope of the data as recorded.
    pub slope: f64,
    pub mean_slope: f64,
    pub std_slope: f64,
    /// 2.5 % and 97.5 % percentiles of the resampled slopes.
    pub interval_95: [f64; 2],
    /// Whether 0 lies in the 95 % interval: no evidence of a correlation.
    pub zero_inside: bool,
    #[serde(skip)]
    pub slopes: Vec<f64>,
}

#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum BootstrapError {
    #[error("{0} points; a regression slope needs at least 3 at 2 or more angles")]
    TooFewPoints(usize),
}

/// `resamples` slopes of `y` against `x`, each from `x.len()` pairs drawn
/// with replacement by a ChaCha8 generator seeded with `seed`: the same
/// inputs and seed give the same slopes on every machine. A draw whose
/// angles are all equal has no slope and is drawn again.
pub fn bootstrap_slopes(x: &[f64], y: &[f64], resamples: usize, seed: u64) -> Result<Bootstrap, BootstrapError> {
    let n = x.len().min(y.len());
    let slope = match ols_slope(&x[..n], &y[..n]) {
        Some(s) if n >= 3 => s,
        _ => return Err(BootstrapError::TooFewPoints(n)),
    };
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut slopes = Vec::with_capacity(resamples);
    let (mut xs, mut ys) = (vec![0.0; n], vec![0.0; n]);
    while slopes.len() < resamples {
        for k in 0..n {
            let i = rng.random_range(0..n);
            (xs[k], ys[k]) = (x[i], y[i]);
        }
        if let Some(s) = ols_slope(&xs, &ys) {
            slopes.push(s);
        }
    }
    let (mean_slope, std_slope) = super::mean_std(&slopes);
    let mut sorted = slopes.clone();
    sorted.sort_by(f64::total_cmp);
    let interval_95 = [percentile(&sorted, 0.025), percentile(&sorted, 0.975)];
    Ok(Bootstrap {
        seed,
        resamples,
        slope,
        mean_slope,
        std_slope,
        interval_95,
        zero_inside: interval_95[0] <= 0.0 && 0.0 <= interval_95[1],
        slopes,
    })
}

/// Linear interpolation between order statistics of a sorted sample.
fn percentile(sorted: &[f64], q: f64) -> f64 {
    if sorted.is_empty() {
        return f64::NAN;
    }
    let pos = q * (sorted.len() - 1) as f64;
    let (i, frac) = (pos.floor() as usize, pos.fract());
    if i + 1 < sorted.len() { sorted[i] * (1.0 - frac) + sorted[i + 1] * frac } else { sorted[i] }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn reproducible_and_centred_on_the_slope_given() {
        let x: Vec<f64> = (0..19).map(|k| 90.0 - 10.0 * k as f64).collect();
        // A slope of 1e-4 °/° with a ±0.003 ripple.
        let y: Vec<f64> = x.iter().enumerate().map(|(k, a)| 0.03 + 1e-4 * a + 0.003 * (k as f64 * 2.3).sin()).collect();
        let a = bootstrap_slopes(&x, &y, 1000, 7).unwrap();
        let b = bootstrap_slopes(&x, &y, 1000, 7).unwrap();
        assert_eq!(a, b);
        assert_eq!(a.slopes, b.slopes);
        assert_eq!(a.slopes.len(), 1000);
        let c = bootstrap_slopes(&x, &y, 1000, 8).unwrap();
        assert_ne!(a.slopes, c.slopes);
        assert!((a.slope - 1e-4).abs() < 2e-5, "{}", a.slope);
        assert!((a.mean_slope - a.slope).abs() < 0.2 * a.std_slope, "{a:?}");
        assert!(a.interval_95[0] < a.slope && a.slope < a.interval_95[1] && !a.zero_inside, "{a:?}");
    }

    #[test]
    fn flat_data_centres_on_zero() {
        let x: Vec<f64> = (0..19).map(|k| 90.0 - 10.0 * k as f64).collect();
        let y: Vec<f64> = (0..19).map(|k| 0.03 + 0.003 * (k as f64 * 2.3).sin()).collect();
        let a = bootstrap_slopes(&x, &y, 1000, 1).unwrap();
        assert!(a.zero_inside && a.mean_slope.abs() < 3e-5, "{a:?}");
    }

    #[test]
    fn refuses_too_few_points() {
        assert!(bootstrap_slopes(&[1.0, 2.0], &[1.0, 2.0], 10, 0).is_err());
        assert!(bootstrap_slopes(&[1.0; 5], &[1.0, 2.0, 3.0, 4.0, 5.0], 10, 0).is_err());
    }
}
