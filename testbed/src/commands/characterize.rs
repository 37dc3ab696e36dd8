//! `testbed characterize`: the robot-balance seed's static-step and impact
//! analysis (§4.1) of run folders or CSV files. The algorithms live in
//! `analysis::characterize`; this reads, checks, wires and reports.

use std::path::{Path, PathBuf};

use analysis::characterize::{
    self as ch, ImpactOptions, ImpactSignals, StepOptions, bootstrap_slopes, detect_impacts, detect_steps, fit_sine,
    step_stats, summarize,
};
use analysis::series::{SeriesError, Table};

use super::{CommandError, ReportArgs};
use crate::report::characterize::{
    CharacterizeReport, Columns, ImpactMean, InputResult, StaticResult, StepRow, bootstrap_histogram, steps_plot,
};

#[derive(Debug, Clone, clap::Args)]
pub struct CharacterizeArgs {
    /// Run folders (holding timeseries.csv) or CSV files.
    #[arg(required = true)]
    pub inputs: Vec<PathBuf>,
    /// Column of the true angle, degrees.
    #[arg(long, default_value = "theta_true_deg")]
    pub truth: String,
    /// Column of the encoder reading, degrees.
    #[arg(long, default_value = "theta_encoder_deg")]
    pub encoder: String,
    /// Column of the IMU's orientation output, degrees.
    #[arg(long, default_value = "theta_imu_deg")]
    pub imu: String,
    /// Column the static steps are found on (default: the truth column).
    #[arg(long)]
    pub step_column: Option<String>,
    /// A difference between every-third samples above this starts a new
    /// step, degrees.
    #[arg(long, default_value_t = StepOptions::default().jump_deg)]
    pub jump_deg: f64,
    /// Dropped at the start of each step while the move ends and the IMU
    /// settles, seconds.
    #[arg(long, default_value_t = StepOptions::default().settle_s)]
    pub settle_s: f64,
    /// Speed into a turn above which it is a strike, °/s.
    #[arg(long, default_value_t = ImpactOptions::default().strike_rate_deg_per_s)]
    pub strike_rate_deg_per_s: f64,
    /// Bootstrap resamples of the std-vs-angle slope.
    #[arg(long, default_value_t = 1000)]
    pub resamples: usize,
    /// Seed of the bootstrap's generator (ChaCha8): same seed, same slopes.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    #[command(flatten)]
    pub report: ReportArgs,
}

impl CharacterizeArgs {
    /// The arguments with every option at its default.
    pub fn new(inputs: Vec<PathBuf>) -> Self {
        Self {
            inputs,
            truth: "theta_true_deg".into(),
            encoder: "theta_encoder_deg".into(),
            imu: "theta_imu_deg".into(),
            step_column: None,
            jump_deg: StepOptions::default().jump_deg,
            settle_s: StepOptions::default().settle_s,
            strike_rate_deg_per_s: ImpactOptions::default().strike_rate_deg_per_s,
            resamples: 1000,
            seed: 1,
            report: ReportArgs::default(),
        }
    }

    fn step_options(&self) -> StepOptions {
        StepOptions { jump_deg: self.jump_deg, settle_s: self.settle_s, ..StepOptions::default() }
    }

    fn impact_options(&self) -> ImpactOptions {
        ImpactOptions { strike_rate_deg_per_s: self.strike_rate_deg_per_s, ..ImpactOptions::default() }
    }
}

/// The fewest steps a static analysis runs on: a sine has four parameters.
pub const MIN_STEPS: usize = 5;
/// The fewest rows a recording may have: a tenth of a second at 1 kHz.
pub const MIN_ROWS: usize = 100;

fn usage(e: SeriesError) -> CommandError {
    CommandError::Usage(e.to_string())
}

/// `timeseries.csv` of a run folder, or the file itself.
fn csv_of(input: &Path) -> Result<PathBuf, CommandError> {
    if input.is_dir() {
        let csv = input.join("timeseries.csv");
        if csv.is_file() {
            return Ok(csv);
        }
        return Err(CommandError::Usage(format!(
            "{}: a folder without timeseries.csv; give a run folder of `testbed run` or a CSV file",
            input.display()
        )));
    }
    if input.is_file() {
        return Ok(input.to_path_buf());
    }
    Err(CommandError::Usage(format!("{}: no such file or folder", input.display())))
}

