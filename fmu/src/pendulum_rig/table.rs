//! The `PendulumRig` variable table, generated: the outputs, a parameter for
//! every row of the plant and sensor table (`models::table`) it holds, named
//! by its scenario key (`rig.link_length_m` is `[rig] link_length_m`), the
//! seed and trial, and the schedule's slots (`event3.t_s` is the third
//! `[[events]]` entry's `t_s`). Start values are a fresh model's, the
//! testbed's defaults; ranges are the rows'.

use controllers::interface::Signal;
use cosim::experiments::rig::RigAction;
use models::rig::{Encoder, RigParams};
use models::sensors::imu::{ImuChoice, Preset};
use models::table;
use paramtable::ParamEnum;

use super::PendulumRigModel as M;
use crate::fmi2::{Causality, EnumType, Kind, Variability, Variable};
use crate::plant::{count, enum_type, put, section};

const fn signal(name: &'static str, unit: &'static str, doc: &'static str) -> Signal {
    Signal { name, unit, doc }
}

/// The outputs, in the order `Running::outputs` writes them.
pub const OUTPUTS: [Signal; 14] = [
    signal("theta_true_rad", "rad", "True link angle: 0 hanging, positive toward +x, pi/2 horizontal"),
    signal("omega_true_rad_per_s", "rad/s", "True link rate"),
    signal("theta_encoder_rad", "rad", "Encoder reading (systematic error, whole counts), latest sample"),
    signal("theta_imu_rad", "rad", "IMU attitude output: tilt about its z axis, latest sample"),
    signal("imu_gyro_x_rad_per_s", "rad/s", "IMU gyro x, sensor frame, latest sample"),
    signal("imu_gyro_y_rad_per_s", "rad/s", "IMU gyro y, sensor frame, latest sample"),
    signal("imu_gyro_z_rad_per_s", "rad/s", "IMU gyro z (about the pivot), sensor frame, latest sample"),
    signal("imu_accel_x_m_per_s2", "m/s2", "IMU accelerometer x (specific force), sensor frame, latest sample"),
    signal("imu_accel_y_m_per_s2", "m/s2", "IMU accelerometer y (specific force), sensor frame, latest sample"),
    signal("imu_accel_z_m_per_s2", "m/s2", "IMU accelerometer z (specific force), sensor frame, latest sample"),
    signal("contact_force_n", "N", "Force of the link on the pins during the last physics step"),
    signal("energy_j", "J", "Mechanical energy of the link"),
    signal("held", "1", "1 while a hold locks the link, else 0"),
    signal("pins", "1", "Pins standing in holes"),
];

/// Slots of the schedule.
pub const N_EVENTS: usize = 16;

/// The code of an empty slot.
pub const NONE: i32 = 1;

/// `[[events]] action`, items named as the scenario's values.
pub const ACTIONS: [(&str, i32, &str); 5] = [
    ("none", NONE, "An empty slot"),
    ("hold", 2, "Lock the link at angle_deg (moving it there at rig.hold_move_rate_deg_per_s)"),
    ("release", 3, "Let the link swing freely"),
    ("insert_pin", 4, "Stand a pin in the hole at angle_deg"),
    ("remove_pin", 5, "Pull the pin from the hole at angle_deg"),
];

/// `[[events]] action` and `[imu] preset`.
pub static ENUM_TYPES: [EnumType; 2] = [
    EnumType { name: "RigAction", description: "What a scheduled event does ([[events]] action)", items: &ACTIONS },
    enum_type(Preset::DEF),
];

section!(rig: M, RigParams, table::RIG, |m| &m.rig, |m| &mut m.rig);
section!(encoder: M, Encoder, table::ENCODER, |m| &m.encoder, |m| &mut m.encoder);
section!(imu: M, ImuChoice, table::IMU, |m| &m.imu, |m| &mut m.imu);

/// A slot's action from its code and angle; `None` for an empty slot.
pub fn action_of(code: i32, angle_deg: f64) -> Option<RigAction> {
    match code {
        2 => Some(RigAction::Hold { angle_deg }),
        3 => Some(RigAction::Release),
        4 => Some(RigAction::InsertPin { hole_deg: angle_deg }),
        5 => Some(RigAction::RemovePin { hole_deg: angle_deg }),
        _ => None,
    }
}

