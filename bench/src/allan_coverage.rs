//! `bench allan-coverage`: how often the intervals of `testbed allan` hold
//! the values an emulation was given.

use std::path::{Path, PathBuf};
use std::sync::Mutex;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::time::Instant;

use analysis::allan::{AllanCurve, IdentifyOptions, Term, identify};
use cosim::Experiment;
use serde::Serialize;
use testbed::commands::CommandError;
use testbed::commands::allan::{AllanArgs, analyse};
use testbed::commands::run::{RunOptions, run_emulation_scenario};
use testbed::output::Report;
use testbed::report::GivenAxis;
use testbed::report::allan::{AllanReport, ParamIntervals, PerTerm};
use testbed::scenario::Scenario;

/// One term of one axis over the runs of `bench allan-coverage`.
#[derive(Debug, Clone, Serialize)]
pub struct TermCoverage {
    pub column: String,
    pub term: &'static str,
    /// What the emulation was given (0 for a term it has not).
    pub given: f64,
    /// The value the recording holds where it differs from `given`: the
    /// white noise with the converter's rounding (`LSB²/12` per sample, a
    /// white noise by another name).
    pub recorded: Option<f64>,
    /// Runs in which the fit keeps the term.
    pub kept: usize,
    pub at: Vec<WidthCoverage>,
}

/// Coverage at one interval width.
#[derive(Debug, Clone, Serialize)]
pub struct WidthCoverage {
    pub sigmas: f64,
    /// Runs whose interval holds `given`.
    pub covered: usize,
    /// Of the `kept` runs, those whose interval holds `given`.
    pub kept_covered: usize,
    /// Of the runs that leave the term out, those whose upper bound lies at
    /// or above `given`.
    pub left_out_upper_above: usize,
    /// Runs whose interval holds `recorded`, when there is one.
    pub covered_recorded: Option<usize>,
}

/// How close the point estimates of one axis come, over the runs.
#[derive(Debug, Clone, Serialize)]
pub struct AxisSpread {
    pub column: String,
    /// `N/given − 1`: median, and the 95th percentile and largest of its
    /// magnitude.
    pub white_noise_rel_err: [f64; 3],
    /// The same against the recorded white level.
    pub white_noise_rel_err_recorded: Option<[f64; 3]>,
    /// Runs that identify the bias instability, and, over those, σ/given
    /// and T/given: smallest, 5 %, median, 95 %, largest.
    pub bias_instability_found: usize,
    pub bias_instability_ratio: Option<[f64; 5]>,
    pub hold_time_ratio: Option<[f64; 5]>,
    /// Runs that identify the random walk.
    pub random_walk_found: usize,
}

/// One column of one run, as identified at each width.
#[derive(Debug, Clone, Serialize)]
pub struct CoverageRun {
    pub seed: u64,
    pub column: String,
    pub params: testbed::report::allan::Params,
    /// Per width, as `sigmas`: the intervals.
    pub intervals: Vec<ParamIntervals>,
}

/// `bench allan-coverage`: how often the intervals of `testbed
/// allan` hold the values an emulation was given.
#[derive(Debug, Clone, Serialize)]
pub struct AllanCoverage {
    pub scenario: String,
    pub runs: usize,
    pub first_seed: u64,
    pub jobs: usize,
    pub sigmas: Vec<f64>,
    /// The earlier fit, the taus taken as independent (for comparison).
    pub independent_taus: bool,
    pub wall_s: f64,
    /// `analysis::allan::identify` alone, mean per column (the wider
    /// widths' fits, which read no file).
    pub identify_s_per_column: f64,
    pub terms: Vec<TermCoverage>,
    pub axes: Vec<AxisSpread>,
    pub per_run: Vec<CoverageRun>,
}

/// Two-sided coverage of a normal interval at `k` sigma, percent.
fn nominal(k: f64) -> f64 {
    // erf by Abramowitz & Stegun 7.1.26 (|error| < 1.5e-7).
    let x = k / std::f64::consts::SQRT_2;
    let t = 1.0 / (1.0 + 0.327_591_1 * x);
    let poly =
        t * (0.254_829_592 + t * (-0.284_496_736 + t * (1.421_413_741 + t * (-1.453_152_027 + t * 1.061_405_429))));
    100.0 * (1.0 - poly * (-x * x).exp())
}

