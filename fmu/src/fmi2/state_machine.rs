//! The FMI 2.0 co-simulation state machine as data: in which states each
//! function may be called, and which variables a get or set may touch there.
//!
//! The source is the table that closes FMI 2.0.x §4.2.4 ("State Machine of
//! Calling Sequence from Master to Slave"), with its numbered footnotes, and
//! the settability rules of §2.2.7 that those footnotes repeat. As in the
//! Modelica Reference FMUs, a state is a bit and a function's legal states are
//! a mask: a rule lives in exactly one place, and every call is refused the
//! same way, by [`check`], with the same error ([`NotAllowed`]).

use std::fmt;

use serde::{Deserialize, Serialize};

use super::variables::{Causality, Initial, Variability};

/// A state of the FMI 2.0 co-simulation state machine (§4.2.4).
///
/// An instance of this FMU is only ever in one of [`Phase::ENTERED`]:
/// `fmi2DoStep` runs synchronously and fails with `fmi2Error`, never with
/// `fmi2Pending`, `fmi2Discard` or `fmi2Fatal`, so it never reaches step in
/// progress, step failed, step canceled or fatal; start-and-end is the time
/// before `fmi2Instantiate` and after `fmi2FreeInstance`, when there is no
/// instance to be in it. They are declared all the same so that the table is
/// the standard's whole and can be checked against it cell by cell.
///
/// The declaration order is part of the serialized FMU state (postcard
/// stores the variant's index): add new variants at the end, never reorder.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum Phase {
    Instantiated,
    InitializationMode,
    StepComplete,
    Terminated,
    Error,
    StartAndEnd,
    StepInProgress,
    StepFailed,
    StepCanceled,
    Fatal,
}

impl Phase {
    /// Every state, in the order of the columns of the standard's table.
    pub const ALL: [Phase; 10] = [
        Phase::StartAndEnd,
        Phase::Instantiated,
        Phase::InitializationMode,
        Phase::StepComplete,
        Phase::StepInProgress,
        Phase::StepFailed,
        Phase::StepCanceled,
        Phase::Terminated,
        Phase::Error,
        Phase::Fatal,
    ];

    /// The states an instance of this FMU can actually be in.
    pub const ENTERED: PhaseMask = PhaseMask::of(&[
        Phase::Instantiated,
        Phase::InitializationMode,
        Phase::StepComplete,
        Phase::Terminated,
        Phase::Error,
    ]);

    const fn bit(self) -> u16 {
        1 << self as u16
    }

    pub fn as_str(self) -> &'static str {
        match self {
            Phase::StartAndEnd => "start and end",
            Phase::Instantiated => "instantiated",
            Phase::InitializationMode => "initialization mode",
            Phase::StepComplete => "step complete",
            Phase::StepInProgress => "step in progress",
            Phase::StepFailed => "step failed",
            Phase::StepCanceled => "step canceled",
            Phase::Terminated => "terminated",
            Phase::Error => "error",
            Phase::Fatal => "fatal",
        }
    }
}

impl fmt::Display for Phase {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.as_str())
    }
}

