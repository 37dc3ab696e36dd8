//! `testbed run`: one recorded run of the scenario's experiment: a trial of
//! each balance variant (or of the one named), a rig schedule, an IMU
//! emulation, or a trial of each navigation variant.

use std::path::{Path, PathBuf};

use cosim::Experiment;
use cosim::Trial;
use cosim::experiments::balance::{BalanceExperiment, BalanceTrial, run_trial_recorded};
use cosim::experiments::emulation::{self, EmulationExperiment};
use cosim::experiments::rig::{self, RigExperiment};
use serde::Serialize;

use super::{CommandError, Controllers};
use crate::output::Report;
use crate::progress;
use crate::report::plot::{self, PlotSeries};
use crate::report::{EmulationSummary, GivenAxis, Recorded, RigSummary, RunSummary, run_table};
use crate::scenario::Scenario;

pub use super::{RecordFormat, RunOptions};

/// What `testbed run` produced.
#[derive(Debug, Clone, Serialize)]
#[serde(untagged)]
pub enum RunReport {
    Balance(BalanceRuns),
    Rig(RigSummary),
    Emulation(EmulationSummary),
    Navigation(crate::report::navigation::NavRuns),
}

/// The runs of a balance scenario: `{"scenario", "runs": [...]}` when it
/// declares variants, the one summary itself when it does not.
#[derive(Debug, Clone)]
pub struct BalanceRuns {
    pub scenario: String,
    pub declared_variants: bool,
    pub runs: Vec<RunSummary>,
}

impl Serialize for BalanceRuns {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        #[derive(Serialize)]
        struct Many<'a> {
            scenario: &'a str,
            runs: &'a [RunSummary],
        }
        match (self.declared_variants, self.runs.as_slice()) {
            (false, [one]) => one.serialize(s),
            _ => Many { scenario: &self.scenario, runs: &self.runs }.serialize(s),
        }
    }
}

impl Report for RunReport {
    fn table(&self) -> String {
        match self {
            RunReport::Balance(b) => run_table(&b.runs),
            RunReport::Rig(r) => r.table(),
            RunReport::Emulation(e) => e.table(),
            RunReport::Navigation(n) => n.table(),
        }
    }
}

/// Runs the scenario's experiment.
pub fn execute(s: &Scenario, opts: &RunOptions) -> Result<RunReport, CommandError> {
    let formats = opts.formats(s);
    if !(formats.csv || formats.mcap) {
        return Err(CommandError::Usage(format!(
            "--no-csv leaves {} nothing to record; add --record mcap",
            s.path.display()
        )));
    }
    match &s.experiment {
        Experiment::Balance(b) => Ok(RunReport::Balance(BalanceRuns {
            scenario: s.name.clone(),
            declared_variants: matches!(b.variants, cosim::experiments::balance::Variants::Declared(_)),
            runs: balance(s, b, opts)?,
        })),
        Experiment::PendulumRig(r) => pendulum_rig(s, r, opts).map(RunReport::Rig),
        Experiment::ImuEmulation(e) => imu_emulation(s, e, opts).map(RunReport::Emulation),
        Experiment::Navigation(n) => super::navigation::run(s, n, opts).map(RunReport::Navigation),
    }
}

/// A typed entry called on the wrong kind of scenario.
fn not_a(s: &Scenario, wanted: &str) -> CommandError {
    CommandError::Usage(format!("{}: a {} scenario, not a {wanted} one", s.path.display(), s.experiment.kind_name()))
}

/// [`execute`] on a balance scenario.
pub fn run(s: &Scenario, opts: &RunOptions) -> Result<Vec<RunSummary>, CommandError> {
    let Experiment::Balance(b) = &s.experiment else { return Err(not_a(s, "balance")) };
    balance(s, b, opts)
}

/// [`execute`] on a pendulum-rig scenario.
pub fn run_rig_scenario(s: &Scenario, opts: &RunOptions) -> Result<RigSummary, CommandError> {
    let Experiment::PendulumRig(r) = &s.experiment else { return Err(not_a(s, "pendulum_rig")) };
    pendulum_rig(s, r, opts)
}

