//! A balance experiment: a plant (the paper's linear or nonlinear pendulum,
//! or the BEAR in Rapier), its sensors, and a controller behind the
//! co-simulation seam, stepped by the engine.
//!
//! Parts, in the order the engine runs them each step:
//! plant → body IMU → odometry → direct-state sensor → controller →
//! recorder → fall monitor.

use std::path::{Path, PathBuf};

use analysis::metrics::balance::{Fall, first_fall, has_fallen, rms_over_window};
use controllers::interface::{OutputSet, output};
use controllers::{
    ControllerOutputs, ControllerParams, ImuArrayMeasurement, ImuOdometryMeasurement, MAX_TRIADS, MeasurementMode,
    StateMeasurement,
};
use models::balance::{BalancePlant, BearBody, BearChain, BearPlant, LinearPlant, NonlinearPendulum, PitchReadout};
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
    ///
    /// With a non-empty `array`, the controller instead measures with the
    /// raw readings of those IMUs (indices of `imus`, slot by slot:
    /// `imu_array`) and fuses them itself.
    Rapier { bear: BearParams, imus: Vec<MountedImu<BearBody>>, array: Vec<usize> },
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

    /// The IMUs the controller fuses in `imu_array` mode, in slot order.
    pub fn array(&self) -> Vec<&MountedImu<BearBody>> {
        match self {
            Truth::Rapier { imus, array, .. } => array.iter().map(|&i| &imus[i]).collect(),
            _ => Vec::new(),
        }
    }

    pub fn measurement_mode(&self) -> MeasurementMode {
        match self {
            Truth::Rapier { array, .. } if !array.is_empty() => MeasurementMode::ImuArray,
            _ if self.body_imu().is_some() => MeasurementMode::ImuOdometry,
            _ => MeasurementMode::DirectStates,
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
    /// `[controller.fmu_parameters]`: the FMU's own parameters, by name.
    pub fmu_parameters: Vec<crate::unit::fmu_parameters::FmuParameter>,
}

impl Variant {
    /// The parameters the controller runs with: its own, with the derived
    /// ones (link, measurement mode, measured channels) set from the plant
    /// and the sensor, so that they cannot disagree.
    pub fn controller_params(&self) -> ControllerParams {
        let mut p = ControllerParams {
            link_length_m: self.truth.pendulum().link_length_m,
            measurement_mode: self.truth.measurement_mode(),
            measure_velocity: self.sensor.measure_velocity,
            ..self.controller
        };
        set_array_params(&self.truth.array(), self.truth.pendulum().gravity_m_per_s2, &mut p);
        p
    }

    pub fn dt_s(&self) -> f64 {
        self.truth.pendulum().dt_s
    }
}

/// Sets the `array_*` parameters of `p` from the IMUs an `imu_array`
/// controller fuses, in slot order (nothing when there are none): the controller is told the layout,
/// noise and filter it is given, so that they cannot disagree.
pub fn set_array_params(array: &[&MountedImu<BearBody>], gravity_m_per_s2: f64, p: &mut ControllerParams) {
    // The array's mounts and noise are the IMUs': the controller is told
    // the layout it is given.
    if let Some(first) = array.first() {
        for (k, m) in array.iter().enumerate() {
            let q = m.config.mount.orientation.body_from_sensor().unwrap_or_default();
            p.set_array_slot(k, [q.w, q.x, q.y, q.z], m.axes);
        }
        let c = &first.config;
        // An ideal sensor's σ is 0, which no weight or χ² threshold takes:
        // a floor far below any real sensor's.
        let per_sample =
            |a: &models::sensors::imu::AxisErrors| (a.white_noise_density / c.sample_period_s.sqrt()).max(1e-12);
        let (g, a) = (&c.errors.gyro.axes, &c.errors.accel.axes);
        [p.array_gyro_sigma_x_rad_per_s, p.array_gyro_sigma_y_rad_per_s, p.array_gyro_sigma_z_rad_per_s] =
            [per_sample(&g[0]), per_sample(&g[1]), per_sample(&g[2])];
        [p.array_accel_sigma_x_m_per_s2, p.array_accel_sigma_y_m_per_s2, p.array_accel_sigma_z_m_per_s2] =
            [per_sample(&a[0]), per_sample(&a[1]), per_sample(&a[2])];
        p.array_tilt_gain_per_s = c.filter.correction_gain_per_s;
        p.array_tilt_max_correction_deg_per_s = c.filter.max_correction_deg_per_s;
        p.array_tilt_accel_trust_fraction = c.filter.accel_trust_fraction;
        p.array_gravity_m_per_s2 = gravity_m_per_s2;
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
    if v.truth.measurement_mode() == MeasurementMode::ImuArray {
        c.extend(ARRAY_COLUMNS.iter().map(|s| s.to_string()));
        if v.controller.fdi_noise_window_s > 0.0 {
            let names: Vec<&str> = v.truth.array().iter().map(|m| m.name.as_str()).collect();
            c.extend(names.iter().map(|n| format!("{n}_gyro_sigma_est_deg_per_s")));
            c.extend(names.iter().map(|n| format!("{n}_accel_sigma_est_m_per_s2")));
        }
    }
    for (name, axis) in array_cells(v.truth.imus()) {
        c.push(format!("{name}_gyro_{axis}_deg_per_s"));
    }
    for (name, axis) in array_cells(v.truth.imus()) {
        c.push(format!("{name}_accel_{axis}_m_per_s2"));
    }
    c
}

/// The columns of `imu_array` mode, after [`COLUMNS`]: the controller's
/// fused pitch and its fault detection (`controllers::array`).
pub const ARRAY_COLUMNS: [&str; 10] = [
    "pitch_array_deg",
    "pitch_rate_array_deg_per_s",
    "fdi_gyro_statistic_rad2_per_s2",
    "fdi_gyro_threshold_rad2_per_s2",
    "fdi_accel_statistic_m2_per_s4",
    "fdi_accel_threshold_m2_per_s4",
    "fdi_gyro_alarm",
    "fdi_accel_alarm",
    "fdi_gyro_excluded",
    "fdi_accel_excluded",
];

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
    /// Whether the controller fuses an array ([`ARRAY_COLUMNS`] recorded).
    array_mode: bool,
    /// With a live noise estimate, the array's IMUs, whose estimates follow.
    sigma_columns: usize,
    /// The controller's outputs there are: the others' cells stay empty.
    declared: OutputSet,
}

impl BalanceBus {
    /// The body IMU's latest pitch and pitch rate, rad and rad/s.
    pub fn imu_pitch(&self) -> Option<(f64, f64)> {
        // The readout first: without a body IMU there is no reading 0.
        let r = self.pitch_readout?;
        let s = self.mounts.reading(0).sample?;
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
    fn row(&self, cells: &mut [Option<f64>]) {
        let (m, o) = (self.direct, &self.outputs);
        let pitch = self.imu_pitch();
        // A controller FMU's output that is not there is not a 0.
        let out = |i: usize, v: f64| self.declared.has(i).then_some(v);
        let mpc = |i: usize, v: f64| (o.mpc_status >= 0.0 && self.declared.has(i)).then_some(v);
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
            out(output::X_CM_EST, o.x_hat[0]),
            out(output::X_CM_DOT_EST, o.x_hat[1]),
            out(output::X_ZMP_EST, o.x_hat[2]),
            Some(o.u_m_per_s),
            out(output::X_ZMP_DES, o.x_zmp_des_m),
            out(output::INNOVATION[0], o.innovation[0]),
            out(output::INNOVATION[1], o.innovation[1]),
            out(output::INNOVATION[2], o.innovation[2]),
            out(output::NIS, o.nis),
            Some(self.odometry.position_m),
            Some(self.odometry.speed_m_per_s),
            Some(self.contact_force_n),
            pitch.map(|p| p.0.to_degrees()),
            pitch.map(|p| p.1.to_degrees()),
            // No MPC, no MPC columns.
            mpc(output::MPC[0], o.mpc_status),
            mpc(output::MPC[1], o.mpc_iterations),
            mpc(output::MPC[2], o.mpc_fallbacks),
        ];
        cells[..values.len()].copy_from_slice(&values);
        let mut at = values.len();
        // The controller publishes sample k's pitch and test from the step
        // after t_k (no direct feedthrough): at t = 0 it has taken none.
        if self.array_mode && self.now.step > 0 {
            let a = &o.array;
            let fdi = [
                a.pitch_rad.to_degrees(),
                a.pitch_rate_rad_per_s.to_degrees(),
                a.gyro_statistic,
                a.gyro_threshold,
                a.accel_statistic,
                a.accel_threshold,
                f64::from(u8::from(a.gyro_alarm)),
                f64::from(u8::from(a.accel_alarm)),
                f64::from(a.gyro_excluded),
                f64::from(a.accel_excluded),
            ];
            // ARRAY_COLUMNS are the array's outputs in OUTPUTS' order.
            let first = output::ARRAY_PITCH[0];
            for (k, (cell, v)) in cells[at..at + fdi.len()].iter_mut().zip(fdi).enumerate() {
                *cell = out(first + k, v);
            }
        }
        if self.array_mode {
            at += ARRAY_COLUMNS.len();
        }
        let n = self.sigma_columns;
        for k in 0..n {
            let recorded = self.now.step > 0;
            let (g, a) = (output::SIGMA_EST.start + k, output::SIGMA_EST.start + MAX_TRIADS + k);
            cells[at + k] = out(g, o.array.gyro_sigma_est[k].to_degrees()).filter(|_| recorded);
            cells[at + n + k] = out(a, o.array.accel_sigma_est[k]).filter(|_| recorded);
        }
        at += 2 * n;
        let n = self.array_cells.len();
        for (k, &(imu, axis)) in self.array_cells.iter().enumerate() {
            let s = self.mounts.reading(imu).sample;
            cells[at + k] = s.map(|s| s.gyro_rad_per_s[axis].to_degrees());
            cells[at + n + k] = s.map(|s| s.accel_m_per_s2[axis]);
        }
    }
}

/// The truth, analytic or Rapier.
enum PlantBox {
    Analytic(Box<dyn BalancePlant>),
    /// With the chain's coordinates since the last step: read from the
    /// multibody once per step, however many readouts take them.
    Rapier(Box<BearPlant>, BearChain),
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
        let analytic = |p: Box<dyn BalancePlant>| Self { plant: PlantBox::Analytic(p), carries: Vec::new() };
        Ok(match truth {
            Truth::Linear(p) => analytic(Box::new(LinearPlant::new(*p, x0)?)),
            Truth::Nonlinear(p) => analytic(Box::new(NonlinearPendulum::new(*p, x0)?)),
            Truth::Rapier { bear, imus, .. } => {
                let mut carries: Vec<BearBody> = Vec::new();
                for m in imus {
                    if !carries.contains(&m.body) {
                        carries.push(m.body);
                    }
                }
                let plant = Box::new(BearPlant::new(bear.clone(), x0)?);
                let chain = plant.chain();
                Self { plant: PlantBox::Rapier(plant, chain), carries }
            }
        })
    }

    fn publish_motion(&self, bus: &mut BalanceBus) {
        if let PlantBox::Rapier(_, chain) = &self.plant {
            for &body in &self.carries {
                bus.mounts.set_motion(body, chain.motion(body));
            }
        }
    }
}

