//! The Rapier test bed and BEAR against the analytic models where those are
//! right: the exact (elliptic) pendulum, the compound-pendulum fall, the
//! restitution of a strike, and the paper's nonlinear balance model.

use closed_loop_tests::{compare_all, load, rig_of, rms, run_rig};
use controllers::{BalanceController, ControllerParams, StateMeasurement};
use models::rig::{PendulumRig, RigParams};
use models::{BalancePlant, BalanceState, BearParams, BearPlant, NonlinearPendulum, PendulumParams};
use testbed::scenario;

/// Period (from rate zero crossings) and worst relative energy error of a
/// free swing from `from_deg` over 10 s.
fn free_swing(from_deg: f64) -> (f64, f64, f64) {
    let mut rig = PendulumRig::new(RigParams::default()).unwrap();
    rig.hold(from_deg.to_radians());
    rig.release();
    let exact = rig.compound().period_s(from_deg.to_radians());
    let e0 = rig.energy_j();
    let (dt, mut prev, mut crossings, mut worst) = (rig.params().dt_s, rig.rate_rad_per_s(), Vec::new(), 0.0f64);
    for k in 1..=10_000 {
        rig.step();
        let w = rig.rate_rad_per_s();
        if prev < 0.0 && w >= 0.0 {
            crossings.push((k as f64 - 1.0 + prev / (prev - w)) * dt);
        }
        prev = w;
        worst = worst.max((rig.energy_j() - e0).abs() / e0);
    }
    let period = (crossings.last().unwrap() - crossings[0]) / (crossings.len() - 1) as f64;
    (period, exact, worst)
}

#[test]
fn free_pendulum_period_and_energy_match_the_elliptic_solution() {
    for from in [5.0, 90.0] {
        let (period, exact, energy) = free_swing(from);
        // Period to 1e-5 relative over ~13 swings; energy to 0.5 % at 1 ms.
        assert!((period / exact - 1.0).abs() < 1e-5, "from {from}°: {period} s vs exact {exact} s");
        assert!(energy < 5e-3, "from {from}°: energy wanders by {energy:e}");
    }
    // The large swing is slower, by the elliptic factor: the test sees it.
    let (p5, _, _) = free_swing(5.0);
    let (p90, _, _) = free_swing(90.0);
    assert!(p90 / p5 > 1.17 && p90 / p5 < 1.19);
}

fn rig_scenario(text: &str) -> testbed::scenario::Scenario {
    scenario::parse(std::path::Path::new("<test>"), text).unwrap_or_else(|e| panic!("{e}"))
}

const STRIKE: &str = r#"
name = "strike"
experiment = "pendulum_rig"
duration_s = 3.0
[rig]
restitution = RESTITUTION
[[events]]
t_s = 0.0
action = "hold"
angle_deg = 90.0
[[events]]
t_s = 0.0
action = "insert_pin"
hole_deg = 0.0
[[events]]
t_s = 0.5
action = "release"
"#;

#[test]
fn the_fall_from_90_degrees_to_the_pin_takes_the_compound_pendulum_time() {
    let s = load("impact_at_0deg.toml");
    let out = run_rig(&s);
    let i = out.impact.expect("the link strikes the pin");
    let measured = i.impact_time_s - i.release_time_s;
    // Within one physics step (contact is seen at the end of a step) plus 0.3 %.
    assert!(
        (measured - i.fall_time_analytic_s).abs() <= 1e-3 + 3e-3 * i.fall_time_analytic_s,
        "{measured} vs {}",
        i.fall_time_analytic_s
    );
    // Table 1: the link rests at 5.82–6.20° and the encoder reads 6.65–7.03°.
    let rest = i.rest_angle_deg.expect("it rests on the pin");
    let enc = i.rest_encoder_deg.unwrap();
    assert!((5.7..=6.3).contains(&rest), "rest {rest}°");
    assert!((6.55..=7.13).contains(&enc), "encoder {enc}°");
}

