//! One FMI 2.0 Co-Simulation instance, called through the FMU's own
//! function table (`fmi_sys`'s bindings).
//!
//! Why not the `fmi` crate's `Instance`: it installs a logger callback that
//! reads the category string without checking it for NULL and aborts on a
//! logged fmi2Pending, and it gives no way to install another. PythonFMU
//! logs an exception in `do_step` with a NULL category, so a foreign
//! controller's ordinary error report took the whole testbed down (SIGSEGV).
//! This instance installs `csrc/fmi2_logger.c`, which takes NULL anywhere,
//! and keeps each instance's messages apart through the callback's
//! component environment, whichever thread the FMU logs from.

use std::ffi::{CString, c_char, c_int, c_void};

use fmi_sys::fmi2 as c;

use super::{
    Binary, CallError, Health, Instance, InstantiateError, LogSink, SavedState, Standard, Status, c_text, no_states,
    not_fatal, saved_state, with_python_runtime,
};

unsafe extern "C" {
    /// `csrc/fmi2_logger.c`.
    fn testbed_fmi2_logger(
        environment: *mut c_void,
        instance: *const c_char,
        status: c::fmi2Status,
        category: *const c_char,
        message: *const c_char,
        ...
    );
}

/// Called by `testbed_fmi2_logger` with the formatted message; any pointer
/// may be NULL. Must not unwind into C.
#[unsafe(no_mangle)]
extern "C" fn testbed_fmi2_log(
    environment: *mut c_void,
    instance: *const c_char,
    status: c_int,
    category: *const c_char,
    message: *const c_char,
) {
    let text = c_text;
    let status = Status::of(status as c::fmi2Status);
    if environment.is_null() {
        return;
    }
    // SAFETY: the environment is the `LogSink` its instance owns, boxed and
    // alive until after fmi2FreeInstance.
    let sink = unsafe { &*(environment as *const LogSink) };
    sink.record(status, Standard::Fmi2, &text(instance), &text(category), &text(message));
}

/// The functions every co-simulation FMU must export; checked at load, so
/// that no call meets a missing one.
pub fn missing_functions(b: &c::Fmi2Binding) -> Vec<&'static str> {
    let required = [
        ("fmi2Instantiate", b.fmi2Instantiate.is_ok()),
        ("fmi2FreeInstance", b.fmi2FreeInstance.is_ok()),
        ("fmi2SetupExperiment", b.fmi2SetupExperiment.is_ok()),
        ("fmi2EnterInitializationMode", b.fmi2EnterInitializationMode.is_ok()),
        ("fmi2ExitInitializationMode", b.fmi2ExitInitializationMode.is_ok()),
        ("fmi2SetReal", b.fmi2SetReal.is_ok()),
        ("fmi2SetInteger", b.fmi2SetInteger.is_ok()),
        ("fmi2SetBoolean", b.fmi2SetBoolean.is_ok()),
        ("fmi2SetString", b.fmi2SetString.is_ok()),
        ("fmi2GetReal", b.fmi2GetReal.is_ok()),
        ("fmi2DoStep", b.fmi2DoStep.is_ok()),
    ];
    required.into_iter().filter(|(_, ok)| !ok).map(|(name, _)| name).collect()
}

/// One instance. Frees its saved states and itself when dropped, unless
/// the FMU returned fmi2Fatal (in this instance or another): the standard
/// then allows no further call, not even fmi2FreeInstance, so the instance
/// is leaked.
pub struct Slave {
    binding: c::Fmi2Binding,
    component: c::fmi2Component,
    // Read by the FMU until fmi2FreeInstance: boxed, so it stays put.
    _callbacks: Box<c::fmi2CallbackFunctions>,
    health: Health,
    states: Vec<c::fmi2FMUstate>,
}

// SAFETY: an FMI 2.0 instance may be used from any thread, one call at a
// time, which `&mut self` on every call ensures.
unsafe impl Send for Slave {}

impl Slave {
    /// Instantiates the FMU's co-simulation model; the loader's error
    /// (a missing library or symbol) or the FMU's refusal. A PythonFMU's
    /// binary, which leaves the Python C API to the process, gets the
    /// Python runtime loaded first (`python_runtime`).
    pub fn instantiate(binary: &Binary, name: &str, logging_on: bool, echo: bool) -> Result<Self, InstantiateError> {
        with_python_runtime(|| Self::instantiate_once(binary, name, logging_on, echo))
    }

