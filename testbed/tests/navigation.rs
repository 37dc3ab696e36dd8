//! Closed-loop regression of the navigation experiment against the
//! redundant-IMU seed (§4.3 Table 2, §5.8, §5.9 Figs. 54–56), through the
//! same library calls as `testbed compare`. Each test prints its figures
//! beside the seed's.

use std::path::{Path, PathBuf};

use testbed::commands::compare::{CompareOptions, CompareOutput, execute};
use testbed::report::navigation::{Improvement, NavCompareReport};
use testbed::scenario;

fn scenario_file(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../scenarios").join(name)
}

fn compare_text(path: &Path, text: &str, variants: &[&str], tag: &str) -> NavCompareReport {
    let s = scenario::parse(path, text).unwrap_or_else(|e| panic!("{e}"));
    let out = std::env::temp_dir().join(format!("testbed-nav-{tag}-{}", std::process::id()));
    let opts =
        CompareOptions { variants: variants.iter().map(|v| v.to_string()).collect(), json: true, ..Default::default() };
    let r = match execute(&s, &opts, &out, true).unwrap_or_else(|e| panic!("{e}")) {
        CompareOutput::Navigation(r) => r,
        CompareOutput::Balance(_) => panic!("a navigation scenario compared as balance"),
    };
    let _ = std::fs::remove_dir_all(&out);
    r
}

fn compare(name: &str, variants: &[&str]) -> NavCompareReport {
    let path = scenario_file(name);
    let text = std::fs::read_to_string(&path).unwrap();
    compare_text(&path, &text, variants, &format!("{name}-{}", variants.join("-")))
}

/// The scenario's text with `tables` (overrides of the preset, as
/// `[imu.gyro]`/`[imu.accel]` tables) after its `[imu]` table's keys.
fn with_imu_tables(path: &Path, tables: &str) -> String {
    let text = std::fs::read_to_string(path).unwrap();
    let at = "sample_period_s = 0.01\n";
    assert!(text.contains(at), "{} has no `{at}` to add the tables after", path.display());
    text.replacen(at, &format!("{at}\n{tables}"), 1)
}

fn average_rms(r: &NavCompareReport, variant: &str) -> Improvement {
    r.row(variant).unwrap().improvement.as_ref().unwrap().average_rms
}

/// Seed §4.3 Table 2: four MT-i against one, the mean of the nine per-axis
/// RMS improvements is 30 % (synthetic) and 46 % (extended). Our target:
/// synthetic ≥ 20 % over ≥ 20 trials with the xsens-mti preset, extended at
/// least as much as synthetic.
#[test]
fn four_imus_improve_the_average_errors_by_at_least_a_fifth() {
    let r = compare("nav_redundancy.toml", &["synthetic_4", "extended_4"]);
    assert!(r.trials >= 20, "{} trials", r.trials);
    assert_eq!(r.preset, "xsens-mti");
    let (s, e) = (average_rms(&r, "synthetic_4"), average_rms(&r, "extended_4"));
    println!(
        "4 vs 1 IMU, {} trials: synthetic {:+.1} ± {:.1} % (seed 30 %), extended {:+.1} ± {:.1} % (seed 46 %)",
        r.trials,
        100.0 * s.value,
        100.0 * s.standard_error,
        100.0 * e.value,
        100.0 * e.standard_error
    );
    assert!(s.value >= 0.20, "synthetic improves the average RMS by {:.1} %; target ≥ 20 %", 100.0 * s.value);
    assert!(e.value >= s.value - 1e-9, "extended {:.2} % < synthetic {:.2} %", 100.0 * e.value, 100.0 * s.value);
    // Table 2: the maxima fall too (61 % and about half in the seed).
    for v in ["synthetic_4", "extended_4"] {
        let m = r.row(v).unwrap().improvement.as_ref().unwrap().average_max;
        assert!(m.value > 0.15, "{v}: average max improvement {:.1} %", 100.0 * m.value);
    }
}

