//! Messages the FMUs we load log, kept so an error can say why.
//!
//! The `fmi` crate forwards an FMU's log callback to the `log` crate, with
//! the instance name as the target. This backend keeps each thread's latest
//! warning or error; [`take_last`] hands it to the error being built.

use std::cell::RefCell;

struct Capture;

thread_local! {
    static LAST: RefCell<Option<String>> = const { RefCell::new(None) };
}

impl log::Log for Capture {
    fn enabled(&self, metadata: &log::Metadata) -> bool {
        metadata.level() <= log::Level::Warn
    }

    fn log(&self, record: &log::Record) {
        if self.enabled(record.metadata()) {
            let text = format!("{}: {}", record.target(), record.args());
            LAST.with(|l| *l.borrow_mut() = Some(text));
        }
    }

    fn flush(&self) {}
}

static CAPTURE: Capture = Capture;

/// Installs the capture once per process (a no-op if another logger is set).
pub fn install() {
    if log::set_logger(&CAPTURE).is_ok() {
        log::set_max_level(log::LevelFilter::Warn);
    }
}

/// The latest warning or error an FMU logged on this thread, if any.
pub fn take_last() -> Option<String> {
    LAST.with(|l| l.borrow_mut().take())
}
