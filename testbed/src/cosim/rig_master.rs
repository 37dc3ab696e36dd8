//! The pendulum-rig master: the schedule applied at its times, the Rapier rig
//! stepped at dt, the encoder sampled at its own rate, every step recorded,
//! and the impact measured from the contact forces.

use std::fs::File;
use std::io::BufWriter;
use std::path::Path;

use models::rig::{PendulumRig, RigBody};
use models::sensors::imu::{SampleClock, VirtualImu};
use rand_chacha::ChaCha8Rng;
use rand_chacha::rand_core::SeedableRng;

use super::RunError;
use crate::scenario::{RigAction, RigScenario};

/// The CSV header of a rig run.
pub const RIG_COLUMNS: [&str; 16] = [
    "t_s",
    "theta_true_deg",
    "omega_true_deg_per_s",
    "theta_encoder_deg",
    "theta_imu_deg",
    "gyro_x_deg_per_s",
    "gyro_y_deg_per_s",
    "gyro_z_deg_per_s",
    "accel_x_m_per_s2",
    "accel_y_m_per_s2",
    "accel_z_m_per_s2",
    "contact_force_n",
    "contact_impulse_Ns",
    "energy_j",
    "held",
    "pins",
];

/// Everything a rig run recorded, one entry per step (t = 0 included).
#[derive(Debug, Clone, Default)]
pub struct RigTrace {
    pub t_s: Vec<f64>,
    pub theta_true_deg: Vec<f64>,
    pub omega_true_deg_per_s: Vec<f64>,
    pub theta_encoder_deg: Vec<f64>,
    /// The IMU's orientation output (NaN without an IMU), held between its
    /// samples.
    pub theta_imu_deg: Vec<f64>,
    /// Whether the IMU sampled at this row.
    pub imu_sampled: Vec<bool>,
    /// Contact force of the step that ended at this row, N.
    pub contact_force_n: Vec<f64>,
}

/// The strike of the link on a pin, as the seed's impact tests report it
/// (Table 1, Figs. 4.8–4.9).
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct Impact {
    pub release_time_s: f64,
    pub impact_time_s: f64,
    /// The compound-pendulum prediction of the fall from the release angle to
    /// where the link meets the pin (exact, elliptic).
    pub fall_time_analytic_s: f64,
    /// Σ contact force × dt over the strike, N·s.
    pub impact_impulse_ns: f64,
    /// |ω| one step after the strike over |ω| the step before it.
    pub rebound_ratio: f64,
    /// Mean true angle while resting on the pin (from 1 s after the strike
    /// to the next event), if it rests.
    pub rest_angle_deg: Option<f64>,
    /// Mean encoder reading over the same stretch.
    pub rest_encoder_deg: Option<f64>,
    /// Largest |IMU − true| angle from the strike to the next event, °.
    pub max_imu_error_deg: Option<f64>,
    /// Least-squares slope of the IMU error while resting, °/s.
    pub post_impact_slope_deg_per_s: Option<f64>,
}

/// What a rig run measured.
#[derive(Debug, Clone)]
pub struct RigOutcome {
    pub trace: RigTrace,
    pub impact: Option<Impact>,
    /// Link mass (kg), centre-of-mass distance (m), inertia about the pivot
    /// (kg·m²), from Rapier's mass properties.
    pub link: models::rig::CompoundPendulum,
}

/// Streams a rig run to CSV.
pub struct RigRecorder {
    csv: csv::Writer<BufWriter<File>>,
}

impl RigRecorder {
    pub fn create(path: &Path) -> Result<Self, csv::Error> {
        let file = File::options().write(true).create_new(true).open(path)?;
        let mut csv = csv::Writer::from_writer(BufWriter::new(file));
        csv.write_record(RIG_COLUMNS)?;
        Ok(Self { csv })
    }

    fn row(&mut self, values: [f64; 16]) -> Result<(), csv::Error> {
        self.csv.write_record(values.iter().map(|v| v.to_string()))
    }
}

/// Runs the schedule for `duration_s`. The recording is flushed whatever
/// the outcome; an unstable run stops with the time and the cause.
pub fn run_rig(
    s: &RigScenario,
    duration_s: f64,
    seed: u64,
    mut recorder: Option<&mut RigRecorder>,
) -> Result<RigOutcome, RunError> {
    let result = rig_loop(s, duration_s, seed, recorder.as_deref_mut());
    if let Some(r) = recorder {
        r.csv.flush()?;
    }
    result
}

