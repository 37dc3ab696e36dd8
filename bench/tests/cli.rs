//! The bench CLI's contract with a user who got something wrong: a message
//! naming the option and what is allowed; exit code 2; no panic.

use std::path::Path;
use std::process::{Command, Output};

fn bench(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_bench")).args(args).output().expect("run bench")
}

fn usage_error(args: &[&str], expected: &[&str]) {
    let out = bench(args);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{args:?}: exit {:?}, stderr {stderr}", out.status.code());
    assert!(!stderr.contains("panicked"), "{args:?}: {stderr}");
    for e in expected {
        assert!(stderr.contains(e), "{args:?}: `{e}` missing from: {stderr}");
    }
}

#[test]
fn bench_mpc_refuses_what_it_cannot_time() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("..");
    let push = root.join("scenarios/push_recovery.toml");
    let rig = root.join("scenarios/impact_at_0deg.toml");
    for (args, expected) in [
        (vec!["--scenario", push.to_str().unwrap(), "--variant", "pd_kf"], "variant `pd_kf` runs the PD law"),
        (
            vec!["--scenario", push.to_str().unwrap(), "--variant", "nope"],
            "no variant named `nope`; allowed: pd_kf, mpc_kf",
        ),
        (vec!["--scenario", rig.to_str().unwrap()], "bench mpc needs a balance scenario"),
        (vec!["--scenario", push.to_str().unwrap(), "--horizon", "1"], "--horizon 1"),
        (vec!["--scenario", push.to_str().unwrap(), "--impulse-n-s=-5"], "--impulse-n-s -5"),
    ] {
        let out = bench(&[&["mpc"][..], &args[..]].concat());
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{args:?}: {stderr}");
        assert!(stderr.contains(expected), "{args:?}: {stderr}");
    }
}

#[test]
fn bench_fdi_refuses_what_it_cannot_time() {
    usage_error(&["fdi", "--tests", "0"], &["--tests 0"]);
    usage_error(&["fdi", "--layout", "cone:3:50"], &["cannot", "4"]);
}
