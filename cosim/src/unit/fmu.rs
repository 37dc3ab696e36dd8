//! Any controller FMU as a [`ControllerUnit`], loaded through FMI import (the
//! `fmi` crate): the testbed's own BalanceController, or one built elsewhere
//! (PythonFMU, a Modelica tool, C) that meets the controller interface of
//! `controllers::interface` (docs/src/controller-interface.md).
//!
//! The FMU is bound by variable name, never by value reference or position:
//! the inputs of the variant's measurement mode (those
//! [`input_required`] names must be there), the one required output
//! `u_m_per_s`, and whichever optional outputs it has, which the recording
//! keeps. Of the testbed's controller parameters (`controllers::PARAMS`)
//! only those the FMU declares are set; a scenario's
//! `[controller.fmu_parameters]` sets its others by name.

use std::ffi::CString;
use std::path::{Path, PathBuf};
use std::sync::Arc;

use controllers::interface::{DIRECT_STATE_INPUTS, IMU_ARRAY_INPUTS, IMU_ODOMETRY_INPUTS, OUTPUTS, OutputSet, Signal};
use controllers::interface::{input_required, output};
use controllers::{ControllerOutputs, ControllerParams, Measurement, MeasurementMode, PARAMS, Value};
use fmi::fmi2::import::Fmi2Import;
use fmi::fmi2::schema::{Causality, ScalarVariable, ScalarVariableElement};
use fmi::traits::FmiImport;

use super::fmi2_slave::{Binary, CallError, Instance, InstantiateError, SavedState, Slave};
use super::fmu_parameters::Refusal;
use super::host::{self, HostedSlave, Hosting};
use super::{ControllerUnit, UnitError};

pub use super::INTERFACE_DOC;
pub use super::fmu_parameters::{FmuParameter, FmuValue};

/// One parameter value as the FMU's declared type takes it.
#[derive(Debug, Clone)]
enum Setting {
    Real(f64),
    Integer(i32),
    Boolean(bool),
    String(CString),
}

fn declared_type(v: &ScalarVariable) -> &'static str {
    match v.elem {
        ScalarVariableElement::Real(_) => "Real",
        ScalarVariableElement::Integer(_) => "Integer",
        ScalarVariableElement::Boolean(_) => "Boolean",
        ScalarVariableElement::String => "String",
        ScalarVariableElement::Enumeration => "Enumeration",
    }
}

fn causality_name(c: &Causality) -> &'static str {
    match c {
        Causality::Parameter => "parameter",
        Causality::CalculatedParameter => "calculatedParameter",
        Causality::Input => "input",
        Causality::Output => "output",
        Causality::Local => "local",
        Causality::Independent => "independent",
    }
}

/// How the FMU declares each interface variable of one table.
#[derive(Debug, Clone)]
struct Declared {
    /// The value reference of each signal it declares as a Real of the
    /// interface's causality.
    refs: Vec<Option<u32>>,
    /// Signals it declares otherwise (wrong causality or type), explained.
    wrong: Vec<String>,
}

impl Declared {
    fn read(md: &fmi::fmi2::schema::Fmi2ModelDescription, signals: &[Signal], causality: Causality) -> Self {
        let mut d = Declared { refs: Vec::with_capacity(signals.len()), wrong: Vec::new() };
        for s in signals {
            let found = md.model_variable_by_name(s.name).ok();
            let ok = found.filter(|v| v.causality == causality && matches!(v.elem, ScalarVariableElement::Real(_)));
            if let (Some(v), None) = (found, ok) {
                d.wrong.push(format!(
                    "`{}` is declared {} {} (the interface's is a Real {})",
                    s.name,
                    declared_type(v),
                    causality_name(&v.causality),
                    causality_name(&causality)
                ));
            }
            d.refs.push(ok.map(|v| v.value_reference));
        }
        d
    }
}

/// An FMU file, unpacked once and instantiated per trial.
pub struct ControllerFmu {
    path: PathBuf,
    import: Arc<Fmi2Import>,
    direct_inputs: Declared,
    imu_inputs: Declared,
    array_inputs: Declared,
    outputs: Declared,
}

fn failed(context: &str, e: CallError) -> UnitError {
    UnitError::Call { context: context.to_string(), source: e }
}

/// What one trial's instance reads and writes: value references and the
/// slots of the measurement's and the outputs' arrays they stand for.
#[derive(Debug, Clone, Default)]
struct Binding {
    /// The measurement mode the inputs are of.
    mode: MeasurementMode,
    input_refs: Vec<u32>,
    /// For each input reference, its index in the measurement's
    /// `to_array()`.
    input_slots: Vec<usize>,
    output_refs: Vec<u32>,
    /// For each output reference, its index in [`OUTPUTS`].
    output_slots: Vec<usize>,
    declared: OutputSet,
}

