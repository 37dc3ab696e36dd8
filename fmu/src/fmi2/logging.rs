//! Logging through the master's callback, NULL-safe.

use std::ffi::{CString, c_void};

use super::error::CallError;
use super::ffi::{fmi2CallbackLogger, fmi2Error, fmi2Status};

/// A logger that takes plain text, FMI 3.0's `fmi3LogMessageCallback`
/// (`crate::fmi3::ffi` names the same type).
pub type TextLogger = Option<
    unsafe extern "C" fn(
        environment: *mut c_void,
        status: std::ffi::c_uint,
        category: *const std::ffi::c_char,
        message: *const std::ffi::c_char,
    ),
>;

/// The categories declared in `<LogCategories>`.
pub const CATEGORIES: [(&str, &str); 4] = [
    ("logStatusWarning", "Warnings: something was refused or adjusted"),
    ("logStatusError", "Errors: a call failed; the message says why"),
    ("logStatusFatal", "Fatal errors: the instance cannot continue"),
    ("logEvents", "Lifecycle: instantiation, initialisation, termination"),
];

/// The master's logging callback, as one standard or the other declares it.
#[derive(Clone, Copy)]
pub enum Callback {
    /// printf-style, with the instance name.
    Fmi2(fmi2CallbackLogger),
    /// Plain text; the environment identifies the instance.
    Fmi3(TextLogger),
}

/// The master's logger with its environment and our instance name.
pub struct Logger {
    callback: Callback,
    environment: *mut c_void,
    instance_name: CString,
    /// `fmi2SetDebugLogging`: whether informational messages are wanted.
    /// Warnings and errors are always passed on: they explain a failed call.
    pub debug: bool,
    pub events: bool,
}

// SAFETY: the environment pointer belongs to the master and is only handed
// back to the master's own callback, which FMI requires to be callable from
// whichever thread calls into the instance.
unsafe impl Send for Logger {}

/// Turns text into a C string that no printf-style logger can misread: '%'
/// is doubled (FMI 2.0 defines the message as a printf format) and interior
/// NULs are replaced.
pub fn escape(message: &str) -> CString {
    let escaped = message.replace('%', "%%").replace('\0', "?");
    CString::new(escaped).expect("NULs were replaced")
}

impl Logger {
    pub fn new(callback: Callback, environment: *mut c_void, instance_name: &str, debug: bool) -> Self {
        // The instance name is passed as a plain string, not a format.
        let instance_name = CString::new(instance_name.replace('\0', "?")).expect("NULs were replaced");
        Self { callback, environment, instance_name, debug, events: debug }
    }

    pub fn instance_name(&self) -> String {
        self.instance_name.to_string_lossy().into_owned()
    }

    /// Passes a message on, if the master gave a logger.
    pub fn log(&self, status: fmi2Status, category: &str, message: &str) {
        match self.callback {
            Callback::Fmi2(Some(callback)) => {
                let category = escape(category);
                let message = escape(message);
                // SAFETY: a logger the master passed to fmi2Instantiate,
                // called with NUL-terminated strings that outlive the call;
                // the message holds no conversion specifiers, so no variadic
                // arguments are read.
                unsafe {
                    callback(self.environment, self.instance_name.as_ptr(), status, category.as_ptr(), message.as_ptr())
                }
            }
            Callback::Fmi3(Some(callback)) => {
                let plain = |s: &str| CString::new(s.replace('\0', "?")).expect("NULs were replaced");
                let (category, message) = (plain(category), plain(message));
                // SAFETY: as above, for fmi3InstantiateCoSimulation's
                // logMessage; FMI 3.0's message is plain text, not a format.
                unsafe { callback(self.environment, status, category.as_ptr(), message.as_ptr()) }
            }
            Callback::Fmi2(None) | Callback::Fmi3(None) => {}
        }
    }

    /// Logs why a call failed: the one place a [`CallError`] becomes the
    /// message the master reads.
    pub fn error(&self, e: &CallError) {
        self.log(fmi2Error, "logStatusError", &e.to_string());
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn percent_signs_are_doubled_and_nuls_replaced() {
        assert_eq!(escape("100% sure %s").to_str().unwrap(), "100%% sure %%s");
        assert_eq!(escape("a\0b").to_str().unwrap(), "a?b");
    }
}
