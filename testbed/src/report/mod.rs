//! What a run or a comparison reports: `summary.json`, the terminal table,
//! `--json`.

pub mod allan;
pub mod characterize;
pub mod navigation;
pub mod plot;

use serde::Serialize;

use crate::output::Report;

/// The files a run's samples went to, as `summary.json` names them.
#[derive(Debug, Clone, Serialize)]
pub struct Recorded {
    /// `timeseries.csv` (`imu.csv` of an emulation); null when the run
    /// recorded no CSV (`[output] record`).
    pub timeseries: Option<String>,
    /// `run.mcap`; null when the run recorded none.
    pub mcap: Option<String>,
    /// Every Nth sample was written (`--record-every`, `[output]
    /// record_every`; 1: every one); the figures of the summary were
    /// computed on every sample.
    pub record_every: u32,
}

impl Recorded {
    /// Where the run's recording is: its CSV, else its MCAP.
    pub fn file(&self) -> &str {
        self.timeseries.as_deref().or(self.mcap.as_deref()).unwrap_or_default()
    }

    /// The run's folder.
    pub fn folder(&self) -> String {
        std::path::Path::new(self.file()).parent().map(|p| p.display().to_string()).unwrap_or_default()
    }
}

/// `summary.json` of one run of one variant.
#[derive(Debug, Clone, Serialize)]
pub struct RunSummary {
    pub scenario: String,
    pub variant: String,
    pub seed: u64,
    pub trial: u64,
    pub truth: &'static str,
    pub estimator: &'static str,
    pub law: &'static str,
    pub measure_velocity: bool,
    pub duration_s: f64,
    pub rms_window_s: [f64; 2],
    /// RMS of the true CM position against the desired one over the
    /// window; null when the robot fell.
    pub rms_m: Option<f64>,
    /// The source paper's figure for this configuration, m.
    pub paper_rms_m: Option<f64>,
    pub fell: bool,
    pub fall_time_s: Option<f64>,
    /// Control ticks at which the MPC did not solve and PD commanded.
    pub mpc_fallbacks: u32,
    /// Plant steps recorded, t = 0 included.
    pub steps: u64,
    /// The FMU the controller ran from; null when it ran in process.
    pub controller_fmu: Option<String>,
    /// A struck variant's recovery; absent when unstruck.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub recovery: Option<analysis::metrics::balance::Recovery>,
    /// With an estimator that detects impacts: each strike's detection
    /// delay and the false triggers; absent otherwise.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub detection: Option<analysis::metrics::balance::Detection>,
    /// The files the samples went to (`timeseries`, `mcap`,
    /// `record_every`).
    #[serde(flatten)]
    pub recorded: Recorded,
    pub plot: String,
}

/// The noise terms an emulated axis was given, in its column's units (°/s
/// for gyros, m/s² for accelerometers), for comparison with what Allan
/// variance identifies from the recording.
#[derive(Debug, Clone, Serialize, serde::Deserialize)]
pub struct GivenAxis {
    pub column: String,
    /// Per √Hz.
    pub white_noise: f64,
    /// σ of Eq. 54's held value, and how long each is held.
    pub bias_instability: Option<f64>,
    pub bias_instability_tau_s: Option<f64>,
    /// Per √s: the Allan deviation's +½ slope, read at τ = 3 s.
    pub random_walk: f64,
}

/// `summary.json` of an IMU emulation.
#[derive(Debug, Clone, Serialize)]
pub struct EmulationSummary {
    pub scenario: String,
    pub experiment: &'static str,
    pub preset: &'static str,
    pub duration_s: f64,
    pub sample_rate_hz: f64,
    pub samples: u64,
    pub seed: u64,
    pub given: Vec<GivenAxis>,
    /// The files the samples went to (`timeseries`, `mcap`,
    /// `record_every`).
    #[serde(flatten)]
    pub recorded: Recorded,
}

