//! A balance experiment: a plant (the paper's linear or nonlinear pendulum,
//! or the BEAR in Rapier), its sensors, and a controller behind the
//! co-simulation seam, stepped by the engine.
//!
//! Parts, in the order the engine runs them each step:
//! plant → body IMU → odometry → direct-state sensor → controller →
//! recorder → fall monitor.

use std::path::{Path, PathBuf};

use analysis::metrics::balance::{Fall, first_fall, has_fallen, rms_over_window};
use controllers::{ControllerOutputs, ControllerParams, ImuOdometryMeasurement, MeasurementMode, StateMeasurement};
use models::balance::{BalancePlant, BearBody, BearPlant, LinearPlant, NonlinearPendulum, PitchReadout};
use models::sensors::{DirectStateMeasurement, DirectStateSensor, OdometryReading, TreadOdometry};
use models::{BalanceState, BearParams, PendulumParams};
use rand_chacha::ChaCha8Rng;

use super::MountedImu;
use crate::RunError;
use crate::engine::{self, Flow, Now, Part, Rate};
use crate::parts::imu::{CarriesImus, ImuPart, Mounts};
use crate::record::{Recordable, Recorder, RecorderPart, Trace};
use crate::trial::{Stream, Trial};
use crate::unit::ControllerUnit;

/// A balance experiment: variants of one configuration, each run over seeded
/// trials.
#[derive(Debug, Clone)]
pub struct BalanceExperiment {
    pub duration_s: f64,
    /// Trials per variant for a comparison.
    pub trials: u32,
    /// The RMS window `[start, end]`, s (the paper's [5, 100] s).
    pub rms_window_s: [f64; 2],
    pub variants: Variants,
}

/// The configurations an experiment runs.
#[derive(Debug, Clone)]
pub enum Variants {
    /// A scenario without `[[variants]]`: one configuration, recorded
    /// straight into the run folder.
    Single(Box<Variant>),
    /// Named variants, each recorded into a folder of its own.
    Declared(Vec<Variant>),
}

impl Variants {
    pub fn as_slice(&self) -> &[Variant] {
        match self {
            Variants::Single(v) => std::slice::from_ref(v),
            Variants::Declared(v) => v,
        }
    }

    pub fn get(&self, name: &str) -> Option<&Variant> {
        self.as_slice().iter().find(|v| v.name == name)
    }

    pub fn names(&self) -> Vec<&str> {
        self.as_slice().iter().map(|v| v.name.as_str()).collect()
    }
}

/// Which plant plays the truth.
// One per variant, built once and never moved in a loop: the size of the
// Rapier variant costs nothing worth a box.
#[allow(clippy::large_enum_variant)]
#[derive(Debug, Clone)]
pub enum Truth {
    /// The linear 3-state plant of Eq. 12.
    Linear(PendulumParams),
    /// The appendix's `pendsim` (Eq. 16–23).
    Nonlinear(PendulumParams),
    /// The BEAR body on a tracked base in Rapier. With IMUs, the controller
    /// measures with the first one's pitch and the tread odometry
    /// (`imu_odometry`) instead of the direct-state sensor; every IMU is
    /// simulated and, with more than one, recorded.
    Rapier { bear: BearParams, imus: Vec<MountedImu<BearBody>> },
}

impl Truth {
    pub fn name(&self) -> &'static str {
        match self {
            Truth::Linear(_) => "linear",
            Truth::Nonlinear(_) => "nonlinear",
            Truth::Rapier { .. } => "rapier",
        }
    }

    pub fn pendulum(&self) -> &PendulumParams {
        match self {
            Truth::Linear(p) | Truth::Nonlinear(p) => p,
            Truth::Rapier { bear, .. } => &bear.pendulum,
        }
    }

    /// The IMUs on the BEAR, in the order declared (none on an analytic
    /// plant).
    pub fn imus(&self) -> &[MountedImu<BearBody>] {
        match self {
            Truth::Rapier { imus, .. } => imus,
            _ => &[],
        }
    }

    /// The IMU the controller measures with.
    pub fn body_imu(&self) -> Option<&MountedImu<BearBody>> {
        self.imus().first()
    }

    pub fn measurement_mode(&self) -> MeasurementMode {
        match self.body_imu() {
            Some(_) => MeasurementMode::ImuOdometry,
            None => MeasurementMode::DirectStates,
        }
    }
}