/// [`execute`] on an IMU-emulation scenario.
pub fn run_emulation_scenario(s: &Scenario, opts: &RunOptions) -> Result<EmulationSummary, CommandError> {
    let Experiment::ImuEmulation(e) = &s.experiment else { return Err(not_a(s, "imu_emulation")) };
    imu_emulation(s, e, opts)
}

/// Whether `dir` holds a run this tool wrote: a `summary.json` in it or in
/// one of its variant folders.
fn is_run_folder(dir: &Path) -> bool {
    if dir.join("summary.json").is_file() {
        return true;
    }
    std::fs::read_dir(dir)
        .map(|entries| entries.flatten().any(|e| e.path().join("summary.json").is_file()))
        .unwrap_or(false)
}

/// Makes `dir` an empty folder for a run (see [`super::fresh_dir`]).
fn fresh_dir(dir: &Path, overwrite: bool) -> Result<(), CommandError> {
    super::fresh_dir(dir, overwrite, is_run_folder, "run")
}

/// The fresh run folder of an experiment without variants or controller
/// (`kind`: "a pendulum_rig", "an imu_emulation"), refusing the options
/// that need them.
fn single_run_dir(scenario: &Scenario, opts: &RunOptions, kind: &str) -> Result<PathBuf, CommandError> {
    if !opts.variants.is_empty() || opts.controller_fmu.is_some() {
        return Err(CommandError::Usage(format!(
            "{}: {kind} scenario has no variants and no controller; drop --variant and --controller-fmu",
            scenario.path.display()
        )));
    }
    let dir = opts.out.join(&scenario.name);
    fresh_dir(&dir, opts.overwrite)?;
    Ok(dir)
}

fn write_summary(dir: &Path, summary: &impl Serialize) -> Result<(), CommandError> {
    super::write_json(&dir.join("summary.json"), summary)
}

/// A run that stopped: the cause, and where the recording so far is.
fn stopped(what: &str, recorded: &Recorded, e: cosim::RunError) -> CommandError {
    CommandError::of_run(format!("{what}; the recording so far is in {}", recorded.file()), e)
}

fn pendulum_rig(scenario: &Scenario, rig_e: &RigExperiment, opts: &RunOptions) -> Result<RigSummary, CommandError> {
    let dir = single_run_dir(scenario, opts, "a pendulum_rig")?;
    let csv_path = dir.join("timeseries.csv");
    let plot_path = dir.join("angle.svg");
    let trial = Trial::new(opts.seed.unwrap_or(scenario.seed), opts.trial);
    let recording = opts.recording(scenario, &csv_path);
    let recorded = super::recorded(&recording);
    let out = rig::run_recorded(rig_e, trial, recording).map_err(|e| stopped(&scenario.name, &recorded, e))?;
    let tr = &out.trace;
    let t = tr.col("t_s");
    let upto = t.iter().position(|t| *t > scenario.plot_window_s).unwrap_or(t.len());
    plot::rig_angle(
        &plot_path,
        &scenario.name,
        &t[..upto],
        &tr.col("theta_true_deg")[..upto],
        &tr.col("theta_encoder_deg")[..upto],
        &tr.col("theta_imu_deg")[..upto],
        &tr.col("theta_imu_aware_deg")[..upto],
    )
    .map_err(|e| CommandError::run(format!("cannot draw {}: {e}", plot_path.display())))?;
    let summary = rig_summary(scenario, rig_e, &out, recorded, &plot_path);
    write_summary(&dir, &summary)?;
    Ok(summary)
}

/// Runs an `imu_emulation` scenario into `<out>/<name>/imu.csv` and
/// `summary.json`.
fn imu_emulation(
    scenario: &Scenario,
    e: &EmulationExperiment,
    opts: &RunOptions,
) -> Result<EmulationSummary, CommandError> {
    let dir = single_run_dir(scenario, opts, "an imu_emulation")?;
    let csv_path = dir.join("imu.csv");
    let seed = opts.seed.unwrap_or(scenario.seed);
    let recording = opts.recording(scenario, &csv_path);
    let recorded = super::recorded(&recording);
    let out = emulation::run_recorded(e, Trial::new(seed, opts.trial), recording)
        .map_err(|err| stopped(&scenario.name, &recorded, err))?;
    let summary = emulation_summary(scenario, e, &out, seed, recorded);
    write_summary(&dir, &summary)?;
    Ok(summary)
}