fn rig_loop(
    s: &RigScenario,
    duration_s: f64,
    seed: u64,
    mut recorder: Option<&mut RigRecorder>,
) -> Result<RigOutcome, RunError> {
    let mut rig = PendulumRig::new(s.params)?;
    let p = s.params;
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let gravity = [0.0, -p.gravity_m_per_s2, 0.0];
    let mut imu = match s.imu {
        Some(m) => {
            let body = RigBody::from_name(m.body).expect("resolved against RigBody::ALL");
            Some((VirtualImu::new(m.config, gravity, &mut rng)?, body))
        }
        None => None,
    };
    let mut imu_clock = s.imu.map(|i| SampleClock::new(i.config.sample_period_s, p.dt_s));
    let (mut theta_imu, mut gyro_deg, mut accel) = (f64::NAN, [f64::NAN; 3], [f64::NAN; 3]);
    let dt = s.params.dt_s;
    let steps = (duration_s / dt).round() as u64;
    let encoder_every = (s.encoder_sample_period_s / dt).round().max(1.0) as u64;
    let tol = 1e-9 * dt;
    let mut next_event = 0;
    let mut trace = RigTrace::default();
    let mut force = 0.0;
    let mut encoder = f64::NAN;
    // The energy a free swing may not exceed: that of the last release.
    let mut energy_ceiling = f64::INFINITY;
    let mut release_time = None;
    let mut pins_at_release = Vec::new();
    let mut events_after_release = Vec::new();
    for k in 0..=steps {
        let t = k as f64 * dt;
        while next_event < s.events.len() && s.events[next_event].t_s <= t + tol {
            let e = s.events[next_event];
            match e.action {
                RigAction::Hold { angle_deg } => rig.hold(angle_deg.to_radians()),
                RigAction::Release => {
                    rig.release();
                    energy_ceiling = rig.energy_j() * 1.01 + 1e-6;
                    if release_time.is_none() {
                        release_time = Some(t);
                        pins_at_release = rig.pin_holes();
                    }
                }
                RigAction::InsertPin { hole_deg } => rig.insert_pin(hole_deg),
                RigAction::RemovePin { hole_deg } => {
                    rig.remove_pin(hole_deg);
                }
            }
            if release_time.is_some() {
                events_after_release.push(e.t_s);
            }
            next_event += 1;
        }
        let theta = rig.angle_rad();
        let omega = rig.rate_rad_per_s();
        let energy = rig.energy_j();
        if !(theta.is_finite() && omega.is_finite()) {
            return Err(RunError::Unstable { time_s: t });
        }
        if !rig.is_held() && energy > energy_ceiling {
            return Err(RunError::EnergyGrew { time_s: t, from_j: energy_ceiling, to_j: energy });
        }
        if k % encoder_every == 0 {
            encoder = s.encoder.read_deg(theta.to_degrees());
        }
        // The IMU samples at its own rate; between samples its strapdown
        // integrates every physics step (models::sensors::imu::strapdown).
        let sampled = imu_clock.as_mut().is_some_and(|c| c.due(k));
        if let Some((unit, body)) = imu.as_mut()
            && sampled
        {
            let out = unit.sample(&rig.motion(*body), t, &mut rng);
            theta_imu = out.tilt_rad.to_degrees();
            gyro_deg = out.gyro_rad_per_s.map(f64::to_degrees);
            accel = out.accel_m_per_s2;
        }
        trace.t_s.push(t);
        trace.theta_true_deg.push(theta.to_degrees());
        trace.omega_true_deg_per_s.push(omega.to_degrees());
        trace.theta_encoder_deg.push(encoder);
        trace.theta_imu_deg.push(theta_imu);
        trace.imu_sampled.push(sampled);
        trace.contact_force_n.push(force);
        if let Some(r) = recorder.as_deref_mut() {
            let held = if rig.is_held() { 1.0 } else { 0.0 };
            r.row([
                t,
                theta.to_degrees(),
                omega.to_degrees(),
                encoder,
                theta_imu,
                gyro_deg[0],
                gyro_deg[1],
                gyro_deg[2],
                accel[0],
                accel[1],
                accel[2],
                force,
                force * dt,
                energy,
                held,
                rig.pin_count() as f64,
            ])?;
        }
        if k == steps {
            break;
        }
        force = rig.step().contact_force_n;
        if let Some((unit, body)) = imu.as_mut() {
            unit.advance(&rig.motion(*body), dt);
        }
    }
    let impact = release_time.and_then(|t_release| {
        let (_, from_deg) = s.first_release()?;
        analyse_impact(&trace, &rig, t_release, from_deg, &pins_at_release, &events_after_release, dt)
    });
    Ok(RigOutcome { trace, impact, link: rig.compound() })
}

