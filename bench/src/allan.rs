//! `bench allan`: our overlapping Allan deviation against allantools' on
//! the same series, and `testbed allan` end to end against pandas +
//! allantools in a warm Python session.

use std::ffi::{OsStr, OsString};
use std::io::{BufRead, BufReader, Lines, Write};
use std::path::{Path, PathBuf};
use std::process::{Child, ChildStderr, ChildStdin, ChildStdout, Command, Stdio};
use std::time::Instant;

use serde::Serialize;
use testbed::commands::CommandError;
use testbed::output::Report;

use crate::peer::{PeerError, peers_dir, run_python_peer};

/// The `testbed` binary beside this one (bin/bench builds both), whose
/// commands some benchmarks time as a user runs them.
fn testbed_exe() -> Result<PathBuf, CommandError> {
    let bench = std::env::current_exe().map_err(|e| CommandError::run(format!("cannot find the bench binary: {e}")))?;
    let exe = bench.with_file_name(format!("testbed{}", std::env::consts::EXE_SUFFIX));
    if !exe.is_file() {
        return Err(CommandError::run(format!(
            "{}: no testbed binary beside bench to time; build it with `cargo build --release -p testbed` (bin/bench does)",
            exe.display()
        )));
    }
    Ok(exe)
}

fn best_of<F: FnMut() -> Result<(), CommandError>>(rounds: usize, mut f: F) -> Result<f64, CommandError> {
    let mut best = f64::INFINITY;
    for _ in 0..rounds {
        let t0 = Instant::now();
        f()?;
        best = best.min(t0.elapsed().as_secs_f64());
    }
    Ok(best)
}

/// `bench allan`: our overlapping Allan deviation against
/// allantools' on the same series, in one invocation.
#[derive(Debug, Clone, Serialize)]
pub struct AllanBench {
    pub samples: usize,
    pub rate_hz: f64,
    pub rounds: usize,
    pub ours_best_s: f64,
    pub ours_median_s: f64,
    /// `analysis::allan::identify` on the curve (no peer; for the record).
    pub identify_best_s: f64,
    pub peer: String,
    pub peer_best_s: f64,
    pub peer_median_s: f64,
    /// Peer's best over ours.
    pub speedup: f64,
    /// The largest relative difference between the two deviations, and
    /// whether the taus are the same.
    pub max_relative_difference: f64,
    pub same_taus: bool,
    /// The whole `testbed allan` process on a written CSV, against the
    /// warm Python peer; `None` with `--csv-rows 0`.
    pub end_to_end: Option<AllanEndToEnd>,
}

/// `testbed allan FILE --column C --rate R --json` as a whole process (read,
/// oadev, the identification fit with its intervals, the plot and
/// allan.json written) against `pandas.read_csv` + `allantools.oadev` in a
/// warm Python session (`bench/peers/allantools_csv.py`), on the same file,
/// in interleaved rounds.
#[derive(Debug, Clone, Serialize)]
pub struct AllanEndToEnd {
    pub rows: usize,
    pub csv_bytes: u64,
    /// Our command, as timed.
    pub command: String,
    pub rounds: usize,
    pub ours_best_s: f64,
    pub ours_median_s: f64,
    pub peer: String,
    pub peer_best_s: f64,
    pub peer_median_s: f64,
    /// Peer's best over ours', and peer's median over ours'.
    pub ratio_best: f64,
    pub ratio_median: f64,
    /// Our allan.json's deviations against the peer's last round.
    pub max_relative_difference: f64,
    pub same_taus: bool,
}

