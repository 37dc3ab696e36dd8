//! The navigator against closed forms and against its own claims: biases it
//! must find exactly, a covariance that must tell the truth (NEES and NIS
//! in the χ² band), and faults it must isolate.

use nalgebra::{UnitQuaternion, Vector3};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, StandardNormal};
use statrs::distribution::{ChiSquared, ContinuousCDF};

use super::*;
use crate::emulation::ImuPlacement;
use crate::gps::{GpsConfig, GpsReceiver};
use crate::scoring::{NavErrors, nees};
use crate::sensor_model::{AxisModel, AxisModelError};
use crate::trajectory::{InitialDefinition, MotionDefinition, SegmentDefinition, TrajectorySample};

const DT_S: f64 = 0.01;

fn samples(segments: Vec<SegmentDefinition>) -> Vec<TrajectorySample> {
    let initial = InitialDefinition {
        latitude_deg: 46.5,
        longitude_deg: 6.6,
        height_m: 1200.0,
        velocity_ned_m_per_s: [0.0; 3],
        attitude_wxyz: [1.0, 0.0, 0.0, 0.0],
    };
    MotionDefinition { initial, segments }.validate().unwrap().sample(1.0 / DT_S).unwrap()
}

fn still(duration_s: f64) -> Vec<TrajectorySample> {
    samples(vec![SegmentDefinition { duration_s, ..Default::default() }])
}

/// Accelerating, turning both ways, braking: every error state is excited.
fn skiing(duration_s: f64) -> Vec<TrajectorySample> {
    let quarter = duration_s / 4.0;
    let seg = |yaw_deg_per_s: f64, forward: f64| SegmentDefinition {
        duration_s: quarter,
        angular_rate_deg_per_s: [0.0, 0.0, yaw_deg_per_s],
        body_acceleration_m_per_s2: Some([forward, 0.0, 0.0]),
        ..Default::default()
    };
    samples(vec![seg(0.0, 0.2), seg(6.0, 0.0), seg(-6.0, 0.05), seg(0.0, -0.2)])
}

/// An xsens-like axis as the filter models it.
fn gyro_model() -> AxisModel {
    AxisModel {
        white_noise_density: 4.3e-2f64.to_radians(),
        bias_sigma: 0.05f64.to_radians(),
        bias_tau_s: 200.0,
        bias_random_walk_per_sqrt_s: 0.0,
        initial_bias_sigma: 0.1f64.to_radians(),
        bandwidth_hz: 0.0,
    }
}

fn accel_model() -> AxisModel {
    AxisModel {
        white_noise_density: 2e-3,
        bias_sigma: 5e-3,
        bias_tau_s: 300.0,
        bias_random_walk_per_sqrt_s: 0.0,
        initial_bias_sigma: 0.02,
        bandwidth_hz: 0.0,
    }
}

fn model() -> SensorModel {
    SensorModel { gyro: [gyro_model(); 3], accel: [accel_model(); 3] }
}

fn config(kind: MechanizationKind, imus: usize) -> NavigatorConfig {
    NavigatorConfig {
        mechanization: kind,
        imus: vec![NavImu { body_from_sensor: UnitQuaternion::identity(), model: model() }; imus],
        imu_period_s: DT_S,
        gps_lever_arm_b_m: Vector3::zeros(),
        initial_uncertainty: InitialUncertainty::default(),
        fdi: FdiSettings::default(),
        propagation_period_s: 0.1,
    }
}

fn normal(rng: &mut ChaCha8Rng) -> f64 {
    StandardNormal.sample(rng)
}

/// A sensor axis exactly as the filter models it: white noise, a
/// Gauss–Markov bias in its steady state and a turn-on bias.
struct TruthAxis {
    model: AxisModel,
    bias: f64,
}

impl TruthAxis {
    fn new(model: AxisModel, rng: &mut ChaCha8Rng) -> Self {
        Self { model, bias: model.bias_sigma_at_start() * normal(rng) }
    }

    fn read(&mut self, ideal: f64, rng: &mut ChaCha8Rng) -> f64 {
        let m = self.model;
        // The turn-on part is a constant; only the Gauss–Markov part decays.
        // Keeping them as one state decaying at β is the filter's model.
        let phi = (-DT_S / m.bias_tau_s).exp();
        self.bias = phi * self.bias + m.bias_sigma * (1.0 - phi * phi).sqrt() * normal(rng);
        ideal + self.bias + m.white_noise_density / DT_S.sqrt() * normal(rng)
    }
}

