//! The `BalanceController` FMU: the testbed's estimator and PD→ZMP→P law
//! behind FMI 2.0, and its variable table.

mod table;

pub use table::{ESTIMATOR_KIND, MEASUREMENT_MODE};

use controllers::estimators::KalmanNoise;
use controllers::{
    BalanceController, BalanceControllerConfig, ControllerOutputs, EstimatorConfig, EstimatorKind,
    ImuOdometryMeasurement, LipModel, MeasuredChannels, NisTrigger, PdZmpGains, RaisedR, StateMeasurement,
};
use nalgebra::Vector3;
use serde::{Deserialize, Serialize};

use crate::fmi2::{Causality, Fmi2Model, Kind, ModelInfo, Variable};

/// How the controller's measurement inputs are read.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum MeasurementMode {
    /// `x_cm_meas_m`, `x_cm_dot_meas_m_per_s`, `x_zmp_meas_m`: the seed's
    /// direct-state measurement.
    DirectStates,
    /// `imu_pitch_rad`, `imu_pitch_rate_rad_per_s`, `tread_position_m`,
    /// `tread_speed_m_per_s`, converted to the states through the link
    /// length ([`ImuOdometryMeasurement::to_states`]).
    ImuOdometry,
}

impl MeasurementMode {
    pub fn code(self) -> i32 {
        match self {
            MeasurementMode::DirectStates => 1,
            MeasurementMode::ImuOdometry => 2,
        }
    }

    pub fn from_code(code: i32) -> Option<Self> {
        match code {
            1 => Some(MeasurementMode::DirectStates),
            2 => Some(MeasurementMode::ImuOdometry),
            _ => None,
        }
    }
}

/// The FMU's `estimator` enumeration.
pub fn estimator_code(kind: EstimatorKind) -> i32 {
    match kind {
        EstimatorKind::Raw => 1,
        EstimatorKind::SteadyStateKf => 2,
        EstimatorKind::TimeVaryingKf => 3,
    }
}

pub fn estimator_from_code(code: i32) -> Option<EstimatorKind> {
    EstimatorKind::ALL.into_iter().find(|k| estimator_code(*k) == code)
}

/// Every parameter the FMU takes, as plain values.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Params {
    pub kp_per_s2: f64,
    pub kv_per_s: f64,
    pub k1_per_s: f64,
    pub x_cm_des_m: f64,
    pub mass_kg: f64,
    pub vertical_force_n: f64,
    pub z_cm_m: f64,
    pub link_length_m: f64,
    pub sample_period_s: f64,
    pub control_period_s: f64,
    pub q: f64,
    pub r: [f64; 3],
    /// `[from, until]` of the raised-R window, s; none while until <= from.
    pub raised_r_window_s: [f64; 2],
    pub raised_r: [f64; 3],
    pub raised_q: f64,
    /// NIS threshold (0: no trigger), delay and hold of a triggered window.
    pub raised_trigger: [f64; 3],
    pub p0: [f64; 3],
    pub x0_est: [f64; 3],
    pub estimator: i32,
    pub measurement_mode: i32,
    pub measure_velocity: bool,
}

impl Params {
    /// The parameters of an in-process controller configuration.
    pub fn from_config(cfg: &BalanceControllerConfig, link_length_m: f64, mode: MeasurementMode) -> Self {
        let n = &cfg.estimator.noise;
        Self {
            kp_per_s2: cfg.gains.kp_per_s2,
            kv_per_s: cfg.gains.kv_per_s,
            k1_per_s: cfg.gains.k1_per_s,
            x_cm_des_m: cfg.x_cm_des_m,
            mass_kg: cfg.model.mass_kg,
            vertical_force_n: cfg.model.vertical_force_n,
            z_cm_m: cfg.model.z_cm_m,
            link_length_m,
            sample_period_s: cfg.model.dt_s,
            control_period_s: cfg.control_period_s,
            q: n.q,
            r: n.r.into(),
            raised_r_window_s: cfg.estimator.raised_r.map_or([0.0, 0.0], |w| [w.from_s, w.until_s]),
            raised_r: cfg.estimator.raised_r.map_or(n.r, |w| w.r).into(),
            raised_q: cfg.estimator.raised_r.map_or(n.q, |w| w.q),
            raised_trigger: cfg
                .estimator
                .raised_r
                .and_then(|w| w.trigger)
                .map_or([0.0; 3], |t| [t.nis_threshold, t.delay_s, t.hold_s]),
            p0: cfg.estimator.p0_diag.into(),
            x0_est: cfg.x0_estimate.into(),
            estimator: estimator_code(cfg.estimator.kind),
            measurement_mode: mode.code(),
            measure_velocity: n.channels.x_cm_dot,
        }
    }

