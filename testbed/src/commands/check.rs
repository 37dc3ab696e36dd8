//! `testbed check`: validate a scenario without running it, and say what it
//! would run.

use std::path::Path;

use controllers::{ParamEnum, RaisedWindow};
use cosim::Experiment;
use cosim::experiments::balance::BalanceExperiment;
use cosim::experiments::emulation::EmulationExperiment;
use cosim::experiments::navigation::NavigationExperiment;
use cosim::experiments::rig::RigExperiment;
use models::sensors::imu::MountOrientation;

use super::CommandError;
use crate::scenario::{self, Scenario};

pub fn check(path: &Path) -> Result<Scenario, CommandError> {
    Ok(scenario::load(path)?)
}

/// A short description of what the scenario would run.
pub fn describe(s: &Scenario) -> String {
    let head = format!("{}: ok — {}", s.path.display(), s.experiment.kind_name());
    match &s.experiment {
        Experiment::Balance(b) => balance(&head, s, b),
        Experiment::PendulumRig(r) => rig(&head, r),
        Experiment::ImuEmulation(e) => emulation(&head, s, e),
        Experiment::Navigation(n) => navigation(&head, s, n),
    }
}

fn balance(head: &str, s: &Scenario, b: &BalanceExperiment) -> String {
    let variants = b.variants.as_slice();
    let mut out = format!(
        "{head}, {} variant(s), {} s, {} trial(s) for compare, seed {}\n",
        variants.len(),
        b.duration_s,
        b.trials,
        s.seed
    );
    for v in variants {
        let c = &v.controller;
        let measurement = match v.body_imu() {
            Some(i) => format!(
                "IMU {} on the {} every {} s{} + odometry",
                i.preset.name(),
                i.body.name(),
                i.config.sample_period_s,
                i.config
                    .shock
                    .map_or(String::new(), |m| format!(" (shock model {} °/(m/s))", m.offset_deg_per_m_per_s))
            ),
            None => "direct states".to_string(),
        };
        let imus = &v.imus;
        let array = v.array();
        let measurement = if !array.is_empty() {
            let names: Vec<&str> = array.iter().map(|m| m.name.as_str()).collect();
            let p = v.controller_params();
            let can = match p.to_config().ok().and_then(|c| c.array).map(|a| a.geometry()) {
                Some(Ok(g)) if g.can_isolate() => "detects and isolates",
                Some(Ok(g)) if g.can_detect() => "detects, cannot isolate",
                _ => "cannot detect",
            };
            let axes: usize = array.iter().map(|m| m.axes.iter().filter(|a| **a).count()).sum();
            format!(
                "IMU array of {} ({}) + odometry, {axes} axes per channel: {can}; FDI {}{}; {} IMUs recorded",
                array.len(),
                names.join(", "),
                p.fdi_mode.name(),
                if p.fdi_mode == controllers::FdiMode::Off {
                    String::new()
                } else {
                    format!(" at P_FA {:e}", p.fdi_pfa)
                },
                imus.len()
            )
        } else if imus.len() > 1 {
            let names: Vec<&str> = imus.iter().map(|m| m.name.as_str()).collect();
            format!("{measurement}; {} IMUs recorded ({}), the first measures", imus.len(), names.join(", "))
        } else {
            measurement
        };
        let faults: Vec<String> = imus
            .iter()
            .flat_map(|m| {
                m.faults.iter().map(|f| {
                    format!(
                        "{} {} {} {} at {} s",
                        m.name,
                        f.channel.name(),
                        ["x", "y", "z"][f.axis],
                        f.kind.name(),
                        f.from_s
                    )
                })
            })
            .collect();
        let measurement =
            if faults.is_empty() { measurement } else { format!("{measurement}; faults: {}", faults.join(", ")) };
        let raised = match c.raised_window {
            RaisedWindow::None => String::new(),
            RaisedWindow::Scheduled => format!(", R raised over [{}, {}) s", c.raised_r_from_s, c.raised_r_until_s),
            RaisedWindow::NisTriggered => format!(
                ", R raised {} s after NIS > {} for {} s (armed over [{}, {}) s)",
                c.raised_r_delay_s, c.raised_r_nis_threshold, c.raised_r_hold_s, c.raised_r_from_s, c.raised_r_until_s
            ),
        };
        let law = match c.law {
            controllers::BalanceLaw::PdZmp => "pd_zmp".to_string(),
            controllers::BalanceLaw::MpcZmp => format!(
                "mpc_zmp (N = {}, |u| ≤ {} m/s, {} m/s²{})",
                c.mpc_horizon,
                c.mpc_u_max_m_per_s,
                c.mpc_a_max_m_per_s2,
                if c.mpc_limit_support { format!(", lean ≤ {} m", c.mpc_support_m) } else { String::new() }
            ),
        };
        out.push_str(&format!(
            "  {:<28} truth {:<9} dt {:<6} estimator {:<15} law {law} velocity {:<12} {measurement}{raised}\n",
            v.name,
            v.truth.name(),
            format!("{} s", v.dt_s()),
            c.estimator.name(),
            if v.sensor.measure_velocity { "measured" } else { "not measured" }
        ));
    }
    out
}

