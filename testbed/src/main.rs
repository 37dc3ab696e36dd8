//! `testbed`: run, compare and check scenarios, characterize recordings,
//! build and check the FMU, and measure speed. Each subcommand parses its
//! arguments and calls one library function; the experiment is matched once,
//! inside it.

use std::path::PathBuf;
use std::process::ExitCode;

use std::io::Write;

use clap::{Parser, Subcommand};
use testbed::commands::{
    CommandError, allan, bench, characterize, check, compare, fdi, fmu, geometry, push_limit, run,
};
use testbed::output::{emit, print_text};
use testbed::packaging::FmuKind;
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
        /// Run only this variant (repeat for several).
        #[arg(long = "variant", value_name = "NAME")]
        variants: Vec<String>,
        /// Replace an existing run folder instead of refusing.
        #[arg(long)]
        overwrite: bool,
        /// Run every variant's controller from this FMU (testbed fmu build).
        #[arg(long, value_name = "FILE")]
        controller_fmu: Option<PathBuf>,
        /// Variants run at once (default: every core); the files are the
        /// same whatever the number.
        #[arg(long, value_name = "N", value_parser = clap::value_parser!(u32).range(1..=1024))]
        jobs: Option<u32>,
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
        /// Also time this controller FMU (any that meets the controller
        /// interface for direct states), through the same master path.
        #[arg(long, value_name = "FILE")]
        foreign: Option<PathBuf>,
        #[arg(long)]
        json: bool,
    },
    /// Real-time factors of bear_balance, bear_impact and impact_at_0deg on
    /// Rapier at 1 ms, beside the analytic pendulum in the same loop, the
    /// Rapier floor (each BEAR plant alone) and the BEAR chain in MuJoCo
    /// (run with --python).
    Rtf {
        /// Folder holding bear_balance.toml, bear_impact.toml and
        /// impact_at_0deg.toml.
        #[arg(long, default_value = "scenarios")]
        scenarios: PathBuf,
        /// Interleaved rounds of every loop; each loop's fastest counts.
        #[arg(long, default_value_t = 3)]
        rounds: usize,
        /// The Python with mujoco (bin/setup makes .venv).
        #[arg(long, default_value = ".venv/bin/python")]
        python: PathBuf,
        /// Fail if the MuJoCo peer cannot be started (by default it is left
        /// out, and the report says why).
        #[arg(long)]
        peer: bool,
        #[arg(long)]
        json: bool,
    },
    /// Overlapping Allan deviation of 1,080,000 samples at octave taus,
    /// beside allantools (the peer, run with --python) on the same series,
    /// times and values compared; then `testbed allan` end to end on a CSV
    /// against pandas.read_csv + allantools.oadev in a warm Python session.
    Allan {
        #[arg(long, default_value_t = 1_080_000)]
        samples: usize,
        /// Timed rounds of each; best and median reported.
        #[arg(long, default_value_t = 20)]
        rounds: usize,
        /// Rows of the CSV on which `testbed allan` is timed end to end
        /// against pandas.read_csv + allantools.oadev in a warm Python
        /// session (interleaved rounds); 0 leaves that part out.
        #[arg(long, default_value_t = 1_080_000)]
        csv_rows: usize,
        /// The Python with allantools and pandas (bin/setup makes .venv).
        #[arg(long, default_value = ".venv/bin/python")]
        python: PathBuf,
        #[arg(long)]
        json: bool,
    },
    /// How often `testbed allan`'s intervals hold the values an emulation
    /// was given: --runs recordings of an imu_emulation scenario with seeds
    /// --seed, --seed + 1, …, each through `testbed run` and `testbed
    /// allan`, the coverage tabulated per axis and term at each width.
    AllanCoverage {
        #[arg(long, default_value = "scenarios/allan_static_3h.toml")]
        scenario: PathBuf,
        #[arg(long, default_value_t = 100)]
        runs: usize,
        /// The first seed.
        #[arg(long, default_value_t = 1)]
        seed: u64,
        /// Recordings emulated and analysed at once.
        #[arg(long, default_value_t = 2)]
        jobs: usize,
        /// Interval widths, sigma (2 ≈ 95 %, the nominal one; 3 ≈ 99.7 %).
        #[arg(long = "sigmas", value_delimiter = ',', default_values_t = [2.0, 3.0])]
        sigmas: Vec<f64>,
        /// Fit as `testbed allan --independent-taus` (the earlier fit).
        #[arg(long)]
        independent_taus: bool,
        #[arg(long)]
        json: bool,
    },
    /// Per-tick solve time of the MPC-ZMP law at each horizon, on the ticks
    /// of a pushed BEAR's closed loop, replayed by ours, by the same QP
    /// rebuilt every tick, and by Python's clarabel (the peer, run with
    /// --python) fed the identical matrices; beside the PD law's tick.
    Mpc {
        #[arg(long, default_value = "scenarios/push_recovery.toml")]
        scenario: PathBuf,
        /// The scenario's MPC variant.
        #[arg(long, default_value = "mpc_kf")]
        variant: String,
        /// The push, N·s, replacing the scenario's (the PD law falls at
        /// 149, the MPC at 197).
        #[arg(long, default_value_t = 180.0)]
        impulse_n_s: f64,
        /// Horizons N to measure (repeat).
        #[arg(long = "horizon", default_values_t = [20, 50])]
        horizons: Vec<u32>,
        /// Replays of the ticks by each solver.
        #[arg(long, default_value_t = 5)]
        rounds: usize,
        /// The Python with clarabel (bin/setup makes .venv).
        #[arg(long, default_value = ".venv/bin/python")]
        python: PathBuf,
        #[arg(long)]
        json: bool,
    },
    /// Parity tests per second (the redundant-IMU FDI on a layout), ours
    /// beside the same test with nalgebra allocation per call and beside
    /// NumPy (bench/peers/fdi_numpy.py, run with --python when it has
    /// NumPy), on the same measurement vectors.
    Fdi {
        #[arg(long, default_value = "dodecahedron")]
        layout: String,
        /// Parity tests per timed loop.
        #[arg(long, default_value_t = 1_000_000)]
        tests: u64,
        /// Interleaved rounds of each; best and median reported.
        #[arg(long, default_value_t = 5)]
        rounds: usize,
        /// The Python with NumPy (bin/setup makes .venv).
        #[arg(long, default_value = ".venv/bin/python")]
        python: PathBuf,
        /// Fail if the NumPy peer cannot run (by default it is left out,
        /// and the report says why).
        #[arg(long)]
        peer: bool,
        #[arg(long)]
        json: bool,
    },
    /// An hour of GPS/INS at 100 Hz per mechanization and IMU count (one
    /// trial each, IMU emulation included), beside the single-IMU filter.
    Nav {
        #[arg(long, default_value = "scenarios/nav_bench_1h.toml")]
        scenario: PathBuf,
        /// Interleaved rounds; each variant's fastest counts.
        #[arg(long, default_value_t = 3)]
        rounds: usize,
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
        Command::Run { scenario: path, out, seed, variants, overwrite, controller_fmu, jobs, json } => {
            let s = scenario::load(&path)?;
            let jobs = jobs.map(|n| n as usize);
            let opts = run::RunOptions { out, seed, variants, overwrite, json, controller_fmu, jobs };
            emit(&run::execute(&s, &opts)?, json)
        }
        Command::Compare { scenario: path, trials, variants, seed, controller_fmu, jobs, out, overwrite, json } => {
            let s = scenario::load(&path)?;
            let jobs = jobs.map(|n| n as usize);
            let opts = compare::CompareOptions { trials, variants, seed, json, controller_fmu, jobs };
            emit(&compare::execute(&s, &opts, &out, overwrite)?, json)
        }
        Command::Check { scenario: path } => print_text(&check::describe(&check::check(&path)?)),
        Command::PushLimit { scenario: path, variants, trials, seed, controller_fmu, jobs, json } => {
            let s = scenario::load(&path)?;
            let jobs = jobs.map(|n| n as usize);
            let args = push_limit::PushLimitArgs { variants, trials, seed, json, controller_fmu, jobs };
            emit(&push_limit::execute(&s, &args)?, json)
        }
        Command::Characterize(args) => characterize::execute(&args),
        Command::Allan(args) => allan::execute(&args),
        Command::Geometry { layout, json } => emit(&geometry::geometry(&geometry::parse_layout(&layout)?)?, json),
        Command::FdiMonteCarlo { layout, sigma, pfa, bias_sigmas, trials, seed, json } => {
            let layout = geometry::parse_layout(&layout)?;
            emit(&fdi::fdi_monte_carlo(&fdi::FdiArgs { layout, sigma, pfa, bias_sigmas, trials, seed })?, json)
        }
        Command::Fmu(FmuCommand::Build { release, model }) => {
            let kind = match model {
                Model::BalanceController => FmuKind::BalanceController,
                Model::PassThrough => FmuKind::PassThrough,
                Model::BearPlant => FmuKind::BearPlant,
                Model::PendulumRig => FmuKind::PendulumRig,
            };
            print_text(&format!("{}\n", fmu::build(kind, release)?.display()))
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
        Command::Bench(BenchCommand::FmuStep { steps, foreign, json }) => {
            let controller = fmu::build(FmuKind::BalanceController, true)?;
            let peer = fmu::build(FmuKind::PassThrough, true)?;
            emit(&bench::fmu_step(&controller, &peer, foreign.as_deref(), steps.max(1))?, json)
        }
        Command::Bench(BenchCommand::Rtf { scenarios, rounds, python, peer, json }) => {
            let args = bench::RtfBenchArgs { scenarios, rounds: rounds.max(1), python, require_peer: peer };
            emit(&bench::rtf(&args)?, json)
        }
        Command::Bench(BenchCommand::Allan { samples, rounds, csv_rows, python, json }) => {
            if samples < analysis::allan::MIN_SAMPLES {
                return Err(CommandError::Usage(format!(
                    "--samples {samples}: at least {} are needed",
                    analysis::allan::MIN_SAMPLES
                )));
            }
            if csv_rows > 0 && csv_rows < analysis::allan::MIN_SAMPLES {
                return Err(CommandError::Usage(format!(
                    "--csv-rows {csv_rows}: 0, or at least {}",
                    analysis::allan::MIN_SAMPLES
                )));
            }
            emit(&bench::allan(samples, rounds.max(1), csv_rows, &python)?, json)
        }
        Command::Bench(BenchCommand::AllanCoverage { scenario, runs, seed, jobs, sigmas, independent_taus, json }) => {
            if runs == 0 || sigmas.is_empty() || sigmas.iter().any(|k| !(k.is_finite() && *k > 0.0)) {
                return Err(CommandError::Usage(format!(
                    "--runs {runs} and --sigmas {sigmas:?}: at least one run, and widths finite and > 0"
                )));
            }
            emit(&bench::allan_coverage(&scenario, runs, seed, jobs, &sigmas, independent_taus)?, json)
        }
        Command::Bench(BenchCommand::Mpc { scenario, variant, impulse_n_s, horizons, rounds, python, json }) => {
            let args = bench::MpcBenchArgs { scenario, variant, impulse_n_s, horizons, rounds, python };
            emit(&bench::mpc(&args)?, json)
        }
        Command::Bench(BenchCommand::Fdi { layout, tests, rounds, python, peer, json }) => {
            if tests == 0 || tests > 50_000_000 {
                return Err(CommandError::Usage(format!("--tests {tests}: allowed 1 ..= 50000000")));
            }
            let args = bench::FdiBenchArgs { tests, rounds: rounds.max(1), python, require_peer: peer };
            emit(&bench::fdi(&geometry::parse_layout(&layout)?, &args)?, json)
        }
        Command::Bench(BenchCommand::Nav { scenario, rounds, json }) => emit(&bench::nav(&scenario, rounds)?, json),
        Command::Bench(BenchCommand::Imu { hours, rate_hz, json }) => {
            if !(hours.is_finite() && hours > 0.0 && rate_hz.is_finite() && rate_hz > 0.0) {
                return Err(CommandError::Usage(format!(
                    "--hours {hours} and --rate-hz {rate_hz} must be finite and > 0"
                )));
            }
            emit(&bench::imu(hours, rate_hz)?, json)
        }
    }
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    match execute(cli) {
        Ok(()) => ExitCode::SUCCESS,
        // The reader went away (`| head`): nothing more to say, as ripgrep.
        Err(e) if e.is_broken_pipe() => ExitCode::SUCCESS,
        Err(e) => {
            // Stderr closed too: nobody to tell, but the exit code still says.
            let _ = writeln!(std::io::stderr(), "error: {}", e.chain());
            ExitCode::from(e.exit_code())
        }
    }
}
