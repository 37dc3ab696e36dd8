//! `testbed characterize`: the robot-balance paper's static-step and impact
//! analysis (§4.1) of run folders or CSV files. The pipeline and the report
//! live in `analysis::characterize`, shared with every other front end; this
//! maps the flags onto its options, and writes the report and its plots.

use std::path::{Path, PathBuf};

use analysis::characterize::{self as ch, CharacterizeError, CharacterizeOptions, CharacterizeReport};

use super::{CommandError, ReportArgs};
use crate::report::characterize::{bootstrap_histogram, steps_plot};

#[derive(Debug, Clone, clap::Args)]
pub struct CharacterizeArgs {
    /// Run folders (holding timeseries.csv) or CSV files.
    #[arg(required = true)]
    pub inputs: Vec<PathBuf>,
    /// Column of the true angle, degrees.
    #[arg(long, default_value_t = CharacterizeOptions::default().truth)]
    pub truth: String,
    /// Column of the encoder reading, degrees.
    #[arg(long, default_value_t = CharacterizeOptions::default().encoder)]
    pub encoder: String,
    /// Column of the IMU's orientation output, degrees.
    #[arg(long, default_value_t = CharacterizeOptions::default().imu)]
    pub imu: String,
    /// Column the static steps are found on (default: the truth column).
    #[arg(long)]
    pub step_column: Option<String>,
    /// A difference between every-third samples above this starts a new
    /// step, degrees.
    #[arg(long, default_value_t = CharacterizeOptions::default().jump_deg)]
    pub jump_deg: f64,
    /// Dropped at the start of each step while the move ends and the IMU
    /// settles, seconds.
    #[arg(long, default_value_t = CharacterizeOptions::default().settle_s)]
    pub settle_s: f64,
    /// Speed into a turn above which it is a strike, °/s.
    #[arg(long, default_value_t = CharacterizeOptions::default().strike_rate_deg_per_s)]
    pub strike_rate_deg_per_s: f64,
    /// Bootstrap resamples of the std-vs-angle slope.
    #[arg(long, default_value_t = CharacterizeOptions::default().resamples)]
    pub resamples: usize,
    /// Seed of the bootstrap's generator (ChaCha8): same seed, same slopes.
    #[arg(long, default_value_t = CharacterizeOptions::default().seed)]
    pub seed: u64,
    #[command(flatten)]
    pub report: ReportArgs,
}

impl CharacterizeArgs {
    /// The arguments with every option at its default.
    pub fn new(inputs: Vec<PathBuf>) -> Self {
        let d = CharacterizeOptions::default();
        Self {
            inputs,
            truth: d.truth,
            encoder: d.encoder,
            imu: d.imu,
            step_column: d.step_column,
            jump_deg: d.jump_deg,
            settle_s: d.settle_s,
            strike_rate_deg_per_s: d.strike_rate_deg_per_s,
            resamples: d.resamples,
            seed: d.seed,
            report: ReportArgs::default(),
        }
    }

    /// The analysis options these flags give.
    pub fn options(&self) -> CharacterizeOptions {
        CharacterizeOptions {
            truth: self.truth.clone(),
            encoder: self.encoder.clone(),
            imu: self.imu.clone(),
            step_column: self.step_column.clone(),
            time_column: self.report.time_column.clone(),
            jump_deg: self.jump_deg,
            settle_s: self.settle_s,
            strike_rate_deg_per_s: self.strike_rate_deg_per_s,
            resamples: self.resamples,
            seed: self.seed,
        }
    }
}

/// Every refusal of the analysis is the user's input or flags: exit code 2.
fn usage(e: CharacterizeError) -> CommandError {
    CommandError::Usage(e.to_string())
}

/// Analyses every input; writes nothing.
pub fn analyse(args: &CharacterizeArgs) -> Result<CharacterizeReport, CommandError> {
    ch::characterize(&args.inputs, &args.options()).map_err(usage)
}

/// The output folder: `--out`, else `characterize/` beside the first
/// input's CSV (inside its run folder).
fn out_dir(args: &CharacterizeArgs) -> Result<PathBuf, CommandError> {
    if let Some(out) = &args.report.out {
        return Ok(out.clone());
    }
    let csv = ch::recording_csv(&args.inputs[0]).map_err(usage)?;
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
        let p = dir.join("steps.svg");
        steps_plot(&p, &title, &report.pooled_steps(), s.encoder_fit.as_ref()).map_err(|e| fail(&p, e))?;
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
