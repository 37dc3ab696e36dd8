//! The linear inverted-pendulum model the controller believes in:
//! robot-balance paper Eq. 12, discretised at the controller's sample period.

use nalgebra::{Matrix3, Vector3};

use paramtable::{EnumDef, ParamEnum};

/// Constants of the discrete model `x[k+1] = A·x[k] + B·u[k] + G·w[k]` over
/// the state `[x_cm, ẋ_cm, x_zmp]` and the input `u = ẋ_zmp`.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct LipModel {
    /// Robot mass, kg.
    pub mass_kg: f64,
    /// Vertical force on the CM, N (Eq. 8).
    pub vertical_force_n: f64,
    /// CM height, m (Eq. 8).
    pub z_cm_m: f64,
    /// Sample period of the discretisation, s.
    pub dt_s: f64,
}

impl Default for LipModel {
    fn default() -> Self {
        Self { mass_kg: 100.0, vertical_force_n: 1000.0, z_cm_m: 1.0, dt_s: 0.01 }
    }
}

impl LipModel {
    /// `Fz/(m·z_cm)`, the square of the pendulum's divergence rate, 1/s².
    pub fn omega_squared(&self) -> f64 {
        self.vertical_force_n / (self.mass_kg * self.z_cm_m)
    }

    /// State matrix A of Eq. 12.
    pub fn a(&self) -> Matrix3<f64> {
        let dt = self.dt_s;
        let w2 = self.omega_squared();
        Matrix3::new(1.0, dt, 0.0, dt * w2, 1.0, -dt * w2, 0.0, 0.0, 1.0)
    }

    /// Input vector B of Eq. 12.
    pub fn b(&self) -> Vector3<f64> {
        Vector3::new(0.0, 0.0, self.dt_s)
    }

    /// Process-noise input G: the appendix's `B2 = [B, B]` lets the noise
    /// `w` enter exactly like `u`.
    pub fn g(&self) -> Vector3<f64> {
        self.b()
    }
}

/// A direct measurement of the three states. An unmeasured channel's value is
/// ignored (see [`MeasuredChannels`]).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct StateMeasurement {
    pub x_cm_m: f64,
    pub x_cm_dot_m_per_s: f64,
    pub x_zmp_m: f64,
}

impl StateMeasurement {
    pub fn new(x_cm_m: f64, x_cm_dot_m_per_s: f64, x_zmp_m: f64) -> Self {
        Self { x_cm_m, x_cm_dot_m_per_s, x_zmp_m }
    }

    pub fn to_vector(self) -> Vector3<f64> {
        Vector3::new(self.x_cm_m, self.x_cm_dot_m_per_s, self.x_zmp_m)
    }
}

/// Which states the sensor measures. The CM position and the ZMP are always
/// measured; the CM velocity may not be (paper Figs. 4.14–4.15).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct MeasuredChannels {
    pub x_cm_dot: bool,
}

impl Default for MeasuredChannels {
    fn default() -> Self {
        Self { x_cm_dot: true }
    }
}

impl MeasuredChannels {
    /// 1.0 for a measured channel, 0.0 for one that is not.
    ///
    /// The filters keep 3×3 matrices and zero the row of C of an unmeasured
    /// channel (with a unit placeholder variance in R). That is exactly the
    /// reduced filter: the channel's innovation is zero and its gain column
    /// is zero, and it keeps every matrix fixed-size and allocation-free.
    pub fn mask(&self) -> Vector3<f64> {
        Vector3::new(1.0, if self.x_cm_dot { 1.0 } else { 0.0 }, 1.0)
    }

    /// The measurement matrix C with unmeasured rows zeroed.
    pub fn c(&self) -> Matrix3<f64> {
        Matrix3::from_diagonal(&self.mask())
    }

    pub fn count(&self) -> usize {
        if self.x_cm_dot { 3 } else { 2 }
    }
}

