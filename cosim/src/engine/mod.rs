//! One scheduler for every experiment: parts declare their events' rates,
//! the engine steps the physics clock and fires each event when it is due.
//!
//! Each physics step `k` (at `t = k·dt`) has two phases, as a discrete
//! system sampled on a continuous plant (Drake's periodic discrete updates
//! beside its continuous state):
//!
//! 1. **events**: every part, in the order given, handles its events due at
//!    `k`, reading what earlier parts published on the bus at `t` and
//!    publishing its own outputs (a plant its state, a sensor its sample, a
//!    controller its command, a recorder the row);
//! 2. **advance** (not after the last step): every part, in the same order,
//!    integrates from `t` to `t + dt` (the plant steps, an IMU's strapdown
//!    integrates, a controller FMU does its step).
//!
//! A part's event may end the run after the step's events (a robot that
//! fell).

mod clock;

pub use clock::{Clock, Rate};

use crate::RunError;

/// Where the clock is.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Now {
    /// The physics step, from 0.
    pub step: u64,
    pub t_s: f64,
    pub dt_s: f64,
}

/// What an event tells the engine.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Flow {
    Continue,
    /// End the run once this step's events are done.
    Stop,
}

/// One system of an experiment: a plant, a sensor, a controller, a recorder.
/// `B` is the experiment's bus, the signals its parts exchange.
pub trait Part<B> {
    /// This part's events, numbered in this order for [`Part::on_event`].
    fn rates(&self) -> Vec<Rate>;

    /// Event `event` is due at `now`.
    fn on_event(&mut self, event: usize, bus: &mut B, now: &Now) -> Result<Flow, RunError>;

    /// Integrates from `now.t_s` to `now.t_s + now.dt_s`.
    fn advance(&mut self, _bus: &mut B, _now: &Now) -> Result<(), RunError> {
        Ok(())
    }
}

/// How a run ended.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Finished {
    /// Steps whose events ran, t = 0 included.
    pub steps: u64,
    /// Whether a part stopped the run before its end.
    pub stopped: bool,
}

/// Runs `parts` on `bus` for steps `0..=steps` of `dt_s`.
pub fn run<B>(parts: &mut [&mut dyn Part<B>], bus: &mut B, dt_s: f64, steps: u64) -> Result<Finished, RunError> {
    let mut clocks: Vec<Vec<Clock>> =
        parts.iter().map(|p| p.rates().into_iter().map(|r| Clock::new(r, dt_s)).collect()).collect();
    for k in 0..=steps {
        let now = Now { step: k, t_s: k as f64 * dt_s, dt_s };
        let mut stop = false;
        for (part, clocks) in parts.iter_mut().zip(clocks.iter_mut()) {
            for (event, clock) in clocks.iter_mut().enumerate() {
                if clock.due(k) && part.on_event(event, bus, &now)? == Flow::Stop {
                    stop = true;
                }
            }
        }
        if stop || k == steps {
            return Ok(Finished { steps: k + 1, stopped: stop && k < steps });
        }
        for part in parts.iter_mut() {
            part.advance(bus, &now)?;
        }
    }
    unreachable!("the loop returns at its last step")
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Records which of its events fired at which step, and how often it
    /// advanced.
    struct Probe {
        rates: Vec<Rate>,
        stop_at: Option<u64>,
        advanced: u64,
    }

    impl Part<Vec<(u64, &'static str, usize)>> for Probe {
        fn rates(&self) -> Vec<Rate> {
            self.rates.clone()
        }
        fn on_event(
            &mut self,
            event: usize,
            bus: &mut Vec<(u64, &'static str, usize)>,
            now: &Now,
        ) -> Result<Flow, RunError> {
            bus.push((now.step, "probe", event));
            Ok(if self.stop_at == Some(now.step) { Flow::Stop } else { Flow::Continue })
        }
        fn advance(&mut self, _: &mut Vec<(u64, &'static str, usize)>, _: &Now) -> Result<(), RunError> {
            self.advanced += 1;
            Ok(())
        }
    }

    #[test]
    fn events_fire_at_their_rates_in_part_order_and_a_stop_ends_the_run() {
        let mut a = Probe { rates: vec![Rate::EveryStep, Rate::every(0.3)], stop_at: None, advanced: 0 };
        let mut b = Probe { rates: vec![Rate::every(0.2)], stop_at: None, advanced: 0 };
        let mut log = Vec::new();
        let done = run(&mut [&mut a, &mut b], &mut log, 0.1, 6).unwrap();
        assert_eq!(done, Finished { steps: 7, stopped: false });
        assert_eq!(a.advanced, 6, "no advance after the last step");
        let at = |k: u64| log.iter().filter(|e| e.0 == k).map(|e| e.2).collect::<Vec<_>>();
        assert_eq!(at(0), vec![0, 1, 0]);
        assert_eq!(at(3), vec![0, 1]);
        assert_eq!(at(4), vec![0, 0]);
        assert_eq!(at(6), vec![0, 1, 0]);

        let mut c = Probe { rates: vec![Rate::EveryStep], stop_at: Some(2), advanced: 0 };
        let mut log = Vec::new();
        let done = run(&mut [&mut c], &mut log, 0.1, 10).unwrap();
        assert_eq!(done, Finished { steps: 3, stopped: true });
        assert_eq!(c.advanced, 2);
    }
}
