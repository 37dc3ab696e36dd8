//! One hand-computed step of each plant, and the per-step pendulum against a
//! literal port of the appendix's `pendsim` over whole control intervals.

use models::{BalancePlant, BalanceState, LinearPlant, NonlinearPendulum, PendulumParams};

const X0: BalanceState = BalanceState { x_cm_m: 0.1, x_cm_dot_m_per_s: 0.0, x_zmp_m: 0.0 };
/// ComputeU([0.1, 0, 0]) with the paper's gains: 10·(−0.1·8·(−0.1) … ) = 1.8.
const U: f64 = 1.8;

fn close(a: f64, b: f64, what: &str) {
    assert!((a - b).abs() <= 1e-12 * b.abs().max(1.0), "{what}: {a} vs {b}");
}

#[test]
fn linear_plant_one_step_by_hand() {
    // Eq. 12 with dt = 0.01, Fz/(m·z_cm) = 10:
    //   x_cm  = 0.1 + 0.01·0            = 0.1
    //   ẋ_cm  = 0 + 0.01·10·(0.1 − 0)   = 0.01
    //   x_zmp = 0 + 0.01·1.8            = 0.018
    let mut p = LinearPlant::new(PendulumParams::default(), X0).unwrap();
    p.step(U);
    let s = p.state();
    close(s.x_cm_m, 0.1, "x_cm");
    close(s.x_cm_dot_m_per_s, 0.01, "x_cm_dot");
    close(s.x_zmp_m, 0.018, "x_zmp");
}

#[test]
fn nonlinear_plant_one_step_by_hand() {
    // θ0 = acos(0.1) = 1.4706289056333368 rad, θ̇0 = 0, u_last = 0.
    // ẍ_zmp = (1.8 − 0)/0.01 = 180 m/s².
    // θ̈ = (m·180·l·sin θ0 − m·g·l·cos θ0)/(m·l²)
    //    = 180·0.99498743710662 − 9.806·0.1 = 178.11713867919158 rad/s².
    // θ̇1 = 1.781171386791916, θ1 = θ0 + 0.01·θ̇1 = 1.488440619501256.
    // x_zmp1 = 0.018, x_cm1 = 0.018 + cos θ1 = 0.10026264310974058,
    // ẋ_cm1 = 1.8 − θ̇1·sin θ1 = 0.024865564024311837.
    let mut p = NonlinearPendulum::new(PendulumParams::default(), X0).unwrap();
    close(p.theta_rad(), 1.4706289056333368, "theta0");
    p.step(U);
    close(p.theta_rad(), 1.488440619501256, "theta1");
    close(p.theta_dot_rad_per_s(), 1.781171386791916, "theta_dot1");
    let s = p.state();
    close(s.x_zmp_m, 0.018, "x_zmp");
    close(s.x_cm_m, 0.10026264310974058, "x_cm");
    close(s.x_cm_dot_m_per_s, 0.024865564024311837, "x_cm_dot");
}

/// The appendix's `pendsim(u, u_last, x_last, dt)`, line by line: one control
/// interval of `n` points with θ and θ̇ re-derived from the state (Eq. 20,
/// 21), returning the state at every point.
fn pendsim(u: f64, u_last: f64, x_last: [f64; 3], n: usize, p: &PendulumParams) -> Vec<[f64; 3]> {
    let (l, g, m, dt) = (p.link_length_m, p.gravity_m_per_s2, p.mass_kg, p.dt_s);
    let j = m * l * l;
    let mut x_zmp_d = vec![u; n];
    x_zmp_d[0] = u_last;
    let mut x_zmp_dd: Vec<f64> = x_zmp_d.windows(2).map(|w| w[1] / dt - w[0] / dt).collect();
    x_zmp_dd.push(0.0);
    let fx: Vec<f64> = x_zmp_dd.iter().map(|a| a * m).collect();
    let mut theta = vec![0.0; n];
    let mut theta_d = vec![0.0; n];
    theta[0] = ((x_last[0] - x_last[2]) / l).acos();
    theta_d[0] = (x_last[1] - u_last) / (-l * theta[0].sin());
    for i in 0..n - 1 {
        let t_grav = -m * g * l * theta[i].cos();
        let t_force = fx[i] * l * theta[i].sin();
        let theta_dd = (t_grav + t_force) / j;
        theta_d[i + 1] = theta_d[i] + theta_dd * dt;
        theta[i + 1] = theta[i] + theta_d[i + 1] * dt;
    }
    // cumtrapz of a constant u.
    (0..n)
        .map(|i| {
            let x_zmp = i as f64 * u * dt + x_last[2];
            let x_cm = x_zmp + l * theta[i].cos();
            let x_cm_d = if i == 0 { u_last } else { u } - l * theta_d[i] * theta[i].sin();
            [x_cm, x_cm_d, x_zmp]
        })
        .collect()
}

#[test]
fn per_step_pendulum_equals_the_appendix_pendsim_over_control_intervals() {
    let params = PendulumParams::default();
    let mut plant = NonlinearPendulum::new(params, X0).unwrap();
    let commands = [1.8, -0.7, 0.3, 0.0, 0.0, -1.2, 0.45];
    let (mut x_last, mut u_last) = (X0.to_array(), 0.0);
    for &u in &commands {
        let reference = pendsim(u, u_last, x_last, 11, &params);
        for (i, expected) in reference.iter().enumerate().skip(1) {
            plant.step(u);
            let s = plant.state().to_array();
            for c in 0..3 {
                assert!(
                    (s[c] - expected[c]).abs() < 1e-12,
                    "u = {u}, point {i}, state {c}: {} vs pendsim {}",
                    s[c],
                    expected[c]
                );
            }
        }
        x_last = *reference.last().unwrap();
        u_last = u;
    }
}
