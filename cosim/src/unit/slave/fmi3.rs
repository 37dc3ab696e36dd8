//! One FMI 3.0 Co-Simulation instance, called through the FMU's own
//! function table (`fmi_sys`'s bindings), behind the same [`Instance`]
//! calls as an FMI 2.0 one.
//!
//! The instance is made with `eventModeUsed` and `earlyReturnAllowed`
//! false and no intermediate update: the co-simulation the testbed's
//! scheduler runs (a step is taken whole or fails). Its logger is ours,
//! with the instance's [`LogSink`] as the environment, so each instance's
//! messages stay apart whichever thread the FMU logs from; unlike FMI 2.0's
//! it is not variadic, so no C shim is needed.
//!
//! Only the functions the testbed needs are called (PythonFMU3 aborts the
//! process in those it leaves unimplemented, Float32 and the small
//! integers among them).

use std::ffi::{CString, c_char, c_void};

use fmi_sys::fmi3 as c;

use super::{
    Binary, CallError, Health, Instance, InstantiateError, LogSink, SavedState, Standard, Status, c_text, no_states,
    not_fatal, saved_state, with_python_runtime,
};

/// The FMU's `logMessage` calls land here; any pointer may be NULL. Must
/// not unwind into C.
unsafe extern "C" fn log_message(
    environment: c::fmi3InstanceEnvironment,
    status: c::fmi3Status,
    category: c::fmi3String,
    message: c::fmi3String,
) {
    if environment.is_null() {
        return;
    }
    // SAFETY: the environment is the `LogSink` its instance owns, boxed and
    // alive until after fmi3FreeInstance.
    let sink = unsafe { &*(environment as *const LogSink) };
    let _ = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
        sink.record(Status::of(status), Standard::Fmi3, "", &c_text(category), &c_text(message));
    }));
}

/// The functions the testbed calls; checked at load, so that no call meets
/// a missing one.
fn missing_functions(b: &c::Fmi3Binding) -> Vec<&'static str> {
    let required = [
        ("fmi3InstantiateCoSimulation", b.fmi3InstantiateCoSimulation.is_ok()),
        ("fmi3FreeInstance", b.fmi3FreeInstance.is_ok()),
        ("fmi3EnterInitializationMode", b.fmi3EnterInitializationMode.is_ok()),
        ("fmi3ExitInitializationMode", b.fmi3ExitInitializationMode.is_ok()),
        ("fmi3SetFloat64", b.fmi3SetFloat64.is_ok()),
        ("fmi3SetInt32", b.fmi3SetInt32.is_ok()),
        ("fmi3SetInt64", b.fmi3SetInt64.is_ok()),
        ("fmi3SetBoolean", b.fmi3SetBoolean.is_ok()),
        ("fmi3SetString", b.fmi3SetString.is_ok()),
        ("fmi3GetFloat64", b.fmi3GetFloat64.is_ok()),
        ("fmi3DoStep", b.fmi3DoStep.is_ok()),
    ];
    required.into_iter().filter(|(_, ok)| !ok).map(|(name, _)| name).collect()
}

/// One FMI 3.0 instance. Frees its saved states and itself when dropped,
/// unless a call returned fmi3Fatal: FMI 3.0 §2.2.3 then allows no further
/// call, not even fmi3FreeInstance, so the instance is leaked.
pub struct Slave3 {
    binding: c::Fmi3Binding,
    instance: c::fmi3Instance,
    health: Health,
    states: Vec<c::fmi3FMUState>,
    start_time_s: f64,
}

// SAFETY: an FMI 3.0 instance may be used from any thread, one call at a
// time, which `&mut self` on every call ensures.
unsafe impl Send for Slave3 {}

impl Slave3 {
    /// Instantiates the FMU's co-simulation model (see
    /// `super::fmi2::Slave::instantiate` for the Python runtime).
    pub fn instantiate(binary: &Binary, name: &str, logging_on: bool, echo: bool) -> Result<Self, InstantiateError> {
        with_python_runtime(|| Self::instantiate_once(binary, name, logging_on, echo))
    }

