//! What a navigation run or comparison reports: per axis the RMS and the
//! largest error against the reference, the NEES and NIS beside their 95 %
//! χ² bands, and, for a comparison, the improvement over one IMU the way
//! the redundant-IMU seed's Figs. 54–56 and Table 2 give it.

use cosim::experiments::navigation::trial::AXES;
use cosim::experiments::navigation::{AxisSummary, Band, TrialMetrics, VariantSummary};
use serde::Serialize;

use super::Recorded;
use crate::output::Report;

/// `summary.json` of one trial of one variant.
#[derive(Debug, Clone, Serialize)]
pub struct NavRunSummary {
    pub scenario: String,
    pub experiment: &'static str,
    pub variant: String,
    pub mechanization: &'static str,
    pub imus: usize,
    pub layout: &'static str,
    pub preset: &'static str,
    pub seed: u64,
    pub trial: u64,
    pub duration_s: f64,
    /// Per axis (`position_north_m` … `heading_deg`): RMS and largest
    /// error magnitude over the GPS epochs.
    pub axes: Vec<AxisSummary>,
    /// Mean NEES over the epochs: all nine states, and per group of three.
    pub nees: f64,
    pub nees_position: f64,
    pub nees_velocity: f64,
    pub nees_attitude: f64,
    /// Mean NIS over the fixes taken (null with none).
    pub nis: Option<f64>,
    pub gps_fixes: u64,
    pub imu_samples: u64,
    /// The files the samples went to (`timeseries`, `mcap`,
    /// `record_every`).
    #[serde(flatten)]
    pub recorded: Recorded,
    pub plot: String,
}

impl NavRunSummary {
    pub fn axes_of(m: &TrialMetrics) -> Vec<AxisSummary> {
        AXES.iter()
            .enumerate()
            .map(|(i, (a, u))| AxisSummary { key: format!("{a}_{u}"), rms: m.rms[i], max: m.max[i] })
            .collect()
    }
}

/// The runs of a navigation scenario.
#[derive(Debug, Clone, Serialize)]
pub struct NavRuns {
    pub scenario: String,
    pub runs: Vec<NavRunSummary>,
}

impl Report for NavRuns {
    fn table(&self) -> String {
        let mut out = format!("{}: RMS (max) error against the reference, one trial per variant\n\n", self.scenario);
        out.push_str(&format!(
            "{:<16} {:>20} {:>20} {:>20} {:>7} {:>6}\n",
            "variant", "position N/E/D m", "velocity N/E/D m/s", "roll/pitch/hdg deg", "NEES", "NIS"
        ));
        for r in &self.runs {
            let group = |g: usize| {
                let a = &r.axes[3 * g..3 * g + 3];
                format!("{:.3}/{:.3}/{:.3}", a[0].rms, a[1].rms, a[2].rms)
            };
            out.push_str(&format!(
                "{:<16} {:>20} {:>20} {:>20} {:>7.2} {:>6}\n",
                r.variant,
                group(0),
                group(1),
                group(2),
                r.nees,
                r.nis.map_or("—".to_string(), |n| format!("{n:.2}"))
            ));
        }
        for r in &self.runs {
            out.push_str(&format!("  {}: {} , {}\n", r.variant, r.recorded.file(), r.plot));
        }
        out
    }
}

/// An improvement over the baseline, 1 − variant/baseline of the mean over
/// trials, with its Monte Carlo standard error (delta method over the
/// paired trials: trial k of every variant shares its IMUs' and its GPS's
/// random streams with trial k of the baseline).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Improvement {
    pub value: f64,
    pub standard_error: f64,
}

/// The improvements of one variant over the baseline: the mean over the
/// nine axes (the seed's "average improvement", Table 2) and over each
/// group of three (Figs. 54–56), of the RMS and of the maximum errors.
#[derive(Debug, Clone, Serialize)]
pub struct Improvements {
    pub average_rms: Improvement,
    pub average_max: Improvement,
    pub position_rms: Improvement,
    pub position_max: Improvement,
    pub velocity_rms: Improvement,
    pub velocity_max: Improvement,
    pub orientation_rms: Improvement,
    pub orientation_max: Improvement,
    /// Per axis, in the order of `axes`.
    pub per_axis_rms: Vec<f64>,
}

