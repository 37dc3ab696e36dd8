//! Our FMUs under abuse (issue #23, part 3, FMI 2.0): random sequences of
//! FMI calls with random arguments (NULL and foreign instances, calls out of
//! state, NaN inputs, NULL arrays, zero, negative and huge steps, times that
//! are not the FMU's, repeated terminate and reset, saved states restored
//! and freed) go through the C API as a master's would, and each call is
//! checked against a model of the standard's co-simulation state machine
//! written here from FMI 2.0.x §4.2.4, not from the FMU's own table: the
//! status the standard requires, a logged reason for every refusal with an
//! instance, no panic caught at the C boundary, and the state that follows.
//!
//! Where the standard leaves the FMU a choice the model takes the one
//! `docs/src/controller-interface.md` documents: a call refused for its
//! arguments changes nothing (the instance stays in its state), and a step
//! the model itself refuses (one spanning more samples than a call may
//! take) puts the instance in the error state, from which fmi2Reset and a
//! restored state lead out.

use std::ffi::c_void;
use std::ptr::{null, null_mut};

use closed_loop_tests::built_fmu;
use closed_loop_tests::c_api::*;
use proptest::prelude::*;
use proptest::test_runner::{Config, RngAlgorithm, TestRng, TestRunner};

const OK: fmi2Status = fmi2Status_fmi2OK;
const ERROR: fmi2Status = fmi2Status_fmi2Error;

/// The states of §4.2.4 an instance of ours can be in (it steps
/// synchronously: no step in progress, failed or canceled).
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
    /// A call on NULL, or on memory that is no instance of ours.
    NotAnInstance {
        null: bool,
    },
}

/// What the master knows of one live instance.
struct Slot {
    c: fmi2Component,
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
        1 => any::<bool>().prop_map(|null| Op::NotAnInstance { null }),
    ]
}

