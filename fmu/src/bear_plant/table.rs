//! The `BearPlant` variable table, generated: the command and push inputs,
//! the outputs, and a parameter for every row of the plant and sensor
//! table (`models::table`) it holds, named by its scenario key
//! (`plant.mass_kg` is `[plant] mass_kg`), then the FMU's own (the
//! direct-state sensor's period, the seed and the trial). Value references
//! are positions in this generated list; masters and tests find them by
//! name. Start values are a fresh model's, the testbed's defaults; ranges
//! are the rows'.
//!
//! The measurement outputs are named as the controller's inputs
//! (`controllers::interface`), so a master connects the two FMUs by name.

use controllers::interface::{DIRECT_STATE_INPUTS, IMU_ODOMETRY_INPUTS, OUTPUTS as CONTROLLER_OUTPUTS, Signal};
use models::sensors::NoiseDistribution;
use models::sensors::imu::{ImuChoice, Preset};
use models::sensors::{DirectStateSensor, TreadOdometry};
use models::table;
use models::{BalanceState, BearParams, PendulumParams};
use paramtable::ParamEnum;

use super::BearPlantModel as M;
use crate::fmi2::{Causality, EnumType, Kind, Variability, Variable};
use crate::plant::{count, enum_type, put, section};

const fn signal(name: &'static str, unit: &'static str, doc: &'static str) -> Signal {
    Signal { name, unit, doc }
}

/// The truth, before the measurements.
const TRUTH: [Signal; 5] = [
    signal("x_cm_true_m", "m", "True CM position"),
    signal("x_cm_dot_true_m_per_s", "m/s", "True CM velocity"),
    signal("x_zmp_true_m", "m", "True ZMP (base) position"),
    signal("x_zmp_dot_true_m_per_s", "m/s", "True ZMP (base) speed"),
    signal("theta_true_rad", "rad", "True link angle from the ground (pi/2 upright, the paper's theta)"),
];

/// The body IMU's raw readings and the contact, after the measurements.
const RAW: [Signal; 8] = [
    signal("imu_gyro_x_rad_per_s", "rad/s", "Body IMU gyro x, sensor frame, latest sample"),
    signal("imu_gyro_y_rad_per_s", "rad/s", "Body IMU gyro y, sensor frame, latest sample"),
    signal("imu_gyro_z_rad_per_s", "rad/s", "Body IMU gyro z (about the hinge), sensor frame, latest sample"),
    signal("imu_accel_x_m_per_s2", "m/s2", "Body IMU accelerometer x (specific force), sensor frame, latest sample"),
    signal("imu_accel_y_m_per_s2", "m/s2", "Body IMU accelerometer y (specific force), sensor frame, latest sample"),
    signal("imu_accel_z_m_per_s2", "m/s2", "Body IMU accelerometer z (specific force), sensor frame, latest sample"),
    signal("imu_tilt_rad", "rad", "Body IMU attitude output: tilt about its z axis, latest sample"),
    signal("contact_force_n", "N", "Force of a striking object on the body during the last physics step"),
];

/// Where the measurements start among the outputs: the direct-state
/// sensor's, then the body IMU's and the odometry's, each the controller's
/// inputs of its measurement mode, named as those (so a master connects the
/// two FMUs by name), in the order of `Measurement::values`.
pub const DIRECT_AT: usize = TRUTH.len();
pub const IMU_AT: usize = DIRECT_AT + DIRECT_STATE_INPUTS.len();
const RAW_AT: usize = IMU_AT + IMU_ODOMETRY_INPUTS.len();

const fn outputs() -> [Signal; RAW_AT + RAW.len()] {
    let mut out = [TRUTH[0]; RAW_AT + RAW.len()];
    let mut i = 0;
    while i < out.len() {
        out[i] = if i < DIRECT_AT {
            TRUTH[i]
        } else if i < IMU_AT {
            DIRECT_STATE_INPUTS[i - DIRECT_AT]
        } else if i < RAW_AT {
            IMU_ODOMETRY_INPUTS[i - IMU_AT]
        } else {
            RAW[i - RAW_AT]
        };
        i += 1;
    }
    out
}

/// The outputs, in the order `BearPlantModel::write_outputs` writes them:
/// the truth, the measurements the controller takes, the raw IMU.
pub const OUTPUTS: [Signal; RAW_AT + RAW.len()] = outputs();

/// `[sensor] noise` and `[imu] preset`, from the table's enumerations.
pub static ENUM_TYPES: [EnumType; 2] = [enum_type(NoiseDistribution::DEF), enum_type(Preset::DEF)];

