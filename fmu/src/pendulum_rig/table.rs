//! The `PendulumRig` variable table. Parameters are named by their scenario
//! keys (`rig.link_length_m` is `[rig] link_length_m`; `event3.t_s` the
//! third `[[events]]` entry's `t_s`) and read and write the testbed's own
//! types in the model, so no row holds a default.

use controllers::interface::Signal;
use cosim::experiments::rig::RigAction;
use models::rig::SineError;
use models::sensors::imu::Preset;

use super::PendulumRigModel as M;
use crate::fmi2::{Causality, EnumType, Kind, Variability, Variable};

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

pub static ENUM_TYPES: [EnumType; 2] = [
    EnumType { name: "RigAction", description: "What a scheduled event does ([[events]] action)", items: &ACTIONS },
    EnumType {
        name: "ImuPreset",
        description: "The IMU's error model ([imu] preset)",
        items: &[
            ("xsens-mti", 1, "Xsens MT-i, Allan-variance figures of the redundant-IMU paper's Table 3"),
            ("3dm-gx1", 2, "MicroStrain 3DM-GX1, the robot-balance paper's sensor"),
            ("ideal", 3, "No errors"),
        ],
    },
];

pub const PRESETS: [Preset; 3] = Preset::ALL;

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

const fn real(
    name: &'static str,
    unit: &'static str,
    description: &'static str,
    get: fn(&M, usize) -> f64,
    set: fn(&mut M, usize, f64),
) -> Variable<M> {
    real_at(name, unit, description, 0, get, set)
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

fn preset_code(m: &M, _: usize) -> i32 {
    PRESETS.iter().position(|p| *p == m.imu_preset).map_or(0, |i| i as i32 + 1)
}

fn set_preset(m: &mut M, _: usize, code: i32) {
    if let Some(p) = PRESETS.get((code - 1) as usize) {
        m.imu_preset = *p;
    }
}

macro_rules! slot_names {
    ($($k:literal)*) => {
        [$([concat!("event", $k, ".t_s"), concat!("event", $k, ".action"), concat!("event", $k, ".angle_deg")]),*]
    };
}

const SLOT_NAMES: [[&str; 3]; N_EVENTS] = slot_names!(1 2 3 4 5 6 7 8 9 10 11 12 13 14 15 16);

const N_FIXED: usize = 25;
const N: usize = OUTPUTS.len() + N_FIXED + 3 * N_EVENTS;

/// The rows that are not the schedule's.
const fn fixed() -> [Variable<M>; N_FIXED] {
    [
        real(
            "rig.dt_s",
            "s",
            "Rapier's step; every communication step is a whole number of them",
            |m, _| m.rig.dt_s,
            |m, _, v| m.rig.dt_s = v,
        ),
        real(
            "rig.gravity_m_per_s2",
            "m/s2",
            "Gravity",
            |m, _| m.rig.gravity_m_per_s2,
            |m, _, v| m.rig.gravity_m_per_s2 = v,
        ),
        real(
            "rig.link_length_m",
            "m",
            "Link length, pivot to tip",
            |m, _| m.rig.link_length_m,
            |m, _, v| m.rig.link_length_m = v,
        ),
        real("rig.link_width_m", "m", "Link width", |m, _| m.rig.link_width_m, |m, _, v| m.rig.link_width_m = v),
        real(
            "rig.link_thickness_m",
            "m",
            "Link thickness",
            |m, _| m.rig.link_thickness_m,
            |m, _, v| m.rig.link_thickness_m = v,
        ),
        real(
            "rig.density_kg_per_m3",
            "kg/m3",
            "Density of the link and shelf",
            |m, _| m.rig.density_kg_per_m3,
            |m, _, v| m.rig.density_kg_per_m3 = v,
        ),
        real(
            "rig.shelf_length_m",
            "m",
            "Shelf length",
            |m, _| m.rig.shelf_length_m,
            |m, _, v| m.rig.shelf_length_m = v,
        ),
        real("rig.shelf_depth_m", "m", "Shelf depth", |m, _| m.rig.shelf_depth_m, |m, _, v| m.rig.shelf_depth_m = v),
        real(
            "rig.imu_mass_kg",
            "kg",
            "The IMU's mass on the shelf",
            |m, _| m.rig.imu_mass_kg,
            |m, _, v| m.rig.imu_mass_kg = v,
        ),
        real_at(
            "rig.imu_size_m[1]",
            "m",
            "The IMU's size along x",
            0,
            |m, i| m.rig.imu_size_m[i],
            |m, i, v| m.rig.imu_size_m[i] = v,
        ),
        real_at(
            "rig.imu_size_m[2]",
            "m",
            "The IMU's size along y",
            1,
            |m, i| m.rig.imu_size_m[i],
            |m, i, v| m.rig.imu_size_m[i] = v,
        ),
        real_at(
            "rig.imu_size_m[3]",
            "m",
            "The IMU's size along z",
            2,
            |m, i| m.rig.imu_size_m[i],
            |m, i, v| m.rig.imu_size_m[i] = v,
        ),
        real(
            "rig.bearing_friction_n_m",
            "N.m",
            "Bearing friction torque",
            |m, _| m.rig.bearing_friction_n_m,
            |m, _, v| m.rig.bearing_friction_n_m = v,
        ),
        real(
            "rig.hold_move_rate_deg_per_s",
            "deg/s",
            "How fast a hold moves the link to its angle",
            |m, _| m.rig.hold_move_rate_deg_per_s,
            |m, _, v| m.rig.hold_move_rate_deg_per_s = v,
        ),
        real(
            "rig.hole_radius_m",
            "m",
            "Radius of the pin holes' circle",
            |m, _| m.rig.hole_radius_m,
            |m, _, v| m.rig.hole_radius_m = v,
        ),
        real("rig.pin_radius_m", "m", "Pin radius", |m, _| m.rig.pin_radius_m, |m, _, v| m.rig.pin_radius_m = v),
        real(
            "rig.restitution",
            "1",
            "Restitution of a strike on a pin",
            |m, _| m.rig.restitution,
            |m, _, v| m.rig.restitution = v,
        ),
        real("rig.friction", "1", "Friction of the link on a pin", |m, _| m.rig.friction, |m, _, v| m.rig.friction = v),
        parameter(
            "encoder.counts_per_rev",
            "Encoder counts per revolution; 0 reads a continuous angle",
            0,
            Kind::Integer {
                min: Some(0),
                max: Some(1 << 24),
                get: |m, _| m.encoder.counts_per_rev.map_or(0, |c| c as i32),
                set: Some(|m, _, v| m.encoder.counts_per_rev = (v > 0).then_some(v as u32)),
            },
        ),
        parameter(
            "encoder.systematic_error",
            "Whether the encoder carries the paper's systematic error (Eq. 24)",
            0,
            Kind::Boolean {
                get: |m, _| m.encoder.systematic.is_some(),
                set: Some(|m, _, v| m.encoder.systematic = v.then_some(SineError::PAPER)),
            },
        ),
        real(
            "encoder.sample_period_s",
            "s",
            "Encoder period (a whole number of rig.dt_s)",
            |m, _| m.encoder_sample_period_s,
            |m, _, v| m.encoder_sample_period_s = v,
        ),
        parameter(
            "imu.preset",
            "Error model of the IMU on the link's shelf",
            0,
            Kind::Enumeration { declared_type: &ENUM_TYPES[1], get: preset_code, set: Some(set_preset) },
        ),
        real(
            "imu.sample_period_s",
            "s",
            "IMU period (at least rig.dt_s)",
            |m, _| m.imu_sample_period_s,
            |m, _, v| m.imu_sample_period_s = v,
        ),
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
    ]
}

const fn build() -> [Variable<M>; N] {
    const PLACEHOLDER: Variable<M> = output(&OUTPUTS[0], 0);
    let mut t = [PLACEHOLDER; N];
    let mut k = 0;
    while k < OUTPUTS.len() {
        t[k] = output(&OUTPUTS[k], k);
        k += 1;
    }
    let fixed = fixed();
    let mut i = 0;
    while i < N_FIXED {
        t[OUTPUTS.len() + i] = fixed[i];
        i += 1;
    }
    let mut s = 0;
    let first = OUTPUTS.len() + N_FIXED;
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
    t
}

static TABLE: [Variable<M>; N] = build();

pub fn variables() -> &'static [Variable<M>] {
    &TABLE
}