#[test]
fn a_strike_with_restitution_e_rebounds_with_ratio_e() {
    for e in [0.1, 0.3, 0.5, 0.9] {
        let s = rig_scenario(&STRIKE.replace("RESTITUTION", &e.to_string()));
        let i = run_rig(&s).impact.unwrap();
        // Gravity slows the rebound by g·dt·(d/I)… within the step we read.
        assert!((i.rebound_ratio - e).abs() < 0.01 + 0.01 * e, "e = {e}: rebound {}", i.rebound_ratio);
        // The impulse is the angular momentum the strike reverses, over the
        // lever arm of the contact: I·ω·(1 + e) / (R·cos δ), within 0.5 %.
        let rig = PendulumRig::new(rig_of(&s).params).unwrap();
        let c = rig.compound();
        let delta = rig.params().pin_contact_offset_rad();
        let omega = (2.0 * c.mass_kg * c.gravity_m_per_s2 * c.com_distance_m * delta.cos() / c.inertia_kg_m2).sqrt();
        let expected = c.inertia_kg_m2 * omega * (1.0 + i.rebound_ratio) / (rig.params().hole_radius_m * delta.cos());
        assert!(
            (i.impact_impulse_n_s / expected - 1.0).abs() < 5e-3,
            "e = {e}: impulse {} vs {expected}",
            i.impact_impulse_n_s
        );
    }
}

fn seed_pendulum(dt_s: f64) -> PendulumParams {
    PendulumParams { dt_s, ..PendulumParams::default() }
}

/// The worst CM difference between the BEAR and the nonlinear model under
/// the same tread commands, and the model's final CM.
fn open_loop(x0: BalanceState, steps: u32, command: impl Fn(u32) -> f64) -> (f64, f64) {
    let mut bear = BearPlant::new(ideal_treads(), x0).unwrap();
    let mut model = NonlinearPendulum::new(seed_pendulum(0.001), x0).unwrap();
    let mut worst = 0.0f64;
    for k in 0..steps {
        bear.step(command(k));
        model.step(command(k));
        worst = worst.max((bear.state().x_cm_m - model.state().x_cm_m).abs());
    }
    (worst, model.state().x_cm_m)
}

/// Treads that follow every command at once, as the paper's model assumes.
fn ideal_treads() -> BearParams {
    BearParams {
        tread_accel_limit_m_per_s2: 1e6,
        tread_speed_limit_m_per_s: 100.0,
        ..BearParams::paper(seed_pendulum(0.001))
    }
}

#[test]
fn bear_open_loop_fall_follows_the_nonlinear_model() {
    // A 2-cm lean left alone for 1 s falls to ~0.23 m.
    let (worst, end) = open_loop(BalanceState::new(0.02, 0.0, 0.0), 1000, |_| 0.0);
    assert!(end > 0.15, "the test needs a real fall: {end}");
    assert!(worst < 1e-3 * end / 0.15, "worst CM difference {worst} m over a fall to {end} m");
}

#[test]
fn bear_commanded_motion_follows_the_nonlinear_model() {
    let (worst, _) = open_loop(BalanceState::new(0.02, 0.0, 0.0), 800, |k| match k {
        0..=199 => 0.0,
        200..=399 => 0.4,
        400..=599 => -0.2,
        _ => 0.1,
    });
    assert!(worst < 1e-3, "worst CM difference {worst} m");
}

/// x_cm over `seconds` of the paper's controller (no noise) on `plant`.
fn closed_loop(plant: &mut dyn BalancePlant, seconds: f64) -> Vec<f64> {
    let dt = plant.dt_s();
    let mut c = BalanceController::new(&ControllerParams::default()).unwrap();
    let steps = (seconds / dt).round() as u32;
    let mut trace = Vec::new();
    for k in 0..steps {
        let s = plant.state();
        trace.push(s.x_cm_m);
        let y = StateMeasurement::new(s.x_cm_m, s.x_cm_dot_m_per_s, s.x_zmp_m);
        // The controller samples every 10 ms whatever the plant's step.
        c.set_measurement(y).unwrap();
        plant.step(c.outputs().u_m_per_s);
        c.do_step(f64::from(k) * dt, dt).unwrap();
    }
    trace
}

