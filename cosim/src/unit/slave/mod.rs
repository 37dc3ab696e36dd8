//! An FMU instance the master calls, whichever FMI standard its binary is
//! packed for and wherever it lives: the calls ([`Instance`]), their
//! results and failures, the binary a process loads, and the log each
//! instance keeps. [`fmi2`] and [`fmi3`] implement it in this process;
//! `super::host` in a host process of its own.

use std::ffi::{CStr, CString, c_char};
use std::sync::Mutex;

pub mod fmi2;
pub mod fmi3;

/// The FMI standard an FMU is packed for.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Standard {
    #[default]
    Fmi2,
    Fmi3,
}

impl Standard {
    pub fn name(self) -> &'static str {
        match self {
            Standard::Fmi2 => "FMI 2.0",
            Standard::Fmi3 => "FMI 3.0",
        }
    }
}

/// What an FMI call returned.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Status {
    Ok,
    Warning,
    Discard,
    Error,
    Fatal,
    Pending,
}

impl Status {
    /// The status a call returned: `fmi2Status` or `fmi3Status`, whose
    /// five share their numbers (0 OK … 4 fatal; 5 is FMI 2.0's pending).
    pub(crate) fn of(s: u32) -> Self {
        match s {
            0 => Status::Ok,
            1 => Status::Warning,
            2 => Status::Discard,
            3 => Status::Error,
            5 => Status::Pending,
            // fmi2Fatal, and anything the standard does not define.
            _ => Status::Fatal,
        }
    }

    pub fn name(self) -> &'static str {
        self.name_in(Standard::Fmi2)
    }

    /// The status's C name in `standard` (FMI 3.0 has no pending).
    pub fn name_in(self, standard: Standard) -> &'static str {
        match (self, standard) {
            (Status::Ok, Standard::Fmi2) => "fmi2OK",
            (Status::Warning, Standard::Fmi2) => "fmi2Warning",
            (Status::Discard, Standard::Fmi2) => "fmi2Discard",
            (Status::Error, Standard::Fmi2) => "fmi2Error",
            (Status::Fatal, Standard::Fmi2) => "fmi2Fatal",
            (Status::Pending, Standard::Fmi2) => "fmi2Pending",
            (Status::Ok, Standard::Fmi3) => "fmi3OK",
            (Status::Warning, Standard::Fmi3) => "fmi3Warning",
            (Status::Discard, Standard::Fmi3) => "fmi3Discard",
            (Status::Error, Standard::Fmi3) => "fmi3Error",
            (Status::Fatal | Status::Pending, Standard::Fmi3) => "fmi3Fatal",
        }
    }
}

/// The standard a C function belongs to, by its name: every call an
/// instance reports is named by its C symbol (`fmi2DoStep`, `fmi3DoStep`).
fn standard_of(call: &str) -> Standard {
    if call.starts_with("fmi3") { Standard::Fmi3 } else { Standard::Fmi2 }
}

/// An FMI call that did not return fmi2OK or fmi2Warning.
#[derive(Debug, Clone, PartialEq)]
pub struct CallError {
    pub call: &'static str,
    pub status: Status,
    /// The FMU's last warning or error message, if it logged one.
    pub logged: Option<String>,
    /// When the FMU runs in a host process: what became of the host (it
    /// died, hung, or ran into its memory limit), with its last words.
    pub host: Option<Box<super::host_failure::HostFailure>>,
}

impl CallError {
    pub fn new(call: &'static str, status: Status, logged: Option<String>) -> Self {
        Self { call, status, logged, host: None }
    }
}

impl std::fmt::Display for CallError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        if let (Some(host), None) = (&self.host, &self.logged) {
            // The host is gone: the call returned nothing.
            return write!(f, "{} did not return: {host}", self.call);
        }
        write!(f, "{} returned {}", self.call, self.status.name_in(standard_of(self.call)))?;
        if self.status == Status::Pending {
            write!(f, " (asynchronous co-simulation is not supported; step synchronously)")?;
        }
        if let Some(log) = &self.logged {
            write!(f, "; the FMU logged: {log}")?;
        }
        if let Some(host) = &self.host {
            write!(f, "; {host}")?;
        }
        Ok(())
    }
}

