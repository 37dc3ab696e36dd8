//! The FMI 3.0 C API, generic over the model, on the instance the FMI 2.0
//! plumbing defines: the model, its variable table, the instance and its
//! FMU states are shared; what differs is the functions' signatures, the
//! state machine's table ([`super::state_machine`]) and the names in the
//! messages. [`fmi3_exports!`] stamps out the 75 `extern "C"` symbols.
//!
//! This FMU declares none of FMI 3.0's optional capabilities (event mode,
//! early return, intermediate update, clocks, directional derivatives,
//! Model Exchange, Scheduled Execution), so most of the 75 refuse with the
//! capability named ([`unsupported`]); those that remain are the
//! co-simulation life cycle, the Float64, Int32, Int64 (enumerations) and
//! Boolean getters and setters, and FMU states.

use std::ffi::{c_char, c_void};
use std::panic::{AssertUnwindSafe, catch_unwind};

use super::ffi::*;
use super::state_machine::{Function, check};
use crate::fmi2::boundary::{self, run, slice, slice_mut, text};
use crate::fmi2::error::{CallError, InstantiateError};
use crate::fmi2::instance::{CallResult, Inner, Instance, resource_path};
use crate::fmi2::live::{self, Kind};
use crate::fmi2::logging::{Callback, Logger};
use crate::fmi2::saved;
use crate::fmi2::{Fmi2Model, Phase, description};

const OK: fmi3Status = fmi3OK;

/// Runs `function`'s body on the instance behind `c` if the FMI 3.0 table
/// allows it in the instance's state.
///
/// # Safety
/// `c` is NULL or a live instance of ours (FMI's requirement on the master).
unsafe fn call<M: Fmi2Model>(
    c: fmi3Instance,
    function: Function,
    f: impl FnOnce(&mut Inner<M>) -> CallResult<fmi3Status>,
) -> fmi3Status {
    // SAFETY: forwarded contract.
    unsafe {
        run::<M>(c, function.into(), |i| {
            let served = check(function, i.core.phase).map_err(CallError::from).and_then(|()| f(i));
            terminate_on_error(i, served)
        })
    }
}

/// FMI 3.0 §3.2 ("Super State: FMU State Settable"): a call that returns
/// `fmi3Error` leaves the instance in Terminated, whatever it was asked;
/// from there the master resets, restores a state or frees it. The
/// plumbing's error phase is Terminated in FMI 3.0's terms.
fn terminate_on_error<M: Fmi2Model>(i: &mut Inner<M>, served: CallResult<fmi3Status>) -> CallResult<fmi3Status> {
    if served.is_err() {
        i.core.phase = Phase::Error;
    }
    served
}

/// FMI 3.0 passes a value count beside the references, for arrays; every
/// variable here is a scalar, so the two must agree.
fn scalars(function: Function, n_refs: usize, n_values: usize) -> CallResult {
    if n_refs == n_values { Ok(()) } else { Err(CallError::ValueCount { function: function.into(), n_values, n_refs }) }
}

pub fn get_version() -> *const c_char {
    c"3.0".as_ptr()
}

/// # Safety
/// FMI 3.0's contract on `fmi3InstantiateCoSimulation`'s arguments.
#[allow(clippy::too_many_arguments)]
pub unsafe fn instantiate_co_simulation<M: Fmi2Model>(
    instance_name: fmi3String,
    instantiation_token: fmi3String,
    resource_path_arg: fmi3String,
    _visible: fmi3Boolean,
    logging_on: fmi3Boolean,
    event_mode_used: fmi3Boolean,
    _early_return_allowed: fmi3Boolean,
    _required_intermediate_variables: *const fmi3ValueReference,
    n_required_intermediate_variables: usize,
    instance_environment: fmi3InstanceEnvironment,
    log_message: fmi3LogMessageCallback,
    _intermediate_update: fmi3IntermediateUpdateCallback,
) -> fmi3Instance {
    let built = catch_unwind(AssertUnwindSafe(|| {
        // SAFETY: FMI strings are NUL-terminated or NULL.
        let name = unsafe { text(instance_name) };
        let logger = Logger::new(Callback::Fmi3(log_message), instance_environment, name.unwrap_or("?"), logging_on);
        let refuse = |error: InstantiateError| {
            logger.error(&CallError::Instantiate { function: Function::InstantiateCoSimulation.into(), error });
            std::ptr::null_mut()
        };
        if name.is_none_or(str::is_empty) {
            return refuse(InstantiateError::NoInstanceName);
        }
        // The modelDescription says hasEventMode="false" and declares no
        // variable for intermediate update: a master asking for either
        // has misread it (FMI 3.0 §4.3.1 has the FMU refuse).
        if event_mode_used {
            return refuse(InstantiateError::Capability { what: "eventModeUsed is true, but hasEventMode is false" });
        }
        if n_required_intermediate_variables > 0 {
            return refuse(InstantiateError::Capability {
                what: "requiredIntermediateVariables is not empty, but no variable has intermediateUpdate",
            });
        }
        let token = description::guid::<M>();
        // SAFETY: as above.
        match unsafe { text(instantiation_token) } {
            Some(g) if g == token => {}
            given => {
                return refuse(InstantiateError::GuidMismatch {
                    what: "instantiationToken",
                    given: given.map(str::to_string),
                    ours: token,
                });
            }
        }
        // SAFETY: as above.
        let resources = match resource_path(unsafe { text(resource_path_arg) }) {
            Ok(r) => r,
            Err(e) => return refuse(e),
        };
        let inst = Box::new(Instance::<M>::new(logger, token, resources));
        inst.lock().event("instantiated");
        let c = Box::into_raw(inst) as fmi3Instance;
        live::add::<M>(c, Kind::Instance, std::ptr::null());
        c
    }));
    built.unwrap_or(std::ptr::null_mut())
}