/// One fully resolved configuration: a plant, its sensors, a controller.
#[derive(Debug, Clone)]
pub struct Variant {
    pub name: String,
    pub description: Option<String>,
    /// The source paper's figure for this configuration, m.
    pub paper_rms_m: Option<f64>,
    pub truth: Truth,
    pub initial_state: BalanceState,
    /// The paper's direct-state sensor (its `measure_velocity` also tells
    /// the controller which channels it gets).
    pub sensor: DirectStateSensor,
    /// Tread odometry, recorded beside the states.
    pub odometry: TreadOdometry,
    pub odometry_sample_period_s: f64,
    /// The controller's own parameters; see [`Variant::controller_params`].
    pub controller: ControllerParams,
    /// Run the controller from this FMU instead of in process.
    pub controller_fmu: Option<PathBuf>,
}

impl Variant {
    /// The parameters the controller runs with: its own, with the derived
    /// ones (link, measurement mode, measured channels) set from the plant
    /// and the sensor, so that they cannot disagree.
    pub fn controller_params(&self) -> ControllerParams {
        ControllerParams {
            link_length_m: self.truth.pendulum().link_length_m,
            measurement_mode: self.truth.measurement_mode(),
            measure_velocity: self.sensor.measure_velocity,
            ..self.controller
        }
    }

    pub fn dt_s(&self) -> f64 {
        self.truth.pendulum().dt_s
    }
}

/// The CSV header of a balance run with at most one IMU; an array's
/// columns follow ([`columns`]).
pub const COLUMNS: [&str; 26] = [
    "t_s",
    "x_cm_true_m",
    "x_cm_dot_true_m_per_s",
    "x_zmp_true_m",
    "x_zmp_dot_true_m_per_s",
    "theta_true_deg",
    "x_cm_meas_m",
    "x_cm_dot_meas_m_per_s",
    "x_zmp_meas_m",
    "x_cm_est_m",
    "x_cm_dot_est_m_per_s",
    "x_zmp_est_m",
    "u_m_per_s",
    "x_zmp_des_m",
    "innovation_x_cm_m",
    "innovation_x_cm_dot_m_per_s",
    "innovation_x_zmp_m",
    "nis",
    "odometry_position_m",
    "odometry_speed_m_per_s",
    "contact_force_n",
    "pitch_imu_deg",
    "pitch_rate_imu_deg_per_s",
    "mpc_status",
    "mpc_iterations",
    "mpc_fallbacks",
];

/// The CSV header of a run of `v`: [`COLUMNS`], then, with more than one
/// IMU, each IMU's measured axes, `<name>_gyro_<axis>_deg_per_s` and
/// `<name>_accel_<axis>_m_per_s2`.
pub fn columns(v: &Variant) -> Vec<String> {
    let mut c: Vec<String> = COLUMNS.iter().map(|s| s.to_string()).collect();
    for (name, axis) in array_cells(v.truth.imus()) {
        c.push(format!("{name}_gyro_{axis}_deg_per_s"));
    }
    for (name, axis) in array_cells(v.truth.imus()) {
        c.push(format!("{name}_accel_{axis}_m_per_s2"));
    }
    c
}

/// `(IMU name, axis)` of every recorded array cell, in column order.
fn array_cells(imus: &[MountedImu<BearBody>]) -> Vec<(&str, &'static str)> {
    if imus.len() < 2 {
        return Vec::new();
    }
    imus.iter()
        .flat_map(|m| ["x", "y", "z"].into_iter().zip(m.axes).filter(|(_, on)| *on).map(|(a, _)| (m.name.as_str(), a)))
        .collect()
}

/// What the metrics need, kept in every trial's trace.
const METRIC_COLUMNS: [&str; 4] = ["t_s", "x_cm_true_m", "x_zmp_true_m", "mpc_fallbacks"];
/// What the CM-position plot needs besides, kept when the run is recorded.
const PLOT_COLUMNS: [&str; 6] = ["t_s", "x_cm_true_m", "x_zmp_true_m", "mpc_fallbacks", "x_cm_meas_m", "x_cm_est_m"];

