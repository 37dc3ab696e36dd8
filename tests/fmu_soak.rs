//! A million communication steps through the C API, of the controller FMU
//! and of BearPlant (FMI 2.0), and of the controller through FMI 3.0's, with
//! resident memory flat (issue #23, part 3): after a warm-up of 10⁵ steps,
//! the process grows by at most 1 MiB. One test, so that no other test's
//! allocations share the process while it measures.

use closed_loop_tests::c_api::*;
use closed_loop_tests::{built_fmu, built_fmu3};

const OK: fmi2Status = fmi2Status_fmi2OK;
const STEPS: u32 = 1_000_000;
const WARM_UP: u32 = 100_000;

/// The process's resident set, in bytes (`/proc/self/statm`, in pages).
fn resident_bytes() -> u64 {
    let statm = std::fs::read_to_string("/proc/self/statm").expect("Linux /proc");
    let pages: u64 = statm.split_whitespace().nth(1).and_then(|p| p.parse().ok()).expect("statm's resident field");
    // SAFETY: sysconf has no preconditions.
    pages * unsafe { libc::sysconf(libc::_SC_PAGESIZE) } as u64
}

/// Calls `step(k)` `STEPS` times; the resident growth from the end of the
/// warm-up to the end, in bytes.
fn growth(mut step: impl FnMut(u32)) -> i64 {
    let mut after_warm_up = 0;
    for k in 0..STEPS {
        if k == WARM_UP {
            after_warm_up = resident_bytes();
        }
        step(k);
    }
    resident_bytes() as i64 - after_warm_up as i64
}

/// Steps `fmu` `STEPS` times by `h_s`, setting `inputs` to `input(k)`
/// before each step and reading `outputs` after it; the resident growth
/// from the end of the warm-up to the end, in bytes.
fn soak(
    fmu: &std::path::Path,
    tag: &str,
    integers: &[(&str, i32)],
    inputs: &[&str],
    outputs: &[&str],
    h_s: f64,
    input: fn(u32) -> f64,
) -> i64 {
    let lib = Library::open(fmu, tag);
    let cb = Callbacks::new();
    let c = instantiate(&lib, tag, &lib.guid, &cb, &lib.resource_uri(false));
    assert!(!c.is_null(), "{:?}", take_log(cb.env));
    let ins: Vec<u32> = inputs.iter().map(|n| lib.vr(n)).collect();
    let outs: Vec<u32> = outputs.iter().map(|n| lib.vr(n)).collect();
    let mut values = vec![0.0; ins.len()];
    let mut read = vec![0.0; outs.len()];
    let b = &lib.binding;
    // SAFETY: a live instance of this library; arrays as long as their counts.
    unsafe {
        assert_eq!(b.fmi2SetupExperiment(c, 0, 0.0, 0.0, 0, 0.0), OK);
        for (name, value) in integers {
            assert_eq!(b.fmi2SetInteger(c, [lib.vr(name)].as_ptr(), 1, [*value].as_ptr()), OK, "{name}");
        }
        assert_eq!(b.fmi2EnterInitializationMode(c), OK);
        assert_eq!(b.fmi2ExitInitializationMode(c), OK);
        let grown = growth(|k| {
            values.iter_mut().for_each(|v| *v = input(k));
            assert_eq!(b.fmi2SetReal(c, ins.as_ptr(), ins.len(), values.as_ptr()), OK, "step {k}");
            assert_eq!(b.fmi2DoStep(c, f64::from(k) * h_s, h_s, 1), OK, "step {k}: {:?}", take_log(cb.env));
            assert_eq!(b.fmi2GetReal(c, outs.as_ptr(), outs.len(), read.as_mut_ptr()), OK, "step {k}");
            assert!(read.iter().all(|v| v.is_finite()), "step {k}: {read:?}");
        });
        assert_eq!(b.fmi2Terminate(c), OK);
        b.fmi2FreeInstance(c);
        let _ = take_log(cb.env);
        grown
    }
}