/// Why an FMU did not instantiate.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum InstantiateError {
    #[error("not a co-simulation FMU")]
    NotCoSimulation,
    /// The dynamic loader's message (a missing library or symbol).
    #[error("{0}")]
    Binary(String),
    #[error("its binary lacks {}", .0.join(", "))]
    MissingFunctions(Vec<&'static str>),
    #[error("its {0} holds a NUL byte")]
    NulByte(&'static str),
    #[error("{call} returned NULL{}", logged.as_ref().map(|l| format!("; the FMU logged: {l}")).unwrap_or_default())]
    Refused { call: &'static str, logged: Option<String> },
    /// A PythonFMU's binary, and no Python runtime to give it.
    #[error("{binary}: {source}")]
    PythonRuntime { binary: String, source: Box<super::python_runtime::PythonRuntimeError> },
    /// An instance of this binary returned fatal earlier in this process.
    #[error(
        "an instance of {0} returned fatal earlier in this process, and FMI allows no further call on the FMU; \
         run it in a host process (fmu_host = \"process\") to isolate its trials"
    )]
    FatalEarlier(String),
    /// Refused in the host process: its message as it gave it.
    #[error("{0}")]
    InHost(String),
    /// The host process did not start, or died while instantiating.
    #[error("{0}")]
    Host(Box<super::host_failure::HostFailure>),
}

impl InstantiateError {
    /// Whether the loader says the binary wants the Python C API (a
    /// PythonFMU's), which the process can then provide.
    pub fn wants_python(&self) -> bool {
        matches!(self, InstantiateError::Binary(why) if super::python_runtime::is_missing_python(why))
    }
}

impl std::error::Error for CallError {}

/// Where one instance's logger callback writes: its latest warning or
/// error, kept for the error that follows it.
#[derive(Debug, Default)]
pub(crate) struct LogSink {
    last: Mutex<Option<String>>,
    /// The instance's name, for a logger (FMI 3.0's) that is not told it.
    instance: String,
    /// Also write every message to stderr, marked (`LOG_MARK`): in a host
    /// process, whose stderr the master keeps the tail of.
    echo: bool,
}

/// How a host process marks the FMU's logged lines on its stderr.
pub const LOG_MARK: &str = "fmu-log: ";

/// What an FMU passes to its logger: `None` for NULL.
pub(crate) fn c_text(p: *const c_char) -> String {
    if p.is_null() { String::new() } else { unsafe { CStr::from_ptr(p) }.to_string_lossy().into_owned() }
}

impl LogSink {
    pub(crate) fn new(instance: &str, echo: bool) -> Self {
        Self { last: Mutex::new(None), instance: instance.to_string(), echo }
    }

    /// Keeps a warning or an error for the error that follows it, and in a
    /// host process echoes every message to stderr, marked.
    pub(crate) fn record(&self, status: Status, standard: Standard, instance: &str, category: &str, message: &str) {
        let kept = matches!(status, Status::Warning | Status::Error | Status::Fatal | Status::Discard);
        if !kept && !self.echo {
            return;
        }
        let status = status.name_in(standard);
        let instance = if instance.is_empty() { self.instance.as_str() } else { instance };
        let line = match (instance.is_empty(), category.is_empty()) {
            (false, true) => format!("{instance}: [{status}] {message}"),
            (false, false) => format!("{instance}: [{status} {category}] {message}"),
            (true, true) => format!("[{status}] {message}"),
            (true, false) => format!("[{status} {category}] {message}"),
        };
        if self.echo {
            use std::io::Write;
            // One write per line, so that the master reads it whole; a
            // message of several lines stays one marked line.
            let _ = std::io::stderr().write_all(format!("{LOG_MARK}{}\n", line.replace('\n', " | ")).as_bytes());
        }
        if kept && let Ok(mut last) = self.last.lock() {
            *last = Some(line);
        }
    }