/// The signals the parts exchange.
pub struct BalanceBus {
    now: Now,
    pub truth: BalanceState,
    pub zmp_speed_m_per_s: f64,
    pub theta_rad: f64,
    /// Force of a striking object on the body during the last step, N.
    pub contact_force_n: f64,
    /// The body's and the base's motion, and the body IMU's reading.
    pub mounts: Mounts<BearBody>,
    /// How the body IMU's tilt reads as the body's pitch.
    pitch_readout: Option<PitchReadout>,
    pub odometry: OdometryReading,
    /// The direct-state sensor's latest sample (held between samples).
    pub direct: Option<DirectStateMeasurement>,
    pub outputs: ControllerOutputs,
    /// `(IMU index, axis index)` of each recorded array cell, in column
    /// order (the gyros', then the same again for the accelerometers).
    array_cells: Vec<(usize, usize)>,
}

impl BalanceBus {
    /// The body IMU's latest pitch and pitch rate, rad and rad/s.
    pub fn imu_pitch(&self) -> Option<(f64, f64)> {
        let (s, r) = (self.mounts.reading(0).sample?, self.pitch_readout?);
        Some((r.pitch_rad(s.tilt_rad), r.pitch_rate_rad_per_s(s.gyro_rad_per_s[2])))
    }
}

impl CarriesImus for BalanceBus {
    type Body = BearBody;
    fn mounts(&mut self) -> &mut Mounts<BearBody> {
        &mut self.mounts
    }
}

impl Recordable for BalanceBus {
    fn row(&self, out: &mut [Option<f64>]) {
        let (m, o) = (self.direct, &self.outputs);
        let pitch = self.imu_pitch();
        let values = [
            Some(self.now.t_s),
            Some(self.truth.x_cm_m),
            Some(self.truth.x_cm_dot_m_per_s),
            Some(self.truth.x_zmp_m),
            Some(self.zmp_speed_m_per_s),
            Some(self.theta_rad.to_degrees()),
            // The IMU mode's measurement is the pitch and the odometry; the
            // controller alone turns them into states.
            m.map(|m| m.x_cm_m),
            m.and_then(|m| m.x_cm_dot_m_per_s),
            m.map(|m| m.x_zmp_m),
            Some(o.x_hat[0]),
            Some(o.x_hat[1]),
            Some(o.x_hat[2]),
            Some(o.u_m_per_s),
            Some(o.x_zmp_des_m),
            Some(o.innovation[0]),
            Some(o.innovation[1]),
            Some(o.innovation[2]),
            Some(o.nis),
            Some(self.odometry.position_m),
            Some(self.odometry.speed_m_per_s),
            Some(self.contact_force_n),
            pitch.map(|p| p.0.to_degrees()),
            pitch.map(|p| p.1.to_degrees()),
            // No MPC, no MPC columns.
            (o.mpc_status >= 0.0).then_some(o.mpc_status),
            (o.mpc_status >= 0.0).then_some(o.mpc_iterations),
            (o.mpc_status >= 0.0).then_some(o.mpc_fallbacks),
        ];
        out[..values.len()].copy_from_slice(&values);
        let n = self.array_cells.len();
        for (k, &(imu, axis)) in self.array_cells.iter().enumerate() {
            let s = self.mounts.reading(imu).sample;
            out[values.len() + k] = s.map(|s| s.gyro_rad_per_s[axis].to_degrees());
            out[values.len() + n + k] = s.map(|s| s.accel_m_per_s2[axis]);
        }
    }
}

/// The truth, analytic or Rapier.
enum PlantBox {
    Analytic(Box<dyn BalancePlant>),
    Rapier(Box<BearPlant>),
}

/// The plant: publishes its state at each step, steps with the controller's
/// command.
struct PlantPart {
    plant: PlantBox,
    /// The bodies whose motion an IMU needs.
    carries: Vec<BearBody>,
}

impl PlantPart {
    fn new(truth: &Truth, x0: BalanceState) -> Result<Self, RunError> {
        Ok(match truth {
            Truth::Linear(p) => {
                Self { plant: PlantBox::Analytic(Box::new(LinearPlant::new(*p, x0)?)), carries: Vec::new() }
            }
            Truth::Nonlinear(p) => {
                Self { plant: PlantBox::Analytic(Box::new(NonlinearPendulum::new(*p, x0)?)), carries: Vec::new() }
            }
            Truth::Rapier { bear, imus } => {
                let mut carries: Vec<BearBody> = Vec::new();
                for m in imus {
                    if !carries.contains(&m.body) {
                        carries.push(m.body);
                    }
                }
                Self { plant: PlantBox::Rapier(Box::new(BearPlant::new(bear.clone(), x0)?)), carries }
            }
        })
    }

    fn plant(&self) -> &dyn BalancePlant {
        match &self.plant {
            PlantBox::Analytic(p) => p.as_ref(),
            PlantBox::Rapier(p) => p.as_ref(),
        }
    }

