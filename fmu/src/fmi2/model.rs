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
    fn info() -> &'static ModelInfo;

    /// The variable table; a variable's value reference is its index.
    fn variables() -> &'static [Variable<Self>];

    /// A fresh instance holding every variable's start value.
    fn new() -> Self;

    /// Called by `fmi2ExitInitializationMode`: check the parameters and build
    /// whatever stepping needs. On error nothing changes and the instance
    /// stays in initialization mode.
    fn exit_initialization(&mut self, start_time_s: f64) -> Result<(), String>;

    /// Makes calculated outputs consistent with the parameters and inputs set
    /// so far; called before outputs are read in initialization mode.
    fn update_calculated(&mut self) -> Result<(), String>;

    /// Advances from `t_s` to `t_s + h_s` (both already checked).
    fn do_step(&mut self, t_s: f64, h_s: f64) -> Result<(), String>;
}
