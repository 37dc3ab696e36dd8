//! The `testbed` CLI's library: scenarios in, runs through the `cosim`
//! engine, reports out.
//!
//! Thin on purpose: the plants and sensors live in `models`, the estimators
//! and balance laws in `controllers`, the engine in `cosim`, the metrics and
//! the characterisation pipelines in `analysis`. This crate parses, wires,
//! runs and reports.

pub mod commands;
pub mod error;
pub mod output;
pub mod packaging;
pub mod progress;
pub mod report;
pub mod scenario;
