//! The controller packed for FMI 3.0 is the controller packed for FMI 2.0:
//! through the testbed's FMI 3.0 import it gives the FMI 2.0 FMU's
//! figures bit for bit (one library serves both standards; issue #23
//! part 2), in process and in a host process.

use closed_loop_tests::{built_fmu, built_fmu3, load};
use cosim::unit::hosting::FmuHost;
use testbed::commands::compare::{CompareOptions, compare};
use testbed::report::CompareReport;

fn through(fmu: std::path::PathBuf, scenario: &str, trials: Option<u32>, host: Option<FmuHost>) -> CompareReport {
    let s = load(scenario);
    compare(&s, &CompareOptions { trials, controller_fmu: Some(fmu), fmu_host: host, ..Default::default() }).unwrap()
}

fn same_figures(scenario: &str, trials: Option<u32>, host: Option<FmuHost>) {
    let two = through(built_fmu(), scenario, trials, None);
    let three = through(built_fmu3(), scenario, trials, host);
    assert_eq!(two.rows.len(), three.rows.len());
    let bits = |v: &[Option<f64>]| v.iter().map(|x| x.map(f64::to_bits)).collect::<Vec<_>>();
    for (a, b) in two.rows.iter().zip(&three.rows) {
        assert_eq!(a.variant, b.variant);
        assert!(b.controller_fmu.as_deref().is_some_and(|p| p.ends_with("fmi3/BalanceController.fmu")));
        assert_eq!(a.fell_trials, b.fell_trials, "{}", a.variant);
        assert_eq!(bits(&a.rms_m_per_trial), bits(&b.rms_m_per_trial), "{}", a.variant);
        assert_eq!(a.pitch_error_rms_deg.map(f64::to_bits), b.pitch_error_rms_deg.map(f64::to_bits), "{}", a.variant);
        let counts = |f: &testbed::report::FdiSummary| {
            (f.gyro_false_alarm.count, f.accel_false_alarm.count, f.gyro_false_alarm.of, f.wrong_exclusions)
        };
        assert_eq!(a.fdi.as_ref().map(counts), b.fdi.as_ref().map(counts), "{}", a.variant);
        // A failing trial fails at the same time, and says so in its
        // standard's words.
        assert_eq!(a.failed_trials.len(), b.failed_trials.len(), "{}", a.variant);
        for (x, y) in a.failed_trials.iter().zip(&b.failed_trials) {
            assert_eq!((x.trial, x.time_s.map(f64::to_bits)), (y.trial, y.time_s.map(f64::to_bits)));
            assert!(x.error.contains("fmi2DoStep") && y.error.contains("fmi3DoStep"), "{} / {}", x.error, y.error);
        }
    }
}

#[test]
fn paper_table2_through_fmi3_equals_fmi2() {
    same_figures("paper_table2.toml", None, None);
}

#[test]
fn bear_balance_through_fmi3_equals_fmi2() {
    same_figures("bear_balance.toml", Some(2), None);
}

#[test]
fn bear_redundant_through_fmi3_equals_fmi2() {
    // The imu_array inputs, the layout parameters, the parity test and a
    // failing variant (a dead gyro the FDI-less array cannot exclude).
    same_figures("bear_redundant.toml", Some(1), None);
}

#[test]
fn a_hosted_fmi3_controller_equals_fmi2_in_process() {
    same_figures("paper_table2.toml", Some(1), Some(FmuHost::Process));
}
