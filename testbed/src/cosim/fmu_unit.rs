//! A controller FMU as a [`ControllerUnit`], loaded through FMI import (the
//! `fmi` crate). The master cannot tell it from the in-process controller,
//! and must not: both give the same numbers.

use std::path::{Path, PathBuf};
use std::sync::Arc;

use controllers::{BalanceControllerConfig, ControllerOutputs, ImuOdometryMeasurement, StateMeasurement};
use fmi::fmi2::import::Fmi2Import;
use fmi::fmi2::instance::{CoSimulation, Common, InstanceCS};
use fmi::fmi2::schema::{Causality, ScalarVariableElement};
use fmi::traits::FmiImport;
use fmu::balance::{MeasurementMode, ParamValue, parameter_values};

use super::{ControllerUnit, UnitError};
use crate::fmu_log;

/// The measurement inputs the master drives, in this order.
pub const INPUTS: [&str; 3] = ["x_cm_meas_m", "x_cm_dot_meas_m_per_s", "x_zmp_meas_m"];
/// The inputs of the IMU measurement mode, in this order.
pub const IMU_INPUTS: [&str; 4] =
    ["imu_pitch_rad", "imu_pitch_rate_rad_per_s", "tread_position_m", "tread_speed_m_per_s"];
/// The outputs the master reads, in this order.
pub const OUTPUTS: [&str; 10] = [
    "u_m_per_s",
    "x_cm_est_m",
    "x_cm_dot_est_m_per_s",
    "x_zmp_est_m",
    "x_zmp_des_m",
    "x_cm_dd_des_m_per_s2",
    "innovation_x_cm_m",
    "innovation_x_cm_dot_m_per_s",
    "innovation_x_zmp_m",
    "nis",
];

/// An FMU file, unpacked once and instantiated per trial.
pub struct ControllerFmu {
    path: PathBuf,
    import: Arc<Fmi2Import>,
    inputs: [u32; 3],
    imu_inputs: [u32; 4],
    outputs: [u32; 10],
}

fn failed(what: String) -> UnitError {
    match fmu_log::take_last() {
        Some(log) => UnitError(format!("{what}; the FMU logged: {log}")),
        None => UnitError(what),
    }
}

impl ControllerFmu {
    /// Unpacks `path` and checks that it is a balance controller FMU: a
    /// co-simulation FMU with our inputs and outputs.
    pub fn load(path: &Path) -> Result<Self, UnitError> {
        fmu_log::install();
        let shown = path.display();
        let import: Fmi2Import =
            fmi::import::from_path(path).map_err(|e| UnitError(format!("cannot load FMU {shown}: {e}")))?;
        let md = import.model_description();
        if md.co_simulation.is_none() {
            return Err(UnitError(format!("{shown} is not a co-simulation FMU")));
        }
        let vr = |name: &str, causality: Causality| -> Result<u32, UnitError> {
            let v = md.model_variable_by_name(name).map_err(|_| {
                UnitError(format!(
                    "{shown} has no variable `{name}`: the testbed drives BalanceController FMUs (testbed fmu build)"
                ))
            })?;
            if v.causality != causality || !matches!(v.elem, ScalarVariableElement::Real(_)) {
                return Err(UnitError(format!("{shown}: `{name}` is not a Real {causality:?}")));
            }
            Ok(v.value_reference)
        };
        let mut inputs = [0; 3];
        for (slot, name) in inputs.iter_mut().zip(INPUTS) {
            *slot = vr(name, Causality::Input)?;
        }
        let mut imu_inputs = [0; 4];
        for (slot, name) in imu_inputs.iter_mut().zip(IMU_INPUTS) {
            *slot = vr(name, Causality::Input)?;
        }
        let mut outputs = [0; 10];
        for (slot, name) in outputs.iter_mut().zip(OUTPUTS) {
            *slot = vr(name, Causality::Output)?;
        }
        Ok(Self { path: path.to_path_buf(), import: Arc::new(import), inputs, imu_inputs, outputs })
    }

    pub fn path(&self) -> &Path {
        &self.path
    }

