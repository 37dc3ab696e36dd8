//! The FMI 3.0 co-simulation state machine as data: in which states each of
//! the 75 functions may be called.
//!
//! FMI 3.0 has no one table like FMI 2.0's §4.2.4: each state's
//! description lists its "Allowed Function Calls" (FMI 3.0.2 §3.2 "common
//! states", §4.2 "Step Mode", "Intermediate Update Mode"), and the
//! co-simulation figure draws the transitions. The test below holds that
//! transcription, function by function and state by state, for a
//! co-simulation instance made with `eventModeUsed = false`; [`allowed`]
//! must agree with it in every cell.
//!
//! The instance itself is the FMI 2.0 plumbing's, whose [`Phase`] this
//! module reads in FMI 3.0's terms ([`State::of`]): FMI 3.0 has no error
//! state (an `fmi3Error` leaves the instance in Terminated, §2.2.3), so the
//! plumbing's `error` is Terminated here.

use std::fmt;

use crate::fmi2::Phase;
use crate::fmi2::error::{Api, CallError, Standard};
use crate::fmi2::state_machine::{functions, state_mask};

/// A state of the FMI 3.0 co-simulation state machine.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum State {
    /// Before `fmi3InstantiateCoSimulation`, after `fmi3FreeInstance` or
    /// `fmi3Fatal`: the figure's initial and final pseudo-states.
    NoInstance,
    Instantiated,
    ConfigurationMode,
    InitializationMode,
    EventMode,
    StepMode,
    IntermediateUpdateMode,
    ReconfigurationMode,
    Terminated,
}

impl State {
    /// Every state, in the order of the columns of the transcription.
    pub const ALL: [State; 9] = [
        State::NoInstance,
        State::Instantiated,
        State::ConfigurationMode,
        State::InitializationMode,
        State::EventMode,
        State::StepMode,
        State::IntermediateUpdateMode,
        State::ReconfigurationMode,
        State::Terminated,
    ];

    /// The states an instance of this FMU can be in: without structural
    /// parameters, event mode or intermediate update the others are never
    /// entered.
    pub const ENTERED: StateMask =
        StateMask::of(&[State::Instantiated, State::InitializationMode, State::StepMode, State::Terminated]);

    /// The plumbing's phase in FMI 3.0's terms. Step complete is step mode;
    /// the error state, and the 2.0 states this FMU never enters (a step in
    /// progress, failed or canceled), are Terminated, where FMI 3.0 puts an
    /// instance after `fmi3Error`.
    pub const fn of(phase: Phase) -> State {
        match phase {
            Phase::StartAndEnd | Phase::Fatal => State::NoInstance,
            Phase::Instantiated => State::Instantiated,
            Phase::InitializationMode => State::InitializationMode,
            Phase::StepComplete => State::StepMode,
            Phase::Terminated | Phase::Error | Phase::StepInProgress | Phase::StepFailed | Phase::StepCanceled => {
                State::Terminated
            }
        }
    }

    const fn bit(self) -> u16 {
        1 << self as u16
    }

    pub fn as_str(self) -> &'static str {
        match self {
            State::NoInstance => "no instance",
            State::Instantiated => "Instantiated",
            State::ConfigurationMode => "Configuration Mode",
            State::InitializationMode => "Initialization Mode",
            State::EventMode => "Event Mode",
            State::StepMode => "Step Mode",
            State::IntermediateUpdateMode => "Intermediate Update Mode",
            State::ReconfigurationMode => "Reconfiguration Mode",
            State::Terminated => "Terminated",
        }
    }
}

impl fmt::Display for State {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.as_str())
    }
}

state_mask!(
    /// A set of [`State`]s, one bit each.
    StateMask of State, states, empty "no state of a co-simulation instance"
);