impl Report for EmulationSummary {
    fn table(&self) -> String {
        let mut out = format!(
            "{}: {} IMU, {} samples at {} Hz ({} s) -> {}\n",
            self.scenario,
            self.preset,
            self.samples,
            self.sample_rate_hz,
            self.duration_s,
            self.recorded.file()
        );
        out.push_str(&format!(
            "{:<20} {:>12} {:>12} {:>10} {:>12}\n",
            "column", "white/√Hz", "bias inst.", "T_BI (s)", "rand. walk"
        ));
        for g in &self.given {
            let opt = |v: Option<f64>| v.map_or("-".to_string(), |x| format!("{x:.3e}"));
            out.push_str(&format!(
                "{:<20} {:>12.3e} {:>12} {:>10} {:>12.3e}\n",
                g.column,
                g.white_noise,
                opt(g.bias_instability),
                g.bias_instability_tau_s.map_or("-".to_string(), |t| format!("{t}")),
                g.random_walk
            ));
        }
        out
    }
}

/// `summary.json` of a pendulum-rig run.
#[derive(Debug, Clone, Serialize)]
pub struct RigSummary {
    pub scenario: String,
    pub experiment: &'static str,
    pub duration_s: f64,
    /// The link as Rapier computed it from its dimensions.
    pub link_mass_kg: f64,
    pub link_com_distance_m: f64,
    pub link_inertia_kg_m2: f64,
    pub release_time_s: Option<f64>,
    pub impact_time_s: Option<f64>,
    pub fall_time_analytic_s: Option<f64>,
    pub impact_impulse_n_s: Option<f64>,
    pub rest_angle_deg: Option<f64>,
    pub rest_encoder_deg: Option<f64>,
    pub rebound_ratio: Option<f64>,
    /// With an `[imu]`: the orientation output's worst error after the
    /// strike, and its slope while resting (the paper's Table 1).
    pub max_imu_error_deg: Option<f64>,
    /// The impact-aware attitude's worst error over the same stretch
    /// (clipped gyro samples reconstructed from the accelerometers).
    pub max_imu_aware_error_deg: Option<f64>,
    pub post_impact_slope_deg_per_s: Option<f64>,
    pub steps: u64,
    /// The files the samples went to (`timeseries`, `mcap`,
    /// `record_every`).
    #[serde(flatten)]
    pub recorded: Recorded,
    pub plot: String,
}

impl Report for RigSummary {
    /// The short table of a rig run.
    fn table(&self) -> String {
        let f = |v: Option<f64>, unit: &str| v.map_or_else(|| "—".to_string(), |x| format!("{x:.4} {unit}"));
        let mut out = format!(
            "{}: link {:.4} kg, centre of mass {:.4} m from the pivot, {:.3e} kg·m² about it\n",
            self.scenario, self.link_mass_kg, self.link_com_distance_m, self.link_inertia_kg_m2
        );
        for (label, value) in [
            ("release_time_s", f(self.release_time_s, "s")),
            ("impact_time_s", f(self.impact_time_s, "s")),
            ("fall_time_analytic_s", f(self.fall_time_analytic_s, "s (after release)")),
            ("impact_impulse_n_s", f(self.impact_impulse_n_s, "N·s")),
            ("rest_angle_deg", f(self.rest_angle_deg, "°")),
            ("rest_encoder_deg", f(self.rest_encoder_deg, "°")),
            ("rebound_ratio", f(self.rebound_ratio, "")),
            ("max_imu_error_deg", f(self.max_imu_error_deg, "°")),
            ("max_imu_aware_error_deg", f(self.max_imu_aware_error_deg, "° (impact-aware attitude)")),
            ("post_impact_slope_deg_per_s", f(self.post_impact_slope_deg_per_s, "°/s")),
        ] {
            out.push_str(&format!("  {label:<28} {value}\n"));
        }
        out.push_str(&format!("  output                 {}\n", self.recorded.folder()));
        out
    }
}

/// One row of `testbed compare`.
#[derive(Debug, Clone, Serialize)]
pub struct CompareRow {
    pub variant: String,
    pub truth: &'static str,
    pub estimator: &'static str,
    pub law: &'static str,
    pub measure_velocity: bool,
    /// Mean RMS over the trials that neither fell nor failed; null if none.
    pub rms_m: Option<f64>,
    /// Each trial's RMS; null for a trial that fell or failed.
    pub rms_m_per_trial: Vec<Option<f64>>,
    pub fell_trials: u32,
    /// Trials the run ended early with an error (the controller refused a
    /// measurement or failed its step, the plant went non-finite): why,
    /// for each.
    pub failed_trials: Vec<TrialFailure>,
    /// Control ticks over all trials at which the MPC did not solve and PD
    /// commanded.
    pub mpc_fallbacks: u64,
    /// The source paper's figure, null where it has none.
    pub paper_rms_m: Option<f64>,
    /// The FMU the controller ran from; null when it ran in process.
    pub controller_fmu: Option<String>,
    /// With `imu_array`: the fault detection over the trials that ran to
    /// the end; null otherwise.
    pub fdi: Option<FdiSummary>,
    /// With IMUs: the mean over the standing trials of the RMS error of the
    /// pitch the controller measured, over the RMS window, °; null without.
    pub pitch_error_rms_deg: Option<f64>,
    /// A struck variant's recovery over its trials; absent when unstruck.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub recovery: Option<RecoverySummary>,
    /// With an estimator that detects impacts, over the trials that ran to
    /// the end; absent otherwise.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub detection: Option<DetectionSummary>,
}