    fn publish_motion(&self, bus: &mut BalanceBus) {
        if let PlantBox::Rapier(bear) = &self.plant {
            for &body in &self.carries {
                bus.mounts.set_motion(body, bear.motion(body));
            }
        }
    }
}

impl Part<BalanceBus> for PlantPart {
    fn rates(&self) -> Vec<Rate> {
        vec![Rate::EveryStep]
    }

    fn on_event(&mut self, _: usize, bus: &mut BalanceBus, now: &Now) -> Result<Flow, RunError> {
        let p = self.plant();
        let truth = p.state();
        if !truth.is_finite() {
            return Err(RunError::Unstable { time_s: now.t_s });
        }
        bus.now = *now;
        bus.truth = truth;
        bus.zmp_speed_m_per_s = p.zmp_speed_m_per_s();
        bus.theta_rad = p.theta_rad();
        bus.contact_force_n = match &self.plant {
            PlantBox::Analytic(_) => 0.0,
            PlantBox::Rapier(b) => b.contact_force_n(),
        };
        Ok(Flow::Continue)
    }

    fn advance(&mut self, bus: &mut BalanceBus, _: &Now) -> Result<(), RunError> {
        let u = bus.outputs.u_m_per_s;
        match &mut self.plant {
            PlantBox::Analytic(p) => p.step(u),
            PlantBox::Rapier(p) => p.step(u),
        }
        self.publish_motion(bus);
        Ok(())
    }
}

/// Tread odometry at its own period.
struct OdometryPart {
    model: TreadOdometry,
    period_s: f64,
    rng: ChaCha8Rng,
}

impl Part<BalanceBus> for OdometryPart {
    fn rates(&self) -> Vec<Rate> {
        vec![Rate::every(self.period_s)]
    }

    fn on_event(&mut self, _: usize, bus: &mut BalanceBus, _: &Now) -> Result<Flow, RunError> {
        bus.odometry = self.model.sample(bus.truth.x_zmp_m, bus.zmp_speed_m_per_s, &mut self.rng);
        Ok(Flow::Continue)
    }
}

/// The paper's direct-state sensor, at the controller's sample period.
struct DirectSensorPart {
    sensor: DirectStateSensor,
    period_s: f64,
    rng: ChaCha8Rng,
}

impl Part<BalanceBus> for DirectSensorPart {
    fn rates(&self) -> Vec<Rate> {
        vec![Rate::every(self.period_s)]
    }

    fn on_event(&mut self, _: usize, bus: &mut BalanceBus, now: &Now) -> Result<Flow, RunError> {
        bus.direct = Some(self.sensor.sample(&bus.truth, now.t_s, &mut self.rng));
        Ok(Flow::Continue)
    }
}

/// The controller behind the seam: the measurement in at its sample
/// period, the outputs read every step, a communication step per physics
/// step.
struct ControllerPart<'u> {
    unit: &'u mut dyn ControllerUnit,
    mode: MeasurementMode,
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
            match self.mode {
                MeasurementMode::DirectStates => {
                    let y = bus.direct.ok_or(RunError::NoMeasurement { time_s: now.t_s, what: "direct-state" })?;
                    // An unmeasured velocity reaches the controller as 0; its
                    // channel set (measure_velocity) ignores it.
                    let y = StateMeasurement::new(y.x_cm_m, y.x_cm_dot_m_per_s.unwrap_or(0.0), y.x_zmp_m);
                    self.unit.set_measurement(&y).map_err(failed)?;
                }
                MeasurementMode::ImuOdometry => {
                    let (pitch_rad, pitch_rate_rad_per_s) =
                        bus.imu_pitch().ok_or(RunError::NoMeasurement { time_s: now.t_s, what: "body IMU" })?;
                    let m = ImuOdometryMeasurement {
                        pitch_rad,
                        pitch_rate_rad_per_s,
                        tread_position_m: bus.odometry.position_m,
                        tread_speed_m_per_s: bus.odometry.speed_m_per_s,
                    };
                    self.unit.set_imu_odometry(&m).map_err(failed)?;
                }
            }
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
}

