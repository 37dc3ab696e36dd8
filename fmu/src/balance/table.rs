//! The `BalanceController` variable table: the one place that says which
//! variables the FMU has. Value references are the row numbers;
//! `modelDescription.xml`, its ModelStructure, the GUID and the get/set
//! dispatch are all generated from these rows. Parameter and input start
//! values are a fresh [`BalanceControllerModel`]'s, the seed's defaults, so
//! they cannot drift from the in-process controller.
//!
//! The table is a plain static: it allocates nothing, so a master that
//! loads and unloads the library again and again (fmpy's dask workers) leaks
//! nothing.

use super::BalanceControllerModel as M;
use crate::fmi2::{Causality, EnumType, Kind, Variability, Variable};

pub static ESTIMATOR_KIND: EnumType = EnumType {
    name: "EstimatorKind",
    description: "Which estimator feeds the balance law",
    items: &[
        ("raw", 1, "Measurements straight through; the CM velocity differenced when it is not measured"),
        ("steady_state_kf", 2, "Steady-state Kalman filter, the gain of MATLAB's kalman (DARE)"),
        ("time_varying_kf", 3, "Kalman filter propagating its covariance from p0"),
    ],
};

pub static MEASUREMENT_MODE: EnumType = EnumType {
    name: "MeasurementMode",
    description: "Which inputs carry the measurement",
    items: &[
        ("direct_states", 1, "x_cm_meas_m, x_cm_dot_meas_m_per_s, x_zmp_meas_m"),
        ("imu_odometry", 2, "imu_pitch_rad, imu_pitch_rate_rad_per_s, tread_position_m, tread_speed_m_per_s"),
    ],
};

type Get = fn(&M) -> f64;
type Set = fn(&mut M, f64);

const fn input(name: &'static str, unit: &'static str, description: &'static str, get: Get, set: Set) -> Variable<M> {
    Variable {
        name,
        description,
        causality: Causality::Input,
        variability: Variability::Continuous,
        initial: None,
        kind: Kind::Real { unit: Some(unit), min: None, max: None, get, set: Some(set) },
    }
}

const fn output(name: &'static str, unit: &'static str, description: &'static str, get: Get) -> Variable<M> {
    Variable {
        name,
        description,
        causality: Causality::Output,
        variability: Variability::Discrete,
        initial: None,
        kind: Kind::Real { unit: Some(unit), min: None, max: None, get, set: None },
    }
}

const fn param(
    name: &'static str,
    unit: &'static str,
    min: Option<f64>,
    description: &'static str,
    get: Get,
    set: Set,
) -> Variable<M> {
    Variable {
        name,
        description,
        causality: Causality::Parameter,
        variability: Variability::Fixed,
        initial: None,
        kind: Kind::Real { unit: Some(unit), min, max: None, get, set: Some(set) },
    }
}

const POSITIVE: Option<f64> = Some(f64::MIN_POSITIVE);
const NON_NEGATIVE: Option<f64> = Some(0.0);

