//! Sensor faults injected into a virtual IMU's outputs: what the parity-space
//! detector of the redundant-IMU paper (§2.4) is there to find.
//!
//! A fault acts on one axis of one triad from its onset on, after the error
//! model and before the on-board attitude filter (which, like a real
//! sensor's, sees the faulty rate). Its random draws (the extra noise) come
//! from their own stream, so that a faulted run's other sensors, and its
//! own samples before the onset, are those of the fault-free run.

use rand::Rng;
use rand_distr::{Distribution, StandardNormal};

use crate::params::{self, ParamError};

/// Which triad of an IMU.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub enum ImuChannel {
    /// The rate gyros, rad/s.
    Gyro,
    /// The accelerometers, m/s².
    Accel,
}

impl ImuChannel {
    pub const ALL: [ImuChannel; 2] = [ImuChannel::Gyro, ImuChannel::Accel];

    pub fn name(self) -> &'static str {
        match self {
            ImuChannel::Gyro => "gyro",
            ImuChannel::Accel => "accel",
        }
    }

    /// The SI unit of the channel's outputs, as names spell it.
    pub fn unit(self) -> &'static str {
        match self {
            ImuChannel::Gyro => "rad_per_s",
            ImuChannel::Accel => "m_per_s2",
        }
    }
}

/// What a dead sensor outputs.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub enum DeadOutput {
    Zero,
    /// Not a number: a bus error, a driver reporting garbage.
    NaN,
}

/// How a faulty axis departs from its fault-free output `y` (the value of
/// the channel's unit: rad/s or m/s²).
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub enum FaultKind {
    /// `y + b` from the onset on.
    BiasStep { bias: f64 },
    /// `y + r·(t − t_onset)`: a ramp, unit per second.
    Drift { rate_per_s: f64 },
    /// The output at the onset, held.
    Stuck,
    /// `y` plus white noise so that the axis' white noise is `factor` times
    /// its model's (`factor ≥ 1`).
    Noise { factor: f64 },
    /// A constant zero or NaN.
    Dead { output: DeadOutput },
    /// `y + s·y_ideal`: the scale factor grows by `s` (0.05 = 5 %).
    ScaleFactorStep { step: f64 },
}

impl FaultKind {
    /// The names scenarios use.
    pub const NAMES: [&'static str; 6] = ["bias_step", "drift", "stuck", "noise", "dead", "scale_factor_step"];

    pub fn name(&self) -> &'static str {
        match self {
            FaultKind::BiasStep { .. } => "bias_step",
            FaultKind::Drift { .. } => "drift",
            FaultKind::Stuck => "stuck",
            FaultKind::Noise { .. } => "noise",
            FaultKind::Dead { .. } => "dead",
            FaultKind::ScaleFactorStep { .. } => "scale_factor_step",
        }
    }
}

/// One fault on one axis of one triad.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct ImuFault {
    pub channel: ImuChannel,
    /// 0, 1, 2 for the sensor's x, y, z.
    pub axis: usize,
    /// Onset, s.
    pub from_s: f64,
    pub kind: FaultKind,
}

impl ImuFault {
    pub fn validate(&self) -> Result<(), ParamError> {
        if self.axis > 2 {
            return Err(ParamError { field: "axis", value: self.axis as f64, allowed: "0, 1 or 2 (x, y, z)".into() });
        }
        params::non_negative("time_s", self.from_s)?;
        match self.kind {
            FaultKind::BiasStep { bias } => {
                params::finite("bias", bias)?;
            }
            FaultKind::Drift { rate_per_s } => {
                params::finite("rate", rate_per_s)?;
            }
            FaultKind::Noise { factor } => {
                if !(factor.is_finite() && factor >= 1.0) {
                    return Err(ParamError { field: "factor", value: factor, allowed: "a finite number >= 1".into() });
                }
            }
            FaultKind::ScaleFactorStep { step } => {
                params::finite("step", step)?;
            }
            FaultKind::Stuck | FaultKind::Dead { .. } => {}
        }
        Ok(())
    }
}

/// The faults of one IMU and what they remember (a stuck output).
#[derive(Debug, Clone, Default, serde::Serialize, serde::Deserialize)]
pub struct FaultSchedule {
    faults: Vec<ImuFault>,
    held: Vec<Option<f64>>,
}

impl FaultSchedule {
    pub fn new(faults: Vec<ImuFault>) -> Result<Self, ParamError> {
        faults.iter().try_for_each(ImuFault::validate)?;
        let held = vec![None; faults.len()];
        Ok(Self { faults, held })
    }

    pub fn is_empty(&self) -> bool {
        self.faults.is_empty()
    }

    pub fn faults(&self) -> &[ImuFault] {
        &self.faults
    }

