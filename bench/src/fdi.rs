//! `bench fdi`: parity tests per second, ours
//! (`ParityDetector::test_slice`: the scaled S precomputed, no allocation)
//! beside two peers on identical measurement vectors: the same test written
//! the plain nalgebra way (S precomputed too, but each call builds a
//! `DVector` of z, allocates f = S·z, and scans f for the isolation), rounds
//! interleaved with ours so that load on a shared machine hits both; and
//! NumPy (`bench/peers/fdi_numpy.py`, the whole batch vectorised, one BLAS
//! thread), run after them on the same vectors written to a file. Every
//! decision of the three is compared.

use std::path::PathBuf;
use std::time::Instant;

use controllers::redundancy::{Layout, ParityDetector};
use nalgebra::{DMatrix, DVector};
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::Serialize;

use testbed::commands::CommandError;
use testbed::output::Report;

use crate::peer::{PeerError, run_python_peer};

/// What `bench fdi` is asked to do, beside the layout.
#[derive(Debug, Clone)]
pub struct FdiBenchArgs {
    /// Parity tests per timed loop.
    pub tests: u64,
    /// Timed rounds of each loop.
    pub rounds: usize,
    /// The Python with NumPy that runs `bench/peers/fdi_numpy.py`.
    pub python: PathBuf,
    /// Fail when the NumPy peer cannot run; else it is left out and the
    /// report says why.
    pub require_peer: bool,
}

#[derive(Debug, Clone, Serialize)]
pub struct FdiTiming {
    pub name: String,
    pub tests: u64,
    pub best_s: f64,
    pub median_s: f64,
    pub tests_per_s: f64,
    pub ns_per_test: f64,
}

#[derive(Debug, Clone, Serialize)]
pub struct FdiBench {
    pub layout: String,
    pub axes: usize,
    pub rounds: usize,
    pub timings: Vec<FdiTiming>,
    /// The nalgebra peer's best time over ours.
    pub ratio: f64,
    /// Both flagged and isolated the same samples.
    pub decisions_agree: bool,
    pub alarms: u64,
    /// The NumPy peer: its versions, or why it did not run.
    pub numpy_peer: String,
    /// NumPy's best time over ours, when it ran.
    pub numpy_ratio: Option<f64>,
    /// NumPy flagged and isolated the same samples as ours, when it ran.
    pub numpy_decisions_agree: Option<bool>,
}

impl FdiTiming {
    fn new(name: &str, tests: u64, best_s: f64, median_s: f64) -> Self {
        Self {
            name: name.into(),
            tests,
            best_s,
            median_s,
            tests_per_s: tests as f64 / best_s,
            ns_per_test: best_s / tests as f64 * 1e9,
        }
    }

    /// From each round's time: the best and the median.
    fn of_rounds(name: &str, tests: u64, mut times: Vec<f64>) -> Self {
        times.sort_by(f64::total_cmp);
        Self::new(name, tests, times[0], times[times.len() / 2])
    }
}

/// `n` measurement vectors of `l` axes, one after the other: unit noise, a
/// 5σ bias on a random axis in one sample of ten, so that both alarm
/// branches run.
fn measurements(l: usize, n: usize) -> Vec<f64> {
    let mut rng = ChaCha8Rng::seed_from_u64(2008);
    let mut data = vec![0.0; n * l];
    for k in 0..n {
        let z = &mut data[k * l..(k + 1) * l];
        for zi in z.iter_mut() {
            *zi = rand_distr::Distribution::<f64>::sample(&rand_distr::StandardNormal, &mut rng);
        }
        if rng.random_bool(0.1) {
            z[rng.random_range(0..l)] += 5.0;
        }
    }
    data
}

/// The peer: what a first implementation looks like.
fn peer_test(s: &DMatrix<f64>, s_diag: &[f64], threshold: f64, can_isolate: bool, z: &[f64]) -> (bool, Option<usize>) {
    let zv = DVector::from_column_slice(z);
    let f = s * zv;
    let d = f.norm_squared();
    let fault = d > threshold;
    let isolated = (fault && can_isolate).then(|| {
        f.iter()
            .zip(s_diag)
            .enumerate()
            .map(|(i, (fi, sii))| (i, fi * fi / sii))
            .max_by(|a, b| a.1.total_cmp(&b.1))
            .map(|(i, _)| i)
            .expect("axes")
    });
    (fault, isolated)
}

