//! `testbed run` and `testbed compare` on a navigation scenario: one
//! recorded trial per variant, or every variant over its Monte Carlo trials
//! with the improvement over one IMU.

use std::path::{Path, PathBuf};

use cosim::Trial;
use cosim::experiments::navigation::trial::columns;
use cosim::experiments::navigation::{
    BASELINE, NavTrial, NavVariant, NavigationExperiment, VariantSummary, run_trial, run_trial_recorded,
};

use super::{CommandError, write_json};
use crate::progress;
use crate::report::navigation::{
    Improvements, NavCompareReport, NavCompareRow, NavRunSummary, NavRuns, seed_average_rms_improvement,
};
use crate::report::plot::{self, ImprovementLine, NavPanel};
use crate::scenario::Scenario;

/// The variants `--variant` names, in the order given, or all of them.
fn select<'a>(
    s: &Scenario,
    n: &'a NavigationExperiment,
    names: &[String],
) -> Result<Vec<&'a NavVariant>, CommandError> {
    super::select_named(&s.path, &n.variants, names, |v| &v.name)
}

fn no_controller(s: &Scenario, controller_fmu: &Option<PathBuf>) -> Result<(), CommandError> {
    match controller_fmu {
        Some(_) => Err(CommandError::Usage(format!(
            "{}: a navigation scenario has no balance controller; drop --controller-fmu",
            s.path.display()
        ))),
        None => Ok(()),
    }
}

fn is_nav_folder(dir: &Path) -> bool {
    let ours = |d: &Path| d.join("summary.json").is_file() || d.join("compare.json").is_file();
    ours(dir) || std::fs::read_dir(dir).map(|e| e.flatten().any(|e| ours(&e.path()))).unwrap_or(false)
}

/// `testbed run`: trial 0 of each variant into `<out>/<name>/<variant>/`.
pub fn run(s: &Scenario, n: &NavigationExperiment, opts: &super::RunOptions) -> Result<NavRuns, CommandError> {
    no_controller(s, &opts.controller_fmu)?;
    let variants = select(s, n, &opts.variants)?;
    let seed = opts.seed.unwrap_or(s.seed);
    // Each variant's folder on its own, beside `compare/`: a run and a
    // comparison of the same scenario do not displace each other.
    let root = opts.out.join(&s.name);
    for v in &variants {
        super::fresh_dir(&root.join(&v.name), opts.overwrite, is_nav_folder, "run")?;
    }
    let bar = progress::bar(variants.len() as u64, "run", opts.json);
    let results = super::parallel_map(super::jobs_or_all(opts.jobs), &variants, |v| {
        let dir = root.join(&v.name);
        std::fs::create_dir_all(&dir)
            .map_err(|e| CommandError::because(format!("cannot create {}", dir.display()), e))?;
        let csv = dir.join("timeseries.csv");
        let svg = dir.join("errors.svg");
        let trial = Trial::new(seed, opts.trial);
        let t = NavTrial { experiment: n, variant: v, trial };
        let recording = opts.recording(s, &csv);
        let recorded = super::recorded(&recording);
        let out = run_trial_recorded(&t, recording).map_err(|e| {
            CommandError::of_run(format!("variant `{}`; the recording so far is in {}", v.name, recorded.file()), e)
        })?;
        draw_errors(&svg, &format!("{} / {}", s.name, v.name), &out.trace, s.plot_window_s)?;
        let summary = summarize(s, n, v, trial, &out, recorded, &svg);
        write_json(&dir.join("summary.json"), &summary)?;
        bar.inc(1);
        Ok(summary)
    });
    bar.finish_and_clear();
    Ok(NavRuns { scenario: s.name.clone(), runs: results.into_iter().collect::<Result<_, CommandError>>()? })
}