/// One sensor column, checked; `Ok(None)` (with a note) when the file lacks
/// it or it holds no sample at all (a run without an IMU writes its column
/// empty). A column with some samples missing is refused, naming the row.
fn optional_column(table: &Table, name: &str, notes: &mut Vec<String>) -> Result<Option<Vec<f64>>, CommandError> {
    let Ok(values) = table.column(name) else {
        notes.push(format!("no column `{name}`: skipped"));
        return Ok(None);
    };
    if values.iter().all(|v| !v.is_finite()) {
        notes.push(format!("column `{name}` holds no sample (a run without that sensor): skipped"));
        return Ok(None);
    }
    Ok(Some(table.samples(name, MIN_ROWS).map_err(usage)?.to_vec()))
}

/// The static analysis of a set of step rows.
fn static_analysis(steps: &[StepRow], args: &CharacterizeArgs) -> StaticResult {
    let mut notes = Vec::new();
    let imu: Vec<_> = steps.iter().filter_map(|s| s.imu).collect();
    let enc: Vec<_> = steps.iter().filter_map(|s| s.encoder).collect();
    let encoder_fit = if enc.is_empty() {
        None
    } else {
        let x: Vec<f64> = enc.iter().map(|s| s.angle_deg).collect();
        let y: Vec<f64> = enc.iter().map(|s| s.mean_error_deg).collect();
        fit_sine(&x, &y).map_err(|e| notes.push(format!("encoder sine fit: {e}"))).ok()
    };
    let imu_std_slope_bootstrap = if imu.is_empty() {
        None
    } else {
        let x: Vec<f64> = imu.iter().map(|s| s.angle_deg).collect();
        let y: Vec<f64> = imu.iter().map(|s| s.std_error_deg).collect();
        bootstrap_slopes(&x, &y, args.resamples.max(1), args.seed)
            .map_err(|e| notes.push(format!("bootstrap: {e}")))
            .ok()
    };
    if let Some(f) = &encoder_fit {
        // Over −90…90° a sine of ω = 0.035 rad/° spans one period: enough to
        // tell A from c, but ω and φ trade against A and c (see the
        // correlation); quantization alone leaves ~lsb/√12 per step.
        if f.periods_covered < 0.5 {
            notes.push(format!(
                "the steps cover {:.2} periods of the fitted sine: A, ω and c are poorly separated",
                f.periods_covered
            ));
        }
    }
    StaticResult {
        steps: steps.len(),
        imu: summarize(&imu),
        encoder: summarize(&enc),
        encoder_fit,
        imu_std_slope_bootstrap,
        notes,
    }
}

