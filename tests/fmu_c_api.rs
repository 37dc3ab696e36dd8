//! The BalanceController FMU through its C API, as a C master calls it:
//! every bad input returns fmi2Error (or NULL) with a log line that says
//! what was wrong, a refused call changes nothing, and instances are
//! independent and thread-safe.

use std::ffi::{CString, c_char};
use std::ptr::{null, null_mut};

use closed_loop_tests::built_fmu;
use closed_loop_tests::c_api::*;

const OK: fmi2Status = fmi2Status_fmi2OK;
const ERROR: fmi2Status = fmi2Status_fmi2Error;

fn lib(tag: &str) -> Library {
    Library::open(&built_fmu(), tag)
}

/// An instance through initialization, ready to step at t = 0.
fn initialized(lib: &Library, cb: &Callbacks, name: &str) -> fmi2Component {
    let c = instantiate(lib, name, &lib.guid, cb, &lib.resource_uri(false));
    assert!(!c.is_null(), "{:?}", take_log(cb.env));
    unsafe {
        assert_eq!(lib.binding.fmi2SetupExperiment(c, 0, 0.0, 0.0, 0, 0.0), OK);
        assert_eq!(lib.binding.fmi2EnterInitializationMode(c), OK);
        assert_eq!(lib.binding.fmi2ExitInitializationMode(c), OK);
    }
    c
}

fn logged(cb: &Callbacks, fragment: &str) -> LogLine {
    let lines = take_log(cb.env);
    lines
        .iter()
        .find(|l| l.message.contains(fragment))
        .unwrap_or_else(|| panic!("no log line containing `{fragment}`; got {lines:#?}"))
        .clone()
}

fn get(lib: &Library, c: fmi2Component, names: &[&str]) -> Vec<f64> {
    let vrs: Vec<u32> = names.iter().map(|n| lib.vr(n)).collect();
    let mut out = vec![0.0; vrs.len()];
    assert_eq!(unsafe { lib.binding.fmi2GetReal(c, vrs.as_ptr(), vrs.len(), out.as_mut_ptr()) }, OK);
    out
}

#[test]
fn a_wrong_guid_gives_null_and_says_why() {
    let lib = lib("guid");
    let cb = Callbacks::new();
    let wrong = CString::new("{00000000-0000-0000-0000-000000000000}").unwrap();
    let c = instantiate(&lib, "wrong_guid", &wrong, &cb, &lib.resource_uri(false));
    assert!(c.is_null());
    let line = logged(&cb, "does not match");
    assert_eq!(line.status as u32, ERROR);
    assert_eq!(line.instance, "wrong_guid");
    assert_eq!(line.env, cb.env, "componentEnvironment must be passed to the logger");
}

#[test]
fn null_instance_and_null_callbacks_are_refused_without_a_crash() {
    let lib = lib("null");
    let b = &lib.binding;
    let vr = [0u32];
    let mut v = [0.0];
    unsafe {
        assert_eq!(b.fmi2DoStep(null_mut(), 0.0, 0.01, 1), ERROR);
        assert_eq!(b.fmi2GetReal(null_mut(), vr.as_ptr(), 1, v.as_mut_ptr()), ERROR);
        assert_eq!(b.fmi2SetReal(null_mut(), vr.as_ptr(), 1, v.as_ptr()), ERROR);
        assert_eq!(b.fmi2EnterInitializationMode(null_mut()), ERROR);
        assert_eq!(b.fmi2Terminate(null_mut()), ERROR);
        assert_eq!(b.fmi2Reset(null_mut()), ERROR);
        b.fmi2FreeInstance(null_mut());
        let name = CString::new("x").unwrap();
        let uri = lib.resource_uri(false);
        let c =
            b.fmi2Instantiate(name.as_ptr(), fmi2Type_fmi2CoSimulation, lib.guid.as_ptr(), uri.as_ptr(), null(), 0, 0);
        assert!(c.is_null(), "NULL callbacks must be refused");
    }
    // A NULL logger is allowed: errors are then simply not reported.
    let quiet = Callbacks::null();
    let c = instantiate(&lib, "quiet", &lib.guid, &quiet, &lib.resource_uri(false));
    assert!(!c.is_null());
    unsafe {
        assert_eq!(lib.binding.fmi2DoStep(c, 0.0, 0.01, 1), ERROR, "doStep before initialization");
        lib.binding.fmi2FreeInstance(c);
    }
}