static TABLE: [Variable<M>; 49] = [
    // Inputs: the seed's direct-state measurement.
    input("x_cm_meas_m", "m", "Measured CM position", |m| m.inputs.direct.x_cm_m, |m, v| m.inputs.direct.x_cm_m = v),
    input(
        "x_cm_dot_meas_m_per_s",
        "m/s",
        "Measured CM velocity (ignored unless measure_velocity)",
        |m| m.inputs.direct.x_cm_dot_m_per_s,
        |m, v| m.inputs.direct.x_cm_dot_m_per_s = v,
    ),
    input(
        "x_zmp_meas_m",
        "m",
        "Measured ZMP (base) position",
        |m| m.inputs.direct.x_zmp_m,
        |m, v| m.inputs.direct.x_zmp_m = v,
    ),
    // Inputs: a pitch IMU and tread odometry.
    input(
        "imu_pitch_rad",
        "rad",
        "Body pitch from vertical, positive with the CM ahead (measurement_mode = imu_odometry)",
        |m| m.inputs.imu.pitch_rad,
        |m, v| m.inputs.imu.pitch_rad = v,
    ),
    input(
        "imu_pitch_rate_rad_per_s",
        "rad/s",
        "Body pitch rate (measurement_mode = imu_odometry)",
        |m| m.inputs.imu.pitch_rate_rad_per_s,
        |m, v| m.inputs.imu.pitch_rate_rad_per_s = v,
    ),
    input(
        "tread_position_m",
        "m",
        "Base position from tread odometry (measurement_mode = imu_odometry)",
        |m| m.inputs.imu.tread_position_m,
        |m, v| m.inputs.imu.tread_position_m = v,
    ),
    input(
        "tread_speed_m_per_s",
        "m/s",
        "Base speed from tread odometry (measurement_mode = imu_odometry)",
        |m| m.inputs.imu.tread_speed_m_per_s,
        |m, v| m.inputs.imu.tread_speed_m_per_s = v,
    ),
    // Outputs.
    output("u_m_per_s", "m/s", "Tread speed command u = dx_zmp/dt, held until the next control tick (Eq. 15)", |m| {
        m.outputs.u_m_per_s
    }),
    output("x_cm_est_m", "m", "Estimated CM position x_hat[k|k-1]", |m| m.outputs.x_hat[0]),
    output("x_cm_dot_est_m_per_s", "m/s", "Estimated CM velocity x_hat[k|k-1]", |m| m.outputs.x_hat[1]),
    output("x_zmp_est_m", "m", "Estimated ZMP position x_hat[k|k-1]", |m| m.outputs.x_hat[2]),
    output("x_zmp_des_m", "m", "Desired ZMP of the last control tick (Eq. 14)", |m| m.outputs.x_zmp_des_m),
    output("x_cm_dd_des_m_per_s2", "m/s2", "Desired CM acceleration of the last control tick (Eq. 13)", |m| {
        m.outputs.x_cm_dd_des_m_per_s2
    }),
    output("innovation_x_cm_m", "m", "Innovation of the last sample, CM position", |m| m.outputs.innovation[0]),
    output("innovation_x_cm_dot_m_per_s", "m/s", "Innovation of the last sample, CM velocity", |m| {
        m.outputs.innovation[1]
    }),
    output("innovation_x_zmp_m", "m", "Innovation of the last sample, ZMP position", |m| m.outputs.innovation[2]),
    output("nis", "1", "Normalised innovation squared of the last sample (0 for raw)", |m| m.outputs.nis),
    // Parameters: the balance law (Eq. 13-15).
    param(
        "kp_per_s2",
        "1/s2",
        None,
        "PD proportional gain on the CM position",
        |m| m.params.kp_per_s2,
        |m, v| m.params.kp_per_s2 = v,
    ),
    param(
        "kv_per_s",
        "1/s",
        None,
        "PD derivative gain on the CM velocity",
        |m| m.params.kv_per_s,
        |m, v| m.params.kv_per_s = v,
    ),
    param(
        "k1_per_s",
        "1/s",
        None,
        "Gain from ZMP error to tread speed",
        |m| m.params.k1_per_s,
        |m, v| m.params.k1_per_s = v,
    ),
    param("x_cm_des_m", "m", None, "Desired CM position", |m| m.params.x_cm_des_m, |m, v| m.params.x_cm_des_m = v),
    // Parameters: the plant the controller assumes (Eq. 8, 12).
    param("mass_kg", "kg", POSITIVE, "Robot mass", |m| m.params.mass_kg, |m, v| m.params.mass_kg = v),
    param(
        "vertical_force_n",
        "N",
        POSITIVE,
        "Vertical force on the CM",
        |m| m.params.vertical_force_n,
        |m, v| m.params.vertical_force_n = v,
    ),
    param("z_cm_m", "m", POSITIVE, "CM height", |m| m.params.z_cm_m, |m, v| m.params.z_cm_m = v),
    param(
        "link_length_m",
        "m",
        POSITIVE,
        "Base-to-CM link length, for the IMU measurement mode",
        |m| m.params.link_length_m,
        |m, v| m.params.link_length_m = v,
    ),
    // Parameters: timing.
    param(
        "sample_period_s",
        "s",
        Some(1e-6),
        "Measurement sample period (the seed's dt)",
        |m| m.params.sample_period_s,
        |m, v| m.params.sample_period_s = v,
    ),
    param(
        "control_period_s",
        "s",
        Some(1e-6),
        "Command hold, a whole multiple of sample_period_s (the seed's control dt)",
        |m| m.params.control_period_s,
        |m, v| m.params.control_period_s = v,
    ),
    // Parameters: the noise the filter assumes.
    param("q", "m2/s2", NON_NEGATIVE, "Process-noise variance, entering like u", |m| m.params.q, |m, v| m.params.q = v),
    param(
        "r_x_cm_m2",
        "m2",
        POSITIVE,
        "Measurement variance of the CM position",
        |m| m.params.r[0],
        |m, v| m.params.r[0] = v,
    ),
    param(
        "r_x_cm_dot_m2_per_s2",
        "m2/s2",
        POSITIVE,
        "Measurement variance of the CM velocity",
        |m| m.params.r[1],
        |m, v| m.params.r[1] = v,
    ),
    param(
        "r_x_zmp_m2",
        "m2",
        POSITIVE,
        "Measurement variance of the ZMP position",
        |m| m.params.r[2],
        |m, v| m.params.r[2] = v,
    ),
    param(
        "p0_x_cm_m2",
        "m2",
        NON_NEGATIVE,
        "Initial covariance of the CM position (time-varying KF)",
        |m| m.params.p0[0],
        |m, v| m.params.p0[0] = v,
    ),
    param(
        "p0_x_cm_dot_m2_per_s2",
        "m2/s2",
        NON_NEGATIVE,
        "Initial covariance of the CM velocity (time-varying KF)",
        |m| m.params.p0[1],
        |m, v| m.params.p0[1] = v,
    ),
    param(
        "p0_x_zmp_m2",
        "m2",
        NON_NEGATIVE,
        "Initial covariance of the ZMP position (time-varying KF)",
        |m| m.params.p0[2],
        |m, v| m.params.p0[2] = v,
    ),
    // Parameters: a window of raised measurement variance (seed §4.2's
    // remedy after an impact); none while until <= from.
    param(
        "raised_r_from_s",
        "s",
        NON_NEGATIVE,
        "Start of the raised-R window, s (no window while raised_r_until_s <= raised_r_from_s)",
        |m| m.params.raised_r_window_s[0],
        |m, v| m.params.raised_r_window_s[0] = v,
    ),
    param(
        "raised_r_until_s",
        "s",
        NON_NEGATIVE,
        "End of the raised-R window, s",
        |m| m.params.raised_r_window_s[1],
        |m, v| m.params.raised_r_window_s[1] = v,
    ),
    param(
        "raised_r_x_cm_m2",
        "m2",
        POSITIVE,
        "Measurement variance of the CM position inside the window",
        |m| m.params.raised_r[0],
        |m, v| m.params.raised_r[0] = v,
    ),
    param(
        "raised_r_x_cm_dot_m2_per_s2",
        "m2/s2",
        POSITIVE,
        "Measurement variance of the CM velocity inside the window",
        |m| m.params.raised_r[1],
        |m, v| m.params.raised_r[1] = v,
    ),
    param(
        "raised_r_x_zmp_m2",
        "m2",
        POSITIVE,
        "Measurement variance of the ZMP position inside the window",
        |m| m.params.raised_r[2],
        |m, v| m.params.raised_r[2] = v,
    ),
    param(
        "raised_q",
        "m2/s2",
        NON_NEGATIVE,
        "Process-noise variance inside the window",
        |m| m.params.raised_q,
        |m, v| m.params.raised_q = v,
    ),
    param(
        "raised_r_nis_threshold",
        "1",
        NON_NEGATIVE,
        "Open the raised window when the NIS exceeds this, within [raised_r_from_s, raised_r_until_s); 0: on the schedule",
        |m| m.params.raised_trigger[0],
        |m, v| m.params.raised_trigger[0] = v,
    ),
    param(
        "raised_r_delay_s",
        "s",
        NON_NEGATIVE,
        "Triggered window: from this long after the triggering sample",
        |m| m.params.raised_trigger[1],
        |m, v| m.params.raised_trigger[1] = v,
    ),
    param(
        "raised_r_hold_s",
        "s",
        NON_NEGATIVE,
        "Triggered window: for this long",
        |m| m.params.raised_trigger[2],
        |m, v| m.params.raised_trigger[2] = v,
    ),
    // Parameters: the initial estimate.
    param(
        "x_cm_0_est_m",
        "m",
        None,
        "Initial estimate of the CM position",
        |m| m.params.x0_est[0],
        |m, v| m.params.x0_est[0] = v,
    ),
    param(
        "x_cm_dot_0_est_m_per_s",
        "m/s",
        None,
        "Initial estimate of the CM velocity",
        |m| m.params.x0_est[1],
        |m, v| m.params.x0_est[1] = v,
    ),
    param(
        "x_zmp_0_est_m",
        "m",
        None,
        "Initial estimate of the ZMP position",
        |m| m.params.x0_est[2],
        |m, v| m.params.x0_est[2] = v,
    ),
    // Parameters: modes.
    Variable {
        name: "estimator",
        description: "Estimator feeding the law",
        causality: Causality::Parameter,
        variability: Variability::Fixed,
        initial: None,
        kind: Kind::Enumeration {
            declared_type: &ESTIMATOR_KIND,
            get: |m| m.params.estimator,
            set: Some(|m, v| m.params.estimator = v),
        },
    },
    Variable {
        name: "measurement_mode",
        description: "Which inputs carry the measurement",
        causality: Causality::Parameter,
        variability: Variability::Fixed,
        initial: None,
        kind: Kind::Enumeration {
            declared_type: &MEASUREMENT_MODE,
            get: |m| m.params.measurement_mode,
            set: Some(|m, v| m.params.measurement_mode = v),
        },
    },
    Variable {
        name: "measure_velocity",
        description: "Whether the CM velocity is measured (the seed's no-velocity case when false)",
        causality: Causality::Parameter,
        variability: Variability::Fixed,
        initial: None,
        kind: Kind::Boolean { get: |m| m.params.measure_velocity, set: Some(|m, v| m.params.measure_velocity = v) },
    },
];

pub fn variables() -> &'static [Variable<M>] {
    &TABLE
}
