//! The Allan-variance round trip (issues #6 and #14, redundant-IMU paper
//! §5.5–5.6, Table 3): `scenarios/allan_static_3h.toml` records three
//! hours static at 100 Hz through the `xsens-mti` IMU model; `testbed
//! allan` then identifies, from the CSV alone, the terms that model was
//! given.
//!
//! The test asserts only what the coverage study (`bin/bench
//! allan-coverage --runs 100 --seed 1 --sigmas 2,3,4`, BENCHMARKS.md
//! "Allan intervals that cover") found to hold for the vast majority of
//! recordings, not what one lucky draw shows. Per axis:
//!
//! - every term: the given value (0 for quantization and rate ramp, which
//!   the model has not) inside its interval at 3 sigma, whose coverage the
//!   study measured at 96–100 % per term; for the gyros' bias instability
//!   only the upper bound (see below);
//! - white noise: identified, within 0.6 % of the given value (the study's
//!   largest error over 600 axis-runs: 0.41 %, its 99th percentile 0.27 %);
//! - accel x's bias instability (T = 0.6 s, a bump many octaves wide):
//!   its interval at most 3× the given value (the study: at most 2.5×).
//!
//! Together these held in 98 of the study's 100 recordings (seed 36: accel
//! z's white-noise interval misses the given value by 2e-5 of it, the
//! converter's rounding adding 2e-4; seed 76: gyro y keeps a rate ramp
//! whose interval excludes 0 even at 4 sigma).
//!
//! Not asserted, because three hours do not show it: the gyros' bias
//! instability (a 14 % bump at τ ≈ 60 s under 10–40 % bars; kept in 14 %
//! of recordings, then 1.2–10× too large, so that its interval's lower end
//! passes the given value in 2–4 % of them: only the upper bound holds),
//! the identification of accel y's and accel z's bias instability (kept in
//! 23 % and 68 % of recordings) and of any random walk (the
//! accelerometers' trades with a rate ramp over the last, few-degrees-of-
//! freedom taus; the intervals hold either way).
//!
//! `cargo test --release -p closed-loop-tests --test allan_identify --
//! --ignored` runs the same checks over seeds 2000–2020 (or
//! `ALLAN_SEEDS=a-b`) and asserts that they hold for at least 95 % of them.

use std::path::{Path, PathBuf};

use closed_loop_tests::load;
use cosim::experiments::emulation::COLUMNS as IMU_COLUMNS;
use testbed::commands::allan::{AllanArgs, analyse};
use testbed::commands::run::{RunOptions, run_emulation_scenario};
use testbed::report::allan::AllanReport;

/// The interval width asserted, sigma.
const SIGMAS: f64 = 3.0;
/// White noise within this relative error of the given value.
const WHITE_TOLERANCE: f64 = 6e-3;
/// Accel x's bias-instability interval reaches at most this multiple of
/// the given value.
const ACCEL_X_BI_UPPER: f64 = 3.0;

fn scratch(tag: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("allan-identify-{tag}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    dir
}

fn inside(v: f64, [lo, hi]: [f64; 2]) -> bool {
    lo <= v && v <= hi
}

/// Emulates `allan_static_3h` with `seed` (the scenario's when `None`)
/// into `out` and analyses every column at [`SIGMAS`].
fn emulate_and_identify(seed: Option<u64>, out: &Path) -> Vec<AllanReport> {
    let scenario = load("allan_static_3h.toml");
    let opts = RunOptions { out: out.to_path_buf(), seed, ..RunOptions::default() };
    let summary = run_emulation_scenario(&scenario, &opts).expect("emulation runs");
    assert_eq!(summary.samples, 1_080_001);
    // Every column of the recording but its time.
    let columns = IMU_COLUMNS[1..].iter().map(|c| c.to_string()).collect();
    let mut args = AllanArgs::new(out.join("allan_static_3h"), columns);
    args.interval_sigmas = SIGMAS;
    analyse(&args).expect("allan analyses").into_iter().map(|(r, _)| r).collect()
}

/// What the recording must give back; the failures, one line each.
fn failures(reports: &[AllanReport]) -> Vec<String> {
    let mut failures = Vec::new();
    for r in reports {
        let g = r.given.as_ref().expect("summary.json says what the column was given");
        let (p, iv) = (&r.params, &r.params_interval.terms);
        println!(
            "{:18} N {:.5e} (given {:.4e}) {:?} | σBI {:?} T {:?} (given {:?}, {:?}) {:?} | K {:?} (given {:.3e}) {:?} | Q {:?} R {:?}",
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
            iv.random_walk,
            iv.quantization,
            iv.rate_ramp
        );
        let bi = g.bias_instability.expect("Table 3 gives every axis a bias instability");
        let gyro = r.column.starts_with("gyro_");
        for (name, given, interval) in [
            ("quantization", 0.0, iv.quantization),
            ("white noise", g.white_noise, iv.white_noise),
            ("bias instability", bi, iv.bias_instability),
            ("random walk", g.random_walk, iv.random_walk),
            ("rate ramp", 0.0, iv.rate_ramp),
        ] {
            // Three hours only bound the gyros' bias instability.
            let holds = |i: [f64; 2]| if gyro && name == "bias instability" { given <= i[1] } else { inside(given, i) };
            if !interval.is_some_and(holds) {
                failures.push(format!("{}: {name} {interval:?} at {SIGMAS}σ misses {given:e}", r.column));
            }
        }
        match p.white_noise {
            Some(n) if (n / g.white_noise - 1.0).abs() <= WHITE_TOLERANCE => {}
            other => failures.push(format!(
                "{}: white noise {other:?}, not within {:.1} % of {}",
                r.column,
                WHITE_TOLERANCE * 100.0,
                g.white_noise
            )),
        }
        if r.column == "accel_x_m_per_s2" && !iv.bias_instability.is_some_and(|[_, hi]| hi <= ACCEL_X_BI_UPPER * bi) {
            failures.push(format!(
                "{}: bias instability {:?} reaches past {ACCEL_X_BI_UPPER}× {bi}",
                r.column, iv.bias_instability
            ));
        }
    }
    failures
}

#[test]
fn three_hours_static_identifies_what_table_3_gave() {
    let out = scratch("3h");
    let reports = emulate_and_identify(None, &out);
    let _ = std::fs::remove_dir_all(&out);
    let failed = failures(&reports);
    assert!(failed.is_empty(), "{}", failed.join("\n"));
}

/// The checks over many seeds: they must hold for at least 95 % of them.
#[test]
#[ignore = "21 emulations of three hours (≈ 2 min); run with --ignored"]
fn holds_across_seeds() {
    let range = std::env::var("ALLAN_SEEDS").unwrap_or_else(|_| "2000-2020".into());
    let (a, b) = range.split_once('-').expect("ALLAN_SEEDS=first-last");
    let (a, b): (u64, u64) = (a.parse().expect("a seed"), b.parse().expect("a seed"));
    let mut failed_seeds = Vec::new();
    for seed in a..=b {
        let out = scratch(&format!("seed{seed}"));
        let reports = emulate_and_identify(Some(seed), &out);
        let _ = std::fs::remove_dir_all(&out);
        let failed = failures(&reports);
        println!("seed {seed}: {}", if failed.is_empty() { "pass".to_string() } else { failed.join("; ") });
        if !failed.is_empty() {
            failed_seeds.push(seed);
        }
    }
    let n = (b - a + 1) as usize;
    println!("{} of {n} seeds pass; failed: {failed_seeds:?}", n - failed_seeds.len());
    assert!(20 * failed_seeds.len() <= n, "failed seeds {failed_seeds:?} of {n}");
}
