//! One trial of one variant: the world, the controller behind the
//! co-simulation seam, the recorder and the fall monitor on the engine, and
//! what the trace says afterwards.
//!
//! Parts, in the order the engine runs them each step: the world (plant →
//! IMUs → odometry → direct-state sensor) → controller → recorder → fall
//! monitor.

use std::path::Path;

use analysis::metrics::balance::{
    Detection, Fall, Recovery, detection, first_fall, has_fallen, recovery, rms_over_window,
};
use controllers::interface::output;

use super::recording::{BalanceRecorder, IMPACT_COLUMNS, columns};
use super::world::{BalanceBus, DirectSensor, world};
use super::{BalanceExperiment, Sensing, Variant};
use crate::RunError;
use crate::engine::{self, Flow, Now, Part, Rate};
use crate::record::{Recording, Trace};
use crate::trial::Trial;
use crate::unit::ControllerUnit;

/// The controller behind the seam: the measurement in at its sample
/// period, the outputs read every step, a communication step per physics
/// step.
struct ControllerPart<'u> {
    unit: &'u mut dyn ControllerUnit,
    sensing: &'u Sensing,
    sample_period_s: f64,
}

const SET_MEASUREMENT: usize = 0;

impl Part<BalanceBus> for ControllerPart<'_> {
    fn rates(&self) -> Vec<Rate> {
        vec![Rate::every(self.sample_period_s), Rate::EveryStep]
    }

    fn on_event(&mut self, event: usize, bus: &mut BalanceBus, now: &Now) -> Result<Flow, RunError> {
        let failed = |source| RunError::Controller { time_s: now.t_s, source };
        if event == SET_MEASUREMENT {
            let m = self.sensing.measure(bus, now)?;
            self.unit.set_measurement(&m).map_err(failed)?;
        } else {
            bus.outputs = self.unit.outputs().map_err(failed)?;
        }
        Ok(Flow::Continue)
    }

    fn advance(&mut self, _: &mut BalanceBus, now: &Now) -> Result<(), RunError> {
        self.unit.do_step(now.t_s, now.dt_s).map_err(|source| RunError::Controller { time_s: now.t_s, source })
    }
}

/// Ends the run when the robot has fallen.
struct FallMonitor {
    fall_distance_m: f64,
}

impl Part<BalanceBus> for FallMonitor {
    fn rates(&self) -> Vec<Rate> {
        vec![Rate::EveryStep]
    }

    fn on_event(&mut self, _: usize, bus: &mut BalanceBus, _: &Now) -> Result<Flow, RunError> {
        let fell = has_fallen(bus.truth.x_cm_m, bus.truth.x_zmp_m, self.fall_distance_m);
        Ok(if fell { Flow::Stop } else { Flow::Continue })
    }
}

/// One trial of one variant.
#[derive(Debug, Clone, Copy)]
pub struct BalanceTrial<'a> {
    pub experiment: &'a BalanceExperiment,
    pub variant: &'a Variant,
    pub trial: Trial,
}

/// What one trial measured.
#[derive(Debug, Clone)]
pub struct TrialOutcome {
    /// RMS of the true CM position against the desired one over the
    /// experiment's window; `None` when the robot fell.
    pub rms_m: Option<f64>,
    pub fall: Option<Fall>,
    /// Steps recorded, t = 0 included.
    pub steps: u64,
    /// Control ticks at which the MPC did not solve and PD commanded (0
    /// for the PD law).
    pub mpc_fallbacks: u32,
    /// The metric columns, and with a CSV the plotted ones too.
    pub trace: Trace,
    /// With `imu_array`: what its fault detection did.
    pub fdi: Option<FdiOutcome>,
    /// How the robot came back from the variant's first strike, if it is
    /// struck (never recovered when it fell).
    pub recovery: Option<Recovery>,
    /// With an estimator that detects impacts: its detections against the
    /// variant's strikes.
    pub detection: Option<Detection>,
    /// RMS over the RMS window of the pitch the controller measured (the
    /// body IMU's, or the array's fused and filtered one) against the
    /// body's true pitch at each of its samples, °; `None` without IMUs or
    /// when the robot fell.
    pub pitch_error_rms_deg: Option<f64>,
}