/// `fmi3InstantiateModelExchange` and `fmi3InstantiateScheduledExecution`:
/// this FMU is co-simulation only. Says so through the master's logger.
///
/// # Safety
/// FMI 3.0's contract on the arguments.
pub unsafe fn instantiate_other<M: Fmi2Model>(
    function: Function,
    instance_name: fmi3String,
    instance_environment: fmi3InstanceEnvironment,
    log_message: fmi3LogMessageCallback,
) -> fmi3Instance {
    let _ = catch_unwind(AssertUnwindSafe(|| {
        // SAFETY: FMI strings are NUL-terminated or NULL.
        let name = unsafe { text(instance_name) }.unwrap_or("?");
        let logger = Logger::new(Callback::Fmi3(log_message), instance_environment, name, false);
        let error = InstantiateError::CoSimulationOnly { model_identifier: M::info().model_identifier };
        logger.error(&CallError::Instantiate { function: function.into(), error });
    }));
    std::ptr::null_mut()
}

/// # Safety
/// `c` is NULL or a live instance; it is invalid afterwards.
pub unsafe fn free_instance<M: Fmi2Model>(c: fmi3Instance) {
    // SAFETY: forwarded contract.
    unsafe { boundary::free_instance::<M>(c, |phase| Ok(check(Function::FreeInstance, phase)?)) }
}

/// # Safety
/// FMI 3.0's contract on the arguments.
pub unsafe fn set_debug_logging<M: Fmi2Model>(
    c: fmi3Instance,
    logging_on: fmi3Boolean,
    n: usize,
    categories: *const fmi3String,
) -> fmi3Status {
    // SAFETY: forwarded contract.
    unsafe {
        call::<M>(c, Function::SetDebugLogging, |i| {
            let cats = slice(categories, n, "categories")?;
            Ok(i.set_debug_logging(logging_on, cats, Function::SetDebugLogging.name()))
        })
    }
}

/// `fmi3EnterInitializationMode` takes what `fmi2SetupExperiment` did.
///
/// # Safety
/// `c` is NULL or a live instance.
pub unsafe fn enter_initialization_mode<M: Fmi2Model>(c: fmi3Instance, start_time: fmi3Float64) -> fmi3Status {
    let function = Function::EnterInitializationMode;
    // SAFETY: forwarded contract.
    unsafe {
        call::<M>(c, function, |i| {
            i.setup_experiment(function.into(), start_time)?;
            i.enter_initialization().map(|_| OK)
        })
    }
}

/// Without event mode, co-simulation goes on in step mode (FMI 3.0 §4.2).
///
/// # Safety
/// `c` is NULL or a live instance.
pub unsafe fn exit_initialization_mode<M: Fmi2Model>(c: fmi3Instance) -> fmi3Status {
    let function = Function::ExitInitializationMode;
    // SAFETY: forwarded contract.
    unsafe { call::<M>(c, function, |i| i.exit_initialization(function.into()).map(|_| OK)) }
}

/// # Safety
/// `c` is NULL or a live instance.
pub unsafe fn terminate<M: Fmi2Model>(c: fmi3Instance) -> fmi3Status {
    // SAFETY: forwarded contract.
    unsafe { call::<M>(c, Function::Terminate, |i| i.terminate().map(|_| OK)) }
}

/// # Safety
/// `c` is NULL or a live instance.
pub unsafe fn reset<M: Fmi2Model>(c: fmi3Instance) -> fmi3Status {
    // SAFETY: forwarded contract.
    unsafe {
        call::<M>(c, Function::Reset, |i| {
            i.reset();
            Ok(OK)
        })
    }
}

/// # Safety
/// FMI 3.0's contract on the arguments.
pub unsafe fn get_float64<M: Fmi2Model>(
    c: fmi3Instance,
    vr: *const fmi3ValueReference,
    nvr: usize,
    values: *mut fmi3Float64,
    n_values: usize,
) -> fmi3Status {
    let function = Function::GetFloat64;
    // SAFETY: forwarded contract.
    unsafe {
        call::<M>(c, function, |i| {
            scalars(function, nvr, n_values)?;
            i.get_real(function.into(), slice(vr, nvr, "valueReferences")?, slice_mut(values, nvr, "values")?)
                .map(|_| OK)
        })
    }
}

/// `fmi3GetInt32` (Int32 variables) and `fmi3GetInt64` (enumerations).
///
/// # Safety
/// FMI 3.0's contract on the arguments.
pub unsafe fn get_integer<M: Fmi2Model, T: From<i32>>(
    c: fmi3Instance,
    function: Function,
    want: &'static str,
    vr: *const fmi3ValueReference,
    nvr: usize,
    values: *mut T,
    n_values: usize,
) -> fmi3Status {
    // SAFETY: forwarded contract.
    unsafe {
        call::<M>(c, function, |i| {
            scalars(function, nvr, n_values)?;
            let out = slice_mut(values, nvr, "values")?;
            i.get_integer(function.into(), want, slice(vr, nvr, "valueReferences")?, out).map(|_| OK)
        })
    }
}