    fn instantiate_once(binary: &Binary, name: &str, logging_on: bool, echo: bool) -> Result<Self, InstantiateError> {
        not_fatal(&binary.library)?;
        // SAFETY: loading the FMU's binary runs its initialisers, which the
        // FMI standard leaves to the FMU; nothing else is assumed.
        let binding =
            unsafe { c::Fmi3Binding::new(&binary.library) }.map_err(|e| InstantiateError::Binary(e.to_string()))?;
        let missing = missing_functions(&binding);
        if !missing.is_empty() {
            return Err(InstantiateError::MissingFunctions(missing));
        }
        let log = Box::new(LogSink::new(name, echo));
        let cstr = |s: &str, what: &'static str| CString::new(s).map_err(|_| InstantiateError::NulByte(what));
        let instance_name = cstr(name, "instance name")?;
        let token = cstr(&binary.guid, "instantiation token")?;
        let resources = cstr(&binary.resources, "resource path")?;
        // SAFETY: every pointer is valid for the call; the log outlives the
        // instance.
        let instance = unsafe {
            binding.fmi3InstantiateCoSimulation(
                instance_name.as_ptr(),
                token.as_ptr(),
                resources.as_ptr(),
                false,
                logging_on,
                false,
                false,
                std::ptr::null(),
                0,
                &*log as *const LogSink as *mut c_void,
                Some(log_message),
                None,
            )
        };
        if instance.is_null() {
            return Err(InstantiateError::Refused { call: "fmi3InstantiateCoSimulation", logged: log.take() });
        }
        Ok(Self { binding, instance, health: Health::new(log, binary), states: Vec::new(), start_time_s: 0.0 })
    }

    fn has_states(&self, call: &'static str) -> Result<(), CallError> {
        let b = &self.binding;
        let all = b.fmi3GetFMUState.is_ok()
            && b.fmi3SetFMUState.is_ok()
            && b.fmi3FreeFMUState.is_ok()
            && b.fmi3SerializedFMUStateSize.is_ok()
            && b.fmi3SerializeFMUState.is_ok()
            && b.fmi3DeserializeFMUState.is_ok();
        if all { self.health.alive(call) } else { Err(no_states(call)) }
    }
}

impl Instance for Slave3 {
    /// FMI 3.0 has no fmi3SetupExperiment: the start time goes to
    /// fmi3EnterInitializationMode.
    fn setup_experiment(&mut self, start_time_s: f64) -> Result<(), CallError> {
        self.health.alive("fmi3EnterInitializationMode")?;
        self.start_time_s = start_time_s;
        Ok(())
    }

    fn enter_initialization_mode(&mut self) -> Result<(), CallError> {
        self.health.alive("fmi3EnterInitializationMode")?;
        let s = unsafe {
            self.binding.fmi3EnterInitializationMode(self.instance, false, 0.0, self.start_time_s, false, 0.0)
        };
        self.health.check("fmi3EnterInitializationMode", s)
    }

    fn exit_initialization_mode(&mut self) -> Result<(), CallError> {
        self.health.alive("fmi3ExitInitializationMode")?;
        let s = unsafe { self.binding.fmi3ExitInitializationMode(self.instance) };
        self.health.check("fmi3ExitInitializationMode", s)
    }

    fn set_real(&mut self, vrs: &[u32], values: &[f64]) -> Result<(), CallError> {
        assert_eq!(vrs.len(), values.len(), "one value per reference");
        self.health.alive("fmi3SetFloat64")?;
        let n = vrs.len();
        let s = unsafe { self.binding.fmi3SetFloat64(self.instance, vrs.as_ptr(), n, values.as_ptr(), n) };
        self.health.check("fmi3SetFloat64", s)
    }

    fn set_integer(&mut self, vrs: &[u32], values: &[i32]) -> Result<(), CallError> {
        assert_eq!(vrs.len(), values.len(), "one value per reference");
        self.health.alive("fmi3SetInt32")?;
        let n = vrs.len();
        let s = unsafe { self.binding.fmi3SetInt32(self.instance, vrs.as_ptr(), n, values.as_ptr(), n) };
        self.health.check("fmi3SetInt32", s)
    }

    /// FMI 3.0 sets enumerations as Int64 (§2.2.6.2).
    fn set_enumeration(&mut self, vrs: &[u32], values: &[i32]) -> Result<(), CallError> {
        assert_eq!(vrs.len(), values.len(), "one value per reference");
        self.health.alive("fmi3SetInt64")?;
        let wide: Vec<i64> = values.iter().map(|&v| i64::from(v)).collect();
        let n = vrs.len();
        let s = unsafe { self.binding.fmi3SetInt64(self.instance, vrs.as_ptr(), n, wide.as_ptr(), n) };
        self.health.check("fmi3SetInt64", s)
    }

    fn set_boolean(&mut self, vrs: &[u32], values: &[bool]) -> Result<(), CallError> {
        assert_eq!(vrs.len(), values.len(), "one value per reference");
        self.health.alive("fmi3SetBoolean")?;
        let n = vrs.len();
        let s = unsafe { self.binding.fmi3SetBoolean(self.instance, vrs.as_ptr(), n, values.as_ptr(), n) };
        self.health.check("fmi3SetBoolean", s)
    }

