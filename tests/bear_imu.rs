//! The BEAR measuring itself with a body IMU and tread odometry (issue #5):
//! the IMU's pitch against the truth, the post-impact error of
//! `bear_impact`, and what the estimators make of it.

use closed_loop_tests::{compare_all, load, rms, scratch_dir};
use testbed::commands::run::{RunOptions, run};
use testbed::report::CompareReport;

/// `(t, pitch_true_deg, pitch_imu_deg)` of one recorded variant.
fn pitch_trace(variant: &str) -> Vec<(f64, f64, f64)> {
    let s = load("bear_impact.toml");
    let out = scratch_dir(&format!("bear-imu-{variant}"));
    run(&s, &RunOptions { out: out.clone(), variants: vec![variant.into()], ..RunOptions::default() }).unwrap();
    let mut reader = csv::Reader::from_path(out.join("bear_impact").join(variant).join("timeseries.csv")).unwrap();
    let h = reader.headers().unwrap().clone();
    let col = |name: &str| h.iter().position(|c| c == name).unwrap();
    let (t, theta, pitch) = (col("t_s"), col("theta_true_deg"), col("pitch_imu_deg"));
    let trace = reader
        .records()
        .map(|r| r.unwrap())
        .map(|r| (r[t].parse().unwrap(), 90.0 - r[theta].parse::<f64>().unwrap(), r[pitch].parse().unwrap()))
        .collect();
    let _ = std::fs::remove_dir_all(&out);
    trace
}

fn errors_in(trace: &[(f64, f64, f64)], from_s: f64, to_s: f64) -> Vec<f64> {
    trace.iter().filter(|(t, ..)| *t >= from_s && *t < to_s).map(|(_, truth, imu)| imu - truth).collect()
}

/// Before the strike the 3DM-GX1 reads the body's pitch to a fraction of a
/// degree while the treads balance it; the strike leaves its attitude
/// output ≈10° off (the parametric model, as the paper measured), decaying
/// at ≈0.9 °/s; with the model off, what emerges on this rigid body is
/// small, because the strike turns it far inside the gyros' range.
#[test]
fn the_body_imu_reads_the_pitch_and_takes_the_post_impact_error() {
    let with_shock = pitch_trace("imu_kf");
    let before = errors_in(&with_shock, 1.0, 10.0);
    let rms_before = (before.iter().map(|e| e * e).sum::<f64>() / before.len() as f64).sqrt();
    assert!(rms_before < 0.3, "pitch error before the strike, RMS {rms_before}°");
    let after = errors_in(&with_shock, 10.0, 12.0);
    let max_after = after.iter().fold(0.0f64, |m, e| m.max(e.abs()));
    // Paper §4.2 takes 10°; Table 1's band is 9.66–12.46°.
    assert!((9.0..=12.5).contains(&max_after), "max error after the strike {max_after}°");
    // Decay: the mean error 4–6 s after the strike against 0–2 s.
    let mean = |v: &[f64]| v.iter().sum::<f64>() / v.len() as f64;
    let slope = (mean(&errors_in(&with_shock, 14.0, 16.0)) - mean(&errors_in(&with_shock, 10.0, 12.0))) / 4.0;
    assert!((-1.1..=-0.7).contains(&slope), "decay {slope} °/s (Table 1: −0.79 … −1.08)");

    let emergent = pitch_trace("imu_kf_emergent");
    let max_emergent = errors_in(&emergent, 10.0, 20.0).iter().fold(0.0f64, |m, e| m.max(e.abs()));
    assert!(max_emergent < 3.0, "emergent error {max_emergent}°: the gyros never clip on this strike");
}

