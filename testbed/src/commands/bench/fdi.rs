//! `testbed bench fdi`: parity tests per second, ours
//! (`ParityDetector::test_slice`: the scaled S precomputed, no allocation)
//! beside the peer, the same test written the plain nalgebra way (S
//! precomputed too, but each call builds a `DVector` of z, allocates
//! f = S·z, and scans f for the isolation), on identical measurement
//! vectors, rounds interleaved so that load on a shared machine hits both.
//! Every decision of the two is compared.

use std::time::Instant;

use controllers::redundancy::{Layout, ParityDetector};
use nalgebra::{DMatrix, DVector};
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::Serialize;

use crate::commands::CommandError;
use crate::output::Report;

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
    /// Peer's best time over ours.
    pub ratio: f64,
    /// Both flagged and isolated the same samples.
    pub decisions_agree: bool,
    pub alarms: u64,
}

/// The peer: what a first implementation looks like.
fn peer_test(s: &DMatrix<f64>, s_diag: &[f64], threshold: f64, z: &[f64]) -> (bool, Option<usize>) {
    let zv = DVector::from_column_slice(z);
    let f = s * zv;
    let d = f.norm_squared();
    let fault = d > threshold;
    let isolated = fault.then(|| {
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

pub fn fdi(layout: &Layout, tests: u64, rounds: usize) -> Result<FdiBench, CommandError> {
    let g = layout.geometry().map_err(|e| CommandError::Usage(format!("--layout: {e}")))?;
    let detector = ParityDetector::new(g.clone(), 1.0, 1e-3)
        .map_err(|e| CommandError::Usage(format!("--layout {}: {e}; the parity test cannot run", layout.name())))?;
    let l = g.len();
    // Measurements: unit noise, a 5σ bias on a random axis in one sample of
    // ten, so that both alarm branches run.
    let mut rng = ChaCha8Rng::seed_from_u64(2008);
    let n = tests as usize;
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
    let s = g.parity_projector();
    let s_diag: Vec<f64> = (0..l).map(|i| s[(i, i)]).collect();
    let threshold = detector.threshold();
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
            let t = peer_test(&s, &s_diag, threshold, std::hint::black_box(z));
            alarms += t.0 as u64;
            if keep {
                peer_out.push(t);
            }
        }
        peer_t.push(t0.elapsed().as_secs_f64());
        std::hint::black_box(alarms);
    }
    let timing = |name: &str, mut t: Vec<f64>| {
        t.sort_by(f64::total_cmp);
        let best = t[0];
        FdiTiming {
            name: name.into(),
            tests,
            best_s: best,
            median_s: t[t.len() / 2],
            tests_per_s: tests as f64 / best,
            ns_per_test: best / tests as f64 * 1e9,
        }
    };
    let ours = timing("ours: ParityDetector::test_slice (no allocation)", ours_t);
    let peer = timing("peer: nalgebra DVector per call (f = S·z allocated)", peer_t);
    Ok(FdiBench {
        layout: layout.name(),
        axes: l,
        rounds,
        ratio: peer.best_s / ours.best_s,
        decisions_agree: ours_out == peer_out,
        alarms: ours_out.iter().filter(|o| o.0).count() as u64,
        timings: vec![ours, peer],
    })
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
        out.push_str(&format!(
            "peer / ours: {:.2}x; decisions agree on every sample: {} ({} alarms)\n",
            self.ratio,
            if self.decisions_agree { "yes" } else { "NO" },
            self.alarms
        ));
        out
    }
}
