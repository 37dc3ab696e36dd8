//! `testbed`: run, compare and check scenarios, characterize recordings,
//! and build and check the FMU; the speed figures are the `bench` crate's
//! (`bin/bench`). Each subcommand parses its arguments and calls one library
//! function; the experiment is matched once, inside it.

use std::path::PathBuf;
use std::process::ExitCode;

use clap::{Parser, Subcommand};
use cosim::unit::hosting::FmuHost;
use testbed::commands::{
    CommandError, allan, characterize, check, compare, fdi, fmu, geometry, params, push_limit, run, view,
};
use testbed::output::{emit, finish, print_text};
use testbed::packaging::{FmiVersion, FmuKind};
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
    /// Run the scenario, recording it into <out>/<scenario name>/: one trial
    /// of each balance variant (or of --variant) into [<variant>/], a rig
    /// schedule, or an IMU emulation.
    Run {
        scenario: PathBuf,
        /// Parent folder of the run folder.
        #[arg(long, default_value = "runs")]
        out: PathBuf,
        /// Seed of the random streams, replacing the scenario's.
        #[arg(long)]
        seed: Option<u64>,
        /// Draw the random streams of this trial (`compare`'s trial N).
        #[arg(long, default_value_t = 0)]
        trial: u64,
        /// Run only this variant (repeat for several).
        #[arg(long = "variant", value_name = "NAME")]
        variants: Vec<String>,
        /// Replace an existing run folder instead of refusing.
        #[arg(long)]
        overwrite: bool,
        /// Run every variant's controller from this FMU (testbed fmu build).
        #[arg(long, value_name = "FILE")]
        controller_fmu: Option<PathBuf>,
        /// Where controller FMUs run: `process` (a host process per trial;
        /// a crash or hang of the FMU fails that trial only), `in_process`,
        /// or `auto` (a host process unless the testbed built the FMU).
        /// Replaces the scenario's `fmu_host`.
        #[arg(long, value_name = "HOST", value_parser = parse_fmu_host)]
        fmu_host: Option<FmuHost>,
        /// Variants run at once (default: every core); the files are the
        /// same whatever the number.
        #[arg(long, value_name = "N", value_parser = clap::value_parser!(u32).range(1..=1024))]
        jobs: Option<u32>,
        /// Write every Nth sample to the recording (the first included),
        /// replacing the scenario's `[output] record_every`; the summary's
        /// figures are computed on every sample whatever N is.
        #[arg(long, value_name = "N", value_parser = clap::value_parser!(u32).range(1..=1_000_000))]
        record_every: Option<u32>,
        /// Also record `mcap`: `run.mcap` beside each `timeseries.csv`, the
        /// same samples as typed Protobuf messages, the bodies' frames (true
        /// and estimated) and the run's events, for Foxglove and Rerun
        /// (`testbed view` says how to open it). Adds to the scenario's
        /// `[output] record`; `csv` adds the CSV back to an MCAP-only one.
        #[arg(long, value_name = "KIND", value_parser = ["csv", "mcap"])]
        record: Vec<String>,
        /// Write no `timeseries.csv`: the samples go to `run.mcap` only (with
        /// `--record mcap` or `[output] record = ["mcap"]`).
        #[arg(long)]
        no_csv: bool,
        /// Print the summary as JSON on stdout.
        #[arg(long)]
        json: bool,
    },
    /// Run every variant over seeded trials: a balance scenario's RMS
    /// balance error beside the paper's figure, or a navigation scenario's
    /// errors, NEES and improvement over one IMU beside the seed's.
    Compare {
        scenario: PathBuf,
        /// Trials per variant, replacing the scenario's.
        #[arg(long)]
        trials: Option<u32>,
        /// Compare only this variant (repeat for several; rows in this order).
        #[arg(long = "variant", value_name = "NAME")]
        variants: Vec<String>,
        /// Seed of the random streams, replacing the scenario's.
        #[arg(long)]
        seed: Option<u64>,
        /// Run every variant's controller from this FMU (testbed fmu build).
        #[arg(long, value_name = "FILE")]
        controller_fmu: Option<PathBuf>,
        /// Where controller FMUs run: `process` (a host process per trial;
        /// a crash or hang of the FMU fails that trial only), `in_process`,
        /// or `auto` (a host process unless the testbed built the FMU).
        /// Replaces the scenario's `fmu_host`.
        #[arg(long, value_name = "HOST", value_parser = parse_fmu_host)]
        fmu_host: Option<FmuHost>,
        /// Trials run at once (default: every core); the results are the
        /// same whatever the number.
        #[arg(long, value_name = "N", value_parser = clap::value_parser!(u32).range(1..=1024))]
        jobs: Option<u32>,
        /// A navigation comparison's compare.json and improvement.svg land
        /// in DIR/<scenario name>/compare/ (a balance comparison writes
        /// nothing).
        #[arg(long, default_value = "runs", value_name = "DIR")]
        out: PathBuf,
        /// Replace an earlier comparison there instead of refusing.
        #[arg(long)]
        overwrite: bool,
        /// Print {"rows": [...]} as JSON on stdout.
        #[arg(long)]
        json: bool,
    },
    /// Validate a scenario without running it.
    Check { scenario: PathBuf },
    /// Every parameter a scenario can set: key, type, unit, default, range
    /// and meaning, read off the tables that declare them (the plant's and
    /// sensors', the controller's).
    Params {
        /// Only these tables (`plant`, `sensor`, `odometry`, `rig`,
        /// `encoder`, `imu`, `controller`, `estimator`, `controller.mpc`,
        /// `controller.fdi`).
        tables: Vec<String>,
        /// Print {"rows": [...]} as JSON on stdout.
        #[arg(long)]
        json: bool,
    },
    /// The largest impulse each variant survives (bisection on the
    /// scenario's one [[disturbances]] impulse, to 1 N·s, every trial of a
    /// probe standing), beside the bound a limited base can reach.
    PushLimit {
        scenario: PathBuf,
        /// Bisect only this variant (repeat for several).
        #[arg(long = "variant", value_name = "NAME")]
        variants: Vec<String>,
        /// Trials per probe, replacing the scenario's.
        #[arg(long)]
        trials: Option<u32>,
        #[arg(long)]
        seed: Option<u64>,
        #[arg(long, value_name = "FILE")]
        controller_fmu: Option<PathBuf>,
        /// Where controller FMUs run: `process` (a host process per trial;
        /// a crash or hang of the FMU fails that trial only), `in_process`,
        /// or `auto` (a host process unless the testbed built the FMU).
        /// Replaces the scenario's `fmu_host`.
        #[arg(long, value_name = "HOST", value_parser = parse_fmu_host)]
        fmu_host: Option<FmuHost>,
        /// Variants bisected at once (default: every core); the results are
        /// the same whatever the number.
        #[arg(long, value_name = "N", value_parser = clap::value_parser!(u32).range(1..=1024))]
        jobs: Option<u32>,
        #[arg(long)]
        json: bool,
    },
    /// The robot-balance paper's static-step and impact analysis (§4.1) of a
    /// run folder or a CSV with a time column.
    Characterize(characterize::CharacterizeArgs),
    /// Overlapping Allan deviation of one CSV column, and the noise terms it
    /// identifies (redundant-IMU paper §5.5).
    Allan(allan::AllanArgs),
    /// A redundant sensor layout's design matrix H, information volume J
    /// against the optimum, partial redundancies, and the same after each
    /// single sensor failure (redundant-IMU paper §2.2, §3).
    Geometry {
        /// orthogonal[:TRIADS], tetrahedron, cone:N:HALF_ANGLE_DEG[:axis]
        /// (HALF_ANGLE_DEG may be `optimal`), or dodecahedron.
        #[arg(long)]
        layout: String,
        #[arg(long)]
        json: bool,
    },
    /// Monte Carlo of the parity-space fault detector on a layout: false
    /// alarms, detections and correct isolations per bias size, with 95 %
    /// intervals, beside Eq. 31 and the references (redundant-IMU paper
    /// §2.4, §4.5).
    FdiMonteCarlo {
        /// As for `testbed geometry`.
        #[arg(long, default_value = "dodecahedron")]
        layout: String,
        /// Noise of every axis (the biases are in units of it).
        #[arg(long, default_value_t = 1.0)]
        sigma: f64,
        /// The detector's false-alarm probability.
        #[arg(long, default_value_t = 1e-3)]
        pfa: f64,
        /// Bias sizes in sigma, on one random axis with a random sign; 0 is
        /// the fault-free case.
        #[arg(long = "bias-sigmas", value_delimiter = ',', default_values_t = [0.0, 3.0, 5.0, 6.0, 8.0, 10.0])]
        bias_sigmas: Vec<f64>,
        /// Trials per bias size.
        #[arg(long, default_value_t = 100_000)]
        trials: u64,
        #[arg(long, default_value_t = 1)]
        seed: u64,
        #[arg(long)]
        json: bool,
    },
    /// Build or check the BalanceController FMU.
    #[command(subcommand)]
    Fmu(FmuCommand),
    /// Where a run's MCAP recordings are and how to open them in Foxglove
    /// and Rerun; opens them in `rerun` when it is on the PATH and you are
    /// at a terminal.
    View(view::ViewArgs),
}