/// What the estimators make of it (mean of 5 trials over 10–40 s, the
/// strike at 10 s): the KF beats the raw path even struck; the 10° error
/// costs the KF about twice what the strike alone costs; and the paper's
/// remedy, R raised after the strike, costs more than it saves on a robot
/// the strike also pushes, because the filter then follows its model, which
/// does not know the push.
#[test]
fn bear_impact_raw_vs_kf_vs_raised_r() {
    let s = load("bear_impact.toml");
    let report = compare_all(&s);
    let (raw, kf, raised, aware, adaptive, emergent) = (
        rms(&report, "imu_raw"),
        rms(&report, "imu_kf"),
        rms(&report, "imu_kf_raised_r"),
        rms(&report, "imu_kf_impact_aware"),
        rms(&report, "imu_kf_adaptive"),
        rms(&report, "imu_kf_emergent"),
    );
    println!(
        "raw {raw:.3e} kf {kf:.3e} raised {raised:.3e} aware {aware:.3e} adaptive {adaptive:.3e} emergent {emergent:.3e}"
    );
    assert!(kf < 0.9 * raw, "KF {kf} vs raw {raw}");
    assert!(emergent < 0.7 * kf, "without the 10° error {emergent} vs with it {kf}");
    assert!(raised > 1.3 * kf, "raised R {raised} vs nominal {kf}");
    // Raising q with R: the filter follows the gyro and the odometry through
    // the push, and ends below even the run without the 10° error.
    assert!(aware < 0.6 * kf && aware < emergent, "R and q raised {aware} vs {kf}, {emergent}");
    // The filter that opens that window from its own innovations does as
    // well as the one told when the strike comes.
    assert!((adaptive - aware).abs() < 0.1 * aware, "NIS-triggered {adaptive} vs scheduled {aware}");
    // Every figure is the robot standing through the strike.
    for v in [raw, kf, raised, aware, adaptive, emergent] {
        assert!(v < 0.25, "{v}");
    }
}

/// Issue #25's post-strike yardstick on `bear_impact`: every struck row
/// says how far the robot went and when it was back within 1 cm for good.
/// The windows that raise R and q bring it back in ≈2.4 s on every trial;
/// the nominal KF, believing the offset reading, leaves it swinging by
/// several centimetres to the end (30 s after the strike) on every trial.
#[test]
fn bear_impact_recovery_after_the_strike() {
    let s = load("bear_impact.toml");
    let report = compare_all(&s);
    for r in &report.rows {
        let rec = r.recovery.unwrap_or_else(|| panic!("{}: a struck row without its recovery", r.variant));
        assert_eq!((rec.strike_time_s, rec.trials), (10.0, 5), "{}", r.variant);
        // The strike moves every robot ≈18 cm; what the estimators add on
        // top of that is the gap to the oracles (`drift_kf` and the IMM add
        // nothing with PD).
        let floor = ["oracle", "imu_drift", "imu_imm"].iter().any(|p| r.variant.starts_with(p));
        let floor = if floor { 0.15 } else { 0.2 };
        assert!((floor..0.5).contains(&rec.peak_error_m), "{}: peak {} m", r.variant, rec.peak_error_m);
    }
    let rec = |v: &str| closed_loop_tests::row(&report, v).recovery.unwrap();
    for v in ["imu_kf_impact_aware", "imu_kf_adaptive"] {
        let r = rec(v);
        let back = r.recovery_time_s.unwrap_or_else(|| panic!("{v} never recovered"));
        println!("{v}: peak {:.3} m, back within 1 cm after {back:.2} s", r.peak_error_m);
        assert_eq!(r.recovered_trials, 5, "{v}");
        assert!((1.5..4.0).contains(&back), "{v}: {back} s");
        assert!(r.peak_error_m < rec("imu_kf").peak_error_m, "{v} goes less far than the nominal KF");
    }
    let kf = rec("imu_kf");
    assert_eq!((kf.recovered_trials, kf.recovery_time_s), (0, None), "the nominal KF: {kf:?}");
    // An unstruck scenario has no recovery to report.
    let balance = load("bear_balance.toml");
    let one = testbed::commands::compare::compare(
        &balance,
        &testbed::commands::compare::CompareOptions { trials: Some(1), ..Default::default() },
    )
    .unwrap();
    assert!(one.rows.iter().all(|r| r.recovery.is_none()));
    let json = serde_json::to_value(&one).unwrap();
    assert!(json["rows"][0].get("recovery").is_none(), "absent, not null, from an unstruck row's JSON");
}

