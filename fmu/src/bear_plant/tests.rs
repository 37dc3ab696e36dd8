//! The BearPlant through the same generic C-API functions its library
//! exports.

use std::ffi::CString;

use super::*;
use crate::fmi2::exports as x;
use crate::fmi2::ffi::*;
use crate::fmi2::variables::check_table;
use crate::fmi2::{Causality, guid};
use models::sensors::imu::Preset;

type P = BearPlantModel;

fn vr(name: &str) -> u32 {
    P::variables().iter().position(|v| v.name == name).unwrap_or_else(|| panic!("no variable {name}")) as u32
}

/// An instance with `reals` and `integers` set, initialized.
fn instance(reals: &[(&str, f64)], integers: &[(&str, i32)]) -> fmi2Component {
    let name = CString::new("plant").unwrap();
    let guid = CString::new(guid::<P>()).unwrap();
    let callbacks = fmi2CallbackFunctions::NONE;
    unsafe {
        let c = x::instantiate::<P>(name.as_ptr(), fmi2CoSimulation, guid.as_ptr(), std::ptr::null(), &callbacks, 0, 0);
        assert!(!c.is_null());
        assert_eq!(x::setup_experiment::<P>(c, 0.0), fmi2OK);
        assert_eq!(x::enter_initialization_mode::<P>(c), fmi2OK);
        for (n, v) in reals {
            assert_eq!(x::set_real::<P>(c, &vr(n), 1, v), fmi2OK, "{n}");
        }
        for (n, v) in integers {
            assert_eq!(x::set_integer::<P>(c, &vr(n), 1, v), fmi2OK, "{n}");
        }
        c
    }
}

fn outputs(c: fmi2Component) -> Vec<f64> {
    let vrs: Vec<u32> = OUTPUTS.iter().map(|s| vr(s.name)).collect();
    let mut out = vec![0.0; vrs.len()];
    assert_eq!(unsafe { x::get_real::<P>(c, vrs.as_ptr(), vrs.len(), out.as_mut_ptr()) }, fmi2OK);
    out
}

/// Steps `from .. from + n` at 1 ms with a varying command and push; every
/// step's outputs.
fn run(c: fmi2Component, from: usize, n: usize) -> Vec<Vec<f64>> {
    let (u, f) = (vr("u_m_per_s"), vr("disturbance_force_n"));
    (from..from + n)
        .map(|k| {
            let t = k as f64 * 1e-3;
            let (cmd, push) = (0.3 * (3.0 * t).sin(), if (200..260).contains(&k) { 40.0 } else { 0.0 });
            unsafe {
                assert_eq!(x::set_real::<P>(c, &u, 1, &cmd), fmi2OK);
                assert_eq!(x::set_real::<P>(c, &f, 1, &push), fmi2OK);
                assert_eq!(x::do_step::<P>(c, t, 1e-3), fmi2OK, "step {k}");
            }
            outputs(c)
        })
        .collect()
}

const NOISY: [(&str, f64); 3] =
    [("odometry.sigma_position_m", 1e-3), ("odometry.sigma_speed_m_per_s", 1e-2), ("plant.x_cm_0_m", 0.05)];

#[test]
fn the_table_is_consistent_and_its_enumerations_are_the_models() {
    check_table(P::variables(), &P::new()).unwrap();
    let presets: Vec<&str> = ENUM_TYPES[1].items.iter().map(|i| i.0).collect();
    assert_eq!(presets, Preset::ALL.map(|p| p.name()).to_vec());
    assert_eq!(ENUM_TYPES[0].items.len(), 2, "gaussian and paper_uniform");
    let outs: Vec<&str> = P::variables().iter().filter(|v| v.causality == Causality::Output).map(|v| v.name).collect();
    assert_eq!(outs, OUTPUTS.map(|s| s.name).to_vec());
    // What the controller measures with is named as its inputs.
    for s in controllers::interface::DIRECT_STATE_INPUTS.iter().chain(&controllers::interface::IMU_ODOMETRY_INPUTS) {
        assert!(outs.contains(&s.name), "{}", s.name);
    }
}

