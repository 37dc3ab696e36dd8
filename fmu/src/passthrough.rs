//! `PassThrough`: the benchmark peer of `BalanceController`. Same inputs and
//! outputs, no estimator, no law: each output copies an input. Stepping it
//! costs what the FMI plumbing and the master cost, nothing more.

use serde::{Deserialize, Serialize};

use crate::fmi2::{Causality, Fmi2Model, Kind, ModelInfo, Variability, Variable};

const N_IN: usize = 7;
const N_OUT: usize = 10;

#[derive(Debug, Clone, Default, Serialize, Deserialize)]
pub struct PassThroughModel {
    inputs: [f64; N_IN],
    outputs: [f64; N_OUT],
}

static INFO: ModelInfo = ModelInfo {
    model_name: "PassThrough",
    model_identifier: "PassThrough",
    description: "Copies its inputs to its outputs: the benchmark peer of BalanceController, with the same variables.",
    version: env!("CARGO_PKG_VERSION"),
    author: "imu-balance-testbed",
    default_experiment: (0.0, 100.0, 0.01),
    enum_types: &[],
};

type P = PassThroughModel;

const fn input(name: &'static str, unit: &'static str, get: fn(&P) -> f64, set: fn(&mut P, f64)) -> Variable<P> {
    Variable {
        name,
        description: "input",
        causality: Causality::Input,
        variability: Variability::Continuous,
        initial: None,
        kind: Kind::Real { unit: Some(unit), min: None, max: None, get, set: Some(set) },
    }
}

const fn output(name: &'static str, unit: &'static str, get: fn(&P) -> f64) -> Variable<P> {
    Variable {
        name,
        description: "output: a copy of an input",
        causality: Causality::Output,
        variability: Variability::Discrete,
        initial: None,
        kind: Kind::Real { unit: Some(unit), min: None, max: None, get, set: None },
    }
}

/// BalanceController's inputs and outputs, names and units (a test checks
/// they match).
static TABLE: [Variable<P>; N_IN + N_OUT] = [
    input("x_cm_meas_m", "m", |m| m.inputs[0], |m, v| m.inputs[0] = v),
    input("x_cm_dot_meas_m_per_s", "m/s", |m| m.inputs[1], |m, v| m.inputs[1] = v),
    input("x_zmp_meas_m", "m", |m| m.inputs[2], |m, v| m.inputs[2] = v),
    input("imu_pitch_rad", "rad", |m| m.inputs[3], |m, v| m.inputs[3] = v),
    input("imu_pitch_rate_rad_per_s", "rad/s", |m| m.inputs[4], |m, v| m.inputs[4] = v),
    input("tread_position_m", "m", |m| m.inputs[5], |m, v| m.inputs[5] = v),
    input("tread_speed_m_per_s", "m/s", |m| m.inputs[6], |m, v| m.inputs[6] = v),
    output("u_m_per_s", "m/s", |m| m.outputs[0]),
    output("x_cm_est_m", "m", |m| m.outputs[1]),
    output("x_cm_dot_est_m_per_s", "m/s", |m| m.outputs[2]),
    output("x_zmp_est_m", "m", |m| m.outputs[3]),
    output("x_zmp_des_m", "m", |m| m.outputs[4]),
    output("x_cm_dd_des_m_per_s2", "m/s2", |m| m.outputs[5]),
    output("innovation_x_cm_m", "m", |m| m.outputs[6]),
    output("innovation_x_cm_dot_m_per_s", "m/s", |m| m.outputs[7]),
    output("innovation_x_zmp_m", "m", |m| m.outputs[8]),
    output("nis", "1", |m| m.outputs[9]),
];

impl Fmi2Model for PassThroughModel {
    fn info() -> &'static ModelInfo {
        &INFO
    }

    fn variables() -> &'static [Variable<Self>] {
        &TABLE
    }

    fn new() -> Self {
        Self::default()
    }

    fn exit_initialization(&mut self, _start_time_s: f64) -> Result<(), String> {
        Ok(())
    }

    fn update_calculated(&mut self) -> Result<(), String> {
        Ok(())
    }

    fn do_step(&mut self, _t_s: f64, _h_s: f64) -> Result<(), String> {
        for (i, o) in self.outputs.iter_mut().enumerate() {
            *o = self.inputs[i % N_IN];
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::fmi2::Causality;

    #[test]
    fn mirrors_balance_controller_inputs_and_outputs() {
        let names = |c: Causality| -> Vec<(&str, &str)> {
            TABLE
                .iter()
                .filter(|v| v.causality == c)
                .map(|v| match &v.kind {
                    Kind::Real { unit, .. } => (v.name, unit.unwrap_or("1")),
                    _ => unreachable!(),
                })
                .collect()
        };
        assert_eq!(names(Causality::Input), crate::balance::input_names());
        assert_eq!(names(Causality::Output), crate::balance::output_names());
    }
}