impl Report for AllanCoverage {
    fn table(&self) -> String {
        let pct = |a: usize, b: usize| {
            if b == 0 { "—".to_string() } else { format!("{:.0} % ({a}/{b})", 100.0 * a as f64 / b as f64) }
        };
        let mut out = format!(
            "{}{}: {} runs, seeds {}–{}, {} jobs, {:.0} s ({:.2} s per column for identify)\n\n",
            self.scenario,
            if self.independent_taus { " (--independent-taus)" } else { "" },
            self.runs,
            self.first_seed,
            self.first_seed + self.runs as u64 - 1,
            self.jobs,
            self.wall_s,
            self.identify_s_per_column
        );
        out.push_str("Coverage of the given value (kept: runs that identify the term; left out: runs whose upper bound ≥ given)\n\n");
        let mut header = "| column | term | given | kept |".to_string();
        let mut rule = "| --- | --- | --- | --- |".to_string();
        for k in &self.sigmas {
            header.push_str(&format!(" {k}σ ({:.1} %) | {k}σ kept | {k}σ left out: upper ≥ given |", nominal(*k)));
            rule.push_str(" --- | --- | --- |");
        }
        out.push_str(&format!("{header}\n{rule}\n"));
        for t in &self.terms {
            let mut line = format!("| {} | {} | {:.3e} | {} |", t.column, t.term, t.given, pct(t.kept, self.runs));
            for w in &t.at {
                line.push_str(&format!(
                    " {} | {} | {} |",
                    pct(w.covered, self.runs),
                    pct(w.kept_covered, t.kept),
                    pct(w.left_out_upper_above, self.runs - t.kept)
                ));
            }
            out.push_str(&line);
            out.push('\n');
        }
        let recorded: Vec<&TermCoverage> = self.terms.iter().filter(|t| t.recorded.is_some()).collect();
        if !recorded.is_empty() {
            out.push_str("\nWhite noise against the recorded level, √(N² + LSB²/(12·f)) (the converter's rounding is white noise too):\n\n");
            for t in recorded {
                let cells: Vec<String> = t
                    .at
                    .iter()
                    .map(|w| format!("{}σ {}", w.sigmas, w.covered_recorded.map_or("—".into(), |c| pct(c, self.runs))))
                    .collect();
                out.push_str(&format!(
                    "- {}: {:.5e} → {}\n",
                    t.column,
                    t.recorded.unwrap_or(f64::NAN),
                    cells.join(", ")
                ));
            }
        }
        out.push_str("\nPoint estimates\n\n| column | N/given − 1: median, 95 % |·|, max |·| | vs recorded | σ_BI found | σ_BI/given: min, 5 %, 50 %, 95 %, max | T/given: same | K found |\n| --- | --- | --- | --- | --- | --- | --- |\n");
        let five = |v: &Option<[f64; 5]>| {
            v.map_or("—".to_string(), |v| v.iter().map(|x| format!("{x:.2}")).collect::<Vec<_>>().join(", "))
        };
        let three = |v: &[f64; 3]| format!("{:+.1e}, {:.1e}, {:.1e}", v[0], v[1], v[2]);
        for a in &self.axes {
            out.push_str(&format!(
                "| {} | {} | {} | {} | {} | {} | {} |\n",
                a.column,
                three(&a.white_noise_rel_err),
                a.white_noise_rel_err_recorded.as_ref().map_or("—".to_string(), three),
                pct(a.bias_instability_found, self.runs),
                five(&a.bias_instability_ratio),
                five(&a.hold_time_ratio),
                pct(a.random_walk_found, self.runs)
            ));
        }
        out
    }
}

/// One column of one coverage run: its report (at the first width) and
/// its intervals at every width.
type ColumnResult = (AllanReport, Vec<ParamIntervals>);

