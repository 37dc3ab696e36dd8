//! What became of a host process whose FMU did not answer (`host`): its
//! own module, below both the FMI instance that carries it in its errors
//! (`slave`) and the host that makes it.

use std::path::PathBuf;

/// What became of a host process whose FMU did not answer a call.
#[derive(Debug, Clone, PartialEq)]
pub struct HostFailure {
    pub pid: u32,
    pub cause: HostCause,
    /// Its peak resident memory, when known.
    pub peak_rss_mb: Option<f64>,
    /// The FMU's last logged lines, oldest first.
    pub logged: Vec<String>,
    /// The last lines the host wrote to stderr otherwise.
    pub stderr: Vec<String>,
}

#[derive(Debug, Clone, PartialEq)]
pub enum HostCause {
    /// The host program does not start.
    Spawn { program: PathBuf, why: String },
    /// Killed by a signal: the FMU crashed (SIGSEGV, SIGBUS, SIGFPE,
    /// SIGILL) or aborted (SIGABRT), or someone killed it.
    Signal { number: i32 },
    /// It exited: the FMU called `exit`, or the host refused to go on.
    Exit { code: i32 },
    /// The call did not return in time; the host was killed.
    Timeout { limit_s: f64 },
    /// The FMU failed the call with its address space at the limit.
    MemoryLimit { peak_mb: f64, limit_mb: u32 },
    /// The host answered what the master cannot read, or the reverse.
    Protocol(String),
}

fn signal_name(n: i32) -> &'static str {
    match n {
        libc::SIGSEGV => "SIGSEGV, a segmentation fault",
        libc::SIGABRT => "SIGABRT, an abort",
        libc::SIGBUS => "SIGBUS, a bus error",
        libc::SIGFPE => "SIGFPE, an arithmetic fault",
        libc::SIGILL => "SIGILL, an illegal instruction",
        libc::SIGKILL => "SIGKILL",
        libc::SIGTERM => "SIGTERM",
        libc::SIGINT => "SIGINT",
        libc::SIGTRAP => "SIGTRAP",
        libc::SIGSYS => "SIGSYS, a bad system call",
        _ => "a signal",
    }
}

impl std::fmt::Display for HostCause {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            HostCause::Spawn { program, why } => write!(
                f,
                "cannot start the FMU host `{}`: {why}; build it with `cargo build --release -p testbed`, set TESTBED_FMU_HOST to it, or run with `fmu_host = \"in_process\"`",
                program.display()
            ),
            HostCause::Signal { number } => write!(f, "was killed by signal {number} ({})", signal_name(*number)),
            HostCause::Exit { code } => write!(f, "exited with code {code} (the FMU ended its process)"),
            HostCause::Timeout { limit_s } => {
                write!(f, "did not return within fmu_call_timeout_s = {limit_s} s; the host was killed")
            }
            HostCause::MemoryLimit { peak_mb, limit_mb } => write!(
                f,
                "had its address space at {peak_mb:.0} MB of its fmu_memory_limit_mb = {limit_mb} (an allocation failed there)"
            ),
            HostCause::Protocol(why) => write!(f, "and the testbed lost track of each other: {why}"),
        }
    }
}

impl std::fmt::Display for HostFailure {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match &self.cause {
            c @ HostCause::Spawn { .. } => write!(f, "{c}")?,
            c => write!(f, "the FMU's host process (pid {}) {c}", self.pid)?,
        }
        if let Some(mb) = self.peak_rss_mb {
            write!(f, "; its peak resident memory was {mb:.0} MB")?;
        }
        if !self.logged.is_empty() {
            write!(f, "; the FMU's last logged lines: {}", self.logged.join(" / "))?;
        }
        if !self.stderr.is_empty() {
            write!(f, "; its stderr ended: {}", self.stderr.join(" / "))?;
        }
        Ok(())
    }
}

impl std::error::Error for HostFailure {}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_failure_names_the_signal_the_call_limit_and_the_last_words() {
        let f = HostFailure {
            pid: 42,
            cause: HostCause::Signal { number: libc::SIGSEGV },
            peak_rss_mb: Some(31.6),
            logged: vec!["c: [fmi2OK] stepping".into()],
            stderr: vec!["Fatal Python error: Segmentation fault".into()],
        };
        assert_eq!(
            f.to_string(),
            "the FMU's host process (pid 42) was killed by signal 11 (SIGSEGV, a segmentation fault); its peak resident memory was 32 MB; the FMU's last logged lines: c: [fmi2OK] stepping; its stderr ended: Fatal Python error: Segmentation fault"
        );
        let t = HostCause::Timeout { limit_s: 1.5 }.to_string();
        assert!(t.contains("fmu_call_timeout_s = 1.5 s"), "{t}");
    }
}
