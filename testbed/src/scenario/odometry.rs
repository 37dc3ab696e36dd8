//! `[odometry]`: the tread odometry recorded beside the states. The keys
//! are the odometry table's rows (`models::table::ODOMETRY`).

use controllers::config::samples_per_control;
use models::sensors::TreadOdometry;
use models::table::ODOMETRY;
use toml::Spanned;

use super::file::ParamTable;
use super::source::{ScenarioError, Source, show};
use super::table::{Section, keys};

/// The odometry, sampled at the controller's period unless told.
pub fn resolve(
    src: &Source,
    layer: Option<&Spanned<ParamTable>>,
    dt_s: f64,
    default_period_s: f64,
) -> Result<TreadOdometry, ScenarioError> {
    let empty = ParamTable::default();
    let s = Section {
        src,
        name: "odometry",
        table: layer.map_or(&empty, |l| l.get_ref()),
        fallback: layer.map(|l| l.span()),
    };
    s.check_keys(&keys(ODOMETRY).collect::<Vec<_>>())?;
    let mut odo = TreadOdometry { sample_period_s: default_period_s, ..TreadOdometry::default() };
    s.apply(ODOMETRY, &mut odo)?;
    odo.validate().map_err(|e| s.refused(e))?;
    if samples_per_control(odo.sample_period_s, dt_s).is_none() {
        return Err(s.at(
            "sample_period_s",
            format!(
                "{} is out of range; allowed: a whole multiple (>= 1) of plant.dt_s ({dt_s})",
                show(odo.sample_period_s)
            ),
        ));
    }
    Ok(odo)
}