/// `(t, [x_cm, ẋ_cm, x_zmp] true, the same measured)` of one variant's
/// trial-0 run of a direct-state scenario.
fn state_trace(scenario: &str, variant: &str) -> Vec<(f64, [f64; 3], [f64; 3])> {
    let s = load(&format!("{scenario}.toml"));
    let out = scratch_dir(&format!("bear-oracle-{variant}"));
    run(&s, &RunOptions { out: out.clone(), variants: vec![variant.into()], ..RunOptions::default() }).unwrap();
    let mut reader = csv::Reader::from_path(out.join(scenario).join(variant).join("timeseries.csv")).unwrap();
    let h = reader.headers().unwrap().clone();
    let col = |name: &str| h.iter().position(|c| c == name).unwrap_or_else(|| panic!("no column {name}"));
    let truth = [col("x_cm_true_m"), col("x_cm_dot_true_m_per_s"), col("x_zmp_true_m")];
    let meas = [col("x_cm_meas_m"), col("x_cm_dot_meas_m_per_s"), col("x_zmp_meas_m")];
    let t = col("t_s");
    let trace = reader
        .records()
        .map(|r| r.unwrap())
        .map(|r| {
            let f = |i: usize| r[i].parse::<f64>().unwrap();
            (f(t), truth.map(f), meas.map(f))
        })
        .collect();
    let _ = std::fs::remove_dir_all(&out);
    trace
}

/// The oracle really is the oracle: at every controller sample (10 ms,
/// every tenth 1-ms step) its three measurements are the true states bit
/// for bit, and in between they hold the last sample, through the strike
/// and to the end. A noisy sensor fails this at the first sample.
#[test]
fn the_oracle_measures_the_true_states() {
    for variant in ["oracle_pd_kf", "oracle_mpc"] {
        let trace = state_trace("bear_impact", variant);
        assert!(trace.last().unwrap().0 > 39.99, "{variant}: the whole run, standing");
        for (k, (t, _, meas)) in trace.iter().enumerate() {
            let sample = &trace[k - k % 10];
            assert_eq!(*meas, sample.1, "{variant} at t = {t} s: measured {meas:?}, true at the sample {:?}", sample.1);
        }
    }
    // The same check fails at once for the paper's noisy direct-state sensor.
    let noisy = state_trace("bear_balance", "rapier_kf");
    assert!(noisy.iter().step_by(10).take(3).all(|(_, truth, meas)| truth.iter().zip(meas).all(|(a, b)| a != b)));
}

/// Issue #25's yardstick: each law against its oracles on `bear_impact`
/// (mean of the scenario's 5 trials, RMS of the true CM over 10–40 s).
///
/// - Fed the true states straight, the PD → ZMP → P law falls on every
///   trial: its gains were set with the filter's lag in the loop. Through
///   the nominal KF the same states keep it up, ≈2.2 cm, the better oracle.
/// - The MPC-ZMP law stands either way; through the KF it does better,
///   ≈3.1 cm against ≈6.7 cm straight.
///
/// The tolerances are ±15 %: the five trials' spread of each figure is
/// 3–8 % (their draws of IMU and odometry noise), and these pin the gap the
/// impact-aware estimators must close, not its last digit.
#[test]
fn bear_impact_against_the_oracles() {
    let s = load("bear_impact.toml");
    let report = compare_all(&s);
    let row = |v: &str| closed_loop_tests::row(&report, v);
    assert_eq!(row("oracle_pd").fell_trials, 5, "fed the true states straight, PD falls on every trial");
    let near = |v: &str, expected_m: f64| {
        let got = rms(&report, v);
        assert!((got - expected_m).abs() <= 0.15 * expected_m, "{v}: {got} m against {expected_m} m ± 15 %");
        got
    };
    let oracle_pd = near("oracle_pd_kf", 2.24e-2);
    let oracle_mpc = near("oracle_mpc_kf", 3.10e-2);
    near("oracle_mpc", 6.74e-2);
    // The baselines (the NIS-opened window and the nominal KF) against the
    // better oracle of their law: the gap `drift_kf` is measured on.
    let pd = rms(&report, "imu_kf_adaptive").min(rms(&report, "imu_kf_impact_aware"));
    let mpc = rms(&report, "imu_kf_mpc").min(rms(&report, "imu_kf_adaptive_mpc"));
    println!("gap to the oracle: PD {:.2}× ({pd:.4} m), MPC {:.2}× ({mpc:.4} m)", pd / oracle_pd, mpc / oracle_mpc);
    for (law, ratio) in [("PD", pd / oracle_pd), ("MPC", mpc / oracle_mpc)] {
        assert!((1.3..2.0).contains(&ratio), "{law}: {ratio}× the oracle");
    }
}