/// Seed §5.9: the errors fall with the number of sensors, but less than the
/// noise's 1/√n.
#[test]
fn errors_fall_with_the_number_of_imus_but_slower_than_the_noise() {
    let r = compare("nav_redundancy.toml", &["synthetic_2", "synthetic_4", "synthetic_10", "extended_10"]);
    let mut last = 0.0;
    for (n, v) in [(2.0f64, "synthetic_2"), (4.0, "synthetic_4"), (10.0, "synthetic_10")] {
        let i = average_rms(&r, v);
        let noise = 1.0 - 1.0 / n.sqrt();
        println!(
            "{v}: {:+.1} ± {:.1} %, the noise's 1 − 1/√n {:.1} %",
            100.0 * i.value,
            100.0 * i.standard_error,
            100.0 * noise
        );
        assert!(i.value > last + 2.0 * i.standard_error, "{v}: {:.3} not above {last:.3}", i.value);
        assert!(i.value < noise, "{v}: {:.3} ≥ 1 − 1/√n = {noise:.3}", i.value);
        last = i.value;
    }
    assert!(average_rms(&r, "extended_10").value >= average_rms(&r, "synthetic_10").value - 1e-9);
}

/// The fault-free single-IMU filter against the xsens-mti truth (the whole
/// error model, not the filter's): the mean NEES within its 95 % χ²(9) band
/// over the trials, each group's within its χ²(3) band, and the mean NIS
/// within its χ²(6) band.
#[test]
fn the_single_imu_filter_is_consistent_on_the_full_error_model() {
    let r = compare("nav_redundancy.toml", &["single_1"]);
    let s = &r.row("single_1").unwrap().summary;
    println!(
        "single_1: NEES {:.2} (band [{:.2}, {:.2}]), position {:.2} velocity {:.2} attitude {:.2} (band [{:.2}, {:.2}]), NIS {:.2} (band [{:.2}, {:.2}])",
        s.nees,
        s.nees_band.low,
        s.nees_band.high,
        s.nees_position,
        s.nees_velocity,
        s.nees_attitude,
        s.nees_group_band.low,
        s.nees_group_band.high,
        s.nis,
        s.nis_band.low,
        s.nis_band.high
    );
    assert!(s.nees_band.contains(s.nees), "NEES {:.2} outside {:?}", s.nees, s.nees_band);
    assert!(s.nis_band.contains(s.nis), "NIS {:.2} outside {:?}", s.nis, s.nis_band);
    for (g, v) in [("position", s.nees_position), ("velocity", s.nees_velocity), ("attitude", s.nees_attitude)] {
        assert!(s.nees_group_band.contains(v), "{g} NEES {v:.2} outside {:?}", s.nees_group_band);
    }
}

/// Redundancy must not cost consistency: on the full xsens-mti model the
/// joint NEES of one, four and ten IMUs, either mechanization, lies in its
/// 95 % χ²(9) band, and the NIS in its χ²(6) band. It holds because the
/// navigator undoes the MT-i's bandwidth lag (gyro 40 Hz, accelerometer
/// 30 Hz): told `compensate_bandwidth = false`, the lag, the same in every
/// sensor, does not average down while the noise does, and ten IMUs' NEES
/// leaves the band.
#[test]
fn the_filter_is_consistent_with_any_number_of_imus_once_the_bandwidth_lag_is_undone() {
    let variants = ["single_1", "synthetic_4", "extended_4", "synthetic_10", "extended_10"];
    let r = compare("nav_redundancy.toml", &variants);
    for v in variants {
        let s = &r.row(v).unwrap().summary;
        println!("{v}: NEES {:.2} (band [{:.2}, {:.2}]), NIS {:.2}", s.nees, s.nees_band.low, s.nees_band.high, s.nis);
        assert!(s.nees_band.contains(s.nees), "{v}: NEES {:.2} outside {:?}", s.nees, s.nees_band);
        assert!(s.nis_band.contains(s.nis), "{v}: NIS {:.2} outside {:?}", s.nis, s.nis_band);
    }
    let path = scenario_file("nav_redundancy.toml");
    let text = std::fs::read_to_string(&path).unwrap().replacen(
        "[navigation]\n",
        "[navigation]\ncompensate_bandwidth = false\n",
        1,
    );
    let r = compare_text(&path, &text, &["extended_10"], "lag-kept");
    let s = &r.row("extended_10").unwrap().summary;
    println!("extended_10 with the lag kept: NEES {:.2}", s.nees);
    assert!(s.nees > s.nees_band.high, "extended_10 with the lag kept: NEES {:.2} in {:?}", s.nees, s.nees_band);
}