    /// The controller configuration these parameters describe.
    pub fn to_config(&self) -> Result<BalanceControllerConfig, String> {
        let kind = estimator_from_code(self.estimator)
            .ok_or_else(|| format!("estimator = {} is not an EstimatorKind", self.estimator))?;
        Ok(BalanceControllerConfig {
            model: LipModel {
                mass_kg: self.mass_kg,
                vertical_force_n: self.vertical_force_n,
                z_cm_m: self.z_cm_m,
                dt_s: self.sample_period_s,
            },
            gains: PdZmpGains { kp_per_s2: self.kp_per_s2, kv_per_s: self.kv_per_s, k1_per_s: self.k1_per_s },
            x_cm_des_m: self.x_cm_des_m,
            estimator: EstimatorConfig {
                kind,
                noise: KalmanNoise {
                    q: self.q,
                    r: Vector3::from(self.r),
                    channels: MeasuredChannels { x_cm_dot: self.measure_velocity },
                },
                p0_diag: Vector3::from(self.p0),
                raised_r: (self.raised_r_window_s[1] > self.raised_r_window_s[0]).then(|| RaisedR {
                    from_s: self.raised_r_window_s[0],
                    until_s: self.raised_r_window_s[1],
                    r: Vector3::from(self.raised_r),
                    q: self.raised_q,
                    trigger: (self.raised_trigger[0] > 0.0).then(|| NisTrigger {
                        nis_threshold: self.raised_trigger[0],
                        delay_s: self.raised_trigger[1],
                        hold_s: self.raised_trigger[2],
                    }),
                }),
            },
            control_period_s: self.control_period_s,
            x0_estimate: Vector3::from(self.x0_est),
        })
    }

    fn mode(&self) -> Result<MeasurementMode, String> {
        MeasurementMode::from_code(self.measurement_mode)
            .ok_or_else(|| format!("measurement_mode = {} is not a MeasurementMode", self.measurement_mode))
    }
}

/// The measurement inputs, in both forms.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct Inputs {
    pub direct: StateMeasurement,
    pub imu: ImuOdometryMeasurement,
}

/// One FMU instance's model: its parameters, inputs, and once initialized the
/// controller itself.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct BalanceControllerModel {
    pub params: Params,
    pub inputs: Inputs,
    controller: Option<BalanceController>,
    pub outputs: ControllerOutputs,
    /// The experiment's start time, the controller's t = 0.
    start_time_s: f64,
}

impl BalanceControllerModel {
    /// A model holding the parameters of `cfg`, as a master would set them.
    pub fn from_config(cfg: &BalanceControllerConfig, link_length_m: f64, mode: MeasurementMode) -> Self {
        let x0 = cfg.x0_estimate;
        Self {
            params: Params::from_config(cfg, link_length_m, mode),
            inputs: Inputs {
                direct: StateMeasurement::new(x0[0], x0[1], x0[2]),
                imu: ImuOdometryMeasurement::default(),
            },
            controller: None,
            outputs: ControllerOutputs::default(),
            start_time_s: 0.0,
        }
    }

    fn build(&self) -> Result<BalanceController, String> {
        self.params.mode()?;
        let cfg = self.params.to_config()?;
        BalanceController::new(cfg).map_err(|e| e.to_string())
    }
}

fn names_of(causality: Causality) -> Vec<(&'static str, &'static str)> {
    BalanceControllerModel::variables()
        .iter()
        .filter(|v| v.causality == causality)
        .map(|v| match &v.kind {
            Kind::Real { unit, .. } => (v.name, unit.unwrap_or("1")),
            _ => (v.name, "1"),
        })
        .collect()
}

/// `(name, unit)` of every input, in value-reference order.
pub fn input_names() -> Vec<(&'static str, &'static str)> {
    names_of(Causality::Input)
}

/// `(name, unit)` of every output, in value-reference order.
pub fn output_names() -> Vec<(&'static str, &'static str)> {
    names_of(Causality::Output)
}

/// A parameter value as a master sets it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum ParamValue {
    Real(f64),
    Integer(i32),
    Boolean(bool),
}

/// Every parameter of the table with its value for `cfg`: what a master
/// sets so that the FMU runs the same controller as the in-process one.
/// Read through the table's own getters, so names cannot drift.
pub fn parameter_values(
    cfg: &BalanceControllerConfig,
    link_length_m: f64,
    mode: MeasurementMode,
) -> Vec<(&'static str, ParamValue)> {
    let model = BalanceControllerModel::from_config(cfg, link_length_m, mode);
    BalanceControllerModel::variables()
        .iter()
        .filter(|v| v.causality == Causality::Parameter)
        .map(|v| {
            let value = match &v.kind {
                Kind::Real { get, .. } => ParamValue::Real(get(&model)),
                Kind::Integer { get, .. } | Kind::Enumeration { get, .. } => ParamValue::Integer(get(&model)),
                Kind::Boolean { get, .. } => ParamValue::Boolean(get(&model)),
            };
            (v.name, value)
        })
        .collect()
}

