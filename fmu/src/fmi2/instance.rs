//! One FMU instance: a model, the state it is in and what each call does to
//! that state, in safe Rust. `exports` turns C calls into calls on this type
//! and refuses, before any of them runs, a call the state does not allow
//! ([`super::state_machine::check`]); what is left to check here is which
//! variables a get or set may touch.

use std::ffi::{CStr, c_char};
use std::path::PathBuf;
use std::sync::{Mutex, MutexGuard};

use super::ffi::{fmi2Error, fmi2OK, fmi2Status, fmi2Warning};
use serde::{Deserialize, Serialize};

use super::error::{Api, CallError, InstantiateError, Standard, Unsettable};
use super::logging::{CATEGORIES, Logger};
use super::model::Fmi2Model;
use super::model::time_value_reference;
use super::state;
use super::state_machine::{self, Phase};
use super::variables::{Causality, Kind, Variable};

/// What a call returns: its value, or why it failed (which the master's
/// logger receives as the error's text).
pub type CallResult<T = ()> = Result<T, CallError>;

/// The heap object behind an `fmi2Component`.
pub struct Instance<M: Fmi2Model> {
    inner: Mutex<Inner<M>>,
}

/// Everything an instance is, behind one lock so that each instance is
/// thread-safe on its own.
pub struct Inner<M: Fmi2Model> {
    pub logger: Logger,
    pub guid: String,
    pub resource_dir: Option<PathBuf>,
    pub core: Core<M>,
}

/// The part of an instance an FMU state saves and restores.
#[derive(Clone, Serialize, Deserialize)]
#[serde(bound = "")]
pub struct Core<M: Fmi2Model> {
    pub phase: Phase,
    pub start_time_s: f64,
    pub time_s: f64,
    pub model: M,
}

/// The heap object behind an `fmi2FMUstate`.
pub struct Snapshot<M: Fmi2Model> {
    pub core: Core<M>,
}

impl<M: Fmi2Model> Instance<M> {
    pub fn new(logger: Logger, guid: String, resource_dir: Option<PathBuf>) -> Self {
        let core = Core { phase: Phase::Instantiated, start_time_s: 0.0, time_s: 0.0, model: M::new() };
        Self { inner: Mutex::new(Inner { logger, guid, resource_dir, core }) }
    }

    /// The lock, recovered if a panic poisoned it (the call that panicked has
    /// already moved the instance to the error state).
    pub fn lock(&self) -> MutexGuard<'_, Inner<M>> {
        self.inner.lock().unwrap_or_else(|poisoned| poisoned.into_inner())
    }
}

/// The type a master reads and writes `v` as, in the words of `api`'s
/// standard: FMI 2.0 reads enumerations as Integers, FMI 3.0 as Int64s.
pub fn access_type<M>(v: &Variable<M>, api: Api) -> &'static str {
    match (&v.kind, api.standard) {
        (Kind::Real { .. }, Standard::Fmi2) => "Real",
        (Kind::Real { .. }, Standard::Fmi3) => "Float64",
        (Kind::Integer { .. } | Kind::Enumeration { .. }, Standard::Fmi2) => "Integer",
        (Kind::Integer { .. }, Standard::Fmi3) => "Int32",
        (Kind::Enumeration { .. }, Standard::Fmi3) => "Int64",
        (Kind::Boolean { .. }, _) => "Boolean",
    }
}

/// Whether `vr` is FMI 3.0's independent variable, `time`, which has no row
/// in the table ([`time_value_reference`]).
fn is_time<M: Fmi2Model>(function: Api, vr: u32) -> bool {
    function.standard == Standard::Fmi3 && vr == time_value_reference::<M>()
}

/// Parses FMI 3.0's `resourcePath`: an absolute path, or nothing.
pub fn resource_path(path: Option<&str>) -> Result<Option<PathBuf>, InstantiateError> {
    let Some(path) = path.filter(|p| !p.is_empty()) else { return Ok(None) };
    if !path.starts_with('/') {
        return Err(InstantiateError::ResourcePath { path: path.to_string() });
    }
    let trimmed = path.trim_end_matches('/');
    Ok(Some(PathBuf::from(if trimmed.is_empty() { "/" } else { trimmed })))
}

