//! The CLI's contract with a user who got something wrong: a message naming
//! the file, line, field and what is allowed; exit code 2; no panic; no run
//! folder touched.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn testbed(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_testbed")).args(args).output().expect("run testbed")
}

fn scratch(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("testbed-cli-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

fn write(dir: &Path, text: &str) -> PathBuf {
    write_bytes(dir, text.as_bytes())
}

fn write_bytes(dir: &Path, bytes: &[u8]) -> PathBuf {
    let path = dir.join("scenario.toml");
    std::fs::write(&path, bytes).unwrap();
    path
}

/// Runs `check` and `run` on `text` and asserts both refuse it with every
/// `expected` fragment in the message.
fn refused(name: &str, text: &str, expected: &[&str]) {
    refused_bytes(name, text.as_bytes(), expected)
}

/// [`refused`] for a file that need not be UTF-8.
fn refused_bytes(name: &str, bytes: &[u8], expected: &[&str]) {
    let dir = scratch(name);
    let path = write_bytes(&dir, bytes);
    let p = path.to_str().unwrap();
    let out_dir = dir.join("runs");
    for args in [vec!["check", p], vec!["run", p, "--out", out_dir.to_str().unwrap()]] {
        let out = testbed(&args);
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{name} {args:?}: exit {:?}, stderr {stderr}", out.status.code());
        assert!(!stderr.contains("panicked"), "{name}: panicked: {stderr}");
        for e in expected {
            assert!(stderr.contains(e), "{name} {args:?}: `{e}` missing from: {stderr}");
        }
    }
    assert!(!out_dir.exists(), "{name}: a refused scenario created {}", out_dir.display());
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn malformed_toml() {
    refused("malformed", "name = \"x\"\n[plant\ndt_s = 0.01\n", &["scenario.toml:2:"]);
}

/// A byte that is not UTF-8 is refused at its line and column, named by
/// the key of its line (or its table), like any other bad input: it used
/// to be "cannot read the scenario" with no position at all.
#[test]
fn bytes_that_are_not_utf8() {
    refused_bytes(
        "not-utf8-value",
        b"name = \"x\"\n[plant]\nmass_kg = 1\xff0.0\n",
        &["scenario.toml:3:12", "field `plant.mass_kg`", "0xFF is not UTF-8"],
    );
    refused_bytes(
        "not-utf8-comment",
        b"name = \"x\"\n[sensor]\n# \xc3\n",
        &["scenario.toml:3:3", "field `sensor`", "0xC3 is not UTF-8"],
    );
    refused_bytes("not-utf8-first", b"\x80# a scenario\nname = \"x\"\n", &["scenario.toml:1:1", "field `name`"]);
    refused_bytes("not-utf8-no-key", b"# nothing but \xfe", &["scenario.toml:1:15", "field `name`"]);
    // A multi-byte character cut short at the end of the file.
    refused_bytes("not-utf8-cut", b"name = \"x\"\ndescription = \"20 \xc2", &["scenario.toml:2:19", "description"]);
}

/// A refusal that `toml` reports by position only names the key there: a
/// header's own table, a missing field with the table it is missing from,
/// a key that is not bare in quotes.
#[test]
fn every_refusal_names_a_key() {
    refused("missing-name", "seed = 1\n", &["scenario.toml:1:1", "field `name`", "missing field `name`"]);
    refused("empty", "", &["scenario.toml:1:1", "field `name`"]);
    refused(
        "missing-variant-name",
        "name = \"x\"\n[[variants]]\ndescription = \"d\"\n",
        &["scenario.toml:2:1", "field `variants[0].name`", "missing field `name`"],
    );
    refused(
        "missing-event-action",
        &format!("{RIG_HEAD}[[events]]\nt_s = 0.0\naction = \"release\"\n[[events]]\nt_s = 1.0\n"),
        &["scenario.toml:7:1", "field `events[1].action`"],
    );
    refused("unknown-table", "name = \"x\"\n[PLANT]\n", &["scenario.toml:2:2", "field `PLANT`", "unknown field"]);
    refused(
        "table-for-array",
        "name = \"x\"\nexperiment = \"pendulum_rig\"\n[rig.imu_size_m]\nx = 1\n",
        &["scenario.toml:3:", "field `rig.imu_size_m`", "takes a value, not a table"],
    );
    refused(
        "quoted-key",
        "name = \"x\"\n[controller]\n\" \" = 1\n",
        &["scenario.toml:3:1", "field `controller.\" \"`", "unknown field ` `"],
    );
    refused(
        "multi-line-array",
        "name = \"x\"\nexperiment = \"pendulum_rig\"\n[rig]\nimu_size_m = [\n  0.1,\n  \"wide\",\n]\n",
        &["scenario.toml:4:", "field `rig.imu_size_m`", "element 2 is string"],
    );
    refused(
        "nested-variant-faults",
        "name = \"x\"\n[[variants]]\nname = \"a\"\n[[variants]]\nname = \"b\"\n[[variants.faults]]\nkind = 1\n",
        &["scenario.toml:7:8", "field `variants[1].faults[0].kind`"],
    );
}

/// A table written as an array is refused: it used to be read field by
/// field in order, the surplus dropped.
#[test]
fn a_table_is_not_an_array() {
    refused(
        "odometry-array",
        "name = \"x\"\nodometry = [0.0, 0.5, 1.0, 1.5, 2.0, 2.5]\n",
        &["scenario.toml:2:12", "field `odometry`", "expected a table"],
    );
    refused(
        "events-arrays",
        &format!("{RIG_HEAD}events = [[0.0, \"hold\", 30.0]]\n"),
        &["scenario.toml:4:11", "field `events`", "expected a table"],
    );
    refused(
        "nav-initial-array",
        &navigation_scenario(
            &NAV_MOTION.replace("[motion.initial]", "[motion]\ninitial = [46.0, 6.7, 1700.0]\n[motion.x]"),
            "",
        ),
        &["scenario.toml:11:11", "field `motion.initial`", "expected a table"],
    );
}

/// Tables and arrays nested hundreds deep are refused at their line, not
/// by a stack overflow; an array of 10^5 numbers where three are expected
/// is refused saying how many it has.
#[test]
fn deep_tables_and_huge_arrays() {
    let deep = vec!["a"; 300].join(".");
    refused(
        "deep-header",
        &format!("name = \"x\"\n[controller.{deep}]\nx = 1\n"),
        &["scenario.toml:2:", "controller.a.a"],
    );
    let inline = format!("{}1{}", "{ a = ".repeat(300), " }".repeat(300));
    refused(
        "deep-inline",
        &format!("name = \"x\"\n[controller]\nx = {inline}\n"),
        &["scenario.toml:3:", "controller.x"],
    );
    let nested = format!("{}1{}", "[".repeat(300), "]".repeat(300));
    refused(
        "deep-array",
        &format!("name = \"x\"\n[imu]\nlever_arm_m = {nested}\n"),
        &["scenario.toml:3:", "imu.lever_arm_m"],
    );
    let huge = (0..100_000).map(|i| i.to_string()).collect::<Vec<_>>().join(", ");
    refused(
        "huge-array",
        &format!("{RIG_HEAD}[imu]\n[imu.gyro]\nbias_constant = [{huge}]\n"),
        &["scenario.toml:6:17", "imu.gyro.bias_constant", "invalid length 100000"],
    );
}

#[test]
fn unknown_key() {
    refused(
        "unknown-key",
        "name = \"x\"\n[plant]\ndt_z = 0.01\n",
        &["scenario.toml:3:1", "plant.dt_z", "unknown field", "`dt_s`"],
    );
}

#[test]
fn wrong_type() {
    refused(
        "wrong-type",
        "name = \"x\"\n[plant]\nmass_kg = \"heavy\"\n",
        &["scenario.toml:3:11", "plant.mass_kg", "invalid type: string \"heavy\", expected a number"],
    );
}

#[test]
fn non_positive_or_nan_dt() {
    for (i, dt) in ["0.0", "-0.01", "nan"].iter().enumerate() {
        refused(
            &format!("dt-{i}"),
            &format!("name = \"x\"\n[plant]\ndt_s = {dt}\n"),
            &["scenario.toml:3:8", "plant.dt_s", "allowed: 0 < dt_s <= 1"],
        );
    }
}

#[test]
fn control_period_not_a_multiple_of_dt() {
    refused(
        "control-period",
        "name = \"x\"\n[controller]\ncontrol_period_s = 0.105\n",
        &["scenario.toml:3:20", "controller.control_period_s", "whole multiple", "0.01 s"],
    );
}

#[test]
fn sample_period_not_a_multiple_of_dt() {
    refused(
        "sample-period",
        "name = \"x\"\n[controller]\nsample_period_s = 0.015\n",
        &["scenario.toml:3:", "controller.sample_period_s", "whole multiple"],
    );
}

#[test]
fn negative_mass_in_a_variant() {
    refused(
        "negative-mass",
        "name = \"x\"\n[[variants]]\nname = \"a\"\n[[variants]]\nname = \"b\"\n[variants.plant]\nmass_kg = -100.0\n",
        &["scenario.toml:7:11", "variants[1].plant.mass_kg", "allowed: 0 < mass_kg <= 1e6"],
    );
}

/// The oracle has nothing to tune: a noise or an offset beside it is
/// refused at its line, not silently dropped.
#[test]
fn a_noise_beside_the_oracle() {
    refused(
        "oracle-noise",
        "name = \"x\"\n[sensor]\nmeasurement = \"true_states\"\nsigma_x_cm_m = 0.01\n",
        &["scenario.toml:4:", "sensor.sigma_x_cm_m", "no effect with measurement = \"true_states\""],
    );
    refused(
        "oracle-offset",
        "name = \"x\"\n[[variants]]\nname = \"o\"\n[variants.sensor]\nmeasurement = \"true_states\"\nimpact_offset_m = 0.17\n",
        &["scenario.toml:6:", "variants[0].sensor.impact_offset_m", "the oracle measures without noise"],
    );
}

/// A `drift_*` key on another estimator, or a window on `drift_kf`, would
/// be ignored: each is refused at its line with what to set.
#[test]
fn drift_keys_need_the_drift_filter() {
    refused(
        "drift-key",
        "name = \"x\"\n[estimator]\ndrift_q = 1e-3\n",
        &["scenario.toml:3:", "estimator.drift_q", "set [estimator] kind = \"drift_kf\""],
    );
    refused(
        "drift-window",
        "name = \"x\"\n[estimator]\nkind = \"drift_kf\"\nraised_window = \"scheduled\"\nraised_r_until_s = 2.0\n",
        &["scenario.toml:4:", "estimator.raised_window", "drift state replaces the window"],
    );
}

#[test]
fn unknown_estimator_kind() {
    refused("estimator-kind", "name = \"x\"\n[estimator]\nkind = \"ekf\"\n", &["estimator.kind", "`steady_state_kf`"]);
}

#[test]
fn duplicate_variant_names() {
    refused(
        "duplicate",
        "name = \"x\"\n[[variants]]\nname = \"a\"\n[[variants]]\nname = \"a\"\n",
        &["scenario.toml:5:", "declared twice"],
    );
}

#[test]
fn unknown_variant_name() {
    let dir = scratch("unknown-variant");
    let path = write(&dir, "name = \"x\"\nduration_s = 1.0\n[[variants]]\nname = \"a\"\n");
    let out_dir = dir.join("runs");
    let out = testbed(&["run", path.to_str().unwrap(), "--variant", "b", "--out", out_dir.to_str().unwrap()]);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{stderr}");
    assert!(stderr.contains("no variant named `b`") && stderr.contains("allowed: a"), "{stderr}");
    assert!(!out_dir.exists());
}

#[test]
fn an_existing_run_folder_is_never_mixed_with_a_new_run() {
    let dir = scratch("existing");
    let path = write(&dir, "name = \"x\"\nduration_s = 1.0\nseed = 1\n");
    let p = path.to_str().unwrap();
    let out_dir = dir.join("runs");
    let o = out_dir.to_str().unwrap();
    assert_eq!(testbed(&["run", p, "--out", o]).status.code(), Some(0));
    let csv = out_dir.join("x").join("timeseries.csv");
    let first = std::fs::read(&csv).unwrap();
    let marker = out_dir.join("x").join("notes.txt");
    std::fs::write(&marker, "mine").unwrap();

    let again = testbed(&["run", p, "--out", o, "--seed", "2"]);
    let stderr = String::from_utf8_lossy(&again.stderr);
    assert_eq!(again.status.code(), Some(2), "{stderr}");
    assert!(stderr.contains("already holds a run") && stderr.contains("--overwrite"), "{stderr}");
    assert_eq!(std::fs::read(&csv).unwrap(), first, "the refused run touched the old CSV");
    assert!(marker.exists());

    let replaced = testbed(&["run", p, "--out", o, "--seed", "2", "--overwrite"]);
    assert_eq!(replaced.status.code(), Some(0));
    assert!(!marker.exists(), "--overwrite mixed the old folder's files into the new run");
    assert_ne!(std::fs::read(&csv).unwrap(), first);
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn run_writes_the_promised_files_and_json() {
    let dir = scratch("files");
    let path = write(
        &dir,
        "name = \"x\"\nduration_s = 6.0\n[[variants]]\nname = \"kf\"\n[[variants]]\nname = \"raw\"\n[variants.estimator]\nkind = \"raw\"\n",
    );
    let out_dir = dir.join("runs");
    let out = testbed(&["run", path.to_str().unwrap(), "--out", out_dir.to_str().unwrap(), "--json"]);
    assert_eq!(out.status.code(), Some(0), "{}", String::from_utf8_lossy(&out.stderr));
    let json: serde_json::Value = serde_json::from_slice(&out.stdout).expect("stdout is JSON");
    assert_eq!(json["runs"].as_array().unwrap().len(), 2);
    for v in ["kf", "raw"] {
        let folder = out_dir.join("x").join(v);
        let header = std::fs::read_to_string(folder.join("timeseries.csv")).unwrap();
        assert!(header.starts_with("t_s,x_cm_true_m,"), "{header:.80}");
        assert_eq!(header.lines().count(), 601 + 1, "6 s at 10 ms plus t = 0 plus the header");
        let svg = std::fs::read_to_string(folder.join("cm_position.svg")).unwrap();
        assert!(svg.contains("<svg") && svg.contains("polyline"), "no traces in the plot");
        let summary: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(folder.join("summary.json")).unwrap()).unwrap();
        assert_eq!(summary["variant"], v);
        assert!(summary["rms_m"].as_f64().unwrap() > 0.0);
        assert_eq!(summary["fell"], false);
    }
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn compare_json_has_the_documented_shape_and_no_nan() {
    let dir = scratch("compare");
    let path = write(
        &dir,
        "name = \"x\"\nduration_s = 6.0\ntrials = 2\n[[variants]]\nname = \"kf\"\npaper_rms_m = 1.32e-3\n[[variants]]\nname = \"falls\"\n[variants.sensor]\nmeasure_velocity = false\n[variants.estimator]\nkind = \"raw\"\n",
    );
    let out = testbed(&["compare", path.to_str().unwrap(), "--json"]);
    assert_eq!(out.status.code(), Some(0), "{}", String::from_utf8_lossy(&out.stderr));
    let text = String::from_utf8(out.stdout).unwrap();
    assert!(!text.to_lowercase().contains("nan"), "{text}");
    let json: serde_json::Value = serde_json::from_str(&text).unwrap();
    let rows = json["rows"].as_array().unwrap();
    let kf = &rows[0];
    for key in ["variant", "rms_m", "rms_m_per_trial", "fell_trials", "failed_trials", "paper_rms_m"] {
        assert!(kf.get(key).is_some(), "row lacks `{key}`: {kf}");
    }
    assert_eq!(kf["paper_rms_m"], 1.32e-3);
    assert_eq!(kf["rms_m_per_trial"].as_array().unwrap().len(), 2);
    let falls = &rows[1];
    assert_eq!(falls["fell_trials"], 2);
    assert!(falls["rms_m"].is_null() && falls["paper_rms_m"].is_null());
    assert!(falls["rms_m_per_trial"].as_array().unwrap().iter().all(|v| v.is_null()));
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn compare_runs_the_named_variants_in_the_order_given() {
    let dir = scratch("compare-variants");
    let path = write(
        &dir,
        "name = \"x\"\nduration_s = 2.0\ntrials = 1\n[[variants]]\nname = \"a\"\n[[variants]]\nname = \"b\"\n[[variants]]\nname = \"c\"\n",
    );
    let p = path.to_str().unwrap();
    let out = testbed(&["compare", p, "--variant", "c", "--variant", "a", "--json"]);
    assert_eq!(out.status.code(), Some(0), "{}", String::from_utf8_lossy(&out.stderr));
    let json: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let names: Vec<&str> = json["rows"].as_array().unwrap().iter().map(|r| r["variant"].as_str().unwrap()).collect();
    assert_eq!(names, ["c", "a"]);
    for (args, expected) in [
        (vec!["--variant", "d"], "no variant named `d`; allowed: a, b, c"),
        (vec!["--variant", "a", "--variant", "a"], "--variant a is given twice"),
    ] {
        let out = testbed(&[&["compare", p][..], &args[..]].concat());
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{stderr}");
        assert!(stderr.contains(expected), "{stderr}");
    }
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn bench_is_not_a_testbed_command() {
    // The benchmark harness is its own binary (bin/bench).
    usage_error(&["bench", "rtf"], &["unrecognized subcommand 'bench'"]);
}

#[test]
fn a_scenario_naming_a_missing_fmu_is_refused() {
    refused(
        "missing-fmu",
        "name = \"x\"\n[controller]\nfmu = \"no/such/BalanceController.fmu\"\n",
        &["scenario.toml:3:7", "controller.fmu", "is not a file", "testbed fmu build"],
    );
}

#[test]
fn fmu_check_refuses_what_is_not_an_fmu() {
    let dir = scratch("fmu-check");
    let missing = dir.join("none.fmu");
    let out = testbed(&["fmu", "check", missing.to_str().unwrap()]);
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("no such FMU file"));
    let junk = dir.join("junk.fmu");
    std::fs::write(&junk, b"this is not a zip archive").unwrap();
    let out = testbed(&["fmu", "check", junk.to_str().unwrap()]);
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert_eq!(out.status.code(), Some(1), "{stdout}");
    assert!(stdout.contains("FAIL load") && stdout.contains("FMU check FAILED"), "{stdout}");
    assert!(!String::from_utf8_lossy(&out.stderr).contains("panicked"));
    let _ = std::fs::remove_dir_all(&dir);
}

const RIG_HEAD: &str = "name = \"r\"\nexperiment = \"pendulum_rig\"\nduration_s = 2.0\n";

#[test]
fn a_pin_that_is_not_at_a_hole() {
    refused(
        "pin-hole",
        &format!("{RIG_HEAD}[[events]]\nt_s = 0.0\naction = \"insert_pin\"\nhole_deg = 45.0\n"),
        &["scenario.toml:7:12", "events[0].hole_deg", "not a hole", "multiples of 10°"],
    );
    refused(
        "pin-range",
        &format!("{RIG_HEAD}[[events]]\nt_s = 0.0\naction = \"insert_pin\"\nhole_deg = 120.0\n"),
        &["events[0].hole_deg", "not a hole"],
    );
}

#[test]
fn a_release_that_puts_the_link_inside_a_pin() {
    refused(
        "inside-pin",
        &format!(
            "{RIG_HEAD}[[events]]\nt_s = 0.0\naction = \"hold\"\nangle_deg = 3.0\n[[events]]\nt_s = 0.0\naction = \"insert_pin\"\nhole_deg = 0.0\n[[events]]\nt_s = 1.0\naction = \"release\"\n"
        ),
        &["scenario.toml:14:", "events[2].action", "inside the pin at 0°", "5.98°"],
    );
}

#[test]
fn zero_or_negative_lengths_and_masses() {
    for (field, value) in
        [("link_length_m", "0.0"), ("link_width_m", "-0.01"), ("imu_mass_kg", "-1.0"), ("density_kg_per_m3", "0")]
    {
        refused(
            &format!("rig-{field}"),
            &format!("{RIG_HEAD}[rig]\n{field} = {value}\n"),
            &["scenario.toml:5:", &format!("rig.{field}"), "allowed: a finite number > 0"],
        );
    }
    refused(
        "bear-mass",
        "name = \"x\"\n[plant]\ntruth = \"rapier\"\nbase_mass_kg = -5.0\n",
        &["scenario.toml:4:", "plant.base_mass_kg", "allowed: a finite number > 0"],
    );
}

#[test]
fn a_restitution_outside_0_1() {
    refused(
        "restitution",
        &format!("{RIG_HEAD}[rig]\nrestitution = 1.5\n"),
        &["scenario.toml:5:15", "rig.restitution", "0 ..= 1"],
    );
}

#[test]
fn a_schedule_out_of_order() {
    refused(
        "order",
        &format!(
            "{RIG_HEAD}[[events]]\nt_s = 2.0\naction = \"hold\"\nangle_deg = 10.0\n[[events]]\nt_s = 1.0\naction = \"release\"\n"
        ),
        &["scenario.toml:9:7", "events[1].t_s", "comes before the previous event", "time order"],
    );
}

/// An event says only what its action takes and happens within the run;
/// a sweep makes more than one hold, a bounded number of them, all within
/// the run. Each used to be let through and ignored (a step of 1e-300° did
/// not return).
#[test]
fn rig_events_say_only_what_they_do() {
    let event = |rest: &str| format!("{RIG_HEAD}[[events]]\nt_s = 0.0\n{rest}");
    refused(
        "hold-dwell",
        &event("action = \"hold\"\nangle_deg = 10.0\ndwell_s = 3.0\n"),
        &["scenario.toml:8:11", "events[0].dwell_s", "does not belong to a `hold` event", "`angle_deg`"],
    );
    refused(
        "release-angle",
        &event("action = \"release\"\nangle_deg = 10.0\n"),
        &["events[0].angle_deg", "does not belong to a `release` event; it takes no other key"],
    );
    refused(
        "pin-needs-hole",
        &event("action = \"insert_pin\"\n"),
        &["events[0].action", "`insert_pin` needs `hole_deg`"],
    );
    refused(
        "after-the-end",
        &event("action = \"hold\"\nangle_deg = 10.0\n[[events]]\nt_s = 2.5\naction = \"release\"\n"),
        &["scenario.toml:9:7", "events[1].t_s", "after the run ends", "0 ..= duration_s (2)"],
    );
    let sweep = |from: &str, step: &str, dwell: &str| {
        event(&format!("action = \"sweep\"\nfrom_deg = {from}\nto_deg = 10.0\nstep_deg = {step}\ndwell_s = {dwell}\n"))
    };
    refused("sweep-one-hold", &sweep("10.0", "5.0", "1.0"), &["scenario.toml:8:10", "events[0].to_deg", "one hold"]);
    refused(
        "sweep-tiny-step",
        &sweep("-10.0", "1e-300", "1.0"),
        &["scenario.toml:9:12", "events[0].step_deg", "at most 10000 holds"],
    );
    refused(
        "sweep-past-the-end",
        &sweep("-10.0", "5.0", "1.0"),
        &["scenario.toml:10:11", "events[0].dwell_s", "last hold starts at 4 s, after the run ends"],
    );
}

/// An angle is at most a turn either way: 1e16° is a slip, and has lost
/// the precision of a degree.
#[test]
fn angles_are_at_most_a_turn() {
    refused(
        "roll-huge",
        &format!("{RIG_HEAD}[imu]\n[imu.orientation]\nroll_deg = -8240303088570115\n"),
        &["scenario.toml:6:12", "imu.orientation.roll_deg", "allowed: -360 ..= 360 degrees"],
    );
    refused(
        "trajectory-yaw",
        "name = \"x\"\nexperiment = \"imu_emulation\"\n[trajectory]\nyaw_deg = 720.0\n[imu]\n",
        &["scenario.toml:4:11", "trajectory.yaw_deg", "720 is out of range"],
    );
}

#[test]
fn rig_and_balance_tables_do_not_mix() {
    refused("mix-a", &format!("{RIG_HEAD}[plant]\nmass_kg = 1.0\n"), &["`plant` belongs to balance experiments"]);
    refused("mix-b", "name = \"x\"\n[rig]\nrestitution = 0.5\n", &["`rig` belongs to pendulum_rig experiments"]);
    refused(
        "mix-c",
        "name = \"x\"\n[plant]\nbase_mass_kg = 5.0\n",
        &["plant.base_mass_kg", "applies to truth = \"rapier\" only"],
    );
}

#[test]
fn a_rig_run_writes_the_impact_summary() {
    let dir = scratch("rig-run");
    let path = write(
        &dir,
        &format!(
            "{RIG_HEAD}[[events]]\nt_s = 0.0\naction = \"hold\"\nangle_deg = 90.0\n[[events]]\nt_s = 0.0\naction = \"insert_pin\"\nhole_deg = 0.0\n[[events]]\nt_s = 0.2\naction = \"release\"\n"
        ),
    );
    let out_dir = dir.join("runs");
    let out = testbed(&["run", path.to_str().unwrap(), "--out", out_dir.to_str().unwrap(), "--json"]);
    assert_eq!(out.status.code(), Some(0), "{}", String::from_utf8_lossy(&out.stderr));
    let s: serde_json::Value = serde_json::from_slice(&out.stdout).expect("JSON summary");
    for key in [
        "release_time_s",
        "impact_time_s",
        "fall_time_analytic_s",
        "impact_impulse_n_s",
        "rest_angle_deg",
        "rebound_ratio",
    ] {
        assert!(s.get(key).is_some(), "summary lacks {key}: {s}");
    }
    assert!(s["impact_time_s"].as_f64().unwrap() > 0.2);
    let csv = std::fs::read_to_string(out_dir.join("r/timeseries.csv")).unwrap();
    assert!(
        csv.starts_with("t_s,theta_true_deg,omega_true_deg_per_s,theta_encoder_deg,theta_imu_deg,theta_imu_aware_deg,gyro_x_deg_per_s,gyro_y_deg_per_s,gyro_z_deg_per_s,accel_x_m_per_s2,accel_y_m_per_s2,accel_z_m_per_s2,contact_force_n,contact_impulse_n_s")
    );
    assert!(out_dir.join("r/angle.svg").is_file() && out_dir.join("r/summary.json").is_file());
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn an_unstable_run_stops_naming_time_and_cause_and_keeps_the_csv() {
    // A 50-ms step with a perfectly elastic pin gains energy at every strike.
    let dir = scratch("unstable");
    let path = write(
        &dir,
        &format!(
            "{RIG_HEAD}[rig]\ndt_s = 0.05\nrestitution = 1.0\n[encoder]\nsample_period_s = 0.05\n[[events]]\nt_s = 0.0\naction = \"hold\"\nangle_deg = 90.0\n[[events]]\nt_s = 0.0\naction = \"insert_pin\"\nhole_deg = 0.0\n[[events]]\nt_s = 0.1\naction = \"release\"\n"
        ),
    );
    let out_dir = dir.join("runs");
    let out = testbed(&["run", path.to_str().unwrap(), "--out", out_dir.to_str().unwrap()]);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(1), "{stderr}");
    assert!(
        stderr.contains("energy grew") && stderr.contains("at t = ") && stderr.contains("timeseries.csv"),
        "{stderr}"
    );
    assert!(!stderr.contains("panicked"));
    let csv = std::fs::read_to_string(out_dir.join("r/timeseries.csv")).unwrap();
    assert!(csv.lines().count() > 3, "the rows up to the failure are kept");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn imu_presets_and_their_overrides_are_checked() {
    refused(
        "imu-preset",
        &format!("{RIG_HEAD}[imu]\npreset = \"mpu-6050\"\n"),
        &["scenario.toml:5:10", "imu.preset", "unknown variant `mpu-6050`", "`xsens-mti`, `3dm-gx1`, `ideal`"],
    );
    refused(
        "imu-density",
        &format!("{RIG_HEAD}[imu]\npreset = \"xsens-mti\"\n[imu.gyro]\nwhite_noise_density = -1e-3\n"),
        &["scenario.toml:7:23", "imu.gyro.white_noise_density", "out of range", ">= 0"],
    );
    refused(
        "imu-axes",
        &format!("{RIG_HEAD}[imu]\n[imu.accel]\nbias_constant = [0.1, 0.2]\n"),
        &["scenario.toml:6:17", "imu.accel.bias_constant", "an array of 3 numbers"],
    );
    refused(
        "imu-period",
        &format!("{RIG_HEAD}[imu]\n[imu.accel]\nbias_instability_period_s = 0.0\n"),
        &["imu.accel", "bias_instability_period_s", "out of range"],
    );
}

#[test]
fn a_run_too_long_to_record_is_refused_up_front() {
    refused("too-long", "name = \"x\"\nduration_s = 1e308\n", &["plant.dt_s", "steps; allowed: at most 1e8 steps"]);
    refused(
        "too-fine",
        "name = \"x\"\n[plant]\ndt_s = 1e-12\n",
        &["scenario.toml:3:8", "plant.dt_s", "at most 1e8 steps"],
    );
    refused("rig-too-long", &format!("{RIG_HEAD}[rig]\ndt_s = 1e-9\n"), &["rig.dt_s", "at most 1e8 steps"]);
    // An emulation records a row a sample: 1e12 s at 100 Hz used to be let
    // through.
    let emulation = "name = \"x\"\nexperiment = \"imu_emulation\"\nduration_s = 1e12\n[imu]\n";
    refused("emulation-too-long", emulation, &["scenario.toml:4:1", "imu.sample_period_s", "at most 1e8 steps"]);
    for period in ["0.0", "-0.0", "nan", "64257690667497701"] {
        refused(
            "emulation-period",
            &format!("{emulation}sample_period_s = {period}\n"),
            &["scenario.toml:5:19", "imu.sample_period_s", "is out of range; allowed: "],
        );
    }
    refused(
        "emulation-period-long",
        &format!("{emulation}sample_period_s = 2.0\n"),
        &["scenario.toml:5:19", "imu.sample_period_s", "allowed: 0 < sample_period_s <= 1 s"],
    );
    refused(
        "emulation-too-fine",
        &format!("{emulation}sample_period_s = 0.01\n"),
        &["scenario.toml:5:19", "imu.sample_period_s", "raise sample_period_s or shorten duration_s"],
    );
}

#[test]
fn absurd_sizes_are_refused_with_readable_numbers() {
    refused(
        "huge-link",
        "name = \"x\"\n[plant]\nlink_length_m = 1e300\n",
        &["scenario.toml:3:17", "plant.link_length_m", "1e300 is out of range", "<= 1000"],
    );
    let dir = scratch("trials");
    let path = write(&dir, "name = \"x\"\nduration_s = 1.0\n");
    let out = testbed(&["compare", path.to_str().unwrap(), "--trials", "1000000"]);
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("allowed: 1 ..= 100000"));
}

#[test]
fn a_folder_that_is_not_a_run_is_never_removed() {
    let dir = scratch("not-a-run");
    let path = write(&dir, "name = \"x\"\nduration_s = 1.0\n");
    let out_dir = dir.join("runs");
    std::fs::create_dir_all(out_dir.join("x")).unwrap();
    std::fs::write(out_dir.join("x").join("notes.txt"), "precious").unwrap();
    let out = testbed(&["run", path.to_str().unwrap(), "--out", out_dir.to_str().unwrap(), "--overwrite"]);
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("holds no run of this tool"));
    assert_eq!(std::fs::read_to_string(out_dir.join("x").join("notes.txt")).unwrap(), "precious");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn check_describes_a_rig_scenario() {
    let dir = scratch("check-rig");
    let path = write(
        &dir,
        &format!(
            "{RIG_HEAD}[[events]]\nt_s = 0.0\naction = \"hold\"\nangle_deg = 30.0\n[[events]]\nt_s = 0.5\naction = \"release\"\n"
        ),
    );
    let out = testbed(&["check", path.to_str().unwrap()]);
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert_eq!(out.status.code(), Some(0));
    assert!(stdout.contains("pendulum rig") && stdout.contains("2 event(s)") && stdout.contains("Release"), "{stdout}");
    let _ = std::fs::remove_dir_all(&dir);
}

/// Writes `text` as `<name>.csv` in a fresh scratch folder.
fn csv(name: &str, text: &str) -> (PathBuf, PathBuf) {
    let dir = scratch(name);
    let path = dir.join(format!("{name}.csv"));
    std::fs::write(&path, text).unwrap();
    (dir, path)
}

/// A clean 100 Hz series of `n` rows: `t_s,g` with an irregular `g`.
fn series_text(n: usize) -> String {
    let mut s = String::from("t_s,g\n");
    for i in 0..n {
        s.push_str(&format!("{},{}\n", i as f64 / 100.0, ((i * 7919) % 101) as f64 / 101.0));
    }
    s
}

/// `testbed <cmd> ...` exits 2 with every `expected` piece in its message,
/// writes no output folder, and does not panic.
fn tool_refuses(args: &[&str], out: &Path, expected: &[&str]) {
    let mut all: Vec<&str> = args.to_vec();
    let out_s = out.to_str().unwrap();
    all.extend(["--out", out_s]);
    let o = testbed(&all);
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{args:?}: {stderr}");
    assert!(!stderr.contains("panicked"), "{stderr}");
    for e in expected {
        assert!(stderr.contains(e), "{args:?}: `{e}` not in: {stderr}");
    }
    assert!(!out.exists(), "{args:?} wrote {}", out.display());
}

/// `t_s,g` at 100 Hz, `n` rows; `cell(i)` writes row `i`'s `g` (and may
/// shift its time to make the base uneven).
fn series_with(n: usize, cell: impl Fn(usize) -> (f64, String)) -> String {
    let mut s = String::from("t_s,g\n");
    for i in 0..n {
        let (t, g) = cell(i);
        s.push_str(&format!("{t},{g}\n"));
    }
    s
}

fn irregular(i: usize) -> String {
    (((i * 7919) % 101) as f64 / 101.0).to_string()
}

#[test]
fn allan_refuses_bad_series_saying_what_and_where() {
    let (dir, good) = csv("allan-good", &series_text(200));
    let good_s = good.to_str().unwrap();
    let out = dir.join("out");
    let refuses = |name: &str, text: &str, extra: &[&str], expected: &[&str]| {
        let (_, p) = csv(name, text);
        let mut args = vec!["allan", p.to_str().unwrap(), "--column", "g"];
        args.extend(extra);
        tool_refuses(&args, &out, expected);
    };
    tool_refuses(&["allan", good_s, "--column", "gyro"], &out, &["no column `gyro`", "the file has: t_s, g"]);
    let t = |i: usize| i as f64 / 100.0;
    refuses("allan-constant", &series_with(200, |i| (t(i), "0.5".into())), &[], &["every sample equals 0.5"]);
    refuses("allan-short", &series_text(20), &[], &["20 samples", "fewer than the 32"]);
    let nan = |i: usize| (t(i), if i == 50 { "NaN".into() } else { irregular(i) });
    refuses("allan-nan", &series_with(200, nan), &[], &["row 52", "column `g`", "NaN or missing"]);
    let gap = |i: usize| (t(i), if i == 70 { String::new() } else { irregular(i) });
    refuses("allan-gap", &series_with(200, gap), &[], &["row 72", "NaN or missing"]);
    let text = |i: usize| (t(i), if i == 9 { "abc".into() } else { irregular(i) });
    refuses("allan-text", &series_with(200, text), &[], &["row 11", "`abc` is not a number"]);
    let shifted = |i: usize| (if i < 100 { t(i) } else { t(i) + 0.004 }, irregular(i));
    let uneven = series_with(200, shifted);
    refuses("allan-uneven", &uneven, &[], &["uneven", "row 102", "refused, not resampled", "--rate"]);
    tool_refuses(&["allan", good_s, "--column", "g", "--rate=-5"], &out, &["sample rate -5 Hz", "> 0"]);
    tool_refuses(&["allan", "/nonexistent/x.csv", "--column", "g"], &out, &["no such file or folder"]);
    // --rate takes the rows as evenly spaced: the uneven file then analyses.
    let (_, p) = csv("allan-uneven-rate", &uneven);
    let o = testbed(&[
        "allan",
        p.to_str().unwrap(),
        "--column",
        "g",
        "--rate",
        "100",
        "--json",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(0), "{}", String::from_utf8_lossy(&o.stderr));
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert!(v["adev"].as_array().is_some_and(|a| !a.is_empty()) && v["params"].get("bias_instability_tau_s").is_some());
    assert_eq!(v["rate_from"], "--rate");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn characterize_refuses_bad_recordings_saying_what_and_where() {
    let dir = scratch("char-bad");
    let out = dir.join("out");
    let row = |i: usize, imu: &str| format!("{},{},{}\n", i as f64 / 1000.0, 10.0 + (i % 7) as f64 * 1e-3, imu);
    let mut no_sensor = String::from("t_s,theta_true_deg,other\n");
    for i in 0..200 {
        no_sensor.push_str(&row(i, "1"));
    }
    let (_, p) = csv("char-nosensor", &no_sensor);
    tool_refuses(&["characterize", p.to_str().unwrap()], &out, &["neither the encoder column", "--encoder / --imu"]);
    let mut nan = String::from("t_s,theta_true_deg,theta_imu_deg\n");
    for i in 0..200 {
        nan.push_str(&row(i, if i == 10 { "NaN" } else { "10.01" }));
    }
    let (_, p) = csv("char-nan", &nan);
    tool_refuses(&["characterize", p.to_str().unwrap()], &out, &["row 12", "theta_imu_deg", "NaN or missing"]);
    let mut short = String::from("t_s,theta_true_deg,theta_imu_deg\n");
    for i in 0..20 {
        short.push_str(&row(i, "10.01"));
    }
    let (_, p) = csv("char-short", &short);
    tool_refuses(&["characterize", p.to_str().unwrap()], &out, &["fewer than the 100"]);
    let mut uneven = String::from("t_s,theta_true_deg,theta_imu_deg\n");
    for i in 0..200 {
        let t = if i < 50 { i as f64 / 1000.0 } else { i as f64 / 1000.0 + 0.0005 };
        uneven.push_str(&format!("{t},{},10.01\n", 10.0 + (i % 7) as f64 * 1e-3));
    }
    let (_, p) = csv("char-uneven", &uneven);
    tool_refuses(&["characterize", p.to_str().unwrap()], &out, &["uneven", "row 52", "refused, not resampled"]);
    let mut constant = String::from("t_s,theta_true_deg,theta_imu_deg\n");
    for i in 0..200 {
        constant.push_str(&row(i, "10.01"));
    }
    let (_, p) = csv("char-constant", &constant);
    tool_refuses(&["characterize", p.to_str().unwrap()], &out, &["every sample equals"]);
    let _ = std::fs::remove_dir_all(&dir);
}

const BEAR_IMU_HEAD: &str =
    "name = \"b\"\nduration_s = 1.0\n[plant]\ntruth = \"rapier\"\n[sensor]\nmeasurement = \"imu_odometry\"\n";

#[test]
fn imu_measurement_is_refused_where_it_cannot_work() {
    refused(
        "imu-analytic",
        "name = \"b\"\nduration_s = 1.0\n[sensor]\nmeasurement = \"imu_odometry\"\n",
        &["sensor.measurement", "needs plant.truth = \"rapier\"", "`nonlinear`"],
    );
    refused(
        "imu-unused",
        "name = \"b\"\nduration_s = 1.0\n[plant]\ntruth = \"rapier\"\n[imu]\npreset = \"3dm-gx1\"\n",
        &["scenario.toml:5:1", "no variant measures with an IMU", "measurement = \"imu_odometry\""],
    );
    refused(
        "imu-variant-direct",
        "name = \"b\"\nduration_s = 1.0\n[plant]\ntruth = \"rapier\"\n[[variants]]\nname = \"v\"\n[variants.imu]\npreset = \"ideal\"\n",
        &["variants.imu", "variant `v` measures with `direct_states`"],
    );
    refused(
        "imu-measurement-name",
        "name = \"b\"\n[sensor]\nmeasurement = \"gps\"\n",
        &[
            "scenario.toml:3:15",
            "sensor.measurement",
            "unknown variant `gps`",
            "`direct_states`, `true_states`, `imu_odometry`, `imu_array`",
        ],
    );
}

#[test]
fn a_bear_imu_mount_is_checked() {
    refused(
        "imu-body",
        &format!("{BEAR_IMU_HEAD}[imu]\nbody = \"wheel\"\n"),
        &["scenario.toml:8:8", "imu.body", "no body `wheel`", "allowed: body"],
    );
    // Rolled 90°: the sensor's z lies along the link, across the hinge.
    refused(
        "imu-orientation",
        &format!("{BEAR_IMU_HEAD}[imu]\norientation = {{ roll_deg = 90.0, pitch_deg = 0.0, yaw_deg = 0.0 }}\n"),
        &["imu.orientation", "sensor z axis lies along the BEAR's hinge"],
    );
    refused(
        "imu-bear-noise",
        &format!("{BEAR_IMU_HEAD}[imu]\n[imu.accel]\nwhite_noise_density = -0.1\n"),
        &["imu.accel.white_noise_density", "out of range"],
    );
    refused(
        "imu-bear-preset",
        &format!("{BEAR_IMU_HEAD}[imu]\npreset = \"adxl\"\n"),
        &["imu.preset", "unknown variant `adxl`"],
    );
}

#[test]
fn a_raised_r_window_is_checked() {
    refused(
        "raised-r-no-window",
        "name = \"b\"\n[estimator]\nraised_r_x_cm_m2 = 0.03\n",
        &[
            "scenario.toml:3:1",
            "estimator.raised_r_x_cm_m2",
            "no effect while raised_window = \"none\"",
            "\"scheduled\"",
        ],
    );
    refused(
        "raised-r-no-end",
        "name = \"b\"\n[estimator]\nraised_window = \"scheduled\"\nraised_r_x_cm_m2 = 0.03\n",
        &["estimator.raised_r_until_s", "> raised_r_from_s (0 s)"],
    );
    refused(
        "raised-r-backwards",
        "name = \"b\"\n[estimator]\nraised_window = \"scheduled\"\nraised_r_from_s = 5.0\nraised_r_until_s = 2.0\n",
        &["scenario.toml:5:20", "estimator.raised_r_until_s", "> raised_r_from_s (5 s)"],
    );
    refused(
        "trigger-no-hold",
        "name = \"b\"\n[estimator]\nraised_window = \"nis_triggered\"\nraised_r_until_s = 2.0\nraised_r_nis_threshold = 200.0\n",
        &["estimator.raised_r_hold_s", "> 0 while raised_window = \"nis_triggered\""],
    );
    refused(
        "trigger-bad-threshold",
        "name = \"b\"\n[estimator]\nraised_window = \"nis_triggered\"\nraised_r_until_s = 2.0\nraised_r_nis_threshold = -1.0\nraised_r_hold_s = 1.0\n",
        &["scenario.toml:5:26", "estimator.raised_r_nis_threshold", ">= 0"],
    );
    refused(
        "trigger-no-threshold",
        "name = \"b\"\n[estimator]\nraised_window = \"nis_triggered\"\nraised_r_until_s = 2.0\nraised_r_hold_s = 0.5\n",
        &["estimator.raised_r_nis_threshold", "> 0 while raised_window"],
    );
    refused(
        "trigger-on-a-schedule",
        "name = \"b\"\n[estimator]\nraised_window = \"scheduled\"\nraised_r_until_s = 2.0\nraised_r_delay_s = 0.5\n",
        &["scenario.toml:5:1", "estimator.raised_r_delay_s", "set raised_window = \"nis_triggered\""],
    );
    refused(
        "raised-q-negative",
        "name = \"b\"\n[estimator]\nraised_window = \"scheduled\"\nraised_r_until_s = 2.0\nraised_q = -1e-3\n",
        &["scenario.toml:5:12", "estimator.raised_q", ">= 0"],
    );
    refused(
        "raised-r-negative",
        "name = \"b\"\n[estimator]\nraised_window = \"scheduled\"\nraised_r_until_s = 2.0\nraised_r_x_cm_m2 = -1.0\n",
        &["estimator.raised_r_x_cm_m2", "> 0"],
    );
    refused(
        "raised-window-name",
        "name = \"b\"\n[estimator]\nraised_window = \"sometimes\"\n",
        &["scenario.toml:3:17", "estimator.raised_window", "unknown variant `sometimes`", "`nis_triggered`"],
    );
}

/// A sensor slower than its recording (each sample held for 10 rows) is
/// analysed on its own samples at its own rate, and the report says so.
#[test]
fn allan_reads_a_held_column_at_the_sensors_rate() {
    let text = series_with(800, |i| (i as f64 / 1000.0, irregular(i / 10)));
    let (dir, p) = csv("allan-held", &text);
    let out = dir.join("out");
    let o = testbed(&["allan", p.to_str().unwrap(), "--column", "g", "--json", "--out", out.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(0), "{}", String::from_utf8_lossy(&o.stderr));
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(v["held_rows"], 10);
    assert_eq!(v["n_samples"], 80);
    assert!((v["rate_hz"].as_f64().unwrap() - 100.0).abs() < 1e-9, "{}", v["rate_hz"]);
    assert!((v["taus_s"][0].as_f64().unwrap() - 0.01).abs() < 1e-12);
    let _ = std::fs::remove_dir_all(&dir);
}

/// One short scenario of each kind of experiment.
const KINDS: [(&str, &str); 3] = [
    ("balance", "name = \"k\"\nduration_s = 1.0\ntrials = 1\n"),
    (
        "pendulum_rig",
        "name = \"k\"\nexperiment = \"pendulum_rig\"\nduration_s = 0.5\n[[events]]\nt_s = 0.0\naction = \"hold\"\nangle_deg = 30.0\n[[events]]\nt_s = 0.1\naction = \"release\"\n",
    ),
    (
        "imu_emulation",
        "name = \"k\"\nexperiment = \"imu_emulation\"\nduration_s = 2.0\n[imu]\npreset = \"xsens-mti\"\n",
    ),
];

/// Every scenario subcommand on every kind of experiment either runs it or
/// refuses it, saying why, with the exit code of bad input.
#[test]
fn every_subcommand_runs_or_refuses_every_kind_of_experiment() {
    for (kind, text) in KINDS {
        let dir = scratch(&format!("kinds-{kind}"));
        let path = write(&dir, text);
        let p = path.to_str().unwrap();
        let out_dir = dir.join("runs");
        let o = out_dir.to_str().unwrap();

        let check = testbed(&["check", p]);
        let stdout = String::from_utf8_lossy(&check.stdout);
        assert_eq!(check.status.code(), Some(0), "check {kind}: {}", String::from_utf8_lossy(&check.stderr));
        assert!(stdout.contains(&format!("ok — {kind}")), "check {kind}: {stdout}");

        let run = testbed(&["run", p, "--out", o, "--json"]);
        assert_eq!(run.status.code(), Some(0), "run {kind}: {}", String::from_utf8_lossy(&run.stderr));
        let summary: serde_json::Value = serde_json::from_slice(&run.stdout).expect("run --json prints JSON");
        assert_eq!(summary["scenario"], "k", "run {kind}: {summary}");
        assert!(out_dir.join("k").join("summary.json").is_file(), "run {kind} wrote no summary");

        let compare = testbed(&["compare", p, "--json"]);
        let stderr = String::from_utf8_lossy(&compare.stderr);
        if kind == "balance" {
            assert_eq!(compare.status.code(), Some(0), "compare {kind}: {stderr}");
            let report: serde_json::Value = serde_json::from_slice(&compare.stdout).unwrap();
            assert_eq!(report["rows"].as_array().unwrap().len(), 1, "compare {kind}: {report}");
        } else {
            assert_eq!(compare.status.code(), Some(2), "compare {kind} should be refused: {stderr}");
            assert!(
                stderr.contains(&format!("experiment is `{kind}`")) && stderr.contains("testbed run"),
                "compare {kind}: {stderr}"
            );
            assert!(compare.stdout.is_empty(), "compare {kind} printed {:?}", String::from_utf8_lossy(&compare.stdout));
        }
        if kind != "balance" {
            for extra in [["--variant", "a"], ["--controller-fmu", "x.fmu"]] {
                let again = testbed(&["run", p, "--out", dir.join("other").to_str().unwrap(), extra[0], extra[1]]);
                let stderr = String::from_utf8_lossy(&again.stderr);
                assert_eq!(again.status.code(), Some(2), "run {kind} {extra:?}: {stderr}");
                assert!(stderr.contains("has no variants and no controller"), "run {kind} {extra:?}: {stderr}");
            }
        }
        let _ = std::fs::remove_dir_all(&dir);
    }
}

/// The defect: `check` on an IMU emulation used to say "0 variant(s), … at
/// dt = 0 s".
#[test]
fn check_describes_an_imu_emulation() {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../scenarios/allan_static_3h.toml");
    let out = testbed(&["check", path.to_str().unwrap()]);
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert_eq!(out.status.code(), Some(0));
    assert!(
        stdout.contains("imu_emulation")
            && stdout.contains("10800 s of a xsens-mti IMU at 100 Hz")
            && stdout.contains("1080001 samples"),
        "{stdout}"
    );
    assert!(!stdout.contains("variant") && !stdout.contains("dt = 0"), "{stdout}");
}

/// The defect: `compare` on an IMU emulation used to exit 0 with an empty
/// table.
#[test]
fn compare_refuses_an_imu_emulation() {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../scenarios/allan_static_3h.toml");
    let out = testbed(&["compare", path.to_str().unwrap(), "--json"]);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{stderr}");
    assert!(
        stderr.contains("compare runs balance and navigation experiments") && stderr.contains("imu_emulation"),
        "{stderr}"
    );
    assert!(out.stdout.is_empty());
}

/// The defect: a closed stdout (`testbed check … | true`) used to panic with
/// exit 101. Like ripgrep, a reader that went away ends the program quietly.
#[test]
fn a_closed_stdout_ends_quietly() {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../scenarios/static_sweep.toml");
    for args in [vec!["check", path.to_str().unwrap()], vec!["fmu", "--help"]] {
        // The read end is gone before the program starts: its first write
        // meets a closed pipe, every time.
        let (reader, writer) = std::io::pipe().unwrap();
        drop(reader);
        let out = Command::new(env!("CARGO_BIN_EXE_testbed"))
            .args(&args)
            .stdout(writer)
            .stderr(std::process::Stdio::piped())
            .output()
            .unwrap();
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(0), "{args:?}: {stderr}");
        assert!(!stderr.contains("panicked"), "{args:?}: {stderr}");
    }
    let path = path.to_str().unwrap();
    let (reader, writer) = std::io::pipe().unwrap();
    drop(reader);
    let out = Command::new(env!("CARGO_BIN_EXE_testbed")).args(["check", path]).stdout(writer).output().unwrap();
    assert!(out.stderr.is_empty(), "{}", String::from_utf8_lossy(&out.stderr));
}

/// A full disk is not a reader that went away: it is an error, said once,
/// exit code 1, no panic.
#[test]
fn a_full_disk_on_stdout_is_an_error_not_a_panic() {
    let Ok(full) = std::fs::OpenOptions::new().write(true).open("/dev/full") else { return };
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../scenarios/static_sweep.toml");
    let out = Command::new(env!("CARGO_BIN_EXE_testbed"))
        .args(["check", path.to_str().unwrap()])
        .stdout(full)
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(1), "{stderr}");
    assert!(stderr.contains("error: writing to stdout") && stderr.contains("No space left"), "{stderr}");
    assert!(!stderr.contains("panicked"), "{stderr}");
}

/// Keys that were renamed are refused with their new name, not silently
/// ignored or refused as unknown.
#[test]
fn renamed_keys_say_their_new_name() {
    refused(
        "old-seed-rms",
        "name = \"x\"\n[[variants]]\nname = \"a\"\nseed_rms_m = 1e-3\n",
        &["scenario.toml:4:14", "variants[0].seed_rms_m", "is now `paper_rms_m`"],
    );
    refused(
        "old-seed-uniform",
        "name = \"x\"\n[sensor]\nnoise = \"seed_uniform\"\n",
        &["scenario.toml:3:9", "sensor.noise", "is now `paper_uniform`"],
    );
    refused(
        "old-impulse",
        "name = \"x\"\n[plant]\ntruth = \"rapier\"\n[[disturbances]]\nkind = \"impulse\"\ntime_s = 1.0\nimpulse_ns = 5.0\n",
        &["scenario.toml:7:14", "disturbances[0].impulse_ns", "is now `impulse_n_s`", "N·s"],
    );
}

/// A disturbance's time is refused by its key (the model calls it
/// `disturbance_time_s`, which no scenario writes).
#[test]
fn a_disturbance_time_out_of_range() {
    let bear = "name = \"x\"\n[plant]\ntruth = \"rapier\"\n";
    for time in ["-1.0", "nan"] {
        refused(
            "disturbance-time",
            &format!(
                "{bear}[[disturbances]]\nkind = \"impulse\"\ntime_s = 1.0\nimpulse_n_s = 5.0\n[[disturbances]]\nkind = \"impulse\"\ntime_s = {time}\nimpulse_n_s = 5.0\n"
            ),
            &["scenario.toml:10:10", "field `disturbances[1].time_s`", "out of range"],
        );
    }
}

/// `[controller]` and `[estimator]` keys are the controller's parameter
/// table's: an unknown one is refused with the table's keys, a wrong type
/// with the type, a value out of range with the table's range.
#[test]
fn controller_keys_come_from_the_parameter_table() {
    refused(
        "controller-unknown",
        "name = \"x\"\n[controller]\nkp = 8.0\n",
        &["scenario.toml:3:1", "controller.kp", "unknown field `kp`", "`kp_per_s2`", "`fmu`"],
    );
    refused(
        "controller-derived",
        "name = \"x\"\n[controller]\nlink_length_m = 2.0\n",
        &["controller.link_length_m", "unknown field"],
    );
    refused(
        "estimator-type",
        "name = \"x\"\n[estimator]\nq = \"small\"\n",
        &["scenario.toml:3:5", "estimator.q", "expected a number"],
    );
    refused(
        "estimator-range",
        "name = \"x\"\n[estimator]\nr_x_cm_m2 = 0\n",
        &["scenario.toml:3:13", "estimator.r_x_cm_m2", "0 is out of range; allowed: a finite number > 0"],
    );
    refused(
        "controller-nan",
        "name = \"x\"\n[controller]\nkv_per_s = nan\n",
        &["controller.kv_per_s", "NaN is out of range"],
    );
}

/// The guide's `[estimator]` and `[controller]` tables (docs/src/scenarios.md)
/// document every key of the parameter table, so that a parameter added
/// there is not added silently.
#[test]
fn the_guide_documents_every_controller_key() {
    let guide =
        std::fs::read_to_string(Path::new(env!("CARGO_MANIFEST_DIR")).join("../docs/src/scenarios.md")).unwrap();
    let start = guide.find("`[estimator]`:\n").expect("the [estimator] table");
    let end = guide[start..].find("`[[faults]]`, any number").expect("the end of the [controller.fdi] table") + start;
    let tables = &guide[start..end];
    for spec in controllers::PARAMS.iter().filter(|s| s.section.table().is_some()) {
        assert!(
            tables.contains(&format!("`{}`", spec.toml_key)),
            "docs/src/scenarios.md does not document `{}`",
            spec.toml_key
        );
    }
}

/// `[controller] law` and `[controller.mpc]`: the parameter table's keys,
/// types and ranges, refused with the line and what is allowed.
#[test]
fn mpc_keys_are_checked() {
    refused(
        "law-name",
        "name = \"x\"\n[controller]\nlaw = \"lqr\"\n",
        &["scenario.toml:3:7", "controller.law", "unknown variant `lqr`", "`mpc_zmp`"],
    );
    let mpc = "name = \"x\"\n[controller]\nlaw = \"mpc_zmp\"\n[controller.mpc]\n";
    refused(
        "mpc-horizon",
        &format!("{mpc}horizon = 1\n"),
        &["scenario.toml:5:11", "controller.mpc.horizon", "2 ..= 500"],
    );
    refused("mpc-horizon-huge", &format!("{mpc}horizon = 100000\n"), &["controller.mpc.horizon", "2 ..= 500"]);
    refused("mpc-horizon-real", &format!("{mpc}horizon = 20.5\n"), &["controller.mpc.horizon", "expected an integer"]);
    refused(
        "mpc-weight",
        &format!("{mpc}rate_weight_s2_per_m2 = -1.0\n"),
        &["scenario.toml:5:25", "controller.mpc.rate_weight_s2_per_m2", ">= 0"],
    );
    refused("mpc-limit", &format!("{mpc}u_max_m_per_s = 0.0\n"), &["controller.mpc.u_max_m_per_s", "> 0"]);
    refused(
        "mpc-unknown",
        &format!("{mpc}horizont = 20\n"),
        &["controller.mpc.horizont", "unknown field", "`horizon`"],
    );
    refused(
        "mpc-without-law",
        "name = \"x\"\n[controller.mpc]\nhorizon = 30\n",
        &["scenario.toml:3:1", "controller.mpc.horizon", "law = \"mpc_zmp\""],
    );
    refused(
        "mpc-support-off",
        &format!("{mpc}limit_support = false\nsupport_m = 0.2\n"),
        &["controller.mpc.support_m", "limit_support = true"],
    );
    refused(
        "controller-table",
        "name = \"x\"\n[controller.lqr]\nq = 1\n",
        &["controller.lqr", "allowed: `controller.mpc`"],
    );
}

/// A BEAR measured with IMUs, for the `[[imus]]` and `[[faults]]` errors.
const ARRAY: &str =
    "name = \"x\"\nduration_s = 5.0\n[plant]\ntruth = \"rapier\"\n[sensor]\nmeasurement = \"imu_odometry\"\n";

fn with_array(rest: &str) -> String {
    format!("{ARRAY}[[imus]]\n[[imus]]\naxes = [\"x\", \"z\"]\n{rest}")
}

const GYRO_FAULT: &str = "[[faults]]\nimu = 1\nchannel = \"gyro\"\naxis = \"z\"\ntime_s = 2.0\n";

#[test]
fn imu_arrays_are_checked() {
    refused(
        "imu-and-imus",
        &format!("{ARRAY}[imu]\npreset = \"ideal\"\n[[imus]]\n"),
        &["scenario.toml:9:1", "imus", "give [imu] (line 7) or [[imus]], not both"],
    );
    refused(
        "imus-duplicate",
        &format!("{ARRAY}[[imus]]\nname = \"a\"\n[[imus]]\nname = \"a\"\n"),
        &["scenario.toml:10:8", "imus[1].name", "IMU `a` is declared twice"],
    );
    refused("imus-bad-name", &format!("{ARRAY}[[imus]]\nname = \"a b\"\n"), &["imus[0].name", "`a b` is not allowed"]);
    refused("imus-axis", &format!("{ARRAY}[[imus]]\n[[imus]]\naxes = [\"w\"]\n"), &["imus[1].axes", "no axis `w`"]);
    refused("imus-no-axis", &format!("{ARRAY}[[imus]]\n[[imus]]\naxes = []\n"), &["imus[1].axes", "lists no axis"]);
    refused("imus-twice", &format!("{ARRAY}[[imus]]\n[[imus]]\naxes = [\"x\", \"x\"]\n"), &["listed twice"]);
    refused(
        "imus-first-single-axis",
        &format!("{ARRAY}[[imus]]\naxes = [\"x\"]\n"),
        &["imus[0].axes", "must measure all three axes"],
    );
    refused("imu-lone-name", &format!("{ARRAY}[imu]\nname = \"a\"\n"), &["imu.name", "belongs to [[imus]] entries"]);
    refused(
        "imus-unused",
        "name = \"x\"\n[plant]\ntruth = \"rapier\"\n[[imus]]\n",
        &["imus", "no variant measures with an IMU"],
    );
    refused(
        "imus-in-a-rig",
        "name = \"x\"\nexperiment = \"pendulum_rig\"\n[[imus]]\n",
        &["`imus` belongs to balance experiments"],
    );
}

#[test]
fn faults_are_checked() {
    let fault = |rest: &str| with_array(&format!("{GYRO_FAULT}{rest}"));
    refused("fault-kind", &fault("kind = \"spike\"\n"), &["faults[0].kind", "no fault kind `spike`", "\"bias_step\""]);
    refused(
        "fault-imu",
        &with_array("[[faults]]\nimu = 2\nchannel = \"gyro\"\naxis = \"x\"\ntime_s = 1.0\nkind = \"stuck\"\n"),
        &["faults[0].imu", "2 names no IMU; allowed: 0 ..= 1 or a name: imu0, imu1"],
    );
    refused(
        "fault-axis",
        &with_array("[[faults]]\nimu = \"imu1\"\nchannel = \"gyro\"\naxis = \"y\"\ntime_s = 1.0\nkind = \"stuck\"\n"),
        &["faults[0].axis", "IMU `imu1` does not measure its y axis"],
    );
    refused(
        "fault-unit",
        &fault("kind = \"bias_step\"\nbias_m_per_s2 = 1.0\n"),
        &["faults[0].bias_m_per_s2", "use `bias_rad_per_s`"],
    );
    refused(
        "fault-foreign-key",
        &fault("kind = \"bias_step\"\nbias_sigmas = 10.0\nfactor = 2.0\n"),
        &["faults[0].factor", "`factor` does not belong to a `bias_step` fault"],
    );
    refused("fault-no-size", &fault("kind = \"drift\"\n"), &["rate_rad_per_s2", "a fault needs"]);
    refused("fault-noise", &fault("kind = \"noise\"\nfactor = 0.5\n"), &["faults[0].factor", ">= 1"]);
    refused("fault-dead", &fault("kind = \"dead\"\noutput = \"inf\"\n"), &["faults[0].output", "\"zero\", \"nan\""]);
    refused(
        "fault-late",
        &with_array("[[faults]]\nimu = 1\nchannel = \"gyro\"\naxis = \"z\"\ntime_s = 9.0\nkind = \"stuck\"\n"),
        &["faults[0].time_s", "0 ..= duration_s (5)"],
    );
    refused(
        "fault-both-sizes",
        &fault("kind = \"bias_step\"\nbias_rad_per_s = 0.1\nbias_sigmas = 3.0\n"),
        &["faults[0].bias_sigmas", "give the bias once"],
    );
    refused(
        "fault-no-channel",
        &with_array("[[faults]]\nimu = 1\naxis = \"z\"\ntime_s = 1.0\nkind = \"stuck\"\n"),
        &["a fault needs `channel`"],
    );
    refused(
        "fault-without-imu",
        "name = \"x\"\n[[faults]]\nchannel = \"gyro\"\naxis = \"z\"\ntime_s = 1.0\nkind = \"stuck\"\n",
        &["faults", "no variant measures with an IMU"],
    );
}

/// `args` exits 2 without a panic, its message holding every `expected`.
fn usage_error(args: &[&str], expected: &[&str]) {
    let out = testbed(args);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{args:?}: exit {:?}, stderr {stderr}", out.status.code());
    assert!(!stderr.contains("panicked"), "{args:?}: {stderr}");
    for e in expected {
        assert!(stderr.contains(e), "{args:?}: `{e}` missing from: {stderr}");
    }
}

#[test]
fn geometry_refuses_layouts_it_cannot_build_saying_what_is_allowed() {
    let allowed = "allowed: orthogonal[:TRIADS]";
    for (layout, why) in [
        ("icosahedron", "unknown layout"),
        ("orthogonal:two", "`two` is not a number of triads"),
        ("orthogonal:0", "at least one triad"),
        ("cone:5", "unknown layout"),
        ("cone:x:50", "`x` is not a number of sensors"),
        ("cone:5:wide", "`wide` is not an angle in degrees"),
        ("cone:5:90", "two dimensions"),
        ("cone:2:54.74", "at least 3 sensors"),
        ("cone:3:optimal:axis", "needs at least 4, got 3"),
        ("cone:5:65.91:axes", "only `axis` may follow"),
        ("cone:5:0", "strictly between 0° and 180°"),
    ] {
        usage_error(&["geometry", "--layout", layout], &[&format!("--layout {layout}"), why, allowed]);
    }
    // The paper's layouts build, as a table and as JSON.
    for layout in ["cone:5:65.91:axis", "tetrahedron", "dodecahedron", "orthogonal:2", "cone:4:optimal"] {
        let out = testbed(&["geometry", "--layout", layout, "--json"]);
        assert_eq!(out.status.code(), Some(0), "{layout}: {}", String::from_utf8_lossy(&out.stderr));
        let json: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
        assert!(json["figures"]["information_volume"].as_f64().unwrap() > 0.0, "{layout}");
        assert_eq!(json["failures"].as_array().unwrap().len(), json["h"].as_array().unwrap().len());
    }
}

#[test]
fn fdi_monte_carlo_refuses_what_it_cannot_simulate() {
    for (args, expected) in [
        (vec!["--layout", "dodecahedron:6"], "unknown layout"),
        (vec!["--layout", "orthogonal"], "cannot detect a fault"),
        (vec!["--pfa", "0"], "strictly between 0 and 1"),
        (vec!["--pfa", "1.5"], "strictly between 0 and 1"),
        (vec!["--sigma", "0"], "sigma 0: it must be finite and > 0"),
        (vec!["--trials", "0"], "--trials 0"),
        (vec!["--bias-sigmas=-3"], "biases must be finite and ≥ 0"),
        (vec!["--bias-sigmas", "3,nan"], "biases must be finite"),
    ] {
        usage_error(&[&["fdi-monte-carlo"][..], &args[..]].concat(), &[expected]);
    }
    // A small run: JSON of the documented shape, the same twice.
    let args = ["fdi-monte-carlo", "--bias-sigmas", "0,5", "--trials", "2000", "--json"];
    let (a, b) = (testbed(&args), testbed(&args));
    assert_eq!(a.status.code(), Some(0), "{}", String::from_utf8_lossy(&a.stderr));
    assert_eq!(a.stdout, b.stdout, "same seed, same output");
    let json: serde_json::Value = serde_json::from_slice(&a.stdout).unwrap();
    assert!(json["rows"][0]["false_alarm"]["value"].is_number());
    assert!(json["rows"][1]["detection"]["ci_low"].is_number());
    assert!(json["threshold"].as_f64().unwrap() > 16.0);
}

/// A BEAR that fuses an IMU array: `rest` adds the array and anything else.
fn fused(rest: &str) -> String {
    format!(
        "name = \"x\"\nduration_s = 2.0\n[plant]\ntruth = \"rapier\"\n[sensor]\nmeasurement = \"imu_array\"\n{rest}"
    )
}

#[test]
fn imu_array_layouts_and_fdi_are_checked() {
    let tetra = "[imu_array]\nlayout = \"tetrahedron\"\n";
    refused("array-none", &fused(""), &["sensor.measurement", "add [imu_array] (a layout) or [[imus]]"]);
    refused(
        "array-no-layout",
        &fused("[imu_array]\nname = \"a\"\n"),
        &["imu_array.layout", "needs `layout`", "\"tetrahedron\", \"cone\""],
    );
    refused("array-bad-layout", &fused("[imu_array]\nlayout = \"icosahedron\"\n"), &["no layout `icosahedron`"]);
    refused(
        "array-n-on-tetrahedron",
        &fused("[imu_array]\nlayout = \"tetrahedron\"\nn = 5\n"),
        &["imu_array.n", "belongs to layout = \"cone\""],
    );
    refused("array-cone-no-n", &fused("[imu_array]\nlayout = \"cone\"\n"), &["needs `n`"]);
    refused(
        "array-cone-too-many",
        &fused("[imu_array]\nlayout = \"cone\"\nn = 7\n"),
        &["imu_array.n", "7 is out of range; allowed: 3 ..= 6"],
    );
    refused(
        "array-cone-axis-too-few",
        &fused("[imu_array]\nlayout = \"cone\"\nn = 3\none_on_axis = true\n"),
        &["imu_array.n", "allowed: 4 ..= 6"],
    );
    refused(
        "array-flat-cone",
        &fused("[imu_array]\nlayout = \"cone\"\nn = 5\nhalf_angle_deg = 90.0\n"),
        &["imu_array.half_angle_deg", "two dimensions"],
    );
    refused(
        "array-template-orientation",
        &fused(&format!("{tetra}[imu_array.imu]\norientation = {{ yaw_deg = 10.0 }}\n")),
        &["imu_array.imu.orientation", "the layout sets each sensor's `orientation`"],
    );
    refused(
        "array-bad-prefix",
        &fused(&format!("{tetra}name = \"a-b\"\n")),
        &["imu_array.name", "`a-b` is not allowed"],
    );
    refused(
        "array-seven",
        &fused("[[imus]]\n[[imus]]\n[[imus]]\n[[imus]]\n[[imus]]\n[[imus]]\n[[imus]]\n"),
        &["imus", "fuses at most 6 IMUs; this array has 7"],
    );
    refused(
        "array-mixed-presets",
        &fused("[[imus]]\npreset = \"3dm-gx1\"\n[[imus]]\npreset = \"xsens-mti\"\n"),
        &["imus", "IMU `imu1` differs from `imu0`", "same preset"],
    );
    refused(
        "array-two-dimensions",
        &fused("[[imus]]\naxes = [\"x\", \"y\"]\n[[imus]]\naxes = [\"x\"]\n"),
        &["imus", "cannot be fused", "three independent axes"],
    );
    refused(
        "array-name-clash",
        &fused("[[imus]]\nname = \"array1\"\n[[imus]]\n[imu_array]\nlayout = \"tetrahedron\"\n"),
        &["IMU `array1` is declared twice"],
    );
    refused(
        "array-fault-axis-unmeasured",
        &fused(
            "[imu_array]\nlayout = \"dodecahedron\"\n[[faults]]\nimu = \"array2\"\nchannel = \"gyro\"\naxis = \"y\"\ntime_s = 1.0\nkind = \"stuck\"\n",
        ),
        &["faults[0].axis", "does not measure its y axis"],
    );
    refused(
        "array-fault-unknown-imu",
        &fused(&format!(
            "{tetra}[[faults]]\nimu = \"array9\"\nchannel = \"gyro\"\naxis = \"z\"\ntime_s = 1.0\nkind = \"stuck\"\n"
        )),
        &["faults[0].imu", "\"array9\" names no IMU", "array4"],
    );
    refused(
        "fdi-bad-pfa",
        &fused(&format!("{tetra}[controller.fdi]\npfa = 0.9\n")),
        &["controller.fdi.pfa", "0.9 is out of range; allowed: 1e-12 ..= 0.5"],
    );
    refused(
        "fdi-bad-mode",
        &fused(&format!("{tetra}[controller.fdi]\nmode = \"guess\"\n")),
        &["controller.fdi.mode", "unknown variant `guess`", "`off`, `detect`, `isolate`"],
    );
    refused(
        "fdi-unknown-key",
        &fused(&format!("{tetra}[controller.fdi]\nthreshold = 3.0\n")),
        &["controller.fdi.threshold", "`pfa`"],
    );
    refused(
        "fdi-without-array",
        "name = \"x\"\nduration_s = 2.0\n[controller.fdi]\npfa = 0.01\n",
        &["controller.fdi", "no variant fuses an IMU array"],
    );
    refused(
        "fdi-negative-calibration",
        &fused(&format!("{tetra}[controller.fdi]\ncalibration_s = -1.0\n")),
        &["controller.fdi.calibration_s", "-1 is out of range"],
    );
    // What parses is described: the layout, its axes and what they can do.
    let dir = scratch("array-check");
    let path = write(&dir, &fused("[imu_array]\nlayout = \"cone\"\nn = 4\n"));
    let out = testbed(&["check", path.to_str().unwrap()]);
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert_eq!(out.status.code(), Some(0), "{}", String::from_utf8_lossy(&out.stderr));
    assert!(stdout.contains("IMU array of 4 (array1, array2, array3, array4)"), "{stdout}");
    assert!(stdout.contains("4 axes per channel: detects, cannot isolate"), "{stdout}");
    let _ = std::fs::remove_dir_all(&dir);
}

/// `scenarios/<file>` at the workspace root.
fn scenario_file(file: &str) -> String {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../scenarios").join(file).display().to_string()
}

/// The same report and the same files whatever `--jobs`: every trial has its
/// own random streams and its own controller, and the results are put
/// back in trial order.
#[test]
fn jobs_do_not_change_results() {
    let ok = |args: &[&str]| {
        let out = testbed(args);
        assert_eq!(out.status.code(), Some(0), "{args:?}: {}", String::from_utf8_lossy(&out.stderr));
        out.stdout
    };
    let (table2, redundant, push) =
        (scenario_file("paper_table2.toml"), scenario_file("bear_redundant.toml"), scenario_file("push_recovery.toml"));
    for args in [
        vec!["compare", &table2, "--trials", "3", "--json"],
        vec!["compare", &redundant, "--trials", "1", "--json"],
        vec!["push-limit", &push, "--trials", "1", "--json"],
    ] {
        let serial = ok(&[&args[..], &["--jobs", "1"]].concat());
        for jobs in ["2", "3"] {
            assert_eq!(serial, ok(&[&args[..], &["--jobs", jobs]].concat()), "{args:?} --jobs {jobs}");
        }
    }
    // `run`: every variant's CSV, byte for byte.
    let dir = scratch("jobs-run");
    let variants = ["--variant", "single_kf", "--variant", "array_kf", "--variant", "array_gyro_bias_fdi"];
    for jobs in ["1", "2"] {
        let out = dir.join(jobs);
        ok(&[&["run", &redundant, "--jobs", jobs, "--out", out.to_str().unwrap()][..], &variants[..]].concat());
    }
    for v in ["single_kf", "array_kf", "array_gyro_bias_fdi"] {
        let file =
            |jobs: &str| std::fs::read(dir.join(jobs).join("bear_redundant").join(v).join("timeseries.csv")).unwrap();
        assert!(file("1") == file("2"), "{v}: the CSV differs between --jobs 1 and 2");
    }
    let _ = std::fs::remove_dir_all(&dir);
    let out = testbed(&["compare", &table2, "--jobs", "0"]);
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("--jobs"), "{}", String::from_utf8_lossy(&out.stderr));
}

#[test]
fn fmu_parameters_that_no_fmu_could_take_are_refused_with_their_line() {
    refused(
        "fmu-params-own",
        "name = \"x\"\n[controller]\nkp_per_s2 = 8.0\n[controller.fmu_parameters]\nkp_per_s2 = 3.0\n",
        &["scenario.toml:5:1", "controller.fmu_parameters.kp_per_s2", "testbed's own", "`[controller] kp_per_s2`"],
    );
    refused(
        "fmu-params-own-estimator",
        "name = \"x\"\n[controller.fmu_parameters]\nr_x_cm_m2 = 1e-4\n",
        &["scenario.toml:3:1", "`[estimator] r_x_cm_m2`"],
    );
    refused(
        "fmu-params-array",
        "name = \"x\"\n[controller.fmu_parameters]\ngains = [1, 2]\n",
        &[
            "scenario.toml:3:9",
            "controller.fmu_parameters.gains",
            "invalid type: array",
            "float, integer, boolean or string",
        ],
    );
    refused(
        "fmu-params-nan",
        "name = \"x\"\n[controller.fmu_parameters]\ngain = nan\n",
        &["scenario.toml:3:8", "controller.fmu_parameters.gain", "NaN is out of range", "a finite number"],
    );
    refused(
        "fmu-params-table",
        "name = \"x\"\n[controller.fmu_parameters.inner]\ngain = 1.0\n",
        &["fmu_parameters.inner is a table"],
    );
}

#[test]
fn fmu_parameters_without_an_fmu_are_refused_before_any_trial() {
    let dir = scratch("fmu-params-in-process");
    let path = write(&dir, "name = \"x\"\nduration_s = 1.0\n[controller.fmu_parameters]\ngain = 1.0\n");
    let out_dir = dir.join("runs");
    for args in [
        vec!["run", path.to_str().unwrap(), "--out", out_dir.to_str().unwrap()],
        vec!["compare", path.to_str().unwrap()],
    ] {
        let out = testbed(&args);
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{args:?}: {stderr}");
        for e in ["scenario.toml:4", "sets fmu_parameters but runs the controller in process", "--controller-fmu"] {
            assert!(stderr.contains(e), "`{e}` missing from: {stderr}");
        }
    }
    assert!(!out_dir.exists(), "a refused run created {}", out_dir.display());
    let _ = std::fs::remove_dir_all(&dir);
}

/// A small navigation scenario; `extra` is appended, `motion` replaces the
/// motion tables.
fn navigation_scenario(motion: &str, extra: &str) -> String {
    format!(
        r#"name = "nav"
experiment = "navigation"
trials = 2

[imu]
preset = "xsens-mti"
sample_period_s = 0.01
{extra}
{motion}"#
    )
}

const NAV_MOTION: &str = r#"
[motion.initial]
latitude_deg = 46.0
longitude_deg = 6.7
height_m = 1700.0

[[motion.segments]]
duration_s = 5.0

[[motion.segments]]
duration_s = 5.0
body_acceleration_m_per_s2 = [1.0, 0.0, 0.0]
"#;

#[test]
fn navigation_negative_segment_duration() {
    let motion = NAV_MOTION.replace("duration_s = 5.0\nbody", "duration_s = -5.0\nbody");
    refused(
        "nav-negative-duration",
        &navigation_scenario(&motion, ""),
        &["scenario.toml:19:", "duration_s", "-5", "allowed"],
    );
}

#[test]
fn navigation_non_unit_quaternion() {
    let motion = NAV_MOTION.replace("height_m = 1700.0", "height_m = 1700.0\nattitude_wxyz = [1.0, 0.2, 0.0, 0.0]");
    refused("nav-quaternion", &navigation_scenario(&motion, ""), &["scenario.toml:14:", "attitude_wxyz", "unit"]);
}

#[test]
fn navigation_latitude_out_of_range() {
    let motion = NAV_MOTION.replace("latitude_deg = 46.0", "latitude_deg = 95.0");
    refused("nav-latitude", &navigation_scenario(&motion, ""), &["scenario.toml:11:", "latitude_deg", "95", "allowed"]);
}

#[test]
fn navigation_gps_rate_not_dividing_the_imu_rate() {
    refused(
        "nav-gps-rate",
        &navigation_scenario(NAV_MOTION, "[gps]\nrate_hz = 3.0\n"),
        &["scenario.toml:9:", "rate_hz", "3", "allowed", "divides"],
    );
}

#[test]
fn navigation_unknown_key_and_bad_variant() {
    refused(
        "nav-unknown-key",
        &navigation_scenario(NAV_MOTION, "[gps]\nrate_hx = 1.0\n"),
        &["scenario.toml:9:", "rate_hx", "unknown field"],
    );
    refused(
        "nav-single-of-four",
        &navigation_scenario(NAV_MOTION, "[[variants]]\nname = \"s\"\nmechanization = \"single\"\nimus = 4\n"),
        &["scenario.toml:11:", "imus", "allowed: 1"],
    );
    refused(
        "nav-compensate-type",
        &navigation_scenario(NAV_MOTION, "[navigation]\ncompensate_bandwidth = \"yes\"\n"),
        &["scenario.toml:9:", "navigation.compensate_bandwidth", "expected a boolean"],
    );
}

/// An array of three (or four, or six) numbers with more is refused: the
/// surplus used to be dropped without a word.
#[test]
fn fixed_length_arrays_refuse_a_surplus() {
    refused(
        "nav-four-sigmas",
        &navigation_scenario(NAV_MOTION, "[gps]\nsigma_position_ned_m = [1.0, 1.0, 2.0, 5.0]\n"),
        &["scenario.toml:9:24", "gps.sigma_position_ned_m", "invalid length 4", "length 3"],
    );
    let motion = NAV_MOTION.replace("[1.0, 0.0, 0.0]", "[1.0, 0.0, 0.0, 9.0]");
    refused(
        "nav-four-accelerations",
        &navigation_scenario(&motion, ""),
        &["scenario.toml:20:30", "motion.segments[1].body_acceleration_m_per_s2", "invalid length 4"],
    );
    let motion =
        NAV_MOTION.replace("height_m = 1700.0", "height_m = 1700.0\nattitude_wxyz = [1.0, 0.0, 0.0, 0.0, 0.0]");
    refused(
        "nav-five-quaternion",
        &navigation_scenario(&motion, ""),
        &["attitude_wxyz", "invalid length 5", "length 4"],
    );
    refused(
        "misalignment-seven",
        &format!("{RIG_HEAD}[imu]\n[imu.accel]\nmisalignment_rad = [0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.5]\n"),
        &["scenario.toml:6:20", "imu.accel.misalignment_rad", "invalid length 7", "length 6"],
    );
}

/// A `[sweep]` with an empty list sweeps nothing: refused, where it used to
/// leave the baseline alone without a word.
#[test]
fn navigation_sweep_lists_something() {
    refused(
        "nav-sweep-no-mechanization",
        &navigation_scenario(NAV_MOTION, "[sweep]\nimu_counts = [1, 4]\nmechanizations = []\n"),
        &["scenario.toml:10:18", "sweep.mechanizations", "lists no mechanization"],
    );
    refused(
        "nav-sweep-no-count",
        &navigation_scenario(NAV_MOTION, "[sweep]\nimu_counts = []\nmechanizations = [\"extended\"]\n"),
        &["scenario.toml:9:14", "sweep.imu_counts", "lists no IMU count"],
    );
}

#[test]
fn navigation_run_and_compare_write_their_files_the_same_at_any_thread_count() {
    let dir = scratch("nav-run");
    let text = navigation_scenario(
        NAV_MOTION,
        "[[variants]]\nname = \"extended_3\"\nmechanization = \"extended\"\nimus = 3\n",
    );
    let path = write(&dir, &text);
    let p = path.to_str().unwrap();
    let out = dir.join("runs");
    let o = out.to_str().unwrap();
    let run = testbed(&["run", p, "--out", o, "--json"]);
    assert!(run.status.success(), "{}", String::from_utf8_lossy(&run.stderr));
    let v: serde_json::Value = serde_json::from_slice(&run.stdout).unwrap();
    let runs = v["runs"].as_array().unwrap();
    assert_eq!(runs.len(), 2, "{v}");
    for r in runs {
        let name = r["variant"].as_str().unwrap();
        for f in ["timeseries.csv", "errors.svg", "summary.json"] {
            assert!(out.join("nav").join(name).join(f).is_file(), "{name}/{f} missing");
        }
        assert_eq!(r["axes"].as_array().unwrap().len(), 9);
        assert!(r["nees"].as_f64().unwrap().is_finite());
        // 10 s at 10 Hz, t = 0 included.
        let csv = std::fs::read_to_string(out.join("nav").join(name).join("timeseries.csv")).unwrap();
        assert_eq!(csv.lines().count(), 1 + 101, "{name}");
    }
    let compare = |jobs: &str, sub: &str| {
        let o = dir.join(sub);
        let c = testbed(&["compare", p, "--out", o.to_str().unwrap(), "--jobs", jobs, "--json"]);
        assert!(c.status.success(), "{}", String::from_utf8_lossy(&c.stderr));
        assert!(o.join("nav").join("compare").join("improvement.svg").is_file());
        let mut v: serde_json::Value = serde_json::from_slice(&c.stdout).unwrap();
        v["report"] = serde_json::Value::Null;
        v["plot"] = serde_json::Value::Null;
        v
    };
    let (one, two) = (compare("1", "c1"), compare("2", "c2"));
    assert_eq!(one, two, "the comparison depends on the thread count");
    assert_eq!(one["rows"].as_array().unwrap().len(), 2);
    assert!(one["rows"][1]["improvement"]["average_rms"]["value"].as_f64().unwrap().is_finite());
    // A second comparison into the same folder is refused without --overwrite.
    let again = testbed(&["compare", p, "--out", dir.join("c1").to_str().unwrap()]);
    assert_eq!(again.status.code(), Some(2));
    let _ = std::fs::remove_dir_all(&dir);
}

/// `[output] record` picks the files: `["mcap"]` writes `run.mcap` and no
/// CSV (the summary says so, its figures unchanged), `--record csv` adds the
/// CSV back, `--no-csv` takes it away; a list that records nothing, twice
/// the same file or an unknown one is refused with its line and the
/// allowed values.
#[test]
fn output_record_picks_the_files_a_run_writes() {
    let dir = scratch("output-record");
    let text = "name = \"r\"\nduration_s = 1.0\n[plant]\ntruth = \"rapier\"\n";
    let run = |file: &str, out: &str, extra: &[&str]| -> serde_json::Value {
        let path = dir.join(file);
        let out_dir = dir.join(out);
        let mut args = vec!["run", path.to_str().unwrap(), "--out", out_dir.to_str().unwrap(), "--json"];
        args.extend(extra);
        let o = testbed(&args);
        assert_eq!(o.status.code(), Some(0), "{}", String::from_utf8_lossy(&o.stderr));
        serde_json::from_slice(&o.stdout).unwrap()
    };
    std::fs::write(dir.join("csv.toml"), text).unwrap();
    std::fs::write(dir.join("mcap.toml"), format!("{text}[output]\nrecord = [\"mcap\"]\n")).unwrap();
    let csv_only = run("csv.toml", "a", &[]);
    let mcap_only = run("mcap.toml", "b", &[]);
    let both = run("mcap.toml", "c", &["--record", "csv"]);
    let flags = run("csv.toml", "d", &["--record", "mcap", "--no-csv"]);
    assert!(flags["timeseries"].is_null() && flags["mcap"].is_string(), "{flags}");
    let files = |out: &str| {
        let mut names: Vec<String> = std::fs::read_dir(dir.join(out).join("r"))
            .unwrap()
            .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
            .collect();
        names.sort();
        names
    };
    assert_eq!(files("a"), ["cm_position.svg", "summary.json", "timeseries.csv"]);
    assert_eq!(files("b"), ["cm_position.svg", "run.mcap", "summary.json"]);
    assert_eq!(files("c"), ["cm_position.svg", "run.mcap", "summary.json", "timeseries.csv"]);
    assert_eq!(files("d"), files("b"));
    assert!(csv_only["mcap"].is_null() && mcap_only["timeseries"].is_null());
    assert!(mcap_only["mcap"].as_str().unwrap().ends_with("b/r/run.mcap"), "{mcap_only}");
    assert!(both["timeseries"].as_str().unwrap().ends_with("c/r/timeseries.csv"));
    // The same run whatever it writes: the MCAP-only file is the one written
    // beside the CSV, and the figures do not move.
    let mcap = |out: &str| std::fs::read(dir.join(out).join("r/run.mcap")).unwrap();
    assert_eq!(mcap("b"), mcap("c"));
    assert_eq!(mcap("b"), mcap("d"));
    for key in ["rms_m", "steps", "fell"] {
        assert_eq!(csv_only[key], mcap_only[key], "{key}");
    }
    // --no-csv with nothing else to record.
    let o =
        testbed(&["run", dir.join("csv.toml").to_str().unwrap(), "--no-csv", "--out", dir.join("e").to_str().unwrap()]);
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{stderr}");
    assert!(stderr.contains("nothing to record") && stderr.contains("--record mcap"), "{stderr}");
    let _ = std::fs::remove_dir_all(&dir);
    for (name, list, expected) in [
        ("record-empty", "[]", "records nothing; allowed: one or both of \"csv\", \"mcap\""),
        ("record-twice", "[\"csv\", \"csv\"]", "`csv` is listed twice"),
        ("record-unknown", "[\"csv\", \"rosbag\"]", "`rosbag` is not a recording; allowed: \"csv\", \"mcap\""),
    ] {
        refused(name, &format!("{text}[output]\nrecord = {list}\n"), &["scenario.toml:6:", "output.record", expected]);
    }
}

/// `testbed view` finds a run's recordings (a variant's folder, a
/// scenario's, or the file), says how to open them, and opens them in the
/// `rerun` on the PATH: here a stand-in that writes down its arguments. A
/// folder without a recording says how to make one.
#[cfg(unix)]
#[test]
fn view_finds_the_recordings_and_opens_them_in_rerun() {
    use std::os::unix::fs::PermissionsExt;
    let dir = scratch("view");
    let text = "name = \"v\"\nduration_s = 0.5\n[plant]\ntruth = \"rapier\"\n\n[[variants]]\nname = \"a\"\n\n[[variants]]\nname = \"b\"\n";
    let path = write(&dir, text);
    let out = dir.join("runs");
    let o = testbed(&["run", path.to_str().unwrap(), "--out", out.to_str().unwrap(), "--record", "mcap"]);
    assert_eq!(o.status.code(), Some(0), "{}", String::from_utf8_lossy(&o.stderr));
    let bin = dir.join("bin");
    std::fs::create_dir_all(&bin).unwrap();
    let said = dir.join("rerun-args.txt");
    let fake = bin.join("rerun");
    std::fs::write(&fake, format!("#!/bin/sh\nprintf '%s\\n' \"$@\" > '{}'\n", said.display())).unwrap();
    std::fs::set_permissions(&fake, std::fs::Permissions::from_mode(0o755)).unwrap();
    let view = |args: &[&str], path_var: &str| {
        Command::new(env!("CARGO_BIN_EXE_testbed")).arg("view").args(args).env("PATH", path_var).output().unwrap()
    };
    let run_dir = out.join("v");
    let (a, b) = (run_dir.join("a/run.mcap"), run_dir.join("b/run.mcap"));
    // Without a viewer: the two recordings and the commands, nothing opened.
    let o = view(&[run_dir.to_str().unwrap(), "--json"], "/nonexistent");
    assert_eq!(o.status.code(), Some(0), "{}", String::from_utf8_lossy(&o.stderr));
    let report: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    let files = [a.display().to_string(), b.display().to_string()];
    assert_eq!(report["recordings"], serde_json::json!(files));
    assert_eq!(report["rerun_command"], serde_json::json!(["rerun", &files[0], &files[1]]));
    assert_eq!((report["rerun"].is_null(), report["opened"].as_bool()), (true, Some(false)));
    let table = String::from_utf8(view(&[a.to_str().unwrap()], "/nonexistent").stdout).unwrap();
    assert!(table.contains("app.foxglove.dev") && table.contains(&format!("rerun {}", files[0])), "{table}");
    // Not at a terminal, `rerun` on the PATH is only named; `--open` starts
    // it on the files (one variant's folder: its own); `--open` without one
    // is refused.
    let o = view(&[run_dir.join("b").to_str().unwrap()], bin.to_str().unwrap());
    assert_eq!(o.status.code(), Some(0));
    assert!(!said.exists(), "a viewer started with no one at a terminal");
    assert!(String::from_utf8_lossy(&o.stdout).contains("--open"));
    let o = view(&[run_dir.join("b").to_str().unwrap(), "--open"], "/nonexistent");
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("pip install rerun-sdk"));
    let o = view(&[run_dir.join("b").to_str().unwrap(), "--open"], bin.to_str().unwrap());
    assert_eq!(o.status.code(), Some(0), "{}", String::from_utf8_lossy(&o.stderr));
    assert_eq!(std::fs::read_to_string(&said).unwrap(), format!("{}\n", files[1]));
    std::fs::remove_file(&said).unwrap();
    let o = view(&[run_dir.to_str().unwrap(), "--open", "--no-open"], bin.to_str().unwrap());
    assert_eq!(o.status.code(), Some(2), "the two contradict");
    assert!(!said.exists());
    // A run without a recording, and a file that is not one.
    let plain = dir.join("plain");
    let o = testbed(&["run", path.to_str().unwrap(), "--out", plain.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(0));
    let o = view(&[plain.join("v").to_str().unwrap()], "/nonexistent");
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{stderr}");
    assert!(stderr.contains("no run.mcap") && stderr.contains("--record mcap"), "{stderr}");
    let o = view(&[plain.join("v/a/timeseries.csv").to_str().unwrap()], "/nonexistent");
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("not an MCAP recording"));
    let _ = std::fs::remove_dir_all(&dir);
}

/// `--record-every N` and `[output] record_every` write every Nth sample
/// (the first included) and leave every figure of the summary as it is at
/// full rate; bad values are refused with the line and the range.
#[test]
fn a_run_records_every_nth_sample_and_scores_every_sample() {
    let dir = scratch("record-every");
    let text = "name = \"r\"\nduration_s = 2.0\n[plant]\ntruth = \"rapier\"\n[[disturbances]]\nkind = \"impulse\"\ntime_s = 1.0\nimpulse_n_s = 20.0\n";
    let path = write(&dir, text);
    let p = path.to_str().unwrap();
    let run = |out: &str, extra: &[&str]| -> (serde_json::Value, usize) {
        let out_dir = dir.join(out);
        let mut args = vec!["run", p, "--out", out_dir.to_str().unwrap(), "--json"];
        args.extend(extra);
        let o = testbed(&args);
        assert_eq!(o.status.code(), Some(0), "{}", String::from_utf8_lossy(&o.stderr));
        let csv = std::fs::read_to_string(out_dir.join("r/timeseries.csv")).unwrap();
        (serde_json::from_slice(&o.stdout).unwrap(), csv.lines().count() - 1)
    };
    let (full, rows) = run("full", &[]);
    let (tenth, tenth_rows) = run("tenth", &["--record-every", "10"]);
    // 2 s at 1 ms: rows 0..=2000, and every tenth of them: 0, 10, …, 2000.
    assert_eq!((rows, tenth_rows), (2001, 201));
    assert_eq!((full["record_every"].as_u64(), tenth["record_every"].as_u64()), (Some(1), Some(10)));
    for key in ["rms_m", "fell", "steps"] {
        assert_eq!(full[key], tenth[key], "{key}: scored on every sample either way");
    }
    // The scenario's own [output] does the same, and the flag replaces it.
    let with_output = write(&dir, &format!("{text}[output]\nrecord_every = 100\n"));
    let out_dir = dir.join("own");
    let o = testbed(&["run", with_output.to_str().unwrap(), "--out", out_dir.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(0), "{}", String::from_utf8_lossy(&o.stderr));
    assert_eq!(std::fs::read_to_string(out_dir.join("r/timeseries.csv")).unwrap().lines().count(), 1 + 21);
    let _ = std::fs::remove_dir_all(&dir);
    refused(
        "record-every-0",
        &format!("{text}[output]\nrecord_every = 0\n"),
        &["scenario.toml:10:", "output.record_every", "allowed: 1 ..= 1000000"],
    );
    refused("output-unknown", &format!("{text}[output]\nrecord = \"all\"\n"), &["scenario.toml:10:", "record"]);
    let o = testbed(&["run", "scenarios/impact_at_0deg.toml", "--record-every", "0"]);
    assert_eq!(o.status.code(), Some(2), "{}", String::from_utf8_lossy(&o.stderr));
}