fn compare_some(
    s: &testbed::scenario::Scenario,
    variants: &[&str],
    seed: Option<u64>,
    trials: Option<u32>,
) -> CompareReport {
    testbed::commands::compare::compare(
        s,
        &testbed::commands::compare::CompareOptions {
            variants: variants.iter().map(|v| v.to_string()).collect(),
            seed,
            trials,
            ..Default::default()
        },
    )
    .unwrap()
}

/// `drift_kf`, the attitude's post-impact offset as a filter state that the
/// data open (issue #25), on `bear_impact` (5 trials) at the scenario's seed
/// and at another:
///
/// - With the PD law it does better than the better oracle (≈0.87×; the
///   oracle runs the nominal KF, which does not know the push): the issue's
///   target is ≤ 1.5×. It is back within 1 cm ≈2.2 s after the strike.
/// - With the MPC law it closes part of the gap (1.39× and 1.44× against
///   1.59× for the nominal KF); the issue's ≤ 1.25× is not met yet, and this
///   pins where it stands.
/// - It detects every strike within 20 ms, from the data alone, with no
///   false trigger.
///
/// Tolerances: ±15 % on the PD figure (its trials spread 3 %); the ratios'
/// bounds hold the measured values with 10 % to spare.
#[test]
fn drift_kf_against_the_oracles_on_two_seeds() {
    let s = load("bear_impact.toml");
    for seed in [None, Some(7)] {
        let report =
            compare_some(&s, &["imu_drift_kf", "imu_drift_kf_mpc", "oracle_pd_kf", "oracle_mpc_kf"], seed, None);
        let (pd, mpc) = (rms(&report, "imu_drift_kf"), rms(&report, "imu_drift_kf_mpc"));
        let (oracle_pd, oracle_mpc) = (rms(&report, "oracle_pd_kf"), rms(&report, "oracle_mpc_kf"));
        println!("seed {seed:?}: PD {:.2}× ({pd:.4} m), MPC {:.2}× ({mpc:.4} m)", pd / oracle_pd, mpc / oracle_mpc);
        assert!((pd - 1.94e-2).abs() <= 0.15 * 1.94e-2, "PD: {pd} m");
        assert!(pd <= 1.5 * oracle_pd, "PD: {pd} m against the oracle's {oracle_pd} m (target ≤ 1.5×)");
        assert!(mpc / oracle_mpc < 1.6, "MPC: {:.2}× the oracle", mpc / oracle_mpc);
        let rec = closed_loop_tests::row(&report, "imu_drift_kf").recovery.unwrap();
        assert_eq!(rec.recovered_trials, 5);
        assert!(rec.recovery_time_s.unwrap() < 3.0, "back within 1 cm after {:?} s", rec.recovery_time_s);
        for v in ["imu_drift_kf", "imu_drift_kf_mpc"] {
            let d = closed_loop_tests::row(&report, v).detection.unwrap_or_else(|| panic!("{v}: no detection figures"));
            assert_eq!((d.strikes, d.trials, d.detected, d.false_triggers), (1, 5, 5, 0), "{v}: {d:?}");
            assert!(d.latency_max_s.unwrap() <= 0.020 + 1e-9, "{v}: detected {:?} s after the strike", d.latency_max_s);
        }
        // The oracles detect nothing: they have no detector, and no figures.
        assert!(closed_loop_tests::row(&report, "oracle_pd_kf").detection.is_none());
    }
}

