//! The FMI 3.0 C API on the PassThrough and BalanceController models,
//! through the same generic functions their libraries export: the life
//! cycle, `fmi3DoStep`'s output arguments, `time`, and what FMI 3.0 has the
//! FMU refuse, each with the reason it logs.

use std::ffi::{CStr, CString, c_void};
use std::sync::Mutex;

use super::exports as x;
use super::ffi::*;
use super::state_machine::Function as F;
use crate::balance::BalanceControllerModel as B;
use crate::fmi2::{Fmi2Model, guid};
use crate::passthrough::PassThroughModel as P;

/// What the FMU logged, kept per test (the environment is the sink).
#[derive(Default)]
struct Log(Mutex<Vec<(fmi3Status, String, String)>>);

unsafe extern "C" fn logger(
    env: fmi3InstanceEnvironment,
    status: fmi3Status,
    category: fmi3String,
    message: fmi3String,
) {
    let text = |p: fmi3String| unsafe { CStr::from_ptr(p) }.to_string_lossy().into_owned();
    let log = unsafe { &*(env as *const Log) };
    log.0.lock().unwrap().push((status, text(category), text(message)));
}

impl Log {
    fn env(&self) -> fmi3InstanceEnvironment {
        self as *const Log as *mut c_void
    }

    fn last(&self) -> String {
        self.0.lock().unwrap().last().map(|(_, _, m)| m.clone()).unwrap_or_default()
    }
}

fn vr<M: Fmi2Model>(name: &str) -> u32 {
    M::variables().iter().position(|v| v.name == name).unwrap_or_else(|| panic!("no variable {name}")) as u32
}

/// A co-simulation instance of `M` logging into `log`, or NULL.
unsafe fn instantiate<M: Fmi2Model>(log: &Log, token: &str, event_mode_used: bool, n_required: usize) -> fmi3Instance {
    let name = CString::new("three").unwrap();
    let token = CString::new(token).unwrap();
    let required = [0u32];
    unsafe {
        x::instantiate_co_simulation::<M>(
            name.as_ptr(),
            token.as_ptr(),
            c"/tmp/resources/".as_ptr(),
            false,
            false,
            event_mode_used,
            false,
            required.as_ptr(),
            n_required,
            log.env(),
            Some(logger),
            None,
        )
    }
}

#[test]
fn an_instance_steps_and_answers_the_step_flags_and_the_time() {
    let log = Log::default();
    let (input, output) = (vr::<P>("x_cm_meas_m"), vr::<P>("u_m_per_s"));
    let time = super::time_value_reference::<P>();
    unsafe {
        let c = instantiate::<P>(&log, &guid::<P>(), false, 0);
        assert!(!c.is_null(), "{}", log.last());
        // Instantiated: a get reads the start values (FMI 3.0 §3.2.2).
        let mut v = [f64::NAN; 2];
        assert_eq!(x::get_float64::<P>(c, [input, time].as_ptr(), 2, v.as_mut_ptr(), 2), fmi3OK, "{}", log.last());
        assert_eq!(v, [0.0, 0.0]);
        assert_eq!(x::enter_initialization_mode::<P>(c, 0.5), fmi3OK);
        assert_eq!(x::set_float64::<P>(c, &input, 1, &0.25, 1), fmi3OK);
        assert_eq!(x::exit_initialization_mode::<P>(c), fmi3OK);
        // The flags are written, whatever they held.
        let (mut event, mut terminate, mut early, mut last) = (true, true, true, f64::NAN);
        assert_eq!(x::do_step::<P>(c, 0.5, 0.1, &mut event, &mut terminate, &mut early, &mut last), fmi3OK);
        assert_eq!((event, terminate, early, last), (false, false, false, 0.6));
        let mut out = [0.0; 2];
        assert_eq!(x::get_float64::<P>(c, [output, time].as_ptr(), 2, out.as_mut_ptr(), 2), fmi3OK);
        assert_eq!(out, [0.25, 0.6], "PassThrough copies x_cm into u; time is where the step ended");
        assert_eq!(x::terminate::<P>(c), fmi3OK);
        assert_eq!(x::get_float64::<P>(c, &output, 1, out.as_mut_ptr(), 1), fmi3OK, "final values stay readable");
        x::free_instance::<P>(c);
    }
}