    fn instantiate_once(binary: &Binary, name: &str, logging_on: bool, echo: bool) -> Result<Self, InstantiateError> {
        not_fatal(&binary.library)?;
        // SAFETY: loading the FMU's binary runs its initialisers, which the
        // FMI standard leaves to the FMU; nothing else is assumed.
        let binding =
            unsafe { c::Fmi2Binding::new(&binary.library) }.map_err(|e| InstantiateError::Binary(e.to_string()))?;
        let missing = missing_functions(&binding);
        if !missing.is_empty() {
            return Err(InstantiateError::MissingFunctions(missing));
        }
        let log = Box::new(LogSink::new(name, echo));
        let callbacks = Box::new(c::fmi2CallbackFunctions {
            logger: Some(testbed_fmi2_logger),
            allocateMemory: Some(libc::calloc),
            freeMemory: Some(libc::free),
            stepFinished: None,
            componentEnvironment: &*log as *const LogSink as *mut c_void,
        });
        let cstr = |s: &str, what: &'static str| CString::new(s).map_err(|_| InstantiateError::NulByte(what));
        let instance = cstr(name, "instance name")?;
        let guid = cstr(&binary.guid, "GUID")?;
        let resources = cstr(&binary.resources, "resource path")?;
        // SAFETY: every pointer is valid for the call; callbacks and log
        // outlive the instance.
        let component = unsafe {
            binding.fmi2Instantiate(
                instance.as_ptr(),
                c::fmi2Type_fmi2CoSimulation,
                guid.as_ptr(),
                resources.as_ptr(),
                &*callbacks,
                0,
                i32::from(logging_on),
            )
        };
        if component.is_null() {
            return Err(InstantiateError::Refused { call: "fmi2Instantiate", logged: log.take() });
        }
        Ok(Self { binding, component, _callbacks: callbacks, health: Health::new(log, binary), states: Vec::new() })
    }

    fn has_states(&self, call: &'static str) -> Result<(), CallError> {
        let b = &self.binding;
        let all = b.fmi2GetFMUstate.is_ok()
            && b.fmi2SetFMUstate.is_ok()
            && b.fmi2FreeFMUstate.is_ok()
            && b.fmi2SerializedFMUstateSize.is_ok()
            && b.fmi2SerializeFMUstate.is_ok()
            && b.fmi2DeSerializeFMUstate.is_ok();
        if all { self.health.alive(call) } else { Err(no_states(call)) }
    }
}

impl Instance for Slave {
    fn setup_experiment(&mut self, start_time_s: f64) -> Result<(), CallError> {
        self.health.alive("fmi2SetupExperiment")?;
        let s = unsafe { self.binding.fmi2SetupExperiment(self.component, 0, 0.0, start_time_s, 0, 0.0) };
        self.health.check("fmi2SetupExperiment", s)
    }

    fn enter_initialization_mode(&mut self) -> Result<(), CallError> {
        self.health.alive("fmi2EnterInitializationMode")?;
        let s = unsafe { self.binding.fmi2EnterInitializationMode(self.component) };
        self.health.check("fmi2EnterInitializationMode", s)
    }

    fn exit_initialization_mode(&mut self) -> Result<(), CallError> {
        self.health.alive("fmi2ExitInitializationMode")?;
        let s = unsafe { self.binding.fmi2ExitInitializationMode(self.component) };
        self.health.check("fmi2ExitInitializationMode", s)
    }

    fn set_real(&mut self, vrs: &[u32], values: &[f64]) -> Result<(), CallError> {
        assert_eq!(vrs.len(), values.len(), "one value per reference");
        self.health.alive("fmi2SetReal")?;
        let s = unsafe { self.binding.fmi2SetReal(self.component, vrs.as_ptr(), vrs.len(), values.as_ptr()) };
        self.health.check("fmi2SetReal", s)
    }

    fn set_integer(&mut self, vrs: &[u32], values: &[i32]) -> Result<(), CallError> {
        assert_eq!(vrs.len(), values.len(), "one value per reference");
        self.health.alive("fmi2SetInteger")?;
        let s = unsafe { self.binding.fmi2SetInteger(self.component, vrs.as_ptr(), vrs.len(), values.as_ptr()) };
        self.health.check("fmi2SetInteger", s)
    }

    fn set_enumeration(&mut self, vrs: &[u32], values: &[i32]) -> Result<(), CallError> {
        self.set_integer(vrs, values)
    }