/// Whether §4.2.4 allows the call in `s` (the table's row for it, reduced
/// to the states above).
fn allowed(op: &Op, s: State) -> bool {
    use State::*;
    match op {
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

/// The FMU under test: its library and the value references it is driven by.
struct Subject {
    lib: Library,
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
}

/// Runs one sequence, checking every call; frees what is left.
fn run(fmu: &Subject, ops: &[Op], reached: &Reached) -> Result<(), TestCaseError> {
    let lib = &fmu.lib;
    let b = &lib.binding;
    let uri = lib.resource_uri(false);
    let mut slots: [Option<Slot>; 3] = [None, None, None];
    // Memory that is no instance: what a master passes after mixing up its
    // pointers.
    let mut junk = vec![0u64; 64];
    let checked = (|| {
        for (i, op) in ops.iter().enumerate() {
            let at = format!("call {i} ({op:?})");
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
                let c = instantiate(lib, &format!("abuse{slot}"), &lib.guid, &cb, &uri);
                prop_assert!(!c.is_null(), "{at}: fmi2Instantiate returned NULL: {:?}", take_log(cb.env));
                slots[slot] = Some(Slot { c, cb, state: State::Instantiated, time_s: 0.0, saved: None });
                continue;
            }
            if let Op::NotAnInstance { null } = *op {
                let c: fmi2Component = if null { null_mut() } else { junk.as_mut_ptr().cast() };
                let v = [0.0];
                let vr = [fmu.inputs[0]];
                // SAFETY: the FMU must refuse these without touching them
                // as an instance; `junk` is readable memory either way.
                unsafe {
                    prop_assert_eq!(b.fmi2DoStep(c, 0.0, 0.01, 1), ERROR, "{}", at);
                    prop_assert_eq!(b.fmi2SetReal(c, vr.as_ptr(), 1, v.as_ptr()), ERROR, "{}", at);
                    prop_assert_eq!(b.fmi2Terminate(c), ERROR, "{}", at);
                    prop_assert_eq!(b.fmi2Reset(c), ERROR, "{}", at);
                }
                continue;
            }
            let n = slot_of(op).expect("an instance's call");
            if let Op::Free { .. } = op {
                // Allowed in every state; the saved state goes first.
                if let Some(s) = slots[n].take() {
                    // SAFETY: a live instance and the state it saved.
                    unsafe {
                        if let Some((mut st, _, _)) = s.saved {
                            prop_assert_eq!(b.fmi2FreeFMUstate(s.c, &mut st), OK, "{}", at);
                        }
                        b.fmi2FreeInstance(s.c);
                    }
                    let log = take_log(s.cb.env);
                    prop_assert!(!log.iter().any(|l| l.message.contains("panick")), "{at}: {log:#?}");
                }
                continue;
            }
            let Some(s) = slots[n].as_mut() else { continue };
            let c = s.c;
            let legal = allowed(op, s.state);
            // SAFETY: `c` is a live instance of this library; every array
            // passed is as long as the count given, or NULL on purpose.
            let status = unsafe {
                match op {
                    Op::Setup { .. } => b.fmi2SetupExperiment(c, 0, 0.0, 0.0, 0, 0.0),
                    Op::EnterInit { .. } => b.fmi2EnterInitializationMode(c),
                    Op::ExitInit { .. } => b.fmi2ExitInitializationMode(c),
                    Op::SetInputs { values, .. } => {
                        b.fmi2SetReal(c, fmu.inputs.as_ptr(), fmu.inputs.len(), values.as_ptr())
                    }
                    Op::SetUnknown { .. } => b.fmi2SetReal(c, [999_999].as_ptr(), 1, [0.0].as_ptr()),
                    Op::SetNullArray { .. } => b.fmi2SetReal(c, fmu.inputs.as_ptr(), 1, null()),
                    Op::GetOutputs { .. } => {
                        let mut out = vec![0.0; fmu.outputs.len()];
                        b.fmi2GetReal(c, fmu.outputs.as_ptr(), out.len(), out.as_mut_ptr())
                    }
                    Op::GetNullArray { .. } => b.fmi2GetReal(c, fmu.outputs.as_ptr(), 1, null_mut()),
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
                        unreachable!("handled above")
                    }
                }
            };
            // What the standard requires, and the state that follows.
            let (expected, next) = if !legal {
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
            match (op, status, next) {
                (Op::DoStep { .. }, OK, _) => reached.steps.set(reached.steps.get() + 1),
                (Op::DoStep { .. }, _, State::Error) if s.state != State::Error => {
                    reached.model_refusals.set(reached.model_refusals.get() + 1)
                }
                (Op::RestoreState { .. }, OK, _) => reached.restored.set(reached.restored.get() + 1),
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
    // SAFETY: the live instances of this run, freed once.
    for s in slots.iter_mut().filter_map(Option::take) {
        unsafe {
            if let Some((mut st, _, _)) = s.saved {
                b.fmi2FreeFMUstate(s.c, &mut st);
            }
            b.fmi2FreeInstance(s.c);
        }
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
    assert!(reached.steps.get() > cases / 2, "{reached:?}");
    assert!(reached.restored.get() > cases / 50, "{reached:?}");
    assert_eq!(reached.model_refusals.get() > cases / 100, fmu.bounds_steps, "{reached:?}");
}

fn subject(fmu: &std::path::Path, tag: &str, inputs: &[&str], outputs: &[&str], huge_inputs: bool) -> Subject {
    let lib = Library::open(fmu, tag);
    let inputs = inputs.iter().map(|n| lib.vr(n)).collect();
    let outputs = outputs.iter().map(|n| lib.vr(n)).collect();
    Subject { lib, inputs, outputs, huge_inputs, bounds_steps: true }
}

#[test]
fn the_controller_fmu_answers_every_call_sequence_as_the_standard_says() {
    let inputs = ["x_cm_meas_m", "x_cm_dot_meas_m_per_s", "x_zmp_meas_m"];
    let fmu = subject(&built_fmu(), "abuse-controller", &inputs, &["u_m_per_s", "x_cm_est_m", "nis"], true);
    abuse(fmu, 0xAB05_E023, 3000);
}

#[test]
fn the_plant_fmus_answer_every_call_sequence_as_the_standard_says() {
    use testbed::packaging::{FmiVersion, FmuKind, build};
    let bear = build(FmuKind::BearPlant, FmiVersion::V2, true).unwrap_or_else(|e| panic!("{e}"));
    let fmu =
        subject(&bear, "abuse-bear", &["u_m_per_s", "disturbance_force_n"], &["x_cm_true_m", "x_zmp_true_m"], false);
    abuse(fmu, 0xBEA2_E023, 500);
    let pass = build(FmuKind::PassThrough, FmiVersion::V2, true).unwrap_or_else(|e| panic!("{e}"));
    let inputs = ["x_cm_meas_m", "x_cm_dot_meas_m_per_s", "x_zmp_meas_m"];
    let fmu = Subject { bounds_steps: false, ..subject(&pass, "abuse-pass", &inputs, &["u_m_per_s"], true) };
    abuse(fmu, 0x9A55_E023, 1000);
}