pub fn fdi(layout: &Layout, args: &FdiBenchArgs) -> Result<FdiBench, CommandError> {
    let (tests, rounds) = (args.tests, args.rounds.max(1));
    let g = layout.geometry().map_err(|e| CommandError::Usage(format!("--layout: {e}")))?;
    let detector = ParityDetector::new(g.clone(), 1.0, 1e-3)
        .map_err(|e| CommandError::Usage(format!("--layout {}: {e}; the parity test cannot run", layout.name())))?;
    let l = g.len();
    let data = measurements(l, tests as usize);
    let s = g.parity_projector();
    let s_diag: Vec<f64> = (0..l).map(|i| s[(i, i)]).collect();
    let threshold = detector.threshold();
    let can_isolate = detector.can_isolate();
    let mut ours_t = Vec::with_capacity(rounds);
    let mut peer_t = Vec::with_capacity(rounds);
    let mut ours_out = Vec::new();
    let mut peer_out = Vec::new();
    for round in 0..rounds {
        let keep = round == 0;
        let t0 = Instant::now();
        let mut alarms = 0u64;
        for z in data.chunks_exact(l) {
            let t = detector.test_slice(std::hint::black_box(z));
            alarms += t.fault as u64;
            if keep {
                ours_out.push((t.fault, t.isolated));
            }
        }
        ours_t.push(t0.elapsed().as_secs_f64());
        std::hint::black_box(alarms);
        let t0 = Instant::now();
        let mut alarms = 0u64;
        for z in data.chunks_exact(l) {
            let t = peer_test(&s, &s_diag, threshold, can_isolate, std::hint::black_box(z));
            alarms += t.0 as u64;
            if keep {
                peer_out.push(t);
            }
        }
        peer_t.push(t0.elapsed().as_secs_f64());
        std::hint::black_box(alarms);
    }
    let ours = FdiTiming::of_rounds("ours: ParityDetector::test_slice (no allocation)", tests, ours_t);
    let peer = FdiTiming::of_rounds("peer: nalgebra DVector per call (f = S·z allocated)", tests, peer_t);
    let problem = NumpyProblem { s: &s, s_diag: &s_diag, threshold, can_isolate, data: &data, tests, rounds };
    let (numpy_peer, numpy) = match run_numpy(&problem, &args.python) {
        Ok((name, decisions, best_s, median_s)) => {
            let t = FdiTiming::new("peer: NumPy, the batch vectorised (F = Z·S)", tests, best_s, median_s);
            let agree = decisions.len() == ours_out.len()
                && decisions.iter().zip(&ours_out).all(|(d, o)| *d == decision_code(*o));
            (name, Some((t, agree)))
        }
        Err(NumpyError::Unavailable(why)) if !args.require_peer => {
            (format!("NumPy peer not run: {why} (with --peer this is an error)"), None)
        }
        Err(NumpyError::Unavailable(why) | NumpyError::Failed(why)) => return Err(CommandError::run(why)),
    };
    let mut bench = FdiBench {
        layout: layout.name(),
        axes: l,
        rounds,
        ratio: peer.best_s / ours.best_s,
        decisions_agree: ours_out == peer_out,
        alarms: ours_out.iter().filter(|o| o.0).count() as u64,
        numpy_peer,
        numpy_ratio: None,
        numpy_decisions_agree: None,
        timings: vec![ours, peer],
    };
    if let Some((t, agree)) = numpy {
        bench.numpy_ratio = Some(t.best_s / bench.timings[0].best_s);
        bench.numpy_decisions_agree = Some(agree);
        bench.timings.push(t);
    }
    Ok(bench)
}

/// A decision as the NumPy peer writes it: -1 no alarm, -2 an alarm the
/// layout cannot isolate, else the isolated axis.
fn decision_code((fault, isolated): (bool, Option<usize>)) -> i16 {
    match (fault, isolated) {
        (false, _) => -1,
        (true, None) => -2,
        (true, Some(i)) => i16::try_from(i).unwrap_or(i16::MAX),
    }
}

/// What the NumPy peer is given.
struct NumpyProblem<'a> {
    s: &'a DMatrix<f64>,
    s_diag: &'a [f64],
    threshold: f64,
    can_isolate: bool,
    /// The measurements, one row of l per test.
    data: &'a [f64],
    tests: u64,
    rounds: usize,
}