/// The RMS of the controller's pitch against the truth over `window`, one
/// value per controller sample: the body IMU's pitch is read on the sample's
/// own row, the array's on the next (its outputs follow the sample).
fn pitch_error_rms_deg(trace: &Trace, array: bool, samples_every: usize, window: [f64; 2]) -> Option<f64> {
    let (t, theta) = (trace.col("t_s"), trace.col("theta_true_deg"));
    let (pitch, lag) = if array { (trace.col("pitch_array_deg"), 1) } else { (trace.col("pitch_imu_deg"), 0) };
    let mut sum = 0.0;
    let mut n = 0usize;
    for row in (0..t.len().saturating_sub(lag)).step_by(samples_every) {
        if t[row] < window[0] - 1e-9 || t[row] > window[1] + 1e-9 {
            continue;
        }
        // θ is the paper's angle from the ground: the pitch is 90° − θ.
        let e = pitch[row + lag] - (90.0 - theta[row]);
        sum += e * e;
        n += 1;
    }
    (n > 0).then(|| (sum / n as f64).sqrt()).filter(|v| v.is_finite())
}

/// What an IMU array's fault detection did in one trial, read off the
/// controller's outputs at each of its samples.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct FdiOutcome {
    /// Samples tested (after the calibration) before the first fault, or
    /// all of them without one.
    pub healthy_samples: u64,
    /// Of those, the samples whose gyro test, and whose accelerometer test,
    /// declared a fault (false alarms; each at P_FA per sample).
    pub gyro_false_alarms: u64,
    pub accel_false_alarms: u64,
    /// The first fault on the array: its time, s, and its channel's first
    /// alarm and first exclusion after it, s after it.
    pub fault_time_s: Option<f64>,
    pub detected_after_s: Option<f64>,
    pub excluded_after_s: Option<f64>,
    /// Whether that first exclusion took only faulted axes of that channel
    /// (a dead IMU's three go at once).
    pub isolated_right: Option<bool>,
    /// Axes excluded over the trial that carried no fault.
    pub wrong_exclusions: u32,
}

/// The first fault on the array: time, whether on the gyros, and its axis's
/// bit in the measurement's order (slot by slot, x, y, z).
fn first_array_fault(v: &Variant) -> Option<(f64, bool, u32)> {
    let mut bit = 0u32;
    let mut first: Option<(f64, bool, u32)> = None;
    for m in v.array() {
        for a in 0..3 {
            if !m.axes[a] {
                continue;
            }
            for f in m.faults.iter().filter(|f| f.axis == a) {
                let gyro = f.channel == models::sensors::imu::ImuChannel::Gyro;
                if first.is_none_or(|(t, _, _)| f.from_s < t) {
                    first = Some((f.from_s, gyro, bit));
                }
            }
            bit += 1;
        }
    }
    first
}

/// Every axis bit that carries a fault, gyros and accelerometers.
fn faulted_bits(v: &Variant) -> (u32, u32) {
    let (mut gyro, mut accel, mut bit) = (0u32, 0u32, 0u32);
    for m in v.array() {
        for a in 0..3 {
            if !m.axes[a] {
                continue;
            }
            for f in m.faults.iter().filter(|f| f.axis == a) {
                match f.channel {
                    models::sensors::imu::ImuChannel::Gyro => gyro |= 1 << bit,
                    models::sensors::imu::ImuChannel::Accel => accel |= 1 << bit,
                }
            }
            bit += 1;
        }
    }
    (gyro, accel)
}

/// The FDI outcome from a trace holding [`FDI_METRIC_COLUMNS`], sampled
/// every `samples_every` rows (sample k's outputs appear on row k·n + 1).
fn fdi_outcome(v: &Variant, trace: &Trace, samples_every: usize) -> FdiOutcome {
    let col = |n: &str| trace.col(n);
    let (t, ga, aa) = (col("t_s"), col("fdi_gyro_alarm"), col("fdi_accel_alarm"));
    let (gt, gx, ax) = (col("fdi_gyro_threshold_rad2_per_s2"), col("fdi_gyro_excluded"), col("fdi_accel_excluded"));
    let fault = first_array_fault(v);
    let (faulty_gyro, faulty_accel) = faulted_bits(v);
    let mut o = FdiOutcome { fault_time_s: fault.map(|f| f.0), ..Default::default() };
    let dt = v.dt_s();
    let (mut gyro_bits, mut accel_bits) = (0u32, 0u32);
    for row in (1..t.len()).step_by(samples_every) {
        // The sample these outputs are of was taken a step earlier.
        let t_sample = t[row] - dt;
        let excluded = (gx[row] as u32, ax[row] as u32);
        let before_fault = fault.is_none_or(|(tf, _, _)| t_sample < tf - 1e-9);
        if before_fault && gt[row] > 0.0 {
            o.healthy_samples += 1;
            o.gyro_false_alarms += u64::from(ga[row] != 0.0);
            o.accel_false_alarms += u64::from(aa[row] != 0.0);
        }
        if let Some((tf, gyro, bit)) = fault
            && !before_fault
        {
            let (alarm, now, was, faulty) = if gyro {
                (ga[row], excluded.0, gyro_bits, faulty_gyro)
            } else {
                (aa[row], excluded.1, accel_bits, faulty_accel)
            };
            if o.detected_after_s.is_none() && (alarm != 0.0 || now != was) {
                o.detected_after_s = Some(t_sample - tf);
            }
            if o.excluded_after_s.is_none() && now != was {
                o.excluded_after_s = Some(t_sample - tf);
                let new = now & !was;
                o.isolated_right = Some(new & (1 << bit) != 0 && new & !faulty == 0);
            }
        }
        gyro_bits = excluded.0;
        accel_bits = excluded.1;
    }
    o.wrong_exclusions = (gyro_bits & !faulty_gyro).count_ones() + (accel_bits & !faulty_accel).count_ones();
    o
}

