//! Overlapping Allan deviation of a rate series and the noise terms it
//! identifies (redundant-IMU paper §5.5–5.6, Eq. 58–74).
//!
//! The deviation is the overlapping estimator (NIST SP 1065 Eq. 11) on the
//! octave cluster sizes `m = 1, 2, 4, …`, the same taus and values as
//! `allantools.oadev(y, rate, data_type="freq", taus="octave")`.
//! Identification fits the whole Allan-variance model at once, see
//! [`identify`]; its intervals weigh the covariance of the estimates
//! between taus, see [`avar_covariance`].

mod covariance;
mod fit;
mod terms;

pub use covariance::{NoiseModel, avar_covariance, expected_avar};
pub use fit::{Identified, IdentifyOptions, Term, TermFit, bias_instability_avar, identify, term_avar};

/// The fewest samples the CLI and [`identify`] accept: 32 give five octave
/// taus, about the least a five-term model can be weighed against.
pub const MIN_SAMPLES: usize = 32;

/// An Allan-deviation curve: one row per cluster size.
#[derive(Debug, Clone, PartialEq)]
pub struct AllanCurve {
    pub rate_hz: f64,
    /// Samples of the rate series the curve comes from.
    pub n_samples: usize,
    /// Cluster sizes, samples.
    pub m: Vec<usize>,
    /// `m / rate`, s.
    pub taus_s: Vec<f64>,
    /// Overlapping Allan deviation, in the series' unit.
    pub adev: Vec<f64>,
    /// One-sigma error bar of `adev`: `adev / √(2(N/m − 1))` (Eq. 74).
    pub adev_err: Vec<f64>,
}

/// The octave cluster sizes allantools chooses for `taus="octave"` on a rate
/// series of `n_samples`: `2^k` for `k = 0 ..= ⌊log2(N + 1)⌋` (it counts the
/// N + 1 phase points), keeping `m < N + 1` and dropping every `m` that
/// leaves fewer than two second differences (`N + 1 − 2m ≤ 1`).
pub fn octave_m(n_samples: usize) -> Vec<usize> {
    let phase_len = n_samples + 1;
    let max_k = usize::BITS - 1 - phase_len.leading_zeros();
    (0..=max_k).map(|k| 1usize << k).filter(|&m| m < phase_len && phase_len.saturating_sub(2 * m) > 1).collect()
}

/// Overlapping Allan deviation of the rate series `y` sampled at `rate_hz`,
/// at the octave taus. See [`oadev_at`].
pub fn oadev(y: &[f64], rate_hz: f64) -> AllanCurve {
    oadev_at(y, rate_hz, &octave_m(y.len()))
}

/// Overlapping Allan deviation at the cluster sizes `m` (those leaving fewer
/// than two second differences are skipped).
///
/// Why the phase: with `x` the running integral of `y`, the difference of
/// two adjacent cluster means (Eq. 59) is `(x[i+2m] − 2x[i+m] + x[i]) / (m·τ0)`,
/// so every tau costs one O(N) pass over one buffer instead of O(N·m).
/// The mean is removed before integrating, as allantools does, so that a
/// large bias (gravity on an accelerometer) does not eat the phase's digits.
pub fn oadev_at(y: &[f64], rate_hz: f64, m: &[usize]) -> AllanCurve {
    let dt_s = 1.0 / rate_hz;
    let mean = y.iter().sum::<f64>() / y.len().max(1) as f64;
    let mut phase = Vec::with_capacity(y.len() + 1);
    phase.push(0.0);
    let mut acc = 0.0;
    for v in y {
        acc += v - mean;
        phase.push(acc * dt_s);
    }
    let mut curve = AllanCurve {
        rate_hz,
        n_samples: y.len(),
        m: Vec::new(),
        taus_s: Vec::new(),
        adev: Vec::new(),
        adev_err: Vec::new(),
    };
    // Each tau is its own pass over the phase: on every core, in order.
    use rayon::prelude::*;
    let kept: Vec<usize> = m.iter().copied().filter(|&mj| mj > 0 && phase.len() >= 2 * mj + 2).collect();
    let sums: Vec<f64> =
        kept.par_iter().map(|&mj| second_difference_sum_sq(&phase, mj, phase.len() - 2 * mj)).collect();
    for (&mj, &s) in kept.iter().zip(&sums) {
        let n = phase.len() - 2 * mj;
        let adev = (s / (2.0 * n as f64)).sqrt() / mj as f64 * rate_hz;
        curve.m.push(mj);
        curve.taus_s.push(mj as f64 / rate_hz);
        curve.adev.push(adev);
        curve.adev_err.push(adev * relative_error(y.len(), mj));
    }
    curve
}

