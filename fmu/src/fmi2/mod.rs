//! Generic FMI 2.0 Co-Simulation plumbing, apart from any model: the
//! variable table and the XML made from it, the state machine's table of
//! legal calls, the instance, logging, status handling, FMU states and the
//! exported C functions.
//!
//! A model implements [`Fmi2Model`] and a `cdylib` crate invokes
//! [`crate::fmi2_exports!`] once.

pub mod boundary;
pub mod description;
pub mod error;
pub mod exports;
pub mod ffi;
pub mod instance;
pub mod live;
pub mod logging;
pub mod model;
pub(crate) mod saved;
pub mod state;
pub mod state_machine;
pub mod symbols;
pub mod variables;

pub use description::{guid, model_description};
pub use error::{CallError, InstantiateError, ModelError, Unsettable};
pub use model::{Fmi2Model, MAX_MODEL_STEPS_PER_CALL, ModelInfo, StepSizeError, error_chain, whole_steps};
pub use state::FrameError;
pub use state_machine::{Function, NotAllowed, Phase, PhaseMask};
pub use variables::{Causality, EnumType, Initial, Kind, Start, TableError, Variability, Variable};
