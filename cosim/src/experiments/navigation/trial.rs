//! One navigation trial on the engine, whose clock is the IMUs' sample
//! period. Parts, in order each step:
//!
//! 1. the IMU array: each IMU's perfect reading over the interval ending
//!    now (Eq. 47, from the shared reference), through its own error model
//!    (§5.3) on its own random stream;
//! 2. the navigator: the readings in (every step after t = 0); at each GPS
//!    epoch the receiver's fix (none in an outage) and its update; at each
//!    GPS epoch (t = 0 included) its solution published;
//! 3. the recorder, at the scoring rate (a whole multiple of the GPS
//!    rate): the errors against the reference, the filter's σ, the NEES
//!    and, at the epochs a fix was taken, the NIS. Scoring between the
//!    fixes is what shows the inertial part: at the fixes alone the
//!    position is the receiver's.

use std::path::Path;

use models::sensors::imu::{ImuErrors, TriadState};
use nalgebra::{SMatrix, UnitQuaternion, Vector3};
use navigation::{
    GpsReceiver, ImuPlacement, NavErrors, NavImu, NavState, Navigator, NavigatorConfig, TrajectorySample, earth, nees,
};
use rand::Rng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, StandardNormal};

use super::filter_model::sensor_model;
use super::{NavVariant, NavigationExperiment};
use crate::RunError;
use crate::engine::{self, Flow, Now, Part, Rate};
use crate::record::{Recordable, RecorderPart, Recording, Trace};
use crate::trial::{Stream, Trial};

/// The nine error axes, as summary keys name them, with their units.
pub const AXES: [(&str, &str); 9] = [
    ("position_north", "m"),
    ("position_east", "m"),
    ("position_down", "m"),
    ("velocity_north", "m_per_s"),
    ("velocity_east", "m_per_s"),
    ("velocity_down", "m_per_s"),
    ("roll", "deg"),
    ("pitch", "deg"),
    ("heading", "deg"),
];

/// The filter's σ columns: position and velocity NED, attitude about NED.
const SIGMAS: [(&str, &str); 9] = [
    ("position_north", "m"),
    ("position_east", "m"),
    ("position_down", "m"),
    ("velocity_north", "m_per_s"),
    ("velocity_east", "m_per_s"),
    ("velocity_down", "m_per_s"),
    ("attitude_north", "deg"),
    ("attitude_east", "deg"),
    ("attitude_down", "deg"),
];

/// The NEES and NIS columns, after the errors and the σ.
pub const STATISTICS: [&str; 5] = ["nees_position", "nees_velocity", "nees_attitude", "nees", "nis"];

/// A pose as the CSV gives it: geodetic position (WGS-84) and the
/// attitude's Euler angles; `<name>_true_<unit>` for the reference,
/// `_est_` for the solution. The GPS fix has the first three, `_gps_`.
const POSE: [(&str, &str); 6] =
    [("latitude", "deg"), ("longitude", "deg"), ("height", "m"), ("roll", "deg"), ("pitch", "deg"), ("heading", "deg")];

/// Where the poses start in the row: the reference's, the solution's,
/// the fix's.
const TRUE_POSE: usize = 24;
const EST_POSE: usize = TRUE_POSE + 6;
const GPS_FIX: usize = EST_POSE + 6;

/// The CSV header: `t_s`, `<axis>_error_<unit>` for [`AXES`],
/// `<axis>_sigma_<unit>` for the filter's σ, then [`STATISTICS`]; then the
/// reference's pose, the solution's, and the GPS fix of the epoch (empty
/// without one), as [`POSE`] names them.
pub fn columns() -> Vec<String> {
    let mut c = vec!["t_s".to_string()];
    c.extend(AXES.iter().map(|(a, u)| format!("{a}_error_{u}")));
    c.extend(SIGMAS.iter().map(|(a, u)| format!("{a}_sigma_{u}")));
    c.extend(STATISTICS.iter().map(|s| s.to_string()));
    for (tag, n) in [("true", 6), ("est", 6), ("gps", 3)] {
        c.extend(POSE[..n].iter().map(|(a, u)| format!("{a}_{tag}_{u}")));
    }
    c
}

