//! The master's end: an FMU instance that lives in a host process.

use std::collections::VecDeque;
use std::ffi::CString;
use std::io::{BufRead, BufReader};
use std::os::fd::{AsRawFd, OwnedFd};
use std::os::unix::process::CommandExt;
use std::path::Path;
use std::process::{Command, Stdio};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

use super::channel::Region;
use super::wire::{self, Call, Reader, WireError, Writer, answer, static_call_name, status_of};
use super::{HostCause, HostFailure, Hosting};
use crate::unit::slave::{Binary, CallError, Instance, InstantiateError, LOG_MARK, SavedState, Standard, Status};

/// How many of the host's last stderr lines, and of the FMU's last logged
/// lines, a report keeps.
const TAIL_LINES: usize = 8;
/// How long a host that was asked to free its instance gets before it is
/// killed.
const GRACE: Duration = Duration::from_secs(2);

/// The host's last words, kept as its stderr arrives.
#[derive(Debug, Default)]
struct Tail {
    logged: VecDeque<String>,
    stderr: VecDeque<String>,
    /// The host closed its stderr (it is gone).
    closed: bool,
}

impl Tail {
    fn push(&mut self, line: String) {
        let (ring, line) = match line.strip_prefix(LOG_MARK) {
            Some(l) => (&mut self.logged, l.to_string()),
            None => (&mut self.stderr, line),
        };
        if ring.len() == TAIL_LINES {
            ring.pop_front();
        }
        ring.push_back(line);
    }
}

/// An FMU instance in a host process of its own.
pub struct HostedSlave {
    pid: libc::pid_t,
    region: Region,
    /// The number of the latest call.
    seq: u32,
    hosting: Hosting,
    tail: Arc<Mutex<Tail>>,
    /// Closed when this drops (or the testbed dies): the host's watchdog
    /// then ends it.
    _watch: OwnedFd,
    /// Set once the host is gone: every later call is refused with it.
    dead: Option<Box<HostFailure>>,
    /// Whether the host was reaped.
    reaped: bool,
    /// The standard the hosted FMU is packed for: its calls' names.
    standard: Standard,
}

