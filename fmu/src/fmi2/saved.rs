//! The FMU-state calls of both standards (`fmi2GetFMUstate` …
//! `fmi2DeSerializeFMUstate`, `fmi3GetFMUState` … `fmi3DeserializeFMUState`),
//! on an instance whose C API has already checked the call against its
//! state table. The two standards' functions take the same arguments.

use std::ffi::c_void;

use super::boundary::{slice, slice_mut};
use super::error::{Api, CallError};
use super::instance::{CallResult, Inner, Snapshot};
use super::live::{self, Kind};
use super::model::Fmi2Model;

/// The instance an FMU state belongs to, as the registry knows it: the
/// instance's own state, which lives as long as the instance.
fn owner<M: Fmi2Model>(i: &Inner<M>) -> *const c_void {
    (i as *const Inner<M>).cast()
}

/// The snapshot behind `s`, if it is a live one of `i`'s ([`live`]):
/// foreign, freed and another instance's are refused without being read.
/// The state is used under `i`'s lock, which is its owner's.
///
/// # Safety
/// None beyond FMI's (the master does not free `s` during the call).
pub(crate) unsafe fn snapshot<'a, M: Fmi2Model>(
    i: &Inner<M>,
    function: Api,
    s: *mut c_void,
) -> CallResult<&'a mut Snapshot<M>> {
    if s.is_null() {
        return Err(CallError::NullArgument { function, what: "the FMU state" });
    }
    if !live::contains::<M>(s, Kind::State, owner(i)) {
        return Err(CallError::ForeignFmuState { function });
    }
    // SAFETY: a live snapshot this instance made with Box::into_raw.
    Ok(unsafe { &mut *(s as *mut Snapshot<M>) })
}

/// A new snapshot handed to the master, recorded as `i`'s.
fn hand_out<M: Fmi2Model>(i: &Inner<M>, snap: Snapshot<M>) -> *mut c_void {
    let p = Box::into_raw(Box::new(snap)) as *mut c_void;
    live::add::<M>(p, Kind::State, owner(i));
    p
}

/// Saves the instance into `*state`: a new snapshot if it is NULL, else
/// over the one it holds.
///
/// # Safety
/// `state` is NULL or points to NULL or to a snapshot of ours.
pub(crate) unsafe fn get<M: Fmi2Model>(i: &mut Inner<M>, function: Api, state: *mut *mut c_void) -> CallResult {
    if state.is_null() {
        return Err(CallError::NullArgument { function, what: "FMUstate" });
    }
    // SAFETY: per the contract.
    unsafe {
        if (*state).is_null() {
            *state = hand_out(i, i.snapshot());
        } else {
            *snapshot::<M>(i, function, *state)? = i.snapshot();
        }
    }
    Ok(())
}

/// # Safety
/// `state` is NULL or a snapshot of ours.
pub(crate) unsafe fn set<M: Fmi2Model>(i: &mut Inner<M>, function: Api, state: *mut c_void) -> CallResult {
    // SAFETY: per the contract.
    let snap = unsafe { snapshot::<M>(i, function, state)? };
    i.restore(snap);
    Ok(())
}

/// Frees `*state` and sets it to NULL; NULL is nothing to free.
///
/// # Safety
/// `state` is NULL or points to a pointer (NULL, ours or not).
pub(crate) unsafe fn free<M: Fmi2Model>(i: &Inner<M>, function: Api, state: *mut *mut c_void) -> CallResult {
    // SAFETY: per the contract; a pointer taken back from the registry came
    // from Box::into_raw, and only its taker frees it.
    unsafe {
        if state.is_null() || (*state).is_null() {
            return Ok(());
        }
        if !live::remove::<M>(*state, Kind::State, owner(i)) {
            return Err(CallError::ForeignFmuState { function });
        }
        drop(Box::from_raw(*state as *mut Snapshot<M>));
        *state = std::ptr::null_mut();
    }
    Ok(())
}

/// # Safety
/// `size` is NULL or writable; `state` NULL or a snapshot of ours.
pub(crate) unsafe fn size<M: Fmi2Model>(
    i: &mut Inner<M>,
    function: Api,
    state: *mut c_void,
    size: *mut usize,
) -> CallResult {
    if size.is_null() {
        return Err(CallError::NullArgument { function, what: "size" });
    }
    // SAFETY: per the contract.
    unsafe {
        let snap = snapshot::<M>(i, function, state)?;
        *size = i.serialize(snap)?.len();
    }
    Ok(())
}

/// # Safety
/// `buffer` is NULL or holds `size` writable bytes; `state` NULL or a
/// snapshot of ours.
pub(crate) unsafe fn serialize<M: Fmi2Model>(
    i: &mut Inner<M>,
    function: Api,
    state: *mut c_void,
    buffer: *mut u8,
    size: usize,
) -> CallResult {
    // SAFETY: per the contract.
    let snap = unsafe { snapshot::<M>(i, function, state)? };
    let bytes = i.serialize(snap)?;
    if size < bytes.len() {
        return Err(CallError::BufferTooSmall { function, size, needed: bytes.len() });
    }
    // SAFETY: per the contract, `size` ≥ the bytes written.
    let out = unsafe { slice_mut(buffer, bytes.len(), "serializedState")? };
    out.copy_from_slice(&bytes);
    Ok(())
}

/// # Safety
/// `buffer` is NULL or holds `size` readable bytes; `state` is NULL or
/// points to NULL or to a snapshot of ours.
pub(crate) unsafe fn deserialize<M: Fmi2Model>(
    i: &mut Inner<M>,
    function: Api,
    buffer: *const u8,
    size: usize,
    state: *mut *mut c_void,
) -> CallResult {
    if state.is_null() {
        return Err(CallError::NullArgument { function, what: "FMUstate" });
    }
    // SAFETY: per the contract.
    unsafe {
        let bytes = slice(buffer, size, "serializedState")?;
        let snap = i.deserialize(function, bytes)?;
        if (*state).is_null() {
            *state = hand_out(i, snap);
        } else {
            *snapshot::<M>(i, function, *state)? = snap;
        }
    }
    Ok(())
}
