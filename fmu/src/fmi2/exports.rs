//! The FMI 2.0 C API, generic over the model.
//!
//! Each `fmi2*` function here turns raw C arguments into safe calls on
//! [`Instance`]. None lets a panic cross the C boundary: a panic becomes
//! `fmi2Error`, a log line, and the error state. [`fmi2_exports!`] stamps
//! out the 34 `extern "C"` symbols of a co-simulation FMU for one model
//! (the role `fmi2Functions.c` plays in the Modelica Reference FMUs).

use std::ffi::c_char;
use std::panic::{AssertUnwindSafe, catch_unwind};

use super::ffi::*;

use super::boundary::{self, run, slice, slice_mut, text};
use super::description;
use super::error::{CallError, InstantiateError};
use super::instance::{CallResult, Inner, Instance, resource_dir};
use super::live::{self, Kind};
use super::logging::{Callback, Logger};
use super::model::Fmi2Model;
use super::saved;
use super::state_machine::{Function, check};
use super::variables::BaseType;

const OK: fmi2Status = fmi2OK;

/// Runs `function`'s body `f` on the instance behind `c`, if the state
/// machine allows `function` in the instance's state, and turns the result
/// into a status. Every function with an instance goes through here, so none
/// can forget the table.
///
/// # Safety
/// As [`instance`].
unsafe fn call<M: Fmi2Model>(
    c: fmi2Component,
    function: Function,
    f: impl FnOnce(&mut Inner<M>) -> CallResult<fmi2Status>,
) -> fmi2Status {
    // SAFETY: forwarded contract.
    unsafe {
        run::<M>(c, function.into(), |i| {
            check(function, i.core.phase)?;
            f(i)
        })
    }
}

// fmi2GetTypesPlatform, fmi2GetVersion and fmi2Instantiate take no instance,
// so there is no state to check: the table allows the first two in every
// state but fatal, which this FMU never enters, and fmi2Instantiate only
// where no instance exists yet, which is the only place it can be called.

pub fn get_types_platform() -> *const c_char {
    c"default".as_ptr()
}

pub fn get_version() -> *const c_char {
    c"2.0".as_ptr()
}

/// # Safety
/// FMI 2.0's contract on `fmi2Instantiate`'s arguments.
pub unsafe fn instantiate<M: Fmi2Model>(
    instance_name: fmi2String,
    fmu_type: fmi2Type,
    fmu_guid: fmi2String,
    resource_location: fmi2String,
    functions: *const fmi2CallbackFunctions,
    _visible: fmi2Boolean,
    logging_on: fmi2Boolean,
) -> fmi2Component {
    let built = catch_unwind(AssertUnwindSafe(|| {
        if functions.is_null() {
            return std::ptr::null_mut();
        }
        // SAFETY: the master passes a valid callback struct; we copy it.
        let callbacks = unsafe { *functions };
        // SAFETY: FMI strings are NUL-terminated or NULL.
        let name = unsafe { text(instance_name) };
        let logger = Logger::new(
            Callback::Fmi2(callbacks.logger),
            callbacks.componentEnvironment,
            name.unwrap_or("?"),
            logging_on != 0,
        );
        let refuse = |e: InstantiateError| {
            logger.error(&CallError::Instantiate { function: Function::Instantiate.into(), error: e });
            std::ptr::null_mut()
        };
        if name.is_none_or(str::is_empty) {
            return refuse(InstantiateError::NoInstanceName);
        }
        if fmu_type != fmi2CoSimulation {
            return refuse(InstantiateError::NotCoSimulation {
                model_identifier: M::info().model_identifier,
                fmu_type,
            });
        }
        let guid = description::guid::<M>();
        // SAFETY: as above.
        match unsafe { text(fmu_guid) } {
            Some(g) if g == guid => {}
            given => {
                return refuse(InstantiateError::GuidMismatch {
                    what: "GUID",
                    given: given.map(str::to_string),
                    ours: guid,
                });
            }
        }
        // SAFETY: as above.
        let resources = match resource_dir(unsafe { text(resource_location) }) {
            Ok(r) => r,
            Err(e) => return refuse(e),
        };
        let inst = Box::new(Instance::<M>::new(logger, guid, resources));
        inst.lock().event("instantiated");
        let c = Box::into_raw(inst) as fmi2Component;
        live::add::<M>(c, Kind::Instance, std::ptr::null());
        c
    }));
    built.unwrap_or(std::ptr::null_mut())
}