/// `Σ (x[i+2m] − 2x[i+m] + x[i])²` over `i < n`. Four accumulators let the
/// compiler vectorise the loop and keep the rounding of a million-term sum
/// near that of numpy's pairwise one.
fn second_difference_sum_sq(x: &[f64], m: usize, n: usize) -> f64 {
    let (x0, x1, x2) = (&x[..n], &x[m..m + n], &x[2 * m..2 * m + n]);
    let mut acc = [0.0f64; 4];
    let chunks = n / 4;
    for c in 0..chunks {
        for (l, a) in acc.iter_mut().enumerate() {
            let i = 4 * c + l;
            let d = x2[i] - 2.0 * x1[i] + x0[i];
            *a += d * d;
        }
    }
    let mut tail = 0.0;
    for i in 4 * chunks..n {
        let d = x2[i] - 2.0 * x1[i] + x0[i];
        tail += d * d;
    }
    (acc[0] + acc[1]) + (acc[2] + acc[3]) + tail
}

/// Relative one-sigma error of an Allan deviation from clusters of `m`
/// samples out of `n_samples`: `1/√(2(N/m − 1))` (Eq. 74). Infinite when
/// fewer than two clusters fit.
pub fn relative_error(n_samples: usize, m: usize) -> f64 {
    let clusters = n_samples as f64 / m as f64;
    if clusters > 1.0 { 1.0 / (2.0 * (clusters - 1.0)).sqrt() } else { f64::INFINITY }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn octave_taus_as_allantools_chooses_them() {
        // N = 1000: phase has 1001 points, log2 → 9, m = 1..512; 512 leaves
        // 1001 − 1024 < 2 differences and 256 leaves 489.
        assert_eq!(octave_m(1000), vec![1, 2, 4, 8, 16, 32, 64, 128, 256]);
        // N = 1023: 1024 phase points, k up to 10; 512 leaves 0 differences.
        assert_eq!(*octave_m(1023).last().unwrap(), 256);
        assert_eq!(octave_m(3), vec![1]);
        assert!(octave_m(2).is_empty());
    }

    #[test]
    fn equals_direct_cluster_means() {
        // A deterministic, irregular series against Eq. 59 computed the slow way.
        let y: Vec<f64> = (0..4096).map(|i| ((i * 7919) % 101) as f64 / 101.0 - 0.5).collect();
        let c = oadev(&y, 10.0);
        for (k, &m) in c.m.iter().enumerate() {
            // Direct Eq. 59 with overlapping clusters, O(N·m).
            let means: Vec<f64> = (0..=y.len() - m).map(|i| y[i..i + m].iter().sum::<f64>() / m as f64).collect();
            let d: Vec<f64> = (0..means.len() - m).map(|i| means[i + m] - means[i]).collect();
            let avar = d.iter().map(|v| v * v).sum::<f64>() / (2.0 * d.len() as f64);
            let rel = (c.adev[k] - avar.sqrt()).abs() / avar.sqrt();
            assert!(rel < 1e-9, "m={m}: {} vs {}", c.adev[k], avar.sqrt());
            assert!((c.taus_s[k] - m as f64 / 10.0).abs() < 1e-15);
        }
    }
}