    fn set_boolean(&mut self, vrs: &[u32], values: &[bool]) -> Result<(), CallError> {
        assert_eq!(vrs.len(), values.len(), "one value per reference");
        self.health.alive("fmi2SetBoolean")?;
        let v: Vec<c::fmi2Boolean> = values.iter().map(|&b| i32::from(b)).collect();
        let s = unsafe { self.binding.fmi2SetBoolean(self.component, vrs.as_ptr(), vrs.len(), v.as_ptr()) };
        self.health.check("fmi2SetBoolean", s)
    }

    fn set_string(&mut self, vrs: &[u32], values: &[CString]) -> Result<(), CallError> {
        assert_eq!(vrs.len(), values.len(), "one value per reference");
        self.health.alive("fmi2SetString")?;
        let v: Vec<c::fmi2String> = values.iter().map(|s| s.as_ptr()).collect();
        let s = unsafe { self.binding.fmi2SetString(self.component, vrs.as_ptr(), vrs.len(), v.as_ptr()) };
        self.health.check("fmi2SetString", s)
    }

    fn get_real(&mut self, vrs: &[u32], values: &mut [f64]) -> Result<(), CallError> {
        assert_eq!(vrs.len(), values.len(), "one value per reference");
        self.health.alive("fmi2GetReal")?;
        let s = unsafe { self.binding.fmi2GetReal(self.component, vrs.as_ptr(), vrs.len(), values.as_mut_ptr()) };
        self.health.check("fmi2GetReal", s)
    }

    fn do_step(&mut self, t_s: f64, h_s: f64) -> Result<(), CallError> {
        self.health.alive("fmi2DoStep")?;
        // noSetFMUStatePriorToCurrentPoint false: `fmu check` and the state
        // round trips restore earlier states.
        let s = unsafe { self.binding.fmi2DoStep(self.component, t_s, h_s, 0) };
        self.health.check("fmi2DoStep", s)
    }

    fn get_state(&mut self) -> Result<SavedState, CallError> {
        self.has_states("fmi2GetFMUstate")?;
        let mut state: c::fmi2FMUstate = std::ptr::null_mut();
        let s = unsafe { self.binding.fmi2GetFMUstate(self.component, &mut state) };
        self.health.check("fmi2GetFMUstate", s)?;
        self.states.push(state);
        Ok(SavedState(self.states.len() - 1))
    }

    fn set_state(&mut self, state: SavedState) -> Result<(), CallError> {
        self.has_states("fmi2SetFMUstate")?;
        let ptr = saved_state(&self.states, "fmi2SetFMUstate", state)?;
        let s = unsafe { self.binding.fmi2SetFMUstate(self.component, ptr) };
        self.health.check("fmi2SetFMUstate", s)
    }

    fn serialize_state(&mut self, state: SavedState) -> Result<Vec<u8>, CallError> {
        self.has_states("fmi2SerializeFMUstate")?;
        let ptr = saved_state(&self.states, "fmi2SerializeFMUstate", state)?;
        let mut size = 0usize;
        let s = unsafe { self.binding.fmi2SerializedFMUstateSize(self.component, ptr, &mut size) };
        self.health.check("fmi2SerializedFMUstateSize", s)?;
        let mut bytes = vec![0u8; size];
        let s = unsafe { self.binding.fmi2SerializeFMUstate(self.component, ptr, bytes.as_mut_ptr().cast(), size) };
        self.health.check("fmi2SerializeFMUstate", s)?;
        Ok(bytes)
    }

    fn deserialize_state(&mut self, bytes: &[u8]) -> Result<SavedState, CallError> {
        self.has_states("fmi2DeSerializeFMUstate")?;
        let mut state: c::fmi2FMUstate = std::ptr::null_mut();
        let s = unsafe {
            self.binding.fmi2DeSerializeFMUstate(self.component, bytes.as_ptr().cast(), bytes.len(), &mut state)
        };
        self.health.check("fmi2DeSerializeFMUstate", s)?;
        self.states.push(state);
        Ok(SavedState(self.states.len() - 1))
    }
}

impl Drop for Slave {
    fn drop(&mut self) {
        if self.health.dead() {
            return;
        }
        // SAFETY: the component is live; each state was handed out by it.
        unsafe {
            if self.binding.fmi2FreeFMUstate.is_ok() {
                for state in &mut self.states {
                    self.binding.fmi2FreeFMUstate(self.component, state);
                }
            }
            self.binding.fmi2FreeInstance(self.component);
        }
    }
}