impl Part<BalanceBus> for PlantPart {
    fn rates(&self) -> Vec<Rate> {
        vec![Rate::EveryStep]
    }

    fn on_event(&mut self, _: usize, bus: &mut BalanceBus, now: &Now) -> Result<Flow, RunError> {
        let (truth, zmp_speed_m_per_s, theta_rad, contact_force_n) = match &self.plant {
            PlantBox::Analytic(p) => (p.state(), p.zmp_speed_m_per_s(), p.theta_rad(), 0.0),
            PlantBox::Rapier(p, c) => (c.state(), c.base_speed_m_per_s, c.theta_rad(), p.contact_force_n()),
        };
        if !truth.is_finite() {
            return Err(RunError::Unstable { time_s: now.t_s });
        }
        bus.now = *now;
        bus.truth = truth;
        bus.zmp_speed_m_per_s = zmp_speed_m_per_s;
        bus.theta_rad = theta_rad;
        bus.contact_force_n = contact_force_n;
        Ok(Flow::Continue)
    }

    fn advance(&mut self, bus: &mut BalanceBus, _: &Now) -> Result<(), RunError> {
        let u = bus.outputs.u_m_per_s;
        match &mut self.plant {
            PlantBox::Analytic(p) => p.step(u),
            PlantBox::Rapier(p, chain) => {
                p.step(u);
                *chain = p.chain();
            }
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
    /// With `imu_array`: the IMUs of the array, in slot order.
    array: Vec<usize>,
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
                MeasurementMode::ImuArray => {
                    let mut m = ImuArrayMeasurement {
                        tread_position_m: bus.odometry.position_m,
                        tread_speed_m_per_s: bus.odometry.speed_m_per_s,
                        ..Default::default()
                    };
                    for (k, &i) in self.array.iter().enumerate() {
                        let s = bus
                            .mounts
                            .reading(i)
                            .sample
                            .ok_or(RunError::NoMeasurement { time_s: now.t_s, what: "array IMU" })?;
                        m.gyro_rad_per_s[k] = s.gyro_rad_per_s;
                        m.accel_m_per_s2[k] = s.accel_m_per_s2;
                    }
                    self.unit.set_imu_array(&m).map_err(failed)?;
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
    /// With `imu_array`: what its fault detection did.
    pub fdi: Option<FdiOutcome>,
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
    for m in v.truth.array() {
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
    for m in v.truth.array() {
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

/// Runs one trial with `unit` as its controller, recording every step into
/// `csv` if given. The recording is flushed whatever the outcome.
pub fn run_trial(
    t: &BalanceTrial,
    unit: &mut dyn ControllerUnit,
    csv: Option<&Path>,
) -> Result<TrialOutcome, RunError> {
    let columns = columns(t.variant);
    let array_mode = t.variant.truth.measurement_mode() == MeasurementMode::ImuArray;
    let mut keep: Vec<&str> = if csv.is_some() { PLOT_COLUMNS.to_vec() } else { METRIC_COLUMNS.to_vec() };
    if array_mode {
        keep.extend(FDI_METRIC_COLUMNS);
        keep.extend(["theta_true_deg", "pitch_array_deg"]);
    } else if t.variant.truth.measurement_mode() == MeasurementMode::ImuOdometry {
        keep.extend(["theta_true_deg", "pitch_imu_deg"]);
    }
    let recorder = match csv {
        Some(path) => Recorder::new(&columns, Some(&keep)).with_csv(path)?,
        None => Recorder::new(&columns, Some(&keep)),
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
    let every = ((t.variant.controller_params().sample_period_s / pendulum.dt_s).round() as usize).max(1);
    // A controller FMU without the FDI or the fused pitch outputs gives no
    // figures of them.
    let declared = unit.declared_outputs();
    let fdi = (array_mode && declared.has_all(output::FDI)).then(|| fdi_outcome(t.variant, &trace, every));
    let imu_mode = t.variant.truth.measurement_mode() != MeasurementMode::DirectStates;
    let pitch_measured = !array_mode || declared.has(output::ARRAY_PITCH[0]);
    let pitch_error_rms_deg = (imu_mode && pitch_measured && fall.is_none())
        .then(|| pitch_error_rms_deg(&trace, array_mode, every, t.experiment.rms_window_s))
        .flatten();
    Ok(TrialOutcome { rms_m, fall, steps: done.steps, mpc_fallbacks, trace, fdi, pitch_error_rms_deg })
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
        array_mode: params.measurement_mode == MeasurementMode::ImuArray,
        sigma_columns: if params.fdi_noise_window_s > 0.0 { v.truth.array().len() } else { 0 },
        declared: unit.declared_outputs(),
    };
    plant.publish_motion(&mut bus);
    let mut imus = Vec::new();
    let mut array = Vec::new();
    if let Truth::Rapier { bear, imus: mounted, array: fused } = &v.truth {
        array.clone_from(fused);
        if let (Some(m), MeasurementMode::ImuOdometry) = (mounted.first(), params.measurement_mode) {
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
        ControllerPart { unit, mode: params.measurement_mode, array, sample_period_s: params.sample_period_s };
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
