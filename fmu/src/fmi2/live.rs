//! What this library has handed out and not yet taken back: its live
//! instances and FMU states, by address, kind and model. A pointer a master
//! passes is used as ours only if it is here, so a freed, foreign or
//! mistaken one (a state passed as an instance, a double free) is refused
//! without being read, which no mark inside the object could promise.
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

type Entry = (usize, Kind, TypeId);

static LIVE: RwLock<Vec<Entry>> = RwLock::new(Vec::new());

fn entry<M: 'static>(p: *mut c_void, kind: Kind) -> Entry {
    (p as usize, kind, TypeId::of::<M>())
}

/// Records `p` as a live `kind` of model `M`.
pub fn add<M: 'static>(p: *mut c_void, kind: Kind) {
    let mut live = LIVE.write().unwrap_or_else(|e| e.into_inner());
    live.push(entry::<M>(p, kind));
}

/// Whether `p` is a live `kind` of model `M`.
pub fn contains<M: 'static>(p: *mut c_void, kind: Kind) -> bool {
    let live = LIVE.read().unwrap_or_else(|e| e.into_inner());
    live.contains(&entry::<M>(p, kind))
}

/// Takes `p` back; whether it was live.
pub fn remove<M: 'static>(p: *mut c_void, kind: Kind) -> bool {
    let mut live = LIVE.write().unwrap_or_else(|e| e.into_inner());
    let Some(at) = live.iter().position(|e| *e == entry::<M>(p, kind)) else { return false };
    live.swap_remove(at);
    if live.is_empty() {
        live.shrink_to_fit();
    }
    true
}

#[cfg(test)]
mod tests {
    use super::*;

    struct A;
    struct B;

    #[test]
    fn a_pointer_is_ours_as_what_and_for_whom_it_was_handed_out() {
        let mut x = 0u8;
        let p = (&mut x as *mut u8).cast::<c_void>();
        assert!(!contains::<A>(p, Kind::Instance));
        add::<A>(p, Kind::Instance);
        assert!(contains::<A>(p, Kind::Instance));
        assert!(!contains::<A>(p, Kind::State), "an instance is no state");
        assert!(!contains::<B>(p, Kind::Instance), "nor another model's");
        assert!(remove::<A>(p, Kind::Instance));
        assert!(!remove::<A>(p, Kind::Instance), "freed twice");
        assert!(!contains::<A>(p, Kind::Instance));
    }
}