/// # Safety
/// `c` is NULL or a live instance; it is invalid afterwards.
pub unsafe fn free_instance<M: Fmi2Model>(c: fmi2Component) {
    // SAFETY: forwarded contract.
    unsafe { boundary::free_instance::<M>(c, |phase| Ok(check(Function::FreeInstance, phase)?)) }
}

/// # Safety
/// FMI 2.0's contract on the arguments.
pub unsafe fn set_debug_logging<M: Fmi2Model>(
    c: fmi2Component,
    logging_on: fmi2Boolean,
    n: usize,
    categories: *const fmi2String,
) -> fmi2Status {
    // SAFETY: forwarded contract.
    unsafe {
        call::<M>(c, Function::SetDebugLogging, |i| {
            let cats = slice(categories, n, "categories")?;
            Ok(i.set_debug_logging(logging_on != 0, cats, Function::SetDebugLogging.name()))
        })
    }
}

/// # Safety
/// FMI 2.0's contract on the arguments.
pub unsafe fn setup_experiment<M: Fmi2Model>(c: fmi2Component, start_time: fmi2Real) -> fmi2Status {
    // SAFETY: forwarded contract.
    unsafe {
        call::<M>(c, Function::SetupExperiment, |i| {
            i.setup_experiment(Function::SetupExperiment.into(), start_time).map(|_| OK)
        })
    }
}

/// # Safety
/// `c` is NULL or a live instance.
pub unsafe fn enter_initialization_mode<M: Fmi2Model>(c: fmi2Component) -> fmi2Status {
    // SAFETY: forwarded contract.
    unsafe { call::<M>(c, Function::EnterInitializationMode, |i| i.enter_initialization().map(|_| OK)) }
}

/// # Safety
/// `c` is NULL or a live instance.
pub unsafe fn exit_initialization_mode<M: Fmi2Model>(c: fmi2Component) -> fmi2Status {
    // SAFETY: forwarded contract.
    unsafe {
        call::<M>(c, Function::ExitInitializationMode, |i| {
            i.exit_initialization(Function::ExitInitializationMode.into()).map(|_| OK)
        })
    }
}

/// # Safety
/// `c` is NULL or a live instance.
pub unsafe fn terminate<M: Fmi2Model>(c: fmi2Component) -> fmi2Status {
    // SAFETY: forwarded contract.
    unsafe { call::<M>(c, Function::Terminate, |i| i.terminate().map(|_| OK)) }
}

/// # Safety
/// `c` is NULL or a live instance.
pub unsafe fn reset<M: Fmi2Model>(c: fmi2Component) -> fmi2Status {
    // SAFETY: forwarded contract.
    unsafe {
        call::<M>(c, Function::Reset, |i| {
            i.reset();
            Ok(OK)
        })
    }
}

/// # Safety
/// FMI 2.0's contract on the arguments.
pub unsafe fn get_real<M: Fmi2Model>(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    nvr: usize,
    value: *mut fmi2Real,
) -> fmi2Status {
    let function = Function::GetReal;
    // SAFETY: forwarded contract.
    unsafe {
        call::<M>(c, function, |i| {
            i.get_real(function.into(), slice(vr, nvr, "vr")?, slice_mut(value, nvr, "value")?).map(|_| OK)
        })
    }
}

/// # Safety
/// FMI 2.0's contract on the arguments.
pub unsafe fn get_integer<M: Fmi2Model>(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    nvr: usize,
    value: *mut fmi2Integer,
) -> fmi2Status {
    let function = Function::GetInteger;
    // SAFETY: forwarded contract.
    unsafe {
        call::<M>(c, function, |i| {
            let out = slice_mut(value, nvr, "value")?;
            i.get_integer(function.into(), "Integer", slice(vr, nvr, "vr")?, out).map(|_| OK)
        })
    }
}