impl HostedSlave {
    /// Starts a host with `program` and instantiates `binary` in it.
    pub fn spawn(
        program: &Path,
        binary: &Binary,
        name: &str,
        logging_on: bool,
        hosting: &Hosting,
    ) -> Result<Self, InstantiateError> {
        let spawn_failed = |why: String| {
            InstantiateError::Host(Box::new(HostFailure {
                pid: 0,
                cause: HostCause::Spawn { program: program.to_path_buf(), why },
                peak_rss_mb: None,
                logged: Vec::new(),
                stderr: Vec::new(),
            }))
        };
        let (region, memory) = Region::create().map_err(|e| spawn_failed(format!("shared memory: {e}")))?;
        let (watch_read, watch_write) = rustix::pipe::pipe_with(rustix::pipe::PipeFlags::CLOEXEC)
            .map_err(|e| spawn_failed(format!("pipe: {e}")))?;
        let (err_read, err_write) = rustix::pipe::pipe_with(rustix::pipe::PipeFlags::CLOEXEC)
            .map_err(|e| spawn_failed(format!("pipe: {e}")))?;
        let out_write = err_write.try_clone().map_err(|e| spawn_failed(format!("pipe: {e}")))?;
        let (memory_fd, watch_fd) = (memory.as_raw_fd(), watch_read.as_raw_fd());
        let limit = u64::from(hosting.memory_limit_mb) << 20;
        let mut cmd = Command::new(program);
        cmd.arg("--memory-fd")
            .arg(memory_fd.to_string())
            .arg("--watch-fd")
            .arg(watch_fd.to_string())
            .stdin(Stdio::null())
            // The guest's prints go where its errors go, never into the
            // testbed's stdout (a JSON report, a CSV).
            .stdout(Stdio::from(out_write))
            .stderr(Stdio::from(err_write));
        // SAFETY: between fork and exec the child only makes
        // async-signal-safe system calls.
        unsafe {
            cmd.pre_exec(move || {
                // The two descriptors the host is told of survive exec;
                // every other one of the testbed's is close-on-exec.
                for fd in [memory_fd, watch_fd] {
                    if libc::fcntl(fd, libc::F_SETFD, 0) != 0 {
                        return Err(std::io::Error::last_os_error());
                    }
                }
                // Its own process group: a Ctrl-C at the terminal stops the
                // testbed, which then takes the host with it.
                libc::setpgid(0, 0);
                let rl = libc::rlimit { rlim_cur: limit, rlim_max: limit };
                if libc::setrlimit(libc::RLIMIT_AS, &rl) != 0 {
                    return Err(std::io::Error::last_os_error());
                }
                Ok(())
            });
        }
        let child = cmd.spawn().map_err(|e| spawn_failed(e.to_string()))?;
        // The child has its copies; the testbed keeps only its ends.
        drop(cmd);
        drop((memory, watch_read));
        let tail = Arc::new(Mutex::new(Tail::default()));
        let keep = Arc::clone(&tail);
        std::thread::Builder::new()
            .name("fmu-host-stderr".into())
            .spawn(move || {
                let reader = BufReader::new(std::fs::File::from(err_read));
                for line in reader.split(b'\n').map_while(Result::ok) {
                    if let Ok(mut t) = keep.lock() {
                        t.push(String::from_utf8_lossy(&line).trim_end().to_string());
                    }
                }
                if let Ok(mut t) = keep.lock() {
                    t.closed = true;
                }
            })
            .map_err(|e| spawn_failed(format!("stderr reader: {e}")))?;
        let mut slave = HostedSlave {
            pid: child.id() as libc::pid_t,
            region,
            seq: 0,
            hosting: *hosting,
            tail,
            _watch: watch_write,
            dead: None,
            reaped: false,
            standard: binary.standard,
        };
        let library = binary.library.to_string_lossy().into_owned();
        let sent = slave.call(Call::Instantiate, |w| {
            w.u32(wire::standard_code(binary.standard))?;
            w.bytes(library.as_bytes())?;
            w.bytes(binary.guid.as_bytes())?;
            w.bytes(binary.resources.as_bytes())?;
            w.bytes(name.as_bytes())?;
            w.u32(u32::from(logging_on))
        });
        match sent {
            Ok(_) => Ok(slave),
            Err(Answer::NotInstantiated(why)) => Err(InstantiateError::InHost(why)),
            Err(Answer::Failed(e)) => match e.host {
                Some(h) => Err(InstantiateError::Host(h)),
                None => Err(InstantiateError::InHost(e.to_string())),
            },
        }
    }

    /// The host's process id.
    pub fn pid(&self) -> u32 {
        self.pid as u32
    }

