//! `[controller]` and `[estimator]`: read off the controller's parameter
//! table (`controllers::PARAMS`), so that every key, its type, range and
//! default, and its error are the table's. Nothing here names a parameter
//! except to give it the plant's value by default.

use std::ops::Range;
use std::path::PathBuf;

use controllers::config::samples_per_control;
use controllers::params::{ParamType, Section};
use controllers::{BalanceController, ConfigError, ControllerParams, PARAMS, ParamKey, ParamSpec, Value};
use cosim::MountedImu;
use cosim::experiments::balance::{Sensing, Truth};
use cosim::unit::fmu::{FmuParameter, FmuValue};
use cosim::unit::hosting::{HOSTING, Hosting};
use models::BalanceState;
use models::balance::BearBody;
use models::sensors::DirectStateSensor;
use toml::Spanned;

use super::file::ParamTable;
use super::source::{ScenarioError, Source, show};

/// The two tables of one variant, base overlaid by its own.
pub struct Tables<'a> {
    pub controller: &'a ParamTable,
    pub estimator: &'a ParamTable,
    /// Where to point at a parameter left at its default.
    pub fallback: Option<Range<usize>>,
}

pub struct ControllerSetup {
    pub params: ControllerParams,
    /// `[controller] fmu`: run the controller from this FMU.
    pub fmu: Option<PathBuf>,
    /// `[controller.fmu_parameters]`, checked against the FMU when it loads.
    pub fmu_parameters: Vec<FmuParameter>,
    /// `fmu_host`, `fmu_call_timeout_s`, `fmu_memory_limit_mb`.
    pub hosting: Hosting,
}

/// A key the scenario wrote: which parameter, and where.
struct Written {
    key: ParamKey,
    key_span: Range<usize>,
    value_span: Range<usize>,
}