functions! {
    /// The 75 functions of the FMI 3.0 API, in the order of
    /// `fmi3FunctionTypes.h` (`fmi3_functions.txt`). An FMU exports all of
    /// them, whatever it supports (FMI 3.0 §2.5).
    75;
    GetVersion => "fmi3GetVersion",
    SetDebugLogging => "fmi3SetDebugLogging",
    InstantiateModelExchange => "fmi3InstantiateModelExchange",
    InstantiateCoSimulation => "fmi3InstantiateCoSimulation",
    InstantiateScheduledExecution => "fmi3InstantiateScheduledExecution",
    FreeInstance => "fmi3FreeInstance",
    EnterInitializationMode => "fmi3EnterInitializationMode",
    ExitInitializationMode => "fmi3ExitInitializationMode",
    EnterEventMode => "fmi3EnterEventMode",
    Terminate => "fmi3Terminate",
    Reset => "fmi3Reset",
    GetFloat32 => "fmi3GetFloat32",
    GetFloat64 => "fmi3GetFloat64",
    GetInt8 => "fmi3GetInt8",
    GetUInt8 => "fmi3GetUInt8",
    GetInt16 => "fmi3GetInt16",
    GetUInt16 => "fmi3GetUInt16",
    GetInt32 => "fmi3GetInt32",
    GetUInt32 => "fmi3GetUInt32",
    GetInt64 => "fmi3GetInt64",
    GetUInt64 => "fmi3GetUInt64",
    GetBoolean => "fmi3GetBoolean",
    GetString => "fmi3GetString",
    GetBinary => "fmi3GetBinary",
    GetClock => "fmi3GetClock",
    SetFloat32 => "fmi3SetFloat32",
    SetFloat64 => "fmi3SetFloat64",
    SetInt8 => "fmi3SetInt8",
    SetUInt8 => "fmi3SetUInt8",
    SetInt16 => "fmi3SetInt16",
    SetUInt16 => "fmi3SetUInt16",
    SetInt32 => "fmi3SetInt32",
    SetUInt32 => "fmi3SetUInt32",
    SetInt64 => "fmi3SetInt64",
    SetUInt64 => "fmi3SetUInt64",
    SetBoolean => "fmi3SetBoolean",
    SetString => "fmi3SetString",
    SetBinary => "fmi3SetBinary",
    SetClock => "fmi3SetClock",
    GetNumberOfVariableDependencies => "fmi3GetNumberOfVariableDependencies",
    GetVariableDependencies => "fmi3GetVariableDependencies",
    GetFMUState => "fmi3GetFMUState",
    SetFMUState => "fmi3SetFMUState",
    FreeFMUState => "fmi3FreeFMUState",
    SerializedFMUStateSize => "fmi3SerializedFMUStateSize",
    SerializeFMUState => "fmi3SerializeFMUState",
    DeserializeFMUState => "fmi3DeserializeFMUState",
    GetDirectionalDerivative => "fmi3GetDirectionalDerivative",
    GetAdjointDerivative => "fmi3GetAdjointDerivative",
    EnterConfigurationMode => "fmi3EnterConfigurationMode",
    ExitConfigurationMode => "fmi3ExitConfigurationMode",
    GetIntervalDecimal => "fmi3GetIntervalDecimal",
    GetIntervalFraction => "fmi3GetIntervalFraction",
    GetShiftDecimal => "fmi3GetShiftDecimal",
    GetShiftFraction => "fmi3GetShiftFraction",
    SetIntervalDecimal => "fmi3SetIntervalDecimal",
    SetIntervalFraction => "fmi3SetIntervalFraction",
    SetShiftDecimal => "fmi3SetShiftDecimal",
    SetShiftFraction => "fmi3SetShiftFraction",
    EvaluateDiscreteStates => "fmi3EvaluateDiscreteStates",
    UpdateDiscreteStates => "fmi3UpdateDiscreteStates",
    EnterContinuousTimeMode => "fmi3EnterContinuousTimeMode",
    CompletedIntegratorStep => "fmi3CompletedIntegratorStep",
    SetTime => "fmi3SetTime",
    SetContinuousStates => "fmi3SetContinuousStates",
    GetContinuousStateDerivatives => "fmi3GetContinuousStateDerivatives",
    GetEventIndicators => "fmi3GetEventIndicators",
    GetContinuousStates => "fmi3GetContinuousStates",
    GetNominalsOfContinuousStates => "fmi3GetNominalsOfContinuousStates",
    GetNumberOfEventIndicators => "fmi3GetNumberOfEventIndicators",
    GetNumberOfContinuousStates => "fmi3GetNumberOfContinuousStates",
    EnterStepMode => "fmi3EnterStepMode",
    GetOutputDerivatives => "fmi3GetOutputDerivatives",
    DoStep => "fmi3DoStep",
    ActivateModelPartition => "fmi3ActivateModelPartition",
}

