//! `testbed fdi-monte-carlo`: the parity-space detector's false alarms,
//! detections and isolations on a layout, by Monte Carlo
//! (`analysis::fdi`), beside the closed form (Eq. 29–32), an independent
//! Monte Carlo of the textbook case, and the redundant-IMU paper's own
//! field results (§4.5) as references.

use analysis::fdi::{self, MonteCarlo, MonteCarloOptions, Rate};
use controllers::redundancy::Layout;
use serde::Serialize;

use super::CommandError;
use crate::output::Report;

/// What `testbed fdi-monte-carlo` is asked.
#[derive(Debug, Clone)]
pub struct FdiArgs {
    pub layout: Layout,
    pub sigma: f64,
    pub pfa: f64,
    pub bias_sigmas: Vec<f64>,
    pub trials: u64,
    pub seed: u64,
}

/// The independent Monte Carlo numbers.md quotes for six single-axis gyros
/// on the dodecahedron at P_FA = 1e-3: (bias σ, P(detect), P(correct
/// isolation | detect)).
pub const TEXTBOOK_DODECAHEDRON_PFA_1E3: [(f64, f64, f64); 5] =
    [(3.0, 0.058, 0.79), (5.0, 0.41, 0.93), (6.0, 0.68, 0.97), (8.0, 0.967, 0.994), (10.0, 0.9995, 0.9996)];

/// One row of the paper's field test (§4.5, Fig. 29–34): 12 MT-i gyro axes
/// against an LN200, "true" faults beyond 3.5σ, percentages of all samples.
#[derive(Debug, Clone, Copy, Serialize)]
pub struct PaperFieldRow {
    pub threshold: &'static str,
    pub correct_fault_free_pct: f64,
    pub detected_pct: f64,
    pub false_alarm_pct: f64,
    pub missed_pct: f64,
    pub correct_isolation_pct: f64,
}

pub const PAPER_FIELD: [PaperFieldRow; 2] = [
    PaperFieldRow {
        threshold: "T(P_FA = 5 %) = 0.0155 rad²/s²",
        correct_fault_free_pct: 95.4,
        detected_pct: 1.0,
        false_alarm_pct: 0.4,
        missed_pct: 3.2,
        correct_isolation_pct: 74.4,
    },
    PaperFieldRow {
        threshold: "T(P_FA = 1 %) = 0.0198 rad²/s²",
        correct_fault_free_pct: 95.8,
        detected_pct: 0.1,
        false_alarm_pct: 0.01,
        missed_pct: 4.1,
        correct_isolation_pct: 89.9,
    },
];

/// A reference beside a simulated row.
#[derive(Debug, Clone, Copy, Serialize)]
pub struct TextbookRow {
    pub bias_sigmas: f64,
    pub detection: f64,
    pub correct_isolation: f64,
}

#[derive(Debug, Clone, Serialize)]
pub struct FdiReport {
    pub layout: String,
    pub trials_per_bias: u64,
    #[serde(flatten)]
    pub monte_carlo: MonteCarlo,
    /// The independent Monte Carlo of the same case, when this is it
    /// (dodecahedron, P_FA = 1e-3).
    pub textbook: Vec<TextbookRow>,
    /// The paper's field results: a reference, not a target (real MEMS
    /// noise is coloured, its "true" faults are 3.5σ outliers, and its
    /// percentages are of all samples).
    pub paper_field: Vec<PaperFieldRow>,
}

pub fn fdi_monte_carlo(args: &FdiArgs) -> Result<FdiReport, CommandError> {
    if !(1..=100_000_000).contains(&args.trials) {
        return Err(CommandError::Usage(format!("--trials {}: allowed 1 ..= 100000000", args.trials)));
    }
    if args.bias_sigmas.is_empty() {
        return Err(CommandError::Usage("--bias-sigmas: give at least one bias, e.g. 0,3,5".into()));
    }
    let geometry = args.layout.geometry().map_err(|e| CommandError::Usage(format!("--layout: {e}")))?;
    if !geometry.can_detect() {
        return Err(CommandError::Usage(format!(
            "--layout {}: {} axes cannot detect a fault on every axis; the parity test needs at least 4 axes, each \
             checked by another",
            args.layout.name(),
            geometry.len()
        )));
    }
    let opts = MonteCarloOptions {
        sigma: args.sigma,
        pfa: args.pfa,
        bias_sigmas: args.bias_sigmas.clone(),
        trials: args.trials,
        seed: args.seed,
    };
    let mc = fdi::monte_carlo(&geometry, &opts).map_err(|e| CommandError::Usage(e.to_string()))?;
    let is_textbook = args.layout == Layout::Dodecahedron && (args.pfa - 1e-3).abs() < 1e-15;
    let textbook = if is_textbook {
        TEXTBOOK_DODECAHEDRON_PFA_1E3
            .iter()
            .filter(|(b, _, _)| args.bias_sigmas.contains(b))
            .map(|&(bias_sigmas, detection, correct_isolation)| TextbookRow {
                bias_sigmas,
                detection,
                correct_isolation,
            })
            .collect()
    } else {
        Vec::new()
    };
    Ok(FdiReport {
        layout: args.layout.name(),
        trials_per_bias: args.trials,
        monte_carlo: mc,
        textbook,
        paper_field: PAPER_FIELD.to_vec(),
    })
}

