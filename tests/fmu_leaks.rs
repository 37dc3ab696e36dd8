//! 10,000 instance lifecycles leak nothing: run under valgrind's leak
//! checker, which fails the run on any definitely or indirectly lost block.

use std::process::Command;

use closed_loop_tests::built_fmu;

#[test]
fn ten_thousand_instantiate_free_cycles_leak_nothing() {
    let fmu = built_fmu();
    let out = Command::new("valgrind")
        .args(["--leak-check=full", "--errors-for-leak-kinds=definite,indirect", "--error-exitcode=99", "--quiet"])
        .arg(env!("CARGO_BIN_EXE_fmu-cycles"))
        .arg(&fmu)
        .arg("10000")
        .output()
        .expect("valgrind is installed (bin/setup installs it)");
    let stdout = String::from_utf8_lossy(&out.stdout);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "valgrind found leaks or errors (exit {:?}):\n{stderr}", out.status.code());
    assert!(stdout.contains("10000 cycles"), "{stdout}");
    assert!(!stderr.contains("definitely lost") && !stderr.contains("indirectly lost"), "{stderr}");
}