/// # Safety
/// FMI 2.0's contract on the arguments.
pub unsafe fn get_boolean<M: Fmi2Model>(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    nvr: usize,
    value: *mut fmi2Boolean,
) -> fmi2Status {
    let function = Function::GetBoolean;
    // SAFETY: forwarded contract.
    unsafe {
        call::<M>(c, function, |i| {
            let out = slice_mut(value, nvr, "value")?;
            let mut read = vec![false; nvr];
            i.get_boolean(function.into(), slice(vr, nvr, "vr")?, &mut read)?;
            for (o, v) in out.iter_mut().zip(read) {
                *o = fmi2Boolean::from(v);
            }
            Ok(OK)
        })
    }
}

/// # Safety
/// FMI 2.0's contract on the arguments.
pub unsafe fn set_real<M: Fmi2Model>(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    nvr: usize,
    value: *const fmi2Real,
) -> fmi2Status {
    let function = Function::SetReal;
    // SAFETY: forwarded contract.
    unsafe {
        call::<M>(c, function, |i| {
            i.set_real(function.into(), slice(vr, nvr, "vr")?, slice(value, nvr, "value")?).map(|_| OK)
        })
    }
}

/// # Safety
/// FMI 2.0's contract on the arguments.
pub unsafe fn set_integer<M: Fmi2Model>(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    nvr: usize,
    value: *const fmi2Integer,
) -> fmi2Status {
    let function = Function::SetInteger;
    // SAFETY: forwarded contract.
    unsafe {
        call::<M>(c, function, |i| {
            i.set_integer(function.into(), "Integer", slice(vr, nvr, "vr")?, slice(value, nvr, "value")?).map(|_| OK)
        })
    }
}

/// # Safety
/// FMI 2.0's contract on the arguments.
pub unsafe fn set_boolean<M: Fmi2Model>(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    nvr: usize,
    value: *const fmi2Boolean,
) -> fmi2Status {
    let function = Function::SetBoolean;
    // SAFETY: forwarded contract.
    unsafe {
        call::<M>(c, function, |i| {
            let values: Vec<bool> = slice(value, nvr, "value")?.iter().map(|&b| b != 0).collect();
            i.set_boolean(function.into(), slice(vr, nvr, "vr")?, &values).map(|_| OK)
        })
    }
}

/// This FMU has no String variables: any value reference is unknown.
///
/// # Safety
/// FMI 2.0's contract on the arguments.
pub unsafe fn strings<M: Fmi2Model>(
    c: fmi2Component,
    function: Function,
    vr: *const fmi2ValueReference,
    nvr: usize,
) -> fmi2Status {
    // SAFETY: forwarded contract.
    unsafe {
        call::<M>(c, function, |_| {
            let vrs = slice(vr, nvr, "vr")?;
            match vrs.first() {
                None => Ok(OK),
                Some(&vr) => Err(CallError::NoStringVariables { function: function.into(), vr }),
            }
        })
    }
}

/// # Safety
/// FMI 2.0's contract on the arguments.
pub unsafe fn do_step<M: Fmi2Model>(c: fmi2Component, t: fmi2Real, h: fmi2Real) -> fmi2Status {
    // SAFETY: forwarded contract.
    unsafe { call::<M>(c, Function::DoStep, |i| i.do_step(Function::DoStep.into(), t, h).map(|_| OK)) }
}

/// # Safety
/// FMI 2.0's contract on the arguments.
pub unsafe fn get_fmu_state<M: Fmi2Model>(c: fmi2Component, state: *mut fmi2FMUstate) -> fmi2Status {
    let function = Function::GetFmuState;
    // SAFETY: forwarded contract.
    unsafe { call::<M>(c, function, |i| saved::get(i, function.into(), state).map(|_| OK)) }
}

/// # Safety
/// FMI 2.0's contract on the arguments.
pub unsafe fn set_fmu_state<M: Fmi2Model>(c: fmi2Component, state: fmi2FMUstate) -> fmi2Status {
    let function = Function::SetFmuState;
    // SAFETY: forwarded contract.
    unsafe { call::<M>(c, function, |i| saved::set(i, function.into(), state).map(|_| OK)) }
}