/// Parses `fmuResourceLocation`: a `file:` URI with or without a trailing
/// '/', or nothing.
pub fn resource_dir(uri: Option<&str>) -> Result<Option<PathBuf>, InstantiateError> {
    let Some(uri) = uri.filter(|u| !u.is_empty()) else { return Ok(None) };
    let path = uri
        .strip_prefix("file://localhost/")
        .map(|p| format!("/{p}"))
        .or_else(|| uri.strip_prefix("file:///").map(|p| format!("/{p}")))
        .or_else(|| uri.strip_prefix("file:/").map(|p| format!("/{p}")))
        .ok_or_else(|| InstantiateError::ResourceLocation { uri: uri.to_string() })?;
    let decoded = percent_encoding::percent_decode_str(&path).decode_utf8_lossy();
    let trimmed = decoded.trim_end_matches('/');
    Ok(Some(PathBuf::from(if trimmed.is_empty() { "/" } else { trimmed })))
}

// The calls below run only once `exports` has found them allowed in the
// current state; none checks the state machine's table again.
impl<M: Fmi2Model> Inner<M> {
    pub fn warn(&self, message: &str) {
        self.logger.log(fmi2Warning, "logStatusWarning", message);
    }

    pub fn event(&self, message: &str) {
        if self.logger.events {
            self.logger.log(fmi2OK, "logEvents", message);
        }
    }

    /// `fmi2SetDebugLogging` and `fmi3SetDebugLogging`: all categories, or
    /// those named; an unknown name is a warning (`function` names the call).
    ///
    /// # Safety
    /// Each category is NULL or a NUL-terminated string.
    pub unsafe fn set_debug_logging(&mut self, on: bool, categories: &[*const c_char], function: &str) -> fmi2Status {
        if categories.is_empty() {
            self.logger.debug = on;
            self.logger.events = on;
            return fmi2OK;
        }
        let mut unknown = Vec::new();
        for &cat in categories {
            // SAFETY: per the contract.
            let name = (!cat.is_null()).then(|| unsafe { CStr::from_ptr(cat) }.to_str().ok()).flatten();
            match name {
                Some("logEvents") => self.logger.events = on,
                Some(c) if CATEGORIES.iter().any(|(n, _)| *n == c) => self.logger.debug = on,
                other => unknown.push(other.unwrap_or("(NULL)").to_string()),
            }
        }
        if unknown.is_empty() {
            return fmi2OK;
        }
        let known: Vec<&str> = CATEGORIES.iter().map(|(n, _)| *n).collect();
        self.warning(&format!("{function}: unknown categories {unknown:?} ignored; known: {}", known.join(", ")))
    }

