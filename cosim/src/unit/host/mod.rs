//! A foreign FMU in a process of its own, so that whatever it does (a
//! segfault, an abort, `exit`, a call that never returns, memory without
//! bound) ends one trial with a report instead of the testbed.
//!
//! The master ([`HostedSlave`]) starts one host (`testbed-fmu-host`, whose
//! `main` is [`serve`]) per instance; only the host loads the FMU's binary.
//! They share one page ([`channel`]): each FMI call is one round trip of a
//! call code and its arguments ([`wire`]), handed over through futex words.
//! The host's stderr (with every message the FMU logs, marked) comes back
//! through a pipe, of which the master keeps the tail for the report.
//!
//! No host outlives its master: the host holds the read end of a pipe only
//! the master writes to, and a thread of the host ends the process when
//! that pipe closes, which the kernel does when the master goes, however it
//! goes (even SIGKILL). The master kills a host that misses its call
//! timeout, and frees and reaps each host when the instance drops.

mod channel;
mod master;
mod serve;
mod wire;

use std::path::PathBuf;

pub use master::HostedSlave;
pub use serve::serve;

pub use super::host_failure::{HostCause, HostFailure};
pub use super::hosting::{FmuHost, Hosting};

/// The host program: `TESTBED_FMU_HOST`, else `testbed-fmu-host` next to
/// the running program or one directory up (where cargo puts a test's
/// binaries).
pub fn program() -> PathBuf {
    const NAME: &str = "testbed-fmu-host";
    if let Some(p) = std::env::var_os("TESTBED_FMU_HOST") {
        return PathBuf::from(p);
    }
    let exe = std::env::current_exe().ok();
    let dirs = exe.iter().filter_map(|e| e.parent()).flat_map(|d| [Some(d), d.parent()]).flatten();
    for d in dirs {
        let p = d.join(NAME);
        if p.is_file() {
            return p;
        }
    }
    PathBuf::from(NAME)
}