fn balance(scenario: &Scenario, b: &BalanceExperiment, opts: &RunOptions) -> Result<Vec<RunSummary>, CommandError> {
    let variants = super::select_variants(&scenario.path, b, &opts.variants)?;
    let declared = matches!(b.variants, cosim::experiments::balance::Variants::Declared(_));
    let seed = opts.seed.unwrap_or(scenario.seed);
    let mut units = Controllers::new(opts.controller_fmu.clone(), opts.fmu_host);
    for v in &variants {
        units.load(v)?;
    }
    let root = opts.out.join(&scenario.name);
    fresh_dir(&root, opts.overwrite)?;
    let steps_total: u64 = variants.iter().map(|v| (b.duration_s / v.dt_s()).round() as u64).sum();
    let bar = progress::counted(steps_total, "run", opts.json, &opts.ticks);
    // The variants at once on --jobs threads, each in its own folder from its
    // own streams: the files are the same whatever the number.
    let results = super::parallel_map(
        super::jobs_or_all(opts.jobs),
        &variants,
        |v| -> Result<(RunSummary, Option<plot::StrikeTrace>), CommandError> {
            let dir = if declared { root.join(&v.name) } else { root.clone() };
            std::fs::create_dir_all(&dir)
                .map_err(|e| CommandError::because(format!("cannot create {}", dir.display()), e))?;
            let csv_path = dir.join("timeseries.csv");
            let plot_path = dir.join("cm_position.svg");
            let mut controller = units.make_loaded(v, opts.trial)?;
            let trial = BalanceTrial { experiment: b, variant: v, trial: Trial::new(seed, opts.trial) };
            let recording = opts.recording(scenario, &csv_path);
            let recorded = super::recorded(&recording);
            let result = run_trial_recorded(&trial, controller.as_mut(), recording)
                .map_err(|e| stopped(&format!("variant `{}`", v.name), &recorded, e))?;
            bar.inc(result.steps.saturating_sub(1));
            let tr = &result.trace;
            let t = tr.col("t_s");
            let upto = t.iter().position(|t| *t > scenario.plot_window_s).unwrap_or(t.len());
            let series = PlotSeries {
                t_s: &t[..upto],
                x_cm_true_m: &tr.col("x_cm_true_m")[..upto],
                x_cm_meas_m: &tr.col("x_cm_meas_m")[..upto],
                x_cm_est_m: &tr.col("x_cm_est_m")[..upto],
            };
            plot::cm_position(&plot_path, &format!("{} / {}", scenario.name, v.name), &series)
                .map_err(|e| CommandError::run(format!("cannot draw {}: {e}", plot_path.display())))?;
            let summary =
                summarize(scenario, b, v, &units, Trial::new(seed, opts.trial), &result, recorded, &plot_path);
            write_summary(&dir, &summary)?;
            let after = result.recovery.map(|r| {
                let (from, to) = (r.strike_time_s - 1.0, r.strike_time_s + POST_STRIKE_S);
                let rows: Vec<usize> = (0..t.len()).filter(|&k| t[k] >= from && t[k] <= to).collect();
                plot::StrikeTrace {
                    variant: v.name.clone(),
                    oracle: v.is_oracle(),
                    t_s: rows.iter().map(|&k| t[k]).collect(),
                    x_cm_true_m: rows.iter().map(|&k| tr.col("x_cm_true_m")[k]).collect(),
                }
            });
            Ok((summary, after))
        },
    );
    let (summaries, after): (Vec<_>, Vec<_>) = results.into_iter().collect::<Result<Vec<_>, _>>()?.into_iter().unzip();
    bar.finish_and_clear();
    // A struck scenario of several variants: the post-strike window of all
    // of them, each law's estimators against its oracles.
    let strike_s = summaries.iter().find_map(|s| s.recovery.map(|r| r.strike_time_s));
    if let (Some(strike_s), true) = (strike_s, declared && summaries.len() > 1) {
        let mut panels: Vec<(String, Vec<plot::StrikeTrace>)> = Vec::new();
        for (s, trace) in summaries.iter().zip(after) {
            let Some(trace) = trace else { continue };
            match panels.iter_mut().find(|(law, _)| *law == s.law) {
                Some((_, traces)) => traces.push(trace),
                None => panels.push((s.law.to_string(), vec![trace])),
            }
        }
        let path = root.join("post_strike.svg");
        plot::post_strike(&path, &scenario.name, strike_s, &panels)
            .map_err(|e| CommandError::run(format!("cannot draw {}: {e}", path.display())))?;
    }
    Ok(summaries)
}