/// The columns [`FdiOutcome`] is read from.
const FDI_METRIC_COLUMNS: [&str; 6] = [
    "fdi_gyro_alarm",
    "fdi_accel_alarm",
    "fdi_gyro_threshold_rad2_per_s2",
    "fdi_gyro_excluded",
    "fdi_accel_excluded",
    "t_s",
];

/// What the metrics need, kept in every trial's trace.
const METRIC_COLUMNS: [&str; 4] = ["t_s", "x_cm_true_m", "x_zmp_true_m", "mpc_fallbacks"];
/// What the CM-position plot needs besides, kept when the run is recorded.
const PLOT_COLUMNS: [&str; 6] = ["t_s", "x_cm_true_m", "x_zmp_true_m", "mpc_fallbacks", "x_cm_meas_m", "x_cm_est_m"];

/// Runs one trial with `unit` as its controller, recording every step into
/// `csv` if given. The recording is flushed whatever the outcome.
pub fn run_trial(
    t: &BalanceTrial,
    unit: &mut dyn ControllerUnit,
    csv: Option<&Path>,
) -> Result<TrialOutcome, RunError> {
    run_trial_recorded(t, unit, Recording::csv(csv))
}

/// [`run_trial`], its rows going where `recording` says.
pub fn run_trial_recorded(
    t: &BalanceTrial,
    unit: &mut dyn ControllerUnit,
    recording: Recording,
) -> Result<TrialOutcome, RunError> {
    let columns = columns(t.variant);
    let array_mode = matches!(t.variant.sensing, Sensing::ImuArray { .. });
    let mut keep: Vec<&str> = if recording.writes_files() { PLOT_COLUMNS.to_vec() } else { METRIC_COLUMNS.to_vec() };
    if array_mode {
        keep.extend(FDI_METRIC_COLUMNS);
        keep.extend(["theta_true_deg", "pitch_array_deg"]);
    } else if matches!(t.variant.sensing, Sensing::ImuOdometry { .. }) {
        keep.extend(["theta_true_deg", "pitch_imu_deg"]);
    }
    let detects = columns.iter().any(|c| c == IMPACT_COLUMNS[1]) && unit.declared_outputs().has(output::IMPACT[1]);
    if detects {
        keep.push(IMPACT_COLUMNS[1]);
    }
    let mut recorder = recording.recorder(&columns, Some(&keep))?;
    super::recording::describe_mcap(&mut recorder, t.variant);
    let mut record = BalanceRecorder::new(recorder, t.variant, unit.declared_outputs());
    record.recorder.reserve((t.experiment.duration_s / t.variant.dt_s()).round() as usize + 1);
    let result = wire_and_run(t, unit, &mut record);
    let pendulum = t.variant.truth.pendulum();
    if let Some(fall) = {
        let tr = record.recorder.trace();
        first_fall(tr.col("t_s"), tr.col("x_cm_true_m"), tr.col("x_zmp_true_m"), pendulum.fall_distance_m())
    } && let Some(m) = record.recorder.mcap()
    {
        m.event(fall.time_s, &format!("fall: the CM {:.3} m from the ZMP", fall.lean_m));
    }
    record.recorder.flush()?;
    let done = result?;
    let trace = record.recorder.into_trace();
    let (time, x_cm, x_zmp) = (trace.col("t_s"), trace.col("x_cm_true_m"), trace.col("x_zmp_true_m"));
    let fall = first_fall(time, x_cm, x_zmp, pendulum.fall_distance_m());
    let rms_m = match fall {
        Some(_) => None,
        None => rms_over_window(time, x_cm, t.variant.controller.x_cm_des_m, t.experiment.rms_window_s, pendulum.dt_s),
    };
    let mpc_fallbacks = trace.col("mpc_fallbacks").last().copied().filter(|v| v.is_finite()).unwrap_or(0.0) as u32;
    let every = ((t.variant.controller_params().sample_period_s / pendulum.dt_s).round() as usize).max(1);
    // A controller FMU without the FDI or the fused pitch outputs gives no
    // figures of them.
    let declared = unit.declared_outputs();
    let fdi = (array_mode && declared.has_all(output::FDI)).then(|| fdi_outcome(t.variant, &trace, every));
    let imu_mode = t.variant.sensing != Sensing::DirectStates;
    let pitch_measured = !array_mode || declared.has(output::ARRAY_PITCH[0]);
    let pitch_error_rms_deg = (imu_mode && pitch_measured && fall.is_none())
        .then(|| pitch_error_rms_deg(&trace, array_mode, every, t.experiment.rms_window_s))
        .flatten();
    let recovery = strike_time_s(t.variant).and_then(|at| {
        let r = recovery(time, x_cm, t.variant.controller.x_cm_des_m, at, pendulum.dt_s)?;
        Some(Recovery { recovery_time_s: r.recovery_time_s.filter(|_| fall.is_none()), ..r })
    });
    let detection =
        detects.then(|| detection(&strike_times_s(t.variant), &push_times_s(t.variant), &detection_times_s(&trace)));
    Ok(TrialOutcome {
        rms_m,
        fall,
        steps: done.steps,
        mpc_fallbacks,
        trace,
        fdi,
        recovery,
        detection,
        pitch_error_rms_deg,
    })
}

