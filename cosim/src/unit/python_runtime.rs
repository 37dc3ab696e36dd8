//! The Python runtime for FMUs whose binaries need one but do not link it.
//!
//! PythonFMU's Linux binaries leave the Python C API undefined: they expect
//! the process that loads them to be a Python interpreter, as fmpy's is.
//! The testbed is not one, so the first such FMU it meets fails to load
//! with "undefined symbol: _Py_…". It then loads the Python runtime into the
//! process once, with its symbols global so that the FMU's binary resolves
//! against it, and tries again. The runtime is the one of `TESTBED_PYTHON`,
//! else of `python3` on the PATH: the interpreter whose standard library the
//! FMU's Python code then runs on.

use std::path::PathBuf;
use std::process::Command;
use std::sync::OnceLock;

/// Whether a loader error says the binary wants the Python C API.
pub fn is_missing_python(error: &str) -> bool {
    error.contains("undefined symbol: _Py") || error.contains("undefined symbol: Py")
}

/// The loaded runtime, kept for the life of the process (an FMU instance
/// may call into it until exit).
static RUNTIME: OnceLock<Result<(PathBuf, libloading::os::unix::Library), PythonRuntimeError>> = OnceLock::new();

/// Why the Python runtime did not load; each says what to do.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum PythonRuntimeError {
    #[error(
        "it needs the Python runtime, and `{python}` does not run ({why}); set TESTBED_PYTHON to a Python 3 interpreter"
    )]
    NoInterpreter { python: String, why: String },
    #[error("it needs the Python runtime, and `{python}` could not say where its library is: {stderr}")]
    NoLibraryPath { python: String, stderr: String },
    #[error(
        "it needs the Python runtime, and {} (from `{python}`) does not load: {why}; point TESTBED_PYTHON at a Python built with --enable-shared",
        library.display()
    )]
    NotLoadable { library: PathBuf, python: String, why: String },
}

/// Loads the Python runtime once; the path it was loaded from, or why not.
pub fn ensure_loaded() -> Result<PathBuf, PythonRuntimeError> {
    RUNTIME.get_or_init(load).as_ref().map(|(path, _)| path.clone()).map_err(Clone::clone)
}

fn load() -> Result<(PathBuf, libloading::os::unix::Library), PythonRuntimeError> {
    let python = std::env::var_os("TESTBED_PYTHON").unwrap_or_else(|| "python3".into());
    let shown = PathBuf::from(&python).display().to_string();
    let ask = "import os, sysconfig; \
               print(os.path.join(sysconfig.get_config_var('LIBDIR') or '', sysconfig.get_config_var('INSTSONAME') or ''))";
    let out = Command::new(&python)
        .args(["-c", ask])
        .output()
        .map_err(|e| PythonRuntimeError::NoInterpreter { python: shown.clone(), why: e.to_string() })?;
    if !out.status.success() {
        return Err(PythonRuntimeError::NoLibraryPath {
            python: shown,
            stderr: String::from_utf8_lossy(&out.stderr).trim().to_string(),
        });
    }
    let path = PathBuf::from(String::from_utf8_lossy(&out.stdout).trim());
    // A static-only build (no shared library) cannot host an FMU.
    let candidates = [path.clone(), path.file_name().map(PathBuf::from).unwrap_or_default()];
    let flags = libloading::os::unix::RTLD_NOW | libloading::os::unix::RTLD_GLOBAL;
    let mut last = String::new();
    for c in candidates.iter().filter(|c| !c.as_os_str().is_empty()) {
        // SAFETY: loading libpython runs no initialiser that needs more than
        // the C runtime; the FMU calls Py_Initialize itself.
        match unsafe { libloading::os::unix::Library::open(Some(c), flags) } {
            Ok(lib) => return Ok((c.clone(), lib)),
            Err(e) => last = e.to_string(),
        }
    }
    Err(PythonRuntimeError::NotLoadable { library: path, python: shown, why: last })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn knows_a_missing_python_symbol_from_other_loader_errors() {
        assert!(is_missing_python("/tmp/x/binaries/linux64/M.so: undefined symbol: _Py_NoneStruct"));
        assert!(is_missing_python("M.so: undefined symbol: PyExc_RuntimeError"));
        assert!(!is_missing_python("M.so: undefined symbol: fmi2GetStringStatus"));
        assert!(!is_missing_python("M.so: cannot open shared object file"));
    }
}