/// Analyses one recording.
fn analyse_input(input: &Path, args: &CharacterizeArgs) -> Result<InputResult, CommandError> {
    let path = csv_of(input)?;
    let table = Table::read(&path).map_err(usage)?;
    let (time_name, t) = table.time_column(args.report.time_column.as_deref()).map_err(usage)?;
    let time_name = time_name.to_string();
    table.samples(&time_name, MIN_ROWS).map_err(usage)?;
    // Refused, not resampled: every step statistic and the strike timing
    // assume rows at a fixed rate.
    let rate_hz = table.even_rate_hz(Some(&time_name)).map_err(usage)?;
    let t = t.to_vec();
    let mut notes = Vec::new();
    let truth = optional_column(&table, &args.truth, &mut notes)?;
    let encoder = optional_column(&table, &args.encoder, &mut notes)?;
    let imu = optional_column(&table, &args.imu, &mut notes)?;
    if encoder.is_none() && imu.is_none() {
        return Err(CommandError::Usage(format!(
            "{}: neither the encoder column `{}` nor the IMU column `{}` remains; name them with --encoder / --imu",
            path.display(),
            args.encoder,
            args.imu
        )));
    }
    let force = table
        .column("contact_force_n")
        .ok()
        .filter(|f| f.iter().all(|v| v.is_finite()) && f.iter().any(|v| *v > 0.0))
        .map(<[f64]>::to_vec);
    if force.is_some() {
        notes.push("contact_force_n present: the strike is timed by the first contact force (a simulation's; hardware has none)".into());
    }
    // Static steps: found on the step column, errors against the truth.
    let mut steps = Vec::new();
    let step_name = args.step_column.clone().or_else(|| truth.as_ref().map(|_| args.truth.clone()));
    match (&truth, &step_name) {
        (None, _) => {
            notes.push(format!("no truth column `{}`: no static analysis (the error needs the true angle)", args.truth))
        }
        (Some(truth), Some(name)) => {
            let reference = if *name == args.truth {
                truth.clone()
            } else {
                table.samples(name, MIN_ROWS).map_err(usage)?.to_vec()
            };
            let found = detect_steps(&t, &reference, &args.step_options());
            let imu_stats = imu.as_ref().map(|v| step_stats(&found, truth, v));
            let enc_stats = encoder.as_ref().map(|v| step_stats(&found, truth, v));
            for (k, s) in found.iter().enumerate() {
                steps.push(StepRow {
                    t_start_s: s.t_start_s,
                    t_end_s: s.t_end_s,
                    angle_deg: ch::mean_std(&truth[s.first..=s.last]).0,
                    imu: imu_stats.as_ref().map(|v| v[k]),
                    encoder: enc_stats.as_ref().map(|v| v[k]),
                });
            }
        }
        (Some(_), None) => unreachable!("the step column defaults to the truth"),
    }
    let static_result = if steps.len() >= MIN_STEPS {
        Some(static_analysis(&steps, args))
    } else {
        if truth.is_some() {
            notes.push(format!(
                "{} static step(s) found on `{}`: fewer than {MIN_STEPS}, no static analysis",
                steps.len(),
                step_name.as_deref().unwrap_or("")
            ));
        }
        None
    };
    // Impacts: found on the encoder (it reads the link without drift), else
    // the truth, else the IMU.
    let reference = encoder.as_ref().or(truth.as_ref()).or(imu.as_ref()).expect("one sensor remains");
    let signals = ImpactSignals {
        t_s: &t,
        encoder_deg: encoder.as_deref(),
        truth_deg: truth.as_deref(),
        imu_deg: imu.as_deref(),
        contact_force_n: force.as_deref(),
    };
    let impacts = detect_impacts(&signals, reference, &args.impact_options());
    if impacts.is_empty() {
        notes.push(format!("no impact found (no turn entered faster than {} °/s)", args.strike_rate_deg_per_s));
    }
    Ok(InputResult {
        path: path.display().to_string(),
        rows: t.len(),
        rate_hz,
        columns: Columns {
            time: time_name,
            truth: truth.as_ref().map(|_| args.truth.clone()),
            encoder: encoder.as_ref().map(|_| args.encoder.clone()),
            imu: imu.as_ref().map(|_| args.imu.clone()),
            step: step_name.filter(|_| truth.is_some()),
            contact_force: force.as_ref().map(|_| "contact_force_n".to_string()),
        },
        notes,
        steps,
        static_result,
        impacts,
    })
}