/// Rapier's world, the sensors' held samples, the clocks and every random
/// stream's place survive a save, a serialization and a restore into a
/// fresh instance: the restored plant steps on bit for bit.
#[test]
fn a_serialized_state_restores_in_a_fresh_instance_bit_for_bit() {
    let ints = [("imu.preset", 1), ("seed", 11), ("trial", 2)];
    let a = instance(&NOISY, &ints);
    unsafe {
        assert_eq!(x::exit_initialization_mode::<P>(a), fmi2OK);
        run(a, 0, 150);
        let mut state: fmi2FMUstate = std::ptr::null_mut();
        assert_eq!(x::get_fmu_state::<P>(a, &mut state), fmi2OK);
        let mut size = 0usize;
        assert_eq!(x::serialized_fmu_state_size::<P>(a, state, &mut size), fmi2OK);
        let mut bytes = vec![0 as fmi2Byte; size];
        assert_eq!(x::serialize_fmu_state::<P>(a, state, bytes.as_mut_ptr(), size), fmi2OK);
        let first = run(a, 150, 200);

        // In place: back to the saved state, the same again.
        assert_eq!(x::set_fmu_state::<P>(a, state), fmi2OK);
        assert_eq!(run(a, 150, 200), first, "restored in place");

        // In a fresh instance, from the bytes alone.
        let b = instance(&[], &[]);
        assert_eq!(x::exit_initialization_mode::<P>(b), fmi2OK);
        let mut restored: fmi2FMUstate = std::ptr::null_mut();
        assert_eq!(x::deserialize_fmu_state::<P>(b, bytes.as_ptr(), size, &mut restored), fmi2OK);
        assert_eq!(x::set_fmu_state::<P>(b, restored), fmi2OK);
        assert_eq!(run(b, 150, 200), first, "restored from bytes");

        // The stretch moved and drew noise: the equality says something.
        let col = |i: usize| first.iter().map(|r| r[i]).collect::<Vec<_>>();
        let tread = OUTPUTS.iter().position(|s| s.name == "tread_speed_m_per_s").unwrap();
        let gyro = OUTPUTS.iter().position(|s| s.name == "imu_gyro_x_rad_per_s").unwrap();
        assert!(col(0).windows(2).any(|w| w[0] != w[1]), "x_cm moved");
        assert!(col(tread).windows(2).any(|w| w[0] != w[1]), "odometry sampled");
        assert!(col(gyro).iter().any(|&g| g != 0.0), "the IMU sampled");
        // A fresh instance with the same parameters, unsaved, gives the
        // same numbers only because it repeats the same first 150 steps.
        let c = instance(&NOISY, &ints);
        assert_eq!(x::exit_initialization_mode::<P>(c), fmi2OK);
        run(c, 0, 150);
        assert_eq!(run(c, 150, 200), first);
        // Another trial draws other numbers.
        let d = instance(&NOISY, &[("imu.preset", 1), ("seed", 11), ("trial", 3)]);
        assert_eq!(x::exit_initialization_mode::<P>(d), fmi2OK);
        run(d, 0, 150);
        assert_ne!(run(d, 150, 200), first);
        assert_eq!(x::free_fmu_state::<P>(a, &mut state), fmi2OK);
        assert_eq!(x::free_fmu_state::<P>(b, &mut restored), fmi2OK);
        for i in [a, b, c, d] {
            x::free_instance::<P>(i);
        }
    }
}

#[test]
fn outputs_after_initialization_are_the_start_and_a_step_is_whole_physics_steps() {
    let c = instance(&[("plant.x_cm_0_m", 0.07), ("sensor.sigma_x_cm_m", 0.0)], &[]);
    unsafe {
        assert_eq!(x::exit_initialization_mode::<P>(c), fmi2OK);
        let y = outputs(c);
        assert_eq!(y[0], 0.07);
        let meas = OUTPUTS.iter().position(|s| s.name == "x_cm_meas_m").unwrap();
        assert_eq!(y[meas], 0.07, "the sensor's first sample is at t = 0");
        // 10 ms is ten physics steps; 1.5 ms is refused and says why.
        assert_eq!(x::do_step::<P>(c, 0.0, 0.01), fmi2OK);
        assert_eq!(x::do_step::<P>(c, 0.01, 0.0015), fmi2Error);
        x::free_instance::<P>(c);
    }
}