/// The sample time of each detection: each new value of the controller's
/// `impact_detected_s` (−1 before the first).
fn detection_times_s(trace: &Trace) -> Vec<f64> {
    let mut last = -1.0;
    let mut times = Vec::new();
    for &v in trace.col(IMPACT_COLUMNS[1]) {
        if v >= 0.0 && v != last {
            times.push(v);
            last = v;
        }
    }
    times
}

/// The times of the variant's disturbances that `pick` takes, in order.
fn times_s(v: &Variant, pick: fn(&models::balance::Disturbance) -> Option<f64>) -> Vec<f64> {
    let Some(bear) = v.truth.bear() else { return Vec::new() };
    let mut times: Vec<f64> = bear.disturbances.iter().filter_map(pick).collect();
    times.sort_by(f64::total_cmp);
    times
}

/// When each of the variant's strikes reaches the body, in time order.
fn strike_times_s(v: &Variant) -> Vec<f64> {
    times_s(v, |d| match d {
        models::balance::Disturbance::Strike { time_s, .. } => Some(*time_s),
        _ => None,
    })
}

/// When each of the variant's pushes (impulses on the body) comes, in time
/// order.
fn push_times_s(v: &Variant) -> Vec<f64> {
    times_s(v, |d| match d {
        models::balance::Disturbance::Impulse { time_s, .. } => Some(*time_s),
        _ => None,
    })
}

/// When the variant's first strike reaches the body, if it is struck.
fn strike_time_s(v: &Variant) -> Option<f64> {
    v.truth.bear()?.disturbances.iter().find_map(|d| match d {
        models::balance::Disturbance::Strike { time_s, .. } => Some(*time_s),
        _ => None,
    })
}

fn wire_and_run(
    t: &BalanceTrial,
    unit: &mut dyn ControllerUnit,
    record: &mut BalanceRecorder,
) -> Result<engine::Finished, RunError> {
    let v = t.variant;
    let (mut world, bus) = world(v, t.trial, DirectSensor::AsSensed)?;
    let mut controller =
        ControllerPart { unit, sensing: &v.sensing, sample_period_s: v.controller_params().sample_period_s };
    let mut monitor = FallMonitor { fall_distance_m: v.truth.pendulum().fall_distance_m() };
    let mut parts: Vec<&mut dyn Part<BalanceBus>> = world.iter_mut().map(|p| p as &mut dyn Part<BalanceBus>).collect();
    parts.push(&mut controller);
    parts.push(record);
    parts.push(&mut monitor);
    let dt = v.dt_s();
    let steps = (t.experiment.duration_s / dt).round() as u64;
    engine::run(parts, bus, dt, steps)
}
