//! The redundant IMU array on the BEAR (issue #13 part 8): four 3DM-GX1s on
//! a tetrahedron, fused on the robot and checked by the parity test,
//! against one IMU and against faults. Figures are `bear_redundant.toml`'s.

use closed_loop_tests::{row, scenario_path};
use testbed::commands::compare::{CompareOptions, compare};
use testbed::report::CompareReport;
use testbed::scenario;

/// `bear_redundant.toml` with `edits` applied to its text (each a line
/// replaced by another), so that the test runs the file users run.
fn redundant_with(edits: &[(&str, &str)]) -> scenario::Scenario {
    let path = scenario_path("bear_redundant.toml");
    let mut text = std::fs::read_to_string(&path).unwrap();
    for (from, to) in edits {
        assert!(text.contains(from), "bear_redundant.toml has no `{from}`");
        text = text.replacen(from, to, 1);
    }
    scenario::parse(&path, &text).unwrap_or_else(|e| panic!("{e}"))
}

/// The common part of `bear_redundant.toml` (everything before its
/// variants) with `edits`, and `variants` instead of its own.
fn base_with(edits: &[(&str, &str)], variants: &str) -> scenario::Scenario {
    let path = scenario_path("bear_redundant.toml");
    let text = std::fs::read_to_string(&path).unwrap();
    let mut base = text[..text.find("[[variants]]").unwrap()].to_string();
    for (from, to) in edits {
        assert!(base.contains(from), "bear_redundant.toml has no `{from}` before its variants");
        base = base.replacen(from, to, 1);
    }
    scenario::parse(&path, &format!("{base}{variants}")).unwrap_or_else(|e| panic!("{e}"))
}

const SINGLE_AND_ARRAY: &str = "[[variants]]\nname = \"single_kf\"\n[variants.sensor]\nmeasurement = \"imu_odometry\"\n[[variants]]\nname = \"array_kf\"\n";

fn compare_variants(s: &scenario::Scenario, variants: &[&str], trials: u32) -> CompareReport {
    let opts = CompareOptions {
        trials: Some(trials),
        variants: variants.iter().map(|v| v.to_string()).collect(),
        ..Default::default()
    };
    compare(s, &opts).unwrap_or_else(|e| panic!("{e}"))
}

fn pitch_error(r: &CompareReport, variant: &str) -> f64 {
    row(r, variant).pitch_error_rms_deg.unwrap_or_else(|| panic!("{variant}: no pitch error"))
}

/// Target: the fault-free array's pitch error ≤ 0.75× the single IMU's
/// over bear_impact's pre-strike stretch once settled (5–10 s; the same
/// plant, IMU and start, without the strike), and its balance no worse.
/// Four triads average the noise to σ/2 (Eq. 13): measured 0.51×.
///
/// What remains: the same run on ideal sensors (no noise, no bias) leaves
/// the tilt filter's lag alone; the mean is the bias. Both are printed
/// beside the total.
#[test]
fn four_triads_halve_the_pitch_error_of_one_and_balance_no_worse() {
    let short = [("duration_s = 40.0", "duration_s = 10.0"), ("rms_end_s = 40.0", "rms_end_s = 10.0")];
    let pre_strike = base_with(&short, SINGLE_AND_ARRAY);
    let r = compare_variants(&pre_strike, &["single_kf", "array_kf"], 5);
    let (single, array) = (pitch_error(&r, "single_kf"), pitch_error(&r, "array_kf"));
    let ratio = array / single;
    let ideal = base_with(
        &[short[0], short[1], ("[imu_array.imu]\npreset = \"3dm-gx1\"", "[imu_array.imu]\npreset = \"ideal\"")],
        SINGLE_AND_ARRAY,
    );
    let lag = pitch_error(&compare_variants(&ideal, &["array_kf"], 1), "array_kf");
    eprintln!(
        "pitch error RMS over 5-10 s: single {single:.4}°, array {array:.4}° ({ratio:.2}×); of the array's, \
         filter lag {lag:.4}° (ideal sensors), noise and bias {:.4}°",
        (array * array - lag * lag).max(0.0).sqrt()
    );
    assert!(ratio <= 0.75, "array {array}° against single {single}°: {ratio:.2}×");
    assert!(lag < array, "ideal sensors leave less than noisy ones: {lag} vs {array}");
    let whole = redundant_with(&[]);
    let r = compare_variants(&whole, &["single_kf", "array_kf"], 5);
    let (single, array) = (row(&r, "single_kf").rms_m.unwrap(), row(&r, "array_kf").rms_m.unwrap());
    eprintln!("balance RMS over 5-40 s: single {single:.3e} m, array {array:.3e} m");
    assert!(array <= single, "array {array:e} m against single {single:e} m");
}

