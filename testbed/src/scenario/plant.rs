//! `[plant]` and `[[disturbances]]`: the truth and what happens to it. The
//! keys are the plant table's rows (`models::table::{PENDULUM, INITIAL,
//! BEAR}`) and `truth`.

use models::table::{BEAR, INITIAL, PENDULUM};
use models::{BalanceState, BearParams, LinearPlant, PendulumParams};

use super::common::check_steps;
use super::file::{DisturbanceLayer, TruthName};
use super::source::ScenarioError;
use super::table::{Section, keys};

/// A resolved `[plant]`.
pub struct PlantSetup {
    pub truth: TruthName,
    pub pendulum: PendulumParams,
    pub initial: BalanceState,
    /// `truth = "rapier"`: the BEAR's base, treads and disturbances.
    pub bear: Option<BearParams>,
}

/// `[plant]`'s keys: `truth`, then the rows'.
fn plant_keys() -> Vec<&'static str> {
    std::iter::once("truth").chain(keys(PENDULUM)).chain(keys(INITIAL)).chain(keys(BEAR)).collect()
}

/// The truth `[plant] truth` names (nonlinear unless told).
pub fn truth(s: &Section) -> Result<TruthName, ScenarioError> {
    let Some(v) = s.value_of("truth") else { return Ok(TruthName::Nonlinear) };
    v.get_ref()
        .clone()
        .try_into::<TruthName>()
        .map_err(|e| s.src.field_error(Some(v.span()), "truth", e.message().trim().into()))
}

pub fn resolve(s: &Section, disturbances: &[DisturbanceLayer], duration_s: f64) -> Result<PlantSetup, ScenarioError> {
    s.check_keys(&plant_keys())?;
    let truth = truth(s)?;
    // Rapier steps at 1 ms; the paper's analytic plants at 10 ms.
    let mut pendulum = PendulumParams {
        dt_s: if truth == TruthName::Rapier { BearParams::DEFAULT_DT_S } else { PendulumParams::default().dt_s },
        ..PendulumParams::default()
    };
    s.apply(PENDULUM, &mut pendulum)?;
    pendulum.validate().map_err(|e| s.refused(e))?;
    check_steps(duration_s, pendulum.dt_s, "dt_s").map_err(|m| s.at("dt_s", m))?;
    let mut initial = BalanceState::PAPER_INITIAL;
    s.apply(INITIAL, &mut initial)?;
    // The plants check the initial state on construction; build one here so
    // a bad one is reported against the file.
    LinearPlant::new(pendulum, initial).map_err(|e| s.refused(e))?;
    let bear = match truth {
        TruthName::Rapier => Some(bear(s, pendulum, disturbances)?),
        _ => {
            if let Some(key) = s.writes_any(BEAR) {
                return Err(s.at(key, format!("applies to truth = \"rapier\" only; this plant is {}", truth.name())));
            }
            if let Some(d) = disturbances.first() {
                return Err(s.src.field_error(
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

fn bear(s: &Section, pendulum: PendulumParams, disturbances: &[DisturbanceLayer]) -> Result<BearParams, ScenarioError> {
    let mut b = BearParams::paper(pendulum);
    s.apply(BEAR, &mut b)?;
    for d in disturbances {
        b.disturbances.push(super::disturbance::resolve(s.src, d, &b)?);
    }
    b.validate().map_err(|e| s.refused(e))?;
    Ok(b)
}
