//! The seam between the engine and a controller: set the measurement,
//! `do_step(t, h)`, read the outputs. The controller in process, and any
//! controller FMU loaded through FMI import ([`fmu::FmuUnit`]); the testbed's
//! own FMU gives the in-process numbers bit for bit.

#[cfg(feature = "fmi-import")]
pub mod description;
#[cfg(feature = "fmi-import")]
pub mod fmu;
pub mod fmu_parameters;
#[cfg(feature = "fmi-import")]
pub mod host;
#[cfg(feature = "fmi-import")]
pub mod host_failure;
pub mod hosting;
#[cfg(feature = "fmi-import")]
pub mod python_runtime;
#[cfg(feature = "fmi-import")]
pub mod slave;

use std::path::PathBuf;

use controllers::interface::OutputSet;
use controllers::{BalanceController, ControllerOutputs, Measurement, MeasurementMode, ParamEnum, StepError};

/// Where a user reads what a controller FMU must declare.
pub const INTERFACE_DOC: &str = "docs/src/controller-interface.md";

/// A controller failed a co-simulation call, or could not be set up for
/// one.
#[derive(Debug, thiserror::Error)]
pub enum UnitError {
    /// The in-process controller refused a call.
    #[error("controller: {0}")]
    Refused(#[from] StepError),
    /// An FMU file that does not load.
    #[cfg(feature = "fmi-import")]
    #[error("controller: cannot load FMU {}: {source}", path.display())]
    Load {
        path: PathBuf,
        #[source]
        source: description::LoadError,
    },
    #[error("controller: {} is not a co-simulation FMU (the testbed steps controllers with fmi2DoStep or fmi3DoStep)", path.display())]
    NotCoSimulation { path: PathBuf },
    /// An FMU that lacks, or declares otherwise, a variable the variant's
    /// measurement mode needs.
    #[error(
        "controller: {} cannot run a `measurement_mode = {}` controller: {}. What a controller FMU must declare: {INTERFACE_DOC}",
        path.display(),
        mode.name(),
        interface_problems(missing, wrong)
    )]
    Interface { path: PathBuf, mode: MeasurementMode, missing: Vec<String>, wrong: Vec<String> },
    /// A testbed parameter the FMU declares with another type.
    #[error(
        "controller: {}: parameter `{name}` is declared {declared} in its modelDescription; the testbed's parameter of that name is {expected}",
        path.display()
    )]
    ParameterType { path: PathBuf, name: &'static str, declared: String, expected: &'static str },
    /// A `[controller.fmu_parameters]` entry the FMU cannot take; `origin`
    /// is where the scenario set it (`file:line`).
    #[error("controller: {origin}: fmu_parameters.{name}: {why}")]
    FmuParameter { origin: String, name: String, why: Box<fmu_parameters::Refusal> },
    /// The FMU cannot be instantiated (its binary, its refusal).
    #[cfg(feature = "fmi-import")]
    #[error("controller: {}: cannot instantiate: {source}", path.display())]
    Instantiate {
        path: PathBuf,
        #[source]
        source: slave::InstantiateError,
    },
    /// An FMI call that failed, with what the FMU logged.
    #[cfg(feature = "fmi-import")]
    #[error("controller: {context}{}{source}", if context.is_empty() { "" } else { ": " })]
    Call {
        context: String,
        #[source]
        source: slave::CallError,
    },
    /// A command the plant cannot take.
    #[error("controller: output `{name}` is {value}")]
    NonFiniteOutput { name: &'static str, value: f64 },
    /// A controller implemented outside this crate, with its own error.
    #[error("controller: {0}")]
    Other(Box<dyn std::error::Error + Send + Sync>),
}

fn interface_problems(missing: &[String], wrong: &[String]) -> String {
    let mut why = Vec::new();
    if !missing.is_empty() {
        why.push(format!("it lacks {}", missing.join(", ")));
    }
    if !wrong.is_empty() {
        why.push(wrong.join("; "));
    }
    why.join("; ")
}

/// A balance controller as the engine sees it.
pub trait ControllerUnit {
    /// The measurement the controller's next sample takes, of the kind its
    /// measurement mode reads.
    fn set_measurement(&mut self, m: &Measurement) -> Result<(), UnitError>;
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
    fn set_measurement(&mut self, m: &Measurement) -> Result<(), UnitError> {
        Ok(self.0.set_measurement(*m)?)
    }

    fn do_step(&mut self, t_s: f64, h_s: f64) -> Result<(), UnitError> {
        Ok(self.0.do_step(t_s, h_s)?)
    }

    fn outputs(&mut self) -> Result<ControllerOutputs, UnitError> {
        Ok(self.0.outputs())
    }
}
