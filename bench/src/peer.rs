//! The Python peers (`bench/peers/*.py`): how the benchmarks start one and
//! read its JSON, and why one gave no result.

use std::ffi::OsStr;
use std::path::{Path, PathBuf};

use testbed::commands::CommandError;

/// Why a Python peer gave no result.
#[derive(Debug)]
pub(crate) enum PeerError {
    /// The interpreter could not be started (no .venv, a wrong --python).
    NotStarted(String),
    /// It ran and failed, or printed no JSON.
    Failed(String),
}

impl From<PeerError> for CommandError {
    fn from(e: PeerError) -> Self {
        match e {
            PeerError::NotStarted(m) | PeerError::Failed(m) => CommandError::run(m),
        }
    }
}

/// Runs the peer `bench/peers/<script>` with `python` and `args`, and
/// returns the JSON value it prints. `needs` names what bin/setup installs
/// for it, for the message when it fails.
pub(crate) fn run_python_peer(
    python: &Path,
    script: &str,
    args: &[&OsStr],
    needs: &str,
) -> Result<serde_json::Value, PeerError> {
    let script = peers_dir().join(script);
    let out = std::process::Command::new(python).arg(&script).args(args).output().map_err(|e| {
        PeerError::NotStarted(format!(
            "cannot run the peer with {}: {e}; run bin/setup to create .venv",
            python.display()
        ))
    })?;
    if !out.status.success() {
        return Err(PeerError::Failed(format!(
            "the peer {} failed: {}; run bin/setup to install {needs}",
            script.display(),
            String::from_utf8_lossy(&out.stderr).trim()
        )));
    }
    serde_json::from_slice(&out.stdout).map_err(|e| PeerError::Failed(format!("the peer printed no JSON ({e})")))
}

/// `bench/peers/`, where the Python peers live.
pub(crate) fn peers_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("peers")
}