/// Finds the first strike after the release and measures it.
fn analyse_impact(
    tr: &RigTrace,
    rig: &PendulumRig,
    t_release: f64,
    from_deg: f64,
    pins: &[f64],
    later_events: &[f64],
    dt: f64,
) -> Option<Impact> {
    let start = tr.t_s.iter().position(|t| *t >= t_release - 1e-9 * dt)?;
    let k = (start + 1..tr.t_s.len()).find(|&i| tr.contact_force_n[i] > 0.0)?;
    // The strike is the spike of contact force; resting on the pin afterwards
    // leaves a force of the weight's order, far below it.
    let peak = tr.contact_force_n[k];
    let mut end = k;
    while end + 1 < tr.t_s.len() && tr.contact_force_n[end + 1] > 0.1 * peak {
        end += 1;
    }
    let impulse: f64 = tr.contact_force_n[k..=end].iter().sum::<f64>() * dt;
    let omega_before = tr.omega_true_deg_per_s[k - 1];
    // Velocities on the strike's own step are unreliable: read one later.
    let omega_after = tr.omega_true_deg_per_s.get(end + 1).copied().unwrap_or(f64::NAN);
    let rebound_ratio = (omega_after / omega_before).abs();
    let impact_time_s = tr.t_s[k];
    // Where the link meets the pin it struck: the pin's hole, offset by the
    // contact geometry toward the side the link came from.
    let at = tr.theta_true_deg[k];
    let hole = pins.iter().copied().min_by(|a, b| (a - at).abs().total_cmp(&(b - at).abs()))?;
    let delta = rig.params().pin_contact_offset_rad().to_degrees();
    let contact_deg = if from_deg >= hole { hole + delta } else { hole - delta };
    // The fall from rest at `from` to `contact`, both measured from hanging.
    let fall_time_analytic_s = rig.compound().fall_time_s(from_deg.abs().to_radians(), contact_deg.abs().to_radians());
    // Resting: from 1 s after the strike to the next scheduled event.
    let rest_from = impact_time_s + 1.0;
    let rest_to = later_events.iter().copied().find(|t| *t > impact_time_s).unwrap_or(f64::INFINITY);
    let window: Vec<usize> = (k..tr.t_s.len()).filter(|&i| tr.t_s[i] >= rest_from && tr.t_s[i] < rest_to).collect();
    let resting = window.len() as f64 * dt >= 0.5 && window.iter().all(|&i| tr.omega_true_deg_per_s[i].abs() < 1.0);
    let mean = |v: &[f64]| window.iter().map(|&i| v[i]).sum::<f64>() / window.len() as f64;
    // The IMU after the strike: its worst error until the next event, and
    // how fast the error falls while the link rests.
    let has_imu = tr.theta_imu_deg.iter().any(|v| v.is_finite());
    // Compared where the IMU sampled: between samples its output is held.
    let until_next: Vec<usize> = (k..tr.t_s.len()).filter(|&i| tr.t_s[i] < rest_to && tr.imu_sampled[i]).collect();
    let error = |i: usize| tr.theta_imu_deg[i] - tr.theta_true_deg[i];
    let max_imu_error_deg = has_imu.then(|| until_next.iter().map(|&i| error(i).abs()).fold(0.0, f64::max));
    let sampled_rest: Vec<usize> = window.iter().copied().filter(|&i| tr.imu_sampled[i]).collect();
    let post_impact_slope_deg_per_s = (has_imu && resting && sampled_rest.len() > 2).then(|| {
        let n = sampled_rest.len() as f64;
        let mt = sampled_rest.iter().map(|&i| tr.t_s[i]).sum::<f64>() / n;
        let me = sampled_rest.iter().map(|&i| error(i)).sum::<f64>() / n;
        let sxy: f64 = sampled_rest.iter().map(|&i| (tr.t_s[i] - mt) * (error(i) - me)).sum();
        let sxx: f64 = sampled_rest.iter().map(|&i| (tr.t_s[i] - mt).powi(2)).sum();
        sxy / sxx
    });
    Some(Impact {
        max_imu_error_deg,
        post_impact_slope_deg_per_s,
        release_time_s: t_release,
        impact_time_s,
        fall_time_analytic_s,
        impact_impulse_ns: impulse,
        rebound_ratio,
        rest_angle_deg: resting.then(|| mean(&tr.theta_true_deg)),
        rest_encoder_deg: resting.then(|| mean(&tr.theta_encoder_deg)),
    })
}