/// The axes a group mean covers.
const ALL: std::ops::Range<usize> = 0..9;
const POSITION: std::ops::Range<usize> = 0..3;
const VELOCITY: std::ops::Range<usize> = 3..6;
const ORIENTATION: std::ops::Range<usize> = 6..9;

fn mean(v: &[f64]) -> f64 {
    v.iter().sum::<f64>() / v.len().max(1) as f64
}

/// 1 − mean over `axes` of r_i, r_i = ⟨v_i⟩/⟨b_i⟩, and its standard error:
/// each trial's linearised contribution d_k = mean_i (v_ki − r_i b_ki)/⟨b_i⟩.
fn improvement(
    variant: &[TrialMetrics],
    baseline: &[TrialMetrics],
    axes: std::ops::Range<usize>,
    pick: fn(&TrialMetrics) -> &[f64; 9],
) -> Improvement {
    let m = variant.len().min(baseline.len());
    let (v, b) = (&variant[..m], &baseline[..m]);
    let col = |t: &[TrialMetrics], i: usize| t.iter().map(|x| pick(x)[i]).collect::<Vec<_>>();
    let ratios: Vec<(usize, f64, f64)> = axes
        .map(|i| {
            let mb = mean(&col(b, i));
            (i, mean(&col(v, i)) / mb, mb)
        })
        .collect();
    let value = 1.0 - ratios.iter().map(|r| r.1).sum::<f64>() / ratios.len() as f64;
    let d: Vec<f64> = (0..m)
        .map(|k| {
            ratios.iter().map(|&(i, r, mb)| (pick(&v[k])[i] - r * pick(&b[k])[i]) / mb).sum::<f64>()
                / ratios.len() as f64
        })
        .collect();
    let dm = mean(&d);
    let var = if m > 1 { d.iter().map(|x| (x - dm).powi(2)).sum::<f64>() / (m - 1) as f64 } else { f64::NAN };
    Improvement { value, standard_error: (var / m as f64).sqrt() }
}

impl Improvements {
    pub fn of(variant: &[TrialMetrics], baseline: &[TrialMetrics]) -> Self {
        fn rms(t: &TrialMetrics) -> &[f64; 9] {
            &t.rms
        }
        fn max(t: &TrialMetrics) -> &[f64; 9] {
            &t.max
        }
        Improvements {
            average_rms: improvement(variant, baseline, ALL, rms),
            average_max: improvement(variant, baseline, ALL, max),
            position_rms: improvement(variant, baseline, POSITION, rms),
            position_max: improvement(variant, baseline, POSITION, max),
            velocity_rms: improvement(variant, baseline, VELOCITY, rms),
            velocity_max: improvement(variant, baseline, VELOCITY, max),
            orientation_rms: improvement(variant, baseline, ORIENTATION, rms),
            orientation_max: improvement(variant, baseline, ORIENTATION, max),
            per_axis_rms: ALL.map(|i| improvement(variant, baseline, i..i + 1, rms).value).collect(),
        }
    }
}

/// The seed's average RMS improvement of four MT-i on a tetrahedron over
/// one (redundant-IMU seed Table 2: the mean of its nine per-axis figures).
pub fn seed_average_rms_improvement(mechanization: &str, imus: usize) -> Option<f64> {
    match (mechanization, imus) {
        ("synthetic", 4) => Some(0.30),
        ("extended", 4) => Some(0.46),
        _ => None,
    }
}

/// One variant of a comparison.
#[derive(Debug, Clone, Serialize)]
pub struct NavCompareRow {
    #[serde(flatten)]
    pub summary: VariantSummary,
    /// Over the baseline; null for the baseline itself.
    pub improvement: Option<Improvements>,
    /// The seed's figure for this configuration, where it gives one.
    pub seed_average_rms_improvement: Option<f64>,
    /// Each trial's RMS error per axis, for paired comparisons.
    pub rms_per_trial: Vec<[f64; 9]>,
}

