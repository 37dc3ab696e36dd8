//! A navigation variant over its Monte Carlo trials: the mean over the
//! trials of each axis's RMS and maximum error, the mean NEES and NIS, and
//! the 95 % χ² band a consistent filter's mean over M trials falls in,
//! [χ²_0.025(dM)/M, χ²_0.975(dM)/M] for d degrees of freedom.

use statrs::distribution::{ChiSquared, ContinuousCDF};

use super::NavVariant;
use super::trial::{AXES, TrialMetrics};

/// An interval.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct Band {
    pub low: f64,
    pub high: f64,
}

impl Band {
    /// The 95 % band of the mean of `trials` independent χ²(`dof`) values.
    pub fn chi2_mean_95(dof: u32, trials: u32) -> Band {
        let m = f64::from(trials.max(1));
        let c = ChiSquared::new(f64::from(dof) * m).expect("dof > 0");
        Band { low: c.inverse_cdf(0.025) / m, high: c.inverse_cdf(0.975) / m }
    }

    pub fn contains(&self, x: f64) -> bool {
        x >= self.low && x <= self.high
    }
}

/// One error axis over the trials.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct AxisSummary {
    /// `position_north_m`, …, `heading_deg`.
    pub key: String,
    /// Mean over the trials of the trial's RMS error.
    pub rms: f64,
    /// Mean over the trials of the trial's largest error magnitude.
    pub max: f64,
}

/// A variant's figures.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct VariantSummary {
    pub variant: String,
    pub mechanization: &'static str,
    pub imus: usize,
    pub layout: &'static str,
    pub trials: u32,
    pub axes: Vec<AxisSummary>,
    /// Mean NEES over epochs and trials: all nine, and per group of three.
    pub nees: f64,
    pub nees_position: f64,
    pub nees_velocity: f64,
    pub nees_attitude: f64,
    /// Where a consistent filter's mean NEES of 9 and of 3 states falls.
    pub nees_band: Band,
    pub nees_group_band: Band,
    /// Mean NIS over the fixes and trials (NaN without a fix) and its band
    /// (6 degrees of freedom).
    pub nis: f64,
    pub nis_band: Band,
    pub fixes_per_trial: f64,
}

fn mean(v: impl Iterator<Item = f64>) -> f64 {
    let (s, n) = v.fold((0.0, 0usize), |(s, n), x| (s + x, n + 1));
    if n == 0 { f64::NAN } else { s / n as f64 }
}

impl VariantSummary {
    pub fn of(v: &NavVariant, trials: &[TrialMetrics]) -> Self {
        let m = trials.len() as u32;
        let axes = AXES
            .iter()
            .enumerate()
            .map(|(i, (a, u))| AxisSummary {
                key: format!("{a}_{u}"),
                rms: mean(trials.iter().map(|t| t.rms[i])),
                max: mean(trials.iter().map(|t| t.max[i])),
            })
            .collect();
        let nees = |k: usize| mean(trials.iter().map(|t| t.nees[k]));
        let fixes: u64 = trials.iter().map(|t| t.fixes).sum();
        // The NIS mean weighs each fix alike.
        let nis_sum: f64 = trials.iter().filter(|t| t.fixes > 0).map(|t| t.nis * t.fixes as f64).sum();
        VariantSummary {
            variant: v.name.clone(),
            mechanization: v.mechanization.name(),
            imus: v.imus,
            layout: v.layout.name(),
            trials: m,
            axes,
            nees: nees(3),
            nees_position: nees(0),
            nees_velocity: nees(1),
            nees_attitude: nees(2),
            nees_band: Band::chi2_mean_95(9, m),
            nees_group_band: Band::chi2_mean_95(3, m),
            nis: if fixes > 0 { nis_sum / fixes as f64 } else { f64::NAN },
            nis_band: Band::chi2_mean_95(6, m),
            fixes_per_trial: fixes as f64 / f64::from(m.max(1)),
        }
    }

    pub fn axis(&self, key: &str) -> Option<&AxisSummary> {
        self.axes.iter().find(|a| a.key == key)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::experiments::navigation::ArrayLayout;
    use navigation::MechanizationKind;

    #[test]
    fn the_band_of_one_trial_is_the_chi2_quantiles_and_narrows_with_more() {
        let b = Band::chi2_mean_95(9, 1);
        // Tables: χ²_0.025(9) = 2.700, χ²_0.975(9) = 19.023.
        assert!((b.low - 2.700).abs() < 1e-3 && (b.high - 19.023).abs() < 1e-3, "{b:?}");
        let b20 = Band::chi2_mean_95(9, 20);
        assert!(b20.low > b.low && b20.high < b.high && b20.contains(9.0));
    }

    #[test]
    fn a_summary_averages_the_trials() {
        let v = NavVariant {
            name: "single_1".into(),
            mechanization: MechanizationKind::Single,
            imus: 1,
            layout: ArrayLayout::Aligned,
        };
        let t = |x: f64, fixes: u64| TrialMetrics {
            rms: [x; 9],
            max: [2.0 * x; 9],
            nees: [3.0, 3.0, 3.0, 9.0],
            nis: x,
            fixes,
            epochs: 10,
        };
        let s = VariantSummary::of(&v, &[t(1.0, 1), t(3.0, 3)]);
        assert_eq!(s.axis("heading_deg").unwrap().rms, 2.0);
        assert_eq!(s.axis("position_north_m").unwrap().max, 4.0);
        assert_eq!(s.nis, 2.5);
        assert_eq!(s.nees, 9.0);
        assert_eq!(s.fixes_per_trial, 2.0);
    }
}
