//! `testbed params`: every parameter a scenario can set, read off the
//! tables that declare them (the plant's and sensors', `models::table`; the
//! controller's, `controllers::PARAMS`): its key, type, unit, default, range
//! and meaning. The reference the guide points to, so it is never out of
//! date.

use controllers::PARAMS;
use controllers::params::{ParamType, Range, Section};
use models::rig::{Encoder, RigParams};
use models::sensors::imu::{ImuChoice, ImuConfig, ImuMount, MountOrientation, TiltFilter};
use models::sensors::{DirectStateSensor, TreadOdometry};
use models::table;
use models::{BalanceState, BearParams, PendulumParams};
use paramtable::{Param, Value};
use serde::Serialize;

use super::CommandError;
use crate::output::Report;

/// One parameter as the reference lists it.
#[derive(Debug, Clone, Serialize)]
pub struct Row {
    /// The scenario table, `plant`, `controller.mpc`, …
    pub table: String,
    pub key: String,
    /// What an FMU calls it.
    pub fmu_name: String,
    pub r#type: String,
    pub unit: String,
    pub default: String,
    pub allowed: String,
    pub meaning: String,
}

/// The parameters of the asked tables, in the tables' order.
#[derive(Debug, Clone, Serialize)]
pub struct Params {
    pub rows: Vec<Row>,
}

fn type_name(ty: ParamType) -> String {
    match ty {
        ParamType::Real => "real".into(),
        ParamType::Integer => "integer".into(),
        ParamType::Boolean => "boolean".into(),
        ParamType::Enum(def) => def.item_names().replace('"', ""),
        ParamType::Vector3 => "[x, y, z]".into(),
    }
}

fn allowed(ty: ParamType, range: Range, key: &str) -> String {
    match ty {
        ParamType::Real | ParamType::Integer | ParamType::Vector3 => range.describe_for(key),
        ParamType::Boolean => "true, false".into(),
        ParamType::Enum(def) => format!("one of {}", def.item_names()),
    }
}

fn shown(v: Value, ty: ParamType) -> String {
    match (v, ty) {
        (Value::Enum(code), ParamType::Enum(def)) => def.name_of(code).unwrap_or("?").to_string(),
        (Value::Real(x), _) => crate::scenario::show(x),
        (other, _) => other.to_string(),
    }
}

fn rows_of<P>(rows: &[Param<P>], defaults: &P, note: Option<&str>) -> impl Iterator<Item = Row> {
    rows.iter().filter(|r| r.scenario).map(move |r| Row {
        table: r.section.to_string(),
        key: r.key.to_string(),
        fmu_name: r.name.to_string(),
        r#type: type_name(r.ty),
        unit: r.unit.to_string(),
        default: shown(r.get(defaults), r.ty),
        allowed: allowed(r.ty, r.range, r.key),
        meaning: match note {
            Some(n) => format!("{} ({n})", r.doc()),
            None => r.doc().to_string(),
        },
    })
}

/// Every parameter, or those of `tables` (`plant`, `controller.mpc`, …).
pub fn params(tables: &[String]) -> Result<Params, CommandError> {
    let pendulum = PendulumParams::default();
    let bear = BearParams::paper(pendulum);
    let mut rows: Vec<Row> = Vec::new();
    rows.extend(rows_of(table::PENDULUM, &pendulum, None));
    rows.extend(rows_of(table::INITIAL, &BalanceState::PAPER_INITIAL, None));
    rows.extend(rows_of(table::BEAR, &bear, Some("truth = \"rapier\" only")));
    rows.extend(rows_of(table::DIRECT_STATE, &DirectStateSensor::default(), None));
    rows.extend(rows_of(table::IMPACT, &DirectStateSensor::default(), None));
    rows.extend(rows_of(table::ODOMETRY, &TreadOdometry::default(), None));
    rows.extend(rows_of(table::RIG, &RigParams::default(), None));
    rows.extend(rows_of(table::ENCODER, &Encoder::default(), None));
    rows.extend(rows_of(table::IMU, &ImuChoice::default(), None));
    let imu = ImuChoice::default();
    let mount = ImuConfig {
        errors: imu.preset.errors(),
        mount: ImuMount { lever_arm_m: [0.0; 3], orientation: MountOrientation::Aligned },
        sample_period_s: imu.sample_period_s,
        filter: TiltFilter::default(),
        shock: None,
    };
    rows.extend(rows_of(table::IMU_MOUNT, &mount, Some("defaults: the preset's, and the experiment's mount point")));
    rows.extend(
        rows_of(
            cosim::unit::hosting::HOSTING,
            &cosim::unit::hosting::Hosting::default(),
            Some("how `[controller] fmu` runs"),
        )
        .map(|r| Row { fmu_name: String::new(), ..r }),
    );
    for spec in PARAMS.iter().filter(|s| s.section != Section::Derived) {
        rows.push(Row {
            table: spec.section.table().unwrap_or("controller").to_string(),
            key: spec.toml_key.to_string(),
            fmu_name: spec.name.to_string(),
            r#type: type_name(spec.ty),
            unit: spec.unit.to_string(),
            default: shown(spec.default_value(), spec.ty),
            allowed: allowed(spec.ty, spec.range, spec.toml_key),
            meaning: spec.doc().split_whitespace().collect::<Vec<_>>().join(" "),
        });
    }
    if !tables.is_empty() {
        let known: Vec<String> = {
            let mut t: Vec<String> = Vec::new();
            for r in &rows {
                if !t.contains(&r.table) {
                    t.push(r.table.clone());
                }
            }
            t
        };
        if let Some(unknown) = tables.iter().find(|t| !known.contains(t)) {
            return Err(CommandError::Usage(format!("no table `{unknown}`; allowed: {}", known.join(", "))));
        }
        rows.retain(|r| tables.contains(&r.table));
    }
    Ok(Params { rows })
}

impl Report for Params {
    fn table(&self) -> String {
        let mut out = String::new();
        let mut table = "";
        for r in &self.rows {
            if r.table != table {
                table = &r.table;
                out.push_str(&format!("\n[{table}]\n"));
            }
            let unit = if r.unit == "1" { String::new() } else { format!(" {}", r.unit) };
            out.push_str(&format!(
                "  {:<32} {:<10} default {}{unit}; allowed: {}\n      {}\n",
                r.key, r.r#type, r.default, r.allowed, r.meaning
            ));
        }
        out.trim_start().to_string()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_scenario_key_of_every_table_is_listed_once_with_its_default() {
        let all = params(&[]).unwrap();
        let plant: Vec<&Row> = all.rows.iter().filter(|r| r.table == "plant").collect();
        assert!(plant.iter().any(|r| r.key == "base_mass_kg" && r.default == "50" && r.meaning.contains("rapier")));
        let mpc = params(&["controller.mpc".into()]).unwrap();
        assert!(mpc.rows.iter().all(|r| r.table == "controller.mpc") && mpc.rows.iter().any(|r| r.key == "horizon"));
        let mut names: Vec<(&str, &str)> = all.rows.iter().map(|r| (r.table.as_str(), r.key.as_str())).collect();
        let n = names.len();
        names.sort();
        names.dedup();
        assert_eq!(names.len(), n, "a parameter is listed twice");
        // How a controller FMU is hosted: scenario keys, not FMU variables.
        let host = all.rows.iter().find(|r| r.key == "fmu_host").expect("fmu_host is listed");
        assert!(host.table == "controller" && host.fmu_name.is_empty() && host.default == "auto", "{host:?}");
        assert!(params(&["plnt".into()]).is_err());
    }
}
