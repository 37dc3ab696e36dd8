//! What a command prints: one way for every report, and a closed pipe that
//! ends the program quietly, as ripgrep does.

use std::io::Write;
use std::process::ExitCode;

use serde::Serialize;

use crate::error::CommandError;

/// A command's result as a person reads it (the table) and as a program
/// reads it (`--json`).
pub trait Report: Serialize {
    fn table(&self) -> String;
}

/// Prints `report` to stdout, as JSON or as its table.
pub fn emit<R: Report>(report: &R, json: bool) -> Result<(), CommandError> {
    let text =
        if json { serde_json::to_string_pretty(report).expect("reports serialise") + "\n" } else { report.table() };
    print_text(&text)
}

/// Writes `text` to stdout and flushes it: errors come back instead of
/// panicking (`print!` panics on a closed pipe).
pub fn print_text(text: &str) -> Result<(), CommandError> {
    let mut out = std::io::stdout().lock();
    out.write_all(text.as_bytes()).and_then(|_| out.flush()).map_err(CommandError::Output)
}

/// The exit of a command that returned `result`: 0 on success and on a
/// reader that went away (`| head`: nothing more to say, as ripgrep), else
/// the error's code with its chain on stderr.
pub fn finish(result: Result<(), CommandError>) -> ExitCode {
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) if e.is_broken_pipe() => ExitCode::SUCCESS,
        Err(e) => {
            // Stderr closed too: nobody to tell, but the exit code still says.
            let _ = writeln!(std::io::stderr(), "error: {}", e.chain());
            ExitCode::from(e.exit_code())
        }
    }
}