/// `summary.json` of one navigation trial recorded to `recorded` and
/// drawn at `svg`.
fn summarize(
    s: &Scenario,
    n: &NavigationExperiment,
    v: &cosim::experiments::navigation::NavVariant,
    trial: Trial,
    out: &cosim::experiments::navigation::TrialOutcome,
    recorded: crate::report::Recorded,
    svg: &Path,
) -> NavRunSummary {
    let m = &out.metrics;
    NavRunSummary {
        scenario: s.name.clone(),
        experiment: "navigation",
        variant: v.name.clone(),
        mechanization: v.mechanization.name(),
        imus: v.imus,
        layout: v.layout.name(),
        preset: n.preset.name(),
        seed: trial.seed,
        trial: trial.index,
        duration_s: n.duration_s(),
        axes: NavRunSummary::axes_of(m),
        nees: m.nees[3],
        nees_position: m.nees[0],
        nees_velocity: m.nees[1],
        nees_attitude: m.nees[2],
        nis: m.nis.is_finite().then_some(m.nis),
        gps_fixes: m.fixes,
        imu_samples: out.imu_samples,
        recorded,
        plot: svg.display().to_string(),
    }
}

/// One trial of the variant `variant` names (or of the one variant) in
/// memory: its summary, without files, and every column of its
/// timeseries.csv.
pub fn in_memory(
    s: &Scenario,
    n: &NavigationExperiment,
    variant: Option<&str>,
    opts: &super::RunOptions,
) -> Result<(NavRunSummary, cosim::record::Trace), CommandError> {
    no_controller(s, &opts.controller_fmu)?;
    let names: Vec<String> = variant.map(|v| vec![v.to_string()]).unwrap_or_default();
    let v = super::the_one(&s.path, select(s, n, &names)?, |v| &v.name)?;
    let trial = Trial::new(opts.seed.unwrap_or(s.seed), opts.trial);
    let out = run_trial(&NavTrial { experiment: n, variant: v, trial }, None)
        .map_err(|e| CommandError::of_run(format!("variant `{}`", v.name), e))?;
    let unrecorded = crate::report::Recorded { timeseries: None, mcap: None, record_every: 1 };
    let summary = summarize(s, n, v, trial, &out, unrecorded, Path::new(""));
    Ok((summary, out.trace))
}

fn draw_errors(path: &Path, title: &str, trace: &cosim::record::Trace, window_s: f64) -> Result<(), CommandError> {
    let cols = columns();
    let t = trace.col("t_s");
    let upto = t.iter().position(|t| *t > window_s).unwrap_or(t.len());
    let take = |i: usize| trace.col(&cols[i])[..upto].to_vec();
    let panel = |g: usize, caption: &str, unit: &'static str| NavPanel {
        caption: caption.to_string(),
        unit,
        errors: [take(1 + 3 * g), take(2 + 3 * g), take(3 + 3 * g)],
        sigmas: [take(10 + 3 * g), take(11 + 3 * g), take(12 + 3 * g)],
    };
    let panels = [
        panel(0, "position error north/east/down (±σ dashed)", "m"),
        panel(1, "velocity error north/east/down (±σ dashed)", "m/s"),
        panel(2, "roll/pitch/heading error (±σ about N/E/D dashed)", "deg"),
    ];
    plot::nav_errors(path, title, &t[..upto], &panels)
        .map_err(|e| CommandError::run(format!("cannot draw {}: {e}", path.display())))
}

/// What `compare` is given, beyond the scenario.
#[derive(Debug, Clone)]
pub struct NavCompareOptions {
    pub trials: Option<u32>,
    pub variants: Vec<String>,
    pub seed: Option<u64>,
    pub json: bool,
    pub jobs: Option<usize>,
    /// The comparison lands in `<out>/<scenario name>/`.
    pub out: PathBuf,
    pub overwrite: bool,
    /// Counts the trials done.
    pub ticks: progress::Ticks,
}

