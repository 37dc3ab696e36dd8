//! The `BalanceController` FMU: the testbed's estimator and balance law
//! behind FMI 2.0, and its variable table.

mod table;

pub use table::ENUM_TYPES;

use controllers::interface::{IMU_ARRAY_INPUTS, IMU_ODOMETRY_INPUTS, N_TRIAD_INPUTS};
use controllers::{BalanceController, ConfigError, ControllerParams, Measurement, MeasurementMode, StepError};
use serde::{Deserialize, Serialize};

use crate::fmi2::{Fmi2Model, ModelInfo, Variable};

/// One FMU instance's model: its parameters, inputs, and once initialized the
/// controller itself.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct BalanceControllerModel {
    pub params: ControllerParams,
    /// The direct-state inputs, in `controllers::interface::DIRECT_STATE_INPUTS`' order.
    pub direct: [f64; 3],
    /// The IMU-odometry inputs, in `IMU_ODOMETRY_INPUTS`' order.
    pub imu: [f64; IMU_ODOMETRY_INPUTS.len()],
    /// The array's triad inputs, in `IMU_ARRAY_INPUTS`' order (its
    /// odometry is `imu`'s last two).
    /// (A Vec: serde stops at arrays of 32.)
    pub array: Vec<f64>,
    controller: Option<BalanceController>,
    /// In `controllers::interface::OUTPUTS`' order (a Vec: serde stops at
    /// arrays of 32).
    pub outputs: Vec<f64>,
    /// The experiment's start time, the controller's t = 0.
    start_time_s: f64,
    /// A parameter value the parameter table refused, reported when the
    /// controller is built (the FMI layer checks bounds first, so this is a
    /// guard, not a path a master should reach).
    #[serde(skip)]
    rejected: Option<ConfigError>,
}

/// Where the array's odometry inputs are among `imu`: the array reads the
/// same two variables as `imu_odometry`, found by name.
const ARRAY_ODOMETRY: [usize; IMU_ARRAY_INPUTS.len() - N_TRIAD_INPUTS] = {
    let mut at = [usize::MAX; IMU_ARRAY_INPUTS.len() - N_TRIAD_INPUTS];
    let mut k = 0;
    while k < at.len() {
        let mut i = 0;
        while i < IMU_ODOMETRY_INPUTS.len() {
            if crate::fmi2::variables::same_name(IMU_ARRAY_INPUTS[N_TRIAD_INPUTS + k].name, IMU_ODOMETRY_INPUTS[i].name)
            {
                at[k] = i;
            }
            i += 1;
        }
        assert!(at[k] != usize::MAX, "the array's odometry inputs are imu_odometry's");
        k += 1;
    }
    at
};