static INFO: ModelInfo = ModelInfo {
    model_name: "BalanceController",
    model_identifier: "BalanceController",
    description: "State estimator (raw, steady-state KF, time-varying KF) and PD→ZMP→P balance law of the robot-balance seed (§3.3, Eq. 12–15), sampled at sample_period_s, commanding every control_period_s.",
    version: env!("CARGO_PKG_VERSION"),
    author: "imu-balance-testbed",
    default_experiment: (0.0, 100.0, 0.01),
    enum_types: &[&ESTIMATOR_KIND, &MEASUREMENT_MODE],
};

impl Fmi2Model for BalanceControllerModel {
    fn info() -> &'static ModelInfo {
        &INFO
    }

    fn variables() -> &'static [Variable<Self>] {
        table::variables()
    }

    fn new() -> Self {
        Self::from_config(&BalanceControllerConfig::default(), 1.0, MeasurementMode::DirectStates)
    }

    fn exit_initialization(&mut self, start_time_s: f64) -> Result<(), String> {
        let controller = self.build()?;
        self.start_time_s = start_time_s;
        self.outputs = controller.outputs();
        self.controller = Some(controller);
        Ok(())
    }

    fn update_calculated(&mut self) -> Result<(), String> {
        self.outputs = self.build()?.outputs();
        Ok(())
    }

    fn do_step(&mut self, t_s: f64, h_s: f64) -> Result<(), String> {
        let mode = self.params.mode()?;
        let (imu, direct, link) = (self.inputs.imu, self.inputs.direct, self.params.link_length_m);
        let c = self.controller.as_mut().ok_or("the controller is not initialized")?;
        // Through the controller's own entry for each mode, so that a bad
        // input is named as the master set it (imu_pitch_rad, not x_cm_m).
        match mode {
            MeasurementMode::DirectStates => c.set_measurement(direct),
            MeasurementMode::ImuOdometry => c.set_imu_odometry(imu, link),
        }
        .map_err(|e| e.to_string())?;
        // The controller's clock starts at 0; the master's at its start time.
        c.do_step(t_s - self.start_time_s, h_s).map_err(|e| e.to_string())?;
        self.outputs = c.outputs();
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::fmi2::variables::check_table;

    #[test]
    fn the_table_is_consistent() {
        check_table(BalanceControllerModel::variables(), &BalanceControllerModel::new()).unwrap();
    }

    #[test]
    fn parameters_round_trip_through_the_table() {
        let mut cfg = BalanceControllerConfig::default();
        cfg.gains.kp_per_s2 = 12.5;
        cfg.estimator.kind = EstimatorKind::TimeVaryingKf;
        cfg.estimator.noise.r[0] = 0.03;
        cfg.estimator.noise.channels.x_cm_dot = false;
        let values = parameter_values(&cfg, 1.0, MeasurementMode::DirectStates);
        let mut model = BalanceControllerModel::new();
        for (name, value) in values {
            let v = BalanceControllerModel::variables().iter().find(|v| v.name == name).unwrap();
            match (&v.kind, value) {
                (Kind::Real { set: Some(set), .. }, ParamValue::Real(x)) => set(&mut model, x),
                (
                    Kind::Integer { set: Some(set), .. } | Kind::Enumeration { set: Some(set), .. },
                    ParamValue::Integer(x),
                ) => set(&mut model, x),
                (Kind::Boolean { set: Some(set), .. }, ParamValue::Boolean(x)) => set(&mut model, x),
                _ => panic!("{name}: no setter"),
            }
        }
        assert_eq!(model.params.to_config().unwrap(), cfg);
    }

    #[test]
    fn imu_mode_feeds_converted_states_and_names_a_bad_input() {
        let imu = ImuOdometryMeasurement {
            pitch_rad: 0.1,
            pitch_rate_rad_per_s: -0.05,
            tread_position_m: 0.2,
            tread_speed_m_per_s: 0.1,
        };
        let mut via_imu = BalanceControllerModel::new();
        via_imu.params.measurement_mode = MeasurementMode::ImuOdometry.code();
        via_imu.inputs.imu = imu;
        let mut direct = BalanceControllerModel::new();
        direct.inputs.direct = imu.to_states(direct.params.link_length_m);
        for m in [&mut via_imu, &mut direct] {
            m.exit_initialization(0.0).unwrap();
            m.do_step(0.0, 0.01).unwrap();
        }
        assert_eq!(via_imu.outputs, direct.outputs);
        via_imu.inputs.imu.pitch_rate_rad_per_s = f64::NAN;
        let e = via_imu.do_step(0.01, 0.01).unwrap_err();
        assert!(e.contains("imu_pitch_rate_rad_per_s"), "{e}");
    }
}