/// Without a fault the parity test alarms at its false-alarm probability:
/// P_FA = 1e-3 per sample lies in the 95 % Clopper–Pearson interval of
/// both channels' alarm rates over 60 trials (180 000 samples).
///
/// The calibration is 10 s here, not the scenario's 2 s: the mean residual
/// it learns from N samples carries σ/√N of noise, a fixed offset that
/// raises the false-alarm rate by ≈ r/N·(T/2r − ½) (5 % at N = 200, 1 % at
/// N = 1000), which 180 000 samples resolve.
#[test]
fn without_a_fault_the_test_alarms_at_its_false_alarm_probability() {
    let s = redundant_with(&[("calibration_s = 2.0", "calibration_s = 10.0")]);
    let r = compare_variants(&s, &["array_kf"], 60);
    let f = row(&r, "array_kf").fdi.as_ref().expect("FDI on");
    for (channel, rate) in [("gyro", &f.gyro_false_alarm), ("accel", &f.accel_false_alarm)] {
        eprintln!(
            "{channel}: {}/{} = {:.3e} [{:.3e}, {:.3e}]",
            rate.count, rate.of, rate.value, rate.ci_low, rate.ci_high
        );
        assert_eq!(rate.of, 60 * 3000, "{channel}: 30 s tested at 100 Hz per trial");
        assert!(rate.holds(1e-3), "{channel}: P_FA = 1e-3 outside [{:e}, {:e}]", rate.ci_low, rate.ci_high);
    }
    assert_eq!(f.wrong_exclusions, 0, "three false alarms running on one axis: none in 60 trials");
}

/// Target: a 10σ bias step on one gyro at 20 s is detected within 0.1 s
/// and isolated right in ≥ 99 % of 100 trials, and balance after it is ≤
/// 1.2× the fault-free array's; with FDI off the same fault is fused in and
/// its damage shows.
#[test]
fn a_ten_sigma_gyro_bias_is_caught_within_a_tenth_of_a_second() {
    let after = redundant_with(&[("rms_start_s = 5.0", "rms_start_s = 20.0")]);
    let r = compare_variants(&after, &["array_kf", "array_gyro_bias_fdi", "array_gyro_bias_nofdi"], 100);
    let f = row(&r, "array_gyro_bias_fdi").fdi.as_ref().expect("FDI on");
    let (detected, isolated) = (f.detected_within_0_1_s.unwrap(), f.isolated_right.unwrap());
    eprintln!(
        "detected within 0.1 s {}/{}, isolated right {}/{}, mean detection {:?} s, exclusion {:?} s",
        detected.count, detected.of, isolated.count, isolated.of, f.mean_detection_s, f.mean_exclusion_s
    );
    assert_eq!(f.faulted_trials, 100);
    assert!(detected.value >= 0.99, "detected within 0.1 s in {}/100", detected.count);
    assert!(isolated.value >= 0.99, "isolated right in {}/100", isolated.count);
    assert_eq!(f.wrong_exclusions, 0);
    let clean = row(&r, "array_kf").rms_m.unwrap();
    let caught = row(&r, "array_gyro_bias_fdi").rms_m.unwrap();
    let fused = row(&r, "array_gyro_bias_nofdi").rms_m.unwrap();
    eprintln!("balance RMS over 20-40 s: fault-free {clean:.3e}, caught {caught:.3e}, fused in {fused:.3e} m");
    assert!(caught <= 1.2 * clean, "after the fault {caught:e} m against {clean:e} m fault-free");
    assert!(fused > 5.0 * clean, "fused in, the bias must show: {fused:e} m against {clean:e} m");
}

/// Every fault kind on one axis of an array IMU is detected and isolated in
/// closed loop, and no healthy axis goes with it. The sizes are what each
/// kind needs to stand out of the noise within 10 s (σ per sample: 0.7 °/s,
/// 0.04 m/s²).
#[test]
fn each_fault_kind_is_detected_and_isolated() {
    let faults = [
        ("bias_step", "gyro", "x", "bias_sigmas = 8.0"),
        ("drift", "gyro", "y", "rate_rad_per_s2 = 0.05"),
        ("stuck", "gyro", "z", ""),
        ("noise", "gyro", "x", "factor = 10.0"),
        ("dead", "gyro", "z", "output = \"zero\""),
        ("dead", "accel", "x", "output = \"nan\""),
        ("scale_factor_step", "accel", "y", "step = 0.2"),
        ("bias_step", "accel", "z", "bias_sigmas = 10.0"),
    ];
    let mut variants = String::new();
    for (k, (kind, channel, axis, size)) in faults.iter().enumerate() {
        variants.push_str(&format!(
            "[[variants]]\nname = \"f{k}\"\n[[variants.faults]]\nimu = \"array2\"\nchannel = \"{channel}\"\naxis = \"{axis}\"\n\
             time_s = 20.0\nkind = \"{kind}\"\n{size}\n"
        ));
    }
    // A push at 24 s: a stuck axis shows only once the truth moves away
    // from the value it froze at, and balancing, the BEAR's rates stay
    // inside the gyros' noise.
    let push = "[[disturbances]]\nkind = \"impulse\"\ntime_s = 24.0\nimpulse_n_s = 40.0\n\n[sensor]";
    let s = base_with(
        &[("duration_s = 40.0", "duration_s = 30.0"), ("rms_end_s = 40.0", "rms_end_s = 30.0"), ("[sensor]", push)],
        &variants,
    );
    let r = compare(&s, &CompareOptions { trials: Some(1), ..Default::default() }).unwrap();
    for (k, (kind, channel, axis, _)) in faults.iter().enumerate() {
        let row = row(&r, &format!("f{k}"));
        let f = row.fdi.as_ref().unwrap();
        let what = format!("{kind} on array2 {channel} {axis}");
        assert!(row.failed_trials.is_empty(), "{what}: {:?}", row.failed_trials);
        assert_eq!(f.faulted_trials, 1, "{what}");
        assert_eq!(f.isolated_right.unwrap().count, 1, "{what}: not isolated ({:?})", f);
        assert_eq!(f.wrong_exclusions, 0, "{what}: a healthy axis excluded");
        eprintln!("{what}: detected after {:?} s, excluded after {:?} s", f.mean_detection_s, f.mean_exclusion_s);
    }
}