#[test]
fn bear_closed_loop_response_follows_the_nonlinear_model() {
    let x0 = BalanceState::new(0.1, 0.0, 0.0);
    let bear = closed_loop(&mut BearPlant::new(ideal_treads(), x0).unwrap(), 10.0);
    let limited = closed_loop(&mut BearPlant::new(BearParams::paper(seed_pendulum(0.001)), x0).unwrap(), 10.0);
    let fine = closed_loop(&mut NonlinearPendulum::new(seed_pendulum(0.001), x0).unwrap(), 10.0);
    let seed = closed_loop(&mut NonlinearPendulum::new(seed_pendulum(0.01), x0).unwrap(), 10.0);
    let worst_fine = bear.iter().zip(&fine).map(|(a, b)| (a - b).abs()).fold(0.0, f64::max);
    let worst_seed = (0..seed.len()).map(|i| (bear[i * 10] - seed[i]).abs()).fold(0.0, f64::max);
    // The 10-cm lean is recovered in ~1 s by both. Against the same model at
    // the same 1 ms step: 2 mm; against the paper's 10 ms Euler pendsim: 1 cm.
    assert!(worst_fine < 2e-3, "vs pendsim at 1 ms: {worst_fine} m");
    assert!(worst_seed < 1e-2, "vs pendsim at 10 ms: {worst_seed} m");
    assert!(bear.last().unwrap().abs() < 5e-3, "balanced at the end: {}", bear.last().unwrap());
    // The default 200 m/s² treads spread the first 1.8 m/s command over 9 ms:
    // a few millimetres more, nothing else.
    let worst_limited = limited.iter().zip(&fine).map(|(a, b)| (a - b).abs()).fold(0.0, f64::max);
    assert!(worst_limited < 5e-3, "limited treads vs pendsim at 1 ms: {worst_limited} m");
    eprintln!(
        "closed loop, worst |Δx_cm|: ideal treads {worst_fine:.2e} m, default treads {worst_limited:.2e} m, vs 10 ms pendsim {worst_seed:.2e} m"
    );
}

#[test]
fn bear_balance_raw_and_kf_are_in_the_foundation_bands() {
    let report = compare_all(&load("bear_balance.toml"));
    let raw = rms(&report, "rapier_raw");
    let kf = rms(&report, "rapier_kf");
    // The nonlinear rows' bands: raw 3e-3 … 9e-3 m (paper 5.71e-3); KF ≤ 2e-3
    // and ≤ raw / 3 (paper 1.32e-3, ×4.33).
    assert!((3e-3..=9e-3).contains(&raw), "rapier_raw {raw:e}");
    assert!(kf <= 2e-3 && kf <= raw / 3.0, "rapier_kf {kf:e} vs raw {raw:e}");
}

#[test]
fn disturbances_push_the_body() {
    use models::Disturbance;
    let mut p = BearParams::paper(seed_pendulum(0.001));
    p.disturbances = vec![Disturbance::Impulse { time_s: 0.1, impulse_n_s: 20.0 }];
    let mut pushed = BearPlant::new(p, BalanceState::default()).unwrap();
    for _ in 0..150 {
        pushed.step(0.0);
    }
    assert!(pushed.state().x_cm_dot_m_per_s > 0.1, "{:?}", pushed.state());
    let mut p = BearParams::paper(seed_pendulum(0.001));
    p.disturbances = vec![Disturbance::Strike { time_s: 0.3, mass_kg: 5.0, speed_m_per_s: -4.0, restitution: 0.5 }];
    let mut struck = BearPlant::new(p, BalanceState::default()).unwrap();
    let mut peak = 0.0f64;
    for _ in 0..500 {
        struck.step(0.0);
        peak = peak.max(struck.contact_force_n());
    }
    // A 5 kg ball at 4 m/s from +x: a contact force, and the body pushed −x.
    assert!(peak > 0.0, "the ball never touched the body");
    assert!(struck.state().x_cm_dot_m_per_s < -0.05, "{:?}", struck.state());
}

#[test]
fn bearing_friction_takes_energy_out_and_none_is_added_without_it() {
    let swing = |friction: f64| {
        let mut rig = PendulumRig::new(RigParams { bearing_friction_n_m: friction, ..Default::default() }).unwrap();
        rig.hold(30f64.to_radians());
        rig.release();
        let e0 = rig.energy_j();
        for _ in 0..5000 {
            rig.step();
        }
        rig.energy_j() / e0
    };
    let free = swing(0.0);
    let rubbing = swing(1e-3);
    assert!((free - 1.0).abs() < 5e-3, "frictionless: {free}");
    // Coulomb friction of 1 mN·m on a 0.24 kg link: most of the swing gone in 5 s.
    assert!(rubbing < 0.8, "with friction: {rubbing}");
}
