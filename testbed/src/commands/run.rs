//! `testbed run`: one trial of each variant (or of the one named), each
//! recorded into a folder of its own.

use std::path::{Path, PathBuf};

use super::{CommandError, Controllers};
use crate::cosim::{RigRecorder, run_rig, run_trial};
use crate::progress;
use crate::record::Recorder;
use crate::report::{EmulationSummary, GivenAxis, RigSummary, RunSummary, plot};
use crate::scenario::Scenario;

#[derive(Debug, Clone)]
pub struct RunOptions {
    /// Parent of the run folder: the run lands in `<out>/<scenario name>/`.
    pub out: PathBuf,
    /// Replaces the scenario's seed.
    pub seed: Option<u64>,
    /// Runs only this variant.
    pub variant: Option<String>,
    /// Replace an existing run folder instead of refusing.
    pub overwrite: bool,
    pub json: bool,
    /// Run every variant's controller from this FMU.
    pub controller_fmu: Option<PathBuf>,
}

impl Default for RunOptions {
    fn default() -> Self {
        Self {
            out: PathBuf::from("runs"),
            seed: None,
            variant: None,
            overwrite: false,
            json: false,
            controller_fmu: None,
        }
    }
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
fn single_run_dir(scenario: &Scenario, opts: &RunOptions, kind: &str) -> Result<std::path::PathBuf, CommandError> {
    if opts.variant.is_some() || opts.controller_fmu.is_some() {
        return Err(CommandError::Usage(format!(
            "{}: {kind} scenario has no variants and no controller; drop --variant and --controller-fmu",
            scenario.path.display()
        )));
    }
    let dir = opts.out.join(&scenario.name);
    fresh_dir(&dir, opts.overwrite)?;
    Ok(dir)
}

pub fn run_rig_scenario(scenario: &Scenario, opts: &RunOptions) -> Result<RigSummary, CommandError> {
    let rig = scenario.rig.as_ref().ok_or_else(|| CommandError::Usage("not a pendulum_rig scenario".into()))?;
    let dir = single_run_dir(scenario, opts, "a pendulum_rig")?;
    let csv_path = dir.join("timeseries.csv");
    let plot_path = dir.join("angle.svg");
    let mut recorder = RigRecorder::create(&csv_path)
        .map_err(|e| CommandError::Run(format!("cannot write {}: {e}", csv_path.display())))?;
    let out =
        run_rig(rig, scenario.duration_s, opts.seed.unwrap_or(scenario.seed), Some(&mut recorder)).map_err(|e| {
            CommandError::Run(format!("{}: {e}; the recording so far is in {}", scenario.name, csv_path.display()))
        })?;
    let tr = &out.trace;
    let upto = tr.t_s.iter().position(|t| *t > scenario.plot_window_s).unwrap_or(tr.t_s.len());
    plot::rig_angle(
        &plot_path,
        &scenario.name,
        &tr.t_s[..upto],
        &tr.theta_true_deg[..upto],
        &tr.theta_encoder_deg[..upto],
        &tr.theta_imu_deg[..upto],
    )
    .map_err(|e| CommandError::Run(format!("cannot draw {}: {e}", plot_path.display())))?;
    let i = out.impact;
    let summary = RigSummary {
        scenario: scenario.name.clone(),
        experiment: "pendulum_rig",
        duration_s: scenario.duration_s,
        link_mass_kg: out.link.mass_kg,
        link_com_distance_m: out.link.com_distance_m,
        link_inertia_kg_m2: out.link.inertia_kg_m2,
        release_time_s: rig.first_release().map(|(t, _)| t),
        impact_time_s: i.map(|i| i.impact_time_s),
        fall_time_analytic_s: i.map(|i| i.fall_time_analytic_s),
        impact_impulse_ns: i.map(|i| i.impact_impulse_ns),
        rest_angle_deg: i.and_then(|i| i.rest_angle_deg),
        rest_encoder_deg: i.and_then(|i| i.rest_encoder_deg),
        rebound_ratio: i.map(|i| i.rebound_ratio),
        max_imu_error_deg: i.and_then(|i| i.max_imu_error_deg),
        post_impact_slope_deg_per_s: i.and_then(|i| i.post_impact_slope_deg_per_s),
        steps: tr.t_s.len() as u64,
        timeseries: csv_path.display().to_string(),
        plot: plot_path.display().to_string(),
    };
    let summary_path = dir.join("summary.json");
    std::fs::write(&summary_path, serde_json::to_string_pretty(&summary).expect("summary serialises") + "\n")
        .map_err(|e| CommandError::Run(format!("cannot write {}: {e}", summary_path.display())))?;
    Ok(summary)
}

/// Runs an `imu_emulation` scenario into `<out>/<name>/imu.csv` and
/// `summary.json`.
pub fn run_emulation_scenario(scenario: &Scenario, opts: &RunOptions) -> Result<EmulationSummary, CommandError> {
    use crate::cosim::{IMU_COLUMNS, ImuRecorder, run_emulation};
    let e = scenario.emulation.as_ref().ok_or_else(|| CommandError::Usage("not an imu_emulation scenario".into()))?;
    let dir = single_run_dir(scenario, opts, "an imu_emulation")?;
    let csv_path = dir.join("imu.csv");
    let mut recorder = ImuRecorder::create(&csv_path)
        .map_err(|e| CommandError::Run(format!("cannot write {}: {e}", csv_path.display())))?;
    let seed = opts.seed.unwrap_or(scenario.seed);
    let out = run_emulation(e, scenario.duration_s, seed, Some(&mut recorder))
        .map_err(|err| CommandError::Run(format!("{}: {err}", scenario.name)))?;
    let errors = e.imu.config.errors;
    let mut given = Vec::new();
    for (triad, columns, to_column) in [
        (&errors.gyro, &IMU_COLUMNS[1..4], f64::to_degrees as fn(f64) -> f64),
        (&errors.accel, &IMU_COLUMNS[4..7], (|x| x) as fn(f64) -> f64),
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
    let summary = EmulationSummary {
        scenario: scenario.name.clone(),
        experiment: "imu_emulation",
        preset: e.imu.preset.name(),
        duration_s: scenario.duration_s,
        sample_rate_hz: out.sample_rate_hz,
        samples: out.samples,
        seed,
        given,
        timeseries: csv_path.display().to_string(),
    };
    let summary_path = dir.join("summary.json");
    std::fs::write(&summary_path, serde_json::to_string_pretty(&summary).expect("summary serialises") + "\n")
        .map_err(|e| CommandError::Run(format!("cannot write {}: {e}", summary_path.display())))?;
    Ok(summary)
}

pub fn run(scenario: &Scenario, opts: &RunOptions) -> Result<Vec<RunSummary>, CommandError> {
    let variants: Vec<_> = match &opts.variant {
        Some(name) => vec![scenario.variant(name).ok_or_else(|| {
            CommandError::Usage(format!(
                "{}: no variant named `{name}`; allowed: {}",
                scenario.path.display(),
                scenario.variant_names().join(", ")
            ))
        })?],
        None => scenario.variants.iter().collect(),
    };
    let seed = opts.seed.unwrap_or(scenario.seed);
    let mut controllers = Controllers::new(opts.controller_fmu.clone());
    let root = opts.out.join(&scenario.name);
    fresh_dir(&root, opts.overwrite)?;
    let steps_total: u64 = variants.iter().map(|v| (scenario.duration_s / v.plant.dt_s).round() as u64).sum();
    let bar = progress::bar(steps_total, "run", opts.json);
    let mut summaries = Vec::new();
    for v in variants {
        let dir = if scenario.has_variants { root.join(&v.name) } else { root.clone() };
        std::fs::create_dir_all(&dir)
            .map_err(|e| CommandError::Run(format!("cannot create {}: {e}", dir.display())))?;
        let csv_path = dir.join("timeseries.csv");
        let plot_path = dir.join("cm_position.svg");
        let mut recorder = Recorder::create(&csv_path, scenario.plot_window_s)
            .map_err(|e| CommandError::Run(format!("cannot write {}: {e}", csv_path.display())))?;
        let mut controller = controllers.make(v, 0)?;
        let result = run_trial(scenario, v, seed, 0, controller.as_mut(), Some(&mut recorder)).map_err(|e| {
            CommandError::Run(format!("variant `{}`: {e}; the recording so far is in {}", v.name, csv_path.display()))
        })?;
        bar.inc(result.steps.saturating_sub(1));
        let title = format!("{} / {}", scenario.name, v.name);
        plot::cm_position(&plot_path, &title, &recorder.plot)
            .map_err(|e| CommandError::Run(format!("cannot draw {}: {e}", plot_path.display())))?;
        let summary = RunSummary {
            scenario: scenario.name.clone(),
            variant: v.name.clone(),
            seed,
            trial: 0,
            truth: v.truth.name(),
            estimator: v.controller.estimator.kind.name(),
            measure_velocity: v.sensor.measure_velocity,
            duration_s: scenario.duration_s,
            rms_window_s: scenario.rms_window_s,
            rms_m: result.rms_m,
            seed_rms_m: v.seed_rms_m,
            fell: result.fall.is_some(),
            fall_time_s: result.fall.map(|f| f.time_s),
            steps: result.steps,
            controller_fmu: controllers.fmu_of(v).map(|p| p.display().to_string()),
            timeseries: csv_path.display().to_string(),
            plot: plot_path.display().to_string(),
        };
        let json = serde_json::to_string_pretty(&summary).expect("summary serialises");
        let summary_path = dir.join("summary.json");
        std::fs::write(&summary_path, json + "\n")
            .map_err(|e| CommandError::Run(format!("cannot write {}: {e}", summary_path.display())))?;
        summaries.push(summary);
    }
    bar.finish_and_clear();
    Ok(summaries)
}
