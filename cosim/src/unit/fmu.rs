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

use super::description::{Causality, Description, Unpacked, VarType};
use super::fmu_parameters::Refusal;
use super::host::{self, HostedSlave, Hosting};
use super::slave::{self, CallError, Instance, InstantiateError, SavedState};
use super::{ControllerUnit, UnitError};
use controllers::interface::{DIRECT_STATE_INPUTS, IMU_ARRAY_INPUTS, IMU_ODOMETRY_INPUTS, OUTPUTS, OutputSet, Signal};
use controllers::interface::{input_required, output};
use controllers::{ControllerOutputs, ControllerParams, Measurement, MeasurementMode, PARAMS, Value};

pub use super::INTERFACE_DOC;
pub use super::fmu_parameters::{FmuParameter, FmuValue};

/// One parameter value as the FMU's declared type takes it.
#[derive(Debug, Clone)]
enum Setting {
    Real(f64),
    Integer(i32),
    Enumeration(i32),
    Boolean(bool),
    String(CString),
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
    fn read(md: &Description, signals: &[Signal], causality: Causality) -> Self {
        let mut d = Declared { refs: Vec::with_capacity(signals.len()), wrong: Vec::new() };
        let real = VarType::Real.name(md.standard);
        for s in signals {
            let found = md.variable(s.name);
            let ok = found.filter(|v| v.causality == causality && v.ty == VarType::Real);
            if let (Some(v), None) = (found, ok) {
                d.wrong.push(format!(
                    "`{}` is declared {} {} (the interface's is a {real} {})",
                    s.name,
                    md.type_name(v),
                    v.causality.name(),
                    causality.name()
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
    unpacked: Arc<Unpacked>,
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
        let unpacked = Unpacked::load(path).map_err(|source| UnitError::Load { path: path.to_path_buf(), source })?;
        let md = &unpacked.description;
        if md.co_simulation.is_none() {
            return Err(UnitError::NotCoSimulation { path: path.to_path_buf() });
        }
        Ok(Self {
            path: path.to_path_buf(),
            direct_inputs: Declared::read(md, &DIRECT_STATE_INPUTS, Causality::Input),
            imu_inputs: Declared::read(md, &IMU_ODOMETRY_INPUTS, Causality::Input),
            array_inputs: Declared::read(md, &IMU_ARRAY_INPUTS, Causality::Input),
            outputs: Declared::read(md, &OUTPUTS, Causality::Output),
            unpacked: Arc::new(unpacked),
        })
    }

    /// What the FMU's modelDescription says.
    pub fn description(&self) -> &Description {
        &self.unpacked.description
    }

    pub fn path(&self) -> &Path {
        &self.path
    }

    /// Whether the FMU has a parameter of this name.
    pub fn declares_parameter(&self, name: &str) -> bool {
        self.description().variable(name).is_some_and(|v| v.causality == Causality::Parameter)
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
        let real = VarType::Real.name(self.description().standard);
        let mut missing = Vec::new();
        for (i, (s, r)) in signals.iter().zip(&declared.refs).enumerate() {
            match r {
                Some(vr) => {
                    b.input_refs.push(*vr);
                    b.input_slots.push(i);
                }
                None if input_required(mode, i, params.measure_velocity, slots) => {
                    missing.push(format!("{real} input `{}` ({})", s.name, s.unit));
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
            missing.push(format!("{real} output `{}` ({})", OUTPUTS[output::U].name, OUTPUTS[output::U].unit));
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
        let md = self.description();
        let mut out = Vec::new();
        for spec in &PARAMS {
            let Some(v) = md.variable(spec.name) else { continue };
            if v.causality != Causality::Parameter {
                continue;
            }
            let setting = match (spec.get(params), &v.ty) {
                (Value::Real(x), VarType::Real) => Setting::Real(x),
                (Value::Enum(x) | Value::Integer(x), VarType::Integer) => Setting::Integer(x),
                (Value::Enum(x) | Value::Integer(x), VarType::Enumeration) => Setting::Enumeration(x),
                (Value::Boolean(x), VarType::Boolean) => Setting::Boolean(x),
                (_, _) => {
                    return Err(UnitError::ParameterType {
                        path: self.path.clone(),
                        name: spec.name,
                        declared: md.type_name(v),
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
        let md = self.description();
        let fmu = self.path.display().to_string();
        let parameters = || {
            let names: Vec<String> = md
                .variables
                .iter()
                .filter(|v| v.causality == Causality::Parameter)
                .map(|v| format!("`{}` ({})", v.name, md.type_name(v)))
                .collect();
            if names.is_empty() { "none".to_string() } else { names.join(", ") }
        };
        let mut out = Vec::new();
        for p in extra {
            let refused =
                |why| UnitError::FmuParameter { origin: p.origin.clone(), name: p.name.clone(), why: Box::new(why) };
            let v = md.variable(&p.name).ok_or_else(|| {
                refused(Refusal::NoSuchVariable { fmu: fmu.clone(), name: p.name.clone(), parameters: parameters() })
            })?;
            if v.causality != Causality::Parameter {
                return Err(refused(Refusal::NotAParameter {
                    fmu: fmu.clone(),
                    name: p.name.clone(),
                    declared: md.type_name(v),
                    causality: v.causality.name(),
                    parameters: parameters(),
                }));
            }
            let int32 = |x: i64| i32::try_from(x).map_err(|_| refused(Refusal::NotAnI32(x)));
            let setting = match (&p.value, &v.ty) {
                (FmuValue::Real(x), VarType::Real) => Some(Setting::Real(*x)),
                // A TOML integer is a fine Real.
                (FmuValue::Integer(x), VarType::Real) => Some(Setting::Real(*x as f64)),
                (FmuValue::Integer(x), VarType::Integer) => Some(Setting::Integer(int32(*x)?)),
                (FmuValue::Integer(x), VarType::Enumeration) => Some(Setting::Enumeration(int32(*x)?)),
                (FmuValue::Boolean(x), VarType::Boolean) => Some(Setting::Boolean(*x)),
                (FmuValue::String(s), VarType::String) => {
                    Some(Setting::String(CString::new(s.as_str()).map_err(|_| refused(Refusal::NulByte))?))
                }
                _ => None,
            };
            let Some(setting) = setting else {
                let expected = match v.ty {
                    VarType::Real => "a float",
                    VarType::Integer | VarType::Enumeration => "an integer",
                    VarType::Boolean => "a boolean",
                    VarType::String => "a string",
                    VarType::Other(_) => "a value of a type the testbed does not set",
                };
                return Err(refused(Refusal::WrongType {
                    kind: p.value.kind(),
                    value: p.value.clone(),
                    expected,
                    fmu: fmu.clone(),
                    name: p.name.clone(),
                    declared: md.type_name(v),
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
            self.unpacked.binary().map_err(|source| UnitError::Instantiate { path: self.path.clone(), source })?;
        let hosted = hosting.out_of_process(self.description().generation_tool.as_deref());
        let made: Result<Box<dyn Instance>, InstantiateError> = if hosted {
            HostedSlave::spawn(&host::program(), &binary, name, true, hosting).map(|s| Box::new(s) as Box<dyn Instance>)
        } else {
            slave::instantiate(&binary, name, true, false)
        };
        let mut inst = made.map_err(|source| UnitError::Instantiate { path: self.path.clone(), source })?;
        let context = shown.to_string();
        inst.setup_experiment(0.0).map_err(|e| failed(&context, e))?;
        for (vr, setting, what) in &settings {
            let vr = [*vr];
            let set = match setting {
                Setting::Real(x) => inst.set_real(&vr, &[*x]),
                Setting::Integer(x) => inst.set_integer(&vr, &[*x]),
                Setting::Enumeration(x) => inst.set_enumeration(&vr, &[*x]),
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
            _unpacked: Arc::clone(&self.unpacked),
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
    _unpacked: Arc<Unpacked>,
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