    /// The last warning or error, taken.
    pub(crate) fn take(&self) -> Option<String> {
        self.last.lock().ok().and_then(|mut l| l.take())
    }
}

/// The calls a master makes on one co-simulation instance, whether it
/// lives in this process ([`fmi2::Slave`] for FMI 2.0, [`fmi3::Slave3`]
/// for FMI 3.0) or in a host process of its own (`host::HostedSlave`). Each is
/// one FMI call (FMI 3.0's `fmi3EnterInitializationMode` takes the start
/// time `setup_experiment` was given).
pub trait Instance: Send {
    fn setup_experiment(&mut self, start_time_s: f64) -> Result<(), CallError>;
    fn enter_initialization_mode(&mut self) -> Result<(), CallError>;
    fn exit_initialization_mode(&mut self) -> Result<(), CallError>;
    fn set_real(&mut self, vrs: &[u32], values: &[f64]) -> Result<(), CallError>;
    fn set_integer(&mut self, vrs: &[u32], values: &[i32]) -> Result<(), CallError>;
    /// Enumerations: through `fmi2SetInteger`, or FMI 3.0's `fmi3SetInt64`.
    fn set_enumeration(&mut self, vrs: &[u32], values: &[i32]) -> Result<(), CallError>;
    fn set_boolean(&mut self, vrs: &[u32], values: &[bool]) -> Result<(), CallError>;
    fn set_string(&mut self, vrs: &[u32], values: &[CString]) -> Result<(), CallError>;
    fn get_real(&mut self, vrs: &[u32], values: &mut [f64]) -> Result<(), CallError>;
    fn do_step(&mut self, t_s: f64, h_s: f64) -> Result<(), CallError>;
    fn get_state(&mut self) -> Result<SavedState, CallError>;
    fn set_state(&mut self, state: SavedState) -> Result<(), CallError>;
    fn serialize_state(&mut self, state: SavedState) -> Result<Vec<u8>, CallError>;
    fn deserialize_state(&mut self, bytes: &[u8]) -> Result<SavedState, CallError>;
}

/// The FMU binaries that returned fatal in this process: FMI (2.0 §2.1.3,
/// 3.0 §2.2.3) then allows no further call on any instance of the FMU, not
/// even a free or a new instantiation.
static FATAL: Mutex<Vec<std::path::PathBuf>> = Mutex::new(Vec::new());

fn is_fatal(library: &std::path::Path) -> bool {
    FATAL.lock().map(|f| f.iter().any(|l| l == library)).unwrap_or(true)
}

/// Refuses to load a binary that already returned fatal in this process.
pub(crate) fn not_fatal(library: &std::path::Path) -> Result<(), InstantiateError> {
    if is_fatal(library) { Err(InstantiateError::FatalEarlier(library.display().to_string())) } else { Ok(()) }
}

/// What each instance in this process keeps of its calls, whichever
/// standard: the FMU's last warning or error, and whether its binary
/// returned fatal (after which neither standard allows another call on any
/// of its instances).
pub(crate) struct Health {
    /// Read by the FMU until it is freed: boxed, so it stays put.
    pub(crate) log: Box<LogSink>,
    standard: Standard,
    library: std::path::PathBuf,
}

impl Health {
    pub(crate) fn new(log: Box<LogSink>, binary: &Binary) -> Self {
        Self { log, standard: binary.standard, library: binary.library.clone() }
    }

    /// OK and warning go on; any other status fails the call with what the
    /// FMU logged (a number FMI 3.0 does not define, 5 included, is fatal).
    pub(crate) fn check(&mut self, call: &'static str, status: u32) -> Result<(), CallError> {
        let status = match (Status::of(status), self.standard) {
            (Status::Pending, Standard::Fmi3) => Status::Fatal,
            (s, _) => s,
        };
        match status {
            Status::Ok | Status::Warning => Ok(()),
            status => {
                if status == Status::Fatal
                    && let Ok(mut fatal) = FATAL.lock()
                {
                    fatal.push(self.library.clone());
                }
                Err(CallError::new(call, status, self.log.take()))
            }
        }
    }