#[test]
fn resource_location_with_or_without_a_trailing_slash() {
    let lib = lib("resources");
    for slash in [false, true] {
        let cb = Callbacks::new();
        let c = instantiate(&lib, "r", &lib.guid, &cb, &lib.resource_uri(slash));
        assert!(!c.is_null(), "trailing slash {slash}: {:?}", take_log(cb.env));
        unsafe { lib.binding.fmi2FreeInstance(c) };
    }
    let cb = Callbacks::new();
    let bad = CString::new("http://example.com/resources").unwrap();
    assert!(instantiate(&lib, "r", &lib.guid, &cb, &bad).is_null());
    logged(&cb, "not a file: URI");
}

#[test]
fn an_unknown_value_reference_is_refused() {
    let lib = lib("vr");
    let cb = Callbacks::new();
    let c = initialized(&lib, &cb, "vr");
    let vr = [9999u32];
    let mut v = [0.0];
    unsafe {
        assert_eq!(lib.binding.fmi2GetReal(c, vr.as_ptr(), 1, v.as_mut_ptr()), ERROR);
        logged(&cb, "unknown value reference 9999");
        // A Boolean's value reference read as a Real is refused too.
        let b = [lib.vr("measure_velocity")];
        assert_eq!(lib.binding.fmi2GetReal(c, b.as_ptr(), 1, v.as_mut_ptr()), ERROR);
        logged(&cb, "not Real");
        let s = [0u32];
        let mut out: [fmi2String; 1] = [null()];
        assert_eq!(lib.binding.fmi2GetString(c, s.as_ptr(), 1, out.as_mut_ptr()), ERROR);
        logged(&cb, "no String variables");
        lib.binding.fmi2FreeInstance(c);
    }
}

#[test]
fn setting_a_parameter_after_initialization_is_refused() {
    let lib = lib("param");
    let cb = Callbacks::new();
    let c = initialized(&lib, &cb, "param");
    let kp = [lib.vr("kp_per_s2")];
    unsafe {
        assert_eq!(lib.binding.fmi2SetReal(c, kp.as_ptr(), 1, [99.0].as_ptr()), ERROR);
        logged(&cb, "fixed parameter");
        let mode = [lib.vr("estimator")];
        assert_eq!(lib.binding.fmi2SetInteger(c, mode.as_ptr(), 1, [1].as_ptr()), ERROR);
        logged(&cb, "fixed parameter");
        // An output can never be set.
        let u = [lib.vr("u_m_per_s")];
        assert_eq!(lib.binding.fmi2SetReal(c, u.as_ptr(), 1, [1.0].as_ptr()), ERROR);
        logged(&cb, "it is an output");
        lib.binding.fmi2FreeInstance(c);
    }
    assert_eq!(get(&lib, initialized(&lib, &cb, "p2"), &["u_m_per_s"])[0], 1.8000000000000003, "ComputeU([0.1, 0, 0])");
}

#[test]
fn bad_parameter_values_are_refused_before_initialization() {
    let lib = lib("param-values");
    let cb = Callbacks::new();
    let c = instantiate(&lib, "pv", &lib.guid, &cb, &lib.resource_uri(false));
    unsafe {
        let mass = [lib.vr("mass_kg")];
        assert_eq!(lib.binding.fmi2SetReal(c, mass.as_ptr(), 1, [-100.0].as_ptr()), ERROR);
        logged(&cb, "out of range");
        let sp = [lib.vr("sample_period_s")];
        assert_eq!(lib.binding.fmi2SetReal(c, sp.as_ptr(), 1, [1e-9].as_ptr()), ERROR);
        let line = logged(&cb, "allowed: [1e-6, inf]");
        assert!(line.message.len() < 200, "{}", line.message);
        let mode = [lib.vr("estimator")];
        assert_eq!(lib.binding.fmi2SetInteger(c, mode.as_ptr(), 1, [7].as_ptr()), ERROR);
        logged(&cb, "is not a EstimatorKind");
        // A control period that is not a multiple of the sample period is
        // caught when the controller is built.
        let cp = [lib.vr("control_period_s")];
        assert_eq!(lib.binding.fmi2SetReal(c, cp.as_ptr(), 1, [0.105].as_ptr()), OK);
        assert_eq!(lib.binding.fmi2SetupExperiment(c, 0, 0.0, 0.0, 0, 0.0), OK);
        assert_eq!(lib.binding.fmi2EnterInitializationMode(c), OK);
        assert_eq!(lib.binding.fmi2ExitInitializationMode(c), ERROR);
        logged(&cb, "control_period_s");
        // Fixed, it initializes: the refused call changed nothing.
        assert_eq!(lib.binding.fmi2SetReal(c, cp.as_ptr(), 1, [0.1].as_ptr()), OK);
        assert_eq!(lib.binding.fmi2ExitInitializationMode(c), OK);
        lib.binding.fmi2FreeInstance(c);
    }
}

