//! The PendulumRig through the same generic C-API functions its library
//! exports.

use std::ffi::CString;

use super::*;
use crate::fmi2::exports as x;
use crate::fmi2::ffi::*;
use crate::fmi2::variables::check_table;
use crate::fmi2::{Causality, guid};

type P = PendulumRigModel;

fn vr(name: &str) -> u32 {
    P::variables().iter().position(|v| v.name == name).unwrap_or_else(|| panic!("no variable {name}")) as u32
}

/// Held at 90°, a pin at 0°, released at 0.1 s: the paper's impact test.
const SCHEDULE: [(&str, f64); 5] = [
    ("event1.angle_deg", 90.0),
    ("event2.angle_deg", 0.0),
    ("event3.t_s", 0.1),
    ("rig.restitution", 0.5),
    ("encoder.sample_period_s", 0.002),
];
const ACTS: [(&str, i32); 5] =
    [("event1.action", 2), ("event2.action", 4), ("event3.action", 3), ("seed", 4), ("imu.preset", 1)];

fn instance(reals: &[(&str, f64)], integers: &[(&str, i32)]) -> fmi2Component {
    let name = CString::new("rig").unwrap();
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

fn run(c: fmi2Component, from: usize, n: usize) -> Vec<Vec<f64>> {
    let vrs: Vec<u32> = OUTPUTS.iter().map(|s| vr(s.name)).collect();
    (from..from + n)
        .map(|k| {
            let mut out = vec![0.0; vrs.len()];
            unsafe {
                assert_eq!(x::do_step::<P>(c, k as f64 * 1e-3, 1e-3), fmi2OK, "step {k}");
                assert_eq!(x::get_real::<P>(c, vrs.as_ptr(), vrs.len(), out.as_mut_ptr()), fmi2OK);
            }
            out
        })
        .collect()
}

#[test]
fn the_table_is_consistent_and_its_enumerations_are_the_models() {
    check_table(P::variables(), &P::new()).unwrap();
    let presets: Vec<&str> = ENUM_TYPES[1].items.iter().map(|i| i.0).collect();
    assert_eq!(presets, models::sensors::imu::Preset::ALL.map(|p| p.name()).to_vec());
    for (name, code, _) in ACTIONS {
        match table::action_of(code, 10.0) {
            Some(a) => assert_eq!(table::code_of(a), (code, if name == "release" { 0.0 } else { 10.0 }), "{name}"),
            None => assert_eq!(name, "none"),
        }
    }
    let params = P::variables().iter().filter(|v| v.causality == Causality::Parameter).count();
    assert_eq!(params, 25 + 3 * N_EVENTS);
}

/// The rig, the encoder's and IMU's held samples, the schedule's place and
/// the IMU's stream survive a save, a serialization and a restore into a
/// fresh instance, across the strike.
#[test]
fn a_serialized_state_restores_in_a_fresh_instance_bit_for_bit() {
    let a = instance(&SCHEDULE, &ACTS);
    unsafe {
        assert_eq!(x::exit_initialization_mode::<P>(a), fmi2OK);
        run(a, 0, 150);
        let mut state: fmi2FMUstate = std::ptr::null_mut();
        assert_eq!(x::get_fmu_state::<P>(a, &mut state), fmi2OK);
        let mut size = 0usize;
        assert_eq!(x::serialized_fmu_state_size::<P>(a, state, &mut size), fmi2OK);
        let mut bytes = vec![0 as fmi2Byte; size];
        assert_eq!(x::serialize_fmu_state::<P>(a, state, bytes.as_mut_ptr(), size), fmi2OK);
        let first = run(a, 150, 400);
        assert_eq!(x::set_fmu_state::<P>(a, state), fmi2OK);
        assert_eq!(run(a, 150, 400), first, "restored in place");

        let b = instance(&[], &[]);
        assert_eq!(x::exit_initialization_mode::<P>(b), fmi2OK);
        let mut restored: fmi2FMUstate = std::ptr::null_mut();
        assert_eq!(x::deserialize_fmu_state::<P>(b, bytes.as_ptr(), size, &mut restored), fmi2OK);
        assert_eq!(x::set_fmu_state::<P>(b, restored), fmi2OK);
        assert_eq!(run(b, 150, 400), first, "restored from bytes");

        let col = |name: &str| {
            let i = OUTPUTS.iter().position(|s| s.name == name).unwrap();
            first.iter().map(|r| r[i]).collect::<Vec<_>>()
        };
        assert!(col("contact_force_n").iter().any(|&f| f > 0.0), "the strike is in the compared stretch");
        assert!(col("held").iter().all(|&h| h == 0.0) && col("pins").iter().all(|&p| p == 1.0));
        assert!(col("imu_gyro_z_rad_per_s").windows(2).any(|w| w[0] != w[1]));
        assert_eq!(x::free_fmu_state::<P>(a, &mut state), fmi2OK);
        assert_eq!(x::free_fmu_state::<P>(b, &mut restored), fmi2OK);
        x::free_instance::<P>(a);
        x::free_instance::<P>(b);
    }
}

#[test]
fn a_bad_schedule_is_refused_at_initialization_by_its_key() {
    let mut m = P::new();
    m.event_action[0] = 4;
    m.event_angle_deg[0] = 45.0;
    let e = m.exit_initialization(0.0).unwrap_err().to_string();
    assert!(e.contains("event1.angle_deg") && e.contains("not a hole"), "{e}");
    let mut m = P::new();
    (m.event_action[0], m.event_t_s[0]) = (3, 2.0);
    (m.event_action[1], m.event_t_s[1]) = (2, 1.0);
    let e = m.exit_initialization(0.0).unwrap_err().to_string();
    assert!(e.contains("event2.t_s"), "{e}");
    let mut m = P::new();
    m.rig.restitution = 2.0;
    assert!(m.exit_initialization(0.0).unwrap_err().to_string().contains("rig.restitution"));
}