#[allow(clippy::too_many_arguments)]
pub fn resolve(
    src: &Source,
    t: Tables,
    truth: &Truth,
    imus: &[MountedImu<BearBody>],
    sensing: &Sensing,
    x0: &BalanceState,
    sensor: &DirectStateSensor,
    plant_dt_span: Option<Range<usize>>,
) -> Result<ControllerSetup, ScenarioError> {
    let plant = truth.pendulum();
    let d = ControllerParams::default();
    // The MPC knows the treads it commands: the BEAR's limits on Rapier.
    let (u_max, a_max) = match truth {
        Truth::Rapier(bear) => (bear.tread_speed_limit_m_per_s, bear.tread_accel_limit_m_per_s2),
        _ => (d.mpc_u_max_m_per_s, d.mpc_a_max_m_per_s2),
    };
    // The controller assumes the plant it balances, starts from its initial
    // state, and samples as the paper did: every step of an analytic plant
    // (10 ms), every 10 ms on Rapier's 1-ms clock.
    let mut p = ControllerParams {
        mass_kg: plant.mass_kg,
        vertical_force_n: plant.vertical_force_n,
        z_cm_m: plant.z_cm_m,
        sample_period_s: if matches!(truth, Truth::Rapier(_)) { d.sample_period_s } else { plant.dt_s },
        x_cm_0_est_m: x0.x_cm_m,
        x_cm_dot_0_est_m_per_s: x0.x_cm_dot_m_per_s,
        x_zmp_0_est_m: x0.x_zmp_m,
        link_length_m: plant.link_length_m,
        measurement_mode: sensing.mode(),
        measure_velocity: sensor.measure_velocity,
        mpc_u_max_m_per_s: u_max,
        mpc_a_max_m_per_s2: a_max,
        ..d
    };
    let mut written: Vec<Written> = Vec::new();
    let mut fmu = None;
    let array: Vec<&MountedImu<BearBody>> = match sensing {
        Sensing::ImuArray { slots } => slots.iter().map(|&i| &imus[i]).collect(),
        _ => Vec::new(),
    };
    cosim::experiments::balance::set_array_params(&array, plant.gravity_m_per_s2, &mut p);
    let mpc = t.controller.table("mpc").cloned().unwrap_or_default();
    let fdi = t.controller.table("fdi").cloned().unwrap_or_default();
    for (name, _) in &t.controller.tables {
        if !["mpc", "fdi", "fmu_parameters"].contains(&name.get_ref().as_str()) {
            return Err(src.field_error(
                Some(name.span()),
                name.get_ref(),
                format!(
                    "no table `controller.{}`; allowed: `controller.mpc`, `controller.fdi`, `controller.fmu_parameters`",
                    name.get_ref()
                ),
            ));
        }
    }
    let fmu_parameters = match t.controller.table("fmu_parameters") {
        Some(table) => fmu_parameters(src, table)?,
        None => Vec::new(),
    };
    if let Some((name, _)) = t.estimator.tables.iter().chain(&mpc.tables).chain(&fdi.tables).next() {
        return Err(src.field_error(Some(name.span()), name.get_ref(), format!("no table `{}` here", name.get_ref())));
    }
    for (section, table) in [
        (Section::Controller, t.controller),
        (Section::ControllerMpc, &mpc),
        (Section::ControllerFdi, &fdi),
        (Section::Estimator, t.estimator),
    ] {
        for (key, value) in &table.entries {
            if section == Section::Controller && key.get_ref() == "fmu" {
                fmu = Some(fmu_path(src, value)?);
                continue;
            }
            if section == Section::Controller && super::table::keys(HOSTING).any(|k| k == key.get_ref()) {
                continue;
            }
            let spec = PARAMS
                .iter()
                .find(|s| s.section == section && s.toml_key == key.get_ref())
                .ok_or_else(|| unknown_key(src, section, key))?;
            let v = convert(src, spec, value)?;
            p.set(spec.key, v).map_err(|e| out_of_range(src, value.span(), spec, &e))?;
            written.push(Written { key: spec.key, key_span: key.span(), value_span: value.span() });
        }
    }
    let was_written = |key: ParamKey| written.iter().find(|w| w.key == key);
    for spec in &PARAMS {
        if let (Some(leader), None) = (spec.follows, was_written(spec.key)) {
            // Same type and range by construction (a raised R follows R).
            p.set(spec.key, p.get(leader)).map_err(|e| out_of_range(src, 0..0, spec, &e))?;
        }
    }
    for w in &written {
        if let Some(why) = p.inactive(w.key) {
            return Err(src.field_error(
                Some(w.key_span.clone()),
                w.key.spec().toml_key,
                format!("{} {why}", w.key.name()),
            ));
        }
    }
    let fallback = |spec: &ParamSpec, message: String| {
        let table = spec.section.table().unwrap_or("controller");
        src.error(t.fallback.clone(), format!("{table}.{}", spec.toml_key), message)
    };
    if samples_per_control(p.sample_period_s, plant.dt_s).is_none() {
        let spec = ParamKey::SamplePeriodS.spec();
        let message = format!(
            "{} is out of range; allowed: a whole multiple (>= 1) of plant.dt_s ({})",
            show(p.sample_period_s),
            plant.dt_s
        );
        return Err(match was_written(ParamKey::SamplePeriodS) {
            Some(w) => src.field_error(Some(w.value_span.clone()), spec.toml_key, message),
            None => fallback(spec, message),
        });
    }
    let refused = |e: ConfigError| -> ScenarioError {
        let ConfigError::Invalid { key, value, allowed } = &e else {
            // No steady-state filter for this model: the estimator's choice.
            let spec = ParamKey::Estimator.spec();
            return match was_written(ParamKey::Estimator) {
                Some(w) => src.field_error(Some(w.value_span.clone()), spec.toml_key, e.to_string()),
                None => fallback(spec, e.to_string()),
            };
        };
        let spec = key.spec();
        let message = format!("{} is out of range; allowed: {allowed}", shown(*value));
        if let Some(w) = was_written(*key) {
            return src.field_error(Some(w.value_span.clone()), spec.toml_key, message);
        }
        // A default that clashes with a value the user did write: point at
        // what they wrote.
        let clash = match key {
            ParamKey::ControlPeriodS => {
                was_written(ParamKey::SamplePeriodS).map(|w| w.value_span.clone()).or(plant_dt_span.clone())
            }
            _ => None,
        };
        match clash {
            Some(span) => {
                let path = src.key_path_at(span.start);
                src.error(
                    Some(span),
                    path,
                    format!(
                        "the default {} = {} does not fit the value set here; allowed: {allowed}",
                        spec.name,
                        shown(*value)
                    ),
                )
            }
            None => fallback(spec, message),
        }
    };
    // Building the controller checks every rule between parameters and
    // solves the Riccati equation: a model with no steady-state filter is
    // refused here, not halfway through a run.
    BalanceController::new(&p).map_err(refused)?;
    let mut hosting = Hosting::default();
    let hosting_keys =
        super::table::Section { src, name: "controller", table: t.controller, fallback: t.fallback.clone() };
    hosting_keys.apply(HOSTING, &mut hosting)?;
    Ok(ControllerSetup { params: p, fmu, fmu_parameters, hosting })
}