impl Report for AllanBench {
    fn table(&self) -> String {
        format!(
            "overlapping ADEV at octave taus, {} samples at {} Hz, {} rounds\n\
             {:<44} {:>10} {:>10}\n{:<44} {:>10.4} {:>10.4}\n{:<44} {:>10.4} {:>10.4}\n\
             speed-up (peer best / ours best): {:.1}×\n\
             values: max relative difference {:.2e}, taus {}\n\
             identify (the fit, no peer): {:.3} s\n",
            self.samples,
            self.rate_hz,
            self.rounds,
            "",
            "best_s",
            "median_s",
            "ours: analysis::allan::oadev",
            self.ours_best_s,
            self.ours_median_s,
            format!("peer: {}", self.peer),
            self.peer_best_s,
            self.peer_median_s,
            self.speedup,
            self.max_relative_difference,
            if self.same_taus { "identical" } else { "DIFFER" },
            self.identify_best_s
        ) + &self.end_to_end.as_ref().map_or(String::new(), |e| {
            format!(
                "\nend to end, {} rows ({} bytes), {} interleaved rounds\n\
                 {:<44} {:>10} {:>10}\n{:<44} {:>10.4} {:>10.4}\n{:<44} {:>10.4} {:>10.4}\n\
                 peer: {}\n\
                 peer / ours: {:.2}× (best), {:.2}× (median)\n\
                 values: max relative difference {:.2e}, taus {}\n",
                e.rows,
                e.csv_bytes,
                e.rounds,
                "",
                "best_s",
                "median_s",
                "ours: testbed allan, whole process",
                e.ours_best_s,
                e.ours_median_s,
                "peer: pandas + allantools, warm session",
                e.peer_best_s,
                e.peer_median_s,
                e.peer,
                e.ratio_best,
                e.ratio_median,
                e.max_relative_difference,
                if e.same_taus { "identical" } else { "DIFFER" },
            )
        })
    }
}

/// The middle value, or the middle two's mean for an even count.
fn median_s(times: &[f64]) -> f64 {
    let mut t = times.to_vec();
    t.sort_by(f64::total_cmp);
    let n = t.len();
    if n == 0 {
        f64::NAN
    } else if n % 2 == 1 {
        t[n / 2]
    } else {
        0.5 * (t[n / 2 - 1] + t[n / 2])
    }
}

/// Ours and the peer's deviations compared: largest relative difference,
/// and whether the taus agree.
fn compare_adev(ours_taus: &[f64], ours: &[f64], peer_taus: &[f64], peer: &[f64]) -> (f64, bool) {
    let same_taus = peer_taus.len() == ours_taus.len()
        && peer_taus.iter().zip(ours_taus).all(|(a, b)| (a - b).abs() <= 1e-12 * b.abs());
    let max = if peer.len() == ours.len() {
        peer.iter().zip(ours).map(|(p, o)| (p - o).abs() / p.abs()).fold(0.0, f64::max)
    } else {
        f64::INFINITY
    };
    (max, same_taus)
}

/// See [`AllanEndToEnd`]. The peer writes the CSV (numpy's `%.17g`, the
/// file BENCHMARKS.md's command makes) and stays up between rounds; each
/// round runs our process once, then asks the peer for one of its own.
fn allan_end_to_end(rows: usize, rounds: usize, python: &Path) -> Result<AllanEndToEnd, CommandError> {
    let dir = std::env::temp_dir().join(format!("testbed-bench-allan-e2e-{}", std::process::id()));
    std::fs::create_dir_all(&dir).map_err(|e| CommandError::run(format!("cannot create {}: {e}", dir.display())))?;
    let (csv, out) = (dir.join("allan.csv"), dir.join("allan"));
    let (column, rate) = ("gyro_x_deg_per_s", "100");
    let result = (|| {
        let ours = OursCommand::new(&csv, column, rate, &out)?;
        let mut peer = CsvPeer::start(python, &csv, column, rate, rows)?;
        let hello = peer.answer("start-up line")?;
        // Both read the file once before timing, so each round finds it cached.
        ours.once()?;
        let (mut ours_t, mut theirs, mut last) = (Vec::new(), Vec::new(), serde_json::Value::Null);
        for _ in 0..rounds {
            ours_t.push(ours.once()?);
            last = peer.round()?;
            theirs.push(last["s"].as_f64().unwrap_or(f64::NAN));
        }
        peer.finish();
        let report: serde_json::Value = std::fs::read_to_string(out.join("allan.json"))
            .ok()
            .and_then(|t| serde_json::from_str(&t).ok())
            .unwrap_or_default();
        let list = |v: &serde_json::Value, k: &str| -> Vec<f64> {
            v[k].as_array().map(|a| a.iter().filter_map(|x| x.as_f64()).collect()).unwrap_or_default()
        };
        let (max_relative_difference, same_taus) = compare_adev(
            &list(&report, "taus_s"),
            &list(&report, "adev"),
            &list(&last, "taus_s"),
            &list(&last, "adev"),
        );
        let best = |t: &[f64]| t.iter().copied().fold(f64::INFINITY, f64::min);
        let (ours_best_s, peer_best_s) = (best(&ours_t), best(&theirs));
        let (ours_median_s, peer_median_s) = (median_s(&ours_t), median_s(&theirs));
        Ok::<_, CommandError>(AllanEndToEnd {
            rows,
            csv_bytes: std::fs::metadata(&csv).map_or(0, |m| m.len()),
            command: ours.shown(),
            rounds,
            ours_best_s,
            ours_median_s,
            peer: format!(
                "pandas {} read_csv + allantools {} oadev (numpy {}), warm",
                hello["pandas"].as_str().unwrap_or("?"),
                hello["allantools"].as_str().unwrap_or("?"),
                hello["numpy"].as_str().unwrap_or("?")
            ),
            peer_best_s,
            peer_median_s,
            ratio_best: peer_best_s / ours_best_s,
            ratio_median: peer_median_s / ours_median_s,
            max_relative_difference,
            same_taus,
        })
    })();
    let _ = std::fs::remove_dir_all(&dir);
    result
}