/// # Safety
/// FMI 2.0's contract on the arguments.
pub unsafe fn free_fmu_state<M: Fmi2Model>(c: fmi2Component, state: *mut fmi2FMUstate) -> fmi2Status {
    let function = Function::FreeFmuState;
    // SAFETY: forwarded contract.
    unsafe { call::<M>(c, function, |i| saved::free::<M>(i, function.into(), state).map(|_| OK)) }
}

/// # Safety
/// FMI 2.0's contract on the arguments.
pub unsafe fn serialized_fmu_state_size<M: Fmi2Model>(
    c: fmi2Component,
    state: fmi2FMUstate,
    size: *mut usize,
) -> fmi2Status {
    let function = Function::SerializedFmuStateSize;
    // SAFETY: forwarded contract.
    unsafe { call::<M>(c, function, |i| saved::size(i, function.into(), state, size).map(|_| OK)) }
}

/// # Safety
/// FMI 2.0's contract on the arguments.
pub unsafe fn serialize_fmu_state<M: Fmi2Model>(
    c: fmi2Component,
    state: fmi2FMUstate,
    buffer: *mut fmi2Byte,
    size: usize,
) -> fmi2Status {
    let function = Function::SerializeFmuState;
    // SAFETY: forwarded contract.
    unsafe { call::<M>(c, function, |i| saved::serialize(i, function.into(), state, buffer.cast(), size).map(|_| OK)) }
}

/// # Safety
/// FMI 2.0's contract on the arguments.
pub unsafe fn deserialize_fmu_state<M: Fmi2Model>(
    c: fmi2Component,
    buffer: *const fmi2Byte,
    size: usize,
    state: *mut fmi2FMUstate,
) -> fmi2Status {
    let function = Function::DeSerializeFmuState;
    // SAFETY: forwarded contract.
    unsafe {
        call::<M>(c, function, |i| saved::deserialize(i, function.into(), buffer.cast(), size, state).map(|_| OK))
    }
}

/// A capability this FMU does not declare.
///
/// The missing capability is named first: no state would make the call
/// work, and the modelDescription.xml already told the master not to make it
/// (FMI 2.0 §4.3.1). The table's verdict follows when it objects too.
///
/// # Safety
/// `c` is NULL or a live instance.
pub unsafe fn unsupported<M: Fmi2Model>(c: fmi2Component, function: Function, why: &'static str) -> fmi2Status {
    // SAFETY: forwarded contract.
    unsafe {
        run::<M>(c, function.into(), |i| {
            let also = check(function, i.core.phase).err().map(|e| e.to_string());
            Err(CallError::Unsupported { function: function.into(), why, also })
        })
    }
}

/// # Safety
/// FMI 2.0's contract on the arguments.
pub unsafe fn get_real_status<M: Fmi2Model>(
    c: fmi2Component,
    kind: fmi2StatusKind,
    value: *mut fmi2Real,
) -> fmi2Status {
    // SAFETY: forwarded contract.
    unsafe {
        call::<M>(c, Function::GetRealStatus, |i| {
            if kind != fmi2LastSuccessfulTime {
                return Err(CallError::NotAStatus {
                    function: Function::GetRealStatus.into(),
                    kind,
                    only: "fmi2LastSuccessfulTime",
                    base: BaseType::Real,
                });
            }
            if value.is_null() {
                return Err(CallError::NullArgument { function: Function::GetRealStatus.into(), what: "value" });
            }
            *value = i.core.time_s;
            Ok(OK)
        })
    }
}

