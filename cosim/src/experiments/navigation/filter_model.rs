//! What the navigation filter is told of its sensors, derived from the
//! error model the emulated sensors carry (redundant-IMU seed §5.3): the
//! filter's per-axis white noise and Gauss–Markov bias (§2.5.1, Eq. 36)
//! from the terms the truth has.
//!
//! - white noise: the density as is;
//! - bias instability (σ held for `period_s`, Eq. 54): a Gauss–Markov bias
//!   of that σ with τ = the period;
//! - a Gauss–Markov bias: as is (with a bias instability too, the two σ²
//!   add and τ is their σ²-weighted mean);
//! - bias random walk: as is;
//! - the random constant σ (and a constant bias, which the filter does not
//!   know either): the bias's σ at switch-on;
//! - an axis without noise (the ideal preset): [`AxisModel::white`] of a
//!   tiny density, so that the filter stays well posed;
//! - the triad's first-order bandwidth: as is, for the navigator to undo
//!   its lag, unless the experiment says not to.
//!
//! What the filter does not model (scale factors, misalignment,
//! g-sensitivity, quantization) stays unmodelled: the truth is the full
//! model.

use models::sensors::imu::{AxisErrors, ImuErrors, TriadErrors};
use navigation::{AxisModel, SensorModel};

/// The white-noise density given an axis that has none, unit/√Hz.
pub const TINY_WHITE_NOISE_DENSITY: f64 = 1e-9;

/// The filter's model of one axis.
pub fn axis_model(a: &AxisErrors) -> AxisModel {
    let mut m = AxisModel::white(a.white_noise_density.max(TINY_WHITE_NOISE_DENSITY));
    let mut parts: Vec<(f64, f64)> = Vec::new();
    if let Some(bi) = a.bias_instability.filter(|b| b.sigma > 0.0) {
        parts.push((bi.sigma * bi.sigma, bi.period_s));
    }
    if let Some(gm) = a.bias_gauss_markov.filter(|g| g.sigma > 0.0) {
        parts.push((gm.sigma * gm.sigma, gm.tau_s));
    }
    let variance: f64 = parts.iter().map(|p| p.0).sum();
    if variance > 0.0 {
        m.bias_sigma = variance.sqrt();
        m.bias_tau_s = parts.iter().map(|(v, tau)| v * tau).sum::<f64>() / variance;
    }
    m.bias_random_walk_per_sqrt_s = a.bias_random_walk_per_sqrt_s;
    m.initial_bias_sigma = a.bias_random_constant_sigma.hypot(a.bias_constant);
    m
}

/// The filter's model of a whole IMU: each axis's terms, and its triad's
/// bandwidth when the navigator is to undo its lag (`compensate_bandwidth`).
pub fn sensor_model(errors: &ImuErrors, compensate_bandwidth: bool) -> SensorModel {
    let triad = |t: &TriadErrors| {
        t.axes.each_ref().map(|a| AxisModel {
            bandwidth_hz: if compensate_bandwidth { t.bandwidth_hz } else { 0.0 },
            ..axis_model(a)
        })
    };
    SensorModel { gyro: triad(&errors.gyro), accel: triad(&errors.accel) }
}

#[cfg(test)]
mod tests {
    use super::*;
    use models::sensors::imu::{BiasInstability, GaussMarkov, Preset};

    #[test]
    fn the_xsens_preset_maps_term_by_term() {
        let e = Preset::XsensMti.errors();
        let m = sensor_model(&e, false);
        let g = &e.gyro.axes[0];
        let bi = g.bias_instability.unwrap();
        assert_eq!(m.gyro[0].white_noise_density, g.white_noise_density);
        assert_eq!(m.gyro[0].bias_sigma, bi.sigma);
        // The correlation time is a variance-weighted mean of the parts'
        // (one part here): equal to rounding.
        assert!((m.gyro[0].bias_tau_s - bi.period_s).abs() < 1e-12 * bi.period_s);
        assert_eq!(m.gyro[0].bias_random_walk_per_sqrt_s, g.bias_random_walk_per_sqrt_s);
        assert_eq!(m.gyro[0].initial_bias_sigma, 0.0);
        // The accelerometers differ per axis (Table 3): z has no random walk.
        assert!((m.accel[1].bias_tau_s - 9.0).abs() < 1e-12 * 9.0);
        assert_eq!(m.accel[2].bias_random_walk_per_sqrt_s, 0.0);
        assert_eq!(m.accel[0].white_noise_density, 7.2e-3);
        // The bandwidth only when the navigator is to undo it.
        assert!(m.gyro.iter().chain(&m.accel).all(|a| a.bandwidth_hz == 0.0));
        let m = sensor_model(&e, true);
        assert!(m.gyro.iter().all(|a| a.bandwidth_hz == e.gyro.bandwidth_hz && a.bandwidth_hz > 0.0));
        assert!(m.accel.iter().all(|a| a.bandwidth_hz == e.accel.bandwidth_hz && a.bandwidth_hz > 0.0));
    }

    #[test]
    fn an_ideal_axis_is_white_and_tiny_and_the_constants_start_the_bias() {
        let m = sensor_model(&Preset::Ideal.errors(), true);
        for a in m.gyro.iter().chain(&m.accel) {
            assert_eq!(*a, AxisModel::white(TINY_WHITE_NOISE_DENSITY));
        }
        let a = AxisErrors {
            white_noise_density: 1e-3,
            bias_constant: 3e-3,
            bias_random_constant_sigma: 4e-3,
            bias_instability: Some(BiasInstability { sigma: 1.0, period_s: 10.0 }),
            bias_gauss_markov: Some(GaussMarkov { sigma: 1.0, tau_s: 30.0 }),
            ..Default::default()
        };
        let m = axis_model(&a);
        assert!((m.initial_bias_sigma - 5e-3).abs() < 1e-15);
        assert!((m.bias_sigma - 2f64.sqrt()).abs() < 1e-15);
        assert!((m.bias_tau_s - 20.0).abs() < 1e-12);
    }
}