/// Seed §5.8: the orientation of the triads does not matter. With
/// accelerometer axes alike (the gyros' already are), four aligned triads
/// and four on a tetrahedron improve on one IMU by the same within twice
/// their combined Monte Carlo standard error.
#[test]
fn aligned_and_tetrahedron_triads_agree_when_their_axes_are_alike() {
    let path = scenario_file("nav_orientation.toml");
    let text = with_imu_tables(
        &path,
        "[imu.accel]\nwhite_noise_density = 2.1e-3\nbias_instability_sigma = 2.0e-4\nbias_instability_period_s = 35.0\nbias_random_walk_per_sqrt_s = 0.0\n",
    );
    let r = compare_text(&path, &text, &[], "orientation");
    for m in ["synthetic", "extended"] {
        let a = average_rms(&r, &format!("{m}_aligned"));
        let t = average_rms(&r, &format!("{m}_tetrahedron"));
        let se = a.standard_error.hypot(t.standard_error);
        println!(
            "{m}: aligned {:+.1} %, tetrahedron {:+.1} %, ± {:.1} %",
            100.0 * a.value,
            100.0 * t.value,
            100.0 * se
        );
        assert!((a.value - t.value).abs() <= 2.0 * se, "{m}: {:.3} vs {:.3} (se {se:.3})", a.value, t.value);
    }
}

/// Why the orientation matters on Table 3's accelerometers (x 5.5× noisier
/// than y): least squares gives the aligned array's vertical axis four z
/// axes (fused density 1.05 mm/s²/√Hz) and the tetrahedron's a mix of all
/// three (1.68), so the tetrahedron's down velocity is the worse, trial by
/// trial (the trials share their sensors' streams), by more than twice the
/// paired standard error.
#[test]
fn on_table_3_accelerometers_the_tetrahedron_loses_on_the_vertical() {
    const VELOCITY_DOWN: usize = 5;
    let r = compare("nav_orientation.toml", &["synthetic_aligned", "synthetic_tetrahedron"]);
    let per_trial = |v: &str| r.row(v).unwrap().rms_per_trial.iter().map(|t| t[VELOCITY_DOWN]).collect::<Vec<_>>();
    let d: Vec<f64> =
        per_trial("synthetic_tetrahedron").iter().zip(per_trial("synthetic_aligned")).map(|(t, a)| t - a).collect();
    let n = d.len() as f64;
    let mean = d.iter().sum::<f64>() / n;
    let se = (d.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / (n - 1.0) / n).sqrt();
    println!("down velocity RMS, tetrahedron − aligned: {:+.2} ± {:.2} mm/s over {n} trials", 1e3 * mean, 1e3 * se);
    assert!(mean > 2.0 * se, "tetrahedron − aligned down velocity {mean:.2e} ± {se:.2e} m/s");
}

/// A 20-s outage mid-slalom: four IMUs cut the largest position error by
/// more than a third, ten by more than four.
#[test]
fn redundancy_slows_the_drift_through_a_gps_outage() {
    let r = compare("nav_gps_outage.toml", &["synthetic_4", "synthetic_10"]);
    let pos = |v: &str| r.row(v).unwrap().improvement.as_ref().unwrap().position_max;
    let base = r.row("single_1").unwrap().summary.axis("position_north_m").unwrap().max;
    println!(
        "outage: single max north error {base:.3} m; position max improvement 4 IMUs {:+.1} %, 10 IMUs {:+.1} %",
        100.0 * pos("synthetic_4").value,
        100.0 * pos("synthetic_10").value
    );
    assert!(base > 0.1, "the outage should let one IMU drift: max north error {base:.3} m");
    assert!(pos("synthetic_4").value > 1.0 / 3.0);
    assert!(pos("synthetic_10").value > pos("synthetic_4").value + 2.0 * pos("synthetic_10").standard_error);
}