/// The IMM (issue #25): nominal, jump and post-impact modes switched by the
/// CM channel's likelihoods, on `bear_impact` (5 trials) at the scenario's
/// seed and at another. Measured: PD 2.003e-2 m (0.89× the better oracle)
/// and 2.040e-2 m (0.91×); MPC 3.148e-2 (1.02×) and 3.235e-2 (1.04×; seeds
/// 11 and 12345: 1.04×, 1.13×): the issue's ≤ 1.25× with the MPC and
/// ≤ 1.5× with PD are met. Every strike detected within 20 ms, no false
/// trigger.
///
/// Tolerances: ±15 % on the PD figure (its seeds differ by 2 %, its trials
/// by 3–8 %); the MPC bound is the target.
#[test]
fn imm_against_the_oracles_on_two_seeds() {
    let s = load("bear_impact.toml");
    for seed in [None, Some(7)] {
        let report = compare_some(&s, &["imu_imm", "imu_imm_mpc", "oracle_pd_kf", "oracle_mpc_kf"], seed, None);
        let (pd, mpc) = (rms(&report, "imu_imm"), rms(&report, "imu_imm_mpc"));
        let (oracle_pd, oracle_mpc) = (rms(&report, "oracle_pd_kf"), rms(&report, "oracle_mpc_kf"));
        println!("seed {seed:?}: PD {:.2}× ({pd:.4} m), MPC {:.2}× ({mpc:.4} m)", pd / oracle_pd, mpc / oracle_mpc);
        assert!((pd - 2.02e-2).abs() <= 0.15 * 2.02e-2, "PD: {pd} m");
        assert!(pd <= 1.5 * oracle_pd, "PD: {pd} m against the oracle's {oracle_pd} m (target ≤ 1.5×)");
        assert!(mpc <= 1.25 * oracle_mpc, "MPC: {:.2}× the oracle (target ≤ 1.25×)", mpc / oracle_mpc);
        for v in ["imu_imm", "imu_imm_mpc"] {
            let r = closed_loop_tests::row(&report, v);
            assert_eq!(r.fell_trials, 0, "{v}");
            let d = r.detection.as_ref().unwrap_or_else(|| panic!("{v}: no detection figures"));
            assert_eq!((d.strikes, d.trials, d.detected, d.false_triggers), (1, 5, 5, 0), "{v}: {d:?}");
            assert!(d.latency_max_s.unwrap() <= 0.020 + 1e-9, "{v}: detected {:?} s after the strike", d.latency_max_s);
        }
    }
}

/// The IMM's mode probability is recorded: 0 until it is armed, near 0
/// standing before the strike, near 1 within a second of it, a probability
/// throughout.
#[test]
fn the_imm_records_its_mode_probability() {
    let s = load("bear_impact.toml");
    let out = scratch_dir("bear-imm-probability");
    run(&s, &RunOptions { out: out.clone(), variants: vec!["imu_imm".into()], ..RunOptions::default() }).unwrap();
    let mut reader = csv::Reader::from_path(out.join("bear_impact/imu_imm/timeseries.csv")).unwrap();
    let h = reader.headers().unwrap().clone();
    let col = |name: &str| h.iter().position(|c| c == name).unwrap_or_else(|| panic!("no column {name}"));
    let (t, mu, n) = (col("t_s"), col("impact_probability"), col("impact_detections"));
    let rows: Vec<(f64, f64, f64)> = reader
        .records()
        .map(|r| r.unwrap())
        .filter(|r| !r[mu].is_empty())
        .map(|r| (r[t].parse().unwrap(), r[mu].parse().unwrap(), r[n].parse().unwrap()))
        .collect();
    let _ = std::fs::remove_dir_all(&out);
    assert!(rows.iter().all(|&(_, p, _)| (0.0..=1.0).contains(&p)), "a probability outside [0, 1]");
    assert!(rows.iter().filter(|r| r.0 < 1.0).all(|&(_, p, _)| p == 0.0), "unarmed, the chain cannot enter");
    let before: Vec<f64> = rows.iter().filter(|r| (5.0..9.9).contains(&r.0)).map(|r| r.1).collect();
    let mean_before = before.iter().sum::<f64>() / before.len() as f64;
    assert!(mean_before < 0.05, "standing: mean probability {mean_before}");
    let after = rows.iter().filter(|r| (10.5..11.0).contains(&r.0)).map(|r| r.1).fold(1.0, f64::min);
    assert!(after > 0.99, "half a second after the strike: {after}");
    assert_eq!(rows.last().unwrap().2, 1.0, "one impact declared");
}

