//! The MEMS inertial-sensor error model of the redundant-IMU paper (§5.3,
//! Eq. 48–55), for one triad of gyros or of accelerometers:
//!
//! `ŵ = M·SF·w + B + WN` (Eq. 48), with the misalignment `M` (Eq. 49), the
//! scale factor `SF = 1 + S_C + S_RC + S_GM + S_RW` (Eq. 50–52), the bias
//! `B = B_C + B_RC + B_GM + B_RW + B_BI (+ B_GS·f for gyros)` (Eq. 53–54) and
//! white noise `WN = σ·w_k` (Eq. 55). Every term is switchable (zero is off).
//! Beyond the seed: a first-order bandwidth, range saturation and
//! quantization, as a real part has.

use rand::Rng;
use rand_distr::{Distribution, StandardNormal};

use crate::params::{self, ParamError};

/// A first-order Gauss–Markov process `ẋ = −x/τ + w` (Eq. 51), given by its
/// steady-state standard deviation and its correlation time.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct GaussMarkov {
    pub sigma: f64,
    pub tau_s: f64,
}

/// The paper's bias instability (Eq. 54): a new `N(0, σ²)` value every
/// `period_s`, held in between.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct BiasInstability {
    pub sigma: f64,
    pub period_s: f64,
}

/// The error terms of one sensor axis. Biases and noise are in the sensor's
/// unit (rad/s, m/s²); scale factors are dimensionless.
#[derive(Debug, Clone, Copy, PartialEq, Default, serde::Serialize, serde::Deserialize)]
pub struct AxisErrors {
    /// `S_C`.
    pub scale_constant: f64,
    /// σ of `S_RC`, a constant drawn once per run.
    pub scale_random_constant_sigma: f64,
    /// `S_GM`.
    pub scale_gauss_markov: Option<GaussMarkov>,
    /// `S_RW`: its rate of growth, 1/√s.
    pub scale_random_walk_per_sqrt_s: f64,
    /// `B_C`.
    pub bias_constant: f64,
    /// σ of `B_RC`, drawn once per run.
    pub bias_random_constant_sigma: f64,
    /// `B_GM`.
    pub bias_gauss_markov: Option<GaussMarkov>,
    /// `B_RW` ("rate random walk"): unit/√s, the Allan deviation's +½ slope.
    pub bias_random_walk_per_sqrt_s: f64,
    /// `B_BI` (Eq. 54).
    pub bias_instability: Option<BiasInstability>,
    /// White-noise density, unit/√Hz: a sample at rate fs has σ·√fs.
    pub white_noise_density: f64,
}

/// A triad's error model.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct TriadErrors {
    pub axes: [AxisErrors; 3],
    /// The six small misalignment angles of Eq. 49, rad:
    /// `[yx, zx, xy, zy, xz, yz]`, axis i's sensitivity to axis j being `ij`.
    pub misalignment_rad: [f64; 6],
    /// Gyro g-sensitivity `B_GS`, (unit)/(m/s²), row i for axis i; zero for
    /// accelerometers.
    pub g_sensitivity: [[f64; 3]; 3],
    /// First-order bandwidth of the sensing element, Hz; 0 for none.
    pub bandwidth_hz: f64,
    /// Full-scale range, ±unit; 0 for unlimited. Beyond it the output clips.
    pub range: f64,
    /// Output resolution, unit; 0 for none.
    pub quantization_lsb: f64,
}

impl Default for TriadErrors {
    /// An ideal triad.
    fn default() -> Self {
        Self {
            axes: [AxisErrors::default(); 3],
            misalignment_rad: [0.0; 6],
            g_sensitivity: [[0.0; 3]; 3],
            bandwidth_hz: 0.0,
            range: 0.0,
            quantization_lsb: 0.0,
        }
    }
}

/// The running state of a triad's random processes.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct TriadState {
    scale_rc: [f64; 3],
    bias_rc: [f64; 3],
    scale_gm: [f64; 3],
    bias_gm: [f64; 3],
    scale_rw: [f64; 3],
    bias_rw: [f64; 3],
    bias_bi: [f64; 3],
    next_bi_s: [f64; 3],
    filtered: Option<[f64; 3]>,
}

