//! Redundant inertial sensors: where to point them, how to fuse them, how
//! noisy they are, and which one has failed (the redundant-IMU paper §2.2–2.4
//! and §3).
//!
//! Every sensing axis `i` measures the projection of the body-frame vector
//! `x` (an angular rate, rad/s, or a specific force, m/s²) on its unit
//! direction `h_i`: `z = H·x + n + b` (Eq. 17), `H` the l×3 design matrix
//! whose rows are the `h_i`, `n` white noise, `b` a fault.
//!
//! - [`geometry`]: [`Geometry`], the design matrix and its figures of merit:
//!   information volume (Eq. 6, 8) and partial redundancies (Eq. 9–11).
//! - [`layout`]: [`Layout`], the paper's configurations (orthogonal triads,
//!   the tetrahedron of four triads, cones at Eq. 1's angles, the skewed six
//!   on a half dodecahedron) as sensor mounts.
//! - [`fusion`]: [`SyntheticImu`], the weighted least-squares estimate of `x`
//!   (Eq. 19, §2.5.2) with precomputed gains for the robot's control rate.
//! - [`noise`]: [`RedundancyNoiseEstimator`], the noise of each triad from
//!   the spread of the triads' norms (Eq. 14–16).
//! - [`parity`]: [`ParityDetector`], the parity-space test (Eq. 20–28) and
//!   isolation (§2.4.2.4), allocation-free on the hot path.
//!
//! Indices of axes are always those of the geometry the object was built
//! from: excluding an axis never renumbers the others.

pub mod fusion;
pub mod geometry;
pub mod layout;
pub mod noise;
pub mod parity;

pub use fusion::{Fused, SyntheticImu};
pub use geometry::Geometry;
pub use layout::{Layout, LayoutMount};
pub use noise::RedundancyNoiseEstimator;
pub use parity::{ParityDetector, ParityTest};

/// The noise standard deviation of each sensing axis, in the measurement's
/// unit (rad/s for gyros, m/s² for accelerometers): one value for all axes,
/// or one per axis in the geometry's order.
#[derive(Debug, Clone, PartialEq)]
pub enum Sigmas {
    Common(f64),
    PerAxis(Vec<f64>),
}

impl From<f64> for Sigmas {
    fn from(sigma: f64) -> Self {
        Sigmas::Common(sigma)
    }
}

impl From<Vec<f64>> for Sigmas {
    fn from(sigmas: Vec<f64>) -> Self {
        Sigmas::PerAxis(sigmas)
    }
}

impl From<&[f64]> for Sigmas {
    fn from(sigmas: &[f64]) -> Self {
        Sigmas::PerAxis(sigmas.to_vec())
    }
}

impl Sigmas {
    /// One σ per axis for `len` axes, each checked finite and > 0.
    pub fn per_axis(&self, len: usize) -> Result<Vec<f64>, RedundancyError> {
        let v = match self {
            Sigmas::Common(s) => vec![*s; len],
            Sigmas::PerAxis(v) if v.len() == len => v.clone(),
            Sigmas::PerAxis(v) => {
                return Err(RedundancyError::Length { what: "sigmas", expected: len, got: v.len() });
            }
        };
        if let Some((axis, &value)) = v.iter().enumerate().find(|(_, s)| !(s.is_finite() && **s > 0.0)) {
            return Err(RedundancyError::BadSigma { axis, value });
        }
        Ok(v)
    }
}

/// Why a redundancy object could not be built or changed. Nothing is changed
/// when one of these is returned.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum RedundancyError {
    #[error(
        "{given} sensing axes span only {independent} independent direction(s); three independent axes are needed \
         to measure a 3-D vector"
    )]
    TooFewIndependentAxes { given: usize, independent: usize },
    #[error("sensing axis {axis} is not a finite non-zero vector: [{x}, {y}, {z}]")]
    BadDirection { axis: usize, x: f64, y: f64, z: f64 },
    #[error("axis {axis} does not exist: there are {len} axes (0 ..= {})", len.saturating_sub(1))]
    AxisOutOfRange { axis: usize, len: usize },
    #[error("axis {axis} is already excluded")]
    AlreadyExcluded { axis: usize },
    #[error("excluding axis {axis} would leave {remaining} axes; {purpose} needs at least {needed}")]
    TooFewAxes { axis: usize, remaining: usize, needed: usize, purpose: &'static str },
    #[error("{axes} axes leave no redundancy to test: fault detection needs at least 4")]
    NoRedundancy { axes: usize },
    #[error("sigma of axis {axis} must be finite and > 0, got {value}")]
    BadSigma { axis: usize, value: f64 },
    #[error("{what}: expected {expected} values, got {got}")]
    Length { what: &'static str, expected: usize, got: usize },
    #[error("false-alarm probability {0} must lie strictly between 0 and 1")]
    BadFalseAlarmProbability(f64),
    #[error("{0}")]
    BadLayout(String),
    #[error("{0}")]
    BadWindow(String),
}
