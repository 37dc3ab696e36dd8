//! `bench`: the benchmark harness. Speed figures measured side by side in
//! one invocation, so that the ratios hold on a shared, noisy machine; the
//! Python peers it runs live beside it, in `bench/peers/`.
//!
//! It uses the `testbed` library only for what users' commands also use:
//! scenarios, reports, the FMU build, `testbed run` and `testbed allan`.

mod allan;
mod allan_coverage;
mod fdi;
mod fmu_step;
mod imu;
mod mpc;
mod nav;
mod peer;
mod rtf;

pub use allan::{AllanBench, AllanEndToEnd, allan};
pub use allan_coverage::{AllanCoverage, AxisSpread, CoverageRun, TermCoverage, WidthCoverage, allan_coverage};
pub use fdi::{FdiBench, FdiBenchArgs, FdiTiming, fdi};
pub use fmu_step::{FmuStepBench, Timing, fmu_step};
pub use imu::{ImuBench, imu};
pub use mpc::{HorizonBench, MpcBench, MpcBenchArgs, TickTimes, mpc};
pub use nav::{NavBench, NavTiming, nav};
pub use rtf::{RealTime, RtfBench, RtfBenchArgs, StepRatio, rtf};
