//! Static holds ("steps") and the sensor error over each, robot-balance paper
//! §4.1 (Figs. 4.3, 4.5, 4.6).

use serde::Serialize;

use super::mean_std;

#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct StepOptions {
    /// Every `decimation`-th sample is differenced: the paper took "every
    /// third data point" (§4.1), which spreads a move over fewer, larger
    /// differences than noise gives.
    pub decimation: usize,
    /// A difference above this between consecutive decimated samples is a
    /// jump, i.e. a move to a new step, degrees. It must lie above the step
    /// signal's noise and below what a move covers in `decimation` samples
    /// (a 60 °/s move covers 0.18° in 3 ms rows).
    pub jump_deg: f64,
    /// Dropped after a step begins, s: the end of the move and the IMU's
    /// attitude filter pulling in (the 3DM-GX1 model needs ~1.5 s).
    pub settle_s: f64,
    /// Dropped before the next jump, s: a move starts up to `decimation`
    /// samples before it is seen, and a sensor may lag the step signal.
    pub guard_s: f64,
    /// Settled stretches shorter than this are not steps, s: the pieces of a
    /// move between decimated samples that happen to be equal (sensors held
    /// between their samples), the turning points of a swing.
    pub min_step_s: f64,
}

impl Default for StepOptions {
    fn default() -> Self {
        Self { decimation: 3, jump_deg: 0.1, settle_s: 2.0, guard_s: 0.1, min_step_s: 1.0 }
    }
}

/// One static hold: the settled rows `first..=last` only.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Step {
    pub first: usize,
    pub last: usize,
    pub t_start_s: f64,
    pub t_end_s: f64,
}

impl Step {
    pub fn rows(&self) -> std::ops::RangeInclusive<usize> {
        self.first..=self.last
    }
}

/// Finds the steps of `reference_deg` the paper's way (§4.1): take every
/// `decimation`-th sample, difference consecutive ones, and let a difference
/// above `jump_deg` end one step and begin the next. Transitional samples
/// are dropped by time, not by value: `settle_s` after the jump that began
/// the step and `guard_s` before the one that ends it; what remains must
/// last `min_step_s`. Any sample that falls in a move therefore belongs to
/// no step.
pub fn detect_steps(t_s: &[f64], reference_deg: &[f64], opts: &StepOptions) -> Vec<Step> {
    let n = t_s.len().min(reference_deg.len());
    if n == 0 {
        return Vec::new();
    }
    let d = opts.decimation.max(1);
    let idx: Vec<usize> = (0..n).step_by(d).collect();
    // Raw stretches between jumps, as row ranges [a, b]: a jump between
    // decimated samples j−1 and j ends the stretch at row idx[j−1] (the move
    // may start right after it) and starts the next at row idx[j].
    let mut raw = Vec::new();
    let mut a = 0;
    for j in 1..idx.len() {
        if (reference_deg[idx[j]] - reference_deg[idx[j - 1]]).abs() > opts.jump_deg {
            raw.push((a, idx[j - 1]));
            a = idx[j];
        }
    }
    raw.push((a, n - 1));
    raw.into_iter()
        .filter_map(|(a, b)| {
            let (t0, t1) = (t_s[a] + opts.settle_s, t_s[b] - opts.guard_s);
            if t1 - t0 < opts.min_step_s {
                return None;
            }
            let first = (a..=b).find(|&i| t_s[i] >= t0)?;
            let last = (a..=b).rev().find(|&i| t_s[i] <= t1)?;
            Some(Step { first, last, t_start_s: t_s[first], t_end_s: t_s[last] })
        })
        .collect()
}

/// A sensor's error (reading − truth) over one step.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct StepStats {
    /// Mean true angle over the step, degrees.
    pub angle_deg: f64,
    pub mean_error_deg: f64,
    /// Sample standard deviation (n − 1) of the error over the step.
    pub std_error_deg: f64,
    pub samples: usize,
}

/// The error of `sensor_deg` against `truth_deg` over each step.
pub fn step_stats(steps: &[Step], truth_deg: &[f64], sensor_deg: &[f64]) -> Vec<StepStats> {
    steps
        .iter()
        .map(|s| {
            let err: Vec<f64> = s.rows().map(|i| sensor_deg[i] - truth_deg[i]).collect();
            let (mean_error_deg, std_error_deg) = mean_std(&err);
            let truth: Vec<f64> = s.rows().map(|i| truth_deg[i]).collect();
            StepStats { angle_deg: mean_std(&truth).0, mean_error_deg, std_error_deg, samples: err.len() }
        })
        .collect()
}