    /// Makes one call: writes its arguments, hands over, waits for the
    /// answer. `Ok` holds the reader of the results.
    fn call(&mut self, call: Call, args: impl FnOnce(&mut Writer) -> Result<(), WireError>) -> Result<Vec<u8>, Answer> {
        if let Some(dead) = &self.dead {
            return Err(Answer::Failed(CallError {
                host: Some(dead.clone()),
                ..CallError::new(call.name_in(self.standard), Status::Fatal, None)
            }));
        }
        let mut w = Writer::new(self.region.payload());
        let written = w.u32(call as u32).and_then(|()| args(&mut w)).map(|()| w.len);
        let len = match written {
            Ok(len) => len,
            // Nothing was sent: the instance is as it was.
            Err(e) => {
                return Err(Answer::Failed(CallError::new(
                    call.name_in(self.standard),
                    Status::Error,
                    Some(format!("the call's arguments: {e}")),
                )));
            }
        };
        self.seq = self.seq.wrapping_add(1);
        let n = self.seq;
        self.region.publish_request(n, len);
        let deadline = Instant::now() + Duration::from_secs_f64(self.hosting.call_timeout_s);
        let pid = self.pid;
        let mut exited = None;
        let mut alive = || {
            exited = reap(pid, false);
            exited.is_none()
        };
        if self.region.await_response(n, deadline, &mut alive).is_err() {
            let failure = match exited {
                Some(how) => self.gone(how),
                None => {
                    // Still running: the call did not return in time.
                    // SAFETY: signalling the host this master started.
                    unsafe { libc::kill(pid, libc::SIGKILL) };
                    let how = reap(pid, true);
                    let mut f = self.gone(how.unwrap_or(Exited { cause: None, peak_rss_mb: None }));
                    f.cause = HostCause::Timeout { limit_s: self.hosting.call_timeout_s };
                    f
                }
            };
            let failure = Box::new(failure);
            self.dead = Some(failure.clone());
            return Err(Answer::Failed(CallError {
                host: Some(failure),
                ..CallError::new(call.name_in(self.standard), Status::Fatal, None)
            }));
        }
        let message = self.region.message().to_vec();
        let mut r = Reader::new(&message);
        let protocol = |s: &mut Self, why: String| {
            let failure = Box::new(HostFailure {
                pid: s.pid as u32,
                cause: HostCause::Protocol(why),
                peak_rss_mb: None,
                logged: Vec::new(),
                stderr: Vec::new(),
            });
            s.dead = Some(failure.clone());
            Answer::Failed(CallError {
                host: Some(failure),
                ..CallError::new(call.name_in(s.standard), Status::Fatal, None)
            })
        };
        match r.u32() {
            Ok(answer::OK) => Ok(message[4..].to_vec()),
            Ok(answer::CALL_FAILED) => {
                let read = (|| {
                    let status = status_of(r.u32()?);
                    let name = static_call_name(r.str()?);
                    let logged = r.str()?;
                    Ok::<_, WireError>((status, name, (!logged.is_empty()).then(|| logged.to_string())))
                })();
                match read {
                    Ok((status, name, logged)) => {
                        let mut e = CallError::new(name, status, logged);
                        e.host = self.memory_exhausted().map(Box::new);
                        if status == Status::Fatal {
                            // No call may follow fmi2Fatal; the host is let go.
                            self.dead = Some(Box::new(HostFailure {
                                pid: self.pid as u32,
                                cause: HostCause::Protocol("the FMU returned fmi2Fatal earlier".into()),
                                peak_rss_mb: None,
                                logged: Vec::new(),
                                stderr: Vec::new(),
                            }));
                        }
                        Err(Answer::Failed(e))
                    }
                    Err(w) => Err(protocol(self, format!("an unreadable answer: {w}"))),
                }
            }
            Ok(answer::NOT_INSTANTIATED) => Err(Answer::NotInstantiated(r.str().unwrap_or("unreadable").to_string())),
            Ok(answer::UNREADABLE) => {
                let why = r.str().unwrap_or("unreadable").to_string();
                Err(protocol(self, format!("it could not read the call: {why}")))
            }
            Ok(other) => Err(protocol(self, format!("an answer of kind {other}"))),
            Err(w) => Err(protocol(self, format!("an unreadable answer: {w}"))),
        }
    }

    /// The report on a host that is gone.
    fn gone(&mut self, how: Exited) -> HostFailure {
        self.reaped = true;
        // Its stderr closes with it; whatever it wrote last is read first.
        let until = Instant::now() + Duration::from_millis(500);
        while Instant::now() < until && !self.tail.lock().map(|t| t.closed).unwrap_or(true) {
            std::thread::sleep(Duration::from_millis(5));
        }
        let (logged, stderr) = self
            .tail
            .lock()
            .map(|t| (t.logged.iter().cloned().collect(), t.stderr.iter().cloned().collect()))
            .unwrap_or_default();
        HostFailure {
            pid: self.pid as u32,
            cause: how.cause.unwrap_or(HostCause::Protocol("it vanished".into())),
            peak_rss_mb: how.peak_rss_mb,
            logged,
            stderr,
        }
    }