/// The controller through FMI 3.0's C API, as [`soak`] does through FMI
/// 2.0's (the estimator set as an Int64, as FMI 3.0 sets enumerations).
fn soak3(fmu: &std::path::Path, inputs: &[&str], outputs: &[&str], h_s: f64, input: fn(u32) -> f64) -> i64 {
    let lib = fmi3::Library::open(fmu, "soak-controller3");
    let cb = Callbacks::new();
    let c = lib.instantiate("soak3", cb.env);
    assert!(!c.is_null(), "{:?}", take_log(cb.env));
    let ins: Vec<u32> = inputs.iter().map(|n| lib.vr(n)).collect();
    let outs: Vec<u32> = outputs.iter().map(|n| lib.vr(n)).collect();
    let (mut values, mut read) = (vec![0.0; ins.len()], vec![0.0; outs.len()]);
    let b = &lib.binding;
    // SAFETY: a live instance of this library; arrays as long as their counts.
    unsafe {
        assert_eq!(b.fmi3SetInt64(c, [lib.vr("estimator")].as_ptr(), 1, [1i64].as_ptr(), 1), OK);
        assert_eq!(b.fmi3EnterInitializationMode(c, false, 0.0, 0.0, false, 0.0), OK);
        assert_eq!(b.fmi3ExitInitializationMode(c), OK);
        let (n_in, n_out) = (ins.len(), outs.len());
        let grown = growth(|k| {
            values.iter_mut().for_each(|v| *v = input(k));
            assert_eq!(b.fmi3SetFloat64(c, ins.as_ptr(), n_in, values.as_ptr(), n_in), OK, "step {k}");
            let (mut e, mut t, mut r, mut l) = (false, false, false, 0.0);
            let t_s = f64::from(k) * h_s;
            let stepped = b.fmi3DoStep(c, t_s, h_s, true, &mut e, &mut t, &mut r, &mut l);
            assert_eq!(stepped, OK, "step {k}: {:?}", take_log(cb.env));
            assert_eq!(b.fmi3GetFloat64(c, outs.as_ptr(), n_out, read.as_mut_ptr(), n_out), OK, "step {k}");
            assert!(read.iter().all(|v| v.is_finite()), "step {k}: {read:?}");
        });
        assert_eq!(b.fmi3Terminate(c), OK);
        b.fmi3FreeInstance(c);
        let _ = take_log(cb.env);
        grown
    }
}

#[test]
fn a_million_steps_of_the_controller_and_of_bear_plant_keep_memory_flat() {
    // The controller open loop on a slow swing: with the raw estimator,
    // whose command stays bounded on measurements it does not move (a KF's
    // would diverge, see `bench fmu-step`).
    let controller = soak(
        &built_fmu(),
        "soak-controller",
        &[("estimator", 1)],
        &["x_cm_meas_m", "x_cm_dot_meas_m_per_s", "x_zmp_meas_m"],
        &["u_m_per_s", "x_cm_est_m"],
        0.01,
        |k| 0.01 * (f64::from(k) * 1e-3).sin(),
    );
    // BearPlant at its own 1-ms step, its treads commanded to and fro gently
    // (the body falls and rests on its stops; memory is the question).
    let bear =
        testbed::packaging::build(testbed::packaging::FmuKind::BearPlant, testbed::packaging::FmiVersion::V2, true)
            .unwrap_or_else(|e| panic!("{e}"));
    let plant = soak(
        &bear,
        "soak-bear",
        &[],
        &["u_m_per_s", "disturbance_force_n"],
        &["x_cm_true_m", "x_zmp_true_m"],
        0.001,
        |k| 0.05 * (f64::from(k) * 1e-3).sin(),
    );
    let controller3 = soak3(
        &built_fmu3(),
        &["x_cm_meas_m", "x_cm_dot_meas_m_per_s", "x_zmp_meas_m"],
        &["u_m_per_s", "x_cm_est_m"],
        0.01,
        |k| 0.01 * (f64::from(k) * 1e-3).sin(),
    );
    eprintln!(
        "resident growth after the warm-up: controller {controller} B, BearPlant {plant} B, controller (FMI 3.0) \
         {controller3} B"
    );
    const MIB: i64 = 1 << 20;
    assert!(controller <= MIB, "the controller's process grew by {controller} bytes over 9·10⁵ steps");
    assert!(plant <= MIB, "BearPlant's process grew by {plant} bytes over 9·10⁵ steps");
    assert!(controller3 <= MIB, "the FMI 3.0 controller's process grew by {controller3} bytes over 9·10⁵ steps");
}
