//! Table 2 of the robot-balance paper and the rest of its §4.2, reproduced by
//! `scenarios/paper_table2.toml`: 10 trials per row, RMS of the true CM
//! position over t ∈ [5, 100] s. Each assertion states the band and the
//! paper's figure it comes from.

use closed_loop_tests::{compare_all, load, rms, row};
use std::sync::OnceLock;
use testbed::report::CompareReport;

fn report() -> &'static CompareReport {
    static REPORT: OnceLock<CompareReport> = OnceLock::new();
    REPORT.get_or_init(|| {
        let s = load("paper_table2.toml");
        let b = closed_loop_tests::balance_of(&s);
        assert_eq!(b.trials, 10, "the paper averages 10 trials");
        assert_eq!(b.rms_window_s, [5.0, 100.0]);
        compare_all(&s)
    })
}

#[test]
fn raw_with_every_state_measured_is_in_the_seeds_band() {
    // Band 3e-3 … 9e-3 m; paper 5.66e-3 (linear), 5.71e-3 (nonlinear).
    for v in ["linear_raw", "nonlinear_raw"] {
        let r = rms(report(), v);
        assert!((3e-3..=9e-3).contains(&r), "{v}: {r:e} m outside 3e-3 … 9e-3");
    }
}

#[test]
fn kf_on_the_nonlinear_truth_cuts_the_error_at_least_threefold() {
    // ≤ 2.0e-3 m and ≤ raw / 3; paper 1.32e-3 m, ×4.33.
    let kf = rms(report(), "nonlinear_kf");
    let raw = rms(report(), "nonlinear_raw");
    assert!(kf <= 2.0e-3, "nonlinear_kf {kf:e} m > 2.0e-3");
    assert!(kf <= raw / 3.0, "nonlinear_kf {kf:e} m is not a third of raw {raw:e}");
}

#[test]
fn kf_on_the_linear_truth_reproduces_the_seeds_figure() {
    // ≤ the nonlinear KF; and, with the appendix's uniform noise, the paper's
    // 3.75e-4 m within ±20 % (the trial-to-trial spread of a 10-trial mean
    // is ≈3 %).
    let linear = rms(report(), "linear_kf");
    let nonlinear = rms(report(), "nonlinear_kf");
    assert!(linear <= nonlinear, "linear_kf {linear:e} > nonlinear_kf {nonlinear:e}");
    assert!((linear / 3.75e-4 - 1.0).abs() <= 0.20, "linear_kf {linear:e} m is not 3.75e-4 ± 20 %");
}

#[test]
fn kf_on_the_linear_truth_with_gaussian_noise_matches_the_printed_code() {
    // The appendix code as printed (Gaussian noise) gives ≈1.3e-3 m, not the
    // paper's 3.75e-4: the finding documented in docs/src/table2.md.
    let r = rms(report(), "linear_kf_gaussian");
    assert!((1.0e-3..=1.6e-3).contains(&r), "linear_kf_gaussian {r:e} m outside 1.0e-3 … 1.6e-3");
    assert!(r > 2.5 * rms(report(), "linear_kf"));
}

#[test]
fn kf_without_a_velocity_measurement_still_balances() {
    // No fall, ≤ 1.2e-2 m; seed 7.10e-3 m for both truths.
    for v in ["linear_kf_no_velocity", "nonlinear_kf_no_velocity"] {
        let r = rms(report(), v);
        assert!(r <= 1.2e-2, "{v}: {r:e} m > 1.2e-2");
    }
}

#[test]
fn raw_without_velocity_differentiates_noise_and_falls() {
    // The seed: differencing the noisy position "proved to be unstable".
    let r = row(report(), "nonlinear_raw_no_velocity");
    assert_eq!(r.fell_trials as usize, r.rms_m_per_trial.len(), "expected every trial to fall: {r:?}");
    assert!(r.rms_m.is_none());
}

#[test]
fn impact_offset_with_r_unchanged_balances_about_the_wrong_point() {
    // +0.1736 m on the CM measurement, R unchanged: RMS 0.1 … 0.2 m.
    let r = rms(report(), "impact_kf");
    assert!((0.1..=0.2).contains(&r), "impact_kf {r:e} m outside 0.1 … 0.2");
}

#[test]
fn impact_offset_with_r_raised_balances_about_zero() {
    // R for x_cm raised to (10°)²: ≤ 3e-3 m (paper Fig. 4.13).
    let r = rms(report(), "impact_kf_raised_r");
    assert!(r <= 3e-3, "impact_kf_raised_r {r:e} m > 3e-3");
}

#[test]
fn time_varying_kf_settles_to_the_steady_state_result() {
    let tv = rms(report(), "nonlinear_time_varying_kf");
    let ss = rms(report(), "nonlinear_kf");
    assert!((tv / ss - 1.0).abs() < 0.05, "time-varying {tv:e} vs steady-state {ss:e}");
}

#[test]
fn every_row_the_seed_reports_carries_its_figure() {
    let expected = [
        ("linear_raw", Some(5.66e-3)),
        ("linear_kf", Some(3.75e-4)),
        ("nonlinear_raw", Some(5.71e-3)),
        ("nonlinear_kf", Some(1.32e-3)),
        ("linear_kf_no_velocity", Some(7.10e-3)),
        ("nonlinear_kf_no_velocity", Some(7.10e-3)),
        ("nonlinear_raw_no_velocity", None),
        ("impact_kf", None),
        ("impact_kf_raised_r", None),
    ];
    for (v, fig) in expected {
        assert_eq!(row(report(), v).paper_rms_m, fig, "{v}");
    }
}
