//! A controller FMU as a [`ControllerUnit`], loaded through FMI import (the
//! `fmi` crate). The engine cannot tell it from the in-process controller,
//! and must not: both give the same numbers.

use std::path::{Path, PathBuf};
use std::sync::Arc;

use controllers::interface::{DIRECT_STATE_INPUTS, IMU_ARRAY_INPUTS, IMU_ODOMETRY_INPUTS, OUTPUTS};
use controllers::{
    ControllerOutputs, ControllerParams, ImuArrayMeasurement, ImuOdometryMeasurement, PARAMS, StateMeasurement, Value,
};
use fmi::fmi2::import::Fmi2Import;
use fmi::fmi2::instance::{CoSimulation, Common, InstanceCS};
use fmi::fmi2::schema::{Causality, ScalarVariableElement};
use fmi::traits::FmiImport;

use super::{ControllerUnit, UnitError, fmu_log};

const N_OUT: usize = OUTPUTS.len();

/// An FMU file, unpacked once and instantiated per trial.
pub struct ControllerFmu {
    path: PathBuf,
    import: Arc<Fmi2Import>,
    direct_inputs: [u32; DIRECT_STATE_INPUTS.len()],
    imu_inputs: [u32; IMU_ODOMETRY_INPUTS.len()],
    array_inputs: [u32; IMU_ARRAY_INPUTS.len()],
    outputs: [u32; N_OUT],
}

fn failed(what: String) -> UnitError {
    match fmu_log::take_last() {
        Some(log) => UnitError(format!("{what}; the FMU logged: {log}")),
        None => UnitError(what),
    }
}

impl ControllerFmu {
    /// Unpacks `path` and checks that it is a balance controller FMU: a
    /// co-simulation FMU with the controller interface's inputs and outputs
    /// (`controllers::interface`), value references read from its
    /// modelDescription.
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
        let refs = |signals: &[controllers::interface::Signal], causality: Causality, out: &mut [u32]| {
            for (slot, s) in out.iter_mut().zip(signals) {
                *slot = vr(s.name, causality.clone())?;
            }
            Ok::<(), UnitError>(())
        };
        let mut direct_inputs = [0; DIRECT_STATE_INPUTS.len()];
        refs(&DIRECT_STATE_INPUTS, Causality::Input, &mut direct_inputs)?;
        let mut imu_inputs = [0; IMU_ODOMETRY_INPUTS.len()];
        refs(&IMU_ODOMETRY_INPUTS, Causality::Input, &mut imu_inputs)?;
        let mut array_inputs = [0; IMU_ARRAY_INPUTS.len()];
        refs(&IMU_ARRAY_INPUTS, Causality::Input, &mut array_inputs)?;
        let mut outputs = [0; N_OUT];
        refs(&OUTPUTS, Causality::Output, &mut outputs)?;
        Ok(Self {
            path: path.to_path_buf(),
            import: Arc::new(import),
            direct_inputs,
            imu_inputs,
            array_inputs,
            outputs,
        })
    }

    pub fn path(&self) -> &Path {
        &self.path
    }

    /// A new instance running the controller `params` describe, initialized
    /// and ready to step from t = 0. Every parameter of the controller's
    /// table is set by name, with the type its modelDescription declares.
    pub fn instantiate(&self, name: &str, params: &ControllerParams) -> Result<FmuUnit, UnitError> {
        let shown = self.path.display();
        let mut inst: InstanceCS = self
            .import
            .instantiate_cs(name, false, true)
            .map_err(|e| failed(format!("{shown}: fmi2Instantiate failed: {e}")))?;
        let md = self.import.model_description();
        Common::setup_experiment(&mut inst, None, 0.0, None)
            .map_err(|e| failed(format!("{shown}: fmi2SetupExperiment: {e}")))?;
        for spec in &PARAMS {
            let v = md.model_variable_by_name(spec.name).map_err(|_| {
                UnitError(format!("{shown} has no parameter `{}`; is it an older BalanceController?", spec.name))
            })?;
            let vr = [v.value_reference];
            let value = spec.get(params);
            let set = match (value, &v.elem) {
                (Value::Real(x), ScalarVariableElement::Real(_)) => inst.set_real(&vr, &[x]),
                (
                    Value::Enum(x) | Value::Integer(x),
                    ScalarVariableElement::Enumeration | ScalarVariableElement::Integer(_),
                ) => inst.set_integer(&vr, &[x]),
                (Value::Boolean(x), ScalarVariableElement::Boolean(_)) => inst.set_boolean(&vr, &[x as i32]),
                (_, elem) => {
                    return Err(UnitError(format!(
                        "{shown}: parameter `{}` is declared {elem:?} in its modelDescription; the controller's is {}",
                        spec.name,
                        spec.ty.name()
                    )));
                }
            };
            set.map_err(|e| failed(format!("{shown}: setting `{}` = {value}: {e}", spec.name)))?;
        }
        Common::enter_initialization_mode(&mut inst)
            .map_err(|e| failed(format!("{shown}: fmi2EnterInitializationMode: {e}")))?;
        Common::exit_initialization_mode(&mut inst)
            .map_err(|e| failed(format!("{shown}: fmi2ExitInitializationMode: {e}")))?;
        Ok(FmuUnit {
            inst,
            direct_inputs: self.direct_inputs,
            imu_inputs: self.imu_inputs,
            array_inputs: self.array_inputs,
            outputs: self.outputs,
            _import: Arc::clone(&self.import),
        })
    }
}

/// One FMU instance driven by the master.
pub struct FmuUnit {
    // Dropped first: the instance frees itself before the unpacked FMU goes.
    inst: InstanceCS,
    direct_inputs: [u32; DIRECT_STATE_INPUTS.len()],
    imu_inputs: [u32; IMU_ODOMETRY_INPUTS.len()],
    array_inputs: [u32; IMU_ARRAY_INPUTS.len()],
    outputs: [u32; N_OUT],
    _import: Arc<Fmi2Import>,
}

impl ControllerUnit for FmuUnit {
    fn set_measurement(&mut self, y: &StateMeasurement) -> Result<(), UnitError> {
        self.inst
            .set_real(&self.direct_inputs, &y.to_array())
            .map(|_| ())
            .map_err(|e| failed(format!("fmi2SetReal: {e}")))
    }

    fn set_imu_odometry(&mut self, m: &ImuOdometryMeasurement) -> Result<(), UnitError> {
        self.inst.set_real(&self.imu_inputs, &m.to_array()).map(|_| ()).map_err(|e| failed(format!("fmi2SetReal: {e}")))
    }

    fn set_imu_array(&mut self, m: &ImuArrayMeasurement) -> Result<(), UnitError> {
        self.inst
            .set_real(&self.array_inputs, &m.to_array())
            .map(|_| ())
            .map_err(|e| failed(format!("fmi2SetReal: {e}")))
    }

    fn do_step(&mut self, t_s: f64, h_s: f64) -> Result<(), UnitError> {
        self.inst.do_step(t_s, h_s, true).map(|_| ()).map_err(|e| failed(format!("fmi2DoStep: {e}")))
    }

    fn outputs(&mut self) -> Result<ControllerOutputs, UnitError> {
        let mut v = [0.0; N_OUT];
        self.inst.get_real(&self.outputs, &mut v).map_err(|e| failed(format!("fmi2GetReal: {e}")))?;
        Ok(ControllerOutputs::from_array(v))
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
