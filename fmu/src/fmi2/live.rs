//! What this library has handed out and not yet taken back: its live
//! instances and FMU states, by address, kind, model and owner (the
//! instance a state was saved from). A pointer a master passes is used as
//! ours only if it is here, so a freed, foreign or mistaken one (a state
//! passed as an instance, another instance's state, a double free) is
//! refused without being read, which no mark inside the object could
//! promise. Taking a pointer back is what entitles the caller to free it,
//! so two frees racing on one pointer free it once.
//!
//! The list gives its memory back when it empties: a master that unloads
//! the library after freeing everything leaves nothing of it on the heap
//! (`tests/fmu_leaks.rs`). A lookup takes a read lock and scans the few
//! entries a master holds at once.

use std::any::TypeId;
use std::ffi::c_void;
use std::sync::RwLock;

/// What a pointer was handed out as.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Kind {
    Instance,
    State,
}

/// Address, kind, model, owner (0 for an instance).
type Entry = (usize, Kind, TypeId, usize);

static LIVE: RwLock<Vec<Entry>> = RwLock::new(Vec::new());

fn entry<M: 'static>(p: *const c_void, kind: Kind, owner: *const c_void) -> Entry {
    (p as usize, kind, TypeId::of::<M>(), owner as usize)
}

/// Records `p` as a live `kind` of model `M`, owned by `owner` (an FMU
/// state's instance; NULL for an instance).
pub fn add<M: 'static>(p: *const c_void, kind: Kind, owner: *const c_void) {
    let mut live = LIVE.write().unwrap_or_else(|e| e.into_inner());
    live.push(entry::<M>(p, kind, owner));
}

/// Whether `p` is a live `kind` of model `M` owned by `owner`.
pub fn contains<M: 'static>(p: *const c_void, kind: Kind, owner: *const c_void) -> bool {
    let live = LIVE.read().unwrap_or_else(|e| e.into_inner());
    live.contains(&entry::<M>(p, kind, owner))
}

/// Takes `p` back; whether it was live (and so whether the caller may free
/// it).
pub fn remove<M: 'static>(p: *const c_void, kind: Kind, owner: *const c_void) -> bool {
    let mut live = LIVE.write().unwrap_or_else(|e| e.into_inner());
    let Some(at) = live.iter().position(|e| *e == entry::<M>(p, kind, owner)) else { return false };
    live.swap_remove(at);
    if live.is_empty() {
        live.shrink_to_fit();
    }
    true
}

/// Takes back every FMU state `owner` saved, for its instance's free: the
/// addresses, which the caller frees.
pub fn remove_owned<M: 'static>(owner: *const c_void) -> Vec<usize> {
    let mut live = LIVE.write().unwrap_or_else(|e| e.into_inner());
    let mine = |e: &Entry| e.1 == Kind::State && e.2 == TypeId::of::<M>() && e.3 == owner as usize;
    let taken: Vec<usize> = live.iter().filter(|e| mine(e)).map(|e| e.0).collect();
    live.retain(|e| !mine(e));
    if live.is_empty() {
        live.shrink_to_fit();
    }
    taken
}

#[cfg(test)]
mod tests {
    use super::*;

    struct A;
    struct B;

    #[test]
    fn a_pointer_is_ours_as_what_and_for_whom_it_was_handed_out() {
        let (x, y) = (0u8, 0u8);
        let (p, q) = ((&x as *const u8).cast::<c_void>(), (&y as *const u8).cast::<c_void>());
        let none = std::ptr::null();
        assert!(!contains::<A>(p, Kind::Instance, none));
        add::<A>(p, Kind::Instance, none);
        assert!(contains::<A>(p, Kind::Instance, none));
        assert!(!contains::<A>(p, Kind::State, none), "an instance is no state");
        assert!(!contains::<B>(p, Kind::Instance, none), "nor another model's");
        add::<A>(q, Kind::State, p);
        assert!(contains::<A>(q, Kind::State, p));
        assert!(!contains::<A>(q, Kind::State, none), "a state is its instance's only");
        assert!(remove::<A>(q, Kind::State, p));
        add::<A>(q, Kind::State, p);
        assert_eq!(remove_owned::<A>(p), vec![q as usize], "an instance's free takes its states");
        assert!(!contains::<A>(q, Kind::State, p));
        assert!(remove::<A>(p, Kind::Instance, none));
        assert!(!remove::<A>(p, Kind::Instance, none), "freed twice");
        assert!(!contains::<A>(p, Kind::Instance, none));
    }
}
