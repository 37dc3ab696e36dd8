//! `testbed allan`: placeholder until the command lands (issue #6).

use super::CommandError;

#[derive(Debug, clap::Args)]
pub struct AllanArgs {
    pub input: std::path::PathBuf,
}

pub fn execute(_args: &AllanArgs) -> Result<(), CommandError> {
    Err(CommandError::Usage("testbed allan is not built yet".into()))
}