fn rate(r: &Rate) -> String {
    format!("{:.5} [{:.5}, {:.5}]", r.value, r.ci_low, r.ci_high)
}

impl Report for FdiReport {
    fn table(&self) -> String {
        let mc = &self.monte_carlo;
        let mut out = format!(
            "{}: {} axes, r = {}, σ = {}, P_FA = {}: T = σ²·χ²⁻¹(1 − P_FA; {}) = {:.4}; {} trials per bias, seed {}{}\n\n",
            self.layout,
            mc.axes,
            mc.dof,
            mc.sigma,
            mc.pfa,
            mc.dof,
            mc.threshold,
            self.trials_per_bias,
            mc.seed,
            if mc.can_isolate { "" } else { "; this layout cannot isolate" }
        );
        out.push_str(&format!(
            "{:>7}  {:<17} {:<31} {:>9}  {:<31} {:<31}\n",
            "bias_σ",
            "alarm is",
            "P(alarm) [95 % CI]",
            "Eq. 31",
            "P(no alarm) [95 % CI]",
            "P(isolated right | alarm) [95 % CI]"
        ));
        for row in &mc.rows {
            let (what, alarm, quiet) = match (&row.false_alarm, &row.detection) {
                (Some(fa), _) => ("false alarm", fa, row.correct_no_fault.as_ref().expect("fault-free row")),
                (None, Some(d)) => ("detection", d, row.missed_detection.as_ref().expect("faulty row")),
                _ => unreachable!("a row is fault-free or faulty"),
            };
            let iso = row.correct_isolation.as_ref().map_or_else(|| "—".to_string(), rate);
            out.push_str(&format!(
                "{:>7}  {:<17} {:<31} {:>9.5}  {:<31} {:<31}\n",
                row.bias_sigmas,
                what,
                rate(alarm),
                row.analytic_alarm,
                rate(quiet),
                iso
            ));
        }
        if !self.textbook.is_empty() {
            out.push_str("\nindependent Monte Carlo of the same case (6 gyros, dodecahedron, P_FA = 1e-3):\n");
            out.push_str(&format!(
                "{:>7}  {:>10} {:>12}   {:>10} {:>12}\n",
                "bias_σ", "P(detect)", "ours", "P(iso|det)", "ours"
            ));
            for t in &self.textbook {
                let ours = mc.rows.iter().find(|r| r.bias_sigmas == t.bias_sigmas);
                let d = ours.and_then(|r| r.detection).map_or(f64::NAN, |r| r.value);
                let i = ours.and_then(|r| r.correct_isolation).map_or(f64::NAN, |r| r.value);
                out.push_str(&format!(
                    "{:>7}  {:>10} {:>12.4}   {:>10} {:>12.4}\n",
                    t.bias_sigmas, t.detection, d, t.correct_isolation, i
                ));
            }
        }
        out.push_str(
            "\nthe redundant-IMU paper's field test (§4.5; 4 MT-i triads, 12 gyro axes, faults = 3.5σ outliers against \
             an LN200; % of all samples; a reference, not a target):\n",
        );
        out.push_str(&format!(
            "{:<32} {:>18} {:>9} {:>12} {:>7} {:>17}\n",
            "threshold", "correct fault-free", "detected", "false alarm", "missed", "correct isolation"
        ));
        for p in &self.paper_field {
            out.push_str(&format!(
                "{:<32} {:>17}% {:>8}% {:>11}% {:>6}% {:>16}%\n",
                p.threshold,
                p.correct_fault_free_pct,
                p.detected_pct,
                p.false_alarm_pct,
                p.missed_pct,
                p.correct_isolation_pct
            ));
        }
        out
    }
}