#[derive(Subcommand)]
enum FmuCommand {
    /// Build target/fmu/BalanceController.fmu (FMI 2.0 Co-Simulation; with
    /// --fmi 3, target/fmu/fmi3/BalanceController.fmu, FMI 3.0) and print
    /// its path.
    Build {
        /// Build the library with optimisations.
        #[arg(long)]
        release: bool,
        /// The FMI standard to pack for: 2 (2.0) or 3 (3.0).
        #[arg(long, value_name = "VERSION", default_value = "2", value_parser = parse_fmi_version)]
        fmi: FmiVersion,
        /// Which FMU: the controller, its benchmark peer, the Rapier BEAR, or
        /// the Rapier pendulum rig.
        #[arg(long, value_enum, default_value = "balance-controller")]
        model: Model,
    },
    /// Print the parameter values with which BearPlant.fmu and
    /// BalanceController.fmu run one trial of a balance scenario's variant
    /// (or PendulumRig.fmu a pendulum_rig scenario), as the testbed resolves
    /// it (for another master, e.g. python/balance_fmu).
    StartValues {
        scenario: PathBuf,
        /// The variant (needed when the scenario declares several).
        #[arg(long)]
        variant: Option<String>,
        /// Override the scenario's seed.
        #[arg(long)]
        seed: Option<u64>,
        /// The trial's index (testbed run records trial 0).
        #[arg(long, default_value_t = 0)]
        trial: u64,
        #[arg(long)]
        json: bool,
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
    BearPlant,
    PendulumRig,
}

fn execute(cli: Cli) -> Result<(), CommandError> {
    match cli.command {
        Command::Run {
            scenario: path,
            out,
            seed,
            trial,
            variants,
            overwrite,
            controller_fmu,
            fmu_host,
            jobs,
            record_every,
            record,
            no_csv,
            json,
        } => {
            let s = scenario::load(&path)?;
            let jobs = jobs.map(|n| n as usize);
            let record = record
                .iter()
                .map(|k| if k == "csv" { run::RecordFormat::Csv } else { run::RecordFormat::Mcap })
                .collect();
            let opts = run::RunOptions {
                record_every,
                record,
                no_csv,
                out,
                seed,
                trial,
                variants,
                overwrite,
                json,
                controller_fmu,
                fmu_host,
                jobs,
                ticks: Default::default(),
            };
            emit(&run::execute(&s, &opts)?, json)
        }
        Command::Compare {
            scenario: path,
            trials,
            variants,
            seed,
            controller_fmu,
            fmu_host,
            jobs,
            out,
            overwrite,
            json,
        } => {
            let s = scenario::load(&path)?;
            let jobs = jobs.map(|n| n as usize);
            let opts = compare::CompareOptions {
                trials,
                variants,
                seed,
                json,
                controller_fmu,
                fmu_host,
                jobs,
                ticks: Default::default(),
            };
            emit(&compare::execute(&s, &opts, &out, overwrite)?, json)
        }
        Command::Check { scenario: path } => print_text(&check::describe(&check::check(&path)?)),
        Command::Params { tables, json } => emit(&params::params(&tables)?, json),
        Command::PushLimit { scenario: path, variants, trials, seed, controller_fmu, fmu_host, jobs, json } => {
            let s = scenario::load(&path)?;
            let jobs = jobs.map(|n| n as usize);
            let args = push_limit::PushLimitArgs {
                variants,
                trials,
                seed,
                json,
                controller_fmu,
                fmu_host,
                jobs,
                ticks: Default::default(),
            };
            emit(&push_limit::execute(&s, &args)?, json)
        }
        Command::Characterize(args) => characterize::execute(&args),
        Command::Allan(args) => allan::execute(&args),
        Command::View(args) => view::execute(&args),
        Command::Geometry { layout, json } => emit(&geometry::geometry(&geometry::parse_layout(&layout)?)?, json),
        Command::FdiMonteCarlo { layout, sigma, pfa, bias_sigmas, trials, seed, json } => {
            let layout = geometry::parse_layout(&layout)?;
            emit(&fdi::fdi_monte_carlo(&fdi::FdiArgs { layout, sigma, pfa, bias_sigmas, trials, seed })?, json)
        }
        Command::Fmu(FmuCommand::Build { release, fmi, model }) => {
            let kind = match model {
                Model::BalanceController => FmuKind::BalanceController,
                Model::PassThrough => FmuKind::PassThrough,
                Model::BearPlant => FmuKind::BearPlant,
                Model::PendulumRig => FmuKind::PendulumRig,
            };
            print_text(&format!("{}\n", fmu::build(kind, fmi, release)?.display()))
        }
        Command::Fmu(FmuCommand::StartValues { scenario: path, variant, seed, trial, json }) => {
            let s = scenario::load(&path)?;
            emit(&fmu::start_values(&s, variant.as_deref(), seed, trial)?, json)
        }
        Command::Fmu(FmuCommand::Check { fmu: path, json }) => {
            if !path.is_file() {
                return Err(CommandError::Usage(format!(
                    "{}: no such FMU file; build one with `testbed fmu build`",
                    path.display()
                )));
            }
            let report = fmu::check(&path)?;
            emit(&report, json)?;
            if !report.passed {
                return Err(CommandError::run(format!("{}: FMU check failed", path.display())));
            }
            Ok(())
        }
    }
}

fn main() -> ExitCode {
    finish(execute(Cli::parse()))
}

/// `--fmi`: the major version of the standard.
fn parse_fmi_version(s: &str) -> Result<FmiVersion, String> {
    match s {
        "2" | "2.0" => Ok(FmiVersion::V2),
        "3" | "3.0" => Ok(FmiVersion::V3),
        _ => Err("allowed: 2 (FMI 2.0), 3 (FMI 3.0)".to_string()),
    }
}

/// `--fmu-host`: one of the scenario key's names.
fn parse_fmu_host(s: &str) -> Result<FmuHost, String> {
    use paramtable::ParamEnum;
    FmuHost::from_name(s).ok_or_else(|| format!("allowed: {}", FmuHost::DEF.item_names()))
}
