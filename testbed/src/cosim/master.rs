//! The master loop: plant at its step, sensor at its sample period, the
//! controller through [`ControllerUnit`], every step recorded.

use models::balance::{BalancePlant, BearBody, BearPlant, LinearPlant, NonlinearPendulum, PitchReadout};
use models::sensors::imu::{SampleClock, VirtualImu};
use models::sensors::{DirectStateMeasurement, OdometryReading};
use rand_chacha::ChaCha8Rng;
use rand_chacha::rand_core::SeedableRng;

use super::{ControllerUnit, UnitError};
use crate::record::{Recorder, Row};
use crate::scenario::{Measurement, Scenario, Truth, Variant};
use controllers::{ImuOdometryMeasurement, StateMeasurement};

/// The robot fell: `|x_cm − x_zmp|` passed `l·sin 30°`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Fall {
    pub time_s: f64,
    /// `x_cm − x_zmp` at the fall, m.
    pub lean_m: f64,
}

/// What one trial measured.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TrialResult {
    /// RMS of the true CM position against the desired one over the
    /// scenario's window; `None` when the robot fell.
    pub rms_m: Option<f64>,
    pub fall: Option<Fall>,
    /// Steps recorded, t = 0 included.
    pub steps: u64,
}

#[derive(Debug, thiserror::Error)]
pub enum RunError {
    #[error("the plant state became non-finite at t = {time_s} s; the run stopped there")]
    Unstable { time_s: f64 },
    #[error(
        "the energy grew from {from_j:.6} J to {to_j:.6} J at t = {time_s} s without any input: the integration is unstable; the run stopped there"
    )]
    EnergyGrew { time_s: f64, from_j: f64, to_j: f64 },
    #[error("at t = {time_s} s: {source}")]
    Controller { time_s: f64, source: UnitError },
    #[error("the plant refused its parameters: {0}")]
    Plant(#[from] models::ParamError),
    #[error("writing the recording: {0}")]
    Record(#[from] csv::Error),
    #[error("writing the recording: {0}")]
    Io(#[from] std::io::Error),
}

/// The random stream of one trial: the scenario's seed picks the key, the
/// trial index the stream. Every variant's trial `i` sees the same noise
/// (common random numbers), so variants compare pairwise.
pub fn trial_rng(seed: u64, trial: u64) -> ChaCha8Rng {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    rng.set_stream(trial);
    rng
}

/// A plant and, for Rapier, a view of the strike force on the body.
enum Plant {
    Analytic(Box<dyn BalancePlant>),
    Rapier(Box<BearPlant>),
}

impl Plant {
    fn as_plant(&mut self) -> &mut dyn BalancePlant {
        match self {
            Plant::Analytic(p) => p.as_mut(),
            Plant::Rapier(p) => p.as_mut(),
        }
    }

    fn contact_force_n(&self) -> f64 {
        match self {
            Plant::Analytic(_) => 0.0,
            Plant::Rapier(p) => p.contact_force_n(),
        }
    }

    fn bear(&self) -> Option<&BearPlant> {
        match self {
            Plant::Analytic(_) => None,
            Plant::Rapier(p) => Some(p),
        }
    }
}

/// A virtual IMU riding a BEAR body, read as the body's pitch.
struct BearImu {
    unit: VirtualImu,
    body: BearBody,
    readout: PitchReadout,
    rng: ChaCha8Rng,
    clock: SampleClock,
    /// The latest sample: pitch, pitch rate (rad, rad/s).
    pitch: Option<(f64, f64)>,
}

impl BearImu {
    fn new(variant: &Variant, plant: &BearPlant, seed: u64, trial: u64) -> Result<Option<Self>, RunError> {
        let Some(m) = variant.measurement.imu() else { return Ok(None) };
        let body = BearBody::from_name(m.body).ok_or(models::ParamError {
            field: "imu.body",
            value: 0.0,
            allowed: "body or base",
        })?;
        let readout = PitchReadout::new(m.config.mount.orientation.body_from_sensor()?)?;
        // The IMU's own stream, apart from the state sensor's and the
        // odometry's, so that adding it changes no other number.
        let mut rng = ChaCha8Rng::seed_from_u64(seed ^ 0x696d_755f_6265_6172);
        rng.set_stream(trial);
        let unit = VirtualImu::new(m.config, plant.gravity_m_per_s2(), &mut rng)?;
        let clock = SampleClock::new(m.config.sample_period_s, variant.plant.dt_s);
        Ok(Some(Self { unit, body, readout, rng, clock, pitch: None }))
    }
}

fn plant_for(v: &Variant) -> Result<Plant, models::ParamError> {
    Ok(match v.truth {
        Truth::Linear => Plant::Analytic(Box::new(LinearPlant::new(v.plant, v.initial_state)?)),
        Truth::Nonlinear => Plant::Analytic(Box::new(NonlinearPendulum::new(v.plant, v.initial_state)?)),
        Truth::Rapier => {
            let params =
                v.bear.clone().ok_or(models::ParamError { field: "truth", value: 0.0, allowed: "a resolved BEAR" })?;
            Plant::Rapier(Box::new(BearPlant::new(params, v.initial_state)?))
        }
    })
}

/// The odometry's own random stream, apart from the state sensor's, so that
/// recording odometry changes no other number.
fn odometry_rng(seed: u64, trial: u64) -> ChaCha8Rng {
    let mut rng = ChaCha8Rng::seed_from_u64(seed ^ 0x6f64_6f6d_6574_7279);
    rng.set_stream(trial);
    rng
}

fn to_controller(y: &DirectStateMeasurement) -> StateMeasurement {
    // An unmeasured velocity reaches the controller as 0; the controller's
    // channel set (from the same sensor table) ignores it.
    StateMeasurement::new(y.x_cm_m, y.x_cm_dot_m_per_s.unwrap_or(0.0), y.x_zmp_m)
}

/// Runs one trial of `variant` with `controller`, recording every step into
/// `recorder` if given. The recording is flushed whatever the outcome.
pub fn run_trial(
    scenario: &Scenario,
    variant: &Variant,
    seed: u64,
    trial: u64,
    controller: &mut dyn ControllerUnit,
    mut recorder: Option<&mut Recorder>,
) -> Result<TrialResult, RunError> {
    let result = trial_loop(scenario, variant, seed, trial, controller, recorder.as_deref_mut());
    if let Some(r) = recorder {
        r.flush()?;
    }
    result
}

fn trial_loop(
    scenario: &Scenario,
    variant: &Variant,
    seed: u64,
    trial: u64,
    controller: &mut dyn ControllerUnit,
    mut recorder: Option<&mut Recorder>,
) -> Result<TrialResult, RunError> {
    let mut plant_box = plant_for(variant)?;
    let mut rng = trial_rng(seed, trial);
    let mut odo_rng = odometry_rng(seed, trial);
    let odometry_every = (variant.odometry_sample_period_s / variant.plant.dt_s).round().max(1.0) as u64;
    let mut odometry = OdometryReading::default();
    let dt = variant.plant.dt_s;
    let steps = (scenario.duration_s / dt).round() as u64;
    let steps_per_sample = (variant.controller.model.dt_s / dt).round().max(1.0) as u64;
    let [rms_start, rms_end] = scenario.rms_window_s;
    let tol = 1e-9 * dt;
    let fall_distance = variant.plant.fall_distance_m();
    let x_des = variant.controller.x_cm_des_m;

    let mut sum_sq = 0.0;
    let mut n_rms = 0u64;
    let mut y = DirectStateMeasurement { x_cm_m: f64::NAN, x_cm_dot_m_per_s: None, x_zmp_m: f64::NAN };
    let mut imu = match (&variant.measurement, plant_box.bear()) {
        (Measurement::DirectStates, _) => None,
        (Measurement::ImuOdometry(_), Some(bear)) => BearImu::new(variant, bear, seed, trial)?,
        (Measurement::ImuOdometry(_), None) => {
            return Err(RunError::Plant(models::ParamError {
                field: "measurement",
                value: 0.0,
                allowed: "imu_odometry only with truth = rapier",
            }));
        }
    };
    let mut recorded = 0u64;
    for k in 0..=steps {
        let t = k as f64 * dt;
        let contact_force_n = plant_box.contact_force_n();
        if let (Some(i), Some(bear)) = (imu.as_mut(), plant_box.bear()) {
            if i.clock.due(k) {
                let out = i.unit.sample(&bear.motion(i.body), t, &mut i.rng);
                i.pitch =
                    Some((i.readout.pitch_rad(out.tilt_rad), i.readout.pitch_rate_rad_per_s(out.gyro_rad_per_s[2])));
            }
        }
        let plant = plant_box.as_plant();
        let truth = plant.state();
        if !truth.is_finite() {
            return Err(RunError::Unstable { time_s: t });
        }
        let ctl = |source| RunError::Controller { time_s: t, source };
        if k % odometry_every == 0 {
            odometry = variant.odometry.sample(truth.x_zmp_m, plant.zmp_speed_m_per_s(), &mut odo_rng);
        }
        if k % steps_per_sample == 0 {
            match imu.as_ref().and_then(|i| i.pitch) {
                Some((pitch_rad, pitch_rate_rad_per_s)) => {
                    let m = ImuOdometryMeasurement {
                        pitch_rad,
                        pitch_rate_rad_per_s,
                        tread_position_m: odometry.position_m,
                        tread_speed_m_per_s: odometry.speed_m_per_s,
                    };
                    controller.set_imu_odometry(&m).map_err(ctl)?;
                    let states = m.to_states(variant.plant.link_length_m);
                    y = DirectStateMeasurement {
                        x_cm_m: states.x_cm_m,
                        x_cm_dot_m_per_s: Some(states.x_cm_dot_m_per_s),
                        x_zmp_m: states.x_zmp_m,
                    };
                }
                None => {
                    y = variant.sensor.sample(&truth, t, &mut rng);
                    controller.set_measurement(&to_controller(&y)).map_err(ctl)?;
                }
            }
        }
        let out = controller.outputs().map_err(ctl)?;
        if let Some(r) = recorder.as_deref_mut() {
            r.row(&Row {
                t_s: t,
                truth,
                zmp_speed_m_per_s: plant.zmp_speed_m_per_s(),
                theta_rad: plant.theta_rad(),
                measured: y,
                odometry,
                contact_force_n,
                out,
                imu_pitch: imu.as_ref().and_then(|i| i.pitch),
            })?;
        }
        recorded += 1;
        if t >= rms_start - tol && t <= rms_end + tol {
            sum_sq += (truth.x_cm_m - x_des).powi(2);
            n_rms += 1;
        }
        let lean = truth.x_cm_m - truth.x_zmp_m;
        if lean.abs() > fall_distance {
            return Ok(TrialResult { rms_m: None, fall: Some(Fall { time_s: t, lean_m: lean }), steps: recorded });
        }
        if k == steps {
            break;
        }
        plant.step(out.u_m_per_s);
        if let (Some(i), Some(bear)) = (imu.as_mut(), plant_box.bear()) {
            // The strapdown integrates every physics step.
            i.unit.advance(&bear.motion(i.body), dt);
        }
        controller.do_step(t, dt).map_err(ctl)?;
    }
    let rms_m = (n_rms > 0).then(|| (sum_sq / n_rms as f64).sqrt());
    Ok(TrialResult { rms_m, fall: None, steps: recorded })
}
