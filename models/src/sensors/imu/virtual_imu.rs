//! A virtual IMU on a body: inverse strapdown at its mount, the error model
//! of each triad, and the on-board attitude output.
//!
//! The master calls [`VirtualImu::advance`] after every physics step and
//! [`VirtualImu::sample`] at the sensor's own sample times.

use rand::Rng;
use rapier3d_f64::math::Vector;

use super::TriadState;
use super::attitude::{TiltEstimate, TiltFilter};
use super::fault::{FaultSchedule, ImuChannel};
use super::mount::ImuMount;
use super::presets::{ImuErrors, Preset};
use super::strapdown::{BodyMotion, IdealReading, Strapdown};
use crate::params::{self, ParamError};

/// The switchable parametric post-impact model, for when the emergent one
/// (gyro clipping) cannot produce the error a user needs: a shock is
/// detected on the accelerometers, it offsets the attitude output in
/// proportion to its size, and the offset decays at a fixed rate. Robot-
/// balance paper §4.1: ≈10° after a strike, falling ≈1 °/s.
///
/// Why along the sensor's x axis and not on |f|: the strikes of both papers'
/// rigs hit across the link (the sensor's x), while a tracked base's jerks
/// reach a body IMU along the link (its y) through the rigid link, as large
/// as a strike once both clip at the accelerometers' range.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct ShockModel {
    /// A shock is a sample whose measured specific force along the sensor's
    /// x axis exceeds this in magnitude, m/s².
    pub threshold_m_per_s2: f64,
    /// Attitude offset per m/s of velocity change the shock delivered along
    /// x above the threshold, °/(m/s); its sign follows the shock's
    /// direction along x.
    pub offset_deg_per_m_per_s: f64,
    /// How fast the offset decays toward zero, °/s.
    pub decay_deg_per_s: f64,
}

impl ShockModel {
    pub fn validate(&self) -> Result<(), ParamError> {
        params::positive("threshold_m_per_s2", self.threshold_m_per_s2)?;
        params::finite("offset_deg_per_m_per_s", self.offset_deg_per_m_per_s)?;
        params::non_negative("decay_deg_per_s", self.decay_deg_per_s)?;
        Ok(())
    }
}

/// Everything that defines one virtual IMU.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct ImuConfig {
    pub errors: ImuErrors,
    pub mount: ImuMount,
    /// The sensor's sample period, s. The error model and the attitude
    /// filter take it as the interval between samples; on a physics clock
    /// the actual intervals differ from it by less than one step
    /// (the engine's clock, `cosim::engine::Rate`), and the strapdown averages over the actual
    /// ones.
    pub sample_period_s: f64,
    pub filter: TiltFilter,
    pub shock: Option<ShockModel>,
}

impl ImuConfig {
    /// An IMU's sample period unless told: the 3DM-GX1's and the MT-i's
    /// 100 Hz.
    pub const DEFAULT_SAMPLE_PERIOD_S: f64 = 0.01;

    pub fn validate(&self) -> Result<(), ParamError> {
        self.errors.gyro.validate()?;
        self.errors.accel.validate()?;
        self.mount.validate()?;
        params::positive("sample_period_s", self.sample_period_s)?;
        if let Some(s) = &self.shock {
            s.validate()?;
        }
        Ok(())
    }
}

/// An IMU named by its error model and sample period: what a scenario's
/// `[imu]` starts from, and all a plant FMU's IMU is declared with (it sits
/// where the experiment mounts a default IMU).
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct ImuChoice {
    pub preset: Preset,
    /// Sample period, s.
    pub sample_period_s: f64,
}

impl Default for ImuChoice {
    fn default() -> Self {
        Self { preset: Preset::DEFAULT, sample_period_s: ImuConfig::DEFAULT_SAMPLE_PERIOD_S }
    }
}

/// One sample of the IMU's outputs.
#[derive(Debug, Clone, Copy, PartialEq, Default, serde::Serialize, serde::Deserialize)]
pub struct ImuSample {
    /// What a perfect IMU would have read.
    pub ideal: IdealReading,
    /// The gyros, rad/s, sensor frame.
    pub gyro_rad_per_s: [f64; 3],
    /// The accelerometers, m/s², sensor frame.
    pub accel_m_per_s2: [f64; 3],
    /// The attitude output: tilt about the sensor's z axis, rad.
    pub tilt_rad: f64,
    /// The parametric shock offset inside `tilt_rad`, rad (0 without it).
    pub shock_offset_rad: f64,
}

