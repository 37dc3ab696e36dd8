//! The seam between the engine and a controller: set the measurement,
//! `do_step(t, h)`, read the outputs. The controller in process, and any
//! controller FMU loaded through FMI import ([`fmu::FmuUnit`]); the testbed's
//! own FMU gives the in-process numbers bit for bit.

#[cfg(feature = "fmi-import")]
pub mod fmi2_slave;
#[cfg(feature = "fmi-import")]
pub mod fmu;
pub mod fmu_parameters;
#[cfg(feature = "fmi-import")]
mod python_runtime;

use controllers::interface::OutputSet;
use controllers::{
    BalanceController, ControllerOutputs, ImuArrayMeasurement, ImuOdometryMeasurement, StateMeasurement,
};

/// A controller failed a co-simulation call.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("controller: {0}")]
pub struct UnitError(pub String);

/// A balance controller as the engine sees it.
pub trait ControllerUnit {
    /// The measurement the controller's next sample takes
    /// (`measurement_mode = direct_states`).
    fn set_measurement(&mut self, y: &StateMeasurement) -> Result<(), UnitError>;
    /// The same from a body IMU and tread odometry
    /// (`measurement_mode = imu_odometry`); the controller converts it.
    fn set_imu_odometry(&mut self, m: &ImuOdometryMeasurement) -> Result<(), UnitError>;
    /// The raw readings of an IMU array and tread odometry
    /// (`measurement_mode = imu_array`); the controller fuses and tests them.
    fn set_imu_array(&mut self, m: &ImuArrayMeasurement) -> Result<(), UnitError>;
    /// Advances the controller from `t_s` to `t_s + h_s`.
    fn do_step(&mut self, t_s: f64, h_s: f64) -> Result<(), UnitError>;
    /// The outputs at the current communication point.
    fn outputs(&mut self) -> Result<ControllerOutputs, UnitError>;
    /// Which of the interface's outputs it has; the recording leaves the
    /// others' cells empty.
    fn declared_outputs(&self) -> OutputSet {
        OutputSet::ALL
    }
}

/// The controller in process.
pub struct InProcessUnit(pub BalanceController);

impl ControllerUnit for InProcessUnit {
    fn set_measurement(&mut self, y: &StateMeasurement) -> Result<(), UnitError> {
        self.0.set_measurement(*y).map_err(|e| UnitError(e.to_string()))
    }

    fn set_imu_odometry(&mut self, m: &ImuOdometryMeasurement) -> Result<(), UnitError> {
        self.0.set_imu_odometry(*m).map_err(|e| UnitError(e.to_string()))
    }

    fn set_imu_array(&mut self, m: &ImuArrayMeasurement) -> Result<(), UnitError> {
        self.0.set_imu_array(m).map_err(|e| UnitError(e.to_string()))
    }

    fn do_step(&mut self, t_s: f64, h_s: f64) -> Result<(), UnitError> {
        self.0.do_step(t_s, h_s).map_err(|e| UnitError(e.to_string()))
    }

    fn outputs(&mut self) -> Result<ControllerOutputs, UnitError> {
        Ok(self.0.outputs())
    }
}