enum NumpyError {
    /// No Python at --python, or no NumPy in it.
    Unavailable(String),
    Failed(String),
}

/// Writes the problem and the measurements to files and runs
/// `bench/peers/fdi_numpy.py` on them: its name, its decisions, best and
/// median seconds.
fn run_numpy(p: &NumpyProblem, python: &std::path::Path) -> Result<(String, Vec<i16>, f64, f64), NumpyError> {
    let l = p.s_diag.len();
    let tmp = |ext: &str| std::env::temp_dir().join(format!("testbed-bench-fdi-{}.{ext}", std::process::id()));
    let (json, data, decisions) = (tmp("json"), tmp("f64"), tmp("i16"));
    let write = |path: &PathBuf, bytes: &[u8]| {
        std::fs::write(path, bytes).map_err(|e| NumpyError::Failed(format!("cannot write {}: {e}", path.display())))
    };
    let problem = serde_json::json!({
        "axes": l,
        "tests": p.tests,
        "rounds": p.rounds,
        "S": (0..l).flat_map(|i| (0..l).map(move |j| (i, j))).map(|(i, j)| p.s[(i, j)]).collect::<Vec<f64>>(),
        "s_diag": p.s_diag,
        "threshold": p.threshold,
        "can_isolate": p.can_isolate,
        "data_path": data,
        "decisions_path": decisions,
    });
    let result = write(&json, problem.to_string().as_bytes())
        .and_then(|()| write(&data, &p.data.iter().flat_map(|v| v.to_le_bytes()).collect::<Vec<u8>>()))
        .and_then(|()| {
            run_python_peer(python, "fdi_numpy.py", &[json.as_os_str()], "numpy").map_err(|e| match e {
                PeerError::NotStarted(m) => NumpyError::Unavailable(m),
                PeerError::Failed(m) => NumpyError::Failed(m),
            })
        })
        .and_then(|peer| {
            if let Some(why) = peer["unavailable"].as_str() {
                return Err(NumpyError::Unavailable(format!("{}: {why}", python.display())));
            }
            let bytes = std::fs::read(&decisions).map_err(|e| {
                NumpyError::Failed(format!("the NumPy peer wrote no decisions to {}: {e}", decisions.display()))
            })?;
            let codes = bytes.chunks_exact(2).map(|b| i16::from_le_bytes([b[0], b[1]])).collect();
            let name = format!(
                "NumPy {} (Python {}), blocks of {} tests, {} BLAS thread(s)",
                peer["numpy"].as_str().unwrap_or("?"),
                peer["python"].as_str().unwrap_or("?"),
                peer["block"].as_u64().unwrap_or(0),
                peer["blas_threads"].as_str().unwrap_or("?")
            );
            let secs = |k: &str| peer[k].as_f64().unwrap_or(f64::NAN);
            Ok((name, codes, secs("best_s"), secs("median_s")))
        });
    for path in [&json, &data, &decisions] {
        let _ = std::fs::remove_file(path);
    }
    result
}

impl Report for FdiBench {
    fn table(&self) -> String {
        let mut out = format!(
            "parity tests on {} ({} axes), best of {} interleaved rounds\n\n{:<54} {:>10} {:>10} {:>10} {:>14} {:>9}\n",
            self.layout, self.axes, self.rounds, "loop", "tests", "best_s", "median_s", "tests/s", "ns/test"
        );
        for t in &self.timings {
            out.push_str(&format!(
                "{:<54} {:>10} {:>10.4} {:>10.4} {:>14.3e} {:>9.1}\n",
                t.name, t.tests, t.best_s, t.median_s, t.tests_per_s, t.ns_per_test
            ));
        }
        let agree = |a: bool| if a { "yes" } else { "NO" };
        out.push_str(&format!(
            "nalgebra peer / ours: {:.2}x; decisions agree on every sample: {} ({} alarms)\n",
            self.ratio,
            agree(self.decisions_agree),
            self.alarms
        ));
        if let (Some(r), Some(a)) = (self.numpy_ratio, self.numpy_decisions_agree) {
            out.push_str(&format!("NumPy peer / ours: {r:.2}x; decisions agree on every sample: {}\n", agree(a)));
        }
        out.push_str(&format!("{}\n", self.numpy_peer));
        out
    }
}