/// The initial estimate: the truth moved by a draw of the filter's initial
/// uncertainty.
fn perturbed(truth: &NavState, u: &InitialUncertainty, rng: &mut ChaCha8Rng) -> NavState {
    let d =
        |s: [f64; 3], rng: &mut ChaCha8Rng| Vector3::new(s[0] * normal(rng), s[1] * normal(rng), s[2] * normal(rng));
    let dr = d(u.sigma_position_ned_m, rng);
    let dv = d(u.sigma_velocity_ned_m_per_s, rng);
    let phi = d(u.sigma_attitude_ned_rad, rng);
    NavState {
        position: earth::offset_position(&truth.position, &dr),
        velocity_ned_m_per_s: truth.velocity_ned_m_per_s + dv,
        // C_true = exp(φ) C_est.
        attitude: UnitQuaternion::from_scaled_axis(-phi) * truth.attitude,
    }
}

/// What one run recorded at each fix: the NEES after the update and the
/// update's NIS.
struct Run {
    nees: Vec<f64>,
    nis: Vec<f64>,
    last_errors: NavErrors,
}

/// Runs `nav` on `truth` with sensors matching the model, a GPS at 1 Hz.
fn run_model_matched(cfg: NavigatorConfig, truth: &[TrajectorySample], seed: u64) -> Run {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let n = cfg.imus.len();
    let mut axes: Vec<TruthAxis> = (0..n)
        .flat_map(|_| (0..3).map(|_| gyro_model()).chain((0..3).map(|_| accel_model())).collect::<Vec<_>>())
        .map(|m| TruthAxis::new(m, &mut rng))
        .collect();
    let gps_cfg = GpsConfig {
        rate_hz: 1.0,
        sigma_position_ned_m: [0.5, 0.5, 1.0],
        sigma_velocity_ned_m_per_s: [0.05, 0.05, 0.1],
        lever_arm_b_m: cfg.gps_lever_arm_b_m,
        ..Default::default()
    };
    let per_fix = gps_cfg.imu_samples_per_fix(1.0 / DT_S) as usize;
    let mut gps = GpsReceiver::new(gps_cfg, ChaCha8Rng::seed_from_u64(seed ^ 0x9e37));
    let initial = perturbed(&truth[0].state, &cfg.initial_uncertainty, &mut rng);
    let mut nav = Navigator::new(cfg, initial).unwrap();
    let placement = ImuPlacement::default();
    let mut out = Run { nees: Vec::new(), nis: Vec::new(), last_errors: NavErrors::between(&initial, &truth[0].state) };
    let (mut gyro, mut accel) = (vec![Vector3::zeros(); n], vec![Vector3::zeros(); n]);
    for k in 1..truth.len() {
        let perfect = placement.reading(&truth[k - 1], &truth[k]);
        for i in 0..n {
            for a in 0..3 {
                gyro[i][a] = axes[6 * i + a].read(perfect.gyro_rad_per_s[a], &mut rng);
                accel[i][a] = axes[6 * i + 3 + a].read(perfect.accel_m_per_s2[a], &mut rng);
            }
        }
        nav.imu(&gyro, &accel);
        if k % per_fix == 0
            && let Some(fix) = gps.fix(&truth[k])
        {
            out.nis.push(nav.gps(&fix).nis);
            let e = NavErrors::between(nav.state(), &truth[k].state);
            out.nees.push(nees(&e, &nav.nav_covariance()).all);
            out.last_errors = e;
        }
    }
    out
}

/// The mean over runs at each epoch, then over epochs, and the two-sided
/// 95 % band of a one-epoch mean over `runs` runs of a χ²(dof) variable.
fn mean_and_band(values: &[Vec<f64>], dof: f64) -> (f64, f64, f64) {
    let runs = values.len() as f64;
    let epochs = values[0].len();
    let per_epoch: Vec<f64> = (0..epochs).map(|e| values.iter().map(|r| r[e]).sum::<f64>() / runs).collect();
    let mean = per_epoch.iter().sum::<f64>() / epochs as f64;
    let chi = ChiSquared::new(dof * runs).unwrap();
    (mean, chi.inverse_cdf(0.025) / runs, chi.inverse_cdf(0.975) / runs)
}