    fn set_string(&mut self, vrs: &[u32], values: &[CString]) -> Result<(), CallError> {
        assert_eq!(vrs.len(), values.len(), "one value per reference");
        self.health.alive("fmi3SetString")?;
        let v: Vec<*const c_char> = values.iter().map(|s| s.as_ptr()).collect();
        let n = vrs.len();
        let s = unsafe { self.binding.fmi3SetString(self.instance, vrs.as_ptr(), n, v.as_ptr(), n) };
        self.health.check("fmi3SetString", s)
    }

    fn get_real(&mut self, vrs: &[u32], values: &mut [f64]) -> Result<(), CallError> {
        assert_eq!(vrs.len(), values.len(), "one value per reference");
        self.health.alive("fmi3GetFloat64")?;
        let n = vrs.len();
        let s = unsafe { self.binding.fmi3GetFloat64(self.instance, vrs.as_ptr(), n, values.as_mut_ptr(), n) };
        self.health.check("fmi3GetFloat64", s)
    }

    /// One whole step. The flags start false (an FMU that never writes
    /// them, as PythonFMU3's, reads as one that has nothing to say); an FMU
    /// that asks to end the run, or returns early although the instance
    /// does not allow it, fails the step with what it said.
    fn do_step(&mut self, t_s: f64, h_s: f64) -> Result<(), CallError> {
        let call = "fmi3DoStep";
        self.health.alive(call)?;
        let (mut event, mut terminate, mut early, mut last) = (false, false, false, t_s);
        let s = unsafe {
            self.binding.fmi3DoStep(self.instance, t_s, h_s, false, &mut event, &mut terminate, &mut early, &mut last)
        };
        self.health.check(call, s)?;
        let refused = |why: String| Err(CallError::new(call, Status::Error, Some(why)));
        if terminate {
            return refused(format!("the FMU asked to terminate the simulation at t = {last} s (terminateSimulation)"));
        }
        if early {
            return refused(format!(
                "the FMU returned early at t = {last} s of a step to {} s, which earlyReturnAllowed = false forbids",
                t_s + h_s
            ));
        }
        if event {
            return refused("the FMU asked for event handling, which eventModeUsed = false forbids".into());
        }
        Ok(())
    }

    fn get_state(&mut self) -> Result<SavedState, CallError> {
        self.has_states("fmi3GetFMUState")?;
        let mut state: c::fmi3FMUState = std::ptr::null_mut();
        let s = unsafe { self.binding.fmi3GetFMUState(self.instance, &mut state) };
        self.health.check("fmi3GetFMUState", s)?;
        self.states.push(state);
        Ok(SavedState(self.states.len() - 1))
    }

    fn set_state(&mut self, state: SavedState) -> Result<(), CallError> {
        self.has_states("fmi3SetFMUState")?;
        let ptr = saved_state(&self.states, "fmi3SetFMUState", state)?;
        let s = unsafe { self.binding.fmi3SetFMUState(self.instance, ptr) };
        self.health.check("fmi3SetFMUState", s)
    }

    fn serialize_state(&mut self, state: SavedState) -> Result<Vec<u8>, CallError> {
        self.has_states("fmi3SerializeFMUState")?;
        let ptr = saved_state(&self.states, "fmi3SerializeFMUState", state)?;
        let mut size = 0usize;
        let s = unsafe { self.binding.fmi3SerializedFMUStateSize(self.instance, ptr, &mut size) };
        self.health.check("fmi3SerializedFMUStateSize", s)?;
        let mut bytes = vec![0u8; size];
        let s = unsafe { self.binding.fmi3SerializeFMUState(self.instance, ptr, bytes.as_mut_ptr(), size) };
        self.health.check("fmi3SerializeFMUState", s)?;
        Ok(bytes)
    }

    fn deserialize_state(&mut self, bytes: &[u8]) -> Result<SavedState, CallError> {
        self.has_states("fmi3DeserializeFMUState")?;
        let mut state: c::fmi3FMUState = std::ptr::null_mut();
        let s = unsafe { self.binding.fmi3DeserializeFMUState(self.instance, bytes.as_ptr(), bytes.len(), &mut state) };
        self.health.check("fmi3DeserializeFMUState", s)?;
        self.states.push(state);
        Ok(SavedState(self.states.len() - 1))
    }
}

impl Drop for Slave3 {
    fn drop(&mut self) {
        if self.health.dead() {
            return;
        }
        // SAFETY: the instance is live; each state was handed out by it.
        unsafe {
            if self.binding.fmi3FreeFMUState.is_ok() {
                for state in &mut self.states {
                    self.binding.fmi3FreeFMUState(self.instance, state);
                }
            }
            self.binding.fmi3FreeInstance(self.instance);
        }
    }
}