    /// A new instance running the controller `cfg` describes, reading its
    /// measurement in `mode`, initialized and ready to step from t = 0.
    pub fn instantiate(
        &self,
        name: &str,
        cfg: &BalanceControllerConfig,
        link_length_m: f64,
        mode: MeasurementMode,
    ) -> Result<FmuUnit, UnitError> {
        let shown = self.path.display();
        let mut inst: InstanceCS = self
            .import
            .instantiate_cs(name, false, true)
            .map_err(|e| failed(format!("{shown}: fmi2Instantiate failed: {e}")))?;
        let md = self.import.model_description();
        Common::setup_experiment(&mut inst, None, 0.0, None)
            .map_err(|e| failed(format!("{shown}: fmi2SetupExperiment: {e}")))?;
        for (pname, value) in parameter_values(cfg, link_length_m, mode) {
            let v = md.model_variable_by_name(pname).map_err(|_| {
                UnitError(format!("{shown} has no parameter `{pname}`; is it an older BalanceController?"))
            })?;
            let vr = [v.value_reference];
            let set = match value {
                ParamValue::Real(x) => inst.set_real(&vr, &[x]),
                ParamValue::Integer(x) => inst.set_integer(&vr, &[x]),
                ParamValue::Boolean(x) => inst.set_boolean(&vr, &[x as i32]),
            };
            set.map_err(|e| failed(format!("{shown}: setting `{pname}` = {value:?}: {e}")))?;
        }
        Common::enter_initialization_mode(&mut inst)
            .map_err(|e| failed(format!("{shown}: fmi2EnterInitializationMode: {e}")))?;
        Common::exit_initialization_mode(&mut inst)
            .map_err(|e| failed(format!("{shown}: fmi2ExitInitializationMode: {e}")))?;
        Ok(FmuUnit {
            inst,
            inputs: self.inputs,
            imu_inputs: self.imu_inputs,
            outputs: self.outputs,
            _import: Arc::clone(&self.import),
        })
    }
}

/// One FMU instance driven by the master.
pub struct FmuUnit {
    // Dropped first: the instance frees itself before the unpacked FMU goes.
    inst: InstanceCS,
    inputs: [u32; 3],
    imu_inputs: [u32; 4],
    outputs: [u32; 10],
    _import: Arc<Fmi2Import>,
}

impl ControllerUnit for FmuUnit {
    fn set_measurement(&mut self, y: &StateMeasurement) -> Result<(), UnitError> {
        let values = [y.x_cm_m, y.x_cm_dot_m_per_s, y.x_zmp_m];
        self.inst.set_real(&self.inputs, &values).map(|_| ()).map_err(|e| failed(format!("fmi2SetReal: {e}")))
    }

    fn set_imu_odometry(&mut self, m: &ImuOdometryMeasurement) -> Result<(), UnitError> {
        let values = [m.pitch_rad, m.pitch_rate_rad_per_s, m.tread_position_m, m.tread_speed_m_per_s];
        self.inst.set_real(&self.imu_inputs, &values).map(|_| ()).map_err(|e| failed(format!("fmi2SetReal: {e}")))
    }

    fn do_step(&mut self, t_s: f64, h_s: f64) -> Result<(), UnitError> {
        self.inst.do_step(t_s, h_s, true).map(|_| ()).map_err(|e| failed(format!("fmi2DoStep: {e}")))
    }

    fn outputs(&mut self) -> Result<ControllerOutputs, UnitError> {
        let mut v = [0.0; 10];
        self.inst.get_real(&self.outputs, &mut v).map_err(|e| failed(format!("fmi2GetReal: {e}")))?;
        Ok(ControllerOutputs {
            u_m_per_s: v[0],
            x_hat: nalgebra::Vector3::new(v[1], v[2], v[3]),
            x_zmp_des_m: v[4],
            x_cm_dd_des_m_per_s2: v[5],
            innovation: nalgebra::Vector3::new(v[6], v[7], v[8]),
            nis: v[9],
        })
    }
}

/// FMU states, for `testbed fmu check` and the state round-trip tests.
impl FmuUnit {
    pub fn save_state(&mut self) -> Result<fmi::fmi2::instance::FmuState, UnitError> {
        self.inst.get_fmu_state().map_err(|e| failed(format!("fmi2GetFMUstate: {e}")))
    }

    pub fn restore_state(&mut self, state: &fmi::fmi2::instance::FmuState) -> Result<(), UnitError> {
        use fmi::traits::FmiStatus;
        self.inst.set_fmu_state(state).ok().map(|_| ()).map_err(|e| failed(format!("fmi2SetFMUstate: {e}")))
    }

    pub fn serialize_state(&mut self, state: &fmi::fmi2::instance::FmuState) -> Result<Vec<u8>, UnitError> {
        self.inst.serialize_fmu_state(state).map_err(|e| failed(format!("fmi2SerializeFMUstate: {e}")))
    }

    pub fn deserialize_state(&mut self, bytes: &[u8]) -> Result<fmi::fmi2::instance::FmuState, UnitError> {
        self.inst.deserialize_fmu_state(bytes).map_err(|e| failed(format!("fmi2DeSerializeFMUstate: {e}")))
    }
}