/// `testbed allan CSV --column C --rate R --json --out OUT --overwrite`, as
/// the end-to-end part times it: a whole process of the testbed binary.
struct OursCommand {
    exe: PathBuf,
    args: Vec<OsString>,
}

impl OursCommand {
    fn new(csv: &Path, column: &str, rate: &str, out: &Path) -> Result<Self, CommandError> {
        let args = [
            OsStr::new("allan"),
            csv.as_os_str(),
            OsStr::new("--column"),
            OsStr::new(column),
            OsStr::new("--rate"),
            OsStr::new(rate),
            OsStr::new("--json"),
            OsStr::new("--out"),
            out.as_os_str(),
            OsStr::new("--overwrite"),
        ];
        Ok(Self { exe: testbed_exe()?, args: args.iter().map(|a| a.to_os_string()).collect() })
    }

    /// One run, its wall time.
    fn once(&self) -> Result<f64, CommandError> {
        let t0 = Instant::now();
        let o = Command::new(&self.exe).args(&self.args).stdout(Stdio::null()).stderr(Stdio::piped()).output();
        let elapsed = t0.elapsed().as_secs_f64();
        match o {
            Ok(o) if o.status.success() => Ok(elapsed),
            Ok(o) => Err(CommandError::run(format!("testbed allan failed: {}", String::from_utf8_lossy(&o.stderr)))),
            Err(e) => Err(CommandError::run(format!("cannot run {}: {e}", self.exe.display()))),
        }
    }

    /// The command as a user would type it.
    fn shown(&self) -> String {
        let shown: Vec<String> = self.args.iter().map(|a| a.to_string_lossy().into_owned()).collect();
        format!("testbed {}", shown.join(" "))
    }
}

/// The warm Python session of `bench/peers/allantools_csv.py`: one JSON
/// line at start-up, then one per round asked for.
struct CsvPeer {
    child: Child,
    stdin: ChildStdin,
    lines: Lines<BufReader<ChildStdout>>,
    stderr: ChildStderr,
    script: PathBuf,
}

impl CsvPeer {
    /// Starts the peer, which writes the CSV of `rows` first.
    fn start(python: &Path, csv: &Path, column: &str, rate: &str, rows: usize) -> Result<Self, PeerError> {
        let script = peers_dir().join("allantools_csv.py");
        let mut child = Command::new(python)
            .arg(&script)
            .args([csv.as_os_str(), OsStr::new(column), OsStr::new(rate), OsStr::new(&rows.to_string())])
            .stdin(Stdio::piped())
            .stdout(Stdio::piped())
            .stderr(Stdio::piped())
            .spawn()
            .map_err(|e| {
                PeerError::NotStarted(format!(
                    "cannot run the peer with {}: {e}; run bin/setup to create .venv",
                    python.display()
                ))
            })?;
        let stdin = child.stdin.take().expect("piped");
        let lines = BufReader::new(child.stdout.take().expect("piped")).lines();
        let stderr = child.stderr.take().expect("piped");
        Ok(Self { child, stdin, lines, stderr, script })
    }

    /// The peer's next line, `what` naming it for the message when there
    /// is none.
    fn answer(&mut self, what: &str) -> Result<serde_json::Value, PeerError> {
        let line = self.lines.next().and_then(Result::ok).unwrap_or_default();
        serde_json::from_str(&line).map_err(|_| {
            let mut text = String::new();
            let _ = std::io::Read::read_to_string(&mut self.stderr, &mut text);
            PeerError::Failed(format!(
                "the peer {} gave no {what}: {}; run bin/setup to install pandas and allantools",
                self.script.display(),
                text.trim()
            ))
        })
    }