impl ControllerFmu {
    /// Unpacks `path` and reads which of the controller interface's
    /// variables it declares. A co-simulation FMU is all this asks; whether
    /// it can run a given variant is [`ControllerFmu::check`]'s question.
    pub fn load(path: &Path) -> Result<Self, UnitError> {
        let import: Fmi2Import =
            fmi::import::from_path(path).map_err(|source| UnitError::Load { path: path.to_path_buf(), source })?;
        let md = import.model_description();
        if md.co_simulation.is_none() {
            return Err(UnitError::NotCoSimulation { path: path.to_path_buf() });
        }
        Ok(Self {
            path: path.to_path_buf(),
            direct_inputs: Declared::read(md, &DIRECT_STATE_INPUTS, Causality::Input),
            imu_inputs: Declared::read(md, &IMU_ODOMETRY_INPUTS, Causality::Input),
            array_inputs: Declared::read(md, &IMU_ARRAY_INPUTS, Causality::Input),
            outputs: Declared::read(md, &OUTPUTS, Causality::Output),
            import: Arc::new(import),
        })
    }

    pub fn path(&self) -> &Path {
        &self.path
    }

    /// Whether the FMU has a parameter of this name.
    pub fn declares_parameter(&self, name: &str) -> bool {
        self.import.model_description().model_variable_by_name(name).is_ok_and(|v| v.causality == Causality::Parameter)
    }

    /// The optional outputs this FMU has (and `u_m_per_s` if it has it).
    pub fn declared_outputs(&self) -> OutputSet {
        self.outputs.refs.iter().enumerate().filter(|(_, r)| r.is_some()).fold(OutputSet::NONE, |s, (i, _)| s.with(i))
    }

    /// The variables a variant running `params` reads and writes, or one
    /// error naming every missing or wrongly declared one.
    fn bind(&self, params: &ControllerParams) -> Result<Binding, UnitError> {
        let mode = params.measurement_mode;
        let (signals, declared) = match mode {
            MeasurementMode::DirectStates => (&DIRECT_STATE_INPUTS[..], &self.direct_inputs),
            MeasurementMode::ImuOdometry => (&IMU_ODOMETRY_INPUTS[..], &self.imu_inputs),
            MeasurementMode::ImuArray => (&IMU_ARRAY_INPUTS[..], &self.array_inputs),
        };
        let slots = params.array_slots_used();
        let mut b = Binding { mode, ..Binding::default() };
        let mut missing = Vec::new();
        for (i, (s, r)) in signals.iter().zip(&declared.refs).enumerate() {
            match r {
                Some(vr) => {
                    b.input_refs.push(*vr);
                    b.input_slots.push(i);
                }
                None if input_required(mode, i, params.measure_velocity, slots) => {
                    missing.push(format!("Real input `{}` ({})", s.name, s.unit));
                }
                None => {}
            }
        }
        for (i, r) in self.outputs.refs.iter().enumerate() {
            if let Some(vr) = r {
                b.output_refs.push(*vr);
                b.output_slots.push(i);
                b.declared = b.declared.with(i);
            }
        }
        if !b.declared.has(output::U) {
            missing.push(format!("Real output `{}` ({})", OUTPUTS[output::U].name, OUTPUTS[output::U].unit));
        }
        let wrong: Vec<String> = declared.wrong.iter().chain(&self.outputs.wrong).cloned().collect();
        if missing.is_empty() && wrong.is_empty() {
            return Ok(b);
        }
        Err(UnitError::Interface { path: self.path.clone(), mode, missing, wrong })
    }

    /// The testbed's own parameters this FMU declares, with the values
    /// `params` gives them; those it does not declare are not its business.
    fn own_settings(&self, params: &ControllerParams) -> Result<Vec<(u32, Setting, String)>, UnitError> {
        let md = self.import.model_description();
        let mut out = Vec::new();
        for spec in &PARAMS {
            let Ok(v) = md.model_variable_by_name(spec.name) else { continue };
            if v.causality != Causality::Parameter {
                continue;
            }
            let setting = match (spec.get(params), &v.elem) {
                (Value::Real(x), ScalarVariableElement::Real(_)) => Setting::Real(x),
                (
                    Value::Enum(x) | Value::Integer(x),
                    ScalarVariableElement::Enumeration | ScalarVariableElement::Integer(_),
                ) => Setting::Integer(x),
                (Value::Boolean(x), ScalarVariableElement::Boolean(_)) => Setting::Boolean(x),
                (_, _) => {
                    return Err(UnitError::ParameterType {
                        path: self.path.clone(),
                        name: spec.name,
                        declared: declared_type(v),
                        expected: spec.ty.name(),
                    });
                }
            };
            out.push((v.value_reference, setting, format!("`{}` = {}", spec.name, spec.get(params))));
        }
        Ok(out)
    }