/// The `q`-quantile of sorted `v` (nearest rank).
fn quantile(v: &[f64], q: f64) -> f64 {
    v[((v.len() - 1) as f64 * q).round() as usize]
}

/// Emulates `runs` recordings of the imu_emulation `scenario` with seeds
/// `first_seed …`, on `jobs` threads, each through `testbed run` and
/// `testbed allan` (the CSV written and read back, as a user would), and
/// counts, per axis and term, how often the interval at each of `sigmas`
/// holds the given value.
pub fn allan_coverage(
    scenario_path: &Path,
    runs: usize,
    first_seed: u64,
    jobs: usize,
    sigmas: &[f64],
    independent_taus: bool,
) -> Result<AllanCoverage, CommandError> {
    let scenario = testbed::scenario::load(scenario_path)?;
    let Experiment::ImuEmulation(e) = &scenario.experiment else {
        return Err(CommandError::Usage(format!("{}: not an imu_emulation scenario", scenario_path.display())));
    };
    let (gyro_lsb, accel_lsb) = (e.imu.config.errors.gyro.quantization_lsb, e.imu.config.errors.accel.quantization_lsb);
    let rate_hz = 1.0 / e.imu.config.sample_period_s;
    let columns: Vec<String> = cosim::experiments::emulation::COLUMNS[1..].iter().map(|c| c.to_string()).collect();
    let study = Study {
        scenario: &scenario,
        columns: &columns,
        sigmas,
        independent_taus,
        root: std::env::temp_dir().join(format!("testbed-allan-coverage-{}", std::process::id())),
        identify_time: Mutex::new((0.0, 0)),
    };
    let start = Instant::now();
    let results = study.run_all(runs, first_seed, jobs)?;
    let (identify_total, identify_count) = study.identify_time.into_inner().expect("no panics");
    let mut terms = Vec::new();
    let mut axes = Vec::new();
    for column in &columns {
        let of_column: Vec<&ColumnResult> =
            results.iter().flat_map(|(_, r)| r.iter().filter(|(rep, _)| rep.column == *column)).collect();
        let Some(given) = of_column.first().and_then(|(r, _)| r.given.clone()) else { continue };
        let lsb = if column.starts_with("gyro_") { gyro_lsb.to_degrees() } else { accel_lsb };
        let recorded_white = (given.white_noise.powi(2) + lsb * lsb / (12.0 * rate_hz)).sqrt();
        let recorded = (lsb > 0.0).then_some(recorded_white);
        for t in Term::ALL {
            terms.push(term_coverage(column, &of_column, &given, t, recorded, sigmas));
        }
        axes.push(axis_spread(column, &of_column, &given, recorded));
    }
    let per_run = results
        .iter()
        .flat_map(|(seed, r)| {
            r.iter().map(move |(rep, widths)| CoverageRun {
                seed: *seed,
                column: rep.column.clone(),
                params: rep.params.clone(),
                intervals: widths.clone(),
            })
        })
        .collect();
    Ok(AllanCoverage {
        scenario: scenario.name.clone(),
        runs,
        first_seed,
        jobs: jobs.max(1),
        sigmas: sigmas.to_vec(),
        independent_taus,
        wall_s: start.elapsed().as_secs_f64(),
        identify_s_per_column: if identify_count > 0 { identify_total / identify_count as f64 } else { f64::NAN },
        terms,
        axes,
        per_run,
    })
}

/// What every run of a coverage study shares.
struct Study<'a> {
    scenario: &'a Scenario,
    columns: &'a [String],
    sigmas: &'a [f64],
    independent_taus: bool,
    /// The runs' folders go under it, each removed once analysed.
    root: PathBuf,
    /// Time in `identify` at the wider widths, and how many fits.
    identify_time: Mutex<(f64, usize)>,
}