#[test]
fn what_fmi3_has_the_fmu_refuse_is_refused_with_its_reason() {
    let log = Log::default();
    unsafe {
        assert!(instantiate::<P>(&log, "{not ours}", false, 0).is_null());
        assert!(log.last().contains("instantiationToken {not ours} does not match this binary's"), "{}", log.last());
        assert!(instantiate::<P>(&log, &guid::<P>(), true, 0).is_null());
        assert_eq!(log.last(), "fmi3InstantiateCoSimulation: eventModeUsed is true, but hasEventMode is false");
        assert!(instantiate::<P>(&log, &guid::<P>(), false, 1).is_null());
        assert!(log.last().contains("requiredIntermediateVariables is not empty"), "{}", log.last());
        let name = CString::new("me").unwrap();
        assert!(
            x::instantiate_other::<P>(F::InstantiateModelExchange, name.as_ptr(), log.env(), Some(logger)).is_null()
        );
        assert_eq!(log.last(), "fmi3InstantiateModelExchange: PassThrough supports co-simulation only");

        let c = instantiate::<P>(&log, &guid::<P>(), false, 0);
        let input = vr::<P>("x_cm_meas_m");
        let time = super::time_value_reference::<P>();
        // Scalars only: nValues must match the references.
        assert_eq!(x::set_float64::<P>(c, &input, 1, [1.0, 2.0].as_ptr(), 2), fmi3Error);
        assert_eq!(log.last(), "fmi3SetFloat64: nValues = 2, but the 1 value references name 1 scalar variables");
        // An error leaves the instance in Terminated (FMI 3.0 §3.2): even
        // a legal call is refused until a reset.
        assert_eq!(x::enter_initialization_mode::<P>(c, 0.0), fmi3Error);
        assert_eq!(
            log.last(),
            "fmi3EnterInitializationMode is not allowed in state `Terminated`; allowed in: Instantiated"
        );
        assert_eq!(x::reset::<P>(c), fmi3OK);
        assert_eq!(x::set_float64::<P>(c, &time, 1, &1.0, 1), fmi3Error);
        assert!(log.last().contains("is `time`, the independent variable"), "{}", log.last());
        assert_eq!(x::reset::<P>(c), fmi3OK);
        assert_eq!(x::none_of_type::<P>(c, F::GetInt8, "Int8", &input, 1), fmi3Error);
        assert!(log.last().contains("is `x_cm_meas_m`, a Float64 variable, not Int8"), "{}", log.last());
        assert_eq!(x::reset::<P>(c), fmi3OK);
        assert_eq!(x::unsupported::<P>(c, F::EnterEventMode, super::exports::why::NO_EVENT_MODE), fmi3Error);
        assert_eq!(
            log.last(),
            "fmi3EnterEventMode is not supported: hasEventMode is false: co-simulation without event mode; \
             besides, fmi3EnterEventMode is not allowed in state `Instantiated`; allowed in: Step Mode"
        );
        assert_eq!(x::reset::<P>(c), fmi3OK);
        let (mut e, mut t, mut r, mut l) = (false, false, false, 0.0);
        assert_eq!(x::do_step::<P>(c, 0.0, 0.1, &mut e, &mut t, &mut r, &mut l), fmi3Error);
        assert_eq!(log.last(), "fmi3DoStep is not allowed in state `Instantiated`; allowed in: Step Mode");
        x::free_instance::<P>(c);
    }
}

#[test]
fn enumerations_are_int64_and_a_step_failure_names_fmi3() {
    let log = Log::default();
    let estimator = vr::<B>("estimator");
    unsafe {
        let c = instantiate::<B>(&log, &guid::<B>(), false, 0);
        let mut kind = [-1i64];
        assert_eq!(x::get_integer::<B, i64>(c, F::GetInt64, "Int64", &estimator, 1, kind.as_mut_ptr(), 1), fmi3OK);
        assert_eq!(kind[0], 2, "steady_state_kf, the default");
        assert_eq!(x::set_integer::<B, i64>(c, F::SetInt64, "Int64", &estimator, 1, &1, 1), fmi3OK, "raw");
        assert_eq!(x::set_integer::<B, i64>(c, F::SetInt64, "Int64", &estimator, 1, &(1 << 40), 1), fmi3Error);
        assert!(
            log.last().contains("fmi3SetInt64: `estimator` = 1099511627776 is not a EstimatorKind"),
            "{}",
            log.last()
        );
        assert_eq!(x::reset::<B>(c), fmi3OK);
        assert_eq!(x::set_integer::<B, i32>(c, F::SetInt32, "Int32", &estimator, 1, &1, 1), fmi3Error);
        assert!(log.last().contains("a Int64 variable, not Int32"), "{}", log.last());
        assert_eq!(x::reset::<B>(c), fmi3OK);
        assert_eq!(x::enter_initialization_mode::<B>(c, 0.0), fmi3OK);
        assert_eq!(x::exit_initialization_mode::<B>(c), fmi3OK);
        let (mut e, mut t, mut r, mut l) = (false, false, false, 0.0);
        assert_eq!(x::do_step::<B>(c, 0.0, 0.0, &mut e, &mut t, &mut r, &mut l), fmi3Error);
        assert_eq!(log.last(), "fmi3DoStep: communicationStepSize = 0 must be finite and > 0");
        x::free_instance::<B>(c);
    }
}

#[test]
fn booleans_are_written_as_bytes_and_states_belong_to_their_instance() {
    let log = Log::default();
    let flag = vr::<B>("measure_velocity");
    unsafe {
        let a = instantiate::<B>(&log, &guid::<B>(), false, 0);
        let b = instantiate::<B>(&log, &guid::<B>(), false, 0);
        // A master's buffer holding no valid bool before the call.
        let mut out = [7u8];
        assert_eq!(x::get_boolean::<B>(a, &flag, 1, out.as_mut_ptr().cast(), 1), fmi3OK, "{}", log.last());
        assert_eq!(out, [1], "measure_velocity starts true, written as the byte 1");
        let mut state: fmi3FMUState = std::ptr::null_mut();
        assert_eq!(x::get_fmu_state::<B>(a, &mut state), fmi3OK);
        // Another instance of the same model may not use or free it.
        assert_eq!(x::set_fmu_state::<B>(b, state), fmi3Error);
        assert_eq!(log.last(), "fmi3SetFMUState: the FMU state was not made by this FMU, or was freed");
        assert_eq!(x::reset::<B>(b), fmi3OK);
        let mut theirs = state;
        assert_eq!(x::free_fmu_state::<B>(b, &mut theirs), fmi3Error);
        assert_eq!(x::set_fmu_state::<B>(a, state), fmi3OK, "still its own instance's");
        // Freeing the instance frees the state it saved: nothing of either
        // is live after.
        x::free_instance::<B>(a);
        assert!(!crate::fmi2::live::contains::<B>(state, crate::fmi2::live::Kind::State, std::ptr::null()));
        assert_eq!(x::set_fmu_state::<B>(a, state), fmi3Error, "a freed instance is refused unread");
        x::free_instance::<B>(a);
        x::free_instance::<B>(b);
    }
}
