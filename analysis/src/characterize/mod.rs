//! The robot-balance paper's static-step and impact analysis (§4.1): the
//! algorithms on plain slices, so that a recording from the testbed or from
//! hardware can be fed to them alike, and the whole pipeline from recordings
//! to the report `testbed characterize` writes, so that every front end (the
//! CLI now, Python bindings later) gets the same report.
//!
//! - [`steps`]: the static holds found the paper's way (every third sample,
//!   differenced), and the error statistics per hold.
//! - [`sine_fit`]: the least-squares sine of the encoder error against the
//!   angle (Eq. 24).
//! - [`bootstrap`]: resampled regression slopes of the per-step std against
//!   the angle (Fig. 4.7).
//! - [`impact`]: release, strike and rest found from the angle signals, and
//!   the row of Table 1.
//! - [`report`]: the pipeline, [`characterize`] (and [`characterize_input`]
//!   for one recording): CSV read and checked, steps and impacts found, the
//!   steps of every input pooled, and the report (`characterize.json`).

pub mod bootstrap;
pub mod impact;
pub mod report;
pub mod sine_fit;
pub mod steps;

pub use bootstrap::{Bootstrap, bootstrap_slopes};
pub use impact::{ImpactOptions, ImpactRow, ImpactSignals, detect_impacts};
pub use report::{
    AnalysisOptions, BootstrapOptions, CharacterizeError, CharacterizeOptions, CharacterizeReport, Columns, ImpactMean,
    InputResult, StaticResult, StepRow, characterize, characterize_input, recording_csv,
};
pub use sine_fit::{SineFit, fit_sine};
pub use steps::{Step, StepOptions, StepStats, StepSummary, detect_steps, step_stats, summarize};

/// Ordinary least-squares slope of `y` against `x`; `None` when `x` has no
/// spread.
pub fn ols_slope(x: &[f64], y: &[f64]) -> Option<f64> {
    let n = x.len() as f64;
    if x.len() < 2 || x.len() != y.len() {
        return None;
    }
    let mx = x.iter().sum::<f64>() / n;
    let my = y.iter().sum::<f64>() / n;
    let sxx: f64 = x.iter().map(|a| (a - mx).powi(2)).sum();
    let sxy: f64 = x.iter().zip(y).map(|(a, b)| (a - mx) * (b - my)).sum();
    (sxx > 0.0).then(|| sxy / sxx)
}

/// Mean and sample standard deviation (n − 1).
pub fn mean_std(v: &[f64]) -> (f64, f64) {
    let n = v.len() as f64;
    let m = v.iter().sum::<f64>() / n;
    let var = if v.len() > 1 { v.iter().map(|x| (x - m).powi(2)).sum::<f64>() / (n - 1.0) } else { 0.0 };
    (m, var.sqrt())
}
