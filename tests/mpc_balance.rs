//! The MPC-ZMP law in closed loop (issue #11): it survives a push the
//! paper's PD law does not, never commands beyond the treads' limits, and
//! stands as quietly.

use closed_loop_tests::{compare_all, load, rms, row, scenario_path, scratch_dir};
use testbed::commands::compare::{CompareOptions, compare};
use testbed::commands::run::{RunOptions, run};

/// `push_recovery` with its impulse set to `impulse_n_s`.
fn pushed(impulse_n_s: f64) -> testbed::scenario::Scenario {
    let text = std::fs::read_to_string(scenario_path("push_recovery.toml")).unwrap();
    assert!(text.contains("impulse_n_s = 100.0"), "the scenario's impulse moved");
    let text = text.replace("impulse_n_s = 100.0", &format!("impulse_n_s = {impulse_n_s:.1}"));
    testbed::scenario::parse(std::path::Path::new("push_recovery.toml"), &text).unwrap_or_else(|e| panic!("{e}"))
}

/// `testbed push-limit` measured PD surviving 148 N·s and falling at 149,
/// the MPC surviving 196 N·s (3 trials each). At 175 N·s, 18 % above the
/// one and 11 % below the other, every PD trial falls and every MPC trial
/// stands.
#[test]
fn the_mpc_survives_a_push_the_pd_law_does_not() {
    let report = compare(&pushed(175.0), &CompareOptions::default()).unwrap();
    let (pd, mpc) = (row(&report, "pd_kf"), row(&report, "mpc_kf"));
    assert_eq!(pd.fell_trials, 3, "PD at 175 N·s: {pd:?}");
    assert_eq!(mpc.fell_trials, 0, "MPC at 175 N·s: {mpc:?}");
    assert_eq!(mpc.mpc_fallbacks, 0, "every MPC tick solved");
}

/// Pushed hard, the MPC runs the treads at their limits and not beyond:
/// |u| ≤ 3 m/s and |Δu| ≤ 200 m/s² · 0.1 s between control ticks, on the
/// recorded commands.
#[test]
fn the_mpc_never_commands_beyond_the_treads_limits() {
    let out = scratch_dir("mpc-limits");
    let opts = RunOptions { out: out.clone(), variants: vec!["mpc_kf".into()], ..RunOptions::default() };
    run(&pushed(190.0), &opts).unwrap();
    let mut reader = csv::Reader::from_path(out.join("push_recovery").join("mpc_kf").join("timeseries.csv")).unwrap();
    let h = reader.headers().unwrap().clone();
    let col = |name: &str| h.iter().position(|c| c == name).unwrap();
    let (t, u, status) = (col("t_s"), col("u_m_per_s"), col("mpc_status"));
    let rows: Vec<(f64, f64, f64)> = reader
        .records()
        .map(|r| r.unwrap())
        .map(|r| (r[t].parse().unwrap(), r[u].parse().unwrap(), r[status].parse().unwrap()))
        .collect();
    let peak = rows.iter().map(|r| r.1.abs()).fold(0.0, f64::max);
    assert!(peak <= 3.0 + 1e-12, "|u| reached {peak} m/s");
    assert!(peak > 2.9, "a 190 N·s push should run the treads at their limit: peak {peak} m/s");
    // One command per 0.1 s tick: successive distinct commands.
    let mut commands: Vec<f64> = rows.iter().map(|r| r.1).collect();
    commands.dedup();
    let worst = commands.windows(2).map(|w| (w[1] - w[0]).abs()).fold(0.0, f64::max);
    assert!(worst <= 20.0 + 1e-9, "a tick changed u by {worst} m/s");
    assert!(rows.iter().all(|r| r.2 <= 1.0), "every tick solved (status 0 or 1)");
    let _ = std::fs::remove_dir_all(&out);
}

/// Quiet standing: the MPC's RMS balance error on `bear_balance` is within
/// 1.1× the PD law's, with the KF (3 trials).
#[test]
fn the_mpc_stands_as_quietly_as_the_pd_law() {
    let report =
        compare(&load("bear_balance.toml"), &CompareOptions { trials: Some(3), ..Default::default() }).unwrap();
    let (pd, mpc) = (rms(&report, "rapier_kf"), rms(&report, "rapier_kf_mpc"));
    assert!(mpc <= 1.1 * pd, "MPC {mpc:e} m vs PD {pd:e} m");
}

/// Every Table 2 row run with the MPC stays up in every trial.
#[test]
fn table_2_with_the_mpc_stays_up() {
    let report = compare_all(&load("paper_table2.toml"));
    let mpc_rows: Vec<_> = report.rows.iter().filter(|r| r.law == "mpc_zmp").collect();
    assert_eq!(mpc_rows.len(), 4);
    for r in mpc_rows {
        assert_eq!(r.fell_trials, 0, "{} fell", r.variant);
        assert_eq!(r.mpc_fallbacks, 0, "{}: {} ticks fell back to PD", r.variant, r.mpc_fallbacks);
        // Against the same row with PD: the MPC is not worse by more than 10 %.
        let pd = row(&report, r.variant.trim_end_matches("_mpc")).rms_m.unwrap();
        assert!(r.rms_m.unwrap() <= 1.1 * pd, "{}: {:e} vs PD {pd:e}", r.variant, r.rms_m.unwrap());
    }
}
