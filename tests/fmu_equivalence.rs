//! The FMU is the controller we tested: through FMI import it gives the
//! in-process figures exactly (the issue asks 1e-12 relative).

use closed_loop_tests::{built_fmu, load};
use testbed::commands::compare::{CompareOptions, compare};

fn same_figures(scenario: &str, trials: Option<u32>) {
    let fmu = built_fmu();
    let s = load(scenario);
    let in_process = compare(&s, &CompareOptions { trials, ..Default::default() }).unwrap();
    let via_fmu =
        compare(&s, &CompareOptions { trials, controller_fmu: Some(fmu.clone()), ..Default::default() }).unwrap();
    assert_eq!(in_process.rows.len(), via_fmu.rows.len());
    for (a, b) in in_process.rows.iter().zip(&via_fmu.rows) {
        assert_eq!(a.variant, b.variant);
        assert_eq!(b.controller_fmu.as_deref(), Some(fmu.to_str().unwrap()));
        assert_eq!(a.fell_trials, b.fell_trials, "{}", a.variant);
        for (x, y) in a.rms_m_per_trial.iter().zip(&b.rms_m_per_trial) {
            match (x, y) {
                (Some(x), Some(y)) => {
                    assert!((x - y).abs() <= 1e-12 * x.abs(), "{}: in process {x:e}, through the FMU {y:e}", a.variant)
                }
                (None, None) => {}
                _ => panic!("{}: one fell and the other did not", a.variant),
            }
        }
    }
}

#[test]
fn seed_table2_through_the_fmu_equals_in_process() {
    same_figures("seed_table2.toml", None);
}

#[test]
fn bear_balance_through_the_fmu_equals_in_process() {
    // Two trials of each variant: 400 s of Rapier through the FMU.
    same_figures("bear_balance.toml", Some(2));
}

#[test]
fn bear_impact_through_the_fmu_equals_in_process() {
    // The IMU measurement mode and the raised-R window through the FMU's
    // inputs and parameters: one trial of each variant.
    same_figures("bear_impact.toml", Some(1));
}