/// What an impact detector did over a variant's trials (issue #25): a
/// detection within [`analysis::metrics::balance::DETECTED_WITHIN_S`] of a
/// strike detects it, one as soon after a push is counted apart, and any
/// other is a false trigger.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct DetectionSummary {
    /// Strikes in each trial.
    pub strikes: u32,
    pub trials: u32,
    /// Strikes detected, over all trials.
    pub detected: u32,
    /// Mean and largest delay from a strike to its detection, s; null when
    /// none was detected.
    pub latency_mean_s: Option<f64>,
    pub latency_max_s: Option<f64>,
    /// Detections at no strike (and no push), over all trials.
    pub false_triggers: u32,
    /// Detections just after a push, over all trials.
    pub at_pushes: u32,
}

impl DetectionSummary {
    /// Over each trial's detection, in trial order; `None` without any.
    pub fn of(per_trial: &[analysis::metrics::balance::Detection]) -> Option<Self> {
        let first = per_trial.first()?;
        let latencies: Vec<f64> = per_trial.iter().flat_map(|d| d.latency_s.iter().flatten().copied()).collect();
        Some(Self {
            strikes: first.latency_s.len() as u32,
            trials: per_trial.len() as u32,
            detected: latencies.len() as u32,
            latency_mean_s: (!latencies.is_empty()).then(|| latencies.iter().sum::<f64>() / latencies.len() as f64),
            latency_max_s: latencies.iter().copied().reduce(f64::max),
            false_triggers: per_trial.iter().map(|d| d.false_triggers as u32).sum(),
            at_pushes: per_trial.iter().map(|d| d.at_pushes as u32).sum(),
        })
    }
}

/// How a struck variant came back, over the trials that ran to the end
/// (issue #25's post-strike yardstick).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct RecoverySummary {
    pub strike_time_s: f64,
    /// Mean over the trials of the largest |x_cm − x_cm,des| after the
    /// strike, m (a fallen trial's up to its fall).
    pub peak_error_m: f64,
    /// Mean over the recovered trials of the time from the strike until
    /// |x_cm − x_cm,des| stays below 1 cm, s; null if none recovered.
    pub recovery_time_s: Option<f64>,
    pub recovered_trials: u32,
    pub trials: u32,
}

impl RecoverySummary {
    /// Over each trial's recovery, in trial order; `None` without any.
    pub fn of(per_trial: &[analysis::metrics::balance::Recovery]) -> Option<Self> {
        let first = per_trial.first()?;
        let n = per_trial.len() as f64;
        let recovered: Vec<f64> = per_trial.iter().filter_map(|r| r.recovery_time_s).collect();
        Some(Self {
            strike_time_s: first.strike_time_s,
            peak_error_m: per_trial.iter().map(|r| r.peak_error_m).sum::<f64>() / n,
            recovery_time_s: (!recovered.is_empty()).then(|| recovered.iter().sum::<f64>() / recovered.len() as f64),
            recovered_trials: recovered.len() as u32,
            trials: per_trial.len() as u32,
        })
    }
}

/// What an IMU array's fault detection did over a variant's trials.
#[derive(Debug, Clone, Serialize)]
pub struct FdiSummary {
    /// Per-sample false alarms of the gyro and accelerometer tests before
    /// any fault (each should be P_FA), with 95 % Clopper–Pearson intervals.
    pub gyro_false_alarm: analysis::fdi::Rate,
    pub accel_false_alarm: analysis::fdi::Rate,
    /// Trials with a fault on the array; of them, those whose fault was
    /// detected within 0.1 s, and those whose first exclusion was the
    /// faulted axis.
    pub faulted_trials: u64,
    pub detected_within_0_1_s: Option<analysis::fdi::Rate>,
    pub isolated_right: Option<analysis::fdi::Rate>,
    /// Mean time from the fault to its detection, and to its exclusion,
    /// over the trials that did, s.
    pub mean_detection_s: Option<f64>,
    pub mean_exclusion_s: Option<f64>,
    /// Healthy axes excluded, over all trials.
    pub wrong_exclusions: u64,
}

