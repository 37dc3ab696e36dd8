//! `testbed characterize`: placeholder until the command lands (issue #6).

use super::CommandError;

#[derive(Debug, clap::Args)]
pub struct CharacterizeArgs {
    pub input: std::path::PathBuf,
}

pub fn execute(_args: &CharacterizeArgs) -> Result<(), CommandError> {
    Err(CommandError::Usage("testbed characterize is not built yet".into()))
}