    /// `[controller.fmu_parameters]` checked against the modelDescription:
    /// each must name a parameter of the FMU, with a value of its type.
    fn extra_settings(&self, extra: &[FmuParameter]) -> Result<Vec<(u32, Setting, String)>, UnitError> {
        let md = self.import.model_description();
        let fmu = self.path.display().to_string();
        let parameters = || {
            let names: Vec<String> = md
                .model_variables
                .variables
                .iter()
                .filter(|v| v.causality == Causality::Parameter)
                .map(|v| format!("`{}` ({})", v.name, declared_type(v)))
                .collect();
            if names.is_empty() { "none".to_string() } else { names.join(", ") }
        };
        let mut out = Vec::new();
        for p in extra {
            let refused =
                |why| UnitError::FmuParameter { origin: p.origin.clone(), name: p.name.clone(), why: Box::new(why) };
            let v = md.model_variable_by_name(&p.name).map_err(|_| {
                refused(Refusal::NoSuchVariable { fmu: fmu.clone(), name: p.name.clone(), parameters: parameters() })
            })?;
            if v.causality != Causality::Parameter {
                return Err(refused(Refusal::NotAParameter {
                    fmu: fmu.clone(),
                    name: p.name.clone(),
                    declared: declared_type(v),
                    causality: causality_name(&v.causality),
                    parameters: parameters(),
                }));
            }
            let setting = match (&p.value, &v.elem) {
                (FmuValue::Real(x), ScalarVariableElement::Real(_)) => Some(Setting::Real(*x)),
                // A TOML integer is a fine Real.
                (FmuValue::Integer(x), ScalarVariableElement::Real(_)) => Some(Setting::Real(*x as f64)),
                (FmuValue::Integer(x), ScalarVariableElement::Integer(_) | ScalarVariableElement::Enumeration) => {
                    Some(Setting::Integer(i32::try_from(*x).map_err(|_| refused(Refusal::NotAnI32(*x)))?))
                }
                (FmuValue::Boolean(x), ScalarVariableElement::Boolean(_)) => Some(Setting::Boolean(*x)),
                (FmuValue::String(s), ScalarVariableElement::String) => {
                    Some(Setting::String(CString::new(s.as_str()).map_err(|_| refused(Refusal::NulByte))?))
                }
                _ => None,
            };
            let Some(setting) = setting else {
                let expected = match v.elem {
                    ScalarVariableElement::Real(_) => "a float",
                    ScalarVariableElement::Integer(_) | ScalarVariableElement::Enumeration => "an integer",
                    ScalarVariableElement::Boolean(_) => "a boolean",
                    ScalarVariableElement::String => "a string",
                };
                return Err(refused(Refusal::WrongType {
                    kind: p.value.kind(),
                    value: p.value.clone(),
                    expected,
                    fmu: fmu.clone(),
                    name: p.name.clone(),
                    declared: declared_type(v),
                }));
            };
            out.push((v.value_reference, setting, format!("`{}` = {}", p.name, p.value)));
        }
        Ok(out)
    }

    /// Whether this FMU can run a variant with `params` and `extra`: every
    /// error [`ControllerFmu::instantiate`] would meet before a step.
    pub fn check(&self, params: &ControllerParams, extra: &[FmuParameter]) -> Result<OutputSet, UnitError> {
        let b = self.bind(params)?;
        self.own_settings(params)?;
        self.extra_settings(extra)?;
        Ok(b.declared)
    }