#[test]
fn a_bad_parameter_is_refused_at_initialization_by_its_key() {
    let mut m = P::new();
    m.bear.base_mass_kg = -1.0;
    let e = m.exit_initialization(0.0).unwrap_err().to_string();
    assert!(e.contains("plant.base_mass_kg"), "{e}");
    let mut m = P::new();
    m.odometry.sample_period_s = 0.0105;
    let e = m.exit_initialization(0.0).unwrap_err().to_string();
    assert!(e.contains("odometry.sample_period_s"), "{e}");
    let mut m = P::new();
    m.seed = -1;
    assert!(m.exit_initialization(0.0).unwrap_err().to_string().contains("seed"));
}

/// The same plant through FMI 3.0's functions: every output of every step
/// equals FMI 2.0's, bit for bit (the enumerations set as Int64).
#[test]
fn through_fmi3_the_plant_steps_as_through_fmi2_bit_for_bit() {
    use crate::fmi3::exports as x3;
    use crate::fmi3::ffi::{fmi3Instance, fmi3OK};
    use crate::fmi3::state_machine::Function as F;
    let ints = [("imu.preset", 1), ("seed", 11), ("trial", 2)];
    let two = instance(&NOISY, &ints);
    unsafe {
        assert_eq!(x::exit_initialization_mode::<P>(two), fmi2OK);
        let name = CString::new("plant3").unwrap();
        let token = CString::new(guid::<P>()).unwrap();
        let c: fmi3Instance = x3::instantiate_co_simulation::<P>(
            name.as_ptr(),
            token.as_ptr(),
            std::ptr::null(),
            false,
            false,
            false,
            false,
            std::ptr::null(),
            0,
            std::ptr::null_mut(),
            None,
            None,
        );
        assert!(!c.is_null());
        assert_eq!(x3::enter_initialization_mode::<P>(c, 0.0), fmi3OK);
        for (n, v) in NOISY {
            assert_eq!(x3::set_float64::<P>(c, &vr(n), 1, &v, 1), fmi3OK, "{n}");
        }
        for (n, v) in ints {
            let enumeration = matches!(P::variables()[vr(n) as usize].kind, crate::fmi2::Kind::Enumeration { .. });
            let set = if enumeration {
                x3::set_integer::<P, i64>(c, F::SetInt64, "Int64", &vr(n), 1, &i64::from(v), 1)
            } else {
                x3::set_integer::<P, i32>(c, F::SetInt32, "Int32", &vr(n), 1, &v, 1)
            };
            assert_eq!(set, fmi3OK, "{n}");
        }
        assert_eq!(x3::exit_initialization_mode::<P>(c), fmi3OK);
        let expected = run(two, 0, 400);
        let (u, f) = (vr("u_m_per_s"), vr("disturbance_force_n"));
        let vrs: Vec<u32> = OUTPUTS.iter().map(|s| vr(s.name)).collect();
        for (k, want) in expected.iter().enumerate() {
            let t = k as f64 * 1e-3;
            let (cmd, push) = (0.3 * (3.0 * t).sin(), if (200..260).contains(&k) { 40.0 } else { 0.0 });
            assert_eq!(x3::set_float64::<P>(c, &u, 1, &cmd, 1), fmi3OK);
            assert_eq!(x3::set_float64::<P>(c, &f, 1, &push, 1), fmi3OK);
            let (mut e, mut term, mut early, mut last) = (false, false, false, 0.0);
            assert_eq!(x3::do_step::<P>(c, t, 1e-3, &mut e, &mut term, &mut early, &mut last), fmi3OK, "step {k}");
            let mut got = vec![0.0; vrs.len()];
            assert_eq!(x3::get_float64::<P>(c, vrs.as_ptr(), vrs.len(), got.as_mut_ptr(), vrs.len()), fmi3OK);
            let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
            assert_eq!(bits(&got), bits(want), "step {k}");
        }
        x::free_instance::<P>(two);
        x3::free_instance::<P>(c);
    }
}
