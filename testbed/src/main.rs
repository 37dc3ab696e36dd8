//! `testbed`: run, compare and check balance scenarios.

use std::path::PathBuf;
use std::process::ExitCode;

use clap::{Parser, Subcommand};
use testbed::commands::{CommandError, allan, bench, characterize, check, compare, fmu, run};
use testbed::packaging::FmuKind;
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
        /// Run every variant's controller from this FMU (testbed fmu build).
        #[arg(long, value_name = "FILE")]
        controller_fmu: Option<PathBuf>,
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
        /// Run every variant's controller from this FMU (testbed fmu build).
        #[arg(long, value_name = "FILE")]
        controller_fmu: Option<PathBuf>,
        /// Print {"rows": [...]} as JSON on stdout.
        #[arg(long)]
        json: bool,
    },
    /// Validate a scenario without running it.
    Check { scenario: PathBuf },
    /// The robot-balance seed's static-step and impact analysis (§4.1) of a
    /// run folder or a CSV with a time column.
    Characterize(characterize::CharacterizeArgs),
    /// Overlapping Allan deviation of one CSV column, and the noise terms it
    /// identifies (redundant-IMU seed §5.5).
    Allan(allan::AllanArgs),
    /// Build or check the BalanceController FMU.
    #[command(subcommand)]
    Fmu(FmuCommand),
    /// Speed figures, measured side by side with their peers.
    #[command(subcommand)]
    Bench(BenchCommand),
}

#[derive(Subcommand)]
enum BenchCommand {
    /// Cost of one FMU communication step (set inputs, doStep, get outputs)
    /// from a Rust master, against the PassThrough FMU and in process. Builds
    /// both FMUs (release) first.
    FmuStep {
        /// Steps per timed loop.
        #[arg(long, default_value_t = 1_000_000)]
        steps: u64,
        #[arg(long)]
        json: bool,
    },
    /// Real-time factors of bear_balance and impact_at_0deg on Rapier at
    /// 1 ms, beside the analytic pendulum in the same loop.
    Rtf {
        /// Folder holding bear_balance.toml and impact_at_0deg.toml.
        #[arg(long, default_value = "scenarios")]
        scenarios: PathBuf,
        /// Rounds per run; the fastest counts.
        #[arg(long, default_value_t = 3)]
        rounds: usize,
        #[arg(long)]
        json: bool,
    },
    /// Overlapping Allan deviation of 1,080,000 samples at octave taus,
    /// beside allantools (the peer, run with --python) on the same series,
    /// times and values compared.
    Allan {
        #[arg(long, default_value_t = 1_080_000)]
        samples: usize,
        /// Timed rounds of each; best and median reported.
        #[arg(long, default_value_t = 20)]
        rounds: usize,
        /// The Python with allantools (bin/setup makes .venv).
        #[arg(long, default_value = ".venv/bin/python")]
        python: PathBuf,
        #[arg(long)]
        json: bool,
    },
    /// Emulate a static IMU recording with the xsens-mti error model,
    /// beside the ideal IMU in the same loop.
    Imu {
        #[arg(long, default_value_t = 3.0)]
        hours: f64,
        #[arg(long, default_value_t = 100.0)]
        rate_hz: f64,
        #[arg(long)]
        json: bool,
    },
}

#[derive(Subcommand)]
enum FmuCommand {
    /// Build target/fmu/BalanceController.fmu (FMI 2.0 Co-Simulation) and
    /// print its path.
    Build {
        /// Build the library with optimisations.
        #[arg(long)]
        release: bool,
        /// Which FMU: the controller, or its benchmark peer.
        #[arg(long, value_enum, default_value = "balance-controller")]
        model: Model,
    },
    /// Load an FMU through FMI import, run a short closed loop and its state
    /// round trips, and report pass/fail.
    Check {
        fmu: PathBuf,
        #[arg(long)]
        json: bool,
    },
}

#[derive(Clone, Copy, clap::ValueEnum)]
enum Model {
    BalanceController,
    PassThrough,
}