/// One trial of one variant.
#[derive(Debug, Clone, Copy)]
pub struct NavTrial<'a> {
    pub experiment: &'a NavigationExperiment,
    pub variant: &'a NavVariant,
    pub trial: Trial,
}

/// One trial's figures over its scoring epochs.
#[derive(Debug, Clone, PartialEq)]
pub struct TrialMetrics {
    /// Per [`AXES`] axis: the RMS and the largest magnitude of the error.
    pub rms: [f64; 9],
    pub max: [f64; 9],
    /// Mean NEES: position, velocity, attitude, all nine.
    pub nees: [f64; 4],
    /// Mean NIS over the fixes taken; NaN with none.
    pub nis: f64,
    pub fixes: u64,
    pub epochs: u64,
}

/// What one trial produced.
#[derive(Debug, Clone)]
pub struct TrialOutcome {
    pub metrics: TrialMetrics,
    /// Every recorded column, one row per GPS epoch.
    pub trace: Trace,
    /// IMU samples integrated.
    pub imu_samples: u64,
}

/// The signals the parts exchange.
struct NavBus<'a> {
    samples: &'a [TrajectorySample],
    gyro: Vec<Vector3<f64>>,
    accel: Vec<Vector3<f64>>,
    /// The navigator's solution as last published, and its covariance.
    estimate: NavState,
    covariance: SMatrix<f64, 9, 9>,
    /// The NIS of the latest epoch's fix; `None` in an outage.
    nis: Option<f64>,
    /// That fix's antenna position; `None` in an outage.
    fix: Option<navigation::earth::Position>,
    step: usize,
    t_s: f64,
}

impl Recordable for NavBus<'_> {
    fn row(&self, out: &mut [Option<f64>]) {
        let truth = &self.samples[self.step].state;
        let e = NavErrors::between(&self.estimate, truth);
        let errors = [e.position_ned_m, e.velocity_ned_m_per_s, e.euler_rad.map(f64::to_degrees)];
        out[0] = Some(self.t_s);
        for (g, v) in errors.iter().enumerate() {
            for i in 0..3 {
                out[1 + 3 * g + i] = Some(v[i]);
            }
        }
        for i in 0..9 {
            let s = self.covariance[(i, i)].max(0.0).sqrt();
            out[10 + i] = Some(if i >= 6 { s.to_degrees() } else { s });
        }
        let n = nees(&e, &self.covariance);
        for (k, v) in [n.position, n.velocity, n.attitude, n.all].into_iter().enumerate() {
            out[19 + k] = Some(v);
        }
        out[23] = self.nis;
        for (at, state) in [(TRUE_POSE, truth), (EST_POSE, &self.estimate)] {
            let p = &state.position;
            let (roll, pitch, heading) = state.attitude.euler_angles();
            let pose = [p.latitude_rad.to_degrees(), p.longitude_rad.to_degrees(), p.height_m];
            let attitude = [roll, pitch, heading].map(f64::to_degrees);
            for (k, v) in pose.into_iter().chain(attitude).enumerate() {
                out[at + k] = Some(v);
            }
        }
        if let Some(p) = &self.fix {
            out[GPS_FIX] = Some(p.latitude_rad.to_degrees());
            out[GPS_FIX + 1] = Some(p.longitude_rad.to_degrees());
            out[GPS_FIX + 2] = Some(p.height_m);
        }
    }
}

/// One emulated IMU: where it sits and its error processes.
struct EmulatedImu {
    placement: ImuPlacement,
    gyro: TriadState,
    accel: TriadState,
    rng: ChaCha8Rng,
}

/// Every IMU of the variant, read off the reference each step.
struct ImuArrayPart<'e> {
    errors: &'e ImuErrors,
    imus: Vec<EmulatedImu>,
}

