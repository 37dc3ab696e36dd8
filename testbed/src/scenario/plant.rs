//! `[plant]` and `[[disturbances]]`: the truth and what happens to it.

use models::{BalanceState, BearParams, LinearPlant, PendulumParams};

use super::common::{Site, check_steps};
use super::file::{DisturbanceLayer, PlantLayer, TruthName, value};
use super::source::ScenarioError;

/// A resolved `[plant]`.
pub struct PlantSetup {
    pub truth: TruthName,
    pub pendulum: PendulumParams,
    pub initial: BalanceState,
    /// `truth = "rapier"`: the BEAR's base, treads and disturbances.
    pub bear: Option<BearParams>,
}

pub fn resolve(
    site: &Site,
    p: &PlantLayer,
    disturbances: &[DisturbanceLayer],
    duration_s: f64,
) -> Result<PlantSetup, ScenarioError> {
    let truth = value(&p.truth, TruthName::Nonlinear);
    // Rapier steps at 1 ms; the paper's analytic plants at 10 ms.
    let d = PendulumParams {
        dt_s: if truth == TruthName::Rapier { BearParams::DEFAULT_DT_S } else { PendulumParams::default().dt_s },
        ..PendulumParams::default()
    };
    let pendulum = PendulumParams {
        mass_kg: value(&p.mass_kg, d.mass_kg),
        link_length_m: value(&p.link_length_m, d.link_length_m),
        z_cm_m: value(&p.z_cm_m, d.z_cm_m),
        vertical_force_n: value(&p.vertical_force_n, d.vertical_force_n),
        gravity_m_per_s2: value(&p.gravity_m_per_s2, d.gravity_m_per_s2),
        dt_s: value(&p.dt_s, d.dt_s),
    };
    pendulum.validate().map_err(|e| site.param(|f| p.span_of(f), e))?;
    check_steps(duration_s, pendulum.dt_s, "dt_s").map_err(|m| site.at(p.span_of("dt_s"), "dt_s", m))?;
    let x0 = BalanceState::PAPER_INITIAL;
    let initial = BalanceState::new(
        value(&p.x_cm_0_m, x0.x_cm_m),
        value(&p.x_cm_dot_0_m_per_s, x0.x_cm_dot_m_per_s),
        value(&p.x_zmp_0_m, x0.x_zmp_m),
    );
    // The plants check the initial state on construction; build one here so
    // a bad one is reported against the file.
    LinearPlant::new(pendulum, initial).map_err(|e| site.param(|f| p.span_of(f), e))?;
    let bear = match truth {
        TruthName::Rapier => Some(bear(site, pendulum, p, disturbances)?),
        _ => {
            for field in ["base_mass_kg", "tread_speed_limit_m_per_s", "tread_accel_limit_m_per_s2", "motor_factor"] {
                if let Some(span) = p.span_of(field) {
                    return Err(site.at(
                        Some(span),
                        field,
                        format!("applies to truth = \"rapier\" only; this plant is {}", truth.name()),
                    ));
                }
            }
            if let Some(d) = disturbances.first() {
                return Err(site.src.field_error(
                    Some(d.kind.span()),
                    "kind",
                    "disturbances need truth = \"rapier\"".into(),
                ));
            }
            None
        }
    };
    Ok(PlantSetup { truth, pendulum, initial, bear })
}

fn bear(
    site: &Site,
    pendulum: PendulumParams,
    p: &PlantLayer,
    disturbances: &[DisturbanceLayer],
) -> Result<BearParams, ScenarioError> {
    let mut b = BearParams::paper(pendulum);
    b.base_mass_kg = value(&p.base_mass_kg, b.base_mass_kg);
    b.tread_speed_limit_m_per_s = value(&p.tread_speed_limit_m_per_s, b.tread_speed_limit_m_per_s);
    b.tread_accel_limit_m_per_s2 = value(&p.tread_accel_limit_m_per_s2, b.tread_accel_limit_m_per_s2);
    b.motor_factor = value(&p.motor_factor, b.motor_factor);
    for d in disturbances {
        b.disturbances.push(super::disturbance::resolve(site.src, d, &b)?);
    }
    b.validate().map_err(|e| site.param(|f| p.span_of(f), e))?;
    Ok(b)
}