impl FdiSummary {
    pub fn of(outcomes: &[cosim::experiments::balance::FdiOutcome]) -> Self {
        use analysis::fdi::Rate;
        let sum = |f: fn(&cosim::experiments::balance::FdiOutcome) -> u64| outcomes.iter().map(f).sum::<u64>();
        let healthy = sum(|o| o.healthy_samples);
        let faulted: Vec<_> = outcomes.iter().filter(|o| o.fault_time_s.is_some()).collect();
        let n = faulted.len() as u64;
        let mean = |v: Vec<f64>| (!v.is_empty()).then(|| v.iter().sum::<f64>() / v.len() as f64);
        FdiSummary {
            gyro_false_alarm: Rate::new(sum(|o| o.gyro_false_alarms), healthy),
            accel_false_alarm: Rate::new(sum(|o| o.accel_false_alarms), healthy),
            faulted_trials: n,
            detected_within_0_1_s: (n > 0).then(|| {
                Rate::new(
                    faulted.iter().filter(|o| o.detected_after_s.is_some_and(|d| d <= 0.1 + 1e-9)).count() as u64,
                    n,
                )
            }),
            isolated_right: (n > 0)
                .then(|| Rate::new(faulted.iter().filter(|o| o.isolated_right == Some(true)).count() as u64, n)),
            mean_detection_s: mean(faulted.iter().filter_map(|o| o.detected_after_s).collect()),
            mean_exclusion_s: mean(faulted.iter().filter_map(|o| o.excluded_after_s).collect()),
            wrong_exclusions: sum(|o| u64::from(o.wrong_exclusions)),
        }
    }
}

/// A trial that ended with an error rather than an outcome.
#[derive(Debug, Clone, Serialize)]
pub struct TrialFailure {
    pub trial: u64,
    pub time_s: Option<f64>,
    /// The error and its causes, `: `-joined.
    pub error: String,
}

/// The whole of `testbed compare --json`.
#[derive(Debug, Clone, Serialize)]
pub struct CompareReport {
    pub scenario: String,
    pub seed: u64,
    pub trials: u32,
    pub rms_window_s: [f64; 2],
    pub rows: Vec<CompareRow>,
}

fn sci(v: Option<f64>) -> String {
    v.map_or_else(|| "—".to_string(), |x| format!("{x:.3e}"))
}