/// How long after a strike `post_strike.svg` shows, s.
const POST_STRIKE_S: f64 = 15.0;

/// `summary.json` of one balance trial recorded to `recorded` and drawn
/// at `plot`.
#[allow(clippy::too_many_arguments)]
fn summarize(
    scenario: &Scenario,
    b: &BalanceExperiment,
    v: &cosim::experiments::balance::Variant,
    units: &Controllers,
    trial: Trial,
    result: &cosim::experiments::balance::TrialOutcome,
    recorded: Recorded,
    plot: &Path,
) -> RunSummary {
    let (estimator, law) = units.labels(v);
    RunSummary {
        scenario: scenario.name.clone(),
        variant: v.name.clone(),
        seed: trial.seed,
        trial: trial.index,
        truth: v.truth.name(),
        estimator,
        law,
        measure_velocity: v.sensor.measure_velocity,
        duration_s: b.duration_s,
        rms_window_s: b.rms_window_s,
        rms_m: result.rms_m,
        paper_rms_m: v.paper_rms_m,
        fell: result.fall.is_some(),
        fall_time_s: result.fall.map(|f| f.time_s),
        mpc_fallbacks: result.mpc_fallbacks,
        steps: result.steps,
        controller_fmu: units.fmu_of(v).map(|p| p.display().to_string()),
        recovery: result.recovery,
        detection: result.detection.clone(),
        recorded,
        plot: plot.display().to_string(),
    }
}

/// A run held in memory whole, written nowhere: its summary (that of
/// `summary.json`, without the files) and every column `timeseries.csv`
/// would hold (an empty cell as NaN). What the Python binding's
/// `Scenario.run` returns.
#[derive(Debug)]
pub struct InMemoryRun {
    pub summary: serde_json::Value,
    pub trace: cosim::record::Trace,
}

/// A run in memory's: no file, every sample.
fn unrecorded() -> Recorded {
    Recorded { timeseries: None, mcap: None, record_every: 1 }
}

/// The summary as JSON, less the files a run in memory did not write.
fn without_files(summary: &impl Serialize) -> serde_json::Value {
    let mut v = serde_json::to_value(summary).expect("a summary serializes");
    if let Some(o) = v.as_object_mut() {
        o.remove("timeseries");
        o.remove("mcap");
        o.remove("plot");
    }
    v
}

/// One trial (`opts.trial`, `opts.seed`) of the scenario in memory: of the
/// balance variant `variant` (which may be left out when there is one), of
/// the rig schedule, of the IMU emulation, or of the navigation variant
/// `variant`.
pub fn in_memory(s: &Scenario, variant: Option<&str>, opts: &RunOptions) -> Result<InMemoryRun, CommandError> {
    let keep_all = cosim::record::Recording { keep_all: true, rows_done: opts.ticks.counter(), ..Default::default() };
    let trial = Trial::new(opts.seed.unwrap_or(s.seed), opts.trial);
    match &s.experiment {
        Experiment::Balance(b) => {
            let v = super::one_variant(&s.path, b, variant)?;
            let mut units = Controllers::new(opts.controller_fmu.clone(), opts.fmu_host);
            units.load(v)?;
            let mut controller = units.make_loaded(v, opts.trial)?;
            let t = BalanceTrial { experiment: b, variant: v, trial };
            let result = cosim::experiments::balance::run_trial_recorded(&t, controller.as_mut(), keep_all.clone())
                .map_err(|e| CommandError::of_run(format!("variant `{}`", v.name), e))?;
            let summary = summarize(s, b, v, &units, trial, &result, unrecorded(), Path::new(""));
            Ok(InMemoryRun { summary: without_files(&summary), trace: result.trace })
        }
        Experiment::PendulumRig(r) => {
            refuse_variant(s, variant, opts, "a pendulum_rig")?;
            let out = rig::run(r, trial, None).map_err(|e| CommandError::of_run(s.name.clone(), e))?;
            let summary = rig_summary(s, r, &out, unrecorded(), Path::new(""));
            Ok(InMemoryRun { summary: without_files(&summary), trace: out.trace })
        }
        Experiment::ImuEmulation(e) => {
            refuse_variant(s, variant, opts, "an imu_emulation")?;
            let out =
                emulation::run_recorded(e, trial, keep_all).map_err(|err| CommandError::of_run(s.name.clone(), err))?;
            let summary = emulation_summary(s, e, &out, trial.seed, unrecorded());
            Ok(InMemoryRun { summary: without_files(&summary), trace: out.trace })
        }
        Experiment::Navigation(n) => {
            let (summary, trace) = super::navigation::in_memory(s, n, variant, opts)?;
            Ok(InMemoryRun { summary: without_files(&summary), trace })
        }
    }
}