/// The target of issue 15: on fault-free single navigation with sensors
/// that match its model, the average NEES (9 states) and NIS (6) lie in the
/// 95 % χ² band of 30 Monte Carlo runs.
#[test]
fn single_navigation_is_consistent_nees_and_nis_in_the_chi_square_band() {
    let truth = skiing(200.0);
    let mut cfg = config(MechanizationKind::Single, 1);
    // A lever arm exercises the attitude and gyro-bias columns of H.
    cfg.gps_lever_arm_b_m = Vector3::new(0.3, 0.0, -1.0);
    let runs: Vec<Run> = (0..30).map(|s| run_model_matched(cfg.clone(), &truth, 100 + s)).collect();
    let nees: Vec<Vec<f64>> = runs.iter().map(|r| r.nees.clone()).collect();
    let nis: Vec<Vec<f64>> = runs.iter().map(|r| r.nis.clone()).collect();
    let (m, lo, hi) = mean_and_band(&nees, 9.0);
    eprintln!("single: average NEES {m:.2} in [{lo:.2}, {hi:.2}]?");
    assert!(m > lo && m < hi, "average NEES {m:.2} outside the 95 % band [{lo:.2}, {hi:.2}]");
    let (m, lo, hi) = mean_and_band(&nis, 6.0);
    eprintln!("single: average NIS {m:.2} in [{lo:.2}, {hi:.2}]?");
    assert!(m > lo && m < hi, "average NIS {m:.2} outside the 95 % band [{lo:.2}, {hi:.2}]");
}

/// The redundant mechanizations stay consistent too (fewer runs: a looser
/// check that would still catch a wrong noise or bias model).
#[test]
fn synthetic_and_extended_navigation_are_consistent() {
    let truth = skiing(120.0);
    for kind in [MechanizationKind::Synthetic, MechanizationKind::Extended] {
        let cfg = config(kind, 4);
        let runs: Vec<Run> = (0..12).map(|s| run_model_matched(cfg.clone(), &truth, 500 + s)).collect();
        let nees: Vec<Vec<f64>> = runs.iter().map(|r| r.nees.clone()).collect();
        let (m, lo, hi) = mean_and_band(&nees, 9.0);
        eprintln!("{}: average NEES {m:.2} in [{lo:.2}, {hi:.2}]?", kind.name());
        assert!(m > lo && m < hi, "{}: average NEES {m:.2} outside [{lo:.2}, {hi:.2}]", kind.name());
    }
}

/// Perfect sensors but for a constant bias on each accelerometer's z (down,
/// at rest): the vertical channel makes it observable through the GPS, and
/// each mechanization must find its own closed form: single the first
/// IMU's bias, synthetic the mean of the four (what the fused triad reads),
/// extended every one of them (the parity space measures their
/// differences, the GPS their mean).
#[test]
fn each_mechanization_finds_the_bias_its_closed_form_says() {
    let truth = still(300.0);
    let biases = [0.02, -0.01, 0.03, 0.0];
    let mean = biases.iter().sum::<f64>() / 4.0;
    let placement = ImuPlacement::default();
    let gps_cfg = GpsConfig {
        rate_hz: 1.0,
        sigma_position_ned_m: [0.1; 3],
        sigma_velocity_ned_m_per_s: [0.02; 3],
        ..Default::default()
    };
    for kind in MechanizationKind::ALL {
        let mut nav = Navigator::new(config(kind, 4), truth[0].state).unwrap();
        // No noise at all: the fixes are the truth.
        let mut gps = GpsReceiver::new(
            GpsConfig { sigma_position_ned_m: [0.0; 3], sigma_velocity_ned_m_per_s: [0.0; 3], ..gps_cfg.clone() },
            ChaCha8Rng::seed_from_u64(1),
        );
        for k in 1..truth.len() {
            let r = placement.reading(&truth[k - 1], &truth[k]);
            let gyro = vec![r.gyro_rad_per_s; 4];
            let accel: Vec<Vector3<f64>> =
                biases.iter().map(|b| r.accel_m_per_s2 + Vector3::new(0.0, 0.0, *b)).collect();
            nav.imu(&gyro, &accel);
            if k % 100 == 0 {
                let mut fix = gps.fix(&truth[k]).unwrap();
                fix.sigma_position_ned_m = Vector3::from(gps_cfg.sigma_position_ned_m);
                fix.sigma_velocity_ned_m_per_s = Vector3::from(gps_cfg.sigma_velocity_ned_m_per_s);
                nav.gps(&fix);
            }
        }
        let (_, accel) = nav.bias_states();
        let body_z = nav.body_biases().1.z;
        match kind {
            MechanizationKind::Single => assert!((accel[2] - biases[0]).abs() < 1e-3, "single: {accel:?}"),
            MechanizationKind::Synthetic => assert!((body_z - mean).abs() < 1e-3, "synthetic: {body_z}"),
            MechanizationKind::Extended => {
                for (i, b) in biases.iter().enumerate() {
                    assert!((accel[3 * i + 2] - b).abs() < 1e-3, "extended IMU {i}: {} vs {b}", accel[3 * i + 2]);
                }
                assert!((body_z - mean).abs() < 1e-3, "extended: {body_z}");
            }
        }
        assert_eq!(nav.fdi().excluded, vec![], "{}: a bias spread of 4 cm/s² is no fault here", kind.name());
    }
}

