//! The `BearPlant` variable table. Value references are the row numbers;
//! `modelDescription.xml` and the get/set dispatch are generated from it.
//!
//! The parameters are named by their scenario keys (`plant.mass_kg` is
//! `[plant] mass_kg`) and read and write the testbed's own types in the
//! model, so a row holds no default: a start value is a fresh model's, the
//! testbed's. Ranges are the types' own `validate`, run at
//! `fmi2ExitInitializationMode`, whose error names the key.
//!
//! The measurement outputs are named as the controller's inputs
//! (`controllers::interface`), so a master connects the two FMUs by name.

use controllers::interface::{DIRECT_STATE_INPUTS, IMU_ODOMETRY_INPUTS, OUTPUTS as CONTROLLER_OUTPUTS, Signal};
use models::sensors::NoiseDistribution;
use models::sensors::imu::Preset;

use super::BearPlantModel as M;
use crate::fmi2::{Causality, EnumType, Kind, Variability, Variable};

const fn signal(name: &'static str, unit: &'static str, doc: &'static str) -> Signal {
    Signal { name, unit, doc }
}

/// The outputs, in the order `Running::outputs` writes them.
pub const OUTPUTS: [Signal; 20] = [
    signal("x_cm_true_m", "m", "True CM position"),
    signal("x_cm_dot_true_m_per_s", "m/s", "True CM velocity"),
    signal("x_zmp_true_m", "m", "True ZMP (base) position"),
    signal("x_zmp_dot_true_m_per_s", "m/s", "True ZMP (base) speed"),
    signal("theta_true_rad", "rad", "True link angle from the ground (pi/2 upright, the paper's theta)"),
    // The direct-state sensor's latest sample, held between samples.
    DIRECT_STATE_INPUTS[0],
    DIRECT_STATE_INPUTS[1],
    DIRECT_STATE_INPUTS[2],
    // The body IMU's pitch and the tread odometry, latest samples.
    IMU_ODOMETRY_INPUTS[0],
    IMU_ODOMETRY_INPUTS[1],
    IMU_ODOMETRY_INPUTS[2],
    IMU_ODOMETRY_INPUTS[3],
    signal("imu_gyro_x_rad_per_s", "rad/s", "Body IMU gyro x, sensor frame, latest sample"),
    signal("imu_gyro_y_rad_per_s", "rad/s", "Body IMU gyro y, sensor frame, latest sample"),
    signal("imu_gyro_z_rad_per_s", "rad/s", "Body IMU gyro z (about the hinge), sensor frame, latest sample"),
    signal("imu_accel_x_m_per_s2", "m/s2", "Body IMU accelerometer x (specific force), sensor frame, latest sample"),
    signal("imu_accel_y_m_per_s2", "m/s2", "Body IMU accelerometer y (specific force), sensor frame, latest sample"),
    signal("imu_accel_z_m_per_s2", "m/s2", "Body IMU accelerometer z (specific force), sensor frame, latest sample"),
    signal("imu_tilt_rad", "rad", "Body IMU attitude output: tilt about its z axis, latest sample"),
    signal("contact_force_n", "N", "Force of a striking object on the body during the last physics step"),
];

/// `[sensor] noise` and `[imu] preset`, items named as the scenario's values.
pub static ENUM_TYPES: [EnumType; 2] = [
    EnumType {
        name: "NoiseDistribution",
        description: "The direct-state sensor's noise shape ([sensor] noise)",
        items: &[
            ("gaussian", 1, "sigma * N(0, 1)"),
            ("paper_uniform", 2, "sigma * (U[0,1) - 0.5): the appendix's first measurement line"),
        ],
    },
    EnumType {
        name: "ImuPreset",
        description: "The body IMU's error model ([imu] preset)",
        items: &[
            ("xsens-mti", 1, "Xsens MT-i, Allan-variance figures of the redundant-IMU paper's Table 3"),
            ("3dm-gx1", 2, "MicroStrain 3DM-GX1, the robot-balance paper's sensor"),
            ("ideal", 3, "No errors"),
        ],
    },
];

/// The enumerations' items in the models' own order: `code - 1` indexes
/// these (checked against [`ENUM_TYPES`] by a test).
pub const NOISES: [NoiseDistribution; 2] = [NoiseDistribution::Gaussian, NoiseDistribution::PaperUniform];
pub const PRESETS: [Preset; 3] = Preset::ALL;

const fn input(s: &Signal, doc: &'static str, get: fn(&M, usize) -> f64, set: fn(&mut M, usize, f64)) -> Variable<M> {
    Variable::real_input(s.name, doc, s.unit, 0, true, get, set)
}

const fn output(s: &Signal, index: usize) -> Variable<M> {
    Variable::real_output(s.name, s.doc, s.unit, index, |m, i| m.outputs[i])
}

