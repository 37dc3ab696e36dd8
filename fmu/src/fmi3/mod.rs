//! FMI 3.0 Co-Simulation on the FMI 2.0 plumbing: the same model trait,
//! variable table, instance and FMU states (`crate::fmi2`), behind FMI
//! 3.0's C API, its state machine and its modelDescription.
//!
//! A `cdylib` that invokes [`crate::fmi2_exports!`] and
//! [`crate::fmi3_exports!`] for one model serves both standards from one
//! binary: the two sets of symbols do not overlap, and the FMU's
//! modelDescription.xml says which one a master uses.

pub mod description;
pub mod exports;
pub mod ffi;
pub mod state_machine;
pub mod symbols;
#[cfg(test)]
mod tests;

pub use description::{model_description, time_value_reference};
pub use state_machine::{Function, NotAllowed, State, StateMask};