/// Runs one trial with `unit` as its controller, recording every step into
/// `csv` if given. The recording is flushed whatever the outcome.
pub fn run_trial(
    t: &BalanceTrial,
    unit: &mut dyn ControllerUnit,
    csv: Option<&Path>,
) -> Result<TrialOutcome, RunError> {
    let columns = columns(t.variant);
    let recorder = match csv {
        Some(path) => Recorder::new(&columns, Some(&PLOT_COLUMNS)).with_csv(path)?,
        None => Recorder::new(&columns, Some(&METRIC_COLUMNS)),
    };
    let mut record = RecorderPart { recorder, rate: Rate::EveryStep };
    record.recorder.reserve((t.experiment.duration_s / t.variant.dt_s()).round() as usize + 1);
    let result = wire_and_run(t, unit, &mut record);
    record.recorder.flush()?;
    let done = result?;
    let trace = record.recorder.into_trace();
    let pendulum = t.variant.truth.pendulum();
    let (time, x_cm, x_zmp) = (trace.col("t_s"), trace.col("x_cm_true_m"), trace.col("x_zmp_true_m"));
    let fall = first_fall(time, x_cm, x_zmp, pendulum.fall_distance_m());
    let rms_m = match fall {
        Some(_) => None,
        None => rms_over_window(time, x_cm, t.variant.controller.x_cm_des_m, t.experiment.rms_window_s, pendulum.dt_s),
    };
    let mpc_fallbacks = trace.col("mpc_fallbacks").last().copied().filter(|v| v.is_finite()).unwrap_or(0.0) as u32;
    Ok(TrialOutcome { rms_m, fall, steps: done.steps, mpc_fallbacks, trace })
}

fn wire_and_run(
    t: &BalanceTrial,
    unit: &mut dyn ControllerUnit,
    record: &mut RecorderPart,
) -> Result<engine::Finished, RunError> {
    let v = t.variant;
    let pendulum = *v.truth.pendulum();
    let dt = pendulum.dt_s;
    let params = v.controller_params();
    let mut plant = PlantPart::new(&v.truth, v.initial_state)?;
    let mut bus = BalanceBus {
        now: Now { step: 0, t_s: 0.0, dt_s: dt },
        truth: v.initial_state,
        zmp_speed_m_per_s: 0.0,
        theta_rad: 0.0,
        contact_force_n: 0.0,
        mounts: Mounts::new(v.truth.imus().len()),
        pitch_readout: None,
        odometry: OdometryReading::default(),
        direct: None,
        outputs: ControllerOutputs::default(),
        array_cells: Vec::new(),
    };
    plant.publish_motion(&mut bus);
    let mut imus = Vec::new();
    if let Truth::Rapier { bear, imus: mounted } = &v.truth {
        if let Some(m) = mounted.first() {
            bus.pitch_readout = Some(PitchReadout::new(m.config.mount.orientation.body_from_sensor()?)?);
        }
        let gravity = [0.0, -bear.pendulum.gravity_m_per_s2, 0.0];
        for (n, m) in mounted.iter().enumerate() {
            let k = n as u32;
            let part = ImuPart::new(n, m.body, m.config, gravity, t.trial.rng(Stream::Imu(k)))?
                .with_faults(&m.faults, t.trial.rng(Stream::ImuFault(k)))?;
            imus.push(part);
        }
        if mounted.len() > 1 {
            bus.array_cells = mounted
                .iter()
                .enumerate()
                .flat_map(|(n, m)| (0..3).filter(|&a| m.axes[a]).map(move |a| (n, a)))
                .collect();
        }
    }
    let mut odometry =
        OdometryPart { model: v.odometry, period_s: v.odometry_sample_period_s, rng: t.trial.rng(Stream::Odometry) };
    let mut direct = (params.measurement_mode == MeasurementMode::DirectStates).then(|| DirectSensorPart {
        sensor: v.sensor.clone(),
        period_s: params.sample_period_s,
        rng: t.trial.rng(Stream::StateSensor),
    });
    let mut controller =
        ControllerPart { unit, mode: params.measurement_mode, sample_period_s: params.sample_period_s };
    let mut monitor = FallMonitor { fall_distance_m: pendulum.fall_distance_m() };
    let mut parts: Vec<&mut dyn Part<BalanceBus>> = vec![&mut plant];
    for i in imus.iter_mut() {
        parts.push(i);
    }
    parts.push(&mut odometry);
    if let Some(d) = direct.as_mut() {
        parts.push(d);
    }
    parts.push(&mut controller);
    parts.push(record);
    parts.push(&mut monitor);
    let steps = (t.experiment.duration_s / dt).round() as u64;
    engine::run(&mut parts, &mut bus, dt, steps)
}
