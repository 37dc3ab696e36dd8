//! Our FMUs under abuse (issue #23, part 3): random sequences of FMI calls
//! with random arguments (NULL and foreign instances, calls out of state,
//! NaN inputs, NULL arrays, zero, negative and huge steps, times that are
//! not the FMU's, repeated terminate and reset, saved states restored and
//! freed) go through the C API of either standard as a master's would, and
//! each call is checked against a model of the standard's co-simulation
//! state machine written here (FMI 2.0.x §4.2.4; FMI 3.0.2 §3.2 and §4.2),
//! not from the FMU's own table: the status the standard requires, a logged
//! reason for every refusal with an instance, no panic caught at the C
//! boundary, and the state that follows.
//!
//! FMI 3.0 differs where the model says so: no fmi3SetupExperiment (the
//! start time goes to fmi3EnterInitializationMode), values readable in
//! Instantiated, and any fmi3Error leaves the instance in Terminated (§3.2),
//! which the model's error state stands for.
//!
//! Where the standard leaves the FMU a choice the model takes the one
//! `docs/src/controller-interface.md` documents: a call refused for its
//! arguments changes nothing (the instance stays in its state), and a step
//! the model itself refuses (one spanning more samples than a call may
//! take) puts the instance in the error state, from which fmi2Reset and a
//! restored state lead out.

use std::ffi::c_void;
use std::ptr::{null, null_mut};

use closed_loop_tests::c_api::*;
use closed_loop_tests::{built_fmu, built_fmu3};
use proptest::prelude::*;
use proptest::test_runner::{Config, RngAlgorithm, TestRng, TestRunner};

const OK: fmi2Status = fmi2Status_fmi2OK;
const ERROR: fmi2Status = fmi2Status_fmi2Error;

/// The states of §4.2.4 an instance of ours can be in (it steps
/// synchronously: no step in progress, failed or canceled). In FMI 3.0,
/// step complete is step mode, and the error state is Terminated reached
/// through an fmi3Error (it allows what Terminated does).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum State {
    Instantiated,
    InitializationMode,
    StepComplete,
    Terminated,
    Error,
}

/// One call of a master, on instance slot `slot` (of three).
#[derive(Debug, Clone)]
enum Op {
    Instantiate {
        slot: usize,
    },
    Setup {
        slot: usize,
    },
    EnterInit {
        slot: usize,
    },
    ExitInit {
        slot: usize,
    },
    /// fmi2SetReal on the inputs, of these values.
    SetInputs {
        slot: usize,
        values: Vec<f64>,
    },
    /// fmi2SetReal with a reference the FMU does not have.
    SetUnknown {
        slot: usize,
    },
    /// fmi2SetReal of n > 0 values from a NULL array.
    SetNullArray {
        slot: usize,
    },
    GetOutputs {
        slot: usize,
    },
    /// fmi2GetReal into a NULL array.
    GetNullArray {
        slot: usize,
    },
    /// fmi2DoStep from `t_offset_s` past the FMU's time, of `h_s`.
    DoStep {
        slot: usize,
        t_offset_s: f64,
        h_s: f64,
    },
    Terminate {
        slot: usize,
    },
    Reset {
        slot: usize,
    },
    SaveState {
        slot: usize,
    },
    RestoreState {
        slot: usize,
    },
    FreeState {
        slot: usize,
    },
    Free {
        slot: usize,
    },
    /// A call on NULL (`which` 0), memory that is no instance of ours (1),
    /// an instance already freed (2) or a saved FMU state (3), freeing it
    /// included: refused, never read.
    NotAnInstance {
        which: u8,
    },
}

/// What the master knows of one live instance.
struct Slot {
    c: *mut c_void,
    cb: Callbacks,
    state: State,
    time_s: f64,
    /// A state saved by fmi2GetFMUstate, with the state and time it holds.
    saved: Option<(*mut c_void, State, f64)>,
}

/// Mostly the first instance, so that sequences get deep into its states.
fn slot() -> impl Strategy<Value = usize> {
    prop_oneof![6 => Just(0usize), 2 => Just(1usize), 1 => Just(2usize)]
}

/// What a master does first, most of the time: bring instance 0 into step
/// complete (instantiate, set up, initialize), so that the random calls that
/// follow start where most of the state machine is.
fn bring_up() -> Vec<Op> {
    vec![Op::Instantiate { slot: 0 }, Op::Setup { slot: 0 }, Op::EnterInit { slot: 0 }, Op::ExitInit { slot: 0 }]
}