/// Sensors behind a first-order bandwidth (40 Hz gyro, 30 Hz accelerometer,
/// as the MT-i's) on a slalom of 30 °/s turns: told the bandwidth, every
/// mechanization undoes the lag to rounding; not told, the attitude trails
/// by ω·delay (≈ 0.5 mrad) and the velocity by about a·delay, whatever the
/// number of IMUs, since the lag is the same in every one.
#[test]
fn the_bandwidth_lag_is_undone_when_the_filter_knows_it() {
    let turn = |yaw_deg_per_s: f64| SegmentDefinition {
        duration_s: 3.0,
        angular_rate_deg_per_s: [0.0, 0.0, yaw_deg_per_s],
        body_acceleration_m_per_s2: Some([0.0, yaw_deg_per_s.to_radians() * 12.0, 0.0]),
        ..Default::default()
    };
    let push =
        SegmentDefinition { duration_s: 6.0, body_acceleration_m_per_s2: Some([2.0, 0.0, 0.0]), ..Default::default() };
    let truth = samples(vec![push, turn(30.0), turn(-30.0), turn(30.0)]);
    let lag = |bandwidth_hz: f64| 1.0 - (-2.0 * std::f64::consts::PI * bandwidth_hz * DT_S).exp();
    let (alpha_gyro, alpha_accel) = (lag(40.0), lag(30.0));
    let placement = ImuPlacement::default();
    for kind in MechanizationKind::ALL {
        let mut worst = [[0.0f64; 2]; 2];
        for (told, w) in [true, false].into_iter().zip(worst.iter_mut()) {
            let mut cfg = config(kind, 4);
            for imu in &mut cfg.imus {
                imu.model.gyro.iter_mut().for_each(|a| a.bandwidth_hz = if told { 40.0 } else { 0.0 });
                imu.model.accel.iter_mut().for_each(|a| a.bandwidth_hz = if told { 30.0 } else { 0.0 });
            }
            let mut nav = Navigator::new(cfg, truth[0].state).unwrap();
            let (mut gyro, mut accel) = (None::<Vector3<f64>>, None::<Vector3<f64>>);
            for k in 1..truth.len() {
                let r = placement.reading(&truth[k - 1], &truth[k]);
                let g = gyro.map_or(r.gyro_rad_per_s, |y| y + alpha_gyro * (r.gyro_rad_per_s - y));
                let a = accel.map_or(r.accel_m_per_s2, |y| y + alpha_accel * (r.accel_m_per_s2 - y));
                (gyro, accel) = (Some(g), Some(a));
                nav.imu(&[g; 4], &[a; 4]);
                let e = NavErrors::between(nav.state(), &truth[k].state);
                w[0] = w[0].max(e.attitude_ned_rad.norm());
                w[1] = w[1].max(e.velocity_ned_m_per_s.norm());
            }
        }
        let [[att_told, vel_told], [att_not, vel_not]] = worst;
        println!(
            "{}: attitude {att_told:.2e} vs {att_not:.2e} rad, velocity {vel_told:.2e} vs {vel_not:.2e} m/s",
            kind.name()
        );
        assert!(att_not > 3e-4 && vel_not > 3e-3, "{}: the lag should show untold", kind.name());
        assert!(att_told < 1e-2 * att_not, "{}: attitude {att_told:e} told, {att_not:e} not", kind.name());
        assert!(vel_told < 1e-2 * vel_not, "{}: velocity {vel_told:e} told, {vel_not:e} not", kind.name());
    }
}

