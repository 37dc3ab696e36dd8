//! The `BalanceController` variable table: the one place that says which
//! variables the FMU has. Value references are the row numbers;
//! `modelDescription.xml`, its ModelStructure, the GUID and the get/set
//! dispatch are all generated from these rows.
//!
//! Nothing here is written twice: the inputs and outputs are the
//! controller's interface (`controllers::interface`), the parameters its
//! parameter table (`controllers::PARAMS`), each row built from them at
//! compile time. Start values are a fresh model's, so they cannot drift from
//! the in-process controller.
//!
//! The table is a plain static: it allocates nothing, so a master that
//! loads and unloads the library again and again (fmpy's dask workers) leaks
//! nothing.

use controllers::config::BalanceLaw;
use controllers::interface::{
    DIRECT_STATE_INPUTS, IMU_ARRAY_INPUTS, IMU_ODOMETRY_INPUTS, N_TRIAD_INPUTS, OUTPUTS, Signal,
};
use controllers::params::{EnumDef, PARAMS, ParamEnum, ParamType, Value};
use controllers::{EstimatorKind, FdiMode, MeasurementMode, RaisedWindow};

use super::BalanceControllerModel as M;
use crate::fmi2::{Causality, EnumType, Kind, Variability, Variable};

const fn enum_type(def: &'static EnumDef) -> EnumType {
    EnumType { name: def.name, description: def.doc, items: def.items }
}

/// The enumerations the parameters take, declared in `<TypeDefinitions>`.
pub static ENUM_TYPES: [EnumType; 5] = [
    enum_type(BalanceLaw::DEF),
    enum_type(EstimatorKind::DEF),
    enum_type(FdiMode::DEF),
    enum_type(MeasurementMode::DEF),
    enum_type(RaisedWindow::DEF),
];

/// The declared type of an enumeration parameter. A parameter of an
/// enumeration missing from [`ENUM_TYPES`] fails the build here.
const fn declared(def: &'static EnumDef) -> &'static EnumType {
    let mut i = 0;
    while i < ENUM_TYPES.len() {
        if crate::fmi2::variables::same_name(ENUM_TYPES[i].name, def.name) {
            return &ENUM_TYPES[i];
        }
        i += 1;
    }
    panic!("an enumeration parameter whose type is not in ENUM_TYPES")
}

const N_DIRECT: usize = DIRECT_STATE_INPUTS.len();
const N_IMU: usize = IMU_ODOMETRY_INPUTS.len();
/// The array's triads; its odometry inputs are `imu_odometry`'s, declared
/// once.
const N_ARRAY: usize = N_TRIAD_INPUTS;
const FIRST_OUTPUT: usize = N_DIRECT + N_IMU + N_ARRAY;
const FIRST_PARAM: usize = FIRST_OUTPUT + OUTPUTS.len();
const N: usize = FIRST_PARAM + PARAMS.len();

const fn input(
    s: &Signal,
    index: usize,
    finite_only: bool,
    get: fn(&M, usize) -> f64,
    set: fn(&mut M, usize, f64),
) -> Variable<M> {
    Variable::real_input(s.name, s.doc, s.unit, index, finite_only, get, set)
}

const fn output(s: &Signal, index: usize) -> Variable<M> {
    Variable::real_output(s.name, s.doc, s.unit, index, |m, i| m.outputs[i])
}

fn real(m: &M, i: usize) -> f64 {
    match m.params.get(PARAMS[i].key) {
        Value::Real(x) => x,
        other => unreachable!("{} is real, not {other:?}", PARAMS[i].name),
    }
}

fn integer(m: &M, i: usize) -> i32 {
    match m.params.get(PARAMS[i].key) {
        Value::Integer(x) => x,
        other => unreachable!("{} is an integer, not {other:?}", PARAMS[i].name),
    }
}

fn code(m: &M, i: usize) -> i32 {
    match m.params.get(PARAMS[i].key) {
        Value::Enum(c) => c,
        other => unreachable!("{} is an enumeration, not {other:?}", PARAMS[i].name),
    }
}

fn boolean(m: &M, i: usize) -> bool {
    match m.params.get(PARAMS[i].key) {
        Value::Boolean(b) => b,
        other => unreachable!("{} is a boolean, not {other:?}", PARAMS[i].name),
    }
}

/// Sets a parameter the FMI layer has already checked against the row's
/// type, bounds and enumeration; the parameter table's own check (the same
/// range) runs again when the controller is built.
fn set(m: &mut M, i: usize, v: Value) {
    if let Err(e) = m.params.set(PARAMS[i].key, v) {
        m.rejected = Some(e);
    }
}

const fn parameter(i: usize) -> Variable<M> {
    let spec = &PARAMS[i];
    let kind = match spec.ty {
        ParamType::Real => Kind::Real {
            unit: Some(spec.unit),
            min: spec.range.fmi_min(),
            max: spec.range.fmi_max(),
            finite_only: true,
            get: real,
            set: Some(|m, i, v| set(m, i, Value::Real(v))),
        },
        ParamType::Integer => Kind::Integer {
            min: match spec.range.fmi_min() {
                Some(m) => Some(m as i32),
                None => None,
            },
            max: match spec.range.fmi_max() {
                Some(m) => Some(m as i32),
                None => None,
            },
            get: integer,
            set: Some(|m, i, v| set(m, i, Value::Integer(v))),
        },
        ParamType::Boolean => Kind::Boolean { get: boolean, set: Some(|m, i, v| set(m, i, Value::Boolean(v))) },
        ParamType::Enum(def) => Kind::Enumeration {
            declared_type: declared(def),
            get: code,
            set: Some(|m, i, v| set(m, i, Value::Enum(v))),
        },
        ParamType::Vector3 => panic!("the controller has no vector parameters"),
    };
    Variable {
        name: spec.name,
        description: spec.doc_const(),
        causality: Causality::Parameter,
        variability: Variability::Fixed,
        initial: None,
        index: i,
        kind,
    }
}

const fn build() -> [Variable<M>; N] {
    const PLACEHOLDER: Variable<M> = output(&OUTPUTS[0], 0);
    let mut table = [PLACEHOLDER; N];
    let mut i = 0;
    while i < N_DIRECT {
        table[i] = input(&DIRECT_STATE_INPUTS[i], i, true, |m, i| m.direct[i], |m, i, v| m.direct[i] = v);
        i += 1;
    }
    let mut j = 0;
    while j < N_IMU {
        table[N_DIRECT + j] = input(&IMU_ODOMETRY_INPUTS[j], j, true, |m, i| m.imu[i], |m, i, v| m.imu[i] = v);
        j += 1;
    }
    let mut a = 0;
    while a < N_ARRAY {
        // A dead array sensor's NaN reaches the controller, which excludes
        // the axis (or names it, without isolation).
        table[N_DIRECT + N_IMU + a] =
            input(&IMU_ARRAY_INPUTS[a], a, false, |m, i| m.array[i], |m, i, v| m.array[i] = v);
        a += 1;
    }
    let mut k = 0;
    while k < OUTPUTS.len() {
        table[FIRST_OUTPUT + k] = output(&OUTPUTS[k], k);
        k += 1;
    }
    let mut p = 0;
    while p < PARAMS.len() {
        table[FIRST_PARAM + p] = parameter(p);
        p += 1;
    }
    table
}

static TABLE: [Variable<M>; N] = build();

pub fn variables() -> &'static [Variable<M>] {
    &TABLE
}