/// # Safety
/// FMI 3.0's contract on the arguments.
pub unsafe fn get_boolean<M: Fmi2Model>(
    c: fmi3Instance,
    vr: *const fmi3ValueReference,
    nvr: usize,
    values: *mut fmi3Boolean,
    n_values: usize,
) -> fmi3Status {
    let function = Function::GetBoolean;
    // SAFETY: forwarded contract.
    unsafe {
        call::<M>(c, function, |i| {
            scalars(function, nvr, n_values)?;
            // Written as bytes: the master's buffer need not hold valid
            // `bool`s before the call.
            let out = slice_mut(values.cast::<u8>(), nvr, "values")?;
            let mut read = vec![false; nvr];
            i.get_boolean(function.into(), slice(vr, nvr, "valueReferences")?, &mut read)?;
            for (o, v) in out.iter_mut().zip(read) {
                *o = u8::from(v);
            }
            Ok(OK)
        })
    }
}

/// # Safety
/// FMI 3.0's contract on the arguments.
pub unsafe fn set_float64<M: Fmi2Model>(
    c: fmi3Instance,
    vr: *const fmi3ValueReference,
    nvr: usize,
    values: *const fmi3Float64,
    n_values: usize,
) -> fmi3Status {
    let function = Function::SetFloat64;
    // SAFETY: forwarded contract.
    unsafe {
        call::<M>(c, function, |i| {
            scalars(function, nvr, n_values)?;
            i.set_real(function.into(), slice(vr, nvr, "valueReferences")?, slice(values, nvr, "values")?).map(|_| OK)
        })
    }
}

/// `fmi3SetInt32` (Int32 variables) and `fmi3SetInt64` (enumerations).
///
/// # Safety
/// FMI 3.0's contract on the arguments.
pub unsafe fn set_integer<M: Fmi2Model, T: Copy + Into<i64>>(
    c: fmi3Instance,
    function: Function,
    want: &'static str,
    vr: *const fmi3ValueReference,
    nvr: usize,
    values: *const T,
    n_values: usize,
) -> fmi3Status {
    // SAFETY: forwarded contract.
    unsafe {
        call::<M>(c, function, |i| {
            scalars(function, nvr, n_values)?;
            let values = slice(values, nvr, "values")?;
            i.set_integer(function.into(), want, slice(vr, nvr, "valueReferences")?, values).map(|_| OK)
        })
    }
}

/// # Safety
/// FMI 3.0's contract on the arguments.
pub unsafe fn set_boolean<M: Fmi2Model>(
    c: fmi3Instance,
    vr: *const fmi3ValueReference,
    nvr: usize,
    values: *const fmi3Boolean,
    n_values: usize,
) -> fmi3Status {
    let function = Function::SetBoolean;
    // SAFETY: forwarded contract.
    unsafe {
        call::<M>(c, function, |i| {
            scalars(function, nvr, n_values)?;
            // Read as bytes: a master's byte other than 0 or 1 is true, not
            // undefined behaviour.
            let values: Vec<bool> = slice(values.cast::<u8>(), nvr, "values")?.iter().map(|&b| b != 0).collect();
            i.set_boolean(function.into(), slice(vr, nvr, "valueReferences")?, &values).map(|_| OK)
        })
    }
}

/// A getter or setter of a type this FMU has no variables of (Float32, the
/// other integers, String, Binary, Clock): an empty call succeeds where the
/// table allows it, any value reference is refused.
///
/// # Safety
/// FMI 3.0's contract on the arguments.
pub unsafe fn none_of_type<M: Fmi2Model>(
    c: fmi3Instance,
    function: Function,
    want: &'static str,
    vr: *const fmi3ValueReference,
    nvr: usize,
) -> fmi3Status {
    // SAFETY: forwarded contract.
    unsafe {
        call::<M>(c, function, |i| {
            i.none_of_type(function.into(), want, slice(vr, nvr, "valueReferences")?).map(|_| OK)
        })
    }
}

/// One communication step. The FMU never asks for event handling, never
/// ends the simulation and never returns early, and says so in the output
/// arguments; `lastSuccessfulTime` is where the step ended (FMI 3.0 §4.2.1).
///
/// # Safety
/// FMI 3.0's contract on the arguments.
#[allow(clippy::too_many_arguments)]
pub unsafe fn do_step<M: Fmi2Model>(
    c: fmi3Instance,
    t: fmi3Float64,
    h: fmi3Float64,
    event_handling_needed: *mut fmi3Boolean,
    terminate_simulation: *mut fmi3Boolean,
    early_return: *mut fmi3Boolean,
    last_successful_time: *mut fmi3Float64,
) -> fmi3Status {
    let function = Function::DoStep;
    // SAFETY: forwarded contract.
    unsafe {
        call::<M>(c, function, |i| {
            for (p, what) in [
                (event_handling_needed.cast::<c_void>(), "eventHandlingNeeded"),
                (terminate_simulation.cast(), "terminateSimulation"),
                (early_return.cast(), "earlyReturn"),
                (last_successful_time.cast(), "lastSuccessfulTime"),
            ] {
                if p.is_null() {
                    return Err(CallError::NullArgument { function: function.into(), what });
                }
            }
            *event_handling_needed = false;
            *terminate_simulation = false;
            *early_return = false;
            let stepped = i.do_step(function.into(), t, h);
            *last_successful_time = i.core.time_s;
            stepped.map(|_| OK)
        })
    }
}

