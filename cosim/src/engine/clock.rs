//! When a part's event falls on the physics clock.

/// How often a part's event happens.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Rate {
    /// At every physics step.
    EveryStep,
    /// At `offset_s + n·period_s` for n = 0, 1, 2, …, each on the first
    /// physics step at or after its instant.
    Periodic { period_s: f64, offset_s: f64 },
}

impl Rate {
    pub fn every(period_s: f64) -> Self {
        Rate::Periodic { period_s, offset_s: 0.0 }
    }
}

/// A [`Rate`] on a physics clock of step `dt_s`.
///
/// A period and offset that are whole numbers of steps (to 1e-9 relative)
/// fire on exact integer steps, `offset + n·stride`, so that rounding never
/// moves a sample however long the run (Drake's integer next-sample rule).
/// Any other period keeps its rate on average: event n falls on the first
/// step at or after its instant, late by less than one step.
///
/// Public, and serializable with its place, for a master that steps outside
/// [`super::run`]: a plant FMU samples its sensors on these same clocks.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub enum Clock {
    EveryStep,
    /// `next` is the next step due: the clock counts up instead of dividing
    /// each step (a 64-bit division costs more than the rest of `due`).
    Stride {
        offset: u64,
        stride: u64,
        next: u64,
    },
    Fractional {
        steps_per_event: f64,
        offset_steps: f64,
        next: u64,
        next_step: u64,
    },
}

/// `x` as a whole number, if it is one to 1e-9 relative.
fn whole(x: f64) -> Option<u64> {
    let n = x.round();
    (n >= 0.0 && (x - n).abs() <= 1e-9 * n.max(1.0) && n < 1e15).then_some(n as u64)
}

impl Clock {
    pub fn new(rate: Rate, dt_s: f64) -> Self {
        match rate {
            Rate::EveryStep => Clock::EveryStep,
            Rate::Periodic { period_s, offset_s } => {
                let (steps, offset) = (period_s / dt_s, offset_s / dt_s);
                match (whole(steps), whole(offset)) {
                    (Some(stride), Some(offset)) if stride >= 1 => Clock::Stride { offset, stride, next: offset },
                    _ => Clock::Fractional {
                        steps_per_event: steps,
                        offset_steps: offset,
                        next: 0,
                        next_step: Self::step_of(steps, offset, 0),
                    },
                }
            }
        }
    }

    fn step_of(steps_per_event: f64, offset_steps: f64, n: u64) -> u64 {
        // The tolerance keeps an instant that lands on a step, up to rounding,
        // on that step.
        (offset_steps + n as f64 * steps_per_event - 1e-9).ceil().max(0.0) as u64
    }

    /// Whether physics step `k` takes the event; called for k = 0, 1, 2, …
    /// in order.
    pub fn due(&mut self, k: u64) -> bool {
        match self {
            Clock::EveryStep => true,
            Clock::Stride { offset, stride, next } => {
                if k == *next {
                    *next += *stride;
                    return true;
                }
                if k < *next {
                    return false;
                }
                // A caller that skipped steps: the answer by arithmetic, and
                // the count picked up after k.
                let due = (k - *offset).is_multiple_of(*stride);
                *next = *offset + ((k - *offset) / *stride + 1) * *stride;
                due
            }
            Clock::Fractional { steps_per_event, offset_steps, next, next_step } => {
                if k < *next_step {
                    return false;
                }
                *next += 1;
                // Never twice on one step, however short the period.
                *next_step = Self::step_of(*steps_per_event, *offset_steps, *next).max(k + 1);
                true
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn steps(rate: Rate, dt: f64, n: u64) -> Vec<u64> {
        let mut c = Clock::new(rate, dt);
        (0..n).filter(|&k| c.due(k)).collect()
    }

    #[test]
    fn a_whole_multiple_fires_on_its_steps_forever() {
        assert_eq!(steps(Rate::every(0.01), 0.001, 35), vec![0, 10, 20, 30]);
        assert_eq!(steps(Rate::Periodic { period_s: 0.01, offset_s: 0.003 }, 0.001, 35), vec![3, 13, 23, 33]);
        // 0.1/0.001 is 100.00000000000001 in floating point: still every 100
        // steps after a billion steps.
        let mut c = Clock::new(Rate::every(0.1), 0.001);
        assert!(matches!(c, Clock::Stride { stride: 100, .. }));
        assert!(c.due(1_000_000_000) && !c.due(1_000_000_001));
    }

    #[test]
    fn any_period_keeps_its_rate_each_event_at_most_a_step_late() {
        // 76 Hz on a 1-ms clock: 13.16 ms apart on average.
        let fired = steps(Rate::every(1.0 / 76.0), 0.001, 10_000);
        assert_eq!(fired.len(), 760);
        for (n, &k) in fired.iter().enumerate() {
            let ideal = n as f64 / 76.0 / 0.001;
            assert!(k as f64 >= ideal - 1e-9 && (k as f64) < ideal + 1.0, "event {n} at step {k}");
        }
        // Faster than the clock: once a step.
        assert_eq!(steps(Rate::every(0.0004), 0.001, 5), vec![0, 1, 2, 3, 4]);
        assert_eq!(steps(Rate::EveryStep, 0.5, 3), vec![0, 1, 2]);
    }
}