fn rig(head: &str, r: &RigExperiment) -> String {
    let mut out = format!(
        "{head} (pendulum rig), {} s at dt = {} s, {} event(s), encoder every {} s{}\n",
        r.duration_s,
        r.params.dt_s,
        r.events.len(),
        r.encoder.sample_period_s,
        r.imu.as_ref().map_or(String::new(), |i| format!(
            ", IMU {} on the {} every {} s",
            i.preset.name(),
            i.body.name(),
            i.config.sample_period_s
        )),
    );
    for e in &r.events {
        out.push_str(&format!("  t = {:>8.3} s  {:?}\n", e.t_s, e.action));
    }
    out
}

fn emulation(head: &str, s: &Scenario, e: &EmulationExperiment) -> String {
    let h = e.imu.config.sample_period_s;
    let attitude = match e.attitude {
        MountOrientation::Euler { roll_rad, pitch_rad, yaw_rad } => {
            format!("roll {}°, pitch {}°, yaw {}°", roll_rad.to_degrees(), pitch_rad.to_degrees(), yaw_rad.to_degrees())
        }
        other => format!("{other:?}"),
    };
    format!(
        "{head}, {} s of a {} IMU at {} Hz ({} samples), the platform static at {attitude}, seed {}\n",
        e.duration_s,
        e.imu.preset.name(),
        1.0 / h,
        (e.duration_s / h).round() as u64 + 1,
        s.seed
    )
}

fn navigation(head: &str, s: &Scenario, n: &NavigationExperiment) -> String {
    let g = &n.gps;
    let outages: Vec<String> =
        g.outages.iter().map(|o| format!("[{}, {}) s", o.start_s, o.start_s + o.duration_s)).collect();
    let mut out = format!(
        "{head}, {} s of motion ({} segments), {} IMU at {} Hz, GPS at {} Hz (σ {:?} m, {:?} m/s{}{}), {} trial(s) for compare, seed {}\n",
        n.duration_s(),
        n.trajectory.segments().len(),
        n.preset.name(),
        n.imu_rate_hz,
        g.rate_hz,
        g.sigma_position_ned_m,
        g.sigma_velocity_ned_m_per_s,
        g.correlated_position.map_or(String::new(), |c| format!(", correlated σ {:?} m τ {} s", c.sigma_ned, c.tau_s)),
        if outages.is_empty() { String::new() } else { format!(", outages {}", outages.join(", ")) },
        n.trials,
        s.seed
    );
    for v in &n.variants {
        out.push_str(&format!(
            "  {:<16} {:<10} {:>2} IMU(s) {}\n",
            v.name,
            v.mechanization.name(),
            v.imus,
            v.layout.name()
        ));
    }
    out
}