impl Study<'_> {
    /// Runs seeds `first_seed …` on `jobs` threads, a progress bar on
    /// stderr; the results in the seeds' order, or the first failure.
    fn run_all(
        &self,
        runs: usize,
        first_seed: u64,
        jobs: usize,
    ) -> Result<Vec<(u64, Vec<ColumnResult>)>, CommandError> {
        let next = AtomicUsize::new(0);
        let results: Mutex<Vec<(u64, Vec<ColumnResult>)>> = Mutex::new(Vec::new());
        let failure: Mutex<Option<CommandError>> = Mutex::new(None);
        let bar = testbed::progress::bar(runs as u64, "coverage", false);
        std::thread::scope(|scope| {
            for _ in 0..jobs.max(1) {
                scope.spawn(|| {
                    loop {
                        let k = next.fetch_add(1, Ordering::Relaxed);
                        if k >= runs || failure.lock().expect("no panics").is_some() {
                            return;
                        }
                        let seed = first_seed + k as u64;
                        match self.run_one(seed) {
                            Ok(r) => results.lock().expect("no panics").push((seed, r)),
                            Err(e) => {
                                *failure.lock().expect("no panics") = Some(e);
                                return;
                            }
                        }
                        bar.inc(1);
                    }
                });
            }
        });
        bar.finish_and_clear();
        let _ = std::fs::remove_dir_all(&self.root);
        if let Some(e) = failure.into_inner().expect("no panics") {
            return Err(e);
        }
        let mut results = results.into_inner().expect("no panics");
        results.sort_by_key(|(seed, _)| *seed);
        Ok(results)
    }

    /// One recording of `seed` through `testbed run` and `testbed allan`,
    /// each column identified at every width.
    fn run_one(&self, seed: u64) -> Result<Vec<ColumnResult>, CommandError> {
        let out = self.root.join(seed.to_string());
        let opts = RunOptions { out: out.clone(), seed: Some(seed), overwrite: true, ..RunOptions::default() };
        run_emulation_scenario(self.scenario, &opts)?;
        let mut args = AllanArgs::new(out.join(&self.scenario.name), self.columns.to_vec());
        args.interval_sigmas = self.sigmas[0];
        args.independent_taus = self.independent_taus;
        let analysed = analyse(&args);
        let _ = std::fs::remove_dir_all(&out);
        let mut column_results = Vec::new();
        for (report, _) in analysed? {
            let widths = self.widths(&report);
            column_results.push((report, widths));
        }
        Ok(column_results)
    }

    /// The intervals of `report` at every width: its own at the first, a
    /// fit of its curve at each other.
    fn widths(&self, report: &AllanReport) -> Vec<ParamIntervals> {
        let curve = AllanCurve {
            rate_hz: report.rate_hz,
            n_samples: report.n_samples,
            m: report.taus_s.iter().map(|t| (t * report.rate_hz).round() as usize).collect(),
            taus_s: report.taus_s.clone(),
            adev: report.adev.clone(),
            adev_err: report.adev_err.clone(),
        };
        let mut widths = vec![report.params_interval.clone()];
        for &k in &self.sigmas[1..] {
            let t0 = Instant::now();
            let id = identify(
                &curve,
                &IdentifyOptions {
                    interval_sigmas: k,
                    correlated_taus: !self.independent_taus,
                    ..IdentifyOptions::default()
                },
            );
            let mut time = self.identify_time.lock().expect("no panics");
            time.0 += t0.elapsed().as_secs_f64();
            time.1 += 1;
            widths.push(ParamIntervals { sigmas: k, terms: PerTerm::of(|t| id.interval(t)) });
        }
        widths
    }
}

/// A term's interval.
fn interval_of(p: &PerTerm<[f64; 2]>, t: Term) -> Option<[f64; 2]> {
    match t {
        Term::Quantization => p.quantization,
        Term::WhiteNoise => p.white_noise,
        Term::BiasInstability => p.bias_instability,
        Term::RandomWalk => p.random_walk,
        Term::RateRamp => p.rate_ramp,
    }
}

/// A term's point estimate, `None` where the fit left it out.
fn value_of(r: &AllanReport, t: Term) -> Option<f64> {
    match t {
        Term::Quantization => r.params.quantization,
        Term::WhiteNoise => r.params.white_noise,
        Term::BiasInstability => r.params.bias_instability,
        Term::RandomWalk => r.params.random_walk,
        Term::RateRamp => r.params.rate_ramp,
    }
}

