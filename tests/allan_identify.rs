//! The Allan-variance round trip (issue #6, redundant-IMU seed §5.5–5.6,
//! Table 3): `scenarios/allan_static_3h.toml` records three hours static at
//! 100 Hz through the `xsens-mti` IMU model; `testbed allan` then
//! identifies, from the CSV alone, the terms that model was given.
//!
//! What three hours can show. With Table 3's values the bias-instability
//! bump of the Eq. 54 held process lies under the white noise on every axis,
//! and the random walk stays below it at all but the last taus. The record
//! resolves the bias instability of accel x (T = 0.6 s) and accel z
//! (T = 35 s); for the gyros and accel y it only bounds it, and for most
//! axes it bounds the random walk. So the test asks, per axis:
//!
//! - white noise: identified, and the given value inside the reported
//!   interval;
//! - random walk and bias instability: the given value inside the reported
//!   interval, which for a term not identified is `[0, upper limit]`;
//! - bias instability, where identified: within a factor of 1.5;
//! - accel x and accel z: bias instability identified.
//!
//! The intervals are taken at 3 sigma (99.7 %), so that the 18 checks hold
//! together for about 95 % of seeds, not only for this one.

use std::path::PathBuf;

use closed_loop_tests::load;
use cosim::experiments::emulation::COLUMNS as IMU_COLUMNS;
use testbed::commands::allan::{AllanArgs, analyse};
use testbed::commands::run::{RunOptions, run_emulation_scenario};
use testbed::report::allan::AllanReport;

fn scratch(tag: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("allan-identify-{tag}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    dir
}

fn inside(v: f64, [lo, hi]: [f64; 2]) -> bool {
    lo <= v && v <= hi
}

#[test]
fn three_hours_static_identifies_what_table_3_gave() {
    let out = scratch("3h");
    let scenario = load("allan_static_3h.toml");
    let opts = RunOptions { out: out.clone(), ..RunOptions::default() };
    let summary = run_emulation_scenario(&scenario, &opts).expect("emulation runs");
    assert_eq!(summary.samples, 1_080_001);
    // Every column of the recording but its time.
    let columns = IMU_COLUMNS[1..].iter().map(|c| c.to_string()).collect();
    let mut args = AllanArgs::new(out.join("allan_static_3h"), columns);
    args.interval_sigmas = 3.0;
    let reports: Vec<AllanReport> = analyse(&args).expect("allan analyses").into_iter().map(|(r, _)| r).collect();
    let mut failures = Vec::new();
    for r in &reports {
        let g = r.given.as_ref().expect("summary.json says what the column was given");
        let p = &r.params;
        let iv = &r.params_interval.terms;
        println!(
            "{:18} N {:.4e} (given {:.4e}) {:?} | σBI {:?} T {:?} (given {:?}, {:?}) {:?} | K {:?} (given {:.3e}) {:?}",
            r.column,
            p.white_noise.unwrap_or(f64::NAN),
            g.white_noise,
            iv.white_noise,
            p.bias_instability,
            p.bias_instability_tau_s,
            g.bias_instability,
            g.bias_instability_tau_s,
            iv.bias_instability,
            p.random_walk,
            g.random_walk,
            iv.random_walk
        );
        match (p.white_noise, iv.white_noise) {
            (Some(_), Some(i)) if inside(g.white_noise, i) => {}
            _ => failures.push(format!(
                "{}: white noise {:?} {:?} vs {}",
                r.column, p.white_noise, iv.white_noise, g.white_noise
            )),
        }
        if !iv.random_walk.is_some_and(|i| inside(g.random_walk, i)) {
            failures.push(format!("{}: random walk {:?} vs {}", r.column, iv.random_walk, g.random_walk));
        }
        let bi = g.bias_instability.expect("Table 3 gives every axis a bias instability");
        if !iv.bias_instability.is_some_and(|i| inside(bi, i)) {
            failures.push(format!("{}: bias instability {:?} vs {bi}", r.column, iv.bias_instability));
        }
        if let Some(fit) = p.bias_instability {
            if !(fit / bi <= 1.5 && bi / fit <= 1.5) {
                failures.push(format!("{}: bias instability {fit} vs {bi}, beyond a factor of 1.5", r.column));
            }
        }
    }
    for column in ["accel_x_m_per_s2", "accel_z_m_per_s2"] {
        let r = reports.iter().find(|r| r.column == column).unwrap();
        if r.params.bias_instability.is_none() {
            failures.push(format!("{column}: bias instability not identified"));
        }
    }
    let _ = std::fs::remove_dir_all(&out);
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}