/// No false trigger in quiet trials: `bear_impact` without its strike (the
/// same IMU and odometry sensing, so the same noise, start-up and balancing
/// the detectors see), 100 trials of 40 s of each detecting estimator. The
/// innovations of a standing robot stay far below the thresholds (the CM
/// channel's under 50 from 1 s on, against 200; the IMM's post-impact mode's
/// probability averages under 0.05 before the strike, against its 0.5), so
/// a single trigger here is a broken detector, not bad luck.
#[test]
fn no_false_trigger_in_100_quiet_trials() {
    let path = closed_loop_tests::scenario_path("bear_impact.toml");
    let text = std::fs::read_to_string(&path).unwrap();
    let (from, to) = (text.find("[[disturbances]]").unwrap(), text.find("[sensor]").unwrap());
    let quiet = format!("{}{}", &text[..from], &text[to..]);
    let s = testbed::scenario::parse(&path, &quiet).unwrap();
    let detectors = ["imu_drift_kf", "imu_drift_kf_mpc", "imu_imm", "imu_imm_mpc", "imu_kf_adaptive"];
    let report = compare_some(&s, &detectors, None, Some(100));
    for v in detectors {
        let r = closed_loop_tests::row(&report, v);
        assert_eq!(r.fell_trials, 0, "{v}");
        assert!(r.recovery.is_none(), "{v}: unstruck");
        let d = r.detection.unwrap_or_else(|| panic!("{v}: no detection figures"));
        assert_eq!((d.strikes, d.trials, d.detected), (0, 100, 0), "{v}: {d:?}");
        assert_eq!(d.false_triggers, 0, "{v}: {} false triggers in 100 quiet trials", d.false_triggers);
    }
}

/// `push-limit` on a strike scales the object's speed, its mass kept, and a
/// strike of no momentum is no strike at all (the probe that checks the
/// variant stands unstruck).
#[test]
fn a_strike_limit_scales_the_momentum() {
    use models::Disturbance;
    let s = load("bear_strikes.toml");
    let v = &closed_loop_tests::balance_of(&s).variants.as_slice()[0];
    let strike = |v: &cosim::experiments::balance::Variant| match v.truth.bear().unwrap().disturbances.as_slice() {
        [Disturbance::Strike { speed_m_per_s, mass_kg, .. }] => Some((*speed_m_per_s, *mass_kg)),
        [] => None,
        other => panic!("{other:?}"),
    };
    assert_eq!(strike(v), Some((-8.0, 5.0)));
    assert_eq!(strike(&cosim::studies::push_limit::pushed(v, 100.0)), Some((-20.0, 5.0)), "from +x, 100 kg·m/s");
    assert_eq!(strike(&cosim::studies::push_limit::pushed(v, 0.0)), None);
}

