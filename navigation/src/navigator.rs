//! The GPS/INS: the strapdown mechanization of one IMU, or of several
//! redundant ones, corrected by a loosely coupled error-state EKF with GPS
//! position and velocity (redundant-IMU seed §2.5).
//!
//! Three mechanizations, picked by [`MechanizationKind`]:
//! - **single** (§2.5.1): one IMU's triads, bias-corrected, into Eq. 35;
//! - **synthetic** (§2.5.2, Fig. 9): every IMU's axes fused first into one
//!   body-frame triad by weighted least squares (Eq. 19), checked by the
//!   parity test in cascade, and then treated as a single IMU;
//! - **extended** (§2.5.3, Eq. 43, Fig. 10): the filter's state holds every
//!   sensing axis's bias; the mechanization uses Π(l − b̂) with Π the
//!   least-squares projection, and the parity vector of the bias-corrected
//!   axes (averaged between fixes) is a measurement of the biases, so the
//!   individual biases are estimated and the FDI runs inside the filter.

use nalgebra::{DMatrix, DVector, Matrix3, SMatrix, UnitQuaternion, Vector3};

use crate::gps::GpsFix;
use crate::sensor_model::SensorModel;
use crate::trajectory::NavState;

/// Which GPS/INS.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum MechanizationKind {
    Single,
    Synthetic,
    Extended,
}

impl MechanizationKind {
    pub const ALL: [MechanizationKind; 3] =
        [MechanizationKind::Single, MechanizationKind::Synthetic, MechanizationKind::Extended];

    /// The name scenarios use.
    pub fn name(self) -> &'static str {
        match self {
            MechanizationKind::Single => "single",
            MechanizationKind::Synthetic => "synthetic",
            MechanizationKind::Extended => "extended",
        }
    }

    pub fn from_name(name: &str) -> Option<Self> {
        Self::ALL.into_iter().find(|k| k.name() == name)
    }
}

/// One IMU of the navigator: how it is turned on the body and what the
/// filter assumes of it. All IMUs are taken to sit at the body's origin
/// (the point the navigation solution describes); the seed's tetrahedron
/// spans centimetres.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct NavImu {
    /// Sensor axes to body axes, C_s^b.
    pub body_from_sensor: UnitQuaternion<f64>,
    pub model: SensorModel,
}

/// The parity-space FDI of the redundant mechanizations.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FdiSettings {
    /// Off: fuse every axis, test none.
    pub enabled: bool,
    /// False-alarm probability of one test (0 < pfa < 1).
    pub pfa: f64,
    /// An axis isolated this many tests running is excluded.
    pub persistence_samples: u32,
}

impl Default for FdiSettings {
    fn default() -> Self {
        Self { enabled: true, pfa: 1e-3, persistence_samples: 3 }
    }
}

/// The filter's initial uncertainty: the σ of the error of the initial
/// estimate it is given.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct InitialUncertainty {
    pub sigma_position_ned_m: [f64; 3],
    pub sigma_velocity_ned_m_per_s: [f64; 3],
    /// About north, east and down (roll-, pitch- and heading-like at level
    /// attitude), rad.
    pub sigma_attitude_ned_rad: [f64; 3],
}

impl Default for InitialUncertainty {
    /// A GPS start and a coarse alignment: 0.1 m, 0.05 m/s, 0.1° level and
    /// 1° heading.
    fn default() -> Self {
        Self {
            sigma_position_ned_m: [0.1; 3],
            sigma_velocity_ned_m_per_s: [0.05; 3],
            sigma_attitude_ned_rad: [0.1f64.to_radians(), 0.1f64.to_radians(), 1f64.to_radians()],
        }
    }
}

/// Everything a navigator is built from.
#[derive(Debug, Clone, PartialEq)]
pub struct NavigatorConfig {
    pub mechanization: MechanizationKind,
    /// `single` uses the first; the others all of them (at least two).
    pub imus: Vec<NavImu>,
    /// The IMUs' common sample period, s.
    pub imu_period_s: f64,
    /// The GPS antenna in body axes from the body's origin, m.
    pub gps_lever_arm_b_m: Vector3<f64>,
    pub initial_uncertainty: InitialUncertainty,
    pub fdi: FdiSettings,
    /// How often the filter's covariance is propagated, s: a whole number of
    /// IMU periods (the mechanization itself runs at every sample).
    pub propagation_period_s: f64,
}

/// Why a navigator could not be built.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum NavigatorError {
    #[error("{0}")]
    Config(String),
}

/// What one GPS update did.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GpsUpdate {
    /// Position (NED, m) then velocity (NED, m/s) innovations: the fix less
    /// the prediction.
    pub innovation: SMatrix<f64, 6, 1>,
    /// Normalized innovation squared νᵀS⁻¹ν, χ² with 6 degrees of freedom
    /// when the filter is consistent.
    pub nis: f64,
}

/// The parity-space FDI so far.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct FdiReport {
    /// Tests that declared a fault, gyro and accelerometer.
    pub detections: [u64; 2],
    /// Tests run, gyro and accelerometer.
    pub tests: [u64; 2],
    /// Excluded axes as (IMU, sensor axis 0–2, is_gyro, time_s), in order.
    pub excluded: Vec<ExcludedAxis>,
}

#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ExcludedAxis {
    pub imu: usize,
    pub axis: usize,
    pub gyro: bool,
    pub time_s: f64,
}

/// The GPS/INS.
#[derive(Debug, Clone)]
pub struct Navigator {
    _private: (),
}

impl Navigator {
    /// A navigator that starts at `initial_estimate` at t = 0.
    pub fn new(config: NavigatorConfig, initial_estimate: NavState) -> Result<Navigator, NavigatorError> {
        let _ = (config, initial_estimate);
        todo!()
    }

    /// One IMU sample: `gyro_rad_per_s[k]` and `accel_m_per_s2[k]` the mean
    /// rate and specific force of IMU k over the sample period, in its own
    /// axes. A non-finite axis is dead: FDI excludes it, or, without FDI (or
    /// with one IMU), the sample's bad axes are replaced by the last good
    /// value.
    pub fn imu(&mut self, gyro_rad_per_s: &[Vector3<f64>], accel_m_per_s2: &[Vector3<f64>]) {
        let _ = (gyro_rad_per_s, accel_m_per_s2);
        todo!()
    }

    /// A GPS fix at the current time (after the IMU sample that ends there).
    pub fn gps(&mut self, fix: &GpsFix) -> GpsUpdate {
        let _ = fix;
        todo!()
    }

    pub fn state(&self) -> &NavState {
        todo!()
    }

    pub fn time_s(&self) -> f64 {
        todo!()
    }

    /// The covariance of the navigation errors: position NED (m), velocity
    /// NED (m/s), attitude about NED (rad), in that order.
    pub fn nav_covariance(&self) -> SMatrix<f64, 9, 9> {
        todo!()
    }

    /// The estimated bias of the mechanized rate and specific force, body
    /// axes (for extended, Π·b̂).
    pub fn body_biases(&self) -> (Vector3<f64>, Vector3<f64>) {
        todo!()
    }

    pub fn fdi(&self) -> &FdiReport {
        todo!()
    }

    /// The number of filter states.
    pub fn state_len(&self) -> usize {
        todo!()
    }
}

#[allow(dead_code)]
fn _unused(_: DMatrix<f64>, _: DVector<f64>, _: Matrix3<f64>) {}
