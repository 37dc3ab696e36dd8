//! The subcommands, as library functions the CLI and the tests share.

pub mod allan;
pub mod bench;
pub mod characterize;
pub mod check;
pub mod compare;
pub mod fmu;
pub mod run;

use std::collections::HashMap;
use std::path::{Path, PathBuf};

use crate::cosim::{ControllerFmu, ControllerUnit, InProcessUnit};
use crate::scenario::{ScenarioError, Variant};
use ::fmu::balance::MeasurementMode;

/// How an analysis (`allan`, `characterize`) reads time and writes its
/// report.
#[derive(Debug, Clone, Default, clap::Args)]
pub struct ReportArgs {
    /// Time column, seconds (default: the first of t_s, time_s, time, t).
    #[arg(long)]
    pub time_column: Option<String>,
    /// Folder for the report (JSON) and the plots (default: a folder beside
    /// the CSV, named after the tool).
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Replace an earlier report there instead of refusing.
    #[arg(long)]
    pub overwrite: bool,
    /// Print the report as JSON on stdout instead of the table.
    #[arg(long)]
    pub json: bool,
}

/// Why a command failed, and so which exit code it gets.
#[derive(Debug, thiserror::Error)]
pub enum CommandError {
    /// Bad input from the user: exit code 2, nothing run.
    #[error("{0}")]
    Scenario(#[from] ScenarioError),
    #[error("{0}")]
    Usage(String),
    /// The run itself failed: exit code 1.
    #[error("{0}")]
    Run(String),
}

/// Makes `dir` an empty output folder. An existing non-empty folder is never
/// mixed with new output: it is refused, or, when `ours` says this tool
/// wrote it (`what` names that output) and `overwrite` is given, removed
/// first. A folder that is not ours is never removed.
pub(crate) fn fresh_dir(
    dir: &Path,
    overwrite: bool,
    ours: impl Fn(&Path) -> bool,
    what: &str,
) -> Result<(), CommandError> {
    let occupied = dir.exists() && (!dir.is_dir() || std::fs::read_dir(dir).map_or(true, |mut d| d.next().is_some()));
    if occupied {
        if !dir.is_dir() || !ours(dir) {
            return Err(CommandError::Usage(format!(
                "{} exists and holds no {what} of this tool; choose another --out DIR (nothing was removed)",
                dir.display()
            )));
        }
        if !overwrite {
            return Err(CommandError::Usage(format!(
                "{} already holds a {what}; pass --overwrite to replace it, or --out DIR to write elsewhere",
                dir.display()
            )));
        }
        std::fs::remove_dir_all(dir).map_err(|e| CommandError::Run(format!("cannot clear {}: {e}", dir.display())))?;
    }
    std::fs::create_dir_all(dir).map_err(|e| CommandError::Run(format!("cannot create {}: {e}", dir.display())))
}

impl CommandError {
    pub fn exit_code(&self) -> i32 {
        match self {
            CommandError::Scenario(_) | CommandError::Usage(_) => 2,
            CommandError::Run(_) => 1,
        }
    }
}

/// The FMU's `measurement_mode` for a variant's measurement.
pub fn measurement_mode(v: &Variant) -> MeasurementMode {
    match v.measurement {
        crate::scenario::Measurement::DirectStates => MeasurementMode::DirectStates,
        crate::scenario::Measurement::ImuOdometry(_) => MeasurementMode::ImuOdometry,
    }
}

/// Makes the controller each variant runs with: in process, or from an FMU
/// (the variant's `[controller] fmu`, or `--controller-fmu` for all).
/// Each FMU file is unpacked once and instantiated per trial.
pub struct Controllers {
    override_fmu: Option<PathBuf>,
    loaded: HashMap<PathBuf, ControllerFmu>,
}

impl Controllers {
    pub fn new(override_fmu: Option<PathBuf>) -> Self {
        Self { override_fmu, loaded: HashMap::new() }
    }

    /// The FMU a variant runs with, if any.
    pub fn fmu_of<'a>(&'a self, v: &'a Variant) -> Option<&'a Path> {
        self.override_fmu.as_deref().or(v.controller_fmu.as_deref())
    }

    pub fn make(&mut self, v: &Variant, trial: u64) -> Result<Box<dyn ControllerUnit>, CommandError> {
        let fail = |e: String| CommandError::Run(format!("variant `{}`: {e}", v.name));
        let Some(path) = self.override_fmu.clone().or_else(|| v.controller_fmu.clone()) else {
            let unit = controllers::BalanceController::new(v.controller).map_err(|e| fail(e.to_string()))?;
            return Ok(Box::new(InProcessUnit::new(unit, v.plant.link_length_m)));
        };
        if !self.loaded.contains_key(&path) {
            let fmu = ControllerFmu::load(&path).map_err(|e| CommandError::Usage(e.to_string()))?;
            self.loaded.insert(path.clone(), fmu);
        }
        let name = format!("{}_{trial}", v.name);
        let unit = self.loaded[&path]
            .instantiate(&name, &v.controller, v.plant.link_length_m, measurement_mode(v))
            .map_err(|e| fail(e.to_string()))?;
        Ok(Box::new(unit))
    }
}
