//! What the navigation filter assumes of its sensors: per sensing axis a
//! white noise and a bias that wanders as a first-order Gauss–Markov
//! process (redundant-IMU seed Eq. 36, §2.5.1: "only a bias term is
//! considered"), plus a random walk and a turn-on spread.
//!
//! This is the filter's model, not the truth: the emulated sensors carry
//! the full error model of §5.3 (`models::sensors::imu`), and a
//! [`SensorModel`] is derived from it by whoever builds the experiment.
//!
//! Beyond the seed: the sensing element's first-order bandwidth, whose lag
//! the navigator undoes (see [`AxisModel::bandwidth_hz`]).

/// One sensing axis, in its unit (rad/s for a gyro, m/s² for an
/// accelerometer).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AxisModel {
    /// White-noise density, unit/√Hz: a sample at rate fs has σ·√fs.
    pub white_noise_density: f64,
    /// Steady-state σ of the Gauss–Markov bias, unit.
    pub bias_sigma: f64,
    /// Its correlation time 1/β, s (> 0).
    pub bias_tau_s: f64,
    /// The bias's random walk, unit/√s.
    pub bias_random_walk_per_sqrt_s: f64,
    /// σ of the bias at switch-on on top of the Gauss–Markov part, unit.
    pub initial_bias_sigma: f64,
    /// First-order bandwidth of the sensing element before its noise is
    /// added, Hz; 0 for none. The navigator inverts the discrete lag: its
    /// delay (≈ 0.9 ms for 40 Hz at 100 Hz) is the same in every sensor of
    /// one model, so it does not average down with redundancy, and a
    /// turning body's attitude and velocity would trail by ω·delay and
    /// a·delay. The inverse's gain is 1 at low frequency, so the
    /// integrated noise the filter's white model describes is unchanged.
    pub bandwidth_hz: f64,
}

impl AxisModel {
    /// A noise-only axis: no bias to estimate beyond a tiny one, so that
    /// the filter stays well posed.
    pub fn white(white_noise_density: f64) -> Self {
        Self {
            white_noise_density,
            bias_sigma: 0.0,
            bias_tau_s: 3600.0,
            bias_random_walk_per_sqrt_s: 0.0,
            initial_bias_sigma: 0.0,
            bandwidth_hz: 0.0,
        }
    }

    /// The lead that undoes the bandwidth's lag on samples `dt_s` apart:
    /// y_k = y_{k−1} + α(x_k − y_{k−1}) gives x_k = y_k + c·(y_k − y_{k−1})
    /// with c = (1 − α)/α, α = 1 − exp(−2π·f·dt). 0 with no bandwidth.
    pub fn lag_lead(&self, dt_s: f64) -> f64 {
        if self.bandwidth_hz > 0.0 {
            let alpha = 1.0 - (-2.0 * std::f64::consts::PI * self.bandwidth_hz * dt_s).exp();
            (1.0 - alpha) / alpha
        } else {
            0.0
        }
    }

    /// The σ of the bias when the filter starts.
    pub fn bias_sigma_at_start(&self) -> f64 {
        self.bias_sigma.hypot(self.initial_bias_sigma)
    }

    /// The bias's process-noise density, unit²/s: 2βσ² of the Gauss–Markov
    /// part plus the random walk's.
    pub fn bias_process_noise(&self) -> f64 {
        2.0 * self.bias_sigma * self.bias_sigma / self.bias_tau_s
            + self.bias_random_walk_per_sqrt_s * self.bias_random_walk_per_sqrt_s
    }

    /// Refuses a model the filter cannot use; `field` names the axis in the
    /// error (`imus[0].gyro[2]`).
    pub(crate) fn validate(&self, field: &str) -> Result<(), AxisModelError> {
        let ok = |v: f64| v.is_finite() && v >= 0.0;
        let field = || field.to_string();
        if !(ok(self.white_noise_density) && self.white_noise_density > 0.0) {
            return Err(AxisModelError::WhiteNoiseDensity { field: field(), value: self.white_noise_density });
        }
        if !(ok(self.bias_sigma) && ok(self.bias_random_walk_per_sqrt_s) && ok(self.initial_bias_sigma)) {
            return Err(AxisModelError::BiasSigmas { field: field() });
        }
        if !(self.bias_tau_s.is_finite() && self.bias_tau_s > 0.0) {
            return Err(AxisModelError::BiasTau { field: field(), value: self.bias_tau_s });
        }
        if !ok(self.bandwidth_hz) {
            return Err(AxisModelError::Bandwidth { field: field(), value: self.bandwidth_hz });
        }
        Ok(())
    }
}

/// An [`AxisModel`] the filter cannot use; `field` names the axis.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum AxisModelError {
    #[error("{field}.white_noise_density = {value} must be finite and > 0")]
    WhiteNoiseDensity { field: String, value: f64 },
    /// `bias_sigma`, `bias_random_walk_per_sqrt_s` or `initial_bias_sigma`.
    #[error("{field}: bias σ, random walk and initial σ must be finite and >= 0")]
    BiasSigmas { field: String },
    #[error("{field}.bias_tau_s = {value} must be finite and > 0")]
    BiasTau { field: String, value: f64 },
    #[error("{field}.bandwidth_hz = {value} must be finite and >= 0")]
    Bandwidth { field: String, value: f64 },
}

/// A whole IMU as the filter sees it: x, y, z of its gyro and its
/// accelerometer triads, in the sensor's axes.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SensorModel {
    pub gyro: [AxisModel; 3],
    pub accel: [AxisModel; 3],
}