fn normal<R: Rng + ?Sized>(rng: &mut R) -> f64 {
    StandardNormal.sample(rng)
}

impl TriadErrors {
    pub fn validate(&self) -> Result<(), ParamError> {
        for a in &self.axes {
            params::non_negative("scale_random_constant_sigma", a.scale_random_constant_sigma)?;
            params::non_negative("scale_random_walk_per_sqrt_s", a.scale_random_walk_per_sqrt_s)?;
            params::non_negative("bias_random_constant_sigma", a.bias_random_constant_sigma)?;
            params::non_negative("bias_random_walk_per_sqrt_s", a.bias_random_walk_per_sqrt_s)?;
            params::non_negative("white_noise_density", a.white_noise_density)?;
            params::finite("scale_constant", a.scale_constant)?;
            params::finite("bias_constant", a.bias_constant)?;
            for gm in [a.scale_gauss_markov, a.bias_gauss_markov].into_iter().flatten() {
                params::non_negative("gauss_markov_sigma", gm.sigma)?;
                params::positive("gauss_markov_tau_s", gm.tau_s)?;
            }
            if let Some(bi) = a.bias_instability {
                params::non_negative("bias_instability_sigma", bi.sigma)?;
                params::positive("bias_instability_period_s", bi.period_s)?;
            }
        }
        for m in self.misalignment_rad {
            params::finite("misalignment_rad", m)?;
        }
        params::non_negative("bandwidth_hz", self.bandwidth_hz)?;
        params::non_negative("range", self.range)?;
        params::non_negative("quantization_lsb", self.quantization_lsb)?;
        Ok(())
    }

    /// A run's initial state: the random constants drawn, the Gauss–Markov
    /// processes started in their steady state, the walks at zero.
    pub fn start<R: Rng + ?Sized>(&self, rng: &mut R) -> TriadState {
        let mut s = TriadState {
            scale_rc: [0.0; 3],
            bias_rc: [0.0; 3],
            scale_gm: [0.0; 3],
            bias_gm: [0.0; 3],
            scale_rw: [0.0; 3],
            bias_rw: [0.0; 3],
            bias_bi: [0.0; 3],
            next_bi_s: [0.0; 3],
            filtered: None,
        };
        for (i, a) in self.axes.iter().enumerate() {
            // Draw every value whether or not its term is on, so that
            // switching one term changes no other.
            let draws = [normal(rng), normal(rng), normal(rng), normal(rng)];
            s.scale_rc[i] = a.scale_random_constant_sigma * draws[0];
            s.bias_rc[i] = a.bias_random_constant_sigma * draws[1];
            s.scale_gm[i] = a.scale_gauss_markov.map_or(0.0, |g| g.sigma * draws[2]);
            s.bias_gm[i] = a.bias_gauss_markov.map_or(0.0, |g| g.sigma * draws[3]);
        }
        s
    }

    fn misalignment(&self) -> [[f64; 3]; 3] {
        let [yx, zx, xy, zy, xz, yz] = self.misalignment_rad;
        // Eq. 49: unit diagonal, the small angles off it.
        [[1.0, -xy, xz], [yx, 1.0, -yz], [-zx, zy, 1.0]]
    }