/// The slot's code and angle of `action`.
pub fn code_of(action: RigAction) -> (i32, f64) {
    match action {
        RigAction::Hold { angle_deg } => (2, angle_deg),
        RigAction::Release => (3, 0.0),
        RigAction::InsertPin { hole_deg } => (4, hole_deg),
        RigAction::RemovePin { hole_deg } => (5, hole_deg),
    }
}

const fn output(s: &Signal, index: usize) -> Variable<M> {
    Variable::real_output(s.name, s.doc, s.unit, index, |m, i| m.outputs[i])
}

const fn parameter(name: &'static str, description: &'static str, index: usize, kind: Kind<M>) -> Variable<M> {
    Variable {
        name,
        description,
        causality: Causality::Parameter,
        variability: Variability::Fixed,
        initial: None,
        index,
        kind,
    }
}

const fn real_at(
    name: &'static str,
    unit: &'static str,
    description: &'static str,
    index: usize,
    get: fn(&M, usize) -> f64,
    set: fn(&mut M, usize, f64),
) -> Variable<M> {
    parameter(
        name,
        description,
        index,
        Kind::Real { unit: Some(unit), min: None, max: None, finite_only: true, get, set: Some(set) },
    )
}

/// The FMU's own parameters, after the table's.
const OWN: [Variable<M>; 2] = [
    parameter(
        "seed",
        "The scenario's seed: the IMU's stream is drawn from it as the testbed draws it",
        0,
        Kind::Integer { min: Some(0), max: None, get: |m, _| m.seed, set: Some(|m, _, v| m.seed = v) },
    ),
    parameter(
        "trial",
        "The trial's index (testbed run: 0)",
        0,
        Kind::Integer { min: Some(0), max: None, get: |m, _| m.trial, set: Some(|m, _, v| m.trial = v) },
    ),
];

macro_rules! slot_names {
    ($($k:literal)*) => {
        [$([concat!("event", $k, ".t_s"), concat!("event", $k, ".action"), concat!("event", $k, ".angle_deg")]),*]
    };
}

const SLOT_NAMES: [[&str; 3]; N_EVENTS] = slot_names!(1 2 3 4 5 6 7 8 9 10 11 12 13 14 15 16);

const N_FIXED: usize = count(table::RIG) + count(table::ENCODER) + count(table::IMU) + OWN.len();
const N: usize = OUTPUTS.len() + N_FIXED + 3 * N_EVENTS;

const fn build() -> [Variable<M>; N] {
    const PLACEHOLDER: Variable<M> = output(&OUTPUTS[0], 0);
    let mut t = [PLACEHOLDER; N];
    let mut k = 0;
    while k < OUTPUTS.len() {
        t[k] = output(&OUTPUTS[k], k);
        k += 1;
    }
    // The order of the scenario's sections: [rig], [encoder], [imu].
    let mut at = OUTPUTS.len();
    at = put(&mut t, at, rig::ROWS, &rig::ACCESS, &ENUM_TYPES);
    at = put(&mut t, at, encoder::ROWS, &encoder::ACCESS, &ENUM_TYPES);
    at = put(&mut t, at, imu::ROWS, &imu::ACCESS, &ENUM_TYPES);
    t[at] = OWN[0];
    t[at + 1] = OWN[1];
    let first = at + 2;
    let mut s = 0;
    while s < N_EVENTS {
        let [t_name, action_name, angle_name] = SLOT_NAMES[s];
        t[first + 3 * s] =
            real_at(t_name, "s", "When the event happens", s, |m, i| m.event_t_s[i], |m, i, v| m.event_t_s[i] = v);
        t[first + 3 * s + 1] = parameter(
            action_name,
            "What the event does (none: an empty slot)",
            s,
            Kind::Enumeration {
                declared_type: &ENUM_TYPES[0],
                get: |m, i| m.event_action[i],
                set: Some(|m, i, v| m.event_action[i] = v),
            },
        );
        t[first + 3 * s + 2] = real_at(
            angle_name,
            "deg",
            "The hold's angle, or the pin's hole",
            s,
            |m, i| m.event_angle_deg[i],
            |m, i, v| m.event_angle_deg[i] = v,
        );
        s += 1;
    }
    assert!(first + 3 * N_EVENTS == N, "every variable has its place");
    t
}

static TABLE: [Variable<M>; N] = build();

pub fn variables() -> &'static [Variable<M>] {
    &TABLE
}