    fn variable(&self, vr: u32, want: &'static str, function: Api) -> CallResult<&'static Variable<M>> {
        if is_time::<M>(function, vr) {
            return Err(CallError::Independent { function, vr });
        }
        let v = M::variables().get(vr as usize).ok_or(CallError::UnknownValueReference {
            function,
            vr,
            count: M::variables().len(),
        })?;
        let is = access_type(v, function);
        if is != want {
            return Err(CallError::WrongType { function, vr, name: v.name, is, want });
        }
        Ok(v)
    }

    /// The table has let the call through, but footnote 2 still limits what
    /// initialization mode can serve.
    fn before_read(&mut self, vrs: &[u32], function: Api) -> CallResult {
        let phase = self.core.phase;
        // FMI 3.0 has no such footnote: wherever its table allows a get,
        // every variable is readable (the start values in Instantiated).
        let footnoted = function.standard == Standard::Fmi2;
        for &vr in vrs.iter().filter(|_| footnoted) {
            // An unknown value reference is reported by the read itself.
            let Some(v) = M::variables().get(vr as usize) else { continue };
            if !state_machine::gettable(v.causality, phase) {
                return Err(CallError::NotGettable { function, name: v.name, vr, phase });
            }
        }
        let reads_output =
            vrs.iter().any(|&vr| M::variables().get(vr as usize).is_some_and(|v| v.causality == Causality::Output));
        if phase == Phase::InitializationMode && reads_output {
            self.core.model.update_calculated().map_err(|e| CallError::Model { function, error: Box::new(e) })?;
        }
        Ok(())
    }

    fn check_settable(&self, v: &Variable<M>, vr: u32, function: Api) -> CallResult {
        let phase = self.core.phase;
        if v.has_setter() && state_machine::settable(v.causality, v.variability, v.initial, phase) {
            return Ok(());
        }
        let why = match (v.causality, phase) {
            (Causality::Output | Causality::Local, _) => Unsettable::Computed,
            (Causality::Parameter, Phase::StepComplete) => Unsettable::FixedParameter,
            (Causality::Input, Phase::Instantiated) => Unsettable::InputTooEarly,
            (_, phase) => Unsettable::InState(phase),
        };
        Err(CallError::NotSettable { function, name: v.name, vr, why })
    }

    /// Reads Real (FMI 2.0) or Float64 (FMI 3.0) variables.
    pub fn get_real(&mut self, function: Api, vrs: &[u32], out: &mut [f64]) -> CallResult {
        self.before_read(vrs, function)?;
        let want = function.real_type();
        for (i, &vr) in vrs.iter().enumerate() {
            if is_time::<M>(function, vr) {
                out[i] = self.core.time_s;
                continue;
            }
            let v = self.variable(vr, want, function)?;
            let Kind::Real { get, .. } = v.kind else { unreachable!() };
            out[i] = get(&self.core.model, v.index);
        }
        Ok(())
    }

    /// Reads integers as `want` names them: `Integer` (FMI 2.0, enumerations
    /// too), `Int32` or `Int64` (FMI 3.0, whose enumerations are Int64).
    pub fn get_integer<T: From<i32>>(
        &mut self,
        function: Api,
        want: &'static str,
        vrs: &[u32],
        out: &mut [T],
    ) -> CallResult {
        self.before_read(vrs, function)?;
        for (i, &vr) in vrs.iter().enumerate() {
            let v = self.variable(vr, want, function)?;
            out[i] = T::from(match v.kind {
                Kind::Integer { get, .. } | Kind::Enumeration { get, .. } => get(&self.core.model, v.index),
                _ => unreachable!(),
            });
        }
        Ok(())
    }

    pub fn get_boolean(&mut self, function: Api, vrs: &[u32], out: &mut [bool]) -> CallResult {
        self.before_read(vrs, function)?;
        for (i, &vr) in vrs.iter().enumerate() {
            let v = self.variable(vr, "Boolean", function)?;
            let Kind::Boolean { get, .. } = v.kind else { unreachable!() };
            out[i] = get(&self.core.model, v.index);
        }
        Ok(())
    }

    /// Every value is checked before any is applied, so a refused call
    /// changes nothing.
    pub fn set_real(&mut self, function: Api, vrs: &[u32], values: &[f64]) -> CallResult {
        let want = function.real_type();
        let mut setters = Vec::with_capacity(vrs.len());
        for (&vr, &value) in vrs.iter().zip(values) {
            let v = self.variable(vr, want, function)?;
            self.check_settable(v, vr, function)?;
            let Kind::Real { set: Some(set), min, max, finite_only, .. } = v.kind else { unreachable!() };
            if finite_only && !value.is_finite() {
                return Err(CallError::NotFinite { function, name: v.name, value });
            }
            if min.is_some_and(|m| value < m) || max.is_some_and(|m| value > m) {
                return Err(CallError::RealOutOfRange { function, name: v.name, value, min, max });
            }
            setters.push((set, v.index, value));
        }
        for (set, index, value) in setters {
            set(&mut self.core.model, index, value);
        }
        Ok(())
    }

    /// Sets integers as `want` names them (see [`Inner::get_integer`]).
    pub fn set_integer<T: Copy + Into<i64>>(
        &mut self,
        function: Api,
        want: &'static str,
        vrs: &[u32],
        values: &[T],
    ) -> CallResult {
        let mut setters = Vec::with_capacity(vrs.len());
        for (&vr, &value) in vrs.iter().zip(values) {
            let v = self.variable(vr, want, function)?;
            self.check_settable(v, vr, function)?;
            let value: i64 = value.into();
            match v.kind {
                Kind::Integer { set: Some(set), min, max, .. } => {
                    let fits = i32::try_from(value)
                        .ok()
                        .filter(|x| !(min.is_some_and(|m| *x < m) || max.is_some_and(|m| *x > m)));
                    let Some(value) = fits else {
                        return Err(CallError::IntegerOutOfRange { function, name: v.name, value });
                    };
                    setters.push((set, v.index, value));
                }
                Kind::Enumeration { set: Some(set), declared_type, .. } => {
                    let item = i32::try_from(value).ok().filter(|x| declared_type.contains(*x));
                    let Some(value) = item else {
                        return Err(CallError::NotAnItem { function, name: v.name, value, enumeration: declared_type });
                    };
                    setters.push((set, v.index, value));
                }
                _ => unreachable!(),
            }
        }
        for (set, index, value) in setters {
            set(&mut self.core.model, index, value);
        }
        Ok(())
    }

    pub fn set_boolean(&mut self, function: Api, vrs: &[u32], values: &[bool]) -> CallResult {
        let mut setters = Vec::with_capacity(vrs.len());
        for (&vr, &value) in vrs.iter().zip(values) {
            let v = self.variable(vr, "Boolean", function)?;
            self.check_settable(v, vr, function)?;
            let Kind::Boolean { set: Some(set), .. } = v.kind else { unreachable!() };
            setters.push((set, v.index, value));
        }
        for (set, index, value) in setters {
            set(&mut self.core.model, index, value);
        }
        Ok(())
    }

    /// Refuses each value reference of a call for a type this FMU has no
    /// variables of: unknown, or of another type. An empty call succeeds.
    pub fn none_of_type(&self, function: Api, want: &'static str, vrs: &[u32]) -> CallResult {
        match vrs.first() {
            None => Ok(()),
            Some(&vr) => self.variable(vr, want, function).map(|_| ()),
        }
    }

    pub fn setup_experiment(&mut self, function: Api, start_time_s: f64) -> CallResult {
        if !start_time_s.is_finite() {
            return Err(CallError::StartTime { function, start_time_s });
        }
        self.core.start_time_s = start_time_s;
        self.core.time_s = start_time_s;
        Ok(())
    }

    pub fn enter_initialization(&mut self) -> CallResult {
        self.core.phase = Phase::InitializationMode;
        self.event("entered initialization mode");
        Ok(())
    }

    pub fn exit_initialization(&mut self, function: Api) -> CallResult {
        self.core
            .model
            .exit_initialization(self.core.start_time_s)
            .map_err(|e| CallError::Model { function, error: Box::new(e) })?;
        self.core.phase = Phase::StepComplete;
        self.event("initialized");
        Ok(())
    }

    pub fn do_step(&mut self, function: Api, t_s: f64, h_s: f64) -> CallResult {
        if !(h_s.is_finite() && h_s > 0.0) {
            return Err(CallError::StepSize { function, h_s });
        }
        let now = self.core.time_s;
        if !t_s.is_finite() || (t_s - now).abs() > 1e-9 * now.abs().max(1.0) {
            return Err(CallError::TimeMismatch { function, t_s, now_s: now });
        }
        if let Err(e) = self.core.model.do_step(t_s, h_s) {
            self.core.phase = Phase::Error;
            return Err(CallError::Step { function, t_s, error: Box::new(e) });
        }
        self.core.time_s = t_s + h_s;
        Ok(())
    }

    pub fn terminate(&mut self) -> CallResult {
        self.core.phase = Phase::Terminated;
        self.event("terminated");
        Ok(())
    }

    pub fn reset(&mut self) {
        self.core = Core { phase: Phase::Instantiated, start_time_s: 0.0, time_s: 0.0, model: M::new() };
        self.event("reset to the start values");
    }

    pub fn snapshot(&self) -> Snapshot<M> {
        Snapshot { core: self.core.clone() }
    }

    pub fn restore(&mut self, s: &Snapshot<M>) {
        self.core = s.core.clone();
    }

    pub fn serialize(&self, s: &Snapshot<M>) -> CallResult<Vec<u8>> {
        let payload = postcard::to_stdvec(&s.core).map_err(CallError::Serialize)?;
        Ok(state::frame(&self.guid, &payload))
    }

    pub fn deserialize(&self, function: Api, bytes: &[u8]) -> CallResult<Snapshot<M>> {
        let payload = state::unframe(&self.guid, bytes).map_err(|error| CallError::Frame { function, error })?;
        let core: Core<M> = postcard::from_bytes(payload).map_err(|error| CallError::Decode { function, error })?;
        // Only a crafted buffer can get here with such a phase; restored, it
        // would leave the instance where the table lets nothing out.
        if !Phase::ENTERED.contains(core.phase) {
            return Err(CallError::NeverEntered { function, phase: core.phase });
        }
        Ok(Snapshot { core })
    }

    /// `fmi2Warning` (or `fmi3Warning`, the same number) for a call that
    /// did something, but not all it was asked.
    pub fn warning(&self, message: &str) -> fmi2Status {
        self.warn(message);
        fmi2Warning
    }

    /// `fmi2Error` (or `fmi3Error`) for a call that failed, logged with why.
    pub fn fail(&self, e: &CallError) -> fmi2Status {
        self.logger.error(e);
        fmi2Error
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn resource_locations_with_and_without_a_trailing_slash() {
        assert_eq!(resource_dir(Some("file:///tmp/fmu/resources")).unwrap(), Some(PathBuf::from("/tmp/fmu/resources")));
        assert_eq!(
            resource_dir(Some("file:///tmp/fmu/resources/")).unwrap(),
            Some(PathBuf::from("/tmp/fmu/resources"))
        );
        assert_eq!(resource_dir(Some("file:/tmp/a%20b/")).unwrap(), Some(PathBuf::from("/tmp/a b")));
        assert_eq!(resource_dir(Some("file://localhost/tmp/x")).unwrap(), Some(PathBuf::from("/tmp/x")));
        assert_eq!(resource_dir(None).unwrap(), None);
        assert_eq!(
            resource_dir(Some("http://example.com/r")).unwrap_err().to_string(),
            "fmuResourceLocation `http://example.com/r` is not a file: URI"
        );
    }
}