impl<'a> Part<NavBus<'a>> for ImuArrayPart<'_> {
    fn rates(&self) -> Vec<Rate> {
        vec![Rate::EveryStep]
    }

    fn on_event(&mut self, _: usize, bus: &mut NavBus<'a>, now: &Now) -> Result<Flow, RunError> {
        let k = bus.step;
        if k == 0 {
            return Ok(Flow::Continue);
        }
        let (prev, cur) = (&bus.samples[k - 1], &bus.samples[k]);
        for (n, imu) in self.imus.iter_mut().enumerate() {
            let r = imu.placement.reading(prev, cur);
            let (w, f) = (r.gyro_rad_per_s, r.accel_m_per_s2);
            let (w, f) = ([w.x, w.y, w.z], [f.x, f.y, f.z]);
            let g = self.errors.gyro.sample(&mut imu.gyro, w, f, now.t_s, r.dt_s, &mut imu.rng);
            let a = self.errors.accel.sample(&mut imu.accel, f, f, now.t_s, r.dt_s, &mut imu.rng);
            bus.gyro[n] = Vector3::from(g);
            bus.accel[n] = Vector3::from(a);
        }
        Ok(Flow::Continue)
    }
}

/// The GPS/INS and its receiver.
struct NavigatorPart {
    navigator: Navigator,
    receiver: GpsReceiver<ChaCha8Rng>,
    gps_period_s: f64,
    score_period_s: f64,
}

const IMU_EVENT: usize = 0;
const GPS_EVENT: usize = 1;

impl<'a> Part<NavBus<'a>> for NavigatorPart {
    fn rates(&self) -> Vec<Rate> {
        // The fixes from the first epoch after the start; the solution
        // published at every scoring epoch, t = 0 included.
        let p = self.gps_period_s;
        vec![Rate::EveryStep, Rate::Periodic { period_s: p, offset_s: p }, Rate::every(self.score_period_s)]
    }

    fn on_event(&mut self, event: usize, bus: &mut NavBus<'a>, _: &Now) -> Result<Flow, RunError> {
        match event {
            IMU_EVENT if bus.step > 0 => self.navigator.imu(&bus.gyro, &bus.accel),
            IMU_EVENT => {}
            GPS_EVENT => {
                let fix = self.receiver.fix(&bus.samples[bus.step]);
                bus.fix = fix.as_ref().map(|f| f.position);
                bus.nis = fix.map(|fix| self.navigator.gps(&fix).nis);
            }
            _ => {
                bus.estimate = *self.navigator.state();
                bus.covariance = self.navigator.nav_covariance();
            }
        }
        Ok(Flow::Continue)
    }
}

/// Keeps the step on the bus; first, so every part sees it.
struct Clock;

impl<'a> Part<NavBus<'a>> for Clock {
    fn rates(&self) -> Vec<Rate> {
        vec![Rate::EveryStep]
    }

    fn on_event(&mut self, _: usize, bus: &mut NavBus<'a>, now: &Now) -> Result<Flow, RunError> {
        bus.step = now.step as usize;
        bus.t_s = bus.samples[bus.step].time_s;
        // A NIS and a fix belong to the step the fix was taken in.
        bus.nis = None;
        bus.fix = None;
        Ok(Flow::Continue)
    }
}

fn normal3(rng: &mut impl Rng, sigma: [f64; 3]) -> Vector3<f64> {
    Vector3::from_fn(|i, _| {
        let n: f64 = StandardNormal.sample(rng);
        sigma[i] * n
    })
}

/// The trial's initial estimate: the truth at t = 0 off by the filter's
/// initial σ, in the filter's conventions (position and velocity
/// estimate − truth, attitude C_est = exp(−φ)·C_true as `scoring` takes φ).
pub fn initial_estimate(e: &NavigationExperiment, truth: &NavState, trial: &Trial) -> NavState {
    let mut rng = trial.rng(Stream::NavInitial);
    let u = &e.initial_uncertainty;
    let dp = normal3(&mut rng, u.sigma_position_ned_m);
    let dv = normal3(&mut rng, u.sigma_velocity_ned_m_per_s);
    let phi = normal3(&mut rng, u.sigma_attitude_ned_rad);
    NavState {
        position: earth::offset_position(&truth.position, &dp),
        velocity_ned_m_per_s: truth.velocity_ned_m_per_s + dv,
        attitude: UnitQuaternion::from_scaled_axis(-phi) * truth.attitude,
    }
}

/// The navigator's configuration for a variant.
pub fn navigator_config(e: &NavigationExperiment, v: &NavVariant) -> NavigatorConfig {
    let model = sensor_model(&e.errors, e.compensate_bandwidth);
    let imus = v.layout.body_from_sensor(v.imus).into_iter().map(|q| NavImu { body_from_sensor: q, model }).collect();
    NavigatorConfig {
        mechanization: v.mechanization,
        imus,
        imu_period_s: 1.0 / e.imu_rate_hz,
        gps_lever_arm_b_m: e.gps.lever_arm_b_m,
        initial_uncertainty: e.initial_uncertainty,
        fdi: e.fdi,
        propagation_period_s: e.propagation_period_s,
    }
}

