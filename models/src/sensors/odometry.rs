//! Tread odometry: the base's position and speed as the BEAR's track
//! encoders report them.

use rand::Rng;
use rand_distr::{Distribution, StandardNormal};

/// One odometry sample.
#[derive(Debug, Clone, Copy, PartialEq, Default, serde::Serialize, serde::Deserialize)]
pub struct OdometryReading {
    pub position_m: f64,
    pub speed_m_per_s: f64,
}

/// Base position and speed with white noise and quantization.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct TreadOdometry {
    /// Noise σ on the position, m.
    pub sigma_position_m: f64,
    /// Noise σ on the speed, m/s.
    pub sigma_speed_m_per_s: f64,
    /// Position resolution (one encoder count of track travel), m; 0 for none.
    pub position_lsb_m: f64,
    /// Speed resolution, m/s; 0 for none.
    pub speed_lsb_m_per_s: f64,
    /// Sample period, s.
    pub sample_period_s: f64,
}

impl Default for TreadOdometry {
    /// A clean odometer: 0.1 mm counts, no noise, every 10 ms (the
    /// controller's sample period).
    fn default() -> Self {
        Self {
            sigma_position_m: 0.0,
            sigma_speed_m_per_s: 0.0,
            position_lsb_m: 1e-4,
            speed_lsb_m_per_s: 0.0,
            sample_period_s: 0.01,
        }
    }
}

fn quantize(v: f64, lsb: f64) -> f64 {
    if lsb > 0.0 { (v / lsb).round() * lsb } else { v }
}

impl TreadOdometry {
    /// Reads the true base position and speed. Always draws two normals, so
    /// the stream does not depend on which noise is switched on.
    pub fn sample<R: Rng + ?Sized>(&self, position_m: f64, speed_m_per_s: f64, rng: &mut R) -> OdometryReading {
        let np: f64 = StandardNormal.sample(rng);
        let ns: f64 = StandardNormal.sample(rng);
        OdometryReading {
            position_m: quantize(position_m + self.sigma_position_m * np, self.position_lsb_m),
            speed_m_per_s: quantize(speed_m_per_s + self.sigma_speed_m_per_s * ns, self.speed_lsb_m_per_s),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand_chacha::ChaCha8Rng;
    use rand_chacha::rand_core::SeedableRng;

    #[test]
    fn quantizes_and_adds_noise() {
        let mut rng = ChaCha8Rng::seed_from_u64(1);
        let clean = TreadOdometry {
            sigma_position_m: 0.0,
            sigma_speed_m_per_s: 0.0,
            position_lsb_m: 0.01,
            ..TreadOdometry::default()
        };
        let r = clean.sample(0.123, 0.5, &mut rng);
        assert!((r.position_m - 0.12).abs() < 1e-12);
        assert_eq!(r.speed_m_per_s, 0.5);
        let noisy = TreadOdometry { sigma_speed_m_per_s: 0.1, ..clean };
        let n = 20_000;
        let var = (0..n).map(|_| (noisy.sample(0.0, 0.0, &mut rng).speed_m_per_s).powi(2)).sum::<f64>() / n as f64;
        assert!((var.sqrt() / 0.1 - 1.0).abs() < 0.03);
    }
}