/// The parametric model's running state.
#[derive(Debug, Clone, Copy, Default, serde::Serialize, serde::Deserialize)]
struct ShockState {
    in_shock: bool,
    /// ∫ (|f_x| − threshold) dt and ∫ f_x dt over the current shock.
    excess_m_per_s: f64,
    along_x_m_per_s: f64,
    offset_deg: f64,
}

#[derive(Clone, Debug, serde::Serialize, serde::Deserialize)]
pub struct VirtualImu {
    config: ImuConfig,
    gravity_m_per_s2: f64,
    strapdown: Strapdown,
    gyro: TriadState,
    accel: TriadState,
    tilt: TiltEstimate,
    shock: ShockState,
    faults: FaultSchedule,
}

impl VirtualImu {
    /// `gravity_m_per_s2`: the world's gravity vector. Draws the triads' random
    /// constants from `rng`, gyros first.
    pub fn new<R: Rng + ?Sized>(
        config: ImuConfig,
        gravity_m_per_s2: [f64; 3],
        rng: &mut R,
    ) -> Result<Self, ParamError> {
        config.validate()?;
        let gravity = Vector::from_array(gravity_m_per_s2);
        let gyro = config.errors.gyro.start(rng);
        let accel = config.errors.accel.start(rng);
        Ok(Self {
            config,
            gravity_m_per_s2: gravity.length(),
            strapdown: Strapdown::new(&config.mount, gravity),
            gyro,
            accel,
            tilt: TiltEstimate::default(),
            shock: ShockState::default(),
            faults: FaultSchedule::default(),
        })
    }

    /// This IMU with `faults`; [`VirtualImu::sample_with_faults`] applies
    /// them.
    pub fn with_faults(mut self, faults: FaultSchedule) -> Self {
        self.faults = faults;
        self
    }

    pub fn faults(&self) -> &FaultSchedule {
        &self.faults
    }

    pub fn config(&self) -> &ImuConfig {
        &self.config
    }

    /// After each physics step of `dt_s`.
    pub fn advance(&mut self, motion: &BodyMotion, dt_s: f64) {
        self.strapdown.advance(motion, dt_s);
    }

    /// A sample at time `t_s` (the first one starts the strapdown), without
    /// faults.
    pub fn sample<R: Rng + ?Sized>(&mut self, motion: &BodyMotion, t_s: f64, rng: &mut R) -> ImuSample {
        self.sample_inner(motion, t_s, rng, None)
    }

    /// A sample with this IMU's faults applied, their draws from
    /// `fault_rng` (its own stream: see [`super::fault`]).
    pub fn sample_with_faults<R: Rng + ?Sized>(
        &mut self,
        motion: &BodyMotion,
        t_s: f64,
        rng: &mut R,
        fault_rng: &mut dyn Rng,
    ) -> ImuSample {
        self.sample_inner(motion, t_s, rng, Some(fault_rng))
    }

    fn sample_inner<R: Rng + ?Sized>(
        &mut self,
        motion: &BodyMotion,
        t_s: f64,
        rng: &mut R,
        fault_rng: Option<&mut dyn Rng>,
    ) -> ImuSample {
        let ideal = self.strapdown.sample(motion);
        let h = self.config.sample_period_s;
        let e = &self.config.errors;
        let f = ideal.specific_force_m_per_s2;
        let mut gyro = e.gyro.sample(&mut self.gyro, ideal.gyro_rad_per_s, f, t_s, h, rng);
        let mut accel = e.accel.sample(&mut self.accel, f, f, t_s, h, rng);
        if let Some(fault_rng) = fault_rng
            && !self.faults.is_empty()
        {
            let per_sample = |t: &super::TriadErrors| t.axes.map(|a| a.white_noise_density / h.sqrt());
            let (g_sigma, a_sigma) = (per_sample(&e.gyro), per_sample(&e.accel));
            self.faults.apply(ImuChannel::Gyro, t_s, &mut gyro, ideal.gyro_rad_per_s, g_sigma, fault_rng);
            self.faults.apply(ImuChannel::Accel, t_s, &mut accel, f, a_sigma, fault_rng);
        }
        let filtered = self.config.filter.update(&mut self.tilt, gyro[2], accel, self.gravity_m_per_s2, h);
        let shock_offset_rad = self.shock_offset(accel, h).to_radians();
        ImuSample {
            ideal,
            gyro_rad_per_s: gyro,
            accel_m_per_s2: accel,
            tilt_rad: filtered + shock_offset_rad,
            shock_offset_rad,
        }
    }

