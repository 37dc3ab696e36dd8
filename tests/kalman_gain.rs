//! The steady-state Kalman filter against an independent solution: SciPy's
//! Schur-method DARE, recorded in `tests/fixtures/kalman_gain_paper.json` by
//! `tests/python/make_kalman_fixture.py` (and re-derived by the Python test
//! suite, so the fixture cannot go stale).

use controllers::estimators::{KalmanNoise, SteadyStateKf};
use controllers::{LipModel, MeasuredChannels};
use nalgebra::{Matrix3, Vector3};
use serde_json::Value;

fn fixture() -> Value {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/fixtures/kalman_gain_paper.json");
    serde_json::from_str(&std::fs::read_to_string(path).expect("fixture")).expect("fixture json")
}

/// A fixture matrix whose column `j` is our column `cols[j]`: SciPy's gains
/// have one column per measured state, ours keep all three with zeros for an
/// unmeasured one.
fn matrix(v: &Value, cols: &[usize]) -> Matrix3<f64> {
    let mut m = Matrix3::zeros();
    for (i, row) in v.as_array().unwrap().iter().enumerate() {
        let row = row.as_array().unwrap();
        assert_eq!(row.len(), cols.len());
        for (j, x) in row.iter().enumerate() {
            m[(i, cols[j])] = x.as_f64().unwrap();
        }
    }
    m
}

fn close(ours: &Matrix3<f64>, theirs: &Matrix3<f64>, what: &str) {
    let scale = theirs.abs().max();
    let err = (ours - theirs).abs().max() / scale;
    // 1e-8 relative: both sides are converged solutions of an equation whose
    // slowest filter pole sits 6e-5 inside the unit circle.
    assert!(err < 1e-8, "{what}: relative difference {err:e}\nours {ours}\nscipy {theirs}");
}

#[test]
fn gains_match_scipys_dare_for_every_paper_case() {
    let f = fixture();
    let model = LipModel {
        mass_kg: f["mass_kg"].as_f64().unwrap(),
        vertical_force_n: f["vertical_force_n"].as_f64().unwrap(),
        z_cm_m: f["z_cm_m"].as_f64().unwrap(),
        dt_s: f["dt_s"].as_f64().unwrap(),
    };
    assert_eq!(model, LipModel::default(), "the fixture is of the paper's model");
    let q = f["q"].as_f64().unwrap();
    let cases = f["cases"].as_object().unwrap();
    assert_eq!(cases.len(), 3);
    for (name, case) in cases {
        let measured: Vec<usize> =
            case["measured_rows"].as_array().unwrap().iter().map(|x| x.as_u64().unwrap() as usize).collect();
        let r_given: Vec<f64> = case["r_diag"].as_array().unwrap().iter().map(|x| x.as_f64().unwrap()).collect();
        let mut r = Vector3::repeat(1.0);
        for (k, &row) in measured.iter().enumerate() {
            r[row] = r_given[k];
        }
        let noise = KalmanNoise { q, r, channels: MeasuredChannels { x_cm_dot: measured.contains(&1) } };
        let kf = SteadyStateKf::new(&model, &noise, Vector3::zeros()).unwrap();
        let g = kf.gains();
        close(&g.p, &matrix(&case["P"], &[0, 1, 2]), &format!("{name}: P"));
        close(&g.l, &matrix(&case["L"], &measured), &format!("{name}: L"));
        close(&g.m, &matrix(&case["M"], &measured), &format!("{name}: M"));
        // MATLAB's identity between its two gains.
        assert!((g.l - model.a() * g.m).abs().max() <= 1e-15 * g.l.abs().max() * 10.0);
    }
}

#[test]
fn the_filter_error_dynamics_are_stable() {
    let model = LipModel::default();
    let kf = SteadyStateKf::new(&model, &KalmanNoise::default(), Vector3::zeros()).unwrap();
    let f = model.a() - kf.gains().l * MeasuredChannels::default().c();
    let radius = f.complex_eigenvalues().iter().map(|z| z.norm()).fold(0.0, f64::max);
    assert!(radius < 1.0, "spectral radius of A − LC is {radius}");
    // …and the open-loop model is not: the filter has work to do.
    let open = model.a().complex_eigenvalues().iter().map(|z| z.norm()).fold(0.0, f64::max);
    assert!(open > 1.0);
}