/// The largest strike each estimator survives on its IMU (`bear_strikes`,
/// 3 trials a probe, to 1 kg·m/s), against the better oracle of its law.
/// Measured (seed 2008): the oracles survive 103.9 (PD through the KF; 38.3
/// straight) and 141.4 kg·m/s (MPC straight; 137.5 through the KF).
///
/// - With the MPC, `drift_kf` and the IMM survive 138.3, 0.98 of the
///   oracle: the issue's ≥ 0.9 is met.
/// - With PD, the nominal KF survives 100.0 (0.96) but `drift_kf` only 53.1
///   (0.51), the IMM 51.6 and the NIS window 39.8: what makes them accurate after a strike
///   (the push let into the velocity estimate at once) takes away the lag
///   PD's gains rely on, as the oracle fed the true states straight shows
///   (38.3). The impact-aware estimators trade strike margin for accuracy
///   under this law.
#[test]
fn the_largest_strike_each_estimator_survives_against_the_oracles() {
    use testbed::commands::push_limit::{PushLimitArgs, execute};
    let s = load("bear_strikes.toml");
    let report = execute(&s, &PushLimitArgs::default()).unwrap();
    let row = |v: &str| report.rows.iter().find(|r| r.limit.variant == v).unwrap_or_else(|| panic!("no row {v}"));
    for r in &report.rows {
        println!(
            "{:<20} {:>6.1} kg·m/s, {:.2} of the oracle",
            r.limit.variant,
            r.limit.survived_n_s,
            r.ratio_to_oracle.unwrap()
        );
        let series = ["_three", "_then_push"].iter().any(|p| r.limit.variant.ends_with(p));
        let what = if series { "strikes" } else { "strike" };
        assert_eq!((r.limit.disturbance, r.limit.bound), (what, None), "{}", r.limit.variant);
        assert!(r.limit.fell_n_s - r.limit.survived_n_s <= 1.0, "{}: bisected to 1 kg·m/s", r.limit.variant);
        assert_eq!(r.oracle, r.limit.variant.starts_with("oracle"), "{}", r.limit.variant);
    }
    let near = |v: &str, expected: f64| {
        let got = row(v).limit.survived_n_s;
        assert!((got - expected).abs() <= 0.1 * expected, "{v}: {got} kg·m/s against {expected} ± 10 %");
    };
    near("oracle_pd_kf", 103.9);
    near("oracle_mpc", 141.4);
    assert_eq!(row("oracle_mpc").ratio_to_oracle, Some(1.0), "the better MPC oracle is the yardstick");
    assert!(row("imu_drift_kf_mpc").ratio_to_oracle.unwrap() >= 0.9, "MPC: the target");
    assert!(row("imu_imm_mpc").ratio_to_oracle.unwrap() >= 0.9, "MPC: the target");
    // The patterns, each against its own oracles. From the other side and
    // with a push after the strike, the MPC estimators keep ≥ 0.9; three
    // strikes 5 s apart bring the best (the IMM, which detects each) to
    // 0.76, the nominal KF to 0.67. PD's oracle through the KF survives its
    // 103.9 whatever the pattern; its estimators do not (0.24–0.50).
    for v in ["imu_drift_kf_mpc", "imu_imm_mpc"] {
        for p in ["_from_minus_x", "_then_push"] {
            let r = row(&format!("{v}{p}")).ratio_to_oracle.unwrap();
            assert!(r >= 0.9, "{v}{p}: {r} of the oracle");
        }
    }
    let three = |v: &str| row(&format!("{v}_three")).limit.survived_n_s;
    assert!((0.7..0.85).contains(&row("imu_imm_mpc_three").ratio_to_oracle.unwrap()), "three strikes, the IMM");
    assert!(three("imu_imm_mpc") > 1.05 * three("imu_kf_mpc"), "the IMM over the nominal KF under three strikes");
    for p in ["_three", "_from_minus_x", "_then_push"] {
        near(&format!("oracle_pd_kf{p}"), 103.9);
    }
    assert!(row("imu_kf").ratio_to_oracle.unwrap() >= 0.9, "PD: the nominal KF");
    let drift_pd = row("imu_drift_kf").ratio_to_oracle.unwrap();
    assert!((0.4..0.65).contains(&drift_pd), "PD: drift_kf at {drift_pd} of the oracle");
    assert!(row("oracle_pd").limit.survived_n_s < 0.5 * row("oracle_pd_kf").limit.survived_n_s, "PD needs the lag");
    // Against the literal oracle, the law fed the true states
    // straight (38.3 under every pattern with PD): PD's best estimator
    // survives 2.6× of it for one strike and 1.37× from −x, but 0.84 under
    // three strikes and a strike then a push; the MPC's best 0.79 under
    // three strikes (its straight oracle 130.5).
    let best = |law: &str, p: &str| {
        let names: &[&str] = if law == "pd" {
            &["imu_kf", "imu_drift_kf", "imu_imm"]
        } else {
            &["imu_kf_mpc", "imu_drift_kf_mpc", "imu_imm_mpc"]
        };
        names.iter().map(|v| row(&format!("{v}{p}")).limit.survived_n_s).fold(0.0, f64::max)
    };
    for p in ["", "_three", "_from_minus_x", "_then_push"] {
        near(&format!("oracle_pd{p}"), 38.3);
    }
    let to_straight = |law: &str, p: &str| {
        best(law, p) / row(&format!("oracle_{}{p}", if law == "pd" { "pd" } else { "mpc" })).limit.survived_n_s
    };
    assert!(to_straight("pd", "") > 2.0 && to_straight("pd", "_from_minus_x") > 1.2);
    for (law, p) in [("pd", "_three"), ("pd", "_then_push"), ("mpc", "_three")] {
        let r = to_straight(law, p);
        assert!((0.7..0.9).contains(&r), "{law}{p}: {r} of the straight oracle (the target's 0.9 not met)");
    }
}