section!(pendulum: M, PendulumParams, table::PENDULUM, |m| &m.bear.pendulum, |m| &mut m.bear.pendulum);
section!(initial: M, BalanceState, table::INITIAL, |m| &m.initial, |m| &mut m.initial);
section!(bear: M, BearParams, table::BEAR, |m| &m.bear, |m| &mut m.bear);
section!(sensor: M, DirectStateSensor, table::DIRECT_STATE, |m| &m.sensor, |m| &mut m.sensor);
section!(odometry: M, TreadOdometry, table::ODOMETRY, |m| &m.odometry, |m| &mut m.odometry);
section!(imu: M, ImuChoice, table::IMU, |m| &m.imu, |m| &mut m.imu);

const fn input(
    name: &'static str,
    doc: &'static str,
    unit: &'static str,
    get: fn(&M, usize) -> f64,
    set: fn(&mut M, usize, f64),
) -> Variable<M> {
    Variable::real_input(name, doc, unit, 0, true, get, set)
}

const fn output(s: &Signal, index: usize) -> Variable<M> {
    Variable::real_output(s.name, s.doc, s.unit, index, |m, i| m.outputs[i])
}

const fn own(name: &'static str, description: &'static str, kind: Kind<M>) -> Variable<M> {
    Variable {
        name,
        description,
        causality: Causality::Parameter,
        variability: Variability::Fixed,
        initial: None,
        index: 0,
        kind,
    }
}

/// The FMU's own parameters, after the table's.
const OWN: [Variable<M>; 3] = [
    own(
        "sensor.sample_period_s",
        "Direct-state sensor period: the testbed's [controller] sample_period_s (a whole number of plant.dt_s)",
        Kind::Real {
            unit: Some("s"),
            min: Some(f64::MIN_POSITIVE),
            max: None,
            finite_only: true,
            get: |m, _| m.sample_period_s,
            set: Some(|m, _, v| m.sample_period_s = v),
        },
    ),
    own(
        "seed",
        "The scenario's seed: every random stream is drawn from it as the testbed draws it",
        Kind::Integer { min: Some(0), max: None, get: |m, _| m.seed, set: Some(|m, _, v| m.seed = v) },
    ),
    own(
        "trial",
        "The trial's index (testbed run: 0; compare: 0 .. trials-1)",
        Kind::Integer { min: Some(0), max: None, get: |m, _| m.trial, set: Some(|m, _, v| m.trial = v) },
    ),
];

const N_INPUTS: usize = 2;
const N: usize = N_INPUTS
    + OUTPUTS.len()
    + count(table::PENDULUM)
    + count(table::INITIAL)
    + count(table::BEAR)
    + count(table::DIRECT_STATE)
    + count(table::ODOMETRY)
    + count(table::IMU)
    + OWN.len();

const fn build() -> [Variable<M>; N] {
    const PLACEHOLDER: Variable<M> = output(&OUTPUTS[0], 0);
    let mut t = [PLACEHOLDER; N];
    t[0] = input(
        CONTROLLER_OUTPUTS[0].name,
        "Tread speed command: the motor's target, clipped to the tread limits and ramped at their acceleration",
        CONTROLLER_OUTPUTS[0].unit,
        |m, _| m.u_m_per_s,
        |m, _, v| m.u_m_per_s = v,
    );
    t[1] = input(
        "disturbance_force_n",
        "A force along x on the body's centre of mass, applied at every physics step while set, N",
        "N",
        |m, _| m.disturbance_force_n,
        |m, _, v| m.disturbance_force_n = v,
    );
    let mut at = N_INPUTS;
    let mut k = 0;
    while k < OUTPUTS.len() {
        t[at] = output(&OUTPUTS[k], k);
        at += 1;
        k += 1;
    }
    // The order of the scenario's sections: [plant] (pendulum, start,
    // BEAR), [sensor], [odometry], [imu].
    at = put(&mut t, at, pendulum::ROWS, &pendulum::ACCESS, &ENUM_TYPES);
    at = put(&mut t, at, initial::ROWS, &initial::ACCESS, &ENUM_TYPES);
    at = put(&mut t, at, bear::ROWS, &bear::ACCESS, &ENUM_TYPES);
    at = put(&mut t, at, sensor::ROWS, &sensor::ACCESS, &ENUM_TYPES);
    // The sensor's period sits with the sensor.
    t[at] = OWN[0];
    at += 1;
    at = put(&mut t, at, odometry::ROWS, &odometry::ACCESS, &ENUM_TYPES);
    at = put(&mut t, at, imu::ROWS, &imu::ACCESS, &ENUM_TYPES);
    t[at] = OWN[1];
    t[at + 1] = OWN[2];
    assert!(at + 2 == N, "every variable has its place");
    t
}

static TABLE: [Variable<M>; N] = build();

pub fn variables() -> &'static [Variable<M>] {
    &TABLE
}