/// `[controller.fmu_parameters]`: a foreign FMU's own parameters, by its
/// modelDescription names. Their types are the FMU's, checked when it is
/// loaded; here only what no FMU could take is refused, and the testbed's
/// own parameters, which have one place to be set.
fn fmu_parameters(src: &Source, table: &ParamTable) -> Result<Vec<FmuParameter>, ScenarioError> {
    if let Some((name, _)) = table.tables.first() {
        return Err(src.field_error(
            Some(name.span()),
            name.get_ref(),
            format!("fmu_parameters.{} is a table; expected a float, integer, boolean or string", name.get_ref()),
        ));
    }
    let mut out = Vec::new();
    for (key, value) in &table.entries {
        let name = key.get_ref();
        if let Some(spec) = PARAMS.iter().find(|s| s.name == name) {
            let table = spec.section.table().unwrap_or("controller");
            return Err(src.field_error(
                Some(key.span()),
                name,
                format!(
                    "`{name}` is the testbed's own controller parameter, set on every FMU that declares it; write it as `[{table}] {}`",
                    spec.toml_key
                ),
            ));
        }
        let v = match value.get_ref() {
            toml::Value::Float(x) => FmuValue::Real(*x),
            toml::Value::Integer(i) => FmuValue::Integer(*i),
            toml::Value::Boolean(b) => FmuValue::Boolean(*b),
            toml::Value::String(s) => FmuValue::String(s.clone()),
            other => {
                return Err(src.field_error(
                    Some(value.span()),
                    name,
                    format!("invalid type: {}, expected a float, integer, boolean or string", other.type_str()),
                ));
            }
        };
        if let FmuValue::Real(x) = v
            && !x.is_finite()
        {
            return Err(src.field_error(
                Some(value.span()),
                name,
                format!("{x} is out of range; allowed: a finite number"),
            ));
        }
        let (line, _) = src.position(key.span().start);
        out.push(FmuParameter { name: name.clone(), value: v, origin: format!("{}:{line}", src.path.display()) });
    }
    Ok(out)
}

use super::table::shown;

fn out_of_range(src: &Source, span: Range<usize>, spec: &ParamSpec, e: &ConfigError) -> ScenarioError {
    let message = match e {
        ConfigError::Invalid { value, allowed, .. } => format!("{} is out of range; allowed: {allowed}", shown(*value)),
        other => other.to_string(),
    };
    src.field_error(Some(span), spec.toml_key, message)
}

fn unknown_key(src: &Source, section: Section, key: &Spanned<String>) -> ScenarioError {
    let mut allowed: Vec<String> =
        PARAMS.iter().filter(|s| s.section == section).map(|s| format!("`{}`", s.toml_key)).collect();
    if section == Section::Controller {
        let hosting = super::table::keys(HOSTING).map(|k| format!("`{k}`"));
        allowed.splice(0..0, std::iter::once("`fmu`".to_string()).chain(hosting));
    }
    src.field_error(
        Some(key.span()),
        key.get_ref(),
        format!("unknown field `{}`, expected one of {}", key.get_ref(), allowed.join(", ")),
    )
}

/// A TOML value as the parameter's type.
fn convert(src: &Source, spec: &ParamSpec, v: &Spanned<toml::Value>) -> Result<Value, ScenarioError> {
    let range = match spec.ty {
        ParamType::Integer => spec.range.describe(),
        _ => String::new(),
    };
    super::table::convert(src, spec.toml_key, spec.ty, &range, v)
}

fn fmu_path(src: &Source, v: &Spanned<toml::Value>) -> Result<PathBuf, ScenarioError> {
    let toml::Value::String(s) = v.get_ref() else {
        return Err(src.field_error(
            Some(v.span()),
            "fmu",
            format!("invalid type: {}, expected a path", v.get_ref().type_str()),
        ));
    };
    let path = PathBuf::from(s);
    if !path.is_file() {
        return Err(src.field_error(
            Some(v.span()),
            "fmu",
            format!(
                "`{}` is not a file (relative paths start at the working directory); build one with `testbed fmu build`",
                path.display()
            ),
        ));
    }
    Ok(path)
}
