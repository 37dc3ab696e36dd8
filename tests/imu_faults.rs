//! Faults on the BEAR's IMUs (issue #13 part 6): a fault changes its axis
//! from its onset on and nothing else, and on the IMU the controller
//! measures with, without detection, each kind does the damage it should.

use closed_loop_tests::{row, scratch_dir};
use testbed::commands::compare::{CompareOptions, compare};
use testbed::commands::run::{RunOptions, run};
use testbed::scenario;

/// The BEAR upright on its body IMU (`a`, the 3DM-GX1), a second one (`b`)
/// on the body beside it, for 30 s; `variants` appended.
fn scenario_with(variants: &str) -> scenario::Scenario {
    let text = format!(
        "name = \"faults\"\nduration_s = 30.0\ntrials = 1\nseed = 4\n[plant]\ntruth = \"rapier\"\nx_cm_0_m = 0.0\n\
         [sensor]\nmeasurement = \"imu_odometry\"\n[[imus]]\nname = \"a\"\n[[imus]]\nname = \"b\"\n\
         orientation = {{ lambda_deg = 54.74, phi_deg = 45.0 }}\n{variants}"
    );
    scenario::parse(std::path::Path::new("faults.toml"), &text).unwrap_or_else(|e| panic!("{e}"))
}

fn fault(imu: &str, channel: &str, axis: &str, kind: &str) -> String {
    format!(
        "[[variants.faults]]\nimu = \"{imu}\"\nchannel = \"{channel}\"\naxis = \"{axis}\"\ntime_s = 20.0\nkind = \"{kind}\"\n"
    )
}

fn columns(path: &std::path::Path) -> (Vec<String>, Vec<Vec<String>>) {
    let mut r = csv::Reader::from_path(path).unwrap();
    let header = r.headers().unwrap().iter().map(String::from).collect();
    let rows = r.records().map(|x| x.unwrap().iter().map(String::from).collect()).collect();
    (header, rows)
}

/// A 10σ gyro bias on the spare IMU `b`: its z-gyro column reads the
/// fault-free run's plus the bias from 20 s on, exactly; every other cell
/// of the recording is the fault-free run's.
#[test]
fn a_fault_on_a_spare_imu_changes_its_axis_alone() {
    let s = scenario_with(&format!(
        "[[variants]]\nname = \"clean\"\n[[variants]]\nname = \"faulted\"\n{}bias_rad_per_s = 0.02\n",
        fault("b", "gyro", "z", "bias_step")
    ));
    let out = scratch_dir("spare-fault");
    run(&s, &RunOptions { out: out.clone(), ..RunOptions::default() }).unwrap();
    let (h, clean) = columns(&out.join("faults/clean/timeseries.csv"));
    let (h2, faulted) = columns(&out.join("faults/faulted/timeseries.csv"));
    assert_eq!(h, h2);
    let col = |name: &str| h.iter().position(|c| c == name).unwrap_or_else(|| panic!("no column {name}"));
    let (t, bz) = (col("t_s"), col("b_gyro_z_deg_per_s"));
    assert!(h.iter().any(|c| c == "a_accel_y_m_per_s2"), "the array is recorded: {h:?}");
    let mut after = 0;
    for (c, f) in clean.iter().zip(&faulted) {
        for k in 0..h.len() {
            if k == bz && c[t].parse::<f64>().unwrap() >= 20.0 {
                let d = f[k].parse::<f64>().unwrap() - c[k].parse::<f64>().unwrap();
                assert!((d - 0.02f64.to_degrees()).abs() < 1e-9, "at {}: {d}", c[t]);
                after += 1;
            } else {
                assert_eq!(c[k], f[k], "{} at t = {}", h[k], c[t]);
            }
        }
    }
    assert!(after > 9000, "{after} faulted rows");
}

/// On the IMU the controller measures with, undetected, each kind shows:
/// a 10σ z-gyro bias (7 °/s) tilts the pitch the KF sees until the BEAR
/// falls; a drift of 0.01 rad/s² pulls it off by decimetres; a dead NaN
/// gyro is refused by the controller and fails the trial with the reason;
/// a stuck accelerometer, 3× noise and a 10 % scale-factor step each move
/// the RMS off the fault-free run's.
#[test]
fn each_fault_on_the_measuring_imu_does_its_damage() {
    let v = |name: &str, f: String| format!("[[variants]]\nname = \"{name}\"\n{f}");
    let s = scenario_with(
        &[
            "[[variants]]\nname = \"clean\"\n".to_string(),
            v("bias", fault("a", "gyro", "z", "bias_step") + "bias_sigmas = 10.0\n"),
            v("drift", fault("a", "gyro", "z", "drift") + "rate_rad_per_s2 = 0.01\n"),
            v("dead_nan", fault("a", "gyro", "z", "dead") + "output = \"nan\"\n"),
            v("stuck", fault("a", "accel", "x", "stuck")),
            v("noise", fault("a", "gyro", "z", "noise") + "factor = 3.0\n"),
            v("scale", fault("a", "gyro", "z", "scale_factor_step") + "step = 0.1\n"),
        ]
        .concat(),
    );
    let report = compare(&s, &CompareOptions::default()).unwrap();
    let clean = row(&report, "clean").rms_m.expect("the fault-free BEAR stands");
    assert_eq!(row(&report, "bias").fell_trials, 1, "{:?}", row(&report, "bias"));
    let drift = row(&report, "drift").rms_m.unwrap();
    assert!(drift > 20.0 * clean, "drift {drift:e} vs clean {clean:e}");
    let dead = row(&report, "dead_nan");
    assert_eq!((dead.fell_trials, dead.failed_trials.len()), (0, 1));
    assert_eq!(dead.failed_trials[0].time_s, Some(20.0));
    assert!(dead.failed_trials[0].error.contains("imu_pitch_rad = NaN"), "{}", dead.failed_trials[0].error);
    for name in ["stuck", "noise", "scale"] {
        let r = row(&report, name).rms_m.unwrap_or_else(|| panic!("{name} fell"));
        assert!((r - clean).abs() > 1e-3 * clean, "{name}: {r:e} vs clean {clean:e}");
    }
}