/// An input: mostly ordinary, sometimes NaN or infinite, and (for a
/// controller, whose arithmetic takes it) sometimes huge but finite. A
/// plant given −10^300 N would be refused by its physics, which the model
/// of the state machine cannot foresee.
fn value(huge: bool) -> impl Strategy<Value = f64> {
    prop_oneof![
        8 => -1.0..1.0f64,
        1 => Just(f64::NAN),
        1 => Just(f64::INFINITY),
        1 => Just(if huge { -1e300 } else { 0.5 }),
    ]
}

fn op(inputs: usize, huge: bool) -> impl Strategy<Value = Op> {
    // Mostly good steps, so that sequences go on stepping between the bad.
    let step = prop_oneof![
        16 => Just(0.01),
        1 => Just(0.0),
        1 => Just(-0.01),
        1 => Just(f64::NAN),
        1 => Just(1e300),
    ];
    let offset = prop_oneof![12 => Just(0.0), 1 => Just(0.5), 1 => Just(-1.0), 1 => Just(f64::NAN)];
    prop_oneof![
        3 => slot().prop_map(|slot| Op::Instantiate { slot }),
        2 => slot().prop_map(|slot| Op::Setup { slot }),
        3 => slot().prop_map(|slot| Op::EnterInit { slot }),
        3 => slot().prop_map(|slot| Op::ExitInit { slot }),
        3 => (slot(), proptest::collection::vec(value(huge), inputs)).prop_map(|(slot, values)| Op::SetInputs { slot, values }),
        1 => slot().prop_map(|slot| Op::SetUnknown { slot }),
        1 => slot().prop_map(|slot| Op::SetNullArray { slot }),
        2 => slot().prop_map(|slot| Op::GetOutputs { slot }),
        1 => slot().prop_map(|slot| Op::GetNullArray { slot }),
        12 => (slot(), offset, step).prop_map(|(slot, t_offset_s, h_s)| Op::DoStep { slot, t_offset_s, h_s }),
        2 => slot().prop_map(|slot| Op::Terminate { slot }),
        2 => slot().prop_map(|slot| Op::Reset { slot }),
        1 => slot().prop_map(|slot| Op::SaveState { slot }),
        1 => slot().prop_map(|slot| Op::RestoreState { slot }),
        1 => slot().prop_map(|slot| Op::FreeState { slot }),
        1 => slot().prop_map(|slot| Op::Free { slot }),
        2 => (0u8..4).prop_map(|which| Op::NotAnInstance { which }),
    ]
}