/// `testbed compare`: every selected variant (the baseline always) over the
/// trials, in parallel; `<out>/<name>/compare/compare.json` and
/// `improvement.svg` written.
pub fn compare(
    s: &Scenario,
    n: &NavigationExperiment,
    opts: &NavCompareOptions,
) -> Result<NavCompareReport, CommandError> {
    let trials = opts.trials.unwrap_or(n.trials);
    if !(1..=100_000).contains(&trials) {
        return Err(CommandError::Usage(format!("--trials {trials} is out of range; allowed: 1 ..= 100000")));
    }
    let mut variants = select(s, n, &opts.variants)?;
    if !variants.iter().any(|v| v.name == BASELINE) {
        variants.insert(0, n.variant(BASELINE).expect("the resolver adds the baseline"));
    }
    let seed = opts.seed.unwrap_or(s.seed);
    let dir = opts.out.join(&s.name).join("compare");
    super::fresh_dir(&dir, opts.overwrite, is_nav_folder, "comparison")?;
    // The reference is sampled once, before the threads share it.
    n.samples().map_err(|e| CommandError::because("the reference trajectory".to_string(), e))?;
    let tasks: Vec<(usize, u64)> =
        (0..variants.len()).flat_map(|vi| (0..u64::from(trials)).map(move |k| (vi, k))).collect();
    let bar = progress::counted(tasks.len() as u64, "compare", opts.json, &opts.ticks);
    // Each (variant, trial) from its own streams: the report is the same
    // whatever the number of threads.
    let results = super::parallel_map(super::jobs_or_all(opts.jobs), &tasks, |&(vi, k)| {
        let v = variants[vi];
        let t = NavTrial { experiment: n, variant: v, trial: Trial::new(seed, k) };
        let r = run_trial(&t, None)
            .map(|o| o.metrics)
            .map_err(|e| CommandError::of_run(format!("variant `{}`, trial {k}", v.name), e));
        bar.inc(1);
        r
    });
    bar.finish_and_clear();
    let mut results = results.into_iter();
    let mut per_variant = Vec::with_capacity(variants.len());
    for _ in &variants {
        per_variant.push((0..trials).map(|_| results.next().expect("one per task")).collect::<Result<Vec<_>, _>>()?);
    }
    let base = variants.iter().position(|v| v.name == BASELINE).expect("inserted above");
    let rows: Vec<NavCompareRow> = variants
        .iter()
        .zip(&per_variant)
        .enumerate()
        .map(|(i, (v, m))| NavCompareRow {
            summary: VariantSummary::of(v, m),
            improvement: (i != base).then(|| Improvements::of(m, &per_variant[base])),
            seed_average_rms_improvement: seed_average_rms_improvement(v.mechanization.name(), v.imus),
            rms_per_trial: m.iter().map(|t| t.rms).collect(),
        })
        .collect();
    let json = dir.join("compare.json");
    let svg = dir.join("improvement.svg");
    let report = NavCompareReport {
        scenario: s.name.clone(),
        experiment: "navigation",
        preset: n.preset.name(),
        seed,
        trials,
        baseline: BASELINE.to_string(),
        rows,
        report: json.display().to_string(),
        plot: svg.display().to_string(),
    };
    draw_improvement(&svg, &report)?;
    write_json(&json, &report)?;
    Ok(report)
}

/// One line per (mechanization, layout) through its IMU counts, the
/// baseline at 0 %.
fn draw_improvement(path: &Path, r: &NavCompareReport) -> Result<(), CommandError> {
    let mut lines: Vec<ImprovementLine> = Vec::new();
    for row in &r.rows {
        let (s, Some(i)) = (&row.summary, &row.improvement) else { continue };
        let label = format!("{} ({})", s.mechanization, s.layout);
        let at = match lines.iter().position(|l| l.label == label) {
            Some(at) => at,
            None => {
                let zero = vec![(1.0, 0.0, 0.0)];
                lines.push(ImprovementLine { label, points: [zero.clone(), zero.clone(), zero] });
                lines.len() - 1
            }
        };
        let x = s.imus as f64;
        let groups = [
            (&i.position_rms, &i.position_max),
            (&i.velocity_rms, &i.velocity_max),
            (&i.orientation_rms, &i.orientation_max),
        ];
        for (g, (rms, max)) in groups.into_iter().enumerate() {
            lines[at].points[g].push((x, 100.0 * rms.value, 100.0 * max.value));
        }
    }
    for l in &mut lines {
        for p in &mut l.points {
            p.sort_by(|a, b| a.0.total_cmp(&b.0));
        }
    }
    plot::nav_improvement(path, &r.scenario, &lines)
        .map_err(|e| CommandError::run(format!("cannot draw {}: {e}", path.display())))
}
