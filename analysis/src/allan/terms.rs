//! The terms of the Allan-variance model (redundant-IMU paper §5.5, Eq.
//! 64–72) and the held-value sums both the fit and the estimates'
//! covariance take: the vocabulary below them both.

/// One term of the Allan-variance model.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Term {
    /// Slope −1, `ADEV = √3·Q/τ` (Eq. 64).
    Quantization,
    /// Slope −½, `ADEV = N/√τ` (Eq. 66).
    WhiteNoise,
    /// The Eq. 54 held-value process, σ and T.
    BiasInstability,
    /// Slope +½, `ADEV = K·√(τ/3)` (Eq. 70).
    RandomWalk,
    /// Slope +1, `ADEV = R·τ/√2` (Eq. 72).
    RateRamp,
}

impl Term {
    pub const ALL: [Term; 5] =
        [Term::Quantization, Term::WhiteNoise, Term::BiasInstability, Term::RandomWalk, Term::RateRamp];

    pub fn name(self) -> &'static str {
        match self {
            Term::Quantization => "quantization",
            Term::WhiteNoise => "white_noise",
            Term::BiasInstability => "bias_instability",
            Term::RandomWalk => "random_walk",
            Term::RateRamp => "rate_ramp",
        }
    }
}

/// `V(k)`, the variance of a sum of `k` samples of the unit held process
/// of `period` samples: `k + 2·Σ_{j<k} (k − j)·(1 − j/L)₊`. For a real
/// `k` each piece is continued as its polynomial (cubic up to the first
/// lag past the triangle, linear beyond), which the covariance's sums use.
pub(super) fn held_sum_variance(k: f64, period: f64) -> f64 {
    let k_max = (period.ceil() - 1.0).max(0.0);
    let big_m = (k - 1.0).min(k_max);
    let s1 = big_m * (big_m + 1.0) / 2.0;
    let s2 = big_m * (big_m + 1.0) * (2.0 * big_m + 1.0) / 6.0;
    k + 2.0 * (k * big_m - s1 - (k * s1 - s2) / period)
}
