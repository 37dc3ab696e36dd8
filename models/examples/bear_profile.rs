use models::{BalancePlant, BalanceState, BearParams, BearPlant, PendulumParams};
fn main() {
    let p = BearParams::seed(PendulumParams { dt_s: 0.001, ..Default::default() });
    let mut b = BearPlant::new(p, BalanceState::new(0.02, 0.0, 0.0)).unwrap();
    for k in 0..300_000u32 {
        b.step(if k < 500 { 0.0 } else { 0.1 * ((k as f64) * 0.001).sin() });
    }
    println!("{:?}", b.state());
}