#[test]
fn nan_or_infinite_inputs_are_refused_and_change_nothing() {
    let lib = lib("nan");
    let cb = Callbacks::new();
    let c = initialized(&lib, &cb, "nan");
    let vrs = [lib.vr("x_cm_meas_m"), lib.vr("x_zmp_meas_m")];
    unsafe {
        assert_eq!(lib.binding.fmi2SetReal(c, vrs.as_ptr(), 2, [0.25, f64::NAN].as_ptr()), ERROR);
        logged(&cb, "not finite");
        assert_eq!(lib.binding.fmi2SetReal(c, vrs.as_ptr(), 2, [0.25, f64::INFINITY].as_ptr()), ERROR);
        logged(&cb, "not finite");
    }
    // The first value of the refused call was not applied.
    assert_eq!(get(&lib, c, &["x_cm_meas_m"])[0], 0.1, "the start value");
    unsafe { lib.binding.fmi2FreeInstance(c) };
}

#[test]
fn do_step_with_a_bad_step_or_time_is_refused() {
    let lib = lib("step");
    let cb = Callbacks::new();
    let c = initialized(&lib, &cb, "step");
    unsafe {
        for h in [0.0, -0.01, f64::NAN] {
            assert_eq!(lib.binding.fmi2DoStep(c, 0.0, h, 1), ERROR, "h = {h}");
            logged(&cb, "communicationStepSize");
        }
        assert_eq!(lib.binding.fmi2DoStep(c, 0.5, 0.01, 1), ERROR);
        logged(&cb, "but the FMU is at t = 0");
        // A step spanning more samples than one call may take is refused, not
        // run for hours.
        assert_eq!(lib.binding.fmi2DoStep(c, 0.0, 1e300, 1), ERROR);
        logged(&cb, "samples; allowed: at most");
        // The model refused that step: the instance is in the error state and
        // starts again from a reset.
        assert_eq!(lib.binding.fmi2Reset(c), OK);
        assert_eq!(lib.binding.fmi2SetupExperiment(c, 0, 0.0, 0.0, 0, 0.0), OK);
        assert_eq!(lib.binding.fmi2EnterInitializationMode(c), OK);
        assert_eq!(lib.binding.fmi2ExitInitializationMode(c), OK);
        assert_eq!(lib.binding.fmi2DoStep(c, 0.0, 0.01, 1), OK, "a good step still works");
        let mut t = 0.0;
        assert_eq!(lib.binding.fmi2GetRealStatus(c, fmi2StatusKind_fmi2LastSuccessfulTime, &mut t), OK);
        assert_eq!(t, 0.01);
        lib.binding.fmi2FreeInstance(c);
    }
}

#[test]
fn calls_out_of_fmi_order_are_refused() {
    let lib = lib("order");
    let cb = Callbacks::new();
    let c = instantiate(&lib, "order", &lib.guid, &cb, &lib.resource_uri(false));
    let u = [lib.vr("u_m_per_s")];
    let mut v = [0.0];
    unsafe {
        assert_eq!(lib.binding.fmi2DoStep(c, 0.0, 0.01, 1), ERROR);
        logged(&cb, "not allowed in state `instantiated`");
        assert_eq!(lib.binding.fmi2ExitInitializationMode(c), ERROR);
        logged(&cb, "fmi2ExitInitializationMode is not allowed");
        assert_eq!(lib.binding.fmi2GetReal(c, u.as_ptr(), 1, v.as_mut_ptr()), ERROR);
        logged(&cb, "fmi2GetReal is not allowed");
        assert_eq!(lib.binding.fmi2Terminate(c), ERROR);
        assert_eq!(lib.binding.fmi2EnterInitializationMode(c), OK);
        assert_eq!(lib.binding.fmi2SetupExperiment(c, 0, 0.0, 0.0, 0, 0.0), ERROR);
        logged(&cb, "fmi2SetupExperiment is not allowed");
        // In initialization mode the outputs are already computed.
        assert_eq!(lib.binding.fmi2GetReal(c, u.as_ptr(), 1, v.as_mut_ptr()), OK);
        assert_eq!(v[0], 1.8000000000000003);
        assert_eq!(lib.binding.fmi2ExitInitializationMode(c), OK);
        assert_eq!(lib.binding.fmi2EnterInitializationMode(c), ERROR);
        assert_eq!(lib.binding.fmi2Terminate(c), OK);
        assert_eq!(lib.binding.fmi2DoStep(c, 0.0, 0.01, 1), ERROR);
        logged(&cb, "not allowed in state `terminated`");
        // Reset goes back to instantiated, from any state.
        assert_eq!(lib.binding.fmi2Reset(c), OK);
        assert_eq!(lib.binding.fmi2SetupExperiment(c, 0, 0.0, 0.0, 0, 0.0), OK);
        // Unsupported capabilities say so.
        assert_eq!(lib.binding.fmi2CancelStep(c), ERROR);
        logged(&cb, "not supported");
        assert_eq!(lib.binding.fmi2GetDirectionalDerivative(c, null(), 0, null(), 0, null(), null_mut()), ERROR);
        logged(&cb, "providesDirectionalDerivative is false");
        lib.binding.fmi2FreeInstance(c);
    }
}

