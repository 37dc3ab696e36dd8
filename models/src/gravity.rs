//! The two values of g in this workspace, so that each literal says whose it
//! is: the papers' plants and rigs use the robot-balance paper's value,
//! anything specified in units of g (an accelerometer's ±5 g) uses the
//! standard one.

/// The robot-balance paper's g, m/s²: the value of its §3.3 model and of its
/// appendix `pendsim`. The balance plants and the pendulum rig default to it
/// so that they reproduce the paper's numbers.
pub const PAPER_GRAVITY_M_PER_S2: f64 = 9.806;

/// Standard gravity g₀, m/s² (the CGPM's defined value): the unit of a
/// datasheet's "g", as in an accelerometer's range.
pub const STANDARD_GRAVITY_M_PER_S2: f64 = 9.80665;
