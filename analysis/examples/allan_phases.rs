//! The phases of `testbed allan` timed one by one, best of a few rounds:
//! where the end-to-end time goes (BENCHMARKS.md, issue #14 part 3).
//!
//! `cargo run --release -p analysis --example allan_phases -- FILE COLUMN RATE_HZ [ROUNDS]`

use std::time::Instant;

use analysis::allan::{self, IdentifyOptions};
use analysis::series::Table;

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let [_, file, column, rate, ..] = args.as_slice() else {
        eprintln!("usage: allan_phases FILE COLUMN RATE_HZ [ROUNDS]");
        std::process::exit(2);
    };
    let rate_hz: f64 = rate.parse().expect("a rate, Hz");
    let rounds: usize = args.get(4).map_or(5, |r| r.parse().expect("a round count"));
    let best = |f: &mut dyn FnMut()| {
        (0..rounds)
            .map(|_| {
                let t0 = Instant::now();
                f();
                t0.elapsed().as_secs_f64()
            })
            .fold(f64::INFINITY, f64::min)
    };
    let path = std::path::Path::new(file);
    let file_s = best(&mut || {
        std::hint::black_box(std::fs::read(path).expect("readable"));
    });
    let mut table = None;
    let read_s = best(&mut || table = Some(Table::read_where(path, |h| h == column).expect("readable")));
    let table = table.expect("read");
    let y = table.samples(column, allan::MIN_SAMPLES).expect("a good column").to_vec();
    let mut curve = None;
    let oadev_s = best(&mut || curve = Some(allan::oadev(&y, rate_hz)));
    let curve = curve.expect("computed");
    let opts = IdentifyOptions::default();
    let identify_s = best(&mut || {
        std::hint::black_box(allan::identify(&curve, &opts));
    });
    println!(
        "bytes read {:.1} ms (std::fs::read alone), CSV read and parsed {:.1} ms, oadev {:.1} ms, identify {:.1} ms \
         (best of {rounds})",
        file_s * 1e3,
        read_s * 1e3,
        oadev_s * 1e3,
        identify_s * 1e3
    );
}