/// Runs one trial, recording every scoring epoch into `csv` if given
/// (flushed whatever the outcome).
pub fn run_trial(t: &NavTrial, csv: Option<&Path>) -> Result<TrialOutcome, RunError> {
    run_trial_recorded(t, Recording::csv(csv))
}

/// [`run_trial`], its rows going where `recording` says.
pub fn run_trial_recorded(t: &NavTrial, recording: Recording) -> Result<TrialOutcome, RunError> {
    let e = t.experiment;
    let samples = e.samples()?;
    let mut recorder = recording.recorder(&columns(), None)?;
    if let Some(m) = recorder.mcap() {
        describe_mcap(m, e, &samples[0].state.position);
    }
    let mut record = RecorderPart { recorder, rate: Rate::every(1.0 / e.score_rate_hz) };
    record.recorder.reserve((e.duration_s() * e.score_rate_hz) as usize + 2);
    let result = wire_and_run(t, &samples, &mut record);
    record.recorder.flush()?;
    let steps = result?;
    let trace = record.recorder.into_trace();
    Ok(TrialOutcome { metrics: metrics(&trace, e.score_from_s), trace, imu_samples: steps })
}

/// The vehicle as `/scene` draws it (length, width, height), m: an
/// illustration; the navigation seed's vehicle has no size.
const DRAWN_VEHICLE_M: [f64; 3] = [4.5, 1.8, 1.5];

/// Describes a navigation run's MCAP recording: the reference and the
/// solution as two body frames over a local NED frame at the start, the
/// vehicle drawn in each, both tracks and the GPS fixes as
/// `foxglove.LocationFix` (for a map), and the outages as events.
///
/// Frames: `world` (z up: x east, y north) → `ned` (at the reference's
/// start, x north, y east, z down) → `body` (the reference) and
/// `estimate/body` (the solution), each at its offset from the start and
/// turned by its attitude C_b^n.
fn describe_mcap(
    m: &mut crate::record::mcap::McapSink,
    e: &NavigationExperiment,
    origin: &navigation::earth::Position,
) {
    use crate::record::mcap::{Drawn, Frame, Geodetic};
    use models::shapes::{BodyShape, Primitive};
    let origin = *origin;
    let pose_at = move |row: &[Option<f64>], at: usize| -> Option<([f64; 3], [f64; 4])> {
        let v: Vec<f64> = (0..6).map(|k| row[at + k]).collect::<Option<_>>()?;
        let p = navigation::earth::Position {
            latitude_rad: v[0].to_radians(),
            longitude_rad: v[1].to_radians(),
            height_m: v[2],
        };
        let ned = earth::ned_offset_m(&origin, &p);
        let q = UnitQuaternion::from_euler_angles(v[3].to_radians(), v[4].to_radians(), v[5].to_radians());
        Some(([ned.x, ned.y, ned.z], [q.i, q.j, q.k, q.w]))
    };
    m.set_frames(Box::new(move |row: &[Option<f64>]| {
        let h = std::f64::consts::FRAC_1_SQRT_2;
        let mut f = vec![Frame {
            parent: "world".into(),
            child: "ned".into(),
            translation_m: [0.0; 3],
            rotation: [h, h, 0.0, 0.0],
        }];
        for (at, child) in [(TRUE_POSE, "body"), (EST_POSE, "estimate/body")] {
            if let Some((translation_m, rotation)) = pose_at(row, at) {
                f.push(Frame { parent: "ned".into(), child: child.into(), translation_m, rotation });
            }
        }
        f
    }));
    let vehicle = BodyShape::drawn("body", "vehicle", Primitive::Box { size_m: DRAWN_VEHICLE_M }, [0.0; 3]);
    m.scene(
        0.0,
        &[
            Drawn { frame: "body".into(), shape: &vehicle, rgba: [0.62, 0.64, 0.68, 1.0] },
            Drawn { frame: "estimate/body".into(), shape: &vehicle, rgba: [1.0, 0.55, 0.1, 0.45] },
        ],
    );
    let geodetic = |row: &[Option<f64>], at: usize| {
        Some(Geodetic { latitude_deg: row[at]?, longitude_deg: row[at + 1]?, height_m: row[at + 2]? })
    };
    m.set_locations(
        &[
            ("/location/true", [0.5, 0.5, 0.55, 1.0]),
            ("/location/estimate", [1.0, 0.55, 0.1, 1.0]),
            ("/location/gps", [0.85, 0.1, 0.1, 1.0]),
        ],
        Box::new(move |row| vec![geodetic(row, TRUE_POSE), geodetic(row, EST_POSE), geodetic(row, GPS_FIX)]),
    );
    for o in &e.gps.outages {
        m.event(o.start_s, &format!("GPS outage: no fix for {} s", o.duration_s));
        m.event(o.start_s + o.duration_s, "GPS back");
    }
}