    /// Applies every fault whose onset has come to the sample at `t_s` of
    /// `channel`, whose fault-free output is `y` and ideal (error-free)
    /// reading `ideal`; `white_sigma` is each axis' white-noise σ per
    /// sample in the model. Faults apply in the order declared.
    pub fn apply<R: Rng + ?Sized>(
        &mut self,
        channel: ImuChannel,
        t_s: f64,
        y: &mut [f64; 3],
        ideal: [f64; 3],
        white_sigma: [f64; 3],
        rng: &mut R,
    ) {
        for (f, held) in self.faults.iter().zip(self.held.iter_mut()) {
            if f.channel != channel || t_s < f.from_s {
                continue;
            }
            let a = f.axis;
            match f.kind {
                FaultKind::BiasStep { bias } => y[a] += bias,
                FaultKind::Drift { rate_per_s } => y[a] += rate_per_s * (t_s - f.from_s),
                FaultKind::Stuck => y[a] = *held.get_or_insert(y[a]),
                FaultKind::Noise { factor } => {
                    // Independent noise adds in variance: σ² (k² − 1) more.
                    let n: f64 = StandardNormal.sample(rng);
                    y[a] += white_sigma[a] * (factor * factor - 1.0).sqrt() * n;
                }
                FaultKind::Dead { output: DeadOutput::Zero } => y[a] = 0.0,
                FaultKind::Dead { output: DeadOutput::NaN } => y[a] = f64::NAN,
                FaultKind::ScaleFactorStep { step } => y[a] += step * ideal[a],
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use rand::SeedableRng;
    use rand_chacha::ChaCha8Rng;

    use super::*;

    fn schedule(kind: FaultKind) -> FaultSchedule {
        FaultSchedule::new(vec![ImuFault { channel: ImuChannel::Gyro, axis: 1, from_s: 1.0, kind }]).unwrap()
    }

    /// `(before, after)` the onset of the output of axis 1 for a
    /// fault-free output 0.5 + t and ideal 0.4 + t.
    fn run(kind: FaultKind) -> Vec<f64> {
        let mut s = schedule(kind);
        let mut rng = ChaCha8Rng::seed_from_u64(3);
        (0..30)
            .map(|k| {
                let t = k as f64 * 0.1;
                let mut y = [0.0, 0.5 + t, 0.0];
                s.apply(ImuChannel::Gyro, t, &mut y, [0.0, 0.4 + t, 0.0], [0.0, 0.02, 0.0], &mut rng);
                // Another channel's fault never touches this one, nor other axes.
                let mut other = [1.0, 1.0, 1.0];
                s.apply(ImuChannel::Accel, t, &mut other, [1.0; 3], [0.0; 3], &mut rng);
                assert_eq!(other, [1.0; 3]);
                assert_eq!((y[0], y[2]), (0.0, 0.0));
                y[1]
            })
            .collect()
    }

    fn clean(k: usize) -> f64 {
        0.5 + k as f64 * 0.1
    }

    #[test]
    fn each_kind_changes_the_axis_from_its_onset_only() {
        let onset = 10;
        for kind in [
            FaultKind::BiasStep { bias: 0.3 },
            FaultKind::Drift { rate_per_s: 0.2 },
            FaultKind::Stuck,
            FaultKind::Noise { factor: 3.0 },
            FaultKind::Dead { output: DeadOutput::Zero },
            FaultKind::ScaleFactorStep { step: 0.1 },
        ] {
            let y = run(kind);
            for (k, v) in y.iter().enumerate().take(onset) {
                assert_eq!(*v, clean(k), "{kind:?} before the onset");
            }
            for (k, v) in y.iter().enumerate().skip(onset) {
                let t = k as f64 * 0.1;
                let expected = match kind {
                    FaultKind::BiasStep { .. } => Some(clean(k) + 0.3),
                    FaultKind::Drift { .. } => Some(clean(k) + 0.2 * (t - 1.0)),
                    FaultKind::Stuck => Some(clean(onset)),
                    FaultKind::Dead { .. } => Some(0.0),
                    FaultKind::ScaleFactorStep { .. } => Some(clean(k) + 0.1 * (0.4 + t)),
                    _ => None,
                };
                match expected {
                    Some(e) => assert!((v - e).abs() < 1e-12, "{kind:?} at {t}: {v} vs {e}"),
                    None => assert_ne!(*v, clean(k), "{kind:?} at {t}"),
                }
            }
        }
        assert!(run(FaultKind::Dead { output: DeadOutput::NaN })[onset..].iter().all(|v| v.is_nan()));
    }

    /// Noise ×k: the added noise has σ·√(k² − 1), so that the axis' total
    /// white noise is k·σ.
    #[test]
    fn noise_adds_in_variance() {
        let mut s = schedule(FaultKind::Noise { factor: 3.0 });
        let mut rng = ChaCha8Rng::seed_from_u64(9);
        let n = 200_000;
        let added: Vec<f64> = (0..n)
            .map(|_| {
                let mut y = [0.0; 3];
                s.apply(ImuChannel::Gyro, 2.0, &mut y, [0.0; 3], [0.0, 0.01, 0.0], &mut rng);
                y[1]
            })
            .collect();
        let var = added.iter().map(|v| v * v).sum::<f64>() / n as f64;
        let expected = 0.01f64.powi(2) * 8.0;
        assert!((var / expected - 1.0).abs() < 0.01, "{var} vs {expected}");
    }

    #[test]
    fn bad_faults_name_their_field() {
        let bad = |kind, axis| {
            FaultSchedule::new(vec![ImuFault { channel: ImuChannel::Accel, axis, from_s: 0.0, kind }])
                .unwrap_err()
                .field
        };
        assert_eq!(bad(FaultKind::Stuck, 3), "axis");
        assert_eq!(bad(FaultKind::Noise { factor: 0.5 }, 0), "factor");
        assert_eq!(bad(FaultKind::BiasStep { bias: f64::NAN }, 0), "bias");
        let late = ImuFault { channel: ImuChannel::Gyro, axis: 0, from_s: -1.0, kind: FaultKind::Stuck };
        assert_eq!(FaultSchedule::new(vec![late]).unwrap_err().field, "time_s");
    }
}