/// The states in which `function` may be called on a co-simulation
/// instance. A cell the standard allows under a condition (a capability
/// flag, a kind of variable) counts as allowed here; the condition is
/// checked where the call is served, or the call is refused as
/// unsupported (`exports::unsupported`) because this FMU declares no such
/// capability.
pub const fn allowed(function: Function) -> StateMask {
    use Function::*;
    use State::*;
    // §3.2 "Super State: FMU State Settable": its own functions (logging,
    // reset, free, the FMU states) are allowed in each state inside it;
    // configuration, reconfiguration and intermediate update are drawn
    // outside.
    const SETTABLE: StateMask = StateMask::of(&[Instantiated, InitializationMode, EventMode, StepMode, Terminated]);
    // §3.2 "Super State: Initialized", co-simulation's two modes in it.
    const INITIALIZED: StateMask = StateMask::of(&[EventMode, StepMode]);
    // Values are read everywhere inside FMU State Settable and during an
    // intermediate update (of its variables only).
    const GETTABLE: StateMask =
        StateMask::of(&[Instantiated, InitializationMode, EventMode, StepMode, IntermediateUpdateMode, Terminated]);
    // Set rows: everywhere a value goes in, never once the run has ended.
    const SETTABLE_VALUES: StateMask = StateMask::of(&[
        Instantiated,
        ConfigurationMode,
        InitializationMode,
        EventMode,
        StepMode,
        IntermediateUpdateMode,
        ReconfigurationMode,
    ]);
    const DERIVATIVES: StateMask = StateMask::of(&[InitializationMode, EventMode, StepMode, Terminated]);
    const NOWHERE: StateMask = StateMask::of(&[]);
    match function {
        GetVersion => StateMask::of(&State::ALL),
        SetDebugLogging | FreeInstance | Reset => SETTABLE,
        // Made only when there is no instance yet. The other two
        // interfaces are not this instance's at all.
        InstantiateCoSimulation => StateMask::of(&[NoInstance]),
        InstantiateModelExchange | InstantiateScheduledExecution => NOWHERE,
        EnterInitializationMode => StateMask::of(&[Instantiated]),
        ExitInitializationMode => StateMask::of(&[InitializationMode]),
        // §4.2 "Step Mode": only when eventModeUsed (never here).
        EnterEventMode => StateMask::of(&[StepMode]),
        Terminate => INITIALIZED,
        GetFloat32 | GetFloat64 | GetInt8 | GetUInt8 | GetInt16 | GetUInt16 | GetInt32 | GetUInt32 | GetInt64
        | GetUInt64 | GetBoolean | GetString | GetBinary => GETTABLE,
        // Discrete variables are never set during an intermediate update
        // (only continuous Float inputs are).
        SetFloat32 | SetFloat64 => SETTABLE_VALUES,
        SetInt8 | SetUInt8 | SetInt16 | SetUInt16 | SetInt32 | SetUInt32 | SetInt64 | SetUInt64 | SetBoolean
        | SetString | SetBinary => SETTABLE_VALUES.without(StateMask::of(&[IntermediateUpdateMode])),
        // Clocks tick only in event mode.
        GetClock | SetClock | GetIntervalDecimal => {
            StateMask::of(&[InitializationMode, EventMode]).only_if_event(function)
        }
        GetIntervalFraction => StateMask::of(&[InitializationMode, EventMode]),
        GetShiftDecimal | GetShiftFraction | SetIntervalDecimal | SetIntervalFraction | SetShiftDecimal
        | SetShiftFraction => StateMask::of(&[InitializationMode]),
        // FMI 3.0.2 lists these two in no state; the standard's main
        // branch (#2174) puts them wherever values are readable.
        GetNumberOfVariableDependencies | GetVariableDependencies => GETTABLE,
        GetFMUState | SetFMUState | FreeFMUState | SerializedFMUStateSize | SerializeFMUState | DeserializeFMUState => {
            SETTABLE
        }
        GetDirectionalDerivative | GetAdjointDerivative => DERIVATIVES,
        // To configuration mode from Instantiated, to reconfiguration mode
        // from the initialized modes; back again.
        EnterConfigurationMode => StateMask::of(&[Instantiated, EventMode, StepMode]),
        ExitConfigurationMode => StateMask::of(&[ConfigurationMode, ReconfigurationMode]),
        EvaluateDiscreteStates | UpdateDiscreteStates => StateMask::of(&[EventMode]),
        // Model Exchange's own, "not allowed in Co-Simulation".
        EnterContinuousTimeMode
        | CompletedIntegratorStep
        | SetTime
        | SetContinuousStates
        | GetContinuousStateDerivatives
        | GetEventIndicators
        | GetContinuousStates
        | GetNominalsOfContinuousStates
        | GetNumberOfEventIndicators
        | GetNumberOfContinuousStates => NOWHERE,
        EnterStepMode => StateMask::of(&[EventMode]),
        GetOutputDerivatives => StateMask::of(&[StepMode, IntermediateUpdateMode, Terminated]),
        DoStep => StateMask::of(&[StepMode]),
        // Scheduled Execution's own.
        ActivateModelPartition => NOWHERE,
    }
}