/// `bear_strikes`' patterns at bear_impact's 40 kg·m/s (3 trials): every
/// strike of a series is detected by the impact-aware estimators with the
/// MPC (the drift state and the IMM re-open while still open), the push
/// after a strike is seen and counted apart (not as a false trigger), and
/// nothing fires at no event.
#[test]
fn each_strike_of_a_pattern_is_detected_and_a_push_is_no_false_trigger() {
    let s = load("bear_strikes.toml");
    let v = ["imu_drift_kf_mpc_three", "imu_imm_mpc_three", "imu_imm_mpc_then_push", "imu_drift_kf_mpc_then_push"];
    let report = compare_some(&s, &v, None, None);
    for name in v {
        let r = closed_loop_tests::row(&report, name);
        assert_eq!(r.fell_trials, 0, "{name}");
        let d = r.detection.unwrap_or_else(|| panic!("{name}: no detection figures"));
        let strikes = if name.ends_with("_three") { 3 } else { 1 };
        assert_eq!((d.strikes, d.detected, d.false_triggers), (strikes, 3 * strikes, 0), "{name}: {d:?}");
        let pushes = if name.ends_with("_then_push") { 3 } else { 0 };
        assert_eq!(d.at_pushes, pushes, "{name}: {d:?}");
    }
    let imm = closed_loop_tests::row(&report, "imu_imm_mpc_three").detection.unwrap();
    assert!(imm.latency_max_s.unwrap() <= 0.020 + 1e-9, "the IMM: {:?} s", imm.latency_max_s);
}

/// `[[variants.disturbances]]` replaces the file's `[[disturbances]]` for
/// that variant (an empty list: none), as `[[variants.faults]]` does.
#[test]
fn a_variant_brings_its_own_disturbances() {
    use models::Disturbance;
    let text = format!(
        "{}\n[[variants]]\nname = \"file\"\n\n[[variants]]\nname = \"none\"\ndisturbances = []\n\n[[variants]]\nname = \"two\"\n\
         [[variants.disturbances]]\nkind = \"strike\"\ntime_s = 5.0\nmass_kg = 2.0\nspeed_m_per_s = 4.0\n\
         [[variants.disturbances]]\nkind = \"impulse\"\ntime_s = 8.0\nimpulse_n_s = 10.0\n",
        "name = \"own\"\nduration_s = 10.0\n[plant]\ntruth = \"rapier\"\n\n[[disturbances]]\nkind = \"impulse\"\ntime_s = 2.0\nimpulse_n_s = 30.0\n"
    );
    let s = testbed::scenario::parse(std::path::Path::new("own.toml"), &text).unwrap_or_else(|e| panic!("{e}"));
    let b = closed_loop_tests::balance_of(&s);
    let of = |k: usize| b.variants.as_slice()[k].truth.bear().unwrap().disturbances.clone();
    assert!(matches!(of(0).as_slice(), [Disturbance::Impulse { impulse_n_s, .. }] if *impulse_n_s == 30.0));
    assert!(of(1).is_empty());
    assert!(matches!(
        of(2).as_slice(),
        [Disturbance::Strike { mass_kg, .. }, Disturbance::Impulse { impulse_n_s, .. }] if *mass_kg == 2.0 && *impulse_n_s == 10.0
    ));
}

/// `run` of a struck scenario's variants draws their post-strike window
/// beside their folders: one panel per law, each variant named in it; one
/// variant alone has nothing to be compared with and gets none.
#[test]
fn a_struck_run_draws_the_post_strike_window_of_every_variant() {
    let s = load("bear_impact.toml");
    let out = scratch_dir("bear-post-strike");
    let variants = ["imu_imm", "oracle_pd_kf", "imu_imm_mpc", "oracle_mpc_kf"].map(String::from).to_vec();
    run(&s, &RunOptions { out: out.clone(), variants, ..RunOptions::default() }).unwrap();
    let svg = std::fs::read_to_string(out.join("bear_impact/post_strike.svg")).unwrap();
    for text in ["pd_zmp law", "mpc_zmp law", "imu_imm_mpc", "oracle_pd_kf", "after the strike at 10 s"] {
        assert!(svg.contains(text), "post_strike.svg lacks `{text}`");
    }
    let alone = scratch_dir("bear-post-strike-alone");
    run(&s, &RunOptions { out: alone.clone(), variants: vec!["imu_imm".into()], ..RunOptions::default() }).unwrap();
    assert!(!alone.join("bear_impact/post_strike.svg").exists());
    let _ = std::fs::remove_dir_all(&out);
    let _ = std::fs::remove_dir_all(&alone);
}