/// The paper's two static figures (§4.1): the mean of the per-step std
/// (0.0315° for its IMU) and the span of the per-step mean error (1.848°).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct StepSummary {
    pub steps: usize,
    pub mean_std_deg: f64,
    pub min_mean_error_deg: f64,
    pub max_mean_error_deg: f64,
    /// max − min of the per-step mean error: the systematic error's range.
    pub span_deg: f64,
}

pub fn summarize(stats: &[StepStats]) -> Option<StepSummary> {
    if stats.is_empty() {
        return None;
    }
    let mean_std_deg = stats.iter().map(|s| s.std_error_deg).sum::<f64>() / stats.len() as f64;
    let lo = stats.iter().map(|s| s.mean_error_deg).fold(f64::INFINITY, f64::min);
    let hi = stats.iter().map(|s| s.mean_error_deg).fold(f64::NEG_INFINITY, f64::max);
    Some(StepSummary {
        steps: stats.len(),
        mean_std_deg,
        min_mean_error_deg: lo,
        max_mean_error_deg: hi,
        span_deg: hi - lo,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Holds at 30°, 20°, 10° for 4 s each, moving between them at 60 °/s,
    /// sampled at 1 kHz.
    fn staircase() -> (Vec<f64>, Vec<f64>) {
        let mut t = Vec::new();
        let mut r = Vec::new();
        let mut angle = 30.0;
        let mut target = 30.0;
        for k in 0..12_000 {
            let ts = k as f64 * 1e-3;
            if k > 0 && k % 4000 == 0 {
                target -= 10.0;
            }
            if angle > target {
                angle = (angle - 0.06f64).max(target);
            }
            t.push(ts);
            r.push(angle);
        }
        (t, r)
    }

    #[test]
    fn finds_each_hold_and_drops_the_moves() {
        let (t, r) = staircase();
        let steps = detect_steps(&t, &r, &StepOptions::default());
        assert_eq!(steps.len(), 3, "{steps:?}");
        // Each step starts 2 s after its move ends (the move takes 1/6 s)
        // and ends 0.1 s before the next one begins.
        for (i, s) in steps.iter().enumerate() {
            let begin = if i == 0 { 0.0 } else { 4.0 * i as f64 + 10.0 / 60.0 };
            assert!((s.t_start_s - (begin + 2.0)).abs() < 0.004, "{s:?}");
            assert!((s.t_end_s - ((4.0 * (i + 1) as f64).min(11.999) - 0.1)).abs() < 0.004, "{s:?}");
            assert!(s.rows().all(|k| r[k] == 30.0 - 10.0 * i as f64));
        }
    }

    #[test]
    fn per_step_error_and_summary() {
        let (t, truth) = staircase();
        let steps = detect_steps(&t, &truth, &StepOptions::default());
        // Error: a bias of −0.1·step index, and ±0.05 alternating (std of an
        // even number of ±a values is a·√(n/(n−1))).
        let sensor: Vec<f64> =
            truth.iter().enumerate().map(|(k, v)| v - 0.01 * v + if k % 2 == 0 { 0.05 } else { -0.05 }).collect();
        let stats = step_stats(&steps, &truth, &sensor);
        for (s, angle) in stats.iter().zip([30.0, 20.0, 10.0]) {
            assert_eq!(s.angle_deg, angle);
            assert!((s.mean_error_deg + 0.01 * angle).abs() < 1e-4, "{s:?}");
            assert!((s.std_error_deg - 0.05).abs() < 1e-4, "{s:?}");
        }
        let sum = summarize(&stats).unwrap();
        assert!((sum.span_deg - 0.2).abs() < 1e-4 && (sum.mean_std_deg - 0.05).abs() < 1e-4, "{sum:?}");
        assert!(summarize(&[]).is_none());
    }

    #[test]
    fn a_constant_or_ever_moving_signal_has_no_step_shorter_than_the_minimum() {
        let t: Vec<f64> = (0..5000).map(|k| k as f64 * 1e-3).collect();
        let ramp: Vec<f64> = t.iter().map(|x| 60.0 * x).collect();
        assert!(detect_steps(&t, &ramp, &StepOptions::default()).is_empty());
        // 2.5 s of hold: 2 s settle + 0.1 s guard leave 0.4 s, below 1 s.
        let short: Vec<f64> = t.iter().map(|x| if *x < 2.5 { 0.0 } else { 60.0 * x }).collect();
        assert!(detect_steps(&t, &short, &StepOptions::default()).is_empty());
    }
}