fn wire_and_run(t: &NavTrial, samples: &[TrajectorySample], record: &mut RecorderPart) -> Result<u64, RunError> {
    let (e, v) = (t.experiment, t.variant);
    let h = 1.0 / e.imu_rate_hz;
    let truth0 = samples[0].state;
    let navigator = Navigator::new(navigator_config(e, v), initial_estimate(e, &truth0, &t.trial))?;
    let receiver = GpsReceiver::new(e.gps.clone(), t.trial.rng(Stream::Gps));
    let mut nav =
        NavigatorPart { navigator, receiver, gps_period_s: 1.0 / e.gps.rate_hz, score_period_s: 1.0 / e.score_rate_hz };
    let imus = v
        .layout
        .body_from_sensor(v.imus)
        .into_iter()
        .enumerate()
        .map(|(n, q)| {
            let mut rng = t.trial.rng(Stream::Imu(n as u32));
            let gyro = e.errors.gyro.start(&mut rng);
            let accel = e.errors.accel.start(&mut rng);
            let placement = ImuPlacement { lever_arm_b_m: Vector3::zeros(), body_from_sensor: q };
            EmulatedImu { placement, gyro, accel, rng }
        })
        .collect();
    let mut array = ImuArrayPart { errors: &e.errors, imus };
    let bus = NavBus {
        samples,
        gyro: vec![Vector3::zeros(); v.imus],
        accel: vec![Vector3::zeros(); v.imus],
        estimate: truth0,
        covariance: SMatrix::zeros(),
        nis: None,
        fix: None,
        step: 0,
        t_s: 0.0,
    };
    let steps = (samples.len() - 1) as u64;
    engine::run(vec![&mut Clock as &mut dyn Part<NavBus>, &mut array, &mut nav, record], bus, h, steps)?;
    Ok(steps)
}

/// The trial's metrics from its trace, over the epochs from `from_s` on
/// (the filter's convergence before it is recorded but not scored).
pub fn metrics(trace: &Trace, from_s: f64) -> TrialMetrics {
    let cols = columns();
    let first = trace.col("t_s").iter().position(|t| *t >= from_s - 1e-9).unwrap_or(trace.rows());
    let col = |name: &str| &trace.col(name)[first..];
    let mean = |v: &[f64]| {
        let ok: Vec<f64> = v.iter().copied().filter(|x| x.is_finite()).collect();
        if ok.is_empty() { f64::NAN } else { ok.iter().sum::<f64>() / ok.len() as f64 }
    };
    let mut m = TrialMetrics { rms: [0.0; 9], max: [0.0; 9], nees: [0.0; 4], nis: f64::NAN, fixes: 0, epochs: 0 };
    for i in 0..9 {
        let v = col(&cols[1 + i]);
        m.rms[i] = (v.iter().map(|x| x * x).sum::<f64>() / v.len().max(1) as f64).sqrt();
        m.max[i] = v.iter().fold(0.0, |a: f64, x| a.max(x.abs()));
    }
    for (k, name) in STATISTICS[..4].iter().enumerate() {
        m.nees[k] = mean(col(name));
    }
    let nis = col("nis");
    m.fixes = nis.iter().filter(|x| x.is_finite()).count() as u64;
    m.nis = mean(nis);
    m.epochs = (trace.rows() - first) as u64;
    m
}