    /// When a live host's FMU failed a call with its address space at the
    /// limit, the limit is the likely cause.
    fn memory_exhausted(&self) -> Option<HostFailure> {
        let status = std::fs::read_to_string(format!("/proc/{}/status", self.pid)).ok()?;
        let kb = |key: &str| {
            status
                .lines()
                .find_map(|l| l.strip_prefix(key))
                .and_then(|v| v.split_whitespace().next()?.parse::<f64>().ok())
        };
        let peak_mb = kb("VmPeak:")? / 1024.0;
        let limit_mb = self.hosting.memory_limit_mb;
        (peak_mb >= 0.9 * f64::from(limit_mb)).then(|| {
            let (logged, stderr) = self
                .tail
                .lock()
                .map(|t| (t.logged.iter().cloned().collect(), t.stderr.iter().cloned().collect()))
                .unwrap_or_default();
            HostFailure {
                pid: self.pid as u32,
                cause: HostCause::MemoryLimit { peak_mb, limit_mb },
                peak_rss_mb: kb("VmHWM:").map(|k| k / 1024.0),
                logged,
                stderr,
            }
        })
    }

    fn failed(e: Answer) -> CallError {
        match e {
            Answer::Failed(e) => e,
            Answer::NotInstantiated(why) => CallError::new("fmi2Instantiate", Status::Error, Some(why)),
        }
    }

    fn simple(
        &mut self,
        call: Call,
        args: impl FnOnce(&mut Writer) -> Result<(), WireError>,
    ) -> Result<Vec<u8>, CallError> {
        self.call(call, args).map_err(Self::failed)
    }
}

/// What a call came back with other than success.
enum Answer {
    Failed(CallError),
    NotInstantiated(String),
}

/// How a host ended, as `wait4` tells.
struct Exited {
    cause: Option<HostCause>,
    peak_rss_mb: Option<f64>,
}

/// Reaps the host if it has ended (or, with `block`, once it does).
fn reap(pid: libc::pid_t, block: bool) -> Option<Exited> {
    let mut status = 0;
    // SAFETY: plain out-parameters.
    let mut usage: libc::rusage = unsafe { std::mem::zeroed() };
    let flags = if block { 0 } else { libc::WNOHANG };
    let r = unsafe { libc::wait4(pid, &mut status, flags, &mut usage) };
    if r == 0 {
        return None;
    }
    if r < 0 {
        // Reaped already (or never ours): gone either way.
        return Some(Exited { cause: None, peak_rss_mb: None });
    }
    let cause = if libc::WIFSIGNALED(status) {
        Some(HostCause::Signal { number: libc::WTERMSIG(status) })
    } else if libc::WIFEXITED(status) {
        Some(HostCause::Exit { code: libc::WEXITSTATUS(status) })
    } else {
        None
    };
    // ru_maxrss is in KiB on Linux.
    Some(Exited { cause, peak_rss_mb: Some(usage.ru_maxrss as f64 / 1024.0) })
}

impl Instance for HostedSlave {
    fn setup_experiment(&mut self, start_time_s: f64) -> Result<(), CallError> {
        self.simple(Call::SetupExperiment, |w| w.f64(start_time_s)).map(drop)
    }

    fn enter_initialization_mode(&mut self) -> Result<(), CallError> {
        self.simple(Call::EnterInitializationMode, |_| Ok(())).map(drop)
    }

    fn exit_initialization_mode(&mut self) -> Result<(), CallError> {
        self.simple(Call::ExitInitializationMode, |_| Ok(())).map(drop)
    }

    fn set_real(&mut self, vrs: &[u32], values: &[f64]) -> Result<(), CallError> {
        assert_eq!(vrs.len(), values.len(), "one value per reference");
        self.simple(Call::SetReal, |w| {
            w.u32s(vrs)?;
            w.f64s(values)
        })
        .map(drop)
    }

    fn set_integer(&mut self, vrs: &[u32], values: &[i32]) -> Result<(), CallError> {
        assert_eq!(vrs.len(), values.len(), "one value per reference");
        self.simple(Call::SetInteger, |w| {
            w.u32s(vrs)?;
            w.i32s(values)
        })
        .map(drop)
    }