impl Report for CompareReport {
    /// The terminal table, the paper's figure beside each row.
    fn table(&self) -> String {
        let mut out = format!(
            "{}: RMS of the true CM position over t ∈ [{}, {}] s, mean of {} trial(s), seed {}\n\n",
            self.scenario, self.rms_window_s[0], self.rms_window_s[1], self.trials, self.seed
        );
        // The variant column fits the longest name (bear_strikes' patterns).
        let w = self.rows.iter().map(|r| r.variant.chars().count()).max().unwrap_or(0).max(28);
        out.push_str(&format!(
            "{:<w$} {:<9} {:<15} {:<7} {:>4} {:>11} {:>11} {:>7} {:>6}\n",
            "variant", "truth", "estimator", "law", "vel", "rms_m", "paper_rms_m", "ratio", "fell"
        ));
        for r in &self.rows {
            let ratio = match (r.rms_m, r.paper_rms_m) {
                (Some(a), Some(b)) => format!("{:.2}", a / b),
                _ => "—".to_string(),
            };
            out.push_str(&format!(
                "{:<w$} {:<9} {:<15} {:<7} {:>4} {:>11} {:>11} {:>7} {:>6}\n",
                r.variant,
                r.truth,
                r.estimator,
                r.law,
                if r.measure_velocity { "yes" } else { "no" },
                sci(r.rms_m),
                sci(r.paper_rms_m),
                ratio,
                format!("{}/{}", r.fell_trials, r.rms_m_per_trial.len()),
            ));
        }
        for r in &self.rows {
            if let Some(first) = r.failed_trials.first() {
                out.push_str(&format!(
                    "  {}: {} trial(s) failed and count neither as standing nor as fallen; trial {}: {}\n",
                    r.variant,
                    r.failed_trials.len(),
                    first.trial,
                    first.error
                ));
            }
        }
        let pitch: Vec<_> = self.rows.iter().filter_map(|r| Some((r, r.pitch_error_rms_deg?))).collect();
        if !pitch.is_empty() {
            out.push_str("  the pitch the controller measured, RMS error over the window (°):");
            for (r, e) in pitch {
                out.push_str(&format!(" {} {e:.4};", r.variant));
            }
            out.push('\n');
        }
        let struck: Vec<_> = self.rows.iter().filter_map(|r| Some((r, r.recovery?))).collect();
        if let Some((_, first)) = struck.first() {
            out.push_str(&format!(
                "  after the strike at {} s, peak |x_cm − x_cm,des| and the time to stay within 1 cm (mean of the recovered trials):",
                first.strike_time_s
            ));
            for (r, s) in &struck {
                let back = s.recovery_time_s.map_or_else(|| "never".to_string(), |t| format!("{t:.2} s"));
                out.push_str(&format!(
                    " {} {:.3} m, {back} ({}/{});",
                    r.variant, s.peak_error_m, s.recovered_trials, s.trials
                ));
            }
            out.push('\n');
        }
        let detectors: Vec<_> = self.rows.iter().filter_map(|r| Some((r, r.detection?))).collect();
        if !detectors.is_empty() {
            out.push_str("  impact detection (a strike detected within 0.1 s; false triggers at no strike):");
            for (r, d) in detectors {
                let ms = |v: Option<f64>| v.map_or_else(|| "—".to_string(), |t| format!("{:.0} ms", t * 1e3));
                let pushes = if d.at_pushes > 0 { format!(", {} at pushes", d.at_pushes) } else { String::new() };
                out.push_str(&format!(
                    " {} {}/{} strikes, mean {}, max {}, {} false{pushes};",
                    r.variant,
                    d.detected,
                    d.strikes * d.trials,
                    ms(d.latency_mean_s),
                    ms(d.latency_max_s),
                    d.false_triggers
                ));
            }
            out.push('\n');
        }
        for r in &self.rows {
            let Some(f) = &r.fdi else { continue };
            let rate = |x: &analysis::fdi::Rate| {
                format!("{}/{} = {:.2e} [{:.2e}, {:.2e}]", x.count, x.of, x.value, x.ci_low, x.ci_high)
            };
            out.push_str(&format!(
                "  {}: FDI false alarms per sample, gyros {}, accelerometers {}",
                r.variant,
                rate(&f.gyro_false_alarm),
                rate(&f.accel_false_alarm)
            ));
            if let (Some(d), Some(i)) = (&f.detected_within_0_1_s, &f.isolated_right) {
                out.push_str(&format!(
                    "; the fault detected within 0.1 s in {}/{} trials, isolated right in {}/{}, after {} s on average",
                    d.count,
                    d.of,
                    i.count,
                    i.of,
                    f.mean_detection_s.map_or("—".into(), |s| format!("{s:.3}"))
                ));
            }
            out.push_str(&format!("; {} healthy axes excluded\n", f.wrong_exclusions));
        }
        for r in self.rows.iter().filter(|r| r.mpc_fallbacks > 0) {
            out.push_str(&format!(
                "  {}: the MPC did not solve {} control tick(s) over the trials; PD commanded them\n",
                r.variant, r.mpc_fallbacks
            ));
        }
        out
    }
}

/// The terminal table of `testbed run`.
pub fn run_table(summaries: &[RunSummary]) -> String {
    let mut out = format!(
        "{:<28} {:<9} {:<15} {:>11} {:>11} {:>12}  {}\n",
        "variant", "truth", "estimator", "rms_m", "paper_rms_m", "fell_at_s", "output"
    );
    for s in summaries {
        let folder = s.recorded.folder();
        out.push_str(&format!(
            "{:<28} {:<9} {:<15} {:>11} {:>11} {:>12}  {}\n",
            s.variant,
            s.truth,
            s.estimator,
            sci(s.rms_m),
            sci(s.paper_rms_m),
            s.fall_time_s.map_or_else(|| "—".to_string(), |t| format!("{t:.2}")),
            folder
        ));
    }
    out
}
