//! Studies: many trials of an experiment, driven toward a question.

pub mod push_limit;