    /// A new instance running the controller `params` describe, initialized
    /// and ready to step from t = 0: the testbed's parameters it declares
    /// are set by name, then `extra`. `hosting` says whether it lives in a
    /// host process of its own (`host`) or in this one.
    pub fn instantiate(
        &self,
        name: &str,
        params: &ControllerParams,
        extra: &[FmuParameter],
        hosting: &Hosting,
    ) -> Result<FmuUnit, UnitError> {
        let binding = self.bind(params)?;
        let mut settings = self.own_settings(params)?;
        settings.extend(self.extra_settings(extra)?);
        let shown = self.path.display();
        let binary =
            Binary::of(&self.import).map_err(|source| UnitError::Instantiate { path: self.path.clone(), source })?;
        let hosted = hosting.out_of_process(self.import.model_description().generation_tool.as_deref());
        let made: Result<Box<dyn Instance>, InstantiateError> = if hosted {
            HostedSlave::spawn(&host::program(), &binary, name, true, hosting).map(|s| Box::new(s) as Box<dyn Instance>)
        } else {
            Slave::instantiate(&binary, name, true, false).map(|s| Box::new(s) as Box<dyn Instance>)
        };
        let mut inst = made.map_err(|source| UnitError::Instantiate { path: self.path.clone(), source })?;
        let context = shown.to_string();
        inst.setup_experiment(0.0).map_err(|e| failed(&context, e))?;
        for (vr, setting, what) in &settings {
            let vr = [*vr];
            let set = match setting {
                Setting::Real(x) => inst.set_real(&vr, &[*x]),
                Setting::Integer(x) => inst.set_integer(&vr, &[*x]),
                Setting::Boolean(x) => inst.set_boolean(&vr, &[*x]),
                Setting::String(s) => inst.set_string(&vr, std::slice::from_ref(s)),
            };
            set.map_err(|e| failed(&format!("{shown}: setting {what}"), e))?;
        }
        inst.enter_initialization_mode().map_err(|e| failed(&context, e))?;
        inst.exit_initialization_mode().map_err(|e| failed(&context, e))?;
        let inputs = binding.input_refs.len();
        let outputs = binding.output_refs.len();
        Ok(FmuUnit {
            inst,
            binding,
            input_values: vec![0.0; inputs],
            output_values: vec![0.0; outputs],
            _import: Arc::clone(&self.import),
        })
    }
}

/// One FMU instance driven by the master.
pub struct FmuUnit {
    // Dropped first: the instance frees itself before the unpacked FMU goes.
    inst: Box<dyn Instance>,
    binding: Binding,
    /// Reused each step: no allocation on the master's path.
    input_values: Vec<f64>,
    output_values: Vec<f64>,
    _import: Arc<Fmi2Import>,
}

impl FmuUnit {
    fn set_inputs(&mut self, values: &[f64]) -> Result<(), UnitError> {
        for (v, &slot) in self.input_values.iter_mut().zip(&self.binding.input_slots) {
            *v = values[slot];
        }
        self.inst.set_real(&self.binding.input_refs, &self.input_values).map_err(|e| failed("", e))
    }
}

impl ControllerUnit for FmuUnit {
    fn set_measurement(&mut self, m: &Measurement) -> Result<(), UnitError> {
        // The binding is the variant's mode's: a measurement of another
        // kind is the master's mistake, refused as the in-process
        // controller refuses it.
        if m.mode() != self.binding.mode {
            let (mode, given) = (self.binding.mode, m.mode());
            return Err(UnitError::Refused(controllers::StepError::WrongMode { mode, given }));
        }
        self.set_inputs(&m.values())
    }

    fn do_step(&mut self, t_s: f64, h_s: f64) -> Result<(), UnitError> {
        self.inst.do_step(t_s, h_s).map_err(|e| failed("", e))
    }

    fn outputs(&mut self) -> Result<ControllerOutputs, UnitError> {
        self.inst.get_real(&self.binding.output_refs, &mut self.output_values).map_err(|e| failed("", e))?;
        // An output the FMU lacks keeps the in-process controller's neutral
        // value (the PD law's mpc_status −1); the recording leaves it empty.
        let mut all = ControllerOutputs { mpc_status: -1.0, ..Default::default() }.to_array();
        for (&v, &slot) in self.output_values.iter().zip(&self.binding.output_slots) {
            all[slot] = v;
        }
        // The plant cannot take a non-finite command; the other outputs are
        // recorded as they are (an infinite NIS is a finding, not a fault).
        let u = all[output::U];
        if !u.is_finite() {
            return Err(UnitError::NonFiniteOutput { name: OUTPUTS[output::U].name, value: u });
        }
        Ok(ControllerOutputs::from_array(all))
    }

    fn declared_outputs(&self) -> OutputSet {
        self.binding.declared
    }
}

/// FMU states, for `testbed fmu check` and the state round-trip tests.
impl FmuUnit {
    pub fn save_state(&mut self) -> Result<SavedState, UnitError> {
        self.inst.get_state().map_err(|e| failed("", e))
    }

    pub fn restore_state(&mut self, state: &SavedState) -> Result<(), UnitError> {
        self.inst.set_state(*state).map_err(|e| failed("", e))
    }

    pub fn serialize_state(&mut self, state: &SavedState) -> Result<Vec<u8>, UnitError> {
        self.inst.serialize_state(*state).map_err(|e| failed("", e))
    }

    pub fn deserialize_state(&mut self, bytes: &[u8]) -> Result<SavedState, UnitError> {
        self.inst.deserialize_state(bytes).map_err(|e| failed("", e))
    }
}