impl StateMask {
    /// `fmi3GetClock`, `fmi3SetClock` and `fmi3GetIntervalDecimal`: clocks
    /// are read and set in event mode; the interval also in initialization
    /// mode.
    const fn only_if_event(self, function: Function) -> Self {
        match function {
            Function::GetIntervalDecimal => self,
            _ => StateMask::of(&[State::EventMode]),
        }
    }
}

/// A call the state machine does not allow in the instance's state.
#[derive(Debug, Clone, Copy, PartialEq, Eq, thiserror::Error)]
#[error("{function} is not allowed in state `{state}`; allowed in: {allowed}")]
pub struct NotAllowed {
    pub function: Function,
    pub state: State,
    pub allowed: StateMask,
}

impl From<NotAllowed> for CallError {
    fn from(e: NotAllowed) -> Self {
        CallError::StateTable(e.to_string())
    }
}

impl From<Function> for Api {
    fn from(f: Function) -> Self {
        Api { name: f.name(), standard: Standard::Fmi3, phase_name: |p| State::of(p).as_str() }
    }
}

/// Refuses `function` unless the table allows it in the state the
/// plumbing's `phase` is in FMI 3.0's terms.
pub fn check(function: Function, phase: Phase) -> Result<(), NotAllowed> {
    let state = State::of(phase);
    let allowed = allowed(function);
    if allowed.contains(state) { Ok(()) } else { Err(NotAllowed { function, state, allowed }) }
}

// Whatever state an instance is in, the master can free and reset it.
const _: () = assert!(allowed(Function::FreeInstance).contains_all(State::ENTERED));
const _: () = assert!(allowed(Function::Reset).contains_all(State::ENTERED));

#[cfg(test)]
mod tests {
    use super::*;