/// Steps an initialized instance from sample `from` for `n` samples with a
/// deterministic measurement and returns every output.
fn drive(lib: &Library, c: fmi2Component, from: u32, n: u32) -> Vec<f64> {
    let ins = [lib.vr("x_cm_meas_m"), lib.vr("x_cm_dot_meas_m_per_s"), lib.vr("x_zmp_meas_m")];
    let outs = ["u_m_per_s", "x_cm_est_m", "x_cm_dot_est_m_per_s", "x_zmp_est_m", "nis"];
    let mut trace = Vec::new();
    for k in from..from + n {
        let t = f64::from(k) * 0.01;
        let y = [0.1 * (-t).exp() + 1e-3 * (7.0 * t).sin(), -0.1 * (-t).exp(), 2e-3 * (3.0 * t).cos()];
        unsafe {
            assert_eq!(lib.binding.fmi2SetReal(c, ins.as_ptr(), 3, y.as_ptr()), OK);
            assert_eq!(lib.binding.fmi2DoStep(c, t, 0.01, 1), OK);
        }
        trace.extend(get(lib, c, &outs));
    }
    trace
}

#[test]
fn corrupted_or_truncated_serialized_states_are_refused() {
    let lib = lib("state");
    let cb = Callbacks::new();
    let c = initialized(&lib, &cb, "state");
    drive(&lib, c, 0, 50);
    unsafe {
        let mut state: fmi2FMUstate = null_mut();
        assert_eq!(lib.binding.fmi2GetFMUstate(c, &mut state), OK);
        let mut size = 0usize;
        assert_eq!(lib.binding.fmi2SerializedFMUstateSize(c, state, &mut size), OK);
        let mut bytes = vec![0 as c_char; size];
        assert_eq!(lib.binding.fmi2SerializeFMUstate(c, state, bytes.as_mut_ptr(), size), OK);
        let mut restored: fmi2FMUstate = null_mut();
        assert_eq!(lib.binding.fmi2DeSerializeFMUstate(c, bytes.as_ptr(), size - 7, &mut restored), ERROR);
        logged(&cb, "truncated");
        let mut flipped = bytes.clone();
        flipped[size / 2] ^= 0x10;
        assert_eq!(lib.binding.fmi2DeSerializeFMUstate(c, flipped.as_ptr(), size, &mut restored), ERROR);
        logged(&cb, "corrupted");
        let garbage = [42 as c_char; 64];
        assert_eq!(lib.binding.fmi2DeSerializeFMUstate(c, garbage.as_ptr(), 64, &mut restored), ERROR);
        logged(&cb, "not a serialized state");
        assert!(restored.is_null(), "a refused state must not be allocated");
        // A buffer too small for the state is refused, not overrun.
        assert_eq!(lib.binding.fmi2SerializeFMUstate(c, state, bytes.as_mut_ptr(), size - 1), ERROR);
        logged(&cb, "the buffer holds");
        assert_eq!(lib.binding.fmi2DeSerializeFMUstate(c, bytes.as_ptr(), size, &mut restored), OK);
        assert_eq!(lib.binding.fmi2FreeFMUstate(c, &mut restored), OK);
        assert!(restored.is_null());
        assert_eq!(lib.binding.fmi2FreeFMUstate(c, &mut state), OK);
        lib.binding.fmi2FreeInstance(c);
    }
}

