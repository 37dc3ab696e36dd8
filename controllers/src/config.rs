//! Everything a [`crate::BalanceController`] is built from, and its
//! validation.

use nalgebra::Vector3;
use thiserror::Error;

use crate::balance_law::PdZmpGains;
use crate::estimators::{DareError, KalmanNoise};
use crate::model::LipModel;

/// Which estimator feeds the balance law.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub enum EstimatorKind {
    /// Measurements straight through (position differenced when the
    /// velocity is not measured).
    Raw,
    /// The steady-state filter of MATLAB's `kalman`, as the seed ran it.
    #[default]
    SteadyStateKf,
    /// The covariance-propagating filter.
    TimeVaryingKf,
}

impl EstimatorKind {
    pub const ALL: [EstimatorKind; 3] =
        [EstimatorKind::Raw, EstimatorKind::SteadyStateKf, EstimatorKind::TimeVaryingKf];

    /// The name scenarios and reports use.
    pub fn name(self) -> &'static str {
        match self {
            EstimatorKind::Raw => "raw",
            EstimatorKind::SteadyStateKf => "steady_state_kf",
            EstimatorKind::TimeVaryingKf => "time_varying_kf",
        }
    }
}

/// A window in which the Kalman filters are told a larger measurement
/// variance: the robot-balance seed's remedy after an impact (§4.2, Fig.
/// 4.13), which raised R for the CM position to (10°)² so that the filter
/// leans on its model while the IMU reads a known-bad angle.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct RaisedR {
    /// The first sample time it applies to, s.
    pub from_s: f64,
    /// The first sample time it no longer applies to, s.
    pub until_s: f64,
    /// The measurement variance per state inside the window, as
    /// [`KalmanNoise::r`].
    pub r: Vector3<f64>,
    /// The process-noise variance inside the window, as [`KalmanNoise::q`]:
    /// raised, it tells the filter that something it does not model (the
    /// push of the strike that corrupted the IMU) moves the robot, so that
    /// it follows the measurements it still trusts.
    pub q: f64,
    /// Open the window from the filter's own innovations instead of the
    /// schedule: `[from_s, until_s)` is then when a trigger may fire.
    pub trigger: Option<NisTrigger>,
}

/// An impact seen in the innovations: a sample whose normalised innovation
/// squared exceeds `nis_threshold` (about 3 on average for three channels
/// when the filter's noise is right) raises the noise from `delay_s` after
/// it for `hold_s`. Re-armed once that window has closed.
///
/// Why a delay: raised at the strike itself, the filter stops weighing the
/// measurements that show the push, and on `bear_impact` the robot falls;
/// half a second later the push is in the estimate.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct NisTrigger {
    pub nis_threshold: f64,
    pub delay_s: f64,
    pub hold_s: f64,
}

impl RaisedR {
    /// Whether a sample at `t_s` lies inside `[from_s, until_s)`.
    pub fn covers(&self, t_s: f64) -> bool {
        t_s >= self.from_s && t_s < self.until_s
    }
}

/// The estimator's settings.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct EstimatorConfig {
    pub kind: EstimatorKind,
    /// Noise the Kalman filters assume; the raw path uses only its channels.
    pub noise: KalmanNoise,
    /// Prior covariance of the initial estimate per state (time-varying KF),
    /// m², (m/s)², m².
    pub p0_diag: Vector3<f64>,
    /// A window of raised measurement variance (ignored by the raw path).
    pub raised_r: Option<RaisedR>,
}

impl Default for EstimatorConfig {
    fn default() -> Self {
        Self {
            kind: EstimatorKind::default(),
            noise: KalmanNoise::default(),
            p0_diag: Vector3::repeat(1e-2),
            raised_r: None,
        }
    }
}

/// The whole controller: model, law, estimator and timing.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct BalanceControllerConfig {
    /// The model the estimator and the law assume; its `dt_s` is the sample
    /// period at which measurements are taken.
    pub model: LipModel,
    pub gains: PdZmpGains,
    /// Where the CM should stand, m.
    pub x_cm_des_m: f64,
    pub estimator: EstimatorConfig,
    /// How long each tread-speed command is held, s: the seed's Δt = 0.1 s.
    /// A whole multiple of the sample period.
    pub control_period_s: f64,
    /// The estimate before the first sample, `[x_cm, ẋ_cm, x_zmp]`. The
    /// appendix starts the filter at the true initial state.
    pub x0_estimate: Vector3<f64>,
}

impl Default for BalanceControllerConfig {
    fn default() -> Self {
        Self {
            model: LipModel::default(),
            gains: PdZmpGains::default(),
            x_cm_des_m: 0.0,
            estimator: EstimatorConfig::default(),
            control_period_s: 0.1,
            x0_estimate: Vector3::new(0.1, 0.0, 0.0),
        }
    }
}

/// Which part of the configuration a parameter belongs to.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub enum ParamGroup {
    Controller,
    Estimator,
}

