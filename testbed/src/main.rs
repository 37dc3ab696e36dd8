//! `testbed`: run, compare and check balance scenarios.

use std::path::PathBuf;
use std::process::ExitCode;

use clap::{Parser, Subcommand};
use testbed::commands::{CommandError, check, compare, run};
use testbed::report;
use testbed::scenario;

#[derive(Parser)]
#[command(
    name = "testbed",
    version,
    about = "Will this IMU-based estimator keep the robot balanced? Run the scenario and see."
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Run one trial of each variant (or of --variant), recording each into
    /// <out>/<scenario name>/[<variant>/]: timeseries.csv, summary.json and
    /// cm_position.svg.
    Run {
        scenario: PathBuf,
        /// Parent folder of the run folder.
        #[arg(long, default_value = "runs")]
        out: PathBuf,
        /// Seed of the random streams, replacing the scenario's.
        #[arg(long)]
        seed: Option<u64>,
        /// Run only this variant.
        #[arg(long)]
        variant: Option<String>,
        /// Replace an existing run folder instead of refusing.
        #[arg(long)]
        overwrite: bool,
        /// Print the summary as JSON on stdout.
        #[arg(long)]
        json: bool,
    },
    /// Run every variant over seeded trials and tabulate the RMS balance
    /// error beside the seed's figure.
    Compare {
        scenario: PathBuf,
        /// Trials per variant, replacing the scenario's.
        #[arg(long)]
        trials: Option<u32>,
        /// Seed of the random streams, replacing the scenario's.
        #[arg(long)]
        seed: Option<u64>,
        /// Print {"rows": [...]} as JSON on stdout.
        #[arg(long)]
        json: bool,
    },
    /// Validate a scenario without running it.
    Check { scenario: PathBuf },
}

fn execute(cli: Cli) -> Result<(), CommandError> {
    match cli.command {
        Command::Run {
            scenario: path,
            out,
            seed,
            variant,
            overwrite,
            json,
        } => {
            let s = scenario::load(&path)?;
            let opts = run::RunOptions {
                out,
                seed,
                variant,
                overwrite,
                json,
            };
            let summaries = run::run(&s, &opts)?;
            if json {
                let value = if s.has_variants {
                    serde_json::json!({ "scenario": s.name, "runs": summaries })
                } else {
                    serde_json::to_value(&summaries[0]).expect("summary serialises")
                };
                println!("{}", serde_json::to_string_pretty(&value).expect("json"));
            } else {
                print!("{}", report::run_table(&summaries));
            }
        }
        Command::Compare {
            scenario: path,
            trials,
            seed,
            json,
        } => {
            let s = scenario::load(&path)?;
            let r = compare::compare(&s, &compare::CompareOptions { trials, seed, json })?;
            if json {
                println!("{}", serde_json::to_string_pretty(&r).expect("json"));
            } else {
                print!("{}", r.table());
            }
        }
        Command::Check { scenario: path } => {
            let s = check::check(&path)?;
            print!("{}", check::describe(&s));
        }
    }
    Ok(())
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    match execute(cli) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::from(e.exit_code() as u8)
        }
    }
}
