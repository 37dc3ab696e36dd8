//! Same scenario and seed → identical bytes; another seed → other bytes.

use closed_loop_tests::{load, scratch_dir};
use testbed::commands::run::{RunOptions, run};

fn run_into(dir: &std::path::Path, seed: Option<u64>) -> Vec<(String, Vec<u8>)> {
    let s = load("paper_table2.toml");
    let opts = RunOptions { out: dir.to_path_buf(), seed, ..RunOptions::default() };
    let summaries = run(&s, &opts).unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(summaries.len(), closed_loop_tests::balance_of(&s).variants.as_slice().len());
    summaries
        .iter()
        .map(|m| {
            (
                m.variant.clone(),
                std::fs::read(m.recorded.timeseries.as_deref().expect("a CSV")).expect("timeseries.csv"),
            )
        })
        .collect()
}

#[test]
fn the_same_seed_gives_identical_csv_bytes() {
    let base = scratch_dir("determinism");
    let a = run_into(&base.join("a"), None);
    let b = run_into(&base.join("b"), None);
    let c = run_into(&base.join("c"), Some(7));
    for ((va, ba), (vb, bb)) in a.iter().zip(&b) {
        assert_eq!(va, vb);
        assert!(ba.len() > 1000, "{va}: the CSV is nearly empty");
        assert!(ba == bb, "{va}: two runs with the same seed differ");
    }
    for ((va, ba), (_, bc)) in a.iter().zip(&c) {
        assert!(ba != bc, "{va}: seeds 2008 and 7 gave the same bytes; is the seed used?");
    }
    let _ = std::fs::remove_dir_all(&base);
}