/// Four single-axis sensors (a cone of four) can detect but not isolate:
/// the fault is seen, nothing is excluded on a guess, and `check` says so.
#[test]
fn four_axes_detect_a_fault_and_do_not_guess_which() {
    let s = base_with(
        &[("layout = \"tetrahedron\"", "layout = \"cone\"\nn = 4")],
        "[[variants]]\nname = \"array_gyro_bias_fdi\"\n[[variants.faults]]\nimu = \"array1\"\nchannel = \"gyro\"\naxis = \"x\"\n\
         time_s = 20.0\nkind = \"bias_step\"\nbias_sigmas = 10.0\n",
    );
    let r = compare_variants(&s, &["array_gyro_bias_fdi"], 1);
    let f = row(&r, "array_gyro_bias_fdi").fdi.as_ref().unwrap();
    assert_eq!(f.detected_within_0_1_s.unwrap().count, 1, "{f:?}");
    assert_eq!(f.isolated_right.unwrap().count, 0, "four axes cannot isolate: {f:?}");
    assert_eq!(f.mean_exclusion_s, None, "nothing excluded: {f:?}");
    let check = testbed::commands::check::describe(&s);
    assert!(check.contains("detects, cannot isolate"), "{check}");
}

/// Noise from redundancy (Eq. 14–16) on the robot: a triad five times
/// noisier than its preset reads as the noisiest, and weighing each triad
/// by its live estimate takes back most of what the noisy one costs.
#[test]
fn live_noise_estimates_reweigh_a_noisy_triad() {
    let s = redundant_with(&[]);
    let r = compare_variants(&s, &["array_kf", "array_noisy_fixed", "array_noisy_adaptive"], 3);
    let (clean, fixed, adaptive) =
        (pitch_error(&r, "array_kf"), pitch_error(&r, "array_noisy_fixed"), pitch_error(&r, "array_noisy_adaptive"));
    eprintln!(
        "pitch error RMS: fault-free {clean:.4}°, noisy triad fixed weights {fixed:.4}°, adaptive {adaptive:.4}°"
    );
    assert!(fixed > 1.5 * clean, "a 5× noisier triad must show: {fixed} vs {clean}");
    assert!(adaptive < 0.7 * fixed, "adaptive weights must take back most of it: {adaptive} vs {fixed}");
    // The estimates themselves, from the recording.
    let out = closed_loop_tests::scratch_dir("noise-estimates");
    let opts = testbed::commands::run::RunOptions {
        out: out.clone(),
        variants: vec!["array_noisy_adaptive".into()],
        ..Default::default()
    };
    testbed::commands::run::run(&s, &opts).unwrap();
    let mut csv = csv::Reader::from_path(out.join("bear_redundant/array_noisy_adaptive/timeseries.csv")).unwrap();
    let header: Vec<String> = csv.headers().unwrap().iter().map(String::from).collect();
    let rows: Vec<csv::StringRecord> = csv.records().map(|r| r.unwrap()).collect();
    let mean_of = |name: &str| {
        let c = header.iter().position(|h| h == name).unwrap_or_else(|| panic!("no column {name}"));
        let v: Vec<f64> = rows.iter().skip(10_000).map(|r| r[c].parse::<f64>().unwrap()).collect();
        v.iter().sum::<f64>() / v.len() as f64
    };
    for channel in ["gyro_sigma_est_deg_per_s", "accel_sigma_est_m_per_s2"] {
        let noisy = mean_of(&format!("array2_{channel}"));
        for other in ["array1", "array3", "array4"] {
            let o = mean_of(&format!("{other}_{channel}"));
            assert!(noisy > 1.8 * o, "{channel}: array2 {noisy} against {other} {o}");
        }
    }
}
