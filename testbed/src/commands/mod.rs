//! The subcommands, as library functions the CLI and the tests share.

pub mod check;
pub mod compare;
pub mod run;

use crate::cosim::ControllerUnit;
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

/// The controller a variant runs with. In process for now; the FMU joins
/// here.
pub fn controller_for(v: &Variant) -> Result<Box<dyn ControllerUnit>, CommandError> {
    let unit = controllers::BalanceController::new(v.controller)
        .map_err(|e| CommandError::Run(format!("variant `{}`: {e}", v.name)))?;
    Ok(Box::new(unit))
}