    /// FMI 3.0.2's "Allowed Function Calls" of each state (§3.2, §4.2) and
    /// the co-simulation figure, for an instance made with `eventModeUsed =
    /// false`, transcribed function by function, not derived from
    /// [`allowed`]. Columns: no instance, Instantiated, Configuration Mode,
    /// Initialization Mode, Event Mode, Step Mode, Intermediate Update Mode,
    /// Reconfiguration Mode, Terminated. `x`: allowed; a letter: allowed
    /// under a condition; `.`: not allowed; `-`: not a co-simulation
    /// function.
    ///
    /// a  Get in Instantiated: the start values (the state's equations;
    ///    main's #2174 lists it)
    /// c  intermediate update: variables with intermediateUpdate only
    /// d  Set in Instantiated: initial exact or approx
    /// e  Set in configuration mode: structural parameters
    /// f  Set in initialization mode: initial exact
    /// g  Set in event mode: inputs, tunable parameters
    /// h  Set in step mode: inputs, tunable parameters
    /// i  Set in intermediate update: continuous inputs asked for
    /// j  Set in reconfiguration: tunable structural parameters
    /// K  only with the capability flag (canGetAndSetFMUState, …)
    /// l  listed in no state by 3.0.2; main's #2174 lists these
    /// m  only if eventModeUsed
    /// n  only from event mode
    /// o  only with structural parameters
    /// q  clocks
    const STANDARD: &str = "
        fmi3GetVersion                      x x x x x x x x x
        fmi3SetDebugLogging                 . x . x x x . . x
        fmi3InstantiateModelExchange        - - - - - - - - -
        fmi3InstantiateCoSimulation         x . . . . . . . .
        fmi3InstantiateScheduledExecution   - - - - - - - - -
        fmi3FreeInstance                    . x . x x x . . x
        fmi3EnterInitializationMode         . x . . . . . . .
        fmi3ExitInitializationMode          . . . x . . . . .
        fmi3EnterEventMode                  . . . . . m . . .
        fmi3Terminate                       . . . . x x . . .
        fmi3Reset                           . x . x x x . . x
        fmi3GetFloat32                      . a . x x x c . x
        fmi3GetFloat64                      . a . x x x c . x
        fmi3GetInt8                         . a . x x x c . x
        fmi3GetUInt8                        . a . x x x c . x
        fmi3GetInt16                        . a . x x x c . x
        fmi3GetUInt16                       . a . x x x c . x
        fmi3GetInt32                        . a . x x x c . x
        fmi3GetUInt32                       . a . x x x c . x
        fmi3GetInt64                        . a . x x x c . x
        fmi3GetUInt64                       . a . x x x c . x
        fmi3GetBoolean                      . a . x x x c . x
        fmi3GetString                       . a . x x x c . x
        fmi3GetBinary                       . a . x x x c . x
        fmi3GetClock                        . . . . q . . . .
        fmi3SetFloat32                      . d e f g h i j .
        fmi3SetFloat64                      . d e f g h i j .
        fmi3SetInt8                         . d e f g h . j .
        fmi3SetUInt8                        . d e f g h . j .
        fmi3SetInt16                        . d e f g h . j .
        fmi3SetUInt16                       . d e f g h . j .
        fmi3SetInt32                        . d e f g h . j .
        fmi3SetUInt32                       . d e f g h . j .
        fmi3SetInt64                        . d e f g h . j .
        fmi3SetUInt64                       . d e f g h . j .
        fmi3SetBoolean                      . d e f g h . j .
        fmi3SetString                       . d e f g h . j .
        fmi3SetBinary                       . d e f g h . j .
        fmi3SetClock                        . . . . q . . . .
        fmi3GetNumberOfVariableDependencies . l . l l l l . l
        fmi3GetVariableDependencies         . l . l l l l . l
        fmi3GetFMUState                     . K . K K K . . K
        fmi3SetFMUState                     . K . K K K . . K
        fmi3FreeFMUState                    . K . K K K . . K
        fmi3SerializedFMUStateSize          . K . K K K . . K
        fmi3SerializeFMUState               . K . K K K . . K
        fmi3DeserializeFMUState             . K . K K K . . K
        fmi3GetDirectionalDerivative        . . . K K K . . K
        fmi3GetAdjointDerivative            . . . K K K . . K
        fmi3EnterConfigurationMode          . o . . o o . . .
        fmi3ExitConfigurationMode           . . x . . . . x .
        fmi3GetIntervalDecimal              . . . q q . . . .
        fmi3GetIntervalFraction             . . . q q . . . .
        fmi3GetShiftDecimal                 . . . q . . . . .
        fmi3GetShiftFraction                . . . q . . . . .
        fmi3SetIntervalDecimal              . . . q . . . . .
        fmi3SetIntervalFraction             . . . q . . . . .
        fmi3SetShiftDecimal                 . . . q . . . . .
        fmi3SetShiftFraction                . . . q . . . . .
        fmi3EvaluateDiscreteStates          . . . . K . . . .
        fmi3UpdateDiscreteStates            . . . . x . . . .
        fmi3EnterContinuousTimeMode         - - - - - - - - -
        fmi3CompletedIntegratorStep         - - - - - - - - -
        fmi3SetTime                         - - - - - - - - -
        fmi3SetContinuousStates             - - - - - - - - -
        fmi3GetContinuousStateDerivatives   - - - - - - - - -
        fmi3GetEventIndicators              - - - - - - - - -
        fmi3GetContinuousStates             - - - - - - - - -
        fmi3GetNominalsOfContinuousStates   - - - - - - - - -
        fmi3GetNumberOfEventIndicators      - - - - - - - - -
        fmi3GetNumberOfContinuousStates     - - - - - - - - -
        fmi3EnterStepMode                   . . . . n . . . .
        fmi3GetOutputDerivatives            . . . . . K c . K
        fmi3DoStep                          . . . . . x . . .
        fmi3ActivateModelPartition          - - - - - - - - -
    ";

