use models::{BalancePlant, BalanceState, BearParams, BearPlant, PendulumParams};
fn main() {
    for sub in [4usize, 2, 1] {
        for factor in [1e4, 1e6] {
            let mut p = BearParams::seed(PendulumParams { dt_s: 0.001, ..Default::default() });
            p.solver_substeps = sub;
            p.motor_factor = factor;
            let mut b = BearPlant::new(p, BalanceState::new(0.02, 0.0, 0.0)).unwrap();
            let t0 = std::time::Instant::now();
            let mut x = 0.0;
            for k in 0..100_000u32 {
                b.step(if k < 500 { 0.0 } else { 0.1 });
                if k == 499 {
                    x = b.state().x_cm_m;
                }
            }
            let el = t0.elapsed().as_secs_f64();
            println!(
                "substeps {sub} factor {factor:e}: {:.2} us/step, RTF {:.0}, x_cm(0.5s) {x:.6}, base v {:.4}",
                el * 10.0,
                100.0 / el,
                b.base_speed_m_per_s()
            );
        }
    }
}
