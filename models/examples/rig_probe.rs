use models::rig::{PendulumRig, RigParams};

fn main() {
    for from in [5.0f64, 90.0] {
        let mut rig = PendulumRig::new(RigParams::default()).unwrap();
        rig.hold(from.to_radians());
        rig.release();
        let c = rig.compound();
        let e0 = rig.energy_j();
        let mut crossings = Vec::new();
        let mut prev = rig.rate_rad_per_s();
        let dt = 0.001;
        let mut emax: f64 = 0.0;
        for k in 1..=20000 {
            rig.step();
            let w = rig.rate_rad_per_s();
            if prev < 0.0 && w >= 0.0 {
                // interpolate
                let f = prev / (prev - w);
                crossings.push((k as f64 - 1.0 + f) * dt);
            }
            prev = w;
            emax = emax.max((rig.energy_j() - e0).abs() / e0);
        }
        let periods: Vec<f64> = crossings.windows(2).map(|w| w[1] - w[0]).collect();
        let mean = periods.iter().sum::<f64>() / periods.len() as f64;
        let exact = c.period_s(from.to_radians());
        println!(
            "from {from}: m {:.4} d {:.4} I {:.6}; period {mean:.6} exact {exact:.6} rel {:.2e}; energy drift max {emax:.2e}",
            c.mass_kg,
            c.com_distance_m,
            c.inertia_kg_m2,
            mean / exact - 1.0
        );
    }
    for e in [0.0, 0.3, 0.5, 0.9] {
        let mut rig = PendulumRig::new(RigParams { restitution: e, ..Default::default() }).unwrap();
        rig.insert_pin(0.0);
        rig.hold(90f64.to_radians());
        rig.release();
        let delta = rig.params().pin_contact_offset_rad();
        let mut first = None;
        let mut ws = Vec::new();
        let mut fs = Vec::new();
        for k in 1..=2000 {
            let s = rig.step();
            ws.push(rig.rate_rad_per_s());
            fs.push(s.contact_force_n);
            if first.is_none() && s.contact_force_n > 0.0 {
                first = Some(k);
            }
        }
        let Some(k) = first else {
            let mut rig2 = PendulumRig::new(RigParams { restitution: e, ..Default::default() }).unwrap();
            rig2.insert_pin(0.0);
            rig2.hold(90f64.to_radians());
            rig2.release();
            for k in 1..=400 {
                rig2.step();
                if k % 20 == 0 {
                    println!("t {} angle {:.2}", k, rig2.angle_rad().to_degrees());
                }
            }
            return;
        };
        let before = ws[k - 2];
        let analytic = rig.compound().fall_time_s(90f64.to_radians(), delta);
        let impulse: f64 = fs[k - 1..k + 3].iter().sum::<f64>() * 0.001;
        println!(
            "e {e}: impact at {:.4} s (analytic {analytic:.4}); w before {before:.3}, after: {:.3} {:.3} {:.3}; forces {:?}; impulse {impulse:.4}; angle after 1.5 s {:.3} deg",
            k as f64 * 0.001,
            ws[k - 1],
            ws[k],
            ws[k + 1],
            &fs[k - 1..k + 3],
            rig.angle_rad().to_degrees()
        );
    }
}

#[allow(dead_code)]
fn unused() {}