    /// The parametric model: offset on a shock's end, decaying at its rate.
    fn shock_offset(&mut self, accel: [f64; 3], h: f64) -> f64 {
        let Some(m) = self.config.shock else { return 0.0 };
        let s = &mut self.shock;
        let excess = accel[0].abs() - m.threshold_m_per_s2;
        if excess > 0.0 {
            s.in_shock = true;
            s.excess_m_per_s += excess * h;
            s.along_x_m_per_s += accel[0] * h;
        } else {
            if s.in_shock {
                let sign = if s.along_x_m_per_s < 0.0 { -1.0 } else { 1.0 };
                s.offset_deg += sign * m.offset_deg_per_m_per_s * s.excess_m_per_s;
                s.in_shock = false;
                s.excess_m_per_s = 0.0;
                s.along_x_m_per_s = 0.0;
            }
            let decay = m.decay_deg_per_s * h;
            s.offset_deg = s.offset_deg.signum() * (s.offset_deg.abs() - decay).max(0.0);
        }
        s.offset_deg
    }
}

#[cfg(test)]
mod tests {
    use rand::SeedableRng;
    use rand_chacha::ChaCha8Rng;

    use super::*;
    use crate::sensors::imu::{MountOrientation, Preset};

    fn imu(shock: Option<ShockModel>) -> VirtualImu {
        let config = ImuConfig {
            errors: Preset::Ideal.errors(),
            mount: ImuMount { lever_arm_m: [0.0; 3], orientation: MountOrientation::Aligned },
            sample_period_s: 0.01,
            filter: TiltFilter::default(),
            shock,
        };
        VirtualImu::new(config, [0.0, -9.8, 0.0], &mut ChaCha8Rng::seed_from_u64(1)).unwrap()
    }

    const MODEL: ShockModel =
        ShockModel { threshold_m_per_s2: 20.0, offset_deg_per_m_per_s: 30.0, decay_deg_per_s: 1.0 };

    /// A shock along x offsets the output by its velocity change above the
    /// threshold, signed by its direction, once it ends; then the offset
    /// decays at its rate.
    #[test]
    fn a_shock_across_the_sensor_offsets_and_decays() {
        let mut u = imu(Some(MODEL));
        let h = 0.01;
        assert_eq!(u.shock_offset([0.0, 9.8, 0.0], h), 0.0);
        // Two samples of −45 m/s² along x: (25 + 25)·0.01 = 0.5 m/s above the
        // threshold, toward −x.
        u.shock_offset([-45.0, 9.8, 0.0], h);
        u.shock_offset([-45.0, 9.8, 0.0], h);
        let after = u.shock_offset([0.0, 9.8, 0.0], h);
        // 30 °/(m/s) × 0.5 m/s = 15°, less one sample of decay.
        assert!((after - (-15.0 + 0.01)).abs() < 1e-9, "{after}");
        let mut last = after;
        for _ in 0..100 {
            last = u.shock_offset([0.0, 9.8, 0.0], h);
        }
        assert!((last - (after + 1.0)).abs() < 1e-9, "1 °/s for 1 s: {last}");
        for _ in 0..2000 {
            last = u.shock_offset([0.0, 9.8, 0.0], h);
        }
        assert_eq!(last, 0.0, "it decays to zero and stays there");
    }

    /// A jerk along the link (sensor y), as the BEAR's treads give its body
    /// IMU, is no shock; and without the model nothing is offset.
    #[test]
    fn jerks_along_the_link_and_a_switched_off_model_offset_nothing() {
        let mut u = imu(Some(MODEL));
        for _ in 0..5 {
            assert_eq!(u.shock_offset([0.5, 49.0, 0.0], 0.01), 0.0);
        }
        let mut off = imu(None);
        off.shock_offset([-45.0, 9.8, 0.0], 0.01);
        assert_eq!(off.shock_offset([0.0, 9.8, 0.0], 0.01), 0.0);
    }
}