/// How often the runs of one column hold the given value of term `t` (and
/// the white noise's `recorded` level, where the converter rounds) at each
/// width.
fn term_coverage(
    column: &str,
    of_column: &[&ColumnResult],
    given: &GivenAxis,
    t: Term,
    recorded: Option<f64>,
    sigmas: &[f64],
) -> TermCoverage {
    let g = match t {
        Term::WhiteNoise => given.white_noise,
        Term::BiasInstability => given.bias_instability.unwrap_or(0.0),
        Term::RandomWalk => given.random_walk,
        Term::Quantization | Term::RateRamp => 0.0,
    };
    let recorded = recorded.filter(|_| t == Term::WhiteNoise);
    let kept = of_column.iter().filter(|(r, _)| value_of(r, t).is_some()).count();
    let at = sigmas
        .iter()
        .enumerate()
        .map(|(w, &k)| {
            let (mut covered, mut kept_covered, mut upper_above, mut covered_recorded) = (0, 0, 0, 0);
            for (r, widths) in of_column {
                let Some([lo, hi]) = interval_of(&widths[w].terms, t) else { continue };
                let inside = lo <= g && g <= hi;
                covered += usize::from(inside);
                if value_of(r, t).is_some() {
                    kept_covered += usize::from(inside);
                } else {
                    upper_above += usize::from(hi >= g);
                }
                if let Some(v) = recorded {
                    covered_recorded += usize::from(lo <= v && v <= hi);
                }
            }
            WidthCoverage {
                sigmas: k,
                covered,
                kept_covered,
                left_out_upper_above: upper_above,
                covered_recorded: recorded.map(|_| covered_recorded),
            }
        })
        .collect();
    TermCoverage { column: column.to_string(), term: t.name(), given: g, recorded, kept, at }
}

/// How close the point estimates of one column come to the given values
/// (and the white noise to its `recorded` level, where the converter
/// rounds), over the runs.
fn axis_spread(column: &str, of_column: &[&ColumnResult], given: &GivenAxis, recorded: Option<f64>) -> AxisSpread {
    let spread3 = |reference: f64| {
        let mut e: Vec<f64> =
            of_column.iter().filter_map(|(r, _)| r.params.white_noise.map(|n| n / reference - 1.0)).collect();
        e.sort_by(f64::total_cmp);
        let mut a: Vec<f64> = e.iter().map(|x| x.abs()).collect();
        a.sort_by(f64::total_cmp);
        (!e.is_empty()).then(|| [quantile(&e, 0.5), quantile(&a, 0.95), a[a.len() - 1]])
    };
    let spread5 = |mut v: Vec<f64>| {
        v.sort_by(f64::total_cmp);
        (!v.is_empty()).then(|| [v[0], quantile(&v, 0.05), quantile(&v, 0.5), quantile(&v, 0.95), v[v.len() - 1]])
    };
    let found: Vec<&&ColumnResult> = of_column.iter().filter(|(r, _)| r.params.bias_instability.is_some()).collect();
    let bi_given = given.bias_instability.unwrap_or(f64::NAN);
    let t_given = given.bias_instability_tau_s.unwrap_or(f64::NAN);
    AxisSpread {
        column: column.to_string(),
        white_noise_rel_err: spread3(given.white_noise).unwrap_or([f64::NAN; 3]),
        white_noise_rel_err_recorded: recorded.and_then(spread3),
        bias_instability_found: found.len(),
        bias_instability_ratio: spread5(
            found.iter().filter_map(|(r, _)| r.params.bias_instability.map(|v| v / bi_given)).collect(),
        ),
        hold_time_ratio: spread5(
            found.iter().filter_map(|(r, _)| r.params.bias_instability_tau_s.map(|v| v / t_given)).collect(),
        ),
        random_walk_found: of_column.iter().filter(|(r, _)| r.params.random_walk.is_some()).count(),
    }
}
