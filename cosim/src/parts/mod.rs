//! Parts more than one experiment wires.

pub mod imu;
