//! What a model provides to the generic FMI 2.0 plumbing.

use serde::Serialize;
use serde::de::DeserializeOwned;

use super::variables::{EnumType, Variable};

/// Static facts about a model, written into `modelDescription.xml`.
#[derive(Debug)]
pub struct ModelInfo {
    pub model_name: &'static str,
    /// Also the shared library's name: `binaries/linux64/<id>.so`.
    pub model_identifier: &'static str,
    pub description: &'static str,
    pub version: &'static str,
    pub author: &'static str,
    /// `(start, stop, step)` of `<DefaultExperiment>`, s.
    pub default_experiment: (f64, f64, f64),
    pub enum_types: &'static [&'static EnumType],
}

/// A co-simulation model the plumbing can export.
///
/// The plumbing owns the FMI state machine, logging, status handling, FMU
/// states and the value-reference dispatch (through [`Fmi2Model::variables`]);
/// the model owns only its equations.
pub trait Fmi2Model: Clone + Send + Serialize + DeserializeOwned + 'static {
    /// Why the model refuses to initialize or step; logged with its causes
    /// and returned to the master as fmi2Error.
    type Error: std::error::Error + Send + Sync + 'static;

    fn info() -> &'static ModelInfo;

    /// The variable table; a variable's value reference is its index.
    fn variables() -> &'static [Variable<Self>];

    /// A fresh instance holding every variable's start value.
    fn new() -> Self;

    /// Called by `fmi2ExitInitializationMode`: check the parameters and build
    /// whatever stepping needs. On error nothing changes and the instance
    /// stays in initialization mode.
    fn exit_initialization(&mut self, start_time_s: f64) -> Result<(), Self::Error>;

    /// Makes calculated outputs consistent with the parameters and inputs set
    /// so far; called before outputs are read in initialization mode.
    fn update_calculated(&mut self) -> Result<(), Self::Error>;

    /// Advances from `t_s` to `t_s + h_s` (both already checked).
    fn do_step(&mut self, t_s: f64, h_s: f64) -> Result<(), Self::Error>;
}

/// The value reference of FMI 3.0's independent variable, `time`: one past
/// the table, so that every other value reference is its row as in FMI
/// 2.0 (FMI 3.0 §2.4.7.4 asks for exactly one independent variable).
pub fn time_value_reference<M: Fmi2Model>() -> u32 {
    M::variables().len() as u32
}

/// The most of its own steps a model takes in one communication step: a
/// bound on the time one call can spend (a Rapier step costs microseconds,
/// so 10⁶ of them, 1000 s of a 1-ms world, are seconds).
pub const MAX_MODEL_STEPS_PER_CALL: f64 = 1e6;

/// How many of its own fixed steps `dt_s` a model takes in one
/// communication step `h_s`: a model that integrates at its own dt (a
/// Rapier world) cannot take part of one, so any other `h_s` is refused, as
/// is one of more than [`MAX_MODEL_STEPS_PER_CALL`] (a master's `h = 1e300`
/// would otherwise step until the end of time). `what` names the model in
/// the message (`plant`, `rig`: its `dt_s` is `<what>.dt_s`).
pub fn whole_steps(h_s: f64, dt_s: f64, what: &'static str) -> Result<u64, StepSizeError> {
    let steps = h_s / dt_s;
    if steps > MAX_MODEL_STEPS_PER_CALL {
        return Err(StepSizeError::TooMany { h_s, dt_s, what, steps });
    }
    let n = steps.round();
    if n >= 1.0 && (steps - n).abs() <= 1e-6 { Ok(n as u64) } else { Err(StepSizeError::NotWhole { h_s, dt_s, what }) }
}

/// A communication step a model with its own fixed step cannot take.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum StepSizeError {
    /// Not a whole number of the model's steps. `what` is the model's name
    /// in its parameters (`plant`, `rig`).
    #[error(
        "communicationStepSize = {h_s} s is not a whole multiple of {what}.dt_s = {dt_s} s: the {what} steps at its own dt"
    )]
    NotWhole { h_s: f64, dt_s: f64, what: &'static str },
    #[error(
        "communicationStepSize = {h_s} s spans {steps:.3e} steps of {what}.dt_s = {dt_s} s; allowed: at most {MAX_MODEL_STEPS_PER_CALL:e} per call"
    )]
    TooMany { h_s: f64, dt_s: f64, what: &'static str, steps: f64 },
}

/// An error and every cause under it, on one line: `a: b: c`.
pub fn error_chain(e: &dyn std::error::Error) -> String {
    let mut out = e.to_string();
    let mut next = e.source();
    while let Some(e) = next {
        let text = e.to_string();
        // A transparent wrapper repeats its inner message.
        if !out.ends_with(&text) {
            out.push_str(": ");
            out.push_str(&text);
        }
        next = e.source();
    }
    out
}

#[cfg(test)]
mod tests {
    use super::whole_steps;

    #[test]
    fn a_step_is_a_whole_number_of_the_models_own() {
        assert_eq!(whole_steps(0.01, 0.001, "plant"), Ok(10));
        assert_eq!(whole_steps(0.001, 0.001, "plant"), Ok(1));
        // Accumulated rounding in a master's h is not a partial step.
        assert_eq!(whole_steps(0.1 + 0.2 - 0.29, 0.001, "plant"), Ok(10));
        let e = whole_steps(0.0015, 0.001, "rig").unwrap_err().to_string();
        assert!(e.contains("0.0015 s is not a whole multiple of rig.dt_s = 0.001 s"), "{e}");
        assert!(whole_steps(0.0004, 0.001, "plant").is_err());
        assert!(whole_steps(f64::NAN, 0.001, "plant").is_err());
        let e = whole_steps(1e300, 0.001, "plant").unwrap_err().to_string();
        assert!(e.contains("spans 1.000e303 steps of plant.dt_s = 0.001 s; allowed: at most 1e6 per call"), "{e}");
        assert_eq!(whole_steps(1000.0, 0.001, "plant"), Ok(1_000_000));
    }
}
