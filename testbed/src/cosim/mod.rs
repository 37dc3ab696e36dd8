//! The co-simulation interface between the master and a controller, and the
//! master loop itself.
//!
//! The master talks to a controller only through [`ControllerUnit`]: set the
//! inputs, `do_step(t, h)`, read the outputs. The in-process
//! [`controllers::BalanceController`] implements it here, and [`FmuUnit`]
//! drives the same controller packaged as an FMU.

mod emulation;
mod fmu_unit;
mod master;
mod rig_master;

pub use emulation::{EmulationOutcome, GRAVITY_M_PER_S2, IMU_COLUMNS, ImuRecorder, run_emulation};
pub use fmu_unit::{
    ControllerFmu, FmuUnit, IMU_INPUTS as FMU_IMU_INPUTS, INPUTS as FMU_INPUTS, OUTPUTS as FMU_OUTPUTS,
};
pub use master::{Fall, RunError, TrialResult, run_trial};
pub use rig_master::{Impact, RIG_COLUMNS, RigOutcome, RigRecorder, RigTrace, run_rig};

use controllers::{BalanceController, ControllerOutputs, ImuOdometryMeasurement, StateMeasurement};

/// A controller failed a co-simulation call.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("controller: {0}")]
pub struct UnitError(pub String);

/// A balance controller as the master sees it.
pub trait ControllerUnit {
    /// The measurement the controller's next sample takes.
    fn set_measurement(&mut self, y: &StateMeasurement) -> Result<(), UnitError>;
    /// The same from a body IMU and tread odometry, which the controller's
    /// measurement model converts to the states.
    fn set_imu_odometry(&mut self, m: &ImuOdometryMeasurement) -> Result<(), UnitError>;
    /// Advances the controller from `t_s` to `t_s + h_s`.
    fn do_step(&mut self, t_s: f64, h_s: f64) -> Result<(), UnitError>;
    /// The outputs at the current communication point.
    fn outputs(&mut self) -> Result<ControllerOutputs, UnitError>;
}

/// The in-process controller with the link length of its measurement model
/// (the FMU takes the same as its `link_length_m` parameter).
pub struct InProcessUnit {
    pub controller: BalanceController,
    pub link_length_m: f64,
}

impl InProcessUnit {
    pub fn new(controller: BalanceController, link_length_m: f64) -> Self {
        Self { controller, link_length_m }
    }
}

impl ControllerUnit for InProcessUnit {
    fn set_measurement(&mut self, y: &StateMeasurement) -> Result<(), UnitError> {
        self.controller.set_measurement(*y).map_err(|e| UnitError(e.to_string()))
    }

    fn set_imu_odometry(&mut self, m: &ImuOdometryMeasurement) -> Result<(), UnitError> {
        self.controller.set_imu_odometry(*m, self.link_length_m).map_err(|e| UnitError(e.to_string()))
    }

    fn do_step(&mut self, t_s: f64, h_s: f64) -> Result<(), UnitError> {
        self.controller.do_step(t_s, h_s).map_err(|e| UnitError(e.to_string()))
    }

    fn outputs(&mut self) -> Result<ControllerOutputs, UnitError> {
        Ok(self.controller.outputs())
    }
}