/// Whether the standard allows the call in `s` (the table's row for it,
/// reduced to the states above).
fn allowed(op: &Op, s: State, standard: Standard) -> bool {
    use State::*;
    match op {
        // FMI 3.0: Instantiated serves the start values.
        Op::GetOutputs { .. } | Op::GetNullArray { .. } if standard == Standard::Fmi3 => {
            matches!(s, Instantiated | InitializationMode | StepComplete | Terminated | Error)
        }
        Op::Setup { .. } | Op::EnterInit { .. } => s == Instantiated,
        Op::ExitInit { .. } => s == InitializationMode,
        Op::SetInputs { .. } | Op::SetUnknown { .. } | Op::SetNullArray { .. } => {
            matches!(s, Instantiated | InitializationMode | StepComplete)
        }
        Op::GetOutputs { .. } | Op::GetNullArray { .. } => {
            matches!(s, InitializationMode | StepComplete | Terminated | Error)
        }
        Op::DoStep { .. } => s == StepComplete,
        // §2.1.6: not once a call has returned fmi2Error.
        Op::Terminate { .. } => s == StepComplete,
        Op::Reset { .. } | Op::SaveState { .. } | Op::RestoreState { .. } | Op::FreeState { .. } | Op::Free { .. } => {
            true
        }
        Op::Instantiate { .. } | Op::NotAnInstance { .. } => true,
    }
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Standard {
    Fmi2,
    Fmi3,
}

/// An FMU's library, driven through one standard's C API.
enum Lib {
    Fmi2(Box<Library>),
    Fmi3(Box<fmi3::Library>),
}

/// The FMU under test: its library and the value references it is driven by.
struct Subject {
    lib: Lib,
    inputs: Vec<fmi2ValueReference>,
    outputs: Vec<fmi2ValueReference>,
    /// Whether huge finite inputs are fair (see [`value`]).
    huge_inputs: bool,
    /// Whether the model bounds the work of one step (the controller's
    /// samples, a Rapier world's steps) and so refuses h = 10^300; the
    /// pass-through has no work to bound and takes it.
    bounds_steps: bool,
}

/// What the sequences reached, so that a generator gone blind (never past
/// initialization, never into the error state) fails the test too.
#[derive(Debug, Default)]
struct Reached {
    steps: std::cell::Cell<u32>,
    model_refusals: std::cell::Cell<u32>,
    restored: std::cell::Cell<u32>,
    /// Calls on freed instances and on saved states.
    stale: std::cell::Cell<u32>,
}

impl Subject {
    fn standard(&self) -> Standard {
        match self.lib {
            Lib::Fmi2(_) => Standard::Fmi2,
            Lib::Fmi3(_) => Standard::Fmi3,
        }
    }

    /// A new instance logging under `cb`'s environment.
    fn instantiate(&self, name: &str, cb: &Callbacks) -> *mut c_void {
        match &self.lib {
            Lib::Fmi2(lib) => instantiate(lib, name, &lib.guid, cb, &lib.resource_uri(false)),
            Lib::Fmi3(lib) => lib.instantiate(name, cb.env),
        }
    }

    /// The calls a master makes on what is not one of our instances, and
    /// the free it then tries (which must do nothing).
    ///
    /// # Safety
    /// None: the FMU must refuse `c` without reading it.
    unsafe fn not_an_instance(&self, c: *mut c_void) -> Vec<u32> {
        let v = [0.0];
        let vr = [self.inputs[0]];
        let (mut e, mut t, mut r, mut l) = (false, false, false, 0.0);
        // SAFETY: the FMU must refuse these without touching `c` as an
        // instance.
        unsafe {
            match &self.lib {
                Lib::Fmi2(lib) => {
                    let b = &lib.binding;
                    let refused = vec![
                        b.fmi2DoStep(c, 0.0, 0.01, 1),
                        b.fmi2SetReal(c, vr.as_ptr(), 1, v.as_ptr()),
                        b.fmi2Terminate(c),
                        b.fmi2Reset(c),
                    ];
                    b.fmi2FreeInstance(c);
                    refused
                }
                Lib::Fmi3(lib) => {
                    let b = &lib.binding;
                    let refused = vec![
                        b.fmi3DoStep(c, 0.0, 0.01, true, &mut e, &mut t, &mut r, &mut l),
                        b.fmi3SetFloat64(c, vr.as_ptr(), 1, v.as_ptr(), 1),
                        b.fmi3Terminate(c),
                        b.fmi3Reset(c),
                    ];
                    b.fmi3FreeInstance(c);
                    refused
                }
            }
        }
    }

    /// Makes `op`'s call on the live instance `s` and returns its status;
    /// `None` for a call the standard does not have.
    ///
    /// # Safety
    /// `s.c` is a live instance of this library.
    unsafe fn call(&self, op: &Op, s: &mut Slot, at: &str) -> Result<Option<u32>, TestCaseError> {
        let c = s.c;
        let inputs = &self.inputs;
        let mut out = vec![0.0; self.outputs.len()];
        // SAFETY: every array passed is as long as the count given, or
        // NULL on purpose.
        Ok(Some(unsafe {
            match (&self.lib, op) {
                (Lib::Fmi2(lib), _) => {
                    let b = &lib.binding;
                    match op {
                        Op::Setup { .. } => b.fmi2SetupExperiment(c, 0, 0.0, 0.0, 0, 0.0),
                        Op::EnterInit { .. } => b.fmi2EnterInitializationMode(c),
                        Op::ExitInit { .. } => b.fmi2ExitInitializationMode(c),
                        Op::SetInputs { values, .. } => {
                            b.fmi2SetReal(c, inputs.as_ptr(), inputs.len(), values.as_ptr())
                        }
                        Op::SetUnknown { .. } => b.fmi2SetReal(c, [999_999].as_ptr(), 1, [0.0].as_ptr()),
                        Op::SetNullArray { .. } => b.fmi2SetReal(c, inputs.as_ptr(), 1, null()),
                        Op::GetOutputs { .. } => b.fmi2GetReal(c, self.outputs.as_ptr(), out.len(), out.as_mut_ptr()),
                        Op::GetNullArray { .. } => b.fmi2GetReal(c, self.outputs.as_ptr(), 1, null_mut()),
                        Op::DoStep { t_offset_s, h_s, .. } => b.fmi2DoStep(c, s.time_s + t_offset_s, *h_s, 1),
                        Op::Terminate { .. } => b.fmi2Terminate(c),
                        Op::Reset { .. } => b.fmi2Reset(c),
                        Op::SaveState { .. } => {
                            let mut st = null_mut();
                            let r = b.fmi2GetFMUstate(c, &mut st);
                            if r == OK {
                                if let Some((old, _, _)) = s.saved.as_mut() {
                                    prop_assert_eq!(b.fmi2FreeFMUstate(c, old), OK, "{}: freeing the older state", at);
                                }
                                s.saved = Some((st, s.state, s.time_s));
                            }
                            r
                        }
                        Op::RestoreState { .. } => b.fmi2SetFMUstate(c, s.saved.map_or(null_mut(), |(st, _, _)| st)),
                        Op::FreeState { .. } => match s.saved.take() {
                            Some((mut st, _, _)) => b.fmi2FreeFMUstate(c, &mut st),
                            // Freeing NULL is a no-op the standard allows.
                            None => b.fmi2FreeFMUstate(c, &mut null_mut()),
                        },
                        Op::Free { .. } | Op::Instantiate { .. } | Op::NotAnInstance { .. } => {
                            unreachable!("handled by the caller")
                        }
                    }
                }
                (Lib::Fmi3(lib), _) => {
                    let b = &lib.binding;
                    let (n_in, n_out) = (inputs.len(), self.outputs.len());
                    match op {
                        Op::Setup { .. } => return Ok(None),
                        Op::EnterInit { .. } => b.fmi3EnterInitializationMode(c, false, 0.0, 0.0, false, 0.0),
                        Op::ExitInit { .. } => b.fmi3ExitInitializationMode(c),
                        Op::SetInputs { values, .. } => {
                            b.fmi3SetFloat64(c, inputs.as_ptr(), n_in, values.as_ptr(), n_in)
                        }
                        Op::SetUnknown { .. } => b.fmi3SetFloat64(c, [999_999].as_ptr(), 1, [0.0].as_ptr(), 1),
                        Op::SetNullArray { .. } => b.fmi3SetFloat64(c, inputs.as_ptr(), 1, null(), 1),
                        Op::GetOutputs { .. } => {
                            b.fmi3GetFloat64(c, self.outputs.as_ptr(), n_out, out.as_mut_ptr(), n_out)
                        }
                        Op::GetNullArray { .. } => b.fmi3GetFloat64(c, self.outputs.as_ptr(), 1, null_mut(), 1),
                        Op::DoStep { t_offset_s, h_s, .. } => {
                            let (mut e, mut t, mut r, mut l) = (true, true, true, f64::NAN);
                            let status =
                                b.fmi3DoStep(c, s.time_s + t_offset_s, *h_s, true, &mut e, &mut t, &mut r, &mut l);
                            if status == OK {
                                // Whole steps, no events, no early return.
                                prop_assert_eq!((e, t, r), (false, false, false), "{}", at);
                                prop_assert_eq!(l, s.time_s + h_s, "{}: lastSuccessfulTime", at);
                            }
                            status
                        }
                        Op::Terminate { .. } => b.fmi3Terminate(c),
                        Op::Reset { .. } => b.fmi3Reset(c),
                        Op::SaveState { .. } => {
                            let mut st = null_mut();
                            let r = b.fmi3GetFMUState(c, &mut st);
                            if r == OK {
                                if let Some((old, _, _)) = s.saved.as_mut() {
                                    prop_assert_eq!(b.fmi3FreeFMUState(c, old), OK, "{}: freeing the older state", at);
                                }
                                s.saved = Some((st, s.state, s.time_s));
                            }
                            r
                        }
                        Op::RestoreState { .. } => b.fmi3SetFMUState(c, s.saved.map_or(null_mut(), |(st, _, _)| st)),
                        Op::FreeState { .. } => match s.saved.take() {
                            Some((mut st, _, _)) => b.fmi3FreeFMUState(c, &mut st),
                            None => b.fmi3FreeFMUState(c, &mut null_mut()),
                        },
                        Op::Free { .. } | Op::Instantiate { .. } | Op::NotAnInstance { .. } => {
                            unreachable!("handled by the caller")
                        }
                    }
                }
            }
        }))
    }

    /// Frees an instance and the state it saved.
    ///
    /// # Safety
    /// A live instance of this library, freed once.
    unsafe fn free(&self, s: &Slot) -> u32 {
        // SAFETY: per the contract.
        unsafe {
            match &self.lib {
                Lib::Fmi2(lib) => {
                    let mut freed = OK;
                    if let Some((mut st, _, _)) = s.saved {
                        freed = lib.binding.fmi2FreeFMUstate(s.c, &mut st);
                    }
                    lib.binding.fmi2FreeInstance(s.c);
                    freed
                }
                Lib::Fmi3(lib) => {
                    let mut freed = OK;
                    if let Some((mut st, _, _)) = s.saved {
                        freed = lib.binding.fmi3FreeFMUState(s.c, &mut st);
                    }
                    lib.binding.fmi3FreeInstance(s.c);
                    freed
                }
            }
        }
    }
}

/// Runs one sequence, checking every call; frees what is left.
fn run(fmu: &Subject, ops: &[Op], reached: &Reached) -> Result<(), TestCaseError> {
    let standard = fmu.standard();
    let mut slots: [Option<Slot>; 3] = [None, None, None];
    // Memory that is no instance: what a master passes after mixing up its
    // pointers; and the instances it freed.
    let mut junk = vec![0u64; 64];
    let mut freed: Vec<*mut c_void> = Vec::new();
    let checked = (|| {
        for (i, op) in ops.iter().enumerate() {
            let at = format!("call {i} ({op:?}, {standard:?})");
            let slot_of = |op: &Op| match *op {
                Op::Instantiate { slot }
                | Op::Setup { slot }
                | Op::EnterInit { slot }
                | Op::ExitInit { slot }
                | Op::SetInputs { slot, .. }
                | Op::SetUnknown { slot }
                | Op::SetNullArray { slot }
                | Op::GetOutputs { slot }
                | Op::GetNullArray { slot }
                | Op::DoStep { slot, .. }
                | Op::Terminate { slot }
                | Op::Reset { slot }
                | Op::SaveState { slot }
                | Op::RestoreState { slot }
                | Op::FreeState { slot }
                | Op::Free { slot } => Some(slot),
                Op::NotAnInstance { .. } => None,
            };
            if let Op::Instantiate { slot } = *op {
                if slots[slot].is_some() {
                    continue;
                }
                let cb = Callbacks::new();
                let c = fmu.instantiate(&format!("abuse{slot}"), &cb);
                prop_assert!(!c.is_null(), "{at}: instantiation returned NULL: {:?}", take_log(cb.env));
                slots[slot] = Some(Slot { c, cb, state: State::Instantiated, time_s: 0.0, saved: None });
                continue;
            }
            if let Op::NotAnInstance { which } = *op {
                let live = |p: *mut c_void| slots.iter().flatten().any(|s| s.c == p);
                // A freed address the allocator has handed to a new
                // instance is that instance's now: not stale.
                let stale = freed.iter().rev().copied().find(|&p| !live(p));
                let state = slots.iter().flatten().find_map(|s| s.saved.map(|(st, _, _)| st));
                if (which == 2 && stale.is_some()) || (which == 3 && state.is_some()) {
                    reached.stale.set(reached.stale.get() + 1);
                }
                let c: *mut c_void = match which {
                    0 => null_mut(),
                    2 if stale.is_some() => stale.unwrap_or(null_mut()),
                    3 if state.is_some() => state.unwrap_or(null_mut()),
                    _ => junk.as_mut_ptr().cast(),
                };
                // SAFETY: none needed: the FMU looks a pointer up before it
                // reads it.
                for status in unsafe { fmu.not_an_instance(c) } {
                    prop_assert_eq!(status, ERROR, "{}", at);
                }
                continue;
            }
            let n = slot_of(op).expect("an instance's call");
            if let Op::Free { .. } = op {
                // Allowed in every state; the saved state goes first.
                if let Some(s) = slots[n].take() {
                    // SAFETY: a live instance, freed once.
                    prop_assert_eq!(unsafe { fmu.free(&s) }, OK, "{}", at);
                    freed.push(s.c);
                    let log = take_log(s.cb.env);
                    prop_assert!(!log.iter().any(|l| l.message.contains("panick")), "{at}: {log:#?}");
                }
                continue;
            }
            let Some(s) = slots[n].as_mut() else { continue };
            let legal = allowed(op, s.state, standard);
            // SAFETY: `s.c` is a live instance of this library.
            let Some(status) = (unsafe { fmu.call(op, s, &at)? }) else { continue };
            // What the standard requires, and the state that follows.
            let (expected, mut next) = if !legal {
                (ERROR, s.state)
            } else {
                match op {
                    Op::Setup { .. } => (OK, s.state),
                    Op::EnterInit { .. } => (OK, State::InitializationMode),
                    Op::ExitInit { .. } => (OK, State::StepComplete),
                    Op::SetInputs { values, .. } if values.iter().all(|v| v.is_finite()) => (OK, s.state),
                    Op::SetInputs { .. } | Op::SetUnknown { .. } | Op::SetNullArray { .. } => (ERROR, s.state),
                    Op::GetOutputs { .. } => (OK, s.state),
                    Op::GetNullArray { .. } => (ERROR, s.state),
                    Op::DoStep { t_offset_s, h_s, .. } => {
                        // The time passed is the FMU's own, or not (at
                        // t = 10^300 an offset of 0.5 s is no offset).
                        let t_s = s.time_s + t_offset_s;
                        if !(h_s.is_finite() && *h_s > 0.0) || t_s != s.time_s {
                            (ERROR, s.state)
                        } else if *h_s > 1e6 && fmu.bounds_steps {
                            // The model refuses a step of 10^302 samples.
                            (ERROR, State::Error)
                        } else {
                            (OK, s.state)
                        }
                    }
                    Op::Terminate { .. } => (OK, State::Terminated),
                    Op::Reset { .. } => (OK, State::Instantiated),
                    Op::SaveState { .. } => (OK, s.state),
                    Op::RestoreState { .. } => match s.saved {
                        Some((_, state, _)) => (OK, state),
                        None => (ERROR, s.state),
                    },
                    Op::FreeState { .. } => (OK, s.state),
                    Op::Free { .. } | Op::Instantiate { .. } | Op::NotAnInstance { .. } => unreachable!(),
                }
            };
            let log = take_log(s.cb.env);
            prop_assert!(
                !log.iter().any(|l| l.message.contains("panick")),
                "{at}: a panic reached the C boundary: {log:#?}"
            );
            prop_assert_eq!(status, expected, "{} in state {:?}; logged {:#?}", at, s.state, log);
            if status == ERROR {
                prop_assert!(
                    log.iter().any(|l| l.status == ERROR as i32 && !l.message.is_empty()),
                    "{at}: refused without a logged reason"
                );
            }
            // The model itself refused a step the standard allows.
            let model_refused = legal && status == ERROR && matches!(op, Op::DoStep { .. }) && next == State::Error;
            // FMI 3.0 §3.2: any fmi3Error ends in Terminated.
            if standard == Standard::Fmi3 && status == ERROR {
                next = State::Error;
            }
            match (op, status) {
                (Op::DoStep { .. }, OK) => reached.steps.set(reached.steps.get() + 1),
                (Op::DoStep { .. }, _) if model_refused && s.state != State::Error => {
                    reached.model_refusals.set(reached.model_refusals.get() + 1)
                }
                (Op::RestoreState { .. }, OK) => reached.restored.set(reached.restored.get() + 1),
                _ => {}
            }
            // Where the instance is now, and the time it is at.
            match (op, status) {
                (Op::DoStep { h_s, .. }, OK) => s.time_s += h_s,
                (Op::Reset { .. }, OK) => s.time_s = 0.0,
                (Op::RestoreState { .. }, OK) => s.time_s = s.saved.map_or(s.time_s, |(_, _, t)| t),
                _ => {}
            }
            s.state = next;
        }
        Ok(())
    })();
    for s in slots.iter_mut().filter_map(Option::take) {
        // SAFETY: the live instances of this run, freed once.
        unsafe { fmu.free(&s) };
        let _ = take_log(s.cb.env);
    }
    junk.clear();
    checked
}

/// `cases` seeded sequences of up to 40 calls on `fmu`.
fn abuse(fmu: Subject, seed: u64, cases: u32) {
    let config = Config { cases, failure_persistence: None, ..Config::default() };
    let rng = TestRng::from_seed(RngAlgorithm::ChaCha, &seed.to_le_bytes().repeat(4));
    let mut runner = TestRunner::new_with_rng(config, rng);
    let reached = Reached::default();
    let sequence =
        (proptest::bool::weighted(0.8), proptest::collection::vec(op(fmu.inputs.len(), fmu.huge_inputs), 1..40))
            .prop_map(|(up, ops)| if up { bring_up().into_iter().chain(ops).collect() } else { ops });
    runner.run(&sequence, |ops| run(&fmu, &ops, &reached)).unwrap_or_else(|e| panic!("seed {seed:#x}: {e}"));
    // The sequences step (several per sequence), models refuse, saved
    // states come back.
    // FMI 3.0 sequences step less: their first refused call ends the
    // instance's run until a reset or a restored state.
    let stepping = match fmu.standard() {
        Standard::Fmi2 => cases / 2,
        Standard::Fmi3 => cases / 5,
    };
    assert!(reached.steps.get() > stepping, "{reached:?}");
    assert!(reached.restored.get() > cases / 50, "{reached:?}");
    assert!(reached.stale.get() > cases / 50, "{reached:?}");
    assert_eq!(reached.model_refusals.get() > cases / 100, fmu.bounds_steps, "{reached:?}");
}

fn subject(fmu: &std::path::Path, tag: &str, inputs: &[&str], outputs: &[&str], huge_inputs: bool) -> Subject {
    let fmi3 = fmu.parent().is_some_and(|d| d.ends_with("fmi3"));
    let (lib, inputs, outputs) = if fmi3 {
        let lib = fmi3::Library::open(fmu, tag);
        let vrs = |names: &[&str]| names.iter().map(|n| lib.vr(n)).collect::<Vec<_>>();
        let (i, o) = (vrs(inputs), vrs(outputs));
        (Lib::Fmi3(Box::new(lib)), i, o)
    } else {
        let lib = Library::open(fmu, tag);
        let vrs = |names: &[&str]| names.iter().map(|n| lib.vr(n)).collect::<Vec<_>>();
        let (i, o) = (vrs(inputs), vrs(outputs));
        (Lib::Fmi2(Box::new(lib)), i, o)
    };
    Subject { lib, inputs, outputs, huge_inputs, bounds_steps: true }
}

const CONTROLLER_INPUTS: [&str; 3] = ["x_cm_meas_m", "x_cm_dot_meas_m_per_s", "x_zmp_meas_m"];

#[test]
fn the_controller_fmu_answers_every_call_sequence_as_the_standard_says() {
    let fmu = subject(&built_fmu(), "abuse-controller", &CONTROLLER_INPUTS, &["u_m_per_s", "x_cm_est_m", "nis"], true);
    abuse(fmu, 0xAB05_E023, 3000);
}

#[test]
fn the_controller_fmu_answers_every_fmi3_call_sequence_as_the_standard_says() {
    let fmu =
        subject(&built_fmu3(), "abuse-controller3", &CONTROLLER_INPUTS, &["u_m_per_s", "x_cm_est_m", "nis"], true);
    abuse(fmu, 0xAB05_E033, 3000);
}

#[test]
fn the_plant_fmus_answer_every_call_sequence_as_the_standard_says() {
    use testbed::packaging::{FmiVersion, FmuKind, build};
    for (version, seed) in [(FmiVersion::V2, 0xBEA2_E023), (FmiVersion::V3, 0xBEA2_E033)] {
        let bear = build(FmuKind::BearPlant, version, true).unwrap_or_else(|e| panic!("{e}"));
        let io = (["u_m_per_s", "disturbance_force_n"], ["x_cm_true_m", "x_zmp_true_m"]);
        let fmu = subject(&bear, &format!("abuse-bear-{version:?}"), &io.0, &io.1, false);
        abuse(fmu, seed, 500);
        let pass = build(FmuKind::PassThrough, version, true).unwrap_or_else(|e| panic!("{e}"));
        let tag = format!("abuse-pass-{version:?}");
        let fmu = Subject { bounds_steps: false, ..subject(&pass, &tag, &CONTROLLER_INPUTS, &["u_m_per_s"], true) };
        abuse(fmu, seed ^ 0x1111, 1000);
    }
}
