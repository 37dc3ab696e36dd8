//! The GPS receiver of a loosely coupled GPS/INS (redundant-IMU seed §2.5,
//! §4.3): position and velocity fixes of the antenna at 1–10 Hz, with white
//! noise, an optional time-correlated part (the multipath and atmosphere
//! that make a code solution wander), the antenna's lever arm, and outages.
//!
//! The fixes are emulated from the reference trajectory: the antenna's true
//! position and velocity plus the errors. A fix's errors are in NED metres
//! and m/s; its position is geodetic.

use nalgebra::{UnitQuaternion, Vector3};
use rand::Rng;
use rand_distr::{Distribution, StandardNormal};

use crate::earth::{self, Position};
use crate::trajectory::TrajectorySample;

/// The highest fix rate a receiver gives, Hz (the 1–10 Hz).
pub const MAX_RATE_HZ: f64 = 10.0;

/// A first-order Gauss–Markov error on each NED axis.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CorrelatedError {
    /// Steady-state σ per NED axis, m (position) or m/s (velocity).
    pub sigma_ned: [f64; 3],
    /// Correlation time, s (> 0).
    pub tau_s: f64,
}

/// A span with no fixes: `[start_s, start_s + duration_s)`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Outage {
    pub start_s: f64,
    pub duration_s: f64,
}

impl Outage {
    pub fn contains(&self, time_s: f64) -> bool {
        time_s >= self.start_s && time_s < self.start_s + self.duration_s
    }
}

/// What the receiver is.
#[derive(Debug, Clone, PartialEq)]
pub struct GpsConfig {
    /// Fixes per second, Hz (0 < rate ≤ [`MAX_RATE_HZ`]); the IMU's rate
    /// must be a whole multiple of it.
    pub rate_hz: f64,
    /// White-noise σ of each fix's position, north, east, down, m.
    pub sigma_position_ned_m: [f64; 3],
    /// White-noise σ of each fix's velocity, north, east, down, m/s.
    pub sigma_velocity_ned_m_per_s: [f64; 3],
    /// The wandering part of the position, if any.
    pub correlated_position: Option<CorrelatedError>,
    /// The antenna in body axes from the body's origin, m.
    pub lever_arm_b_m: Vector3<f64>,
    /// When the receiver gives nothing.
    pub outages: Vec<Outage>,
}

impl Default for GpsConfig {
    /// 1 Hz, 2 cm and 1 cm/s (carrier-phase differential, the seed's
    /// L1/L2 solution of §4.3 Table 1), antenna at the origin, no outage.
    fn default() -> Self {
        Self {
            rate_hz: 1.0,
            sigma_position_ned_m: [0.02, 0.02, 0.04],
            sigma_velocity_ned_m_per_s: [0.01, 0.01, 0.02],
            correlated_position: None,
            lever_arm_b_m: Vector3::zeros(),
            outages: Vec::new(),
        }
    }
}

/// Why a receiver configuration was refused; `field` as a scenario writes it.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum GpsError {
    #[error("{field} = {value} is out of range; allowed: {allowed}")]
    OutOfRange { field: String, value: f64, allowed: String },
}

fn check(field: &str, value: f64, ok: bool, allowed: &str) -> Result<(), GpsError> {
    if ok {
        Ok(())
    } else {
        Err(GpsError::OutOfRange { field: field.to_string(), value, allowed: allowed.to_string() })
    }
}

