//! Why a call of the C API fails.
//!
//! A [`CallError`]'s `Display` is the whole message the master's logger
//! receives (through [`super::logging::Logger::error`], the one place an
//! error becomes a log line): the function, what was wrong and, for a model's
//! refusal, the model's error with its causes. Because the text already holds
//! every cause, no variant exposes one through `source()`: a chain walker
//! would print it twice.

use super::ffi::{fmi2StatusKind, fmi2Type};
use super::model::error_chain;
use super::state::FrameError;
use super::state_machine::{Function, NotAllowed, Phase};
use super::variables::{BaseType, EnumType};

/// A model's own error, boxed: the plumbing is generic over the model, its
/// errors are not.
pub type ModelError = Box<dyn std::error::Error + Send + Sync>;

/// The FMI standard a C function belongs to.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Standard {
    Fmi2,
    Fmi3,
}

/// The C function a call came in through, of either standard: the plumbing
/// below the C API is shared, and each message names the function the
/// master called and the states in its standard's words. Each standard's
/// `Function` converts into it (FMI 3.0's in `crate::fmi3`, which this
/// plumbing does not depend on).
#[derive(Debug, Clone, Copy)]
pub struct Api {
    pub name: &'static str,
    pub standard: Standard,
    /// A state of the instance as the standard names it.
    pub phase_name: fn(Phase) -> &'static str,
}

impl Api {
    /// A state as this function's standard names it.
    pub fn phase_name(self, phase: Phase) -> &'static str {
        (self.phase_name)(phase)
    }

    /// The type Real variables are read and written as.
    pub fn real_type(self) -> &'static str {
        match self.standard {
            Standard::Fmi2 => "Real",
            Standard::Fmi3 => "Float64",
        }
    }

    /// What ends initialization mode in this function's standard.
    fn exit_initialization(self) -> &'static str {
        match self.standard {
            Standard::Fmi2 => "fmi2ExitInitializationMode",
            Standard::Fmi3 => "fmi3ExitInitializationMode",
        }
    }
}

impl From<Function> for Api {
    fn from(f: Function) -> Self {
        Api { name: f.name(), standard: Standard::Fmi2, phase_name: Phase::as_str }
    }
}

impl std::fmt::Display for Api {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name)
    }
}

