//! The controller's inputs and outputs as a co-simulation master sees them:
//! the names, units and meanings the FMU's variable table and the testbed's
//! FMU master both read from here.

use nalgebra::Vector3;

use crate::model::{ImuOdometryMeasurement, MeasurementMode, StateMeasurement};
use crate::unit::ControllerOutputs;

/// One input or output.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Signal {
    pub name: &'static str,
    /// FMI unit string.
    pub unit: &'static str,
    pub doc: &'static str,
}

const fn signal(name: &'static str, unit: &'static str, doc: &'static str) -> Signal {
    Signal { name, unit, doc }
}

/// The inputs of [`MeasurementMode::DirectStates`], in
/// [`StateMeasurement`]'s order.
pub const DIRECT_STATE_INPUTS: [Signal; 3] = [
    signal("x_cm_meas_m", "m", "Measured CM position"),
    signal("x_cm_dot_meas_m_per_s", "m/s", "Measured CM velocity (ignored unless measure_velocity)"),
    signal("x_zmp_meas_m", "m", "Measured ZMP (base) position"),
];

/// The inputs of [`MeasurementMode::ImuOdometry`], in
/// [`ImuOdometryMeasurement`]'s order.
pub const IMU_ODOMETRY_INPUTS: [Signal; 4] = [
    signal(
        "imu_pitch_rad",
        "rad",
        "Body pitch from vertical, positive with the CM ahead (measurement_mode = imu_odometry)",
    ),
    signal("imu_pitch_rate_rad_per_s", "rad/s", "Body pitch rate (measurement_mode = imu_odometry)"),
    signal("tread_position_m", "m", "Base position from tread odometry (measurement_mode = imu_odometry)"),
    signal("tread_speed_m_per_s", "m/s", "Base speed from tread odometry (measurement_mode = imu_odometry)"),
];

/// The outputs, in [`ControllerOutputs::to_array`]'s order. The first, the
/// tread-speed command, is the one a plant needs.
pub const OUTPUTS: [Signal; 13] = [
    signal("u_m_per_s", "m/s", "Tread speed command u = dx_zmp/dt, held until the next control tick (Eq. 15)"),
    signal("x_cm_est_m", "m", "Estimated CM position x_hat[k|k-1]"),
    signal("x_cm_dot_est_m_per_s", "m/s", "Estimated CM velocity x_hat[k|k-1]"),
    signal("x_zmp_est_m", "m", "Estimated ZMP position x_hat[k|k-1]"),
    signal("x_zmp_des_m", "m", "Desired ZMP of the last control tick (Eq. 14)"),
    signal("x_cm_dd_des_m_per_s2", "m/s2", "Desired CM acceleration of the last control tick (Eq. 13)"),
    signal("innovation_x_cm_m", "m", "Innovation of the last sample, CM position"),
    signal("innovation_x_cm_dot_m_per_s", "m/s", "Innovation of the last sample, CM velocity"),
    signal("innovation_x_zmp_m", "m", "Innovation of the last sample, ZMP position"),
    signal("nis", "1", "Normalised innovation squared of the last sample (0 for raw)"),
    signal(
        "mpc_status",
        "1",
        "MPC status at the last control tick: 0 solved, 1 reduced accuracy, 2-6 not solved (PD commanded), -1 the law is PD",
    ),
    signal("mpc_iterations", "1", "QP solver iterations at the last control tick (0 for PD)"),
    signal("mpc_fallbacks", "1", "Control ticks so far at which the MPC did not solve and PD commanded"),
];

impl MeasurementMode {
    /// The inputs this mode reads.
    pub fn inputs(self) -> &'static [Signal] {
        match self {
            MeasurementMode::DirectStates => &DIRECT_STATE_INPUTS,
            MeasurementMode::ImuOdometry => &IMU_ODOMETRY_INPUTS,
        }
    }
}

impl StateMeasurement {
    pub fn to_array(self) -> [f64; 3] {
        [self.x_cm_m, self.x_cm_dot_m_per_s, self.x_zmp_m]
    }
}

impl ImuOdometryMeasurement {
    pub fn to_array(self) -> [f64; 4] {
        [self.pitch_rad, self.pitch_rate_rad_per_s, self.tread_position_m, self.tread_speed_m_per_s]
    }
}

impl ControllerOutputs {
    pub fn to_array(&self) -> [f64; OUTPUTS.len()] {
        let (x, nu) = (self.x_hat, self.innovation);
        [
            self.u_m_per_s,
            x[0],
            x[1],
            x[2],
            self.x_zmp_des_m,
            self.x_cm_dd_des_m_per_s2,
            nu[0],
            nu[1],
            nu[2],
            self.nis,
            self.mpc_status,
            self.mpc_iterations,
            self.mpc_fallbacks,
        ]
    }

    pub fn from_array(v: [f64; OUTPUTS.len()]) -> Self {
        Self {
            u_m_per_s: v[0],
            x_hat: Vector3::new(v[1], v[2], v[3]),
            x_zmp_des_m: v[4],
            x_cm_dd_des_m_per_s2: v[5],
            innovation: Vector3::new(v[6], v[7], v[8]),
            nis: v[9],
            mpc_status: v[10],
            mpc_iterations: v[11],
            mpc_fallbacks: v[12],
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn outputs_round_trip_through_the_array() {
        let o = ControllerOutputs {
            u_m_per_s: 1.0,
            x_hat: Vector3::new(2.0, 3.0, 4.0),
            x_zmp_des_m: 5.0,
            x_cm_dd_des_m_per_s2: 6.0,
            innovation: Vector3::new(7.0, 8.0, 9.0),
            nis: 10.0,
            mpc_status: 11.0,
            mpc_iterations: 12.0,
            mpc_fallbacks: 13.0,
        };
        assert_eq!(ControllerOutputs::from_array(o.to_array()), o);
        assert_eq!(OUTPUTS[0].name, "u_m_per_s");
    }
}
