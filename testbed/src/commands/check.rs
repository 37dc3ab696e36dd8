//! `testbed check`: validate a scenario without running it.

use std::path::Path;

use super::CommandError;
use crate::scenario::{self, Scenario};

pub fn check(path: &Path) -> Result<Scenario, CommandError> {
    Ok(scenario::load(path)?)
}

/// A short description of what the scenario would run.
pub fn describe(s: &Scenario) -> String {
    if let Some(rig) = &s.rig {
        let mut out = format!(
            "{}: ok — pendulum rig, {} s at dt = {} s, {} event(s), encoder every {} s{}\n",
            s.path.display(),
            s.duration_s,
            rig.params.dt_s,
            rig.events.len(),
            rig.encoder_sample_period_s,
            rig.imu.map_or(String::new(), |i| format!(
                ", IMU {} on the {} every {} s",
                i.preset.name(),
                i.body,
                i.config.sample_period_s
            )),
        );
        for e in &rig.events {
            out.push_str(&format!("  t = {:>8.3} s  {:?}\n", e.t_s, e.action));
        }
        return out;
    }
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
        let measurement = match v.measurement.imu() {
            Some(i) => format!(
                "IMU {} on the {} every {} s{} + odometry",
                i.preset.name(),
                i.body,
                i.config.sample_period_s,
                i.config
                    .shock
                    .map_or(String::new(), |m| format!(" (shock model {} °/(m/s))", m.offset_deg_per_m_per_s))
            ),
            None => "direct states".to_string(),
        };
        let raised = v.controller.estimator.raised_r.map_or(String::new(), |w| match w.trigger {
            None => format!(", R raised over [{}, {}) s", w.from_s, w.until_s),
            Some(t) => format!(
                ", R raised {} s after NIS > {} for {} s (armed over [{}, {}) s)",
                t.delay_s, t.nis_threshold, t.hold_s, w.from_s, w.until_s
            ),
        });
        out.push_str(&format!(
            "  {:<28} truth {:<9} estimator {:<15} velocity {:<12} {measurement}{raised}\n",
            v.name,
            v.truth.name(),
            v.controller.estimator.kind.name(),
            if v.sensor.measure_velocity { "measured" } else { "not measured" }
        ));
    }
    out
}