/// Why the controller cannot start or step.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum BalanceControllerError {
    /// Its parameters do not make a controller.
    #[error(transparent)]
    Config(#[from] ConfigError),
    /// It refused a step or its inputs.
    #[error(transparent)]
    Step(#[from] StepError),
    #[error("the controller is not initialized")]
    NotInitialized,
}

impl BalanceControllerModel {
    fn build(&self) -> Result<BalanceController, BalanceControllerError> {
        if let Some(why) = &self.rejected {
            return Err(why.clone().into());
        }
        Ok(BalanceController::new(&self.params)?)
    }
}

static INFO: ModelInfo = ModelInfo {
    model_name: "BalanceController",
    model_identifier: "BalanceController",
    description: "State estimator (raw, steady-state KF, time-varying KF) and balance law (the robot-balance paper's PD→ZMP→P, §3.3, Eq. 12–15, or an MPC over the treads' limits), sampled at sample_period_s, commanding every control_period_s.",
    version: env!("CARGO_PKG_VERSION"),
    author: "imu-balance-testbed",
    default_experiment: (0.0, 100.0, 0.01),
    enum_types: &[&ENUM_TYPES[0], &ENUM_TYPES[1], &ENUM_TYPES[2], &ENUM_TYPES[3], &ENUM_TYPES[4]],
};

impl Fmi2Model for BalanceControllerModel {
    type Error = BalanceControllerError;

    fn info() -> &'static ModelInfo {
        &INFO
    }

    fn variables() -> &'static [Variable<Self>] {
        table::variables()
    }

    fn new() -> Self {
        let params = ControllerParams::default();
        Self {
            direct: [params.x_cm_0_est_m, params.x_cm_dot_0_est_m_per_s, params.x_zmp_0_est_m],
            imu: [0.0; IMU_ODOMETRY_INPUTS.len()],
            array: vec![0.0; N_TRIAD_INPUTS],
            controller: None,
            outputs: vec![0.0; controllers::interface::OUTPUTS.len()],
            start_time_s: 0.0,
            rejected: None,
            params,
        }
    }

    fn exit_initialization(&mut self, start_time_s: f64) -> Result<(), BalanceControllerError> {
        let controller = self.build()?;
        self.start_time_s = start_time_s;
        self.outputs = controller.outputs().to_array().to_vec();
        self.controller = Some(controller);
        Ok(())
    }

    fn update_calculated(&mut self) -> Result<(), BalanceControllerError> {
        self.outputs = self.build()?.outputs().to_array().to_vec();
        Ok(())
    }

    fn do_step(&mut self, t_s: f64, h_s: f64) -> Result<(), BalanceControllerError> {
        let mode = self.params.measurement_mode;
        let c = self.controller.as_mut().ok_or(BalanceControllerError::NotInitialized)?;
        // The inputs of the mode, in its order: the measurement the master
        // set, so that a bad input is named as it set it (imu_pitch_rad,
        // not x_cm_m).
        let mut v = [0.0; IMU_ARRAY_INPUTS.len()];
        let values: &[f64] = match mode {
            MeasurementMode::DirectStates => &self.direct,
            MeasurementMode::ImuOdometry => &self.imu,
            MeasurementMode::ImuArray => {
                v[..N_TRIAD_INPUTS].copy_from_slice(&self.array);
                for (slot, &at) in v[N_TRIAD_INPUTS..].iter_mut().zip(&ARRAY_ODOMETRY) {
                    *slot = self.imu[at];
                }
                &v
            }
        };
        let m = Measurement::from_values(mode, values).expect("the inputs of its mode");
        c.set_measurement(m)?;
        // The controller's clock starts at 0; the master's at its start time.
        c.do_step(t_s - self.start_time_s, h_s)?;
        self.outputs.copy_from_slice(&c.outputs().to_array());
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::fmi2::variables::check_table;
    use crate::fmi2::{Causality, Kind};
    use controllers::interface::{DIRECT_STATE_INPUTS, IMU_ODOMETRY_INPUTS, OUTPUTS};
    use controllers::params::{PARAMS, ParamType};

    #[test]
    fn the_table_is_consistent() {
        check_table(BalanceControllerModel::variables(), &BalanceControllerModel::new()).unwrap();
    }

    /// Every parameter of the controller's table is a variable of the FMU,
    /// with its type, unit, bound and default; and the inputs and outputs
    /// are the interface's.
    #[test]
    fn the_fmu_has_exactly_the_controllers_parameters_and_interface() {
        let vars = BalanceControllerModel::variables();
        let of = |c: Causality| vars.iter().filter(move |v| v.causality == c);
        let params: Vec<_> = of(Causality::Parameter).collect();
        assert_eq!(params.len(), PARAMS.len());
        let fresh = BalanceControllerModel::new();
        for (v, spec) in params.iter().zip(&PARAMS) {
            assert_eq!(v.name, spec.name);
            assert_eq!(v.description, spec.doc());
            match (&v.kind, spec.ty) {
                (Kind::Real { unit, min, .. }, ParamType::Real) => {
                    assert_eq!(*unit, Some(spec.unit));
                    assert_eq!(*min, spec.range.fmi_min());
                }
                (Kind::Enumeration { declared_type, .. }, ParamType::Enum(def)) => {
                    assert_eq!(declared_type.name, def.name)
                }
                (Kind::Integer { min, max, .. }, ParamType::Integer) => {
                    assert_eq!(min.map(f64::from), spec.range.fmi_min());
                    assert_eq!(max.map(f64::from), spec.range.fmi_max());
                }
                (Kind::Boolean { .. }, ParamType::Boolean) => {}
                _ => panic!("{}: the FMU's type differs from the table's", spec.name),
            }
            let start = v.start(&fresh).unwrap();
            let expect = match spec.default_value() {
                controllers::Value::Real(x) => crate::fmi2::Start::Real(x),
                controllers::Value::Integer(i) => crate::fmi2::Start::Integer(i),
                controllers::Value::Enum(c) => crate::fmi2::Start::Integer(c),
                controllers::Value::Boolean(b) => crate::fmi2::Start::Boolean(b),
                controllers::Value::Vector3(_) => unreachable!("the controller has no vector parameters"),
            };
            assert_eq!(start, expect, "{}", spec.name);
        }
        let inputs: Vec<&str> = of(Causality::Input).map(|v| v.name).collect();
        let interface: Vec<&str> = DIRECT_STATE_INPUTS
            .iter()
            .chain(&IMU_ODOMETRY_INPUTS)
            .chain(&IMU_ARRAY_INPUTS[..N_TRIAD_INPUTS])
            .map(|s| s.name)
            .collect();
        assert_eq!(inputs, interface);
        let outputs: Vec<&str> = of(Causality::Output).map(|v| v.name).collect();
        assert_eq!(outputs, OUTPUTS.iter().map(|s| s.name).collect::<Vec<_>>());
    }

    #[test]
    fn parameters_set_through_the_table_build_the_same_controller() {
        let mut cfg =
            ControllerParams { kp_per_s2: 12.5, r_x_cm_m2: 0.03, measure_velocity: false, ..Default::default() };
        cfg.estimator = controllers::EstimatorKind::TimeVaryingKf;
        let mut model = BalanceControllerModel::new();
        let vars = BalanceControllerModel::variables();
        for spec in &PARAMS {
            let v = vars.iter().find(|v| v.name == spec.name).unwrap();
            match (&v.kind, spec.get(&cfg)) {
                (Kind::Real { set: Some(set), .. }, controllers::Value::Real(x)) => set(&mut model, v.index, x),
                (Kind::Integer { set: Some(set), .. }, controllers::Value::Integer(x)) => set(&mut model, v.index, x),
                (Kind::Enumeration { set: Some(set), .. }, controllers::Value::Enum(x)) => set(&mut model, v.index, x),
                (Kind::Boolean { set: Some(set), .. }, controllers::Value::Boolean(x)) => set(&mut model, v.index, x),
                _ => panic!("{}: no setter", spec.name),
            }
        }
        assert_eq!(model.params, cfg);
    }

    #[test]
    fn imu_mode_feeds_converted_states_and_names_a_bad_input() {
        let imu = controllers::ImuOdometryMeasurement {
            pitch_rad: 0.1,
            pitch_rate_rad_per_s: -0.05,
            tread_position_m: 0.2,
            tread_speed_m_per_s: 0.1,
        };
        let mut via_imu = BalanceControllerModel::new();
        via_imu.params.measurement_mode = MeasurementMode::ImuOdometry;
        via_imu.imu = imu.to_array();
        let mut direct = BalanceControllerModel::new();
        direct.direct = imu.to_states(direct.params.link_length_m).to_array();
        for m in [&mut via_imu, &mut direct] {
            m.exit_initialization(0.0).unwrap();
            m.do_step(0.0, 0.01).unwrap();
        }
        assert_eq!(via_imu.outputs, direct.outputs);
        via_imu.imu[1] = f64::NAN;
        let e = via_imu.do_step(0.01, 0.01).unwrap_err().to_string();
        assert!(e.contains("imu_pitch_rate_rad_per_s"), "{e}");
    }

    #[test]
    fn the_inputs_and_outputs_have_the_interfaces_units() {
        let vars = BalanceControllerModel::variables();
        for s in DIRECT_STATE_INPUTS.iter().chain(&IMU_ODOMETRY_INPUTS).chain(&IMU_ARRAY_INPUTS).chain(&OUTPUTS) {
            let v = vars.iter().find(|v| v.name == s.name).unwrap();
            assert!(matches!(v.kind, Kind::Real { unit: Some(u), .. } if u == s.unit), "{}", s.name);
        }
    }
}