    #[test]
    fn every_function_in_every_state_is_as_the_standard_says() {
        let rows: Vec<(&str, Vec<char>)> = STANDARD
            .lines()
            .map(str::trim)
            .filter(|l| !l.is_empty())
            .map(|line| {
                let mut cells = line.split_whitespace();
                let name = cells.next().unwrap();
                (name, cells.map(|c| c.chars().next().unwrap()).collect())
            })
            .collect();
        let listed: Vec<&str> = rows.iter().map(|(n, _)| *n).collect();
        let ours: Vec<&str> = Function::ALL.iter().map(|f| f.name()).collect();
        assert_eq!(listed, ours, "the transcription lists each function once, in order");
        for ((name, cells), function) in rows.iter().zip(Function::ALL) {
            assert_eq!(cells.len(), State::ALL.len(), "{name}: one cell per state");
            for (&state, &cell) in State::ALL.iter().zip(cells) {
                let standard = !matches!(cell, '.' | '-');
                assert_eq!(
                    allowed(function).contains(state),
                    standard,
                    "{name} in `{state}`: the standard's cell is `{cell}`"
                );
            }
        }
    }

    #[test]
    fn the_functions_are_the_headers_and_the_exported_ones() {
        let listed: Vec<&str> = super::super::symbols::functions().collect();
        let ours: Vec<&str> = Function::ALL.iter().map(|f| f.name()).collect();
        assert_eq!(listed, ours);
    }

    #[test]
    fn the_plumbings_phases_read_as_fmi3_states() {
        assert_eq!(State::of(Phase::StepComplete), State::StepMode);
        // fmi3Error leaves an instance in Terminated (§2.2.3): reset, free
        // and the FMU states are open, terminating again is not.
        assert_eq!(State::of(Phase::Error), State::Terminated);
        assert!(check(Function::Reset, Phase::Error).is_ok());
        assert!(check(Function::SetFMUState, Phase::Error).is_ok());
        assert!(check(Function::GetFloat64, Phase::Error).is_ok());
        let e = check(Function::Terminate, Phase::Error).unwrap_err();
        assert_eq!(
            e.to_string(),
            "fmi3Terminate is not allowed in state `Terminated`; allowed in: Event Mode, Step Mode"
        );
        let e = check(Function::DoStep, Phase::Instantiated).unwrap_err();
        assert_eq!(e.to_string(), "fmi3DoStep is not allowed in state `Instantiated`; allowed in: Step Mode");
        let e = check(Function::SetTime, Phase::StepComplete).unwrap_err();
        assert_eq!(
            e.to_string(),
            "fmi3SetTime is not allowed in state `Step Mode`; allowed in: no state of a co-simulation instance"
        );
    }
}
