// The FMI 2.0 logger callback, variadic, hence C (csrc/fmi2_logger.c).
fn main() {
    println!("cargo:rerun-if-changed=csrc/fmi2_logger.c");
    cc::Build::new().file("csrc/fmi2_logger.c").warnings(true).compile("testbed_fmi2_logger");
}
