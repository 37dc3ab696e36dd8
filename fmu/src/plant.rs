//! What the plant FMUs (`BearPlant`, `PendulumRig`) share: their parameter
//! variables, generated from the plant and sensor table (`models::table`),
//! and the errors they refuse to start or step with.
//!
//! The variables: one per row, named `section.key`, three (`name[1]` to
//! `name[3]`) for a vector, with the row's unit, range and meaning. A row
//! added there is a variable here, nothing written. A model holds each
//! table's struct somewhere; [`section!`] writes the accessors that reach
//! it, and [`put`] lays a table's variables into the model's variable table
//! at compile time.

use paramtable::{Param, ParamType};

use crate::fmi2::{Causality, EnumType, Kind, StepSizeError, Variability, Variable};

/// Why a plant FMU cannot start or step. `model` is its name in its
/// parameters (`plant`, `rig`).
#[derive(Debug, Clone, thiserror::Error)]
pub enum PlantError {
    /// A parameter refused, by its `section.key`.
    #[error("{section}.{source}")]
    Parameter {
        section: &'static str,
        #[source]
        source: models::ParamError,
    },
    #[error(transparent)]
    Row(#[from] paramtable::Invalid),
    #[error("{what} = {period_s} s is not a whole multiple (>= 1) of {model}.dt_s = {dt_s} s")]
    NotWholeSteps { what: &'static str, model: &'static str, period_s: f64, dt_s: f64 },
    #[error("imu.sample_period_s = {period_s} s is out of range; allowed: at least {model}.dt_s ({dt_s} s)")]
    ImuFasterThanModel { model: &'static str, period_s: f64, dt_s: f64 },
    #[error("seed = {seed} and trial = {trial} must be >= 0")]
    NegativeSeed { seed: i32, trial: i32 },
    /// The rig's schedule, by its slot.
    #[error("event{slot}.t_s = {t_s} is out of range; allowed: a finite time >= 0")]
    EventTime { slot: usize, t_s: f64 },
    #[error("event{slot}.t_s = {t_s} s is before the event it follows; give events in time order")]
    EventOrder { slot: usize, t_s: f64 },
    #[error("event{slot}.angle_deg = {hole_deg}° is not a hole; allowed: multiples of 10° from -90° to 90°")]
    NotAHole { slot: usize, hole_deg: f64 },
    #[error("event{slot}.angle_deg = {angle_deg} is not finite")]
    HoldAngle { slot: usize, angle_deg: f64 },
    #[error("the {model} is not initialized")]
    NotInitialized { model: &'static str },
    #[error(transparent)]
    Step(#[from] StepSizeError),
    /// The engine stopped the world (a non-finite state, energy that grew).
    #[error("the {model} stopped: {source}")]
    Run {
        model: &'static str,
        #[source]
        source: std::sync::Arc<cosim::RunError>,
    },
}

impl PlantError {
    /// The engine's refusal of `model`: a model's parameter by its key,
    /// anything else as the run stopping.
    pub fn run(model: &'static str, e: cosim::RunError) -> Self {
        match e {
            cosim::RunError::Model(source) => PlantError::Parameter { section: model, source },
            other => PlantError::Run { model, source: std::sync::Arc::new(other) },
        }
    }

    /// A parameter of `section` refused by its model's check.
    pub fn parameter(section: &'static str) -> impl Fn(models::ParamError) -> Self {
        move |source| PlantError::Parameter { section, source }
    }
}

/// How the variables of one table reach its struct inside the model `M`.
/// The index a variable passes is `3·row + component`.
pub struct Access<M: 'static> {
    pub real: fn(&M, usize) -> f64,
    pub set_real: fn(&mut M, usize, f64),
    pub integer: fn(&M, usize) -> i32,
    pub set_integer: fn(&mut M, usize, i32),
    pub boolean: fn(&M, usize) -> bool,
    pub set_boolean: fn(&mut M, usize, bool),
}

/// Writes `mod $name`, the accessors of the table `$rows` (over `$P`) whose
/// struct the model `$M` reaches with `$get` and `$get_mut`, and its
/// [`Access`] as `$name::ACCESS`. A value the FMI layer let through but the
/// row refuses (it checks the same range) goes to the model's `rejected`,
/// reported when it initializes.
macro_rules! section {
    ($name:ident: $M:ty, $P:ty, $rows:path, |$m:ident| $get:expr, |$mm:ident| $get_mut:expr) => {
        mod $name {
            #[allow(unused_imports)]
            use super::*;
            use paramtable::Value;

            pub const ROWS: &[paramtable::Param<$P>] = $rows;

            fn part($m: &$M) -> &$P {
                $get
            }

            fn part_mut($mm: &mut $M) -> &mut $P {
                $get_mut
            }

            fn set(m: &mut $M, i: usize, v: Value) {
                if let Err(e) = ROWS[i / 3].set(part_mut(m), v) {
                    m.rejected = Some(e);
                }
            }

            fn real(m: &$M, i: usize) -> f64 {
                match ROWS[i / 3].get(part(m)) {
                    Value::Real(x) => x,
                    Value::Vector3(x) => x[i % 3],
                    other => unreachable!("{} is real, not {other:?}", ROWS[i / 3].name),
                }
            }

            fn set_real(m: &mut $M, i: usize, x: f64) {
                let v = match ROWS[i / 3].get(part(m)) {
                    Value::Vector3(mut c) => {
                        c[i % 3] = x;
                        Value::Vector3(c)
                    }
                    _ => Value::Real(x),
                };
                set(m, i, v)
            }

            fn integer(m: &$M, i: usize) -> i32 {
                match ROWS[i / 3].get(part(m)) {
                    Value::Integer(x) | Value::Enum(x) => x,
                    other => unreachable!("{} is an integer, not {other:?}", ROWS[i / 3].name),
                }
            }

            fn set_integer(m: &mut $M, i: usize, x: i32) {
                let v = match ROWS[i / 3].ty {
                    paramtable::ParamType::Enum(_) => Value::Enum(x),
                    _ => Value::Integer(x),
                };
                set(m, i, v)
            }

            fn boolean(m: &$M, i: usize) -> bool {
                match ROWS[i / 3].get(part(m)) {
                    Value::Boolean(b) => b,
                    other => unreachable!("{} is a boolean, not {other:?}", ROWS[i / 3].name),
                }
            }

            fn set_boolean(m: &mut $M, i: usize, b: bool) {
                set(m, i, Value::Boolean(b))
            }

            pub const ACCESS: $crate::plant::Access<$M> =
                $crate::plant::Access { real, set_real, integer, set_integer, boolean, set_boolean };
        }
    };
}

pub(crate) use section;

/// How many variables `rows` make.
pub const fn count<P>(rows: &[Param<P>]) -> usize {
    let mut n = 0;
    let mut i = 0;
    while i < rows.len() {
        n += match rows[i].ty {
            ParamType::Vector3 => 3,
            _ => 1,
        };
        i += 1;
    }
    n
}

/// The model's declared enumeration named `name`; one missing from
/// `enums` fails the build.
const fn declared(enums: &'static [EnumType], name: &str) -> &'static EnumType {
    let mut i = 0;
    while i < enums.len() {
        if crate::fmi2::variables::same_name(enums[i].name, name) {
            return &enums[i];
        }
        i += 1;
    }
    panic!("a parameter of an enumeration the model does not declare")
}

/// The variables of `rows` laid into `table` from `at`; returns where the
/// next goes.
pub const fn put<M, P>(
    table: &mut [Variable<M>],
    mut at: usize,
    rows: &'static [Param<P>],
    access: &Access<M>,
    enums: &'static [EnumType],
) -> usize {
    let mut r = 0;
    while r < rows.len() {
        let row = &rows[r];
        let (min, max) = (row.range.fmi_min(), row.range.fmi_max());
        let kind = match row.ty {
            ParamType::Real | ParamType::Vector3 => Kind::Real {
                unit: Some(row.unit),
                min,
                max,
                finite_only: true,
                get: access.real,
                set: Some(access.set_real),
            },
            ParamType::Integer => Kind::Integer {
                min: match min {
                    Some(m) => Some(m as i32),
                    None => None,
                },
                max: match max {
                    Some(m) => Some(m as i32),
                    None => None,
                },
                get: access.integer,
                set: Some(access.set_integer),
            },
            ParamType::Boolean => Kind::Boolean { get: access.boolean, set: Some(access.set_boolean) },
            ParamType::Enum(def) => Kind::Enumeration {
                declared_type: declared(enums, def.name),
                get: access.integer,
                set: Some(access.set_integer),
            },
        };
        let components = match row.ty {
            ParamType::Vector3 => 3,
            _ => 1,
        };
        let mut c = 0;
        while c < components {
            table[at] = Variable {
                name: if components == 3 { row.component_names[c] } else { row.name },
                description: row.doc(),
                causality: Causality::Parameter,
                variability: Variability::Fixed,
                initial: None,
                index: 3 * r + c,
                kind,
            };
            at += 1;
            c += 1;
        }
        r += 1;
    }
    at
}

/// An enumeration as `<TypeDefinitions>` declares it, from its table's
/// definition.
pub const fn enum_type(def: &'static paramtable::EnumDef) -> EnumType {
    EnumType { name: def.name, description: def.doc, items: def.items }
}