    /// Whether a call of this binary returned fatal, here or in another
    /// instance.
    pub(crate) fn dead(&self) -> bool {
        is_fatal(&self.library)
    }

    /// A call on a dead binary is refused here, not made.
    pub(crate) fn alive(&self, call: &'static str) -> Result<(), CallError> {
        if self.dead() { Err(CallError::new(call, Status::Fatal, None)) } else { Ok(()) }
    }
}

/// The FMU state `state` names, of those an instance saved.
pub(crate) fn saved_state<T: Copy>(states: &[T], call: &'static str, state: SavedState) -> Result<T, CallError> {
    states.get(state.0).copied().ok_or_else(|| CallError::new(call, Status::Error, Some("no such saved state".into())))
}

/// A state call on an FMU that exports no FMU-state functions.
pub(crate) fn no_states(call: &'static str) -> CallError {
    CallError::new(call, Status::Error, Some("the FMU exports no FMU-state functions".into()))
}

/// A saved FMU state, valid for the instance that saved it.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct SavedState(pub usize);

/// What instantiating an FMU takes, in a form another process can be
/// handed: its binary, GUID and resource location.
#[derive(Debug, Clone, PartialEq)]
pub struct Binary {
    pub standard: Standard,
    pub library: std::path::PathBuf,
    pub guid: String,
    /// FMI 2.0: the `file://` URI of its `resources/` directory; FMI 3.0:
    /// its absolute path with a trailing `/`.
    pub resources: String,
}

/// Instantiates `binary` in this process, as the standard it is packed
/// for says.
pub fn instantiate(
    binary: &Binary,
    name: &str,
    logging_on: bool,
    echo: bool,
) -> Result<Box<dyn Instance>, InstantiateError> {
    Ok(match binary.standard {
        Standard::Fmi2 => Box::new(fmi2::Slave::instantiate(binary, name, logging_on, echo)?),
        Standard::Fmi3 => Box::new(fmi3::Slave3::instantiate(binary, name, logging_on, echo)?),
    })
}

/// Runs `load`, and once more with the Python runtime loaded if the
/// loader says the binary wants it (a PythonFMU's or PythonFMU3's, which
/// leave the Python C API to the process).
pub(crate) fn with_python_runtime<T>(load: impl Fn() -> Result<T, InstantiateError>) -> Result<T, InstantiateError> {
    match load() {
        Err(e) if e.wants_python() => {
            super::python_runtime::ensure_loaded().map_err(|source| InstantiateError::PythonRuntime {
                binary: e.to_string(),
                source: Box::new(source),
            })?;
            load()
        }
        other => other,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fatal_ends_every_instance_of_the_binary_and_its_loading() {
        let binary = |lib: &str| Binary {
            standard: Standard::Fmi3,
            library: lib.into(),
            guid: String::new(),
            resources: String::new(),
        };
        let mut one = Health::new(Box::new(LogSink::new("one", false)), &binary("/fmus/a.so"));
        let other = Health::new(Box::new(LogSink::new("two", false)), &binary("/fmus/a.so"));
        let elsewhere = Health::new(Box::new(LogSink::new("three", false)), &binary("/fmus/b.so"));
        assert!(one.check("fmi3DoStep", 0).is_ok() && !other.dead());
        // 5 is no FMI 3.0 status: fatal.
        let e = one.check("fmi3DoStep", 5).unwrap_err();
        assert_eq!(e.status, Status::Fatal);
        assert_eq!(e.to_string(), "fmi3DoStep returned fmi3Fatal");
        assert!(other.dead() && other.alive("fmi3GetFloat64").is_err(), "the binary's other instance too");
        assert!(!elsewhere.dead());
        let refused = not_fatal(std::path::Path::new("/fmus/a.so")).unwrap_err().to_string();
        assert!(refused.contains("returned fatal earlier in this process"), "{refused}");
    }
}
