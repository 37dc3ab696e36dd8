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

use crate::cosim::{ControllerFmu, ControllerUnit};
use crate::scenario::{ScenarioError, Variant};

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

impl CommandError {
    pub fn exit_code(&self) -> i32 {
        match self {
            CommandError::Scenario(_) | CommandError::Usage(_) => 2,
            CommandError::Run(_) => 1,
        }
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
            return Ok(Box::new(unit));
        };
        if !self.loaded.contains_key(&path) {
            let fmu = ControllerFmu::load(&path).map_err(|e| CommandError::Usage(e.to_string()))?;
            self.loaded.insert(path.clone(), fmu);
        }
        let name = format!("{}_{trial}", v.name);
        let unit = self.loaded[&path]
            .instantiate(&name, &v.controller, v.plant.link_length_m)
            .map_err(|e| fail(e.to_string()))?;
        Ok(Box::new(unit))
    }
}