impl GpsConfig {
    /// Checks every field, and that `imu_rate_hz` is a whole multiple of the
    /// fix rate, so that every fix falls on an IMU sample.
    pub fn validate(&self, imu_rate_hz: f64) -> Result<(), GpsError> {
        let r = self.rate_hz;
        check("rate_hz", r, r.is_finite() && r > 0.0 && r <= MAX_RATE_HZ, "0 < rate_hz <= 10")?;
        let ratio = imu_rate_hz / r;
        check(
            "rate_hz",
            r,
            (ratio - ratio.round()).abs() < 1e-9 * ratio.max(1.0) && ratio.round() >= 1.0,
            &format!("a rate that divides the IMU's {imu_rate_hz} Hz (IMU rate / rate_hz a whole number)"),
        )?;
        for (name, v) in [
            ("sigma_position_m", self.sigma_position_ned_m),
            ("sigma_velocity_m_per_s", self.sigma_velocity_ned_m_per_s),
        ] {
            for (i, s) in v.into_iter().enumerate() {
                check(&format!("{name}[{i}]"), s, s.is_finite() && s > 0.0, "a finite number > 0")?;
            }
        }
        if let Some(c) = self.correlated_position {
            for (i, s) in c.sigma_ned.into_iter().enumerate() {
                check(
                    &format!("correlated.sigma_position_m[{i}]"),
                    s,
                    s.is_finite() && s >= 0.0,
                    "a finite number >= 0",
                )?;
            }
            check("correlated.tau_s", c.tau_s, c.tau_s.is_finite() && c.tau_s > 0.0, "a finite number > 0")?;
        }
        for (i, l) in self.lever_arm_b_m.iter().enumerate() {
            check(&format!("lever_arm_b_m[{i}]"), *l, l.is_finite() && l.abs() <= 100.0, "|value| <= 100 m")?;
        }
        for (k, o) in self.outages.iter().enumerate() {
            check(
                &format!("outages[{k}].start_s"),
                o.start_s,
                o.start_s.is_finite() && o.start_s >= 0.0,
                "a finite number >= 0",
            )?;
            check(
                &format!("outages[{k}].duration_s"),
                o.duration_s,
                o.duration_s.is_finite() && o.duration_s > 0.0,
                "a finite number > 0",
            )?;
        }
        Ok(())
    }

    /// The IMU samples between fixes.
    pub fn imu_samples_per_fix(&self, imu_rate_hz: f64) -> u64 {
        (imu_rate_hz / self.rate_hz).round() as u64
    }

    pub fn in_outage(&self, time_s: f64) -> bool {
        self.outages.iter().any(|o| o.contains(time_s))
    }
}

/// One fix: where the antenna is said to be and how fast it goes.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GpsFix {
    pub time_s: f64,
    /// The antenna's geodetic position.
    pub position: Position,
    pub velocity_ned_m_per_s: Vector3<f64>,
    /// The white σ the receiver reports (what the filter weighs the fix
    /// by), NED.
    pub sigma_position_ned_m: Vector3<f64>,
    pub sigma_velocity_ned_m_per_s: Vector3<f64>,
}

/// Where the antenna truly is and how fast it moves, from the reference.
pub fn antenna_truth(sample: &TrajectorySample, lever_arm_b_m: &Vector3<f64>) -> (Position, Vector3<f64>) {
    let s = &sample.state;
    let c: &UnitQuaternion<f64> = &s.attitude;
    let l_n = c * lever_arm_b_m;
    // The antenna moves by ω_nb × l against the NED frame: the body's rate
    // against NED is ω_nb^b, the sample's.
    let v = s.velocity_ned_m_per_s + c * sample.angular_rate_nb_b_rad_per_s.cross(lever_arm_b_m);
    (earth::offset_position(&s.position, &l_n), v)
}

/// The receiver: its correlated error's state and its random stream.
#[derive(Debug, Clone)]
pub struct GpsReceiver<R> {
    config: GpsConfig,
    correlated_m: Vector3<f64>,
    last_time_s: Option<f64>,
    rng: R,
}

fn normal<R: Rng + ?Sized>(rng: &mut R) -> f64 {
    StandardNormal.sample(rng)
}

impl<R: Rng> GpsReceiver<R> {
    /// A receiver whose correlated error starts in its steady state.
    pub fn new(config: GpsConfig, mut rng: R) -> Self {
        let mut correlated_m = Vector3::zeros();
        // Draw whether or not the term is on, so switching it changes no
        // other number.
        for (i, c) in correlated_m.iter_mut().enumerate() {
            let n = normal(&mut rng);
            *c = config.correlated_position.map_or(0.0, |g| g.sigma_ned[i] * n);
        }
        Self { config, correlated_m, last_time_s: None, rng }
    }

    pub fn config(&self) -> &GpsConfig {
        &self.config
    }

