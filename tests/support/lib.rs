//! Helpers shared by the closed-loop regression tests.

use std::path::PathBuf;

use testbed::commands::compare::{CompareOptions, compare};
use testbed::report::{CompareReport, CompareRow};
use testbed::scenario::{self, Scenario};

/// `scenarios/<file>` at the workspace root.
pub fn scenario_path(file: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("..").join("scenarios").join(file)
}

pub fn load(file: &str) -> Scenario {
    scenario::load(&scenario_path(file)).unwrap_or_else(|e| panic!("{e}"))
}

/// `testbed compare` on a scenario with its own seed and trial count.
pub fn compare_all(s: &Scenario) -> CompareReport {
    compare(s, &CompareOptions::default()).unwrap_or_else(|e| panic!("{e}"))
}

pub fn row<'a>(report: &'a CompareReport, variant: &str) -> &'a CompareRow {
    report.rows.iter().find(|r| r.variant == variant).unwrap_or_else(|| panic!("no row `{variant}`"))
}

/// The mean RMS of a row whose trials must all have stood.
pub fn rms(report: &CompareReport, variant: &str) -> f64 {
    let r = row(report, variant);
    assert_eq!(r.fell_trials, 0, "{variant}: {} of {} trials fell", r.fell_trials, r.rms_m_per_trial.len());
    r.rms_m.expect("rms of a row that did not fall")
}

/// A fresh, empty scratch folder under the target directory.
pub fn scratch_dir(name: &str) -> PathBuf {
    let dir = PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("..")
        .join("target")
        .join("test-scratch")
        .join(format!("{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).expect("scratch dir");
    dir
}

/// `target/fmu/BalanceController.fmu`, built (release) once per test
/// process.
pub fn built_fmu() -> PathBuf {
    static FMU: std::sync::OnceLock<PathBuf> = std::sync::OnceLock::new();
    FMU.get_or_init(|| {
        testbed::packaging::build(testbed::packaging::FmuKind::BalanceController, true)
            .unwrap_or_else(|e| panic!("{e}"))
    })
    .clone()
}

pub mod c_api;
