//! `testbed check`: validate a scenario without running it.

use std::path::Path;

use super::CommandError;
use crate::scenario::{self, Scenario};

pub fn check(path: &Path) -> Result<Scenario, CommandError> {
    Ok(scenario::load(path)?)
}

/// A short description of what the scenario would run.
pub fn describe(s: &Scenario) -> String {
    let mut out = format!(
        "{}: ok — {} variant(s), {} s at dt = {} s, {} trial(s) for compare, seed {}\n",
        s.path.display(),
        s.variants.len(),
        s.duration_s,
        s.variants.first().map_or(0.0, |v| v.plant.dt_s),
        s.trials,
        s.seed
    );
    for v in &s.variants {
        out.push_str(&format!(
            "  {:<28} truth {:<9} estimator {:<15} velocity {}\n",
            v.name,
            v.truth.name(),
            v.controller.estimator.kind.name(),
            if v.sensor.measure_velocity { "measured" } else { "not measured" }
        ));
    }
    out
}