#[test]
fn state_round_trips_continue_identically() {
    let lib = lib("round-trip");
    let cb = Callbacks::new();
    let c = initialized(&lib, &cb, "a");
    drive(&lib, c, 0, 123);
    unsafe {
        let mut state: fmi2FMUstate = null_mut();
        assert_eq!(lib.binding.fmi2GetFMUstate(c, &mut state), OK);
        let first = drive(&lib, c, 123, 200);
        assert_eq!(lib.binding.fmi2SetFMUstate(c, state), OK);
        assert_eq!(drive(&lib, c, 123, 200), first, "get/set state");
        let mut size = 0usize;
        assert_eq!(lib.binding.fmi2SerializedFMUstateSize(c, state, &mut size), OK);
        let mut bytes = vec![0 as c_char; size];
        assert_eq!(lib.binding.fmi2SerializeFMUstate(c, state, bytes.as_mut_ptr(), size), OK);
        // A new instance, set up afresh, restored from the bytes alone.
        let other = Callbacks::new();
        let d = instantiate(&lib, "b", &lib.guid, &other, &lib.resource_uri(false));
        let mut restored: fmi2FMUstate = null_mut();
        assert_eq!(lib.binding.fmi2DeSerializeFMUstate(d, bytes.as_ptr(), size, &mut restored), OK);
        assert_eq!(lib.binding.fmi2SetFMUstate(d, restored), OK);
        assert_eq!(drive(&lib, d, 123, 200), first, "serialize, deserialize into a new instance");
        lib.binding.fmi2FreeFMUstate(d, &mut restored);
        lib.binding.fmi2FreeFMUstate(c, &mut state);
        lib.binding.fmi2FreeInstance(c);
        lib.binding.fmi2FreeInstance(d);
    }
}

#[test]
fn instances_are_independent_and_each_thread_safe() {
    let lib = lib("threads");
    let reference = {
        let cb = Callbacks::new();
        let c = initialized(&lib, &cb, "reference");
        let t = drive(&lib, c, 0, 2000);
        unsafe { lib.binding.fmi2FreeInstance(c) };
        t
    };
    std::thread::scope(|s| {
        for i in 0..4 {
            let (lib, reference) = (&lib, &reference);
            s.spawn(move || {
                let cb = Callbacks::new();
                let c = initialized(lib, &cb, &format!("worker{i}"));
                assert_eq!(&drive(lib, c, 0, 2000), reference, "instance {i} disagrees");
                unsafe { lib.binding.fmi2FreeInstance(c) };
            });
        }
    });
    // One instance hammered from two threads at once stays consistent.
    let cb = Callbacks::new();
    let c = initialized(&lib, &cb, "shared") as usize;
    std::thread::scope(|s| {
        for _ in 0..2 {
            let lib = &lib;
            s.spawn(move || {
                let c = c as fmi2Component;
                let vr = [lib.vr("x_cm_meas_m")];
                for k in 0..20_000 {
                    let mut v = [0.0];
                    unsafe {
                        assert_eq!(lib.binding.fmi2SetReal(c, vr.as_ptr(), 1, [f64::from(k)].as_ptr()), OK);
                        assert_eq!(lib.binding.fmi2GetReal(c, vr.as_ptr(), 1, v.as_mut_ptr()), OK);
                    }
                    assert!(v[0].fract() == 0.0 && (0.0..20_000.0).contains(&v[0]));
                }
            });
        }
    });
    unsafe { lib.binding.fmi2FreeInstance(c as fmi2Component) };
}

#[test]
fn log_messages_are_never_format_strings() {
    // Text with conversion specifiers would crash a printf-style logger if
    // the FMU passed it as the format; escaped, it prints as given.
    let lib = lib("percent");
    let cb = Callbacks::new();
    let c = instantiate(&lib, "50%s %d %n", &lib.guid, &cb, &lib.resource_uri(false));
    assert!(!c.is_null());
    let category = CString::new("100%s%n%d").unwrap();
    let categories = [category.as_ptr()];
    let status = unsafe { lib.binding.fmi2SetDebugLogging(c, 1, 1, categories.as_ptr()) };
    assert_eq!(status, fmi2Status_fmi2Warning);
    let line = logged(&cb, "unknown categories");
    assert!(line.message.contains("100%s%n%d"), "{}", line.message);
    assert_eq!(line.instance, "50%s %d %n", "the instance name is a plain string");
    assert_eq!(line.category, "logStatusWarning");
    unsafe { lib.binding.fmi2FreeInstance(c) };
}
