//! `PassThrough`: the benchmark peer of `BalanceController`. Same inputs and
//! outputs, no estimator, no law: each output copies an input. Stepping it
//! costs what the FMI plumbing and the master cost, nothing more.

use serde::{Deserialize, Serialize};

use controllers::interface::{
    DIRECT_STATE_INPUTS, IMU_ARRAY_INPUTS, IMU_ODOMETRY_INPUTS, N_TRIAD_INPUTS, OUTPUTS, Signal,
};

use crate::fmi2::{Fmi2Model, ModelInfo, Variable};

const N_IN: usize = DIRECT_STATE_INPUTS.len() + IMU_ODOMETRY_INPUTS.len() + N_TRIAD_INPUTS;
const N_OUT: usize = OUTPUTS.len();

#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct PassThroughModel {
    /// (A Vec: serde stops at arrays of 32.)
    inputs: Vec<f64>,
    outputs: Vec<f64>,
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

const fn input(s: &Signal, index: usize, finite_only: bool) -> Variable<P> {
    Variable::real_input(s.name, "input", s.unit, index, finite_only, |m, i| m.inputs[i], |m, i, v| m.inputs[i] = v)
}

const fn output(s: &Signal, index: usize) -> Variable<P> {
    Variable::real_output(s.name, "output: a copy of an input", s.unit, index, |m, i| m.outputs[i])
}

/// BalanceController's inputs and outputs: the controller's interface.
const fn build() -> [Variable<P>; N_IN + N_OUT] {
    const PLACEHOLDER: Variable<P> = output(&OUTPUTS[0], 0);
    let mut table = [PLACEHOLDER; N_IN + N_OUT];
    let mut i = 0;
    while i < DIRECT_STATE_INPUTS.len() {
        table[i] = input(&DIRECT_STATE_INPUTS[i], i, true);
        i += 1;
    }
    let mut j = 0;
    while j < IMU_ODOMETRY_INPUTS.len() {
        table[i + j] = input(&IMU_ODOMETRY_INPUTS[j], i + j, true);
        j += 1;
    }
    let mut a = 0;
    while a < N_TRIAD_INPUTS {
        // As BalanceController's: an array input takes a dead sensor's NaN.
        table[i + j + a] = input(&IMU_ARRAY_INPUTS[a], i + j + a, false);
        a += 1;
    }
    let mut k = 0;
    while k < N_OUT {
        table[N_IN + k] = output(&OUTPUTS[k], k);
        k += 1;
    }
    table
}

static TABLE: [Variable<P>; N_IN + N_OUT] = build();

impl Fmi2Model for PassThroughModel {
    type Error = std::convert::Infallible;

    fn info() -> &'static ModelInfo {
        &INFO
    }

    fn variables() -> &'static [Variable<Self>] {
        &TABLE
    }

    fn new() -> Self {
        Self { inputs: vec![0.0; N_IN], outputs: vec![0.0; N_OUT] }
    }

    fn exit_initialization(&mut self, _start_time_s: f64) -> Result<(), Self::Error> {
        Ok(())
    }

    fn update_calculated(&mut self) -> Result<(), Self::Error> {
        Ok(())
    }

    fn do_step(&mut self, _t_s: f64, _h_s: f64) -> Result<(), Self::Error> {
        for (i, o) in self.outputs.iter_mut().enumerate() {
            *o = self.inputs[i % N_IN];
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::balance::BalanceControllerModel;
    use crate::fmi2::{Causality, Kind};

    #[test]
    fn mirrors_balance_controller_inputs_and_outputs() {
        let names = |vars: &[Variable<_>], c: Causality| -> Vec<(&str, Option<&str>)> {
            vars.iter()
                .filter(|v| v.causality == c)
                .map(|v| match &v.kind {
                    Kind::Real { unit, .. } => (v.name, *unit),
                    _ => (v.name, None),
                })
                .collect()
        };
        let ours = BalanceControllerModel::variables();
        for c in [Causality::Input, Causality::Output] {
            let theirs: Vec<_> = TABLE
                .iter()
                .filter(|v| v.causality == c)
                .map(|v| match &v.kind {
                    Kind::Real { unit, .. } => (v.name, *unit),
                    _ => (v.name, None),
                })
                .collect();
            assert_eq!(theirs, names(ours, c));
        }
    }
}