    /// One timed round of the peer's own.
    fn round(&mut self) -> Result<serde_json::Value, PeerError> {
        writeln!(self.stdin, "go").map_err(|e| PeerError::Failed(format!("the peer stopped: {e}")))?;
        self.answer("round")
    }

    /// Ends the session (end of input) and waits for the peer.
    fn finish(self) {
        let Self { mut child, stdin, .. } = self;
        drop(stdin);
        let _ = child.wait();
    }
}

/// Times `analysis::allan::oadev` on `samples` of an emulated xsens-mti gyro
/// (white noise, bias instability, random walk: the shape the tool meets),
/// then runs `bench/peers/allantools_oadev.py` with `python` on the same
/// series and compares times and values.
///
/// With `csv_rows > 0` it also times `testbed allan` end to end on a CSV of
/// that many rows against the warm pandas + allantools peer (see
/// [`AllanEndToEnd`]).
pub fn allan(samples: usize, rounds: usize, csv_rows: usize, python: &Path) -> Result<AllanBench, CommandError> {
    use analysis::allan::{self, IdentifyOptions};
    use models::sensors::imu::Preset;
    use rand_chacha::ChaCha8Rng;
    use rand_chacha::rand_core::SeedableRng;
    let rate_hz = 100.0;
    let dt = 1.0 / rate_hz;
    let e = Preset::XsensMti.errors();
    let mut rng = ChaCha8Rng::seed_from_u64(2008);
    let mut g = e.gyro.start(&mut rng);
    let y: Vec<f64> = (0..samples)
        .map(|k| {
            e.gyro.sample(&mut g, [0.0; 3], [0.0, 0.0, models::STANDARD_GRAVITY_M_PER_S2], k as f64 * dt, dt, &mut rng)
                [0]
            .to_degrees()
        })
        .collect();
    let mut times = Vec::with_capacity(rounds);
    let mut curve = allan::oadev(&y, rate_hz);
    for _ in 0..rounds {
        let t0 = Instant::now();
        curve = std::hint::black_box(allan::oadev(std::hint::black_box(&y), rate_hz));
        times.push(t0.elapsed().as_secs_f64());
    }
    times.sort_by(f64::total_cmp);
    let identify_best_s = best_of(3, || {
        std::hint::black_box(allan::identify(&curve, &IdentifyOptions::default()));
        Ok(())
    })?;
    let series = std::env::temp_dir().join(format!("testbed-bench-allan-{}.f64", std::process::id()));
    let bytes: Vec<u8> = y.iter().flat_map(|v| v.to_le_bytes()).collect();
    std::fs::write(&series, bytes).map_err(|e| CommandError::run(format!("cannot write {}: {e}", series.display())))?;
    let (rate, rounds_arg) = (rate_hz.to_string(), rounds.to_string());
    let peer = run_python_peer(
        python,
        "allantools_oadev.py",
        &[series.as_os_str(), OsStr::new(&rate), OsStr::new(&rounds_arg)],
        "allantools",
    );
    let _ = std::fs::remove_file(&series);
    let peer = peer?;
    let list = |k: &str| -> Vec<f64> {
        peer[k].as_array().map(|a| a.iter().filter_map(|v| v.as_f64()).collect()).unwrap_or_default()
    };
    let (peer_taus, peer_adev) = (list("taus_s"), list("adev"));
    let (max_relative_difference, same_taus) = compare_adev(&curve.taus_s, &curve.adev, &peer_taus, &peer_adev);
    let end_to_end = if csv_rows > 0 { Some(allan_end_to_end(csv_rows, rounds, python)?) } else { None };
    let peer_best_s = peer["best_s"].as_f64().unwrap_or(f64::NAN);
    let ours_best_s = times[0];
    Ok(AllanBench {
        samples,
        rate_hz,
        rounds,
        ours_best_s,
        ours_median_s: times[times.len() / 2],
        identify_best_s,
        peer: format!(
            "allantools {} oadev (numpy {})",
            peer["allantools"].as_str().unwrap_or("?"),
            peer["numpy"].as_str().unwrap_or("?")
        ),
        peer_best_s,
        peer_median_s: peer["median_s"].as_f64().unwrap_or(f64::NAN),
        speedup: peer_best_s / ours_best_s,
        max_relative_difference,
        same_taus,
        end_to_end,
    })
}