/// Which inputs carry the controller's measurement.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub enum MeasurementMode {
    /// The paper's direct-state measurement, [`StateMeasurement`].
    #[default]
    DirectStates,
    /// A pitch IMU and tread odometry, [`ImuOdometryMeasurement`],
    /// converted to the states by [`ImuOdometryMeasurement::to_states`].
    ImuOdometry,
    /// Up to six IMUs' raw gyros and accelerometers and tread odometry,
    /// [`crate::array::ImuArrayMeasurement`]: fused, tested for faults and
    /// filtered to the pitch on the robot ([`crate::array`]).
    ImuArray,
}

impl ParamEnum for MeasurementMode {
    const DEF: &'static EnumDef = &EnumDef {
        name: "MeasurementMode",
        doc: "Which inputs carry the measurement",
        items: &[
            ("direct_states", 1, "x_cm_meas_m, x_cm_dot_meas_m_per_s, x_zmp_meas_m"),
            ("imu_odometry", 2, "imu_pitch_rad, imu_pitch_rate_rad_per_s, tread_position_m, tread_speed_m_per_s"),
            (
                "imu_array",
                3,
                "imu{k}_gyro_{x,y,z}_rad_per_s, imu{k}_accel_{x,y,z}_m_per_s2 for k = 1..6, tread_position_m, tread_speed_m_per_s",
            ),
        ],
    };
    const ALL: &'static [Self] =
        &[MeasurementMode::DirectStates, MeasurementMode::ImuOdometry, MeasurementMode::ImuArray];
}

/// What a pitch IMU on the body and tread odometry report: the inputs of the
/// controller's IMU measurement mode.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct ImuOdometryMeasurement {
    /// Body pitch from vertical, rad; positive when the CM is ahead (+x) of
    /// the base. The paper's θ from the ground is π/2 − pitch.
    pub pitch_rad: f64,
    /// Pitch rate, rad/s.
    pub pitch_rate_rad_per_s: f64,
    /// Base (tread) position along x, m: the ZMP of the point-mass model.
    pub tread_position_m: f64,
    /// Base (tread) speed along x, m/s.
    pub tread_speed_m_per_s: f64,
}

impl ImuOdometryMeasurement {
    /// The balance states these readings imply for a point mass on a link of
    /// `link_length_m` (paper Eq. 22–23 with θ = π/2 − pitch):
    /// `x_zmp = x_base`, `x_cm = x_base + l·sin(pitch)`,
    /// `ẋ_cm = ẋ_base + l·cos(pitch)·pitch_rate`.
    pub fn to_states(&self, link_length_m: f64) -> StateMeasurement {
        let (s, c) = self.pitch_rad.sin_cos();
        StateMeasurement {
            x_cm_m: self.tread_position_m + link_length_m * s,
            x_cm_dot_m_per_s: self.tread_speed_m_per_s + link_length_m * c * self.pitch_rate_rad_per_s,
            x_zmp_m: self.tread_position_m,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn imu_readings_map_to_the_papers_states() {
        // θ = 80° from the ground is a pitch of 10°: x_cm − x_zmp = l·cos 80°.
        let m = ImuOdometryMeasurement {
            pitch_rad: 10f64.to_radians(),
            pitch_rate_rad_per_s: 0.2,
            tread_position_m: 0.5,
            tread_speed_m_per_s: -0.1,
        };
        let s = m.to_states(1.0);
        assert!((s.x_cm_m - (0.5 + 80f64.to_radians().cos())).abs() < 1e-15);
        // ẋ_cm = u − l·θ̇·sin θ with θ̇ = −pitch rate.
        assert!((s.x_cm_dot_m_per_s - (-0.1 + 0.2 * 80f64.to_radians().sin())).abs() < 1e-15);
        assert_eq!(s.x_zmp_m, 0.5);
    }

    #[test]
    fn masked_c_zeroes_the_unmeasured_row() {
        let c = MeasuredChannels { x_cm_dot: false }.c();
        assert_eq!(c[(1, 1)], 0.0);
        assert_eq!(c[(0, 0)], 1.0);
        assert_eq!(MeasuredChannels { x_cm_dot: false }.count(), 2);
    }
}
