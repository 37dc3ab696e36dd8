//! `testbed view RUN`: where a run's MCAP recordings are, how to open them
//! in Foxglove and in Rerun, and, with `rerun` on the PATH, opening them in
//! it.

use std::path::{Path, PathBuf};

use serde::Serialize;

use super::CommandError;
use crate::output::Report;

#[derive(Debug, Clone, clap::Args)]
pub struct ViewArgs {
    /// A run folder of `testbed run --record mcap` (a scenario's, holding a
    /// folder per variant, or one variant's), or a `run.mcap`.
    pub run: PathBuf,
    /// Open them in `rerun` even when not on a terminal (it must be on the
    /// PATH); by default only a terminal's user gets the viewer.
    #[arg(long, conflicts_with = "no_open")]
    pub open: bool,
    /// Only say how to open the recordings, even with `rerun` on the PATH.
    #[arg(long)]
    pub no_open: bool,
    /// Print the report as JSON on stdout.
    #[arg(long)]
    pub json: bool,
}

/// The recordings of a run and the viewers' commands for them.
#[derive(Debug, Clone, Serialize)]
pub struct ViewReport {
    pub recordings: Vec<String>,
    /// `rerun FILE…`: the Rerun viewer (`pip install rerun-sdk`) opens MCAP.
    pub rerun_command: Vec<String>,
    /// The `rerun` found on the PATH, if any.
    pub rerun: Option<String>,
    /// Whether `testbed view` opened the recordings in it.
    pub opened: bool,
}

impl Report for ViewReport {
    fn table(&self) -> String {
        let mut out = String::from("recordings:\n");
        for r in &self.recordings {
            out.push_str(&format!("  {r}\n"));
        }
        out.push_str(
            "Foxglove: open https://app.foxglove.dev (or the desktop app) and drop a file on it, or use\n  \
             Open local file…; the 3D panel draws /tf and /scene, a Plot panel the fields of\n  \
             /truth, /estimator, /command …, and the Log panel the /events.\n",
        );
        out.push_str(&format!(
            "Rerun:    {}\n  (pip install rerun-sdk; `rerun mcap convert FILE -o FILE.rrd` makes an .rrd)\n",
            self.rerun_command.join(" ")
        ));
        match (&self.rerun, self.opened) {
            (Some(r), true) => out.push_str(&format!("opened in {r}\n")),
            (Some(r), false) => out.push_str(&format!("`testbed view --open` opens them in {r}\n")),
            (None, _) => out.push_str("no `rerun` on the PATH: nothing opened\n"),
        }
        out
    }
}

/// The MCAP files of `run`: itself, its `run.mcap`, or those of its
/// variants' folders, in name order.
pub fn recordings(run: &Path) -> Result<Vec<PathBuf>, CommandError> {
    if run.is_file() {
        if run.extension().is_some_and(|e| e == "mcap") {
            return Ok(vec![run.to_path_buf()]);
        }
        return Err(CommandError::Usage(format!("{}: not an MCAP recording (.mcap)", run.display())));
    }
    if !run.is_dir() {
        return Err(CommandError::Usage(format!(
            "{}: no such run folder; give a folder of `testbed run` or a run.mcap",
            run.display()
        )));
    }
    let own = run.join("run.mcap");
    if own.is_file() {
        return Ok(vec![own]);
    }
    let entries =
        std::fs::read_dir(run).map_err(|e| CommandError::because(format!("cannot read {}", run.display()), e))?;
    let mut found: Vec<PathBuf> =
        entries.filter_map(|e| e.ok()).map(|e| e.path().join("run.mcap")).filter(|p| p.is_file()).collect();
    found.sort();
    if found.is_empty() {
        return Err(CommandError::Usage(format!(
            "{}: no run.mcap here or in its variants' folders; record one with `testbed run SCENARIO --record mcap`",
            run.display()
        )));
    }
    Ok(found)
}

/// Finds the recordings, says how to open them, and opens them in `rerun`
/// if it is on the PATH and the user is at a terminal, or `--open` says so
/// (waiting for the viewer to close). A script, a pipe or a test gets the
/// words only: a viewer window is for a person.
pub fn execute(args: &ViewArgs) -> Result<(), CommandError> {
    use std::io::IsTerminal;
    let files = recordings(&args.run)?;
    let rerun = which::which("rerun").ok();
    if args.open && rerun.is_none() {
        return Err(CommandError::Usage(
            "--open: no `rerun` on the PATH; install it with `pip install rerun-sdk`".to_string(),
        ));
    }
    let open = args.open || (!args.no_open && !args.json && std::io::stdout().is_terminal());
    let shown: Vec<String> = files.iter().map(|f| f.display().to_string()).collect();
    let mut report = ViewReport {
        rerun_command: std::iter::once("rerun".to_string()).chain(shown.iter().cloned()).collect(),
        recordings: shown,
        rerun: rerun.as_ref().map(|r| r.display().to_string()),
        opened: false,
    };
    if let Some(viewer) = rerun.filter(|_| open) {
        // Said first: the viewer holds the terminal until it closes.
        report.opened = true;
        crate::output::emit(&report, args.json)?;
        let status = std::process::Command::new(&viewer)
            .args(&files)
            .status()
            .map_err(|e| CommandError::because(format!("cannot start {}", viewer.display()), e))?;
        if !status.success() {
            return Err(CommandError::run(format!("{} exited with {status}", viewer.display())));
        }
        return Ok(());
    }
    crate::output::emit(&report, args.json)
}