fn execute(cli: Cli) -> Result<(), CommandError> {
    match cli.command {
        Command::Run { scenario: path, out, seed, variant, overwrite, controller_fmu, json } => {
            let s = scenario::load(&path)?;
            if s.emulation.is_some() {
                let opts = run::RunOptions { out, seed, variant, overwrite, json, controller_fmu };
                let summary = run::run_emulation_scenario(&s, &opts)?;
                if json {
                    println!("{}", serde_json::to_string_pretty(&summary).expect("json"));
                } else {
                    print!("{}", summary.table());
                }
                return Ok(());
            }
            if s.rig.is_some() {
                let opts = run::RunOptions { out, seed, variant, overwrite, json, controller_fmu };
                let summary = run::run_rig_scenario(&s, &opts)?;
                if json {
                    println!("{}", serde_json::to_string_pretty(&summary).expect("json"));
                } else {
                    print!("{}", summary.table());
                }
                return Ok(());
            }
            let opts = run::RunOptions { out, seed, variant, overwrite, json, controller_fmu };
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
        Command::Compare { scenario: path, trials, seed, controller_fmu, json } => {
            let s = scenario::load(&path)?;
            let r = compare::compare(&s, &compare::CompareOptions { trials, seed, json, controller_fmu })?;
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
        Command::Characterize(args) => characterize::execute(&args)?,
        Command::Allan(args) => allan::execute(&args)?,
        Command::Fmu(FmuCommand::Build { release, model }) => {
            let kind = match model {
                Model::BalanceController => FmuKind::BalanceController,
                Model::PassThrough => FmuKind::PassThrough,
            };
            println!("{}", fmu::build(kind, release)?.display());
        }
        Command::Bench(BenchCommand::FmuStep { steps, json }) => {
            let controller = fmu::build(FmuKind::BalanceController, true)?;
            let peer = fmu::build(FmuKind::PassThrough, true)?;
            let b = bench::fmu_step(&controller, &peer, steps.max(1))?;
            if json {
                println!("{}", serde_json::to_string_pretty(&b).expect("json"));
            } else {
                print!("{}", b.table());
            }
        }
        Command::Bench(BenchCommand::Rtf { scenarios, rounds, json }) => {
            let b = bench::rtf(&scenarios, rounds.max(1))?;
            if json {
                println!("{}", serde_json::to_string_pretty(&b).expect("json"));
            } else {
                print!("{}", b.table());
            }
        }
        Command::Bench(BenchCommand::Allan { samples, rounds, python, json }) => {
            if samples < analysis::allan::MIN_SAMPLES {
                return Err(CommandError::Usage(format!(
                    "--samples {samples}: at least {} are needed",
                    analysis::allan::MIN_SAMPLES
                )));
            }
            let b = bench::allan(samples, rounds.max(1), &python)?;
            if json {
                println!("{}", serde_json::to_string_pretty(&b).expect("json"));
            } else {
                print!("{}", b.table());
            }
        }
        Command::Bench(BenchCommand::Imu { hours, rate_hz, json }) => {
            if !(hours.is_finite() && hours > 0.0 && rate_hz.is_finite() && rate_hz > 0.0) {
                return Err(CommandError::Usage(format!(
                    "--hours {hours} and --rate-hz {rate_hz} must be finite and > 0"
                )));
            }
            let b = bench::imu(hours, rate_hz)?;
            if json {
                println!("{}", serde_json::to_string_pretty(&b).expect("json"));
            } else {
                print!("{}", b.table());
            }
        }
        Command::Fmu(FmuCommand::Check { fmu: path, json }) => {
            if !path.is_file() {
                return Err(CommandError::Usage(format!(
                    "{}: no such FMU file; build one with `testbed fmu build`",
                    path.display()
                )));
            }
            let report = fmu::check(&path)?;
            if json {
                println!("{}", serde_json::to_string_pretty(&report).expect("json"));
            } else {
                print!("{}", report.table());
            }
            if !report.passed {
                return Err(CommandError::Run(format!("{}: FMU check failed", path.display())));
            }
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