#[derive(Debug, Clone, PartialEq, Error)]
pub enum ConfigError {
    /// A parameter outside its range; `field` is the parameter's name as
    /// scenarios and the FMU spell it.
    #[error("{field} = {value} is out of range; allowed: {allowed}")]
    Range { group: ParamGroup, field: &'static str, value: f64, allowed: &'static str },
    #[error("the Kalman filter has no steady state: {0}")]
    Dare(#[from] DareError),
}

fn check(
    group: ParamGroup,
    field: &'static str,
    value: f64,
    ok: bool,
    allowed: &'static str,
) -> Result<(), ConfigError> {
    if ok && value.is_finite() { Ok(()) } else { Err(ConfigError::Range { group, field, value, allowed }) }
}

/// The number of sample periods in a control period, if it is a whole
/// multiple (to 1e-9 relative).
pub fn samples_per_control(control_period_s: f64, sample_period_s: f64) -> Option<u64> {
    let ratio = control_period_s / sample_period_s;
    let n = ratio.round();
    (n >= 1.0 && (ratio - n).abs() <= 1e-9 * n && n < 1e12).then_some(n as u64)
}

impl BalanceControllerConfig {
    /// Checks every parameter against its range. The Kalman gain itself is
    /// checked when the controller is built.
    pub fn validate(&self) -> Result<(), ConfigError> {
        use ParamGroup::{Controller as C, Estimator as E};
        let m = &self.model;
        check(C, "mass_kg", m.mass_kg, m.mass_kg > 0.0, "> 0")?;
        check(C, "vertical_force_n", m.vertical_force_n, m.vertical_force_n > 0.0, "> 0")?;
        check(C, "z_cm_m", m.z_cm_m, m.z_cm_m > 0.0, "> 0")?;
        check(C, "sample_period_s", m.dt_s, m.dt_s >= 1e-6, ">= 1e-6 s")?;
        check(C, "control_period_s", self.control_period_s, self.control_period_s > 0.0, "> 0")?;
        if samples_per_control(self.control_period_s, m.dt_s).is_none() {
            return Err(ConfigError::Range {
                group: C,
                field: "control_period_s",
                value: self.control_period_s,
                allowed: "a whole multiple (>= 1) of sample_period_s",
            });
        }
        let g = &self.gains;
        check(C, "kp_per_s2", g.kp_per_s2, true, "a finite number")?;
        check(C, "kv_per_s", g.kv_per_s, true, "a finite number")?;
        check(C, "k1_per_s", g.k1_per_s, true, "a finite number")?;
        check(C, "x_cm_des_m", self.x_cm_des_m, true, "a finite number")?;
        for (i, field) in ["x_cm_0_est_m", "x_cm_dot_0_est_m_per_s", "x_zmp_0_est_m"].into_iter().enumerate() {
            check(C, field, self.x0_estimate[i], true, "a finite number")?;
        }
        let n = &self.estimator.noise;
        check(E, "q", n.q, n.q >= 0.0, ">= 0")?;
        check(E, "r_x_cm_m2", n.r[0], n.r[0] > 0.0, "> 0")?;
        if n.channels.x_cm_dot {
            check(E, "r_x_cm_dot_m2_per_s2", n.r[1], n.r[1] > 0.0, "> 0")?;
        }
        check(E, "r_x_zmp_m2", n.r[2], n.r[2] > 0.0, "> 0")?;
        let p0 = &self.estimator.p0_diag;
        for (i, field) in ["p0_x_cm_m2", "p0_x_cm_dot_m2_per_s2", "p0_x_zmp_m2"].into_iter().enumerate() {
            check(E, field, p0[i], p0[i] >= 0.0, ">= 0")?;
        }
        if let Some(w) = &self.estimator.raised_r {
            check(E, "raised_r_from_s", w.from_s, w.from_s >= 0.0, ">= 0 s")?;
            check(E, "raised_r_until_s", w.until_s, w.until_s > w.from_s, "> raised_r_from_s")?;
            check(E, "raised_q", w.q, w.q >= 0.0, ">= 0")?;
            if let Some(t) = &w.trigger {
                check(E, "raised_r_nis_threshold", t.nis_threshold, t.nis_threshold > 0.0, "> 0")?;
                check(E, "raised_r_delay_s", t.delay_s, t.delay_s >= 0.0, ">= 0 s")?;
                check(E, "raised_r_hold_s", t.hold_s, t.hold_s > 0.0, "> 0 s")?;
            }
            for (i, field) in
                ["raised_r_x_cm_m2", "raised_r_x_cm_dot_m2_per_s2", "raised_r_x_zmp_m2"].into_iter().enumerate()
            {
                if i == 1 && !n.channels.x_cm_dot {
                    continue;
                }
                check(E, field, w.r[i], w.r[i] > 0.0, "> 0")?;
            }
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn control_period_must_be_a_multiple_of_the_sample_period() {
        assert_eq!(samples_per_control(0.1, 0.01), Some(10));
        assert_eq!(samples_per_control(0.3, 0.1), Some(3));
        assert_eq!(samples_per_control(0.105, 0.01), None);
        assert_eq!(samples_per_control(0.005, 0.01), None);
        let cfg = BalanceControllerConfig { control_period_s: 0.105, ..Default::default() };
        assert!(matches!(cfg.validate(), Err(ConfigError::Range { field: "control_period_s", .. })));
    }

    #[test]
    fn rejects_negative_r_and_mass() {
        let mut cfg = BalanceControllerConfig::default();
        cfg.estimator.noise.r[0] = -1.0;
        assert!(matches!(cfg.validate(), Err(ConfigError::Range { field: "r_x_cm_m2", .. })));
        let mut cfg = BalanceControllerConfig::default();
        cfg.model.mass_kg = -100.0;
        assert!(matches!(cfg.validate(), Err(ConfigError::Range { field: "mass_kg", .. })));
    }
}