/// Analyses every input; writes nothing.
pub fn analyse(args: &CharacterizeArgs) -> Result<CharacterizeReport, CommandError> {
    if !(args.jump_deg > 0.0 && args.settle_s >= 0.0 && args.strike_rate_deg_per_s > 0.0) {
        return Err(CommandError::Usage(format!(
            "--jump-deg {} and --strike-rate-deg-per-s {} must be > 0, --settle-s {} ≥ 0",
            args.jump_deg, args.strike_rate_deg_per_s, args.settle_s
        )));
    }
    let inputs = args.inputs.iter().map(|i| analyse_input(i, args)).collect::<Result<Vec<_>, _>>()?;
    if inputs.iter().all(|i| i.static_result.is_none() && i.impacts.is_empty()) {
        let why: Vec<String> = inputs.iter().map(|i| format!("{}: {}", i.path, i.notes.join("; "))).collect();
        return Err(CommandError::Usage(format!(
            "found neither {MIN_STEPS} static steps nor an impact to characterize. {}",
            why.join(" | ")
        )));
    }
    let pooled: Vec<StepRow> =
        inputs.iter().filter(|i| i.static_result.is_some()).flat_map(|i| i.steps.iter().cloned()).collect();
    let static_result = (!pooled.is_empty()).then(|| static_analysis(&pooled, args));
    let impacts: Vec<_> = inputs.iter().flat_map(|i| i.impacts.iter().copied()).collect();
    let impact_inputs = inputs.iter().flat_map(|i| i.impacts.iter().map(|_| i.path.clone())).collect();
    let impact_mean = (!impacts.is_empty()).then(|| ImpactMean::of(&impacts));
    Ok(CharacterizeReport {
        inputs,
        static_result,
        impacts,
        impact_inputs,
        impact_mean,
        options: serde_json::json!({
            "steps": args.step_options(),
            "impact": args.impact_options(),
            "bootstrap": { "resamples": args.resamples, "seed": args.seed },
        }),
        files: Vec::new(),
    })
}

/// The output folder: `--out`, else `characterize/` beside the first
/// input's CSV (inside its run folder).
fn out_dir(args: &CharacterizeArgs) -> Result<PathBuf, CommandError> {
    if let Some(out) = &args.report.out {
        return Ok(out.clone());
    }
    let csv = csv_of(&args.inputs[0])?;
    Ok(csv.parent().map_or_else(|| PathBuf::from("characterize"), |p| p.join("characterize")))
}

/// Makes `dir` empty for a characterization (see [`super::fresh_dir`]).
fn fresh_dir(dir: &Path, overwrite: bool) -> Result<(), CommandError> {
    super::fresh_dir(dir, overwrite, |d| d.join("characterize.json").is_file(), "characterization")
}

/// Analyses, writes characterize.json and the plots into the output folder,
/// and returns the report.
pub fn characterize(args: &CharacterizeArgs) -> Result<CharacterizeReport, CommandError> {
    let mut report = analyse(args)?;
    let dir = out_dir(args)?;
    fresh_dir(&dir, args.report.overwrite)?;
    let title = report.inputs.iter().map(|i| run_name(&i.path)).collect::<Vec<_>>().join(", ");
    let fail = |p: &Path, e: String| CommandError::run(format!("cannot draw {}: {e}", p.display()));
    if let Some(s) = &report.static_result {
        let pooled: Vec<StepRow> =
            report.inputs.iter().filter(|i| i.static_result.is_some()).flat_map(|i| i.steps.iter().cloned()).collect();
        let p = dir.join("steps.svg");
        steps_plot(&p, &title, &pooled, s.encoder_fit.as_ref()).map_err(|e| fail(&p, e))?;
        report.files.push(p.display().to_string());
        if let Some(b) = &s.imu_std_slope_bootstrap {
            let p = dir.join("bootstrap.svg");
            bootstrap_histogram(&p, &title, b).map_err(|e| fail(&p, e))?;
            report.files.push(p.display().to_string());
        }
    }
    let json_path = dir.join("characterize.json");
    report.files.insert(0, json_path.display().to_string());
    std::fs::write(&json_path, serde_json::to_string_pretty(&report).expect("report serialises") + "\n")
        .map_err(|e| CommandError::run(format!("cannot write {}: {e}", json_path.display())))?;
    Ok(report)
}

/// The run folder's name of a timeseries.csv, else the file's stem.
fn run_name(csv: &str) -> String {
    let p = Path::new(csv);
    if p.file_name().is_some_and(|f| f == "timeseries.csv")
        && let Some(dir) = p.parent().and_then(Path::file_name)
    {
        return dir.to_string_lossy().into();
    }
    p.file_stem().map_or_else(|| csv.to_string(), |s| s.to_string_lossy().into())
}

pub fn execute(args: &CharacterizeArgs) -> Result<(), CommandError> {
    crate::output::emit(&characterize(args)?, args.report.json)
}