const fn parameter(name: &'static str, description: &'static str, kind: Kind<M>) -> Variable<M> {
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

const fn real(
    name: &'static str,
    unit: &'static str,
    description: &'static str,
    get: fn(&M, usize) -> f64,
    set: fn(&mut M, usize, f64),
) -> Variable<M> {
    parameter(
        name,
        description,
        Kind::Real { unit: Some(unit), min: None, max: None, finite_only: true, get, set: Some(set) },
    )
}

const fn integer(
    name: &'static str,
    description: &'static str,
    get: fn(&M, usize) -> i32,
    set: fn(&mut M, usize, i32),
) -> Variable<M> {
    parameter(name, description, Kind::Integer { min: Some(0), max: None, get, set: Some(set) })
}

fn noise_code(m: &M, _: usize) -> i32 {
    NOISES.iter().position(|n| *n == m.sensor.distribution).map_or(0, |i| i as i32 + 1)
}

fn preset_code(m: &M, _: usize) -> i32 {
    PRESETS.iter().position(|p| *p == m.imu_preset).map_or(0, |i| i as i32 + 1)
}

// The FMI layer has checked a code against the enumeration before a set.
fn set_noise(m: &mut M, _: usize, code: i32) {
    if let Some(n) = NOISES.get((code - 1) as usize) {
        m.sensor.distribution = *n;
    }
}

fn set_preset(m: &mut M, _: usize, code: i32) {
    if let Some(p) = PRESETS.get((code - 1) as usize) {
        m.imu_preset = *p;
    }
}

const N_PARAMETERS: usize = 28;
const N: usize = 2 + OUTPUTS.len() + N_PARAMETERS;

/// Inputs, outputs, parameters.
static TABLE: [Variable<M>; N] = [
    input(
        &CONTROLLER_OUTPUTS[0],
        "Tread speed command: the motor's target, clipped to the tread limits and ramped at their acceleration",
        |m, _| m.u_m_per_s,
        |m, _, v| m.u_m_per_s = v,
    ),
    Variable::real_input(
        "disturbance_force_n",
        "A force along x on the body's centre of mass, applied at every physics step while set, N",
        "N",
        0,
        true,
        |m, _| m.disturbance_force_n,
        |m, _, v| m.disturbance_force_n = v,
    ),
    output(&OUTPUTS[0], 0),
    output(&OUTPUTS[1], 1),
    output(&OUTPUTS[2], 2),
    output(&OUTPUTS[3], 3),
    output(&OUTPUTS[4], 4),
    output(&OUTPUTS[5], 5),
    output(&OUTPUTS[6], 6),
    output(&OUTPUTS[7], 7),
    output(&OUTPUTS[8], 8),
    output(&OUTPUTS[9], 9),
    output(&OUTPUTS[10], 10),
    output(&OUTPUTS[11], 11),
    output(&OUTPUTS[12], 12),
    output(&OUTPUTS[13], 13),
    output(&OUTPUTS[14], 14),
    output(&OUTPUTS[15], 15),
    output(&OUTPUTS[16], 16),
    output(&OUTPUTS[17], 17),
    output(&OUTPUTS[18], 18),
    output(&OUTPUTS[19], 19),
    real(
        "plant.mass_kg",
        "kg",
        "Point mass of the body",
        |m, _| m.bear.pendulum.mass_kg,
        |m, _, v| m.bear.pendulum.mass_kg = v,
    ),
    real(
        "plant.link_length_m",
        "m",
        "Massless link from the hinge (ZMP) to the body's CM",
        |m, _| m.bear.pendulum.link_length_m,
        |m, _, v| m.bear.pendulum.link_length_m = v,
    ),
    real(
        "plant.z_cm_m",
        "m",
        "CM height assumed by the linear model (checked against the link)",
        |m, _| m.bear.pendulum.z_cm_m,
        |m, _, v| m.bear.pendulum.z_cm_m = v,
    ),
    real(
        "plant.vertical_force_n",
        "N",
        "Vertical force assumed by the linear model",
        |m, _| m.bear.pendulum.vertical_force_n,
        |m, _, v| m.bear.pendulum.vertical_force_n = v,
    ),
    real(
        "plant.gravity_m_per_s2",
        "m/s2",
        "Gravity of the Rapier world",
        |m, _| m.bear.pendulum.gravity_m_per_s2,
        |m, _, v| m.bear.pendulum.gravity_m_per_s2 = v,
    ),
    real(
        "plant.dt_s",
        "s",
        "Rapier's step; every communication step is a whole number of them",
        |m, _| m.bear.pendulum.dt_s,
        |m, _, v| m.bear.pendulum.dt_s = v,
    ),
    real("plant.x_cm_0_m", "m", "Initial CM position", |m, _| m.initial.x_cm_m, |m, _, v| m.initial.x_cm_m = v),
    real(
        "plant.x_cm_dot_0_m_per_s",
        "m/s",
        "Initial CM velocity",
        |m, _| m.initial.x_cm_dot_m_per_s,
        |m, _, v| m.initial.x_cm_dot_m_per_s = v,
    ),
    real(
        "plant.x_zmp_0_m",
        "m",
        "Initial ZMP (base) position",
        |m, _| m.initial.x_zmp_m,
        |m, _, v| m.initial.x_zmp_m = v,
    ),
    real("plant.base_mass_kg", "kg", "The tracked base", |m, _| m.bear.base_mass_kg, |m, _, v| m.bear.base_mass_kg = v),
    real(
        "plant.tread_speed_limit_m_per_s",
        "m/s",
        "Tread speed limit: commands beyond it are clipped",
        |m, _| m.bear.tread_speed_limit_m_per_s,
        |m, _, v| m.bear.tread_speed_limit_m_per_s = v,
    ),
    real(
        "plant.tread_accel_limit_m_per_s2",
        "m/s2",
        "Tread acceleration limit: the motor's target ramps toward the command no faster",
        |m, _| m.bear.tread_accel_limit_m_per_s2,
        |m, _, v| m.bear.tread_accel_limit_m_per_s2 = v,
    ),
    real(
        "plant.motor_factor",
        "1",
        "Rapier velocity-motor gain (large for tight tread-speed tracking)",
        |m, _| m.bear.motor_factor,
        |m, _, v| m.bear.motor_factor = v,
    ),
    parameter(
        "sensor.noise",
        "Noise shape of the direct-state sensor",
        Kind::Enumeration { declared_type: &ENUM_TYPES[0], get: noise_code, set: Some(set_noise) },
    ),
    real(
        "sensor.sigma_x_cm_m",
        "m",
        "Direct-state sensor: noise sigma on x_cm",
        |m, _| m.sensor.sigma_x_cm_m,
        |m, _, v| m.sensor.sigma_x_cm_m = v,
    ),
    real(
        "sensor.sigma_x_cm_dot_m_per_s",
        "m/s",
        "Direct-state sensor: noise sigma on x_cm_dot",
        |m, _| m.sensor.sigma_x_cm_dot_m_per_s,
        |m, _, v| m.sensor.sigma_x_cm_dot_m_per_s = v,
    ),
    real(
        "sensor.sigma_x_zmp_m",
        "m",
        "Direct-state sensor: noise sigma on x_zmp",
        |m, _| m.sensor.sigma_x_zmp_m,
        |m, _, v| m.sensor.sigma_x_zmp_m = v,
    ),
    parameter(
        "sensor.measure_velocity",
        "Whether the sensor measures x_cm_dot (else x_cm_dot_meas_m_per_s reads 0)",
        Kind::Boolean { get: |m, _| m.sensor.measure_velocity, set: Some(|m, _, v| m.sensor.measure_velocity = v) },
    ),
    real(
        "sensor.sample_period_s",
        "s",
        "Direct-state sensor period: the testbed's [controller] sample_period_s (a whole number of plant.dt_s)",
        |m, _| m.sample_period_s,
        |m, _, v| m.sample_period_s = v,
    ),
    real(
        "odometry.sigma_position_m",
        "m",
        "Tread odometry: noise sigma on the position",
        |m, _| m.odometry.sigma_position_m,
        |m, _, v| m.odometry.sigma_position_m = v,
    ),
    real(
        "odometry.sigma_speed_m_per_s",
        "m/s",
        "Tread odometry: noise sigma on the speed",
        |m, _| m.odometry.sigma_speed_m_per_s,
        |m, _, v| m.odometry.sigma_speed_m_per_s = v,
    ),
    real(
        "odometry.position_lsb_m",
        "m",
        "Tread odometry: position resolution (0 for none)",
        |m, _| m.odometry.position_lsb_m,
        |m, _, v| m.odometry.position_lsb_m = v,
    ),
    real(
        "odometry.speed_lsb_m_per_s",
        "m/s",
        "Tread odometry: speed resolution (0 for none)",
        |m, _| m.odometry.speed_lsb_m_per_s,
        |m, _, v| m.odometry.speed_lsb_m_per_s = v,
    ),
    real(
        "odometry.sample_period_s",
        "s",
        "Tread odometry period (a whole number of plant.dt_s)",
        |m, _| m.odometry_sample_period_s,
        |m, _, v| m.odometry_sample_period_s = v,
    ),
    parameter(
        "imu.preset",
        "Error model of the body IMU (on the body at its CM, axes along the body's)",
        Kind::Enumeration { declared_type: &ENUM_TYPES[1], get: preset_code, set: Some(set_preset) },
    ),
    real(
        "imu.sample_period_s",
        "s",
        "Body IMU period (at least plant.dt_s)",
        |m, _| m.imu_sample_period_s,
        |m, _, v| m.imu_sample_period_s = v,
    ),
    integer(
        "seed",
        "The scenario's seed: every random stream is drawn from it as the testbed draws it",
        |m, _| m.seed,
        |m, _, v| m.seed = v,
    ),
    integer(
        "trial",
        "The trial's index (testbed run: 0; compare: 0 .. trials-1)",
        |m, _| m.trial,
        |m, _, v| m.trial = v,
    ),
];

pub fn variables() -> &'static [Variable<M>] {
    &TABLE
}