    fn set_enumeration(&mut self, vrs: &[u32], values: &[i32]) -> Result<(), CallError> {
        assert_eq!(vrs.len(), values.len(), "one value per reference");
        self.simple(Call::SetEnumeration, |w| {
            w.u32s(vrs)?;
            w.i32s(values)
        })
        .map(drop)
    }

    fn set_boolean(&mut self, vrs: &[u32], values: &[bool]) -> Result<(), CallError> {
        assert_eq!(vrs.len(), values.len(), "one value per reference");
        let v: Vec<u32> = values.iter().map(|&b| u32::from(b)).collect();
        self.simple(Call::SetBoolean, |w| {
            w.u32s(vrs)?;
            w.u32s(&v)
        })
        .map(drop)
    }

    fn set_string(&mut self, vrs: &[u32], values: &[CString]) -> Result<(), CallError> {
        assert_eq!(vrs.len(), values.len(), "one value per reference");
        self.simple(Call::SetString, |w| {
            w.u32s(vrs)?;
            values.iter().try_for_each(|s| w.bytes(s.as_bytes()))
        })
        .map(drop)
    }

    fn get_real(&mut self, vrs: &[u32], values: &mut [f64]) -> Result<(), CallError> {
        assert_eq!(vrs.len(), values.len(), "one value per reference");
        let answer = self.simple(Call::GetReal, |w| w.u32s(vrs))?;
        Reader::new(&answer).f64s_into(values).map_err(|e| {
            CallError::new(Call::GetReal.name_in(self.standard), Status::Error, Some(format!("the host's answer: {e}")))
        })
    }

    fn do_step(&mut self, t_s: f64, h_s: f64) -> Result<(), CallError> {
        self.simple(Call::DoStep, |w| {
            w.f64(t_s)?;
            w.f64(h_s)
        })
        .map(drop)
    }

    fn get_state(&mut self) -> Result<SavedState, CallError> {
        let answer = self.simple(Call::GetState, |_| Ok(()))?;
        let id = Reader::new(&answer)
            .u32()
            .map_err(|e| CallError::new(Call::GetState.name_in(self.standard), Status::Error, Some(e.to_string())))?;
        Ok(SavedState(id as usize))
    }

    fn set_state(&mut self, state: SavedState) -> Result<(), CallError> {
        self.simple(Call::SetState, |w| w.u32(state.0 as u32)).map(drop)
    }

    fn serialize_state(&mut self, state: SavedState) -> Result<Vec<u8>, CallError> {
        let answer = self.simple(Call::SerializeState, |w| w.u32(state.0 as u32))?;
        let bytes = Reader::new(&answer).bytes().map_err(|e| {
            CallError::new(Call::SerializeState.name_in(self.standard), Status::Error, Some(e.to_string()))
        })?;
        Ok(bytes.to_vec())
    }

    fn deserialize_state(&mut self, bytes: &[u8]) -> Result<SavedState, CallError> {
        let answer = self.simple(Call::DeserializeState, |w| w.bytes(bytes))?;
        let id = Reader::new(&answer).u32().map_err(|e| {
            CallError::new(Call::DeserializeState.name_in(self.standard), Status::Error, Some(e.to_string()))
        })?;
        Ok(SavedState(id as usize))
    }
}

impl Drop for HostedSlave {
    fn drop(&mut self) {
        if self.reaped {
            return;
        }
        if self.dead.is_none() {
            // Frees the instance, as the in-process drop does; the host
            // then exits. A host that does not is killed.
            self.hosting.call_timeout_s = GRACE.as_secs_f64();
            let _ = self.call(Call::FreeInstance, |_| Ok(()));
        }
        if self.reaped {
            return;
        }
        let until = Instant::now() + GRACE;
        while Instant::now() < until {
            if reap(self.pid, false).is_some() {
                return;
            }
            std::thread::sleep(Duration::from_millis(2));
        }
        // SAFETY: signalling the host this master started, not yet reaped.
        unsafe { libc::kill(self.pid, libc::SIGKILL) };
        reap(self.pid, true);
    }
}