impl NavCompareRow {
    /// Whether the mean NEES of all nine states is in its 95 % band.
    pub fn nees_consistent(&self) -> bool {
        self.summary.nees_band.contains(self.summary.nees)
    }
}

/// `testbed compare` on a navigation scenario.
#[derive(Debug, Clone, Serialize)]
pub struct NavCompareReport {
    pub scenario: String,
    pub experiment: &'static str,
    pub preset: &'static str,
    pub seed: u64,
    pub trials: u32,
    pub baseline: String,
    pub rows: Vec<NavCompareRow>,
    /// The comparison's JSON and plot.
    pub report: String,
    pub plot: String,
}

impl NavCompareReport {
    pub fn row(&self, variant: &str) -> Option<&NavCompareRow> {
        self.rows.iter().find(|r| r.summary.variant == variant)
    }
}

fn pct(i: &Improvement) -> String {
    format!("{:+.0}±{:.0}", 100.0 * i.value, 100.0 * i.standard_error)
}

fn band(x: f64, b: &Band) -> String {
    if x.is_nan() {
        return "—".into();
    }
    format!("{x:.2}{}", if b.contains(x) { "" } else { "!" })
}

impl Report for NavCompareReport {
    fn table(&self) -> String {
        let mut out = format!(
            "{}: GPS/INS on {} IMUs, mean of {} trial(s), seed {}; improvement over `{}` in % (± Monte Carlo standard error), as the seed's Figs. 54–56\n\n",
            self.scenario, self.preset, self.trials, self.seed, self.baseline
        );
        out.push_str(&format!(
            "{:<16} {:<9} {:>4} {:<11} {:>8} {:>8} {:>8} {:>8} {:>8} {:>8} {:>8} {:>8} {:>5} {:>7} {:>6}\n",
            "variant",
            "mech",
            "imus",
            "layout",
            "avg rms",
            "avg max",
            "pos rms",
            "pos max",
            "vel rms",
            "vel max",
            "att rms",
            "att max",
            "seed",
            "NEES",
            "NIS"
        ));
        for r in &self.rows {
            let s = &r.summary;
            let cells: Vec<String> = match &r.improvement {
                Some(i) => [
                    &i.average_rms,
                    &i.average_max,
                    &i.position_rms,
                    &i.position_max,
                    &i.velocity_rms,
                    &i.velocity_max,
                    &i.orientation_rms,
                    &i.orientation_max,
                ]
                .into_iter()
                .map(pct)
                .collect(),
                None => vec!["—".to_string(); 8],
            };
            out.push_str(&format!(
                "{:<16} {:<9} {:>4} {:<11} {} {:>5} {:>7} {:>6}\n",
                s.variant,
                s.mechanization,
                s.imus,
                s.layout,
                cells.iter().map(|c| format!("{c:>8}")).collect::<Vec<_>>().join(" "),
                r.seed_average_rms_improvement.map_or("—".to_string(), |x| format!("{:+.0}", 100.0 * x)),
                band(s.nees, &s.nees_band),
                band(s.nis, &s.nis_band),
            ));
        }
        if let Some(b) = self.rows.first() {
            let s = &b.summary;
            out.push_str(&format!(
                "\n95 % χ² bands of the mean over {} trial(s): NEES (9 states) [{:.2}, {:.2}], NIS (6) [{:.2}, {:.2}]; `!` marks a mean outside.\n",
                s.trials, s.nees_band.low, s.nees_band.high, s.nis_band.low, s.nis_band.high
            ));
        }
        out.push_str(&format!("\n{:<16} {}\n", "baseline RMS", "per axis"));
        if let Some(b) = self.row(&self.baseline) {
            let cells: Vec<String> = b.summary.axes.iter().map(|a| format!("{} {:.4}", a.key, a.rms)).collect();
            out.push_str(&format!("  {}\n", cells.join(", ")));
        }
        out.push_str(&format!("\n{}\n{}\n", self.report, self.plot));
        out
    }
}