/// # Safety
/// FMI 2.0's contract on the arguments.
pub unsafe fn get_boolean_status<M: Fmi2Model>(
    c: fmi2Component,
    kind: fmi2StatusKind,
    value: *mut fmi2Boolean,
) -> fmi2Status {
    // SAFETY: forwarded contract.
    unsafe {
        call::<M>(c, Function::GetBooleanStatus, |i| {
            if kind != fmi2Terminated {
                return Err(CallError::NotAStatus {
                    function: Function::GetBooleanStatus.into(),
                    kind,
                    only: "fmi2Terminated",
                    base: BaseType::Boolean,
                });
            }
            if value.is_null() {
                return Err(CallError::NullArgument { function: Function::GetBooleanStatus.into(), what: "value" });
            }
            // The FMU never asks the master to stop.
            *value = 0;
            let _ = i;
            Ok(OK)
        })
    }
}

/// Exports the 34 FMI 2.0 co-simulation functions for model `$model`.
///
/// Invoke once, in the `cdylib` crate named after the model identifier.
/// `tests::abi` checks each symbol against the FMI header's function type.
#[macro_export]
macro_rules! fmi2_exports {
    ($model:ty) => {
        mod fmi2_c_api {
            #![allow(non_snake_case, clippy::missing_safety_doc)]
            #[allow(unused_imports)]
            use super::*;
            use $crate::fmi2::exports as x;
            use $crate::fmi2::ffi::*;
            use $crate::fmi2::state_machine::Function;
            type M = $model;

            #[unsafe(no_mangle)]
            pub extern "C" fn fmi2GetTypesPlatform() -> *const ::std::ffi::c_char {
                x::get_types_platform()
            }
            #[unsafe(no_mangle)]
            pub extern "C" fn fmi2GetVersion() -> *const ::std::ffi::c_char {
                x::get_version()
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2SetDebugLogging(
                c: fmi2Component,
                on: fmi2Boolean,
                n: usize,
                cats: *const fmi2String,
            ) -> fmi2Status {
                unsafe { x::set_debug_logging::<M>(c, on, n, cats) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2Instantiate(
                name: fmi2String,
                kind: fmi2Type,
                guid: fmi2String,
                resources: fmi2String,
                functions: *const fmi2CallbackFunctions,
                visible: fmi2Boolean,
                logging_on: fmi2Boolean,
            ) -> fmi2Component {
                unsafe { x::instantiate::<M>(name, kind, guid, resources, functions, visible, logging_on) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2FreeInstance(c: fmi2Component) {
                unsafe { x::free_instance::<M>(c) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2SetupExperiment(
                c: fmi2Component,
                _tol_defined: fmi2Boolean,
                _tol: fmi2Real,
                start: fmi2Real,
                _stop_defined: fmi2Boolean,
                _stop: fmi2Real,
            ) -> fmi2Status {
                unsafe { x::setup_experiment::<M>(c, start) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2EnterInitializationMode(c: fmi2Component) -> fmi2Status {
                unsafe { x::enter_initialization_mode::<M>(c) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2ExitInitializationMode(c: fmi2Component) -> fmi2Status {
                unsafe { x::exit_initialization_mode::<M>(c) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2Terminate(c: fmi2Component) -> fmi2Status {
                unsafe { x::terminate::<M>(c) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2Reset(c: fmi2Component) -> fmi2Status {
                unsafe { x::reset::<M>(c) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2GetReal(
                c: fmi2Component,
                vr: *const fmi2ValueReference,
                n: usize,
                v: *mut fmi2Real,
            ) -> fmi2Status {
                unsafe { x::get_real::<M>(c, vr, n, v) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2GetInteger(
                c: fmi2Component,
                vr: *const fmi2ValueReference,
                n: usize,
                v: *mut fmi2Integer,
            ) -> fmi2Status {
                unsafe { x::get_integer::<M>(c, vr, n, v) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2GetBoolean(
                c: fmi2Component,
                vr: *const fmi2ValueReference,
                n: usize,
                v: *mut fmi2Boolean,
            ) -> fmi2Status {
                unsafe { x::get_boolean::<M>(c, vr, n, v) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2GetString(
                c: fmi2Component,
                vr: *const fmi2ValueReference,
                n: usize,
                _v: *mut fmi2String,
            ) -> fmi2Status {
                unsafe { x::strings::<M>(c, Function::GetString, vr, n) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2SetReal(
                c: fmi2Component,
                vr: *const fmi2ValueReference,
                n: usize,
                v: *const fmi2Real,
            ) -> fmi2Status {
                unsafe { x::set_real::<M>(c, vr, n, v) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2SetInteger(
                c: fmi2Component,
                vr: *const fmi2ValueReference,
                n: usize,
                v: *const fmi2Integer,
            ) -> fmi2Status {
                unsafe { x::set_integer::<M>(c, vr, n, v) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2SetBoolean(
                c: fmi2Component,
                vr: *const fmi2ValueReference,
                n: usize,
                v: *const fmi2Boolean,
            ) -> fmi2Status {
                unsafe { x::set_boolean::<M>(c, vr, n, v) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2SetString(
                c: fmi2Component,
                vr: *const fmi2ValueReference,
                n: usize,
                _v: *const fmi2String,
            ) -> fmi2Status {
                unsafe { x::strings::<M>(c, Function::SetString, vr, n) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2GetFMUstate(c: fmi2Component, s: *mut fmi2FMUstate) -> fmi2Status {
                unsafe { x::get_fmu_state::<M>(c, s) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2SetFMUstate(c: fmi2Component, s: fmi2FMUstate) -> fmi2Status {
                unsafe { x::set_fmu_state::<M>(c, s) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2FreeFMUstate(c: fmi2Component, s: *mut fmi2FMUstate) -> fmi2Status {
                unsafe { x::free_fmu_state::<M>(c, s) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2SerializedFMUstateSize(
                c: fmi2Component,
                s: fmi2FMUstate,
                size: *mut usize,
            ) -> fmi2Status {
                unsafe { x::serialized_fmu_state_size::<M>(c, s, size) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2SerializeFMUstate(
                c: fmi2Component,
                s: fmi2FMUstate,
                buf: *mut fmi2Byte,
                size: usize,
            ) -> fmi2Status {
                unsafe { x::serialize_fmu_state::<M>(c, s, buf, size) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2DeSerializeFMUstate(
                c: fmi2Component,
                buf: *const fmi2Byte,
                size: usize,
                s: *mut fmi2FMUstate,
            ) -> fmi2Status {
                unsafe { x::deserialize_fmu_state::<M>(c, buf, size, s) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2GetDirectionalDerivative(
                c: fmi2Component,
                _u: *const fmi2ValueReference,
                _nu: usize,
                _k: *const fmi2ValueReference,
                _nk: usize,
                _dk: *const fmi2Real,
                _du: *mut fmi2Real,
            ) -> fmi2Status {
                unsafe {
                    x::unsupported::<M>(c, Function::GetDirectionalDerivative, "providesDirectionalDerivative is false")
                }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2SetRealInputDerivatives(
                c: fmi2Component,
                _vr: *const fmi2ValueReference,
                _n: usize,
                _o: *const fmi2Integer,
                _v: *const fmi2Real,
            ) -> fmi2Status {
                unsafe {
                    x::unsupported::<M>(
                        c,
                        Function::SetRealInputDerivatives,
                        "canInterpolateInputs is false; inputs are held over each step",
                    )
                }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2GetRealOutputDerivatives(
                c: fmi2Component,
                _vr: *const fmi2ValueReference,
                _n: usize,
                _o: *const fmi2Integer,
                _v: *mut fmi2Real,
            ) -> fmi2Status {
                unsafe { x::unsupported::<M>(c, Function::GetRealOutputDerivatives, "maxOutputDerivativeOrder is 0") }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2DoStep(
                c: fmi2Component,
                t: fmi2Real,
                h: fmi2Real,
                _no_prior: fmi2Boolean,
            ) -> fmi2Status {
                unsafe { x::do_step::<M>(c, t, h) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2CancelStep(c: fmi2Component) -> fmi2Status {
                unsafe {
                    x::unsupported::<M>(
                        c,
                        Function::CancelStep,
                        "fmi2DoStep is synchronous and never returns fmi2Pending",
                    )
                }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2GetStatus(
                c: fmi2Component,
                _s: fmi2StatusKind,
                _v: *mut fmi2Status,
            ) -> fmi2Status {
                unsafe {
                    x::unsupported::<M>(
                        c,
                        Function::GetStatus,
                        "fmi2DoStep never returns fmi2Pending, so there is no pending status",
                    )
                }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2GetRealStatus(
                c: fmi2Component,
                s: fmi2StatusKind,
                v: *mut fmi2Real,
            ) -> fmi2Status {
                unsafe { x::get_real_status::<M>(c, s, v) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2GetIntegerStatus(
                c: fmi2Component,
                _s: fmi2StatusKind,
                _v: *mut fmi2Integer,
            ) -> fmi2Status {
                unsafe { x::unsupported::<M>(c, Function::GetIntegerStatus, "FMI 2.0 defines no Integer status") }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2GetBooleanStatus(
                c: fmi2Component,
                s: fmi2StatusKind,
                v: *mut fmi2Boolean,
            ) -> fmi2Status {
                unsafe { x::get_boolean_status::<M>(c, s, v) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2GetStringStatus(
                c: fmi2Component,
                _s: fmi2StatusKind,
                _v: *mut fmi2String,
            ) -> fmi2Status {
                unsafe {
                    x::unsupported::<M>(
                        c,
                        Function::GetStringStatus,
                        "fmi2DoStep never returns fmi2Pending, so there is no pending status",
                    )
                }
            }
        }
    };
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::fmi2::guid;

    const ERROR: fmi2Status = fmi2Error;
    use crate::passthrough::PassThroughModel as P;
    use std::ffi::CString;
    use std::ptr::null;

    /// A PassThrough instance with no logger: only the statuses are seen
    /// here; the messages are `state_machine`'s and tested there.
    unsafe fn instance() -> fmi2Component {
        let name = CString::new("calls").unwrap();
        let guid = CString::new(guid::<P>()).unwrap();
        let callbacks = fmi2CallbackFunctions::NONE;
        let c = unsafe { instantiate::<P>(name.as_ptr(), fmi2CoSimulation, guid.as_ptr(), null(), &callbacks, 0, 0) };
        assert!(!c.is_null());
        c
    }

    #[test]
    fn calls_and_variables_the_standard_rules_out_are_refused() {
        let input = [0u32];
        let output = [P::variables().iter().position(|v| v.name == "u_m_per_s").unwrap() as u32];
        let mut v = [0.0];
        unsafe {
            let c = instance();
            // Accepted before initialization on purpose (state_machine::settable).
            assert_eq!(set_real::<P>(c, input.as_ptr(), 1, [1.0].as_ptr()), OK, "an input before initialization");
            assert_eq!(get_real_status::<P>(c, fmi2LastSuccessfulTime, &mut v[0]), ERROR, "no step yet");
            assert_eq!(strings::<P>(c, Function::GetString, null(), 0), ERROR, "nothing to read yet");
            assert_eq!(enter_initialization_mode::<P>(c), OK);
            assert_eq!(set_real::<P>(c, input.as_ptr(), 1, [1.0].as_ptr()), OK);
            // Served in initialization mode on purpose (state_machine::gettable).
            assert_eq!(get_real::<P>(c, input.as_ptr(), 1, v.as_mut_ptr()), OK, "an input reads back");
            assert_eq!(get_real::<P>(c, output.as_ptr(), 1, v.as_mut_ptr()), OK);
            assert_eq!(exit_initialization_mode::<P>(c), OK);
            assert_eq!(get_real::<P>(c, input.as_ptr(), 1, v.as_mut_ptr()), OK);
            assert_eq!(v[0], 1.0);
            assert_eq!(get_real_status::<P>(c, fmi2LastSuccessfulTime, &mut v[0]), OK);
            assert_eq!(terminate::<P>(c), OK);
            assert_eq!(set_real::<P>(c, null(), 0, null()), ERROR, "even an empty set after the end");
            assert_eq!(get_real::<P>(c, output.as_ptr(), 1, v.as_mut_ptr()), OK, "final values stay readable");
            assert_eq!(terminate::<P>(c), ERROR, "terminated once");
            assert_eq!(reset::<P>(c), OK);
            free_instance::<P>(c);
        }
    }
}