/// Declares `$mask`, a set of `$state`s with one bit each, in `const fn`s so
/// that the state tables are constants; `$members` lists a set's states in
/// the order of `$state::ALL`, and `$empty` is how an empty set reads. Both
/// standards' tables use it (`crate::fmi3::state_machine`). The states'
/// enum must have a `const fn bit(self) -> u16` and an `as_str`.
macro_rules! state_mask {
    ($(#[$doc:meta])* $mask:ident of $state:ident, $members:ident, empty $empty:literal) => {
        $(#[$doc])*
        #[derive(Debug, Clone, Copy, PartialEq, Eq)]
        pub struct $mask(u16);

        impl $mask {
            pub const fn of(states: &[$state]) -> Self {
                let mut bits = 0;
                let mut i = 0;
                while i < states.len() {
                    bits |= states[i].bit();
                    i += 1;
                }
                Self(bits)
            }

            pub const fn contains(self, state: $state) -> bool {
                self.0 & state.bit() != 0
            }

            pub const fn contains_all(self, other: $mask) -> bool {
                self.0 & other.0 == other.0
            }

            pub const fn with(self, other: $mask) -> Self {
                Self(self.0 | other.0)
            }

            pub const fn without(self, other: $mask) -> Self {
                Self(self.0 & !other.0)
            }

            /// The states in the set, in the order of the standard's table.
            pub fn $members(self) -> impl Iterator<Item = $state> {
                $state::ALL.into_iter().filter(move |&s| self.contains(s))
            }
        }

        impl std::fmt::Display for $mask {
            fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
                let names: Vec<&str> = self.$members().map($state::as_str).collect();
                if names.is_empty() { f.write_str($empty) } else { f.write_str(&names.join(", ")) }
            }
        }
    };
}
pub(crate) use state_mask;

state_mask!(
    /// A set of [`Phase`]s, one bit each.
    PhaseMask of Phase, phases, empty "no state"
);

/// Declares `Function`, the functions of one standard's C API, its `ALL`
/// list of `$n` and each one's C symbol, from one row per function; both
/// standards' tables use it (`crate::fmi3::state_machine`).
macro_rules! functions {
    ($(#[$doc:meta])* $n:literal; $($variant:ident => $symbol:literal,)*) => {
        $(#[$doc])*
        #[derive(Debug, Clone, Copy, PartialEq, Eq)]
        pub enum Function {
            $($variant,)*
        }

        impl Function {
            pub const ALL: [Function; $n] = [$(Function::$variant,)*];

            /// The C symbol.
            pub const fn name(self) -> &'static str {
                match self {
                    $(Function::$variant => $symbol,)*
                }
            }
        }

        /// The C symbol.
        impl std::fmt::Display for Function {
            fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
                f.write_str(self.name())
            }
        }
    };
}
pub(crate) use functions;

functions! {
    /// The 34 functions of the FMI 2.0 co-simulation API, in the order of
    /// `fmi2_cs_functions.txt` (the standard's table lists them the same
    /// way).
    34;
    GetTypesPlatform => "fmi2GetTypesPlatform",
    GetVersion => "fmi2GetVersion",
    SetDebugLogging => "fmi2SetDebugLogging",
    Instantiate => "fmi2Instantiate",
    FreeInstance => "fmi2FreeInstance",
    SetupExperiment => "fmi2SetupExperiment",
    EnterInitializationMode => "fmi2EnterInitializationMode",
    ExitInitializationMode => "fmi2ExitInitializationMode",
    Terminate => "fmi2Terminate",
    Reset => "fmi2Reset",
    GetReal => "fmi2GetReal",
    GetInteger => "fmi2GetInteger",
    GetBoolean => "fmi2GetBoolean",
    GetString => "fmi2GetString",
    SetReal => "fmi2SetReal",
    SetInteger => "fmi2SetInteger",
    SetBoolean => "fmi2SetBoolean",
    SetString => "fmi2SetString",
    GetFmuState => "fmi2GetFMUstate",
    SetFmuState => "fmi2SetFMUstate",
    FreeFmuState => "fmi2FreeFMUstate",
    SerializedFmuStateSize => "fmi2SerializedFMUstateSize",
    SerializeFmuState => "fmi2SerializeFMUstate",
    DeSerializeFmuState => "fmi2DeSerializeFMUstate",
    GetDirectionalDerivative => "fmi2GetDirectionalDerivative",
    SetRealInputDerivatives => "fmi2SetRealInputDerivatives",
    GetRealOutputDerivatives => "fmi2GetRealOutputDerivatives",
    DoStep => "fmi2DoStep",
    CancelStep => "fmi2CancelStep",
    GetStatus => "fmi2GetStatus",
    GetRealStatus => "fmi2GetRealStatus",
    GetIntegerStatus => "fmi2GetIntegerStatus",
    GetBooleanStatus => "fmi2GetBooleanStatus",
    GetStringStatus => "fmi2GetStringStatus",
}

/// The states in which `function` may be called: its row of the FMI 2.0.x
/// §4.2.4 table. A numbered cell counts as allowed here; its condition on
/// the variables is [`settable`] or [`gettable`].
pub const fn allowed(function: Function) -> PhaseMask {
    use Function::*;
    use Phase::*;
    // Every state with an instance in it but two: while a step runs
    // asynchronously the master may only log, inquire and cancel, and after
    // fmi2Fatal it may call nothing at all (§2.1.3).
    const WITH_AN_INSTANCE: PhaseMask =
        PhaseMask::of(&[Instantiated, InitializationMode, StepComplete, StepFailed, StepCanceled, Terminated, Error]);
    // Values exist once initialization mode has computed them, and stay
    // readable to the end; in the error and canceled states for debugging
    // only (footnote 7), after a failed step for debugging unless the slave
    // asked to terminate (footnote 8).
    const VALUES_READABLE: PhaseMask =
        PhaseMask::of(&[InitializationMode, StepComplete, StepFailed, StepCanceled, Terminated, Error]);
    // Values go in before a step, never after the run has ended or failed.
    const VALUES_SETTABLE: PhaseMask = PhaseMask::of(&[Instantiated, InitializationMode, StepComplete]);
    // The statuses describe the last or the running fmi2DoStep (§4.2.3), so
    // they belong to the stepping states and the end of the run.
    const STEP_STATUS: PhaseMask = PhaseMask::of(&[StepComplete, StepInProgress, StepFailed, Terminated]);
    match function {
        // The platform and version are static: askable even with no instance.
        GetTypesPlatform | GetVersion => WITH_AN_INSTANCE.with(PhaseMask::of(&[StartAndEnd, StepInProgress])),
        SetDebugLogging => WITH_AN_INSTANCE.with(PhaseMask::of(&[StepInProgress])),
        Instantiate => PhaseMask::of(&[StartAndEnd]),
        // Including the error state: §2.1.3 names fmi2Reset (and restoring a
        // saved FMU state) as the way to go on after fmi2Error.
        FreeInstance | Reset => WITH_AN_INSTANCE,
        SetupExperiment | EnterInitializationMode => PhaseMask::of(&[Instantiated]),
        ExitInitializationMode => PhaseMask::of(&[InitializationMode]),
        // Not in the error state: §2.1.6 forbids fmi2Terminate once a call
        // has returned fmi2Error or fmi2Fatal. This FMU used to accept it
        // there; the standard's table and text both say otherwise.
        Terminate => PhaseMask::of(&[StepComplete, StepFailed]),
        // fmi2GetString and fmi2SetString (this FMU has no String variables)
        // used to answer in any state, and an empty fmi2Set* call in the
        // terminated or error state used to succeed; §4.2.4 allows neither.
        GetReal | GetInteger | GetBoolean | GetString => VALUES_READABLE,
        SetReal | SetInteger | SetBoolean | SetString => VALUES_SETTABLE,
        // Saving works even in error, for inspection (footnote 7); restoring
        // is one of §2.1.3's ways on after fmi2Error.
        GetFmuState | SetFmuState | FreeFmuState | SerializedFmuStateSize | SerializeFmuState | DeSerializeFmuState => {
            WITH_AN_INSTANCE
        }
        GetDirectionalDerivative => VALUES_READABLE,
        SetRealInputDerivatives => VALUES_SETTABLE,
        // Output derivatives exist only once a step has computed them.
        GetRealOutputDerivatives => PhaseMask::of(&[StepComplete, StepFailed, StepCanceled, Terminated, Error]),
        DoStep => PhaseMask::of(&[StepComplete]),
        CancelStep => PhaseMask::of(&[StepInProgress]),
        // fmi2GetRealStatus and fmi2GetBooleanStatus used to answer in any
        // state; §4.2.4 allows them in these only.
        GetStatus | GetRealStatus | GetIntegerStatus | GetBooleanStatus | GetStringStatus => STEP_STATUS,
    }
}

/// A call the table does not allow in the instance's state: the function,
/// the state and the states the function is allowed in.
#[derive(Debug, Clone, Copy, PartialEq, Eq, thiserror::Error)]
#[error("{function} is not allowed in state `{phase}`; allowed in: {allowed}")]
pub struct NotAllowed {
    pub function: Function,
    pub phase: Phase,
    pub allowed: PhaseMask,
}

/// Refuses `function` in `phase` unless the table allows it.
pub fn check(function: Function, phase: Phase) -> Result<(), NotAllowed> {
    let allowed = allowed(function);
    if allowed.contains(phase) { Ok(()) } else { Err(NotAllowed { function, phase, allowed }) }
}

/// The `initial` a variable has when it declares none (§2.2.7's table of
/// defaults): exact for a parameter, calculated for an output or a local. An
/// input has no `initial` at all and may not declare one.
const fn effective_initial(causality: Causality, initial: Option<Initial>) -> Option<Initial> {
    match (initial, causality) {
        (Some(i), _) => Some(i),
        (None, Causality::Parameter) => Some(Initial::Exact),
        (None, Causality::Input) => None,
        (None, Causality::Output | Causality::Local) => Some(Initial::Calculated),
    }
}

/// Whether an `fmi2Set*` call may set a variable of this kind in `phase`:
/// the numbered cells 1, 3 and 6 in the set rows of the §4.2.4 table, which
/// §2.2.7 states again. (Both exclude `variability="constant"`, which this
/// crate cannot declare.) Whether the variable has a setter at all is the
/// variable's own business.
pub const fn settable(causality: Causality, variability: Variability, initial: Option<Initial>, phase: Phase) -> bool {
    let input = matches!(causality, Causality::Input);
    let initial = effective_initial(causality, initial);
    match phase {
        // Footnote 1: start and guess values. Inputs have no `initial`, so the
        // letter of §2.2.7 keeps them for initialization mode; we accept them
        // here too, on purpose: fmpy's `simulate_fmu` applies a user's start
        // value for an input in this state, and an input set early changes
        // nothing the controller has computed (it is read in doStep only).
        Phase::Instantiated => input || matches!(initial, Some(Initial::Exact | Initial::Approx)),
        // Footnote 3: start values and inputs.
        Phase::InitializationMode => input || matches!(initial, Some(Initial::Exact)),
        // Footnote 6: between steps, inputs and tunable parameters; a fixed
        // parameter is fixed from fmi2ExitInitializationMode on.
        Phase::StepComplete => {
            input || (matches!(causality, Causality::Parameter) && matches!(variability, Variability::Tunable))
        }
        _ => false,
    }
}

/// Whether an `fmi2Get*` call may read a variable of `causality` in `phase`:
/// the get rows of the §4.2.4 table.
pub const fn gettable(causality: Causality, phase: Phase) -> bool {
    match phase {
        // Footnote 2 promises only the outputs and `<InitialUnknowns>` here;
        // we serve parameters and inputs as well, deliberately: their values
        // are defined (a fresh model's or the master's), and masters that
        // read back what they set (fmpy's validation, the Compliance
        // Checker) are not refused. Locals have none in this FMU.
        Phase::InitializationMode => !matches!(causality, Causality::Local),
        _ => allowed(Function::GetReal).contains(phase),
    }
}

// Whatever state an instance is in, the master can free it and reset it:
// the table must never trap an instance.
const _: () = assert!(allowed(Function::FreeInstance).contains_all(Phase::ENTERED));
const _: () = assert!(allowed(Function::Reset).contains_all(Phase::ENTERED));

#[cfg(test)]
mod tests {
    use super::*;

    /// The table closing FMI 2.0.x §4.2.4, copied cell by cell from the
    /// standard (v2.0.5), not derived from [`allowed`]. Columns: start and
    /// end, instantiated, initialization mode, step complete, step in
    /// progress, step failed, step canceled, terminated, error, fatal. `x`:
    /// allowed; a digit: allowed under that footnote; `.`: not allowed.
    const STANDARD: &str = "
        fmi2GetTypesPlatform          x x x x x x x x x .
        fmi2GetVersion                x x x x x x x x x .
        fmi2SetDebugLogging           . x x x x x x x x .
        fmi2Instantiate               x . . . . . . . . .
        fmi2FreeInstance              . x x x . x x x x .
        fmi2SetupExperiment           . x . . . . . . . .
        fmi2EnterInitializationMode   . x . . . . . . . .
        fmi2ExitInitializationMode    . . x . . . . . . .
        fmi2Terminate                 . . . x . x . . . .
        fmi2Reset                     . x x x . x x x x .
        fmi2GetReal                   . . 2 x . 8 7 x 7 .
        fmi2GetInteger                . . 2 x . 8 7 x 7 .
        fmi2GetBoolean                . . 2 x . 8 7 x 7 .
        fmi2GetString                 . . 2 x . 8 7 x 7 .
        fmi2SetReal                   . 1 3 6 . . . . . .
        fmi2SetInteger                . 1 3 6 . . . . . .
        fmi2SetBoolean                . 1 3 6 . . . . . .
        fmi2SetString                 . 1 3 6 . . . . . .
        fmi2GetFMUstate               . x x x . 8 7 x 7 .
        fmi2SetFMUstate               . x x x . x x x x .
        fmi2FreeFMUstate              . x x x . x x x x .
        fmi2SerializedFMUstateSize    . x x x . x x x x .
        fmi2SerializeFMUstate         . x x x . x x x x .
        fmi2DeSerializeFMUstate       . x x x . x x x x .
        fmi2GetDirectionalDerivative  . . x x . 8 7 x 7 .
        fmi2SetRealInputDerivatives   . x x x . . . . . .
        fmi2GetRealOutputDerivatives  . . . x . 8 x x 7 .
        fmi2DoStep                    . . . x . . . . . .
        fmi2CancelStep                . . . . x . . . . .
        fmi2GetStatus                 . . . x x x . x . .
        fmi2GetRealStatus             . . . x x x . x . .
        fmi2GetIntegerStatus          . . . x x x . x . .
        fmi2GetBooleanStatus          . . . x x x . x . .
        fmi2GetStringStatus           . . . x x x . x . .
    ";

    fn standard() -> Vec<(Function, Vec<char>)> {
        STANDARD
            .lines()
            .map(str::trim)
            .filter(|l| !l.is_empty())
            .map(|line| {
                let mut cells = line.split_whitespace();
                let name = cells.next().unwrap();
                let function = Function::ALL
                    .into_iter()
                    .find(|f| f.name() == name)
                    .unwrap_or_else(|| panic!("{name} is not a Function"));
                let cells: Vec<char> = cells.map(|c| c.chars().next().unwrap()).collect();
                assert_eq!(cells.len(), Phase::ALL.len(), "{name}: one cell per state");
                (function, cells)
            })
            .collect()
    }

    #[test]
    fn every_function_in_every_state_is_as_the_standard_says() {
        let rows = standard();
        let listed: Vec<Function> = rows.iter().map(|(f, _)| *f).collect();
        assert_eq!(listed, Function::ALL, "the transcription lists each function once, in order");
        for (function, cells) in rows {
            for (&phase, &cell) in Phase::ALL.iter().zip(&cells) {
                assert_eq!(
                    allowed(function).contains(phase),
                    cell != '.',
                    "{} in state `{}`: the standard's cell is `{cell}`",
                    function.name(),
                    phase.as_str()
                );
                assert_eq!(check(function, phase).is_ok(), cell != '.');
            }
        }
    }

    #[test]
    fn the_functions_are_the_exported_ones() {
        let names: Vec<&str> = Function::ALL.iter().map(|f| f.name()).collect();
        let exported: Vec<&str> = super::super::symbols::functions().collect();
        assert_eq!(names, exported);
    }

    #[test]
    fn phases_are_each_listed_once_and_entered_ones_are_reachable() {
        for (i, p) in Phase::ALL.iter().enumerate() {
            assert!(!Phase::ALL[..i].contains(p), "{p:?} twice");
        }
        let entered: Vec<Phase> = Phase::ENTERED.phases().collect();
        assert_eq!(
            entered,
            [Phase::Instantiated, Phase::InitializationMode, Phase::StepComplete, Phase::Terminated, Phase::Error]
        );
    }

    #[test]
    fn a_refusal_names_the_function_the_state_and_where_it_is_allowed() {
        let refused = check(Function::DoStep, Phase::Instantiated).unwrap_err();
        assert_eq!(refused.allowed, PhaseMask::of(&[Phase::StepComplete]));
        assert_eq!(refused.to_string(), "fmi2DoStep is not allowed in state `instantiated`; allowed in: step complete");
        assert_eq!(
            check(Function::Terminate, Phase::Error).unwrap_err().to_string(),
            "fmi2Terminate is not allowed in state `error`; allowed in: step complete, step failed"
        );
        assert_eq!(PhaseMask::of(&[]).to_string(), "no state");
    }

    use Causality::{Input, Local, Output, Parameter};
    use Variability::{Continuous, Discrete, Fixed, Tunable};

    /// Kinds of variable, each with the states footnotes 1, 3 and 6 let it be
    /// set in (instantiated, initialization mode, step complete).
    const SET: [(Causality, Variability, Option<Initial>, [bool; 3]); 8] = [
        // Inputs in instantiated: beyond footnote 1, on purpose (settable()).
        (Input, Continuous, None, [true, true, true]),
        (Input, Discrete, None, [true, true, true]),
        (Parameter, Fixed, None, [true, true, false]),
        (Parameter, Tunable, None, [true, true, true]),
        (Output, Discrete, None, [false, false, false]),
        (Output, Discrete, Some(Initial::Exact), [true, true, false]),
        (Local, Continuous, Some(Initial::Approx), [true, false, false]),
        (Local, Continuous, Some(Initial::Calculated), [false, false, false]),
    ];

    #[test]
    fn set_rules_follow_footnotes_1_3_and_6() {
        let footnoted = [Phase::Instantiated, Phase::InitializationMode, Phase::StepComplete];
        for (causality, variability, initial, expected) in SET {
            for phase in Phase::ALL {
                let want = footnoted.iter().position(|&p| p == phase).is_some_and(|i| expected[i]);
                assert_eq!(
                    settable(causality, variability, initial, phase),
                    want,
                    "{causality:?} {variability:?} {initial:?} in `{}`",
                    phase.as_str()
                );
                // A variable is settable only where the function is callable.
                assert!(!want || allowed(Function::SetReal).contains(phase));
            }
        }
    }

    #[test]
    fn get_rules_follow_footnote_2() {
        for causality in [Input, Parameter, Output, Local] {
            for phase in Phase::ALL {
                let want = match phase {
                    // Beyond footnote 2, on purpose (gettable()).
                    Phase::InitializationMode => causality != Local,
                    _ => allowed(Function::GetReal).contains(phase),
                };
                assert_eq!(gettable(causality, phase), want, "{causality:?} in `{}`", phase.as_str());
            }
        }
    }
}