/// A 5 °/s step on one gyro axis of three aligned IMUs is isolated and
/// excluded within the persistence, by the cascade and the parallel FDI; a
/// dead accelerometer axis is excluded at its first NaN.
#[test]
fn faults_are_isolated_and_excluded() {
    let truth = skiing(40.0);
    let placement = ImuPlacement::default();
    for kind in [MechanizationKind::Synthetic, MechanizationKind::Extended] {
        let mut rng = ChaCha8Rng::seed_from_u64(7);
        let mut nav = Navigator::new(config(kind, 3), truth[0].state).unwrap();
        for k in 1..truth.len() {
            let r = placement.reading(&truth[k - 1], &truth[k]);
            let t = truth[k].time_s;
            let mut gyro = vec![r.gyro_rad_per_s; 3];
            let mut accel = vec![r.accel_m_per_s2; 3];
            for v in gyro.iter_mut() {
                *v += Vector3::from_fn(|_, _| normal(&mut rng)) * (gyro_model().white_noise_density / DT_S.sqrt());
            }
            for v in accel.iter_mut() {
                *v += Vector3::from_fn(|_, _| normal(&mut rng)) * (accel_model().white_noise_density / DT_S.sqrt());
            }
            if t > 10.0 {
                gyro[1].y += 5f64.to_radians();
            }
            if t > 20.0 {
                accel[2].x = f64::NAN;
            }
            nav.imu(&gyro, &accel);
        }
        let ex = &nav.fdi().excluded;
        assert_eq!(ex.len(), 2, "{}: {ex:?}", kind.name());
        assert_eq!((ex[0].imu, ex[0].axis, ex[0].gyro), (1, 1, true), "{}: {ex:?}", kind.name());
        assert!(ex[0].time_s > 10.0 && ex[0].time_s < 10.2, "{}: {ex:?}", kind.name());
        assert_eq!((ex[1].imu, ex[1].axis, ex[1].gyro), (2, 0, false), "{}: {ex:?}", kind.name());
        assert!((ex[1].time_s - 20.01).abs() < 1e-9, "{}: {ex:?}", kind.name());
        assert!(nav.state().velocity_ned_m_per_s.iter().all(|v| v.is_finite()));
    }
}

#[test]
fn bad_configurations_are_refused_with_the_field() {
    let initial = still(1.0)[0].state;
    let mut c = config(MechanizationKind::Single, 1);
    c.propagation_period_s = 0.015;
    let e = Navigator::new(c, initial).unwrap_err().to_string();
    assert!(e.contains("propagation_period_s") && e.contains("whole number"), "{e}");
    let mut c = config(MechanizationKind::Extended, 2);
    c.fdi.pfa = 1.5;
    assert!(Navigator::new(c, initial).unwrap_err().to_string().contains("fdi.pfa"));
    let mut c = config(MechanizationKind::Synthetic, 2);
    c.imus[1].model.accel[2].white_noise_density = f64::NAN;
    let e = Navigator::new(c, initial).unwrap_err();
    assert!(matches!(e, NavigatorError::AxisModel(AxisModelError::WhiteNoiseDensity { .. })), "{e:?}");
    assert_eq!(e.to_string(), "imus[1].accel[2].white_noise_density = NaN must be finite and > 0");
    let mut c = config(MechanizationKind::Extended, 2);
    c.imus[0].model.gyro[1].bias_tau_s = 0.0;
    let e = Navigator::new(c, initial).unwrap_err().to_string();
    assert_eq!(e, "imus[0].gyro[1].bias_tau_s = 0 must be finite and > 0");
    let mut c = config(MechanizationKind::Single, 1);
    c.imus.clear();
    assert!(Navigator::new(c, initial).is_err());
}

/// State sizes: 9 + 6 for single and synthetic, 9 + 6n for extended.
#[test]
fn the_extended_state_carries_every_axis_bias() {
    let initial = still(1.0)[0].state;
    assert_eq!(Navigator::new(config(MechanizationKind::Single, 4), initial).unwrap().state_len(), 15);
    assert_eq!(Navigator::new(config(MechanizationKind::Synthetic, 4), initial).unwrap().state_len(), 15);
    assert_eq!(Navigator::new(config(MechanizationKind::Extended, 10), initial).unwrap().state_len(), 69);
}