fn refuse_variant(s: &Scenario, variant: Option<&str>, opts: &RunOptions, kind: &str) -> Result<(), CommandError> {
    if variant.is_some() || opts.controller_fmu.is_some() {
        return Err(CommandError::Usage(format!(
            "{}: {kind} scenario has no variants and no controller; name no variant and no controller FMU",
            s.path.display()
        )));
    }
    Ok(())
}

fn rig_summary(
    scenario: &Scenario,
    rig_e: &RigExperiment,
    out: &rig::RigOutcome,
    recorded: Recorded,
    plot: &Path,
) -> RigSummary {
    let tr = &out.trace;
    let i = out.impact;
    RigSummary {
        scenario: scenario.name.clone(),
        experiment: "pendulum_rig",
        duration_s: rig_e.duration_s,
        link_mass_kg: out.link.mass_kg,
        link_com_distance_m: out.link.com_distance_m,
        link_inertia_kg_m2: out.link.inertia_kg_m2,
        release_time_s: rig_e.first_release().map(|(t, _)| t),
        impact_time_s: i.map(|i| i.impact_time_s),
        fall_time_analytic_s: i.map(|i| i.fall_time_analytic_s),
        impact_impulse_n_s: i.map(|i| i.impact_impulse_n_s),
        rest_angle_deg: i.and_then(|i| i.rest_angle_deg),
        rest_encoder_deg: i.and_then(|i| i.rest_encoder_deg),
        rebound_ratio: i.map(|i| i.rebound_ratio),
        max_imu_error_deg: i.and_then(|i| i.max_imu_error_deg),
        max_imu_aware_error_deg: i.and_then(|i| i.max_imu_aware_error_deg),
        post_impact_slope_deg_per_s: i.and_then(|i| i.post_impact_slope_deg_per_s),
        steps: tr.rows() as u64,
        recorded,
        plot: plot.display().to_string(),
    }
}

fn emulation_summary(
    scenario: &Scenario,
    e: &EmulationExperiment,
    out: &emulation::EmulationOutcome,
    seed: u64,
    recorded: Recorded,
) -> EmulationSummary {
    let errors = e.imu.config.errors;
    let columns = &emulation::COLUMNS;
    let mut given = Vec::new();
    for (triad, columns, to_column) in [
        (&errors.gyro, &columns[1..4], f64::to_degrees as fn(f64) -> f64),
        (&errors.accel, &columns[4..7], (|x| x) as fn(f64) -> f64),
    ] {
        for (axis, column) in triad.axes.iter().zip(columns) {
            given.push(GivenAxis {
                column: column.to_string(),
                white_noise: to_column(axis.white_noise_density),
                bias_instability: axis.bias_instability.map(|b| to_column(b.sigma)),
                bias_instability_tau_s: axis.bias_instability.map(|b| b.period_s),
                random_walk: to_column(axis.bias_random_walk_per_sqrt_s),
            });
        }
    }
    EmulationSummary {
        scenario: scenario.name.clone(),
        experiment: "imu_emulation",
        preset: e.imu.preset.name(),
        duration_s: e.duration_s,
        sample_rate_hz: out.sample_rate_hz,
        samples: out.samples,
        seed,
        given,
        recorded,
    }
}
