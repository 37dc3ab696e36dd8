use models::rig::{PendulumRig, RigParams};
fn main() {
    let mut rig = PendulumRig::new(RigParams::default()).unwrap();
    rig.insert_pin(0.0);
    rig.hold(90f64.to_radians());
    rig.release();
    let t0 = std::time::Instant::now();
    for _ in 0..100_000 {
        rig.step();
    }
    let el = t0.elapsed().as_secs_f64();
    println!("rig with pin: {:.2} us/step, RTF {:.0}", el * 1e4, 100.0 / el);
}