    /// One sample at time `t_s`, `dt_s` after the previous: the ideal
    /// reading `ideal` made real. `specific_force` feeds the gyros'
    /// g-sensitivity.
    pub fn sample<R: Rng + ?Sized>(
        &self,
        s: &mut TriadState,
        ideal: [f64; 3],
        specific_force: [f64; 3],
        t_s: f64,
        dt_s: f64,
        rng: &mut R,
    ) -> [f64; 3] {
        // Advance every random process by one sample (draws in a fixed order).
        for (i, a) in self.axes.iter().enumerate() {
            let n: [f64; 5] = [normal(rng), normal(rng), normal(rng), normal(rng), normal(rng)];
            if let Some(g) = a.scale_gauss_markov {
                let phi = (-dt_s / g.tau_s).exp();
                s.scale_gm[i] = phi * s.scale_gm[i] + g.sigma * (1.0 - phi * phi).sqrt() * n[0];
            }
            if let Some(g) = a.bias_gauss_markov {
                let phi = (-dt_s / g.tau_s).exp();
                s.bias_gm[i] = phi * s.bias_gm[i] + g.sigma * (1.0 - phi * phi).sqrt() * n[1];
            }
            s.scale_rw[i] += a.scale_random_walk_per_sqrt_s * dt_s.sqrt() * n[2];
            s.bias_rw[i] += a.bias_random_walk_per_sqrt_s * dt_s.sqrt() * n[3];
            if let Some(bi) = a.bias_instability
                && t_s >= s.next_bi_s[i]
            {
                s.bias_bi[i] = bi.sigma * n[4];
                s.next_bi_s[i] = (t_s / bi.period_s).floor() * bi.period_s + bi.period_s;
            }
        }
        // The sensing element: M·SF·w (Eq. 48), then its bandwidth.
        let m = self.misalignment();
        let mut scaled = [0.0; 3];
        for i in 0..3 {
            let a = &self.axes[i];
            scaled[i] = (1.0 + a.scale_constant + s.scale_rc[i] + s.scale_gm[i] + s.scale_rw[i]) * ideal[i];
        }
        let mut sensed = [0.0; 3];
        for i in 0..3 {
            sensed[i] = (0..3).map(|j| m[i][j] * scaled[j]).sum();
        }
        if self.bandwidth_hz > 0.0 {
            let alpha = 1.0 - (-2.0 * std::f64::consts::PI * self.bandwidth_hz * dt_s).exp();
            let prev = s.filtered.unwrap_or(sensed);
            for i in 0..3 {
                sensed[i] = prev[i] + alpha * (sensed[i] - prev[i]);
            }
            s.filtered = Some(sensed);
        }
        // Bias, g-sensitivity and white noise; then the converter.
        let rate = 1.0 / dt_s;
        let mut out = [0.0; 3];
        for i in 0..3 {
            let a = &self.axes[i];
            let g_sens: f64 = (0..3).map(|j| self.g_sensitivity[i][j] * specific_force[j]).sum();
            let bias = a.bias_constant + s.bias_rc[i] + s.bias_gm[i] + s.bias_rw[i] + s.bias_bi[i] + g_sens;
            let noise = a.white_noise_density * rate.sqrt() * normal(rng);
            let mut v = sensed[i] + bias + noise;
            if self.range > 0.0 {
                v = v.clamp(-self.range, self.range);
            }
            if self.quantization_lsb > 0.0 {
                v = (v / self.quantization_lsb).round() * self.quantization_lsb;
            }
            out[i] = v;
        }
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand_chacha::ChaCha8Rng;
    use rand_chacha::rand_core::SeedableRng;

    fn only(axis: AxisErrors) -> TriadErrors {
        TriadErrors { axes: [axis; 3], ..Default::default() }
    }

    fn run(model: &TriadErrors, n: usize, rate_hz: f64, ideal: [f64; 3]) -> Vec<[f64; 3]> {
        let mut rng = ChaCha8Rng::seed_from_u64(11);
        let mut s = model.start(&mut rng);
        let dt = 1.0 / rate_hz;
        (0..n).map(|k| model.sample(&mut s, ideal, [0.0, 0.0, 9.8], k as f64 * dt, dt, &mut rng)).collect()
    }

    fn std(v: &[f64]) -> f64 {
        let m = v.iter().sum::<f64>() / v.len() as f64;
        (v.iter().map(|x| (x - m).powi(2)).sum::<f64>() / (v.len() - 1) as f64).sqrt()
    }

    #[test]
    fn an_ideal_triad_reads_the_truth() {
        let out = run(&TriadErrors::default(), 10, 100.0, [0.1, -0.2, 9.8]);
        assert!(out.iter().all(|o| *o == [0.1, -0.2, 9.8]));
    }

    #[test]
    fn white_noise_scales_with_the_square_root_of_the_rate() {
        let model = only(AxisErrors { white_noise_density: 0.01, ..Default::default() });
        for rate in [100.0, 400.0] {
            let x: Vec<f64> = run(&model, 100_000, rate, [0.0; 3]).iter().map(|o| o[0]).collect();
            let expected = 0.01 * f64::sqrt(rate);
            assert!((std(&x) / expected - 1.0).abs() < 0.01, "at {rate} Hz: {} vs {expected}", std(&x));
        }
    }

    #[test]
    fn gauss_markov_has_its_sigma_and_correlation_time() {
        let model =
            only(AxisErrors { bias_gauss_markov: Some(GaussMarkov { sigma: 0.5, tau_s: 0.2 }), ..Default::default() });
        let x: Vec<f64> = run(&model, 200_000, 100.0, [0.0; 3]).iter().map(|o| o[0]).collect();
        assert!((std(&x) / 0.5 - 1.0).abs() < 0.05, "{}", std(&x));
        // Autocorrelation at one τ (20 samples) is e⁻¹.
        let lag = 20;
        let m = x.iter().sum::<f64>() / x.len() as f64;
        let c0: f64 = x.iter().map(|v| (v - m).powi(2)).sum();
        let c1: f64 = x.windows(lag + 1).map(|w| (w[0] - m) * (w[lag] - m)).sum();
        assert!((c1 / c0 - (-1f64).exp()).abs() < 0.05, "{}", c1 / c0);
    }

    #[test]
    fn a_random_walk_bias_spreads_like_the_square_root_of_time() {
        // Over many runs, the bias after T s has σ = q·√T.
        let model = only(AxisErrors { bias_random_walk_per_sqrt_s: 0.1, ..Default::default() });
        let finals: Vec<f64> = (0..400)
            .map(|seed| {
                let mut rng = ChaCha8Rng::seed_from_u64(seed);
                let mut s = model.start(&mut rng);
                let mut last = 0.0;
                for k in 0..400 {
                    last = model.sample(&mut s, [0.0; 3], [0.0; 3], k as f64 * 0.01, 0.01, &mut rng)[0];
                }
                last
            })
            .collect();
        let expected = 0.1 * 4f64.sqrt();
        assert!((std(&finals) / expected - 1.0).abs() < 0.1, "{} vs {expected}", std(&finals));
    }

    #[test]
    fn bias_instability_holds_a_value_for_its_period() {
        let model = only(AxisErrors {
            bias_instability: Some(BiasInstability { sigma: 1.0, period_s: 0.5 }),
            ..Default::default()
        });
        let x: Vec<f64> = run(&model, 300, 100.0, [0.0; 3]).iter().map(|o| o[0]).collect();
        for block in x.chunks(50) {
            assert!(block.iter().all(|v| *v == block[0]), "a held value changes inside its period");
        }
        assert_ne!(x[0], x[50], "a new value every period");
    }

    #[test]
    fn scale_misalignment_saturation_and_quantization() {
        let mut model = only(AxisErrors { scale_constant: 0.01, ..Default::default() });
        model.misalignment_rad = [0.0, 0.0, 0.001, 0.0, 0.0, 0.0];
        let out = run(&model, 1, 100.0, [1.0, 2.0, 0.0])[0];
        // x = 1.01·1 − xy·(1.01·2).
        assert!((out[0] - (1.01 - 0.001 * 2.02)).abs() < 1e-12, "{out:?}");
        let clipped = TriadErrors { range: 1.5, quantization_lsb: 0.25, ..Default::default() };
        let out = run(&clipped, 1, 100.0, [3.0, 0.3, -9.0])[0];
        assert_eq!(out, [1.5, 0.25, -1.5]);
    }

    #[test]
    fn the_bandwidth_delays_a_step_by_its_time_constant() {
        let model = TriadErrors { bandwidth_hz: 10.0, ..Default::default() };
        let mut rng = ChaCha8Rng::seed_from_u64(1);
        let mut s = model.start(&mut rng);
        model.sample(&mut s, [0.0; 3], [0.0; 3], 0.0, 0.001, &mut rng);
        // After one time constant, 1/(2π·10 Hz) ≈ 15.9 ms, a unit step reads 1 − e⁻¹.
        let mut v = 0.0;
        for k in 1..=16 {
            v = model.sample(&mut s, [1.0; 3], [0.0; 3], k as f64 * 0.001, 0.001, &mut rng)[0];
        }
        assert!((v - (1.0 - (-1.0f64).exp())).abs() < 0.02, "{v}");
    }
}
