//! The master's and the host's shared page: a header of four futex words
//! and a payload that holds one call's arguments, then its answer.
//!
//! The hand-off is a sequence number each way. The master writes a call's
//! arguments into the payload and publishes `request = n`; the host runs
//! the call, writes the answer over the arguments and publishes `response =
//! n`. Whoever waits spins a few tens of microseconds first (the other side
//! usually answers within that: a `fmi2SetReal` takes well under one) and
//! then sleeps on the word with `futex(2)`; whoever publishes wakes it only
//! when its `asleep` flag says it sleeps, so that a busy exchange makes no
//! system call at all. A call is one round trip whatever it carries.

use std::os::fd::{AsFd, OwnedFd};
use std::sync::atomic::{AtomicU32, Ordering::SeqCst};
use std::time::{Duration, Instant};

use rustix::fs::{MemfdFlags, ftruncate, memfd_create};
use rustix::mm::{MapFlags, ProtFlags, mmap, munmap};
use rustix::thread::futex;

/// The whole region: the header's cache line, then the payload. Large
/// enough for any serialized FMU state the testbed's tests meet; a larger
/// one is refused by name, not truncated. The memory file is sparse: only
/// the pages a call touches are ever backed.
pub const REGION_BYTES: usize = 16 << 20;
const HEADER_BYTES: usize = 64;

/// How long a waiter spins before it sleeps.
const SPIN: Duration = Duration::from_micros(60);
/// Spins before each turn of the loop yields the core (about a
/// microsecond).
const PURE_SPINS: u32 = 256;

#[repr(C)]
struct Header {
    /// The number of the latest call the master published.
    request: AtomicU32,
    /// The number of the latest call the host answered.
    response: AtomicU32,
    /// Set while the host sleeps on `request`.
    host_asleep: AtomicU32,
    /// Set while the master sleeps on `response`.
    master_asleep: AtomicU32,
    /// Bytes of the payload the latest message fills.
    len: AtomicU32,
}

/// The mapped region, on either side.
pub struct Region {
    ptr: *mut u8,
}

// SAFETY: the region is plain shared memory; who may touch the payload when
// is the protocol's business (one side at a time, handed over through the
// header's atomics).
unsafe impl Send for Region {}

impl Region {
    /// A new region and the memory file behind it, for the host to map.
    pub fn create() -> std::io::Result<(Self, OwnedFd)> {
        let fd = memfd_create("testbed-fmu-host", MemfdFlags::CLOEXEC)?;
        ftruncate(&fd, REGION_BYTES as u64)?;
        Ok((Self::map(fd.as_fd())?, fd))
    }

    /// The region whose memory file the master handed over.
    pub fn open(fd: OwnedFd) -> std::io::Result<Self> {
        Self::map(fd.as_fd())
    }

    fn map(fd: std::os::fd::BorrowedFd) -> std::io::Result<Self> {
        // SAFETY: a fresh shared mapping of the whole file; unmapped on drop.
        let ptr = unsafe {
            mmap(std::ptr::null_mut(), REGION_BYTES, ProtFlags::READ | ProtFlags::WRITE, MapFlags::SHARED, fd, 0)
        }?;
        Ok(Self { ptr: ptr.cast() })
    }

    fn header(&self) -> &Header {
        // SAFETY: the mapping starts with the header, page-aligned; both
        // sides touch it only through its atomics.
        unsafe { &*(self.ptr as *const Header) }
    }

    /// The payload, to read or write while this side holds it.
    pub fn payload(&mut self) -> &mut [u8] {
        // SAFETY: inside the mapping; the other side does not touch the
        // payload until this side publishes.
        unsafe { std::slice::from_raw_parts_mut(self.ptr.add(HEADER_BYTES), REGION_BYTES - HEADER_BYTES) }
    }

    /// The message the other side published: its first `len` bytes.
    pub fn message(&mut self) -> &[u8] {
        let len = (self.header().len.load(SeqCst) as usize).min(REGION_BYTES - HEADER_BYTES);
        &self.payload()[..len]
    }

    /// The master: publishes call `n`, whose `len` bytes it wrote.
    pub fn publish_request(&self, n: u32, len: usize) {
        let h = self.header();
        h.len.store(len as u32, SeqCst);
        h.request.store(n, SeqCst);
        if h.host_asleep.load(SeqCst) != 0 {
            let _ = futex::wake(&h.request, futex::Flags::empty(), 1);
        }
    }

    /// The host: publishes its answer to call `n`.
    pub fn publish_response(&self, n: u32, len: usize) {
        let h = self.header();
        h.len.store(len as u32, SeqCst);
        h.response.store(n, SeqCst);
        if h.master_asleep.load(SeqCst) != 0 {
            let _ = futex::wake(&h.response, futex::Flags::empty(), 1);
        }
    }