    /// The fix at the reference sample `sample` (the caller asks at the fix
    /// rate), or `None` inside an outage. The random numbers drawn do not
    /// depend on the outages, so two scenarios that differ only in them see
    /// the same noise elsewhere.
    pub fn fix(&mut self, sample: &TrajectorySample) -> Option<GpsFix> {
        let t = sample.time_s;
        let n: [f64; 9] = std::array::from_fn(|_| normal(&mut self.rng));
        if let Some(g) = self.config.correlated_position {
            let dt = self.last_time_s.map_or(0.0, |t0| t - t0);
            let phi = (-dt / g.tau_s).exp();
            for i in 0..3 {
                self.correlated_m[i] =
                    phi * self.correlated_m[i] + g.sigma_ned[i] * (1.0 - phi * phi).sqrt() * n[6 + i];
            }
        }
        self.last_time_s = Some(t);
        if self.config.in_outage(t) {
            return None;
        }
        let (p, v) = antenna_truth(sample, &self.config.lever_arm_b_m);
        let sp = Vector3::from(self.config.sigma_position_ned_m);
        let sv = Vector3::from(self.config.sigma_velocity_ned_m_per_s);
        let dp = Vector3::new(sp.x * n[0], sp.y * n[1], sp.z * n[2]) + self.correlated_m;
        let dv = Vector3::new(sv.x * n[3], sv.y * n[4], sv.z * n[5]);
        Some(GpsFix {
            time_s: t,
            position: earth::offset_position(&p, &dp),
            velocity_ned_m_per_s: v + dv,
            sigma_position_ned_m: sp,
            sigma_velocity_ned_m_per_s: sv,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::trajectory::{InitialDefinition, MotionDefinition, SegmentDefinition};
    use rand::SeedableRng;
    use rand_chacha::ChaCha8Rng;

    fn samples(segments: Vec<SegmentDefinition>) -> Vec<TrajectorySample> {
        let initial = InitialDefinition {
            latitude_deg: 46.5,
            longitude_deg: 6.6,
            height_m: 400.0,
            velocity_ned_m_per_s: [10.0, 0.0, 0.0],
            attitude_wxyz: [1.0, 0.0, 0.0, 0.0],
        };
        MotionDefinition { initial, segments }.validate().unwrap().sample(10.0).unwrap()
    }

    #[test]
    fn the_rate_must_divide_the_imu_rate_and_stay_within_1_to_10_hz() {
        let mut c = GpsConfig::default();
        c.validate(100.0).unwrap();
        c.rate_hz = 3.0;
        let e = c.validate(100.0).unwrap_err().to_string();
        assert!(e.contains("rate_hz = 3") && e.contains("divides the IMU's 100 Hz"), "{e}");
        c.rate_hz = 20.0;
        assert!(c.validate(100.0).unwrap_err().to_string().contains("0 < rate_hz <= 10"));
        c.rate_hz = 4.0;
        c.validate(200.0).unwrap();
        assert_eq!(c.imu_samples_per_fix(200.0), 50);
        c.sigma_position_ned_m[1] = -1.0;
        assert!(c.validate(200.0).unwrap_err().to_string().contains("sigma_position_m[1] = -1"));
    }

    #[test]
    fn fixes_scatter_by_their_sigma_and_vanish_in_an_outage() {
        let s = samples(vec![SegmentDefinition { duration_s: 400.0, ..Default::default() }]);
        let config = GpsConfig { outages: vec![Outage { start_s: 100.0, duration_s: 50.0 }], ..Default::default() };
        let mut rx = GpsReceiver::new(config, ChaCha8Rng::seed_from_u64(1));
        let mut north = Vec::new();
        let mut missing = 0;
        for smp in s.iter().step_by(10) {
            match rx.fix(smp) {
                Some(f) => north.push(earth::ned_offset_m(&smp.state.position, &f.position).x),
                None => missing += 1,
            }
        }
        assert_eq!(missing, 50);
        let n = north.len() as f64;
        let mean = north.iter().sum::<f64>() / n;
        let sd = (north.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / (n - 1.0)).sqrt();
        // 351 fixes: the sample σ of a 2-cm white error lies within ±15 %.
        assert!((sd - 0.02).abs() < 0.003 && mean.abs() < 0.004, "{sd} {mean}");
    }

    #[test]
    fn a_lever_arm_moves_the_antenna_and_its_velocity_in_a_turn() {
        // Yawing at 10°/s with the antenna 1 m ahead: it moves 0.1745 m/s
        // east more than the origin, and sits 1 m north of it.
        let yaw = SegmentDefinition { duration_s: 1.0, angular_rate_deg_per_s: [0.0, 0.0, 10.0], ..Default::default() };
        let s = samples(vec![yaw]);
        let (p, v) = antenna_truth(&s[0], &Vector3::new(1.0, 0.0, 0.0));
        let d = earth::ned_offset_m(&s[0].state.position, &p);
        assert!((d - Vector3::new(1.0, 0.0, 0.0)).norm() < 1e-6, "{d:?}");
        assert!((v.y - 10f64.to_radians()).abs() < 1e-9 && (v.x - 10.0).abs() < 1e-9, "{v:?}");
    }
}
