//! `fmu-cycles FMU N`: N full instance lifecycles through the C API
//! (instantiate, initialize, step, save and serialize a state, free), for
//! the leak check under valgrind (`tests/fmu_leaks.rs`).

use std::ffi::c_char;
use std::ptr::null_mut;

use closed_loop_tests::c_api::*;

fn main() {
    let mut args = std::env::args().skip(1);
    let fmu = std::path::PathBuf::from(args.next().expect("usage: fmu-cycles FMU N"));
    let n: u32 = args.next().and_then(|a| a.parse().ok()).expect("usage: fmu-cycles FMU N");
    let lib = Library::open(&fmu, "cycles");
    let cb = Callbacks::new();
    let uri = lib.resource_uri(false);
    let ins = [lib.vr("x_cm_meas_m"), lib.vr("x_cm_dot_meas_m_per_s"), lib.vr("x_zmp_meas_m")];
    for i in 0..n {
        let c = instantiate(&lib, "cycle", &lib.guid, &cb, &uri);
        assert!(!c.is_null());
        unsafe {
            let b = &lib.binding;
            assert_eq!(b.fmi2SetupExperiment(c, 0, 0.0, 0.0, 0, 0.0), 0);
            assert_eq!(b.fmi2EnterInitializationMode(c), 0);
            assert_eq!(b.fmi2ExitInitializationMode(c), 0);
            for k in 0..3 {
                assert_eq!(b.fmi2SetReal(c, ins.as_ptr(), 3, [0.1, 0.0, 0.0].as_ptr()), 0);
                assert_eq!(b.fmi2DoStep(c, f64::from(k) * 0.01, 0.01, 1), 0);
            }
            // A refused call logs a message: its strings must be freed too.
            assert_eq!(b.fmi2DoStep(c, 0.0, -1.0, 1), 3);
            if i % 10 == 0 {
                let mut state = null_mut();
                assert_eq!(b.fmi2GetFMUstate(c, &mut state), 0);
                let mut size = 0;
                assert_eq!(b.fmi2SerializedFMUstateSize(c, state, &mut size), 0);
                let mut bytes = vec![0 as c_char; size];
                assert_eq!(b.fmi2SerializeFMUstate(c, state, bytes.as_mut_ptr(), size), 0);
                let mut copy = null_mut();
                assert_eq!(b.fmi2DeSerializeFMUstate(c, bytes.as_ptr(), size, &mut copy), 0);
                assert_eq!(b.fmi2FreeFMUstate(c, &mut copy), 0);
                assert_eq!(b.fmi2FreeFMUstate(c, &mut state), 0);
            }
            assert_eq!(b.fmi2Terminate(c), 0);
            b.fmi2FreeInstance(c);
        }
        let _ = take_log(cb.env);
    }
    println!("{n} cycles");
}
