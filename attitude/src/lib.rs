//! The tilt filter: a gyro integrated, pulled toward the accelerometers'
//! tilt at a bounded rate. It is the on-board attitude output of the
//! 3DM-GX1 that the virtual IMUs emulate (`models::sensors::imu` runs it as
//! the sensor's firmware), and the robot's own attitude filter on the
//! synthetic IMU of a redundant array (`controllers::array`): one filter, so
//! that the single IMU and the array compare like for like.
//!
//! A crate of its own, below both: the simulated world (`models`) and what
//! runs on the robot (`controllers`) share the algorithm, and neither
//! depends on the other.
//!
//! The papers' rigs move in one plane, so this is the tilt about the sensor's
//! z axis. Its error after a strike comes from the mechanism, not a model of
//! the error: the gyro clips at its range while the link swings and strikes,
//! the integrated angle loses what was clipped, and the accelerometer
//! correction, limited to `max_correction_deg_per_s`, takes it back slowly.

/// Tilt filter settings.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct TiltFilter {
    /// How strongly the accelerometer tilt pulls the estimate, 1/s.
    pub correction_gain_per_s: f64,
    /// The correction's rate limit, °/s.
    pub max_correction_deg_per_s: f64,
    /// Accelerometer readings whose magnitude departs from g by more than
    /// this fraction are not trusted for tilt (the link swinging or struck).
    pub accel_trust_fraction: f64,
}

impl Default for TiltFilter {
    fn default() -> Self {
        // 0.9 °/s: the paper's IMU error fell at 0.79–1.08 °/s after a strike
        // (Table 1, mean 0.89).
        Self { correction_gain_per_s: 2.0, max_correction_deg_per_s: 0.9, accel_trust_fraction: 0.2 }
    }
}

/// The running estimate.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct TiltEstimate {
    pub angle_rad: f64,
    initialized: bool,
}

impl Default for TiltEstimate {
    fn default() -> Self {
        Self { angle_rad: 0.0, initialized: false }
    }
}

/// The tilt of the sensor about its z axis that an accelerometer at rest
/// reads: turned by θ (counter-clockwise, as a positive gyro z rate turns
/// it), it sees gravity's reaction at (g·sin θ, g·cos θ).
pub fn accel_tilt_rad(accel: [f64; 3]) -> f64 {
    accel[0].atan2(accel[1])
}

impl TiltFilter {
    /// One sample: the gyro's z rate (rad/s) and the accelerometers (m/s²),
    /// `dt_s` after the previous sample. Returns the tilt, rad.
    pub fn update(&self, est: &mut TiltEstimate, gyro_z: f64, accel: [f64; 3], gravity: f64, dt_s: f64) -> f64 {
        let tilt = accel_tilt_rad(accel);
        if !est.initialized {
            est.angle_rad = tilt;
            est.initialized = true;
            return est.angle_rad;
        }
        est.angle_rad += gyro_z * dt_s;
        let magnitude = (accel[0].powi(2) + accel[1].powi(2)).sqrt();
        if (magnitude / gravity - 1.0).abs() <= self.accel_trust_fraction {
            let error = wrap(tilt - est.angle_rad);
            let max_step = self.max_correction_deg_per_s.to_radians() * dt_s;
            let step = (self.correction_gain_per_s * error * dt_s).clamp(-max_step, max_step);
            est.angle_rad += step;
        }
        est.angle_rad
    }
}

fn wrap(a: f64) -> f64 {
    (a + std::f64::consts::PI).rem_euclid(2.0 * std::f64::consts::PI) - std::f64::consts::PI
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn at_rest_it_reads_the_accelerometer_tilt() {
        let f = TiltFilter::default();
        let mut e = TiltEstimate::default();
        let a = 0.3f64;
        let accel = [9.8 * a.sin(), 9.8 * a.cos(), 0.0];
        assert!((accel_tilt_rad(accel) - a).abs() < 1e-12);
        assert!((f.update(&mut e, 0.0, accel, 9.8, 0.01) - a).abs() < 1e-12);
    }

    #[test]
    fn an_offset_decays_at_the_bounded_rate() {
        let f = TiltFilter::default();
        let mut e = TiltEstimate::default();
        f.update(&mut e, 0.0, [0.0, 9.8, 0.0], 9.8, 0.01);
        e.angle_rad = 10f64.to_radians();
        for _ in 0..200 {
            f.update(&mut e, 0.0, [0.0, 9.8, 0.0], 9.8, 0.01);
        }
        // 2 s at 0.9 °/s: 8.2° left.
        assert!((e.angle_rad.to_degrees() - 8.2).abs() < 1e-6, "{}", e.angle_rad.to_degrees());
    }
}
