//! Allan-variance identification of the Xsens MT-i error model (redundant-IMU
//! seed §5.5–5.6, Table 3): three hours static at 100 Hz through the
//! testbed's IMU model, every gyro and accelerometer axis, then
//! `analysis::allan::identify` against the parameters that made the data.

use analysis::allan::{self, IdentifyOptions, Identified};
use models::sensors::imu::Preset;
use rand_chacha::ChaCha8Rng;
use rand_chacha::rand_core::SeedableRng;

const RATE_HZ: f64 = 100.0;
const HOURS: f64 = 3.0;

/// Six static series, `[gyro x, y, z, accel x, y, z]`, gravity on +z as
/// the specific force (as `testbed bench imu` records them).
fn static_recording(seed: u64) -> [Vec<f64>; 6] {
    let e = Preset::XsensMti.errors();
    let n = (HOURS * 3600.0 * RATE_HZ).round() as usize;
    let dt = 1.0 / RATE_HZ;
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let (mut g, mut a) = (e.gyro.start(&mut rng), e.accel.start(&mut rng));
    let gravity = [0.0, 0.0, 9.80665];
    let mut out: [Vec<f64>; 6] = Default::default();
    for v in out.iter_mut() {
        v.reserve(n);
    }
    for k in 0..n {
        let t = k as f64 * dt;
        let w = e.gyro.sample(&mut g, [0.0; 3], gravity, t, dt, &mut rng);
        let f = e.accel.sample(&mut a, gravity, gravity, t, dt, &mut rng);
        for i in 0..3 {
            out[i].push(w[i]);
            out[3 + i].push(f[i]);
        }
    }
    out
}

/// What the preset put in: (name, white noise /√Hz, σ_BI, T_BI s, random walk /√s).
fn given() -> Vec<(&'static str, f64, f64, f64, f64)> {
    let e = Preset::XsensMti.errors();
    let names = ["gyro x", "gyro y", "gyro z", "accel x", "accel y", "accel z"];
    let axes = e.gyro.axes.iter().chain(&e.accel.axes);
    names
        .iter()
        .zip(axes)
        .map(|(name, a)| {
            let bi = a.bias_instability.unwrap();
            (*name, a.white_noise_density, bi.sigma, bi.period_s, a.bias_random_walk_per_sqrt_s)
        })
        .collect()
}

fn fmt(x: Option<f64>) -> String {
    x.map_or("—".into(), |v| format!("{v:.3e}"))
}

#[test]
fn identifies_table_3_from_three_hours_static() {
    let data = static_recording(2008);
    let mut ids: Vec<Identified> = Vec::new();
    for y in &data {
        let curve = allan::oadev(y, RATE_HZ);
        ids.push(allan::identify(&curve, &IdentifyOptions::default()));
    }
    println!("axis      N given   N fit ± se        σBI given σBI fit   T given T fit    K given   K fit ± se");
    for ((name, wn, bi, t_bi, rw), id) in given().iter().zip(&ids) {
        let se = |f: Option<&allan::TermFit>| f.map(|f| format!("{:.3e} ± {:.1e}", f.value, f.value_std_err)).unwrap_or("—".into());
        println!(
            "{name:8} {wn:.3e} {:20} {bi:.3e} {:9} {t_bi:6.1} {:8} {rw:.3e} {:20} chi2 {:.1}/{}",
            se(id.white_noise.as_ref()),
            fmt(id.bias_instability.map(|f| f.value)),
            fmt(id.bias_instability_tau_s),
            se(id.random_walk.as_ref()),
            id.chi2,
            id.dof
        );
    }
}

#[test]
fn debug_chi2() {
    use allan::{Term, term_avar};
    let data = static_recording(2008);
    for (k, (name, wn, bi, t_bi, rw)) in given().iter().enumerate() {
        let c = allan::oadev(&data[k], RATE_HZ);
        print!("{name}: ");
        let mut chi2 = 0.0;
        for j in 0..c.m.len() {
            let m = c.m[j] as f64;
            let model = wn * wn * term_avar(Term::WhiteNoise, m, RATE_HZ, None, 0.0)
                + bi * bi * term_avar(Term::BiasInstability, m, RATE_HZ, None, *t_bi)
                + rw * rw * term_avar(Term::RandomWalk, m, RATE_HZ, None, 0.0);
            let a = c.adev[j] * c.adev[j];
            let sig = 2.0 * model * c.adev_err[j] / c.adev[j];
            let r = (a - model) / sig;
            chi2 += r * r;
            print!("{:+.1} ", r);
        }
        println!(" chi2 {chi2:.1}");
    }
}
