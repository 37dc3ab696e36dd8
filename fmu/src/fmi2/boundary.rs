//! Crossing the C boundary, for both standards' C APIs: the instance
//! behind a pointer, C arrays and strings as slices and text, and a call
//! run with its panic caught and its error logged.

use std::ffi::{CStr, c_char, c_void};
use std::panic::{AssertUnwindSafe, catch_unwind};

use super::error::{Api, CallError};
use super::ffi::{fmi2Error, fmi2Status};
use super::instance::{CallResult, Inner, Instance, Snapshot};
use super::live::{self, Kind};
use super::model::Fmi2Model;
use super::state_machine::Phase;

const ERROR: fmi2Status = fmi2Error;

fn panic_text(payload: &(dyn std::any::Any + Send)) -> String {
    payload
        .downcast_ref::<&str>()
        .map(|s| s.to_string())
        .or_else(|| payload.downcast_ref::<String>().cloned())
        .unwrap_or_else(|| "unknown panic".to_string())
}

/// Our instance behind `c`, or `None` for NULL or a pointer that is not one
/// of our live instances.
///
/// # Safety
/// None beyond FMI's: any pointer is looked up before it is read
/// ([`live`]), so NULL, a freed instance, a state or foreign memory is
/// refused.
pub(crate) unsafe fn instance<'a, M: Fmi2Model>(c: *mut c_void) -> Option<&'a Instance<M>> {
    if c.is_null() || !live::contains::<M>(c, Kind::Instance, std::ptr::null()) {
        return None;
    }
    // SAFETY: a live instance this library made with Box::into_raw.
    Some(unsafe { &*(c as *const Instance<M>) })
}

/// Frees instance `c`, and every FMU state it saved (FMI: freeing an
/// instance frees all it allocated), if `check` lets the call through in
/// its state; each standard's `free_instance`. Nothing of it escapes as a
/// panic, and a pointer two frees race on is freed once.
///
/// # Safety
/// As [`instance`].
pub(crate) unsafe fn free_instance<M: Fmi2Model>(c: *mut c_void, check: impl FnOnce(Phase) -> Result<(), CallError>) {
    let _ = catch_unwind(AssertUnwindSafe(|| {
        // SAFETY: forwarded contract.
        let Some(inst) = (unsafe { instance::<M>(c) }) else { return };
        let owner = {
            let inner = inst.lock();
            if let Err(e) = check(inner.core.phase) {
                inner.fail(&e);
                return;
            }
            (&*inner as *const Inner<M>).cast::<c_void>()
        };
        // SAFETY: the registry handed these back, once: they came from
        // Box::into_raw here and nothing else frees them.
        unsafe {
            for state in live::remove_owned::<M>(owner) {
                drop(Box::from_raw(state as *mut Snapshot<M>));
            }
            if live::remove::<M>(c, Kind::Instance, std::ptr::null()) {
                drop(Box::from_raw(c as *mut Instance<M>));
            }
        }
    }));
}

/// Runs `f` on the instance behind `c`, if it is one of ours: its error
/// logged and turned into `fmi2Error` (`fmi3Error`, the same number), a
/// panic into the error state. Each standard's `call` checks its state
/// table first.
///
/// # Safety
/// As [`instance`].
pub(crate) unsafe fn run<M: Fmi2Model>(
    c: *mut c_void,
    function: Api,
    f: impl FnOnce(&mut Inner<M>) -> CallResult<std::ffi::c_uint>,
) -> std::ffi::c_uint {
    // SAFETY: forwarded contract.
    let Some(inst) = (unsafe { instance::<M>(c) }) else { return ERROR };
    let outcome = catch_unwind(AssertUnwindSafe(|| {
        let mut inner = inst.lock();
        match f(&mut inner) {
            Ok(status) => status,
            Err(e) => inner.fail(&e),
        }
    }));
    outcome.unwrap_or_else(|payload| {
        let mut inner = inst.lock();
        inner.core.phase = Phase::Error;
        inner.fail(&CallError::Panic { function, message: panic_text(&*payload) })
    })
}

/// A C array of `n` elements as a slice; NULL is accepted only for `n = 0`.
///
/// # Safety
/// A non-NULL `p` must point to `n` readable elements.
pub(crate) unsafe fn slice<'a, T>(p: *const T, n: usize, what: &'static str) -> CallResult<&'a [T]> {
    if n == 0 {
        return Ok(&[]);
    }
    if p.is_null() {
        return Err(CallError::NullArray { what, len: n });
    }
    // SAFETY: per the contract above.
    Ok(unsafe { std::slice::from_raw_parts(p, n) })
}

/// # Safety
/// A non-NULL `p` must point to `n` writable elements.
pub(crate) unsafe fn slice_mut<'a, T>(p: *mut T, n: usize, what: &'static str) -> CallResult<&'a mut [T]> {
    if n == 0 {
        return Ok(&mut []);
    }
    if p.is_null() {
        return Err(CallError::NullArray { what, len: n });
    }
    // SAFETY: per the contract above.
    Ok(unsafe { std::slice::from_raw_parts_mut(p, n) })
}

/// # Safety
/// A non-NULL `s` must be a NUL-terminated string.
pub(crate) unsafe fn text<'a>(s: *const c_char) -> Option<&'a str> {
    if s.is_null() {
        return None;
    }
    // SAFETY: per the contract above.
    unsafe { CStr::from_ptr(s) }.to_str().ok()
}
