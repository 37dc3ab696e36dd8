//! The testbed: scenarios in, co-simulated runs, recordings and reports out.
//!
//! Thin on purpose: the plants and sensors live in `models`, the estimators
//! and the balance law in `controllers`. This crate parses, wires, runs and
//! reports.

pub mod commands;
pub mod cosim;
pub mod fmu_log;
pub mod packaging;
pub mod progress;
pub mod record;
pub mod report;
pub mod scenario;