    /// The host: the next call's number, once the master publishes one
    /// after `last`. Waits as long as it takes (the host's watchdog ends it
    /// if the master goes).
    pub fn next_request(&self, last: u32) -> u32 {
        let h = self.header();
        wait(&h.request, last, &h.host_asleep, None, &mut || true).unwrap_or(last)
    }

    /// The master: waits for the answer to call `n` (the response word
    /// then moves from `n − 1` to `n`) until `deadline`, asking `alive`
    /// between sleeps whether the host still runs. `Err` when it did not
    /// come: the deadline passed, or `alive` said no.
    pub fn await_response(&self, n: u32, deadline: Instant, alive: &mut dyn FnMut() -> bool) -> Result<(), ()> {
        let h = self.header();
        let last = n.wrapping_sub(1);
        match wait(&h.response, last, &h.master_asleep, Some(deadline), alive) {
            Some(got) if got == n => Ok(()),
            _ => Err(()),
        }
    }
}

impl Drop for Region {
    fn drop(&mut self) {
        // SAFETY: the mapping made in `map`, unmapped once.
        unsafe {
            let _ = munmap(self.ptr.cast(), REGION_BYTES);
        }
    }
}

/// Waits until `word` differs from `last` and returns its value: spins,
/// then sleeps on the futex in slices of at most 20 ms, between which
/// `alive` is asked. `None` past `deadline` or when `alive` says no.
fn wait(
    word: &AtomicU32,
    last: u32,
    asleep: &AtomicU32,
    deadline: Option<Instant>,
    alive: &mut dyn FnMut() -> bool,
) -> Option<u32> {
    let start = Instant::now();
    let mut spins = 0u32;
    loop {
        let v = word.load(SeqCst);
        if v != last {
            return Some(v);
        }
        spins += 1;
        if spins.is_multiple_of(64) && start.elapsed() > SPIN {
            break;
        }
        if spins < PURE_SPINS {
            std::hint::spin_loop();
        } else {
            // The other side may be waiting for this core (more processes
            // than cores: parallel trials, each a master and a host): let
            // it run rather than spin its time slice away.
            std::thread::yield_now();
        }
    }
    const SLICE: Duration = Duration::from_millis(20);
    loop {
        let slice = match deadline {
            Some(d) => {
                let now = Instant::now();
                if now >= d {
                    return None;
                }
                (d - now).min(SLICE)
            }
            None => SLICE,
        };
        // Announce the sleep, then look once more: a publisher that stored
        // its word before seeing the flag is seen here (both SeqCst).
        asleep.store(1, SeqCst);
        let v = word.load(SeqCst);
        if v != last {
            asleep.store(0, SeqCst);
            return Some(v);
        }
        let timeout = futex::Timespec { tv_sec: slice.as_secs() as i64, tv_nsec: i64::from(slice.subsec_nanos()) };
        // EAGAIN (the word moved), EINTR and ETIMEDOUT all mean: look again.
        let _ = futex::wait(word, futex::Flags::empty(), last, Some(&timeout));
        asleep.store(0, SeqCst);
        let v = word.load(SeqCst);
        if v != last {
            return Some(v);
        }
        if !alive() {
            return None;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_call_and_its_answer_cross_between_two_mappings_of_one_file() {
        let (mut master, fd) = Region::create().unwrap();
        let mut host = Region::open(fd.try_clone().unwrap()).unwrap();
        let server = std::thread::spawn(move || {
            let mut last = 0;
            for _ in 0..1000 {
                let n = host.next_request(last);
                let x = u64::from_le_bytes(host.message()[..8].try_into().unwrap());
                host.payload()[..8].copy_from_slice(&(x * 2).to_le_bytes());
                host.publish_response(n, 8);
                last = n;
            }
        });
        for n in 1..=1000u32 {
            master.payload()[..8].copy_from_slice(&u64::from(n).to_le_bytes());
            master.publish_request(n, 8);
            master.await_response(n, Instant::now() + Duration::from_secs(10), &mut || true).unwrap();
            assert_eq!(u64::from_le_bytes(master.message()[..8].try_into().unwrap()), 2 * u64::from(n));
        }
        server.join().unwrap();
    }

    #[test]
    fn a_waiter_gives_up_at_its_deadline_and_when_told_the_other_side_is_gone() {
        let (master, _fd) = Region::create().unwrap();
        let t = Instant::now();
        assert!(master.await_response(1, t + Duration::from_millis(50), &mut || true).is_err());
        assert!(t.elapsed() >= Duration::from_millis(50));
        let far = Instant::now() + Duration::from_secs(60);
        let t = Instant::now();
        assert!(master.await_response(1, far, &mut || false).is_err());
        assert!(t.elapsed() < Duration::from_secs(5), "gave up at the first look, not at the deadline");
    }
}