/// A capability this FMU does not declare: named first, the table's
/// verdict after it when it objects too (as `fmi2::exports::unsupported`).
///
/// # Safety
/// `c` is NULL or a live instance.
pub unsafe fn unsupported<M: Fmi2Model>(c: fmi3Instance, function: Function, why: &'static str) -> fmi3Status {
    // SAFETY: forwarded contract.
    unsafe {
        run::<M>(c, function.into(), |i| {
            let also = check(function, i.core.phase).err().map(|e| e.to_string());
            terminate_on_error(i, Err(CallError::Unsupported { function: function.into(), why, also }))
        })
    }
}

/// # Safety
/// FMI 3.0's contract on the arguments.
pub unsafe fn get_fmu_state<M: Fmi2Model>(c: fmi3Instance, state: *mut fmi3FMUState) -> fmi3Status {
    let function = Function::GetFMUState;
    // SAFETY: forwarded contract.
    unsafe { call::<M>(c, function, |i| saved::get(i, function.into(), state).map(|_| OK)) }
}

/// # Safety
/// FMI 3.0's contract on the arguments.
pub unsafe fn set_fmu_state<M: Fmi2Model>(c: fmi3Instance, state: fmi3FMUState) -> fmi3Status {
    let function = Function::SetFMUState;
    // SAFETY: forwarded contract.
    unsafe { call::<M>(c, function, |i| saved::set(i, function.into(), state).map(|_| OK)) }
}

/// # Safety
/// FMI 3.0's contract on the arguments.
pub unsafe fn free_fmu_state<M: Fmi2Model>(c: fmi3Instance, state: *mut fmi3FMUState) -> fmi3Status {
    let function = Function::FreeFMUState;
    // SAFETY: forwarded contract.
    unsafe { call::<M>(c, function, |i| saved::free::<M>(i, function.into(), state).map(|_| OK)) }
}

/// # Safety
/// FMI 3.0's contract on the arguments.
pub unsafe fn serialized_fmu_state_size<M: Fmi2Model>(
    c: fmi3Instance,
    state: fmi3FMUState,
    size: *mut usize,
) -> fmi3Status {
    let function = Function::SerializedFMUStateSize;
    // SAFETY: forwarded contract.
    unsafe { call::<M>(c, function, |i| saved::size(i, function.into(), state, size).map(|_| OK)) }
}

/// # Safety
/// FMI 3.0's contract on the arguments.
pub unsafe fn serialize_fmu_state<M: Fmi2Model>(
    c: fmi3Instance,
    state: fmi3FMUState,
    buffer: *mut fmi3Byte,
    size: usize,
) -> fmi3Status {
    let function = Function::SerializeFMUState;
    // SAFETY: forwarded contract.
    unsafe { call::<M>(c, function, |i| saved::serialize(i, function.into(), state, buffer, size).map(|_| OK)) }
}

/// # Safety
/// FMI 3.0's contract on the arguments.
pub unsafe fn deserialize_fmu_state<M: Fmi2Model>(
    c: fmi3Instance,
    buffer: *const fmi3Byte,
    size: usize,
    state: *mut fmi3FMUState,
) -> fmi3Status {
    let function = Function::DeserializeFMUState;
    // SAFETY: forwarded contract.
    unsafe { call::<M>(c, function, |i| saved::deserialize(i, function.into(), buffer, size, state).map(|_| OK)) }
}

/// Why each capability-gated function is refused, in one place.
pub mod why {
    pub const NO_EVENT_MODE: &str = "hasEventMode is false: co-simulation without event mode";
    pub const NO_CLOCKS: &str = "this FMU declares no clocks";
    pub const NO_DERIVATIVES: &str = "providesDirectionalDerivatives and providesAdjointDerivatives are false";
    pub const NO_OUTPUT_DERIVATIVES: &str = "maxOutputDerivativeOrder is 0";
    pub const NO_DEPENDENCIES: &str = "providesPerElementDependencies is false";
    pub const NO_STRUCTURAL_PARAMETERS: &str = "this FMU has no structural parameters";
    pub const NOT_MODEL_EXCHANGE: &str = "this FMU is co-simulation only";
    pub const NOT_SCHEDULED_EXECUTION: &str = "this FMU is co-simulation only";
}