/// A failed call of the FMI C API, returned to the master as `fmi2Error`
/// or `fmi3Error`.
#[derive(Debug, thiserror::Error)]
pub enum CallError {
    /// The state machine's table refuses the call in the instance's state.
    #[error(transparent)]
    NotAllowed(#[from] NotAllowed),
    /// Another standard's state table refuses the call: its message.
    #[error("{0}")]
    StateTable(String),
    /// A capability the FMU does not declare; `also` when the table refuses
    /// the call as well.
    #[error("{function} is not supported: {why}{}", besides(.also))]
    Unsupported { function: Api, why: &'static str, also: Option<String> },

    /// A NULL array with a non-zero length (the message names the argument
    /// only, as the FMI headers do).
    #[error("{what} is NULL but its length is {len}")]
    NullArray { what: &'static str, len: usize },
    /// A NULL pointer where a value or an FMU state is needed.
    #[error("{function}: {what} is NULL")]
    NullArgument { function: Api, what: &'static str },
    /// A status kind the function does not serve.
    #[error("{function}: only {only} is a {base} status (kind = {kind})")]
    NotAStatus { function: Api, kind: fmi2StatusKind, only: &'static str, base: BaseType },

    #[error("{function}: unknown value reference {vr} (this FMU has {count} variables)")]
    UnknownValueReference { function: Api, vr: u32, count: usize },
    #[error("{function}: unknown value reference {vr}: this FMU has no String variables")]
    NoStringVariables { function: Api, vr: u32 },
    /// A value reference used with a function of another base type.
    #[error("{function}: value reference {vr} is `{name}`, a {is} variable, not {want}")]
    WrongType { function: Api, vr: u32, name: &'static str, is: &'static str, want: &'static str },
    /// Initialization mode serves outputs only (FMI 2.0 §4.2.4, footnote 2).
    #[error(
        "{function}: cannot read `{name}` (value reference {vr}) in state `{}`: only outputs are computed \
         there; read it after {}", function.phase_name(*phase), function.exit_initialization()
    )]
    NotGettable { function: Api, name: &'static str, vr: u32, phase: Phase },
    #[error("{function}: cannot set `{name}` (value reference {vr}): {}", why.text(*function))]
    NotSettable { function: Api, name: &'static str, vr: u32, why: Unsettable },
    #[error("{function}: `{name}` = {value} is not finite")]
    NotFinite { function: Api, name: &'static str, value: f64 },
    #[error("{function}: `{name}` = {value} is out of range; allowed: [{}, {}]", bound(.min, "-inf"), bound(.max, "inf"))]
    RealOutOfRange { function: Api, name: &'static str, value: f64, min: Option<f64>, max: Option<f64> },
    #[error("{function}: `{name}` = {value} is out of range")]
    IntegerOutOfRange { function: Api, name: &'static str, value: i64 },
    #[error("{function}: `{name}` = {value} is not a {}; allowed: {}", .enumeration.name, items(.enumeration))]
    NotAnItem { function: Api, name: &'static str, value: i64, enumeration: &'static EnumType },
    /// FMI 3.0: `time`, read by fmi3GetFloat64 only and never set.
    #[error(
        "{function}: value reference {vr} is `time`, the independent variable: it is read with fmi3GetFloat64 and never set"
    )]
    Independent { function: Api, vr: u32 },
    /// FMI 3.0: `nValues` differs from the scalars the references name.
    #[error("{function}: nValues = {n_values}, but the {n_refs} value references name {n_refs} scalar variables")]
    ValueCount { function: Api, n_values: usize, n_refs: usize },

    #[error("{function}: startTime = {start_time_s} is not finite")]
    StartTime { function: Api, start_time_s: f64 },
    #[error("{function}: communicationStepSize = {h_s} must be finite and > 0")]
    StepSize { function: Api, h_s: f64 },
    /// `currentCommunicationPoint` is not where the last step ended.
    #[error("{function}: currentCommunicationPoint = {t_s} s, but the FMU is at t = {now_s} s")]
    TimeMismatch { function: Api, t_s: f64, now_s: f64 },

    /// The model refused to initialize or to compute its outputs.
    #[error("{function}: {}", chain(.error))]
    Model { function: Api, error: ModelError },
    /// The model failed a step; the instance is in the error state.
    #[error("{function} at t = {t_s} s: {}", chain(.error))]
    Step { function: Api, t_s: f64, error: ModelError },

    /// A pointer that is not one of this FMU's live FMU states.
    #[error("{function}: the FMU state was not made by this FMU, or was freed")]
    ForeignFmuState { function: Api },
    #[error("{function}: the buffer holds {size} bytes; the state needs {needed}")]
    BufferTooSmall { function: Api, size: usize, needed: usize },
    #[error("cannot serialize the FMU state: {0}")]
    Serialize(postcard::Error),
    /// A serialized state that is not one of this FMU's.
    #[error("{function}: {error}")]
    Frame { function: Api, error: FrameError },
    #[error("{function}: the state does not decode: {error}")]
    Decode { function: Api, error: postcard::Error },
    /// A decoded state whose instance was in a state this FMU never enters
    /// (only a crafted buffer has one).
    #[error("{function}: the saved instance was in state `{}`, which this FMU never enters", function.phase_name(*phase))]
    NeverEntered { function: Api, phase: Phase },

    #[error("{function}: {error}")]
    Instantiate { function: Api, error: InstantiateError },

    /// A panic caught at the C boundary; the instance is in the error state.
    #[error("{function}: internal error ({message}); the instance is now in the error state")]
    Panic { function: Api, message: String },
}

/// Why `fmi2Instantiate` returns NULL.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum InstantiateError {
    #[error("instanceName is NULL or empty")]
    NoInstanceName,
    #[error("{model_identifier} supports co-simulation only (fmuType = {fmu_type})")]
    NotCoSimulation { model_identifier: &'static str, fmu_type: fmi2Type },
    /// `given` is `None` for NULL (or text that is not UTF-8); `what` is
    /// the standard's name for it (`GUID`, `instantiationToken`).
    #[error(
        "{what} {} does not match this binary's {ours}; the modelDescription.xml and the library come from different builds",
        .given.as_deref().unwrap_or("(NULL)")
    )]
    GuidMismatch { what: &'static str, given: Option<String>, ours: String },
    /// FMI 3.0: the master asks for a capability the modelDescription
    /// does not declare.
    #[error("{what}")]
    Capability { what: &'static str },
    /// FMI 3.0: Model Exchange or Scheduled Execution asked of this FMU.
    #[error("{model_identifier} supports co-simulation only")]
    CoSimulationOnly { model_identifier: &'static str },
    /// FMI 3.0's `resourcePath`: an absolute path (to a directory).
    #[error("resourcePath `{path}` is not an absolute path")]
    ResourcePath { path: String },
    #[error("fmuResourceLocation `{uri}` is not a file: URI")]
    ResourceLocation { uri: String },
}

/// Why a variable cannot be set in the instance's state.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Unsettable {
    /// An output or a local.
    Computed,
    /// A fixed parameter after initialization.
    FixedParameter,
    /// An input in the instantiated state, where this FMU does not take one.
    InputTooEarly,
    InState(Phase),
}

impl Unsettable {
    /// Why, in the words of `function`'s standard.
    fn text(self, function: Api) -> String {
        match self {
            Unsettable::Computed => "it is an output, computed by the FMU".into(),
            Unsettable::FixedParameter => {
                format!("it is a fixed parameter; set it before {}", function.exit_initialization())
            }
            Unsettable::InputTooEarly => match function.standard {
                Standard::Fmi2 => "an input can be set from fmi2EnterInitializationMode on (FMI 2.0 §2.2.7)".into(),
                Standard::Fmi3 => "an input can be set from fmi3EnterInitializationMode on".into(),
            },
            Unsettable::InState(phase) => format!("it cannot be set in state `{}`", function.phase_name(phase)),
        }
    }
}

fn besides(also: &Option<String>) -> String {
    also.as_ref().map_or(String::new(), |a| format!("; besides, {a}"))
}

fn bound(b: &Option<f64>, none: &str) -> String {
    b.map_or(none.to_string(), |m| format!("{m:e}"))
}

fn items(t: &EnumType) -> String {
    let items: Vec<String> = t.items.iter().map(|(n, v, _)| format!("{v} ({n})")).collect();
    items.join(", ")
}

fn chain(e: &ModelError) -> String {
    error_chain(e.as_ref())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::fmi2::PhaseMask;

    static MODE: EnumType = EnumType { name: "Mode", description: "", items: &[("off", 0, ""), ("on", 1, "")] };

    /// A model's error with a cause under it.
    #[derive(Debug, thiserror::Error)]
    #[error("the plant refuses")]
    struct Refusal(#[source] std::fmt::Error);

    /// The messages the master's logger has always received, one per
    /// variant: tests and users match on them.
    #[test]
    fn each_error_reads_as_the_message_logged_for_it() {
        use Function::*;
        let not_allowed =
            NotAllowed { function: DoStep, phase: Phase::Instantiated, allowed: PhaseMask::of(&[Phase::StepComplete]) };
        let decode = || postcard::Error::DeserializeUnexpectedEnd;
        let cases: Vec<(CallError, String)> = vec![
            (not_allowed.into(), "fmi2DoStep is not allowed in state `instantiated`; allowed in: step complete".into()),
            (
                CallError::Unsupported { function: CancelStep.into(), why: "no async steps", also: None },
                "fmi2CancelStep is not supported: no async steps".into(),
            ),
            (
                CallError::Unsupported { function: DoStep.into(), why: "why", also: Some(not_allowed.to_string()) },
                "fmi2DoStep is not supported: why; besides, fmi2DoStep is not allowed in state `instantiated`; \
                 allowed in: step complete"
                    .into(),
            ),
            (CallError::NullArray { what: "vr", len: 2 }, "vr is NULL but its length is 2".into()),
            (
                CallError::NullArgument { function: GetFmuState.into(), what: "the FMU state" },
                "fmi2GetFMUstate: the FMU state is NULL".into(),
            ),
            (
                CallError::NotAStatus {
                    function: GetRealStatus.into(),
                    kind: 0,
                    only: "fmi2LastSuccessfulTime",
                    base: BaseType::Real,
                },
                "fmi2GetRealStatus: only fmi2LastSuccessfulTime is a Real status (kind = 0)".into(),
            ),
            (
                CallError::UnknownValueReference { function: GetReal.into(), vr: 99, count: 7 },
                "fmi2GetReal: unknown value reference 99 (this FMU has 7 variables)".into(),
            ),
            (
                CallError::NoStringVariables { function: SetString.into(), vr: 3 },
                "fmi2SetString: unknown value reference 3: this FMU has no String variables".into(),
            ),
            (
                CallError::WrongType { function: GetBoolean.into(), vr: 1, name: "x", is: "Real", want: "Boolean" },
                "fmi2GetBoolean: value reference 1 is `x`, a Real variable, not Boolean".into(),
            ),
            (
                CallError::NotGettable { function: GetReal.into(), name: "x", vr: 1, phase: Phase::InitializationMode },
                "fmi2GetReal: cannot read `x` (value reference 1) in state `initialization mode`: only outputs are \
                 computed there; read it after fmi2ExitInitializationMode"
                    .into(),
            ),
            (
                CallError::NotSettable { function: SetReal.into(), name: "y", vr: 2, why: Unsettable::Computed },
                "fmi2SetReal: cannot set `y` (value reference 2): it is an output, computed by the FMU".into(),
            ),
            (
                CallError::NotSettable { function: SetReal.into(), name: "k", vr: 4, why: Unsettable::FixedParameter },
                "fmi2SetReal: cannot set `k` (value reference 4): it is a fixed parameter; set it before \
                 fmi2ExitInitializationMode"
                    .into(),
            ),
            (
                CallError::NotSettable { function: SetReal.into(), name: "u", vr: 0, why: Unsettable::InputTooEarly },
                "fmi2SetReal: cannot set `u` (value reference 0): an input can be set from \
                 fmi2EnterInitializationMode on (FMI 2.0 §2.2.7)"
                    .into(),
            ),
            (
                CallError::NotSettable {
                    function: SetBoolean.into(),
                    name: "b",
                    vr: 5,
                    why: Unsettable::InState(Phase::Error),
                },
                "fmi2SetBoolean: cannot set `b` (value reference 5): it cannot be set in state `error`".into(),
            ),
            (
                CallError::NotFinite { function: SetReal.into(), name: "u", value: f64::NAN },
                "fmi2SetReal: `u` = NaN is not finite".into(),
            ),
            (
                CallError::RealOutOfRange {
                    function: SetReal.into(),
                    name: "m",
                    value: -1.5,
                    min: Some(0.0),
                    max: None,
                },
                "fmi2SetReal: `m` = -1.5 is out of range; allowed: [0e0, inf]".into(),
            ),
            (
                CallError::RealOutOfRange {
                    function: SetReal.into(),
                    name: "m",
                    value: 2000.0,
                    min: None,
                    max: Some(1000.0),
                },
                "fmi2SetReal: `m` = 2000 is out of range; allowed: [-inf, 1e3]".into(),
            ),
            (
                CallError::IntegerOutOfRange { function: SetInteger.into(), name: "n", value: -1 },
                "fmi2SetInteger: `n` = -1 is out of range".into(),
            ),
            (
                CallError::NotAnItem { function: SetInteger.into(), name: "mode", value: 7, enumeration: &MODE },
                "fmi2SetInteger: `mode` = 7 is not a Mode; allowed: 0 (off), 1 (on)".into(),
            ),
            (
                CallError::StartTime { function: SetupExperiment.into(), start_time_s: f64::INFINITY },
                "fmi2SetupExperiment: startTime = inf is not finite".into(),
            ),
            (
                CallError::StepSize { function: DoStep.into(), h_s: 0.0 },
                "fmi2DoStep: communicationStepSize = 0 must be finite and > 0".into(),
            ),
            (
                CallError::TimeMismatch { function: DoStep.into(), t_s: 0.5, now_s: 0.25 },
                "fmi2DoStep: currentCommunicationPoint = 0.5 s, but the FMU is at t = 0.25 s".into(),
            ),
            (
                CallError::Model { function: ExitInitializationMode.into(), error: Box::new(Refusal(std::fmt::Error)) },
                "fmi2ExitInitializationMode: the plant refuses: an error occurred when formatting an argument".into(),
            ),
            (
                CallError::Step { function: DoStep.into(), t_s: 1.5, error: Box::new(Refusal(std::fmt::Error)) },
                "fmi2DoStep at t = 1.5 s: the plant refuses: an error occurred when formatting an argument".into(),
            ),
            (
                CallError::ForeignFmuState { function: SetFmuState.into() },
                "fmi2SetFMUstate: the FMU state was not made by this FMU, or was freed".into(),
            ),
            (
                CallError::BufferTooSmall { function: SerializeFmuState.into(), size: 3, needed: 40 },
                "fmi2SerializeFMUstate: the buffer holds 3 bytes; the state needs 40".into(),
            ),
            (CallError::Serialize(decode()), format!("cannot serialize the FMU state: {}", decode())),
            (
                CallError::Frame { function: DeSerializeFmuState.into(), error: FrameError::Corrupted },
                "fmi2DeSerializeFMUstate: the serialized state is corrupted (CRC mismatch)".into(),
            ),
            (
                CallError::Decode { function: DeSerializeFmuState.into(), error: decode() },
                format!("fmi2DeSerializeFMUstate: the state does not decode: {}", decode()),
            ),
            (
                CallError::NeverEntered { function: DeSerializeFmuState.into(), phase: Phase::Fatal },
                "fmi2DeSerializeFMUstate: the saved instance was in state `fatal`, which this FMU never enters".into(),
            ),
            (
                CallError::Instantiate { function: Instantiate.into(), error: InstantiateError::NoInstanceName },
                "fmi2Instantiate: instanceName is NULL or empty".into(),
            ),
            (
                CallError::Instantiate {
                    function: Instantiate.into(),
                    error: InstantiateError::NotCoSimulation { model_identifier: "PassThrough", fmu_type: 0 },
                },
                "fmi2Instantiate: PassThrough supports co-simulation only (fmuType = 0)".into(),
            ),
            (
                CallError::Instantiate {
                    function: Instantiate.into(),
                    error: InstantiateError::GuidMismatch { what: "GUID", given: None, ours: "{g}".into() },
                },
                "fmi2Instantiate: GUID (NULL) does not match this binary's {g}; the modelDescription.xml and the \
                 library come from different builds"
                    .into(),
            ),
            (
                CallError::Instantiate {
                    function: Instantiate.into(),
                    error: InstantiateError::ResourceLocation { uri: "http://x".into() },
                },
                "fmi2Instantiate: fmuResourceLocation `http://x` is not a file: URI".into(),
            ),
            (
                CallError::Panic { function: DoStep.into(), message: "boom".into() },
                "fmi2DoStep: internal error (boom); the instance is now in the error state".into(),
            ),
        ];
        for (e, text) in cases {
            assert_eq!(e.to_string(), text, "{e:?}");
        }
    }
}
