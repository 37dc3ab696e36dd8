//! Compiles the printf-style logger the FMU C-API tests hand to the FMU.
fn main() {
    cc::Build::new().file("support/logger.c").compile("fmi2_test_logger");
    println!("cargo:rerun-if-changed=support/logger.c");
}