/// Exports the 75 FMI 3.0 functions for model `$model`.
///
/// Invoke once, beside [`crate::fmi2_exports!`], in the `cdylib` crate named
/// after the model identifier. `tests::abi3` checks each symbol against the
/// FMI 3.0 header's function type.
#[macro_export]
macro_rules! fmi3_exports {
    ($model:ty) => {
        mod fmi3_c_api {
            #![allow(non_snake_case, clippy::missing_safety_doc, clippy::too_many_arguments)]
            #[allow(unused_imports)]
            use super::*;
            use ::std::ffi::c_char;
            use $crate::fmi3::exports as x;
            use $crate::fmi3::exports::why;
            use $crate::fmi3::ffi::*;
            use $crate::fmi3::state_machine::Function as F;
            type M = $model;

            /// A getter or setter of a type this FMU has no variables of.
            macro_rules! none_of_type {
                ($name:ident, $function:ident, $type_name:literal, $value:ty) => {
                    #[unsafe(no_mangle)]
                    pub unsafe extern "C" fn $name(
                        c: fmi3Instance,
                        vr: *const fmi3ValueReference,
                        nvr: usize,
                        _values: $value,
                        _n: usize,
                    ) -> fmi3Status {
                        unsafe { x::none_of_type::<M>(c, F::$function, $type_name, vr, nvr) }
                    }
                };
            }

            #[unsafe(no_mangle)]
            pub extern "C" fn fmi3GetVersion() -> *const c_char {
                x::get_version()
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3SetDebugLogging(
                c: fmi3Instance,
                on: fmi3Boolean,
                n: usize,
                cats: *const fmi3String,
            ) -> fmi3Status {
                unsafe { x::set_debug_logging::<M>(c, on, n, cats) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3InstantiateModelExchange(
                name: fmi3String,
                _token: fmi3String,
                _resources: fmi3String,
                _visible: fmi3Boolean,
                _logging_on: fmi3Boolean,
                env: fmi3InstanceEnvironment,
                log: fmi3LogMessageCallback,
            ) -> fmi3Instance {
                unsafe { x::instantiate_other::<M>(F::InstantiateModelExchange, name, env, log) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3InstantiateCoSimulation(
                name: fmi3String,
                token: fmi3String,
                resources: fmi3String,
                visible: fmi3Boolean,
                logging_on: fmi3Boolean,
                event_mode_used: fmi3Boolean,
                early_return_allowed: fmi3Boolean,
                required: *const fmi3ValueReference,
                n_required: usize,
                env: fmi3InstanceEnvironment,
                log: fmi3LogMessageCallback,
                intermediate: fmi3IntermediateUpdateCallback,
            ) -> fmi3Instance {
                unsafe {
                    x::instantiate_co_simulation::<M>(
                        name,
                        token,
                        resources,
                        visible,
                        logging_on,
                        event_mode_used,
                        early_return_allowed,
                        required,
                        n_required,
                        env,
                        log,
                        intermediate,
                    )
                }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3InstantiateScheduledExecution(
                name: fmi3String,
                _token: fmi3String,
                _resources: fmi3String,
                _visible: fmi3Boolean,
                _logging_on: fmi3Boolean,
                env: fmi3InstanceEnvironment,
                log: fmi3LogMessageCallback,
                _clock_update: fmi3ClockUpdateCallback,
                _lock: fmi3LockPreemptionCallback,
                _unlock: fmi3UnlockPreemptionCallback,
            ) -> fmi3Instance {
                unsafe { x::instantiate_other::<M>(F::InstantiateScheduledExecution, name, env, log) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3FreeInstance(c: fmi3Instance) {
                unsafe { x::free_instance::<M>(c) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3EnterInitializationMode(
                c: fmi3Instance,
                _tolerance_defined: fmi3Boolean,
                _tolerance: fmi3Float64,
                start: fmi3Float64,
                _stop_defined: fmi3Boolean,
                _stop: fmi3Float64,
            ) -> fmi3Status {
                unsafe { x::enter_initialization_mode::<M>(c, start) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3ExitInitializationMode(c: fmi3Instance) -> fmi3Status {
                unsafe { x::exit_initialization_mode::<M>(c) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3EnterEventMode(c: fmi3Instance) -> fmi3Status {
                unsafe { x::unsupported::<M>(c, F::EnterEventMode, why::NO_EVENT_MODE) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3Terminate(c: fmi3Instance) -> fmi3Status {
                unsafe { x::terminate::<M>(c) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3Reset(c: fmi3Instance) -> fmi3Status {
                unsafe { x::reset::<M>(c) }
            }

            none_of_type!(fmi3GetFloat32, GetFloat32, "Float32", *mut fmi3Float32);
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3GetFloat64(
                c: fmi3Instance,
                vr: *const fmi3ValueReference,
                nvr: usize,
                v: *mut fmi3Float64,
                n: usize,
            ) -> fmi3Status {
                unsafe { x::get_float64::<M>(c, vr, nvr, v, n) }
            }
            none_of_type!(fmi3GetInt8, GetInt8, "Int8", *mut fmi3Int8);
            none_of_type!(fmi3GetUInt8, GetUInt8, "UInt8", *mut fmi3UInt8);
            none_of_type!(fmi3GetInt16, GetInt16, "Int16", *mut fmi3Int16);
            none_of_type!(fmi3GetUInt16, GetUInt16, "UInt16", *mut fmi3UInt16);
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3GetInt32(
                c: fmi3Instance,
                vr: *const fmi3ValueReference,
                nvr: usize,
                v: *mut fmi3Int32,
                n: usize,
            ) -> fmi3Status {
                unsafe { x::get_integer::<M, fmi3Int32>(c, F::GetInt32, "Int32", vr, nvr, v, n) }
            }
            none_of_type!(fmi3GetUInt32, GetUInt32, "UInt32", *mut fmi3UInt32);
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3GetInt64(
                c: fmi3Instance,
                vr: *const fmi3ValueReference,
                nvr: usize,
                v: *mut fmi3Int64,
                n: usize,
            ) -> fmi3Status {
                unsafe { x::get_integer::<M, fmi3Int64>(c, F::GetInt64, "Int64", vr, nvr, v, n) }
            }
            none_of_type!(fmi3GetUInt64, GetUInt64, "UInt64", *mut fmi3UInt64);
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3GetBoolean(
                c: fmi3Instance,
                vr: *const fmi3ValueReference,
                nvr: usize,
                v: *mut fmi3Boolean,
                n: usize,
            ) -> fmi3Status {
                unsafe { x::get_boolean::<M>(c, vr, nvr, v, n) }
            }
            none_of_type!(fmi3GetString, GetString, "String", *mut fmi3String);
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3GetBinary(
                c: fmi3Instance,
                vr: *const fmi3ValueReference,
                nvr: usize,
                _sizes: *mut usize,
                _v: *mut fmi3Binary,
                _n: usize,
            ) -> fmi3Status {
                unsafe { x::none_of_type::<M>(c, F::GetBinary, "Binary", vr, nvr) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3GetClock(
                c: fmi3Instance,
                _vr: *const fmi3ValueReference,
                _nvr: usize,
                _v: *mut fmi3Clock,
            ) -> fmi3Status {
                unsafe { x::unsupported::<M>(c, F::GetClock, why::NO_CLOCKS) }
            }

            none_of_type!(fmi3SetFloat32, SetFloat32, "Float32", *const fmi3Float32);
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3SetFloat64(
                c: fmi3Instance,
                vr: *const fmi3ValueReference,
                nvr: usize,
                v: *const fmi3Float64,
                n: usize,
            ) -> fmi3Status {
                unsafe { x::set_float64::<M>(c, vr, nvr, v, n) }
            }
            none_of_type!(fmi3SetInt8, SetInt8, "Int8", *const fmi3Int8);
            none_of_type!(fmi3SetUInt8, SetUInt8, "UInt8", *const fmi3UInt8);
            none_of_type!(fmi3SetInt16, SetInt16, "Int16", *const fmi3Int16);
            none_of_type!(fmi3SetUInt16, SetUInt16, "UInt16", *const fmi3UInt16);
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3SetInt32(
                c: fmi3Instance,
                vr: *const fmi3ValueReference,
                nvr: usize,
                v: *const fmi3Int32,
                n: usize,
            ) -> fmi3Status {
                unsafe { x::set_integer::<M, fmi3Int32>(c, F::SetInt32, "Int32", vr, nvr, v, n) }
            }
            none_of_type!(fmi3SetUInt32, SetUInt32, "UInt32", *const fmi3UInt32);
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3SetInt64(
                c: fmi3Instance,
                vr: *const fmi3ValueReference,
                nvr: usize,
                v: *const fmi3Int64,
                n: usize,
            ) -> fmi3Status {
                unsafe { x::set_integer::<M, fmi3Int64>(c, F::SetInt64, "Int64", vr, nvr, v, n) }
            }
            none_of_type!(fmi3SetUInt64, SetUInt64, "UInt64", *const fmi3UInt64);
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3SetBoolean(
                c: fmi3Instance,
                vr: *const fmi3ValueReference,
                nvr: usize,
                v: *const fmi3Boolean,
                n: usize,
            ) -> fmi3Status {
                unsafe { x::set_boolean::<M>(c, vr, nvr, v, n) }
            }
            none_of_type!(fmi3SetString, SetString, "String", *const fmi3String);
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3SetBinary(
                c: fmi3Instance,
                vr: *const fmi3ValueReference,
                nvr: usize,
                _sizes: *const usize,
                _v: *const fmi3Binary,
                _n: usize,
            ) -> fmi3Status {
                unsafe { x::none_of_type::<M>(c, F::SetBinary, "Binary", vr, nvr) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3SetClock(
                c: fmi3Instance,
                _vr: *const fmi3ValueReference,
                _nvr: usize,
                _v: *const fmi3Clock,
            ) -> fmi3Status {
                unsafe { x::unsupported::<M>(c, F::SetClock, why::NO_CLOCKS) }
            }

            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3GetNumberOfVariableDependencies(
                c: fmi3Instance,
                _vr: fmi3ValueReference,
                _n: *mut usize,
            ) -> fmi3Status {
                unsafe { x::unsupported::<M>(c, F::GetNumberOfVariableDependencies, why::NO_DEPENDENCIES) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3GetVariableDependencies(
                c: fmi3Instance,
                _dependent: fmi3ValueReference,
                _element_indices_of_dependent: *mut usize,
                _independents: *mut fmi3ValueReference,
                _element_indices_of_independents: *mut usize,
                _kinds: *mut fmi3DependencyKind,
                _n: usize,
            ) -> fmi3Status {
                unsafe { x::unsupported::<M>(c, F::GetVariableDependencies, why::NO_DEPENDENCIES) }
            }

            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3GetFMUState(c: fmi3Instance, s: *mut fmi3FMUState) -> fmi3Status {
                unsafe { x::get_fmu_state::<M>(c, s) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3SetFMUState(c: fmi3Instance, s: fmi3FMUState) -> fmi3Status {
                unsafe { x::set_fmu_state::<M>(c, s) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3FreeFMUState(c: fmi3Instance, s: *mut fmi3FMUState) -> fmi3Status {
                unsafe { x::free_fmu_state::<M>(c, s) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3SerializedFMUStateSize(
                c: fmi3Instance,
                s: fmi3FMUState,
                size: *mut usize,
            ) -> fmi3Status {
                unsafe { x::serialized_fmu_state_size::<M>(c, s, size) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3SerializeFMUState(
                c: fmi3Instance,
                s: fmi3FMUState,
                buf: *mut fmi3Byte,
                size: usize,
            ) -> fmi3Status {
                unsafe { x::serialize_fmu_state::<M>(c, s, buf, size) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3DeserializeFMUState(
                c: fmi3Instance,
                buf: *const fmi3Byte,
                size: usize,
                s: *mut fmi3FMUState,
            ) -> fmi3Status {
                unsafe { x::deserialize_fmu_state::<M>(c, buf, size, s) }
            }

            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3GetDirectionalDerivative(
                c: fmi3Instance,
                _unknowns: *const fmi3ValueReference,
                _n_unknowns: usize,
                _knowns: *const fmi3ValueReference,
                _n_knowns: usize,
                _seed: *const fmi3Float64,
                _n_seed: usize,
                _sensitivity: *mut fmi3Float64,
                _n_sensitivity: usize,
            ) -> fmi3Status {
                unsafe { x::unsupported::<M>(c, F::GetDirectionalDerivative, why::NO_DERIVATIVES) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3GetAdjointDerivative(
                c: fmi3Instance,
                _unknowns: *const fmi3ValueReference,
                _n_unknowns: usize,
                _knowns: *const fmi3ValueReference,
                _n_knowns: usize,
                _seed: *const fmi3Float64,
                _n_seed: usize,
                _sensitivity: *mut fmi3Float64,
                _n_sensitivity: usize,
            ) -> fmi3Status {
                unsafe { x::unsupported::<M>(c, F::GetAdjointDerivative, why::NO_DERIVATIVES) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3EnterConfigurationMode(c: fmi3Instance) -> fmi3Status {
                unsafe { x::unsupported::<M>(c, F::EnterConfigurationMode, why::NO_STRUCTURAL_PARAMETERS) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3ExitConfigurationMode(c: fmi3Instance) -> fmi3Status {
                unsafe { x::unsupported::<M>(c, F::ExitConfigurationMode, why::NO_STRUCTURAL_PARAMETERS) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3GetIntervalDecimal(
                c: fmi3Instance,
                _vr: *const fmi3ValueReference,
                _nvr: usize,
                _intervals: *mut fmi3Float64,
                _qualifiers: *mut fmi3IntervalQualifier,
            ) -> fmi3Status {
                unsafe { x::unsupported::<M>(c, F::GetIntervalDecimal, why::NO_CLOCKS) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3GetIntervalFraction(
                c: fmi3Instance,
                _vr: *const fmi3ValueReference,
                _nvr: usize,
                _counters: *mut fmi3UInt64,
                _resolutions: *mut fmi3UInt64,
                _qualifiers: *mut fmi3IntervalQualifier,
            ) -> fmi3Status {
                unsafe { x::unsupported::<M>(c, F::GetIntervalFraction, why::NO_CLOCKS) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3GetShiftDecimal(
                c: fmi3Instance,
                _vr: *const fmi3ValueReference,
                _nvr: usize,
                _shifts: *mut fmi3Float64,
            ) -> fmi3Status {
                unsafe { x::unsupported::<M>(c, F::GetShiftDecimal, why::NO_CLOCKS) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3GetShiftFraction(
                c: fmi3Instance,
                _vr: *const fmi3ValueReference,
                _nvr: usize,
                _counters: *mut fmi3UInt64,
                _resolutions: *mut fmi3UInt64,
            ) -> fmi3Status {
                unsafe { x::unsupported::<M>(c, F::GetShiftFraction, why::NO_CLOCKS) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3SetIntervalDecimal(
                c: fmi3Instance,
                _vr: *const fmi3ValueReference,
                _nvr: usize,
                _intervals: *const fmi3Float64,
            ) -> fmi3Status {
                unsafe { x::unsupported::<M>(c, F::SetIntervalDecimal, why::NO_CLOCKS) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3SetIntervalFraction(
                c: fmi3Instance,
                _vr: *const fmi3ValueReference,
                _nvr: usize,
                _counters: *const fmi3UInt64,
                _resolutions: *const fmi3UInt64,
            ) -> fmi3Status {
                unsafe { x::unsupported::<M>(c, F::SetIntervalFraction, why::NO_CLOCKS) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3SetShiftDecimal(
                c: fmi3Instance,
                _vr: *const fmi3ValueReference,
                _nvr: usize,
                _shifts: *const fmi3Float64,
            ) -> fmi3Status {
                unsafe { x::unsupported::<M>(c, F::SetShiftDecimal, why::NO_CLOCKS) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3SetShiftFraction(
                c: fmi3Instance,
                _vr: *const fmi3ValueReference,
                _nvr: usize,
                _counters: *const fmi3UInt64,
                _resolutions: *const fmi3UInt64,
            ) -> fmi3Status {
                unsafe { x::unsupported::<M>(c, F::SetShiftFraction, why::NO_CLOCKS) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3EvaluateDiscreteStates(c: fmi3Instance) -> fmi3Status {
                unsafe { x::unsupported::<M>(c, F::EvaluateDiscreteStates, why::NO_EVENT_MODE) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3UpdateDiscreteStates(
                c: fmi3Instance,
                _discrete_states_need_update: *mut fmi3Boolean,
                _terminate_simulation: *mut fmi3Boolean,
                _nominals_changed: *mut fmi3Boolean,
                _values_changed: *mut fmi3Boolean,
                _next_event_time_defined: *mut fmi3Boolean,
                _next_event_time: *mut fmi3Float64,
            ) -> fmi3Status {
                unsafe { x::unsupported::<M>(c, F::UpdateDiscreteStates, why::NO_EVENT_MODE) }
            }

            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3EnterContinuousTimeMode(c: fmi3Instance) -> fmi3Status {
                unsafe { x::unsupported::<M>(c, F::EnterContinuousTimeMode, why::NOT_MODEL_EXCHANGE) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3CompletedIntegratorStep(
                c: fmi3Instance,
                _no_set_prior: fmi3Boolean,
                _enter_event_mode: *mut fmi3Boolean,
                _terminate_simulation: *mut fmi3Boolean,
            ) -> fmi3Status {
                unsafe { x::unsupported::<M>(c, F::CompletedIntegratorStep, why::NOT_MODEL_EXCHANGE) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3SetTime(c: fmi3Instance, _time: fmi3Float64) -> fmi3Status {
                unsafe { x::unsupported::<M>(c, F::SetTime, why::NOT_MODEL_EXCHANGE) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3SetContinuousStates(
                c: fmi3Instance,
                _x: *const fmi3Float64,
                _n: usize,
            ) -> fmi3Status {
                unsafe { x::unsupported::<M>(c, F::SetContinuousStates, why::NOT_MODEL_EXCHANGE) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3GetContinuousStateDerivatives(
                c: fmi3Instance,
                _dx: *mut fmi3Float64,
                _n: usize,
            ) -> fmi3Status {
                unsafe { x::unsupported::<M>(c, F::GetContinuousStateDerivatives, why::NOT_MODEL_EXCHANGE) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3GetEventIndicators(
                c: fmi3Instance,
                _z: *mut fmi3Float64,
                _n: usize,
            ) -> fmi3Status {
                unsafe { x::unsupported::<M>(c, F::GetEventIndicators, why::NOT_MODEL_EXCHANGE) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3GetContinuousStates(
                c: fmi3Instance,
                _x: *mut fmi3Float64,
                _n: usize,
            ) -> fmi3Status {
                unsafe { x::unsupported::<M>(c, F::GetContinuousStates, why::NOT_MODEL_EXCHANGE) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3GetNominalsOfContinuousStates(
                c: fmi3Instance,
                _nominals: *mut fmi3Float64,
                _n: usize,
            ) -> fmi3Status {
                unsafe { x::unsupported::<M>(c, F::GetNominalsOfContinuousStates, why::NOT_MODEL_EXCHANGE) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3GetNumberOfEventIndicators(c: fmi3Instance, _n: *mut usize) -> fmi3Status {
                unsafe { x::unsupported::<M>(c, F::GetNumberOfEventIndicators, why::NOT_MODEL_EXCHANGE) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3GetNumberOfContinuousStates(c: fmi3Instance, _n: *mut usize) -> fmi3Status {
                unsafe { x::unsupported::<M>(c, F::GetNumberOfContinuousStates, why::NOT_MODEL_EXCHANGE) }
            }

            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3EnterStepMode(c: fmi3Instance) -> fmi3Status {
                unsafe { x::unsupported::<M>(c, F::EnterStepMode, why::NO_EVENT_MODE) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3GetOutputDerivatives(
                c: fmi3Instance,
                _vr: *const fmi3ValueReference,
                _nvr: usize,
                _orders: *const fmi3Int32,
                _v: *mut fmi3Float64,
                _n: usize,
            ) -> fmi3Status {
                unsafe { x::unsupported::<M>(c, F::GetOutputDerivatives, why::NO_OUTPUT_DERIVATIVES) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3DoStep(
                c: fmi3Instance,
                t: fmi3Float64,
                h: fmi3Float64,
                _no_set_prior: fmi3Boolean,
                event_handling_needed: *mut fmi3Boolean,
                terminate_simulation: *mut fmi3Boolean,
                early_return: *mut fmi3Boolean,
                last_successful_time: *mut fmi3Float64,
            ) -> fmi3Status {
                unsafe {
                    x::do_step::<M>(
                        c,
                        t,
                        h,
                        event_handling_needed,
                        terminate_simulation,
                        early_return,
                        last_successful_time,
                    )
                }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3ActivateModelPartition(
                c: fmi3Instance,
                _clock: fmi3ValueReference,
                _time: fmi3Float64,
            ) -> fmi3Status {
                unsafe { x::unsupported::<M>(c, F::ActivateModelPartition, why::NOT_SCHEDULED_EXECUTION) }
            }
        }
    };
}
