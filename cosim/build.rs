// The FMI 2.0 logger callback, variadic, hence C (csrc/fmi2_logger.c);
// only with the `fmi-import` feature.
fn main() {
    println!("cargo:rerun-if-changed=csrc/fmi2_logger.c");
    if std::env::var_os("CARGO_FEATURE_FMI_IMPORT").is_some() {
        cc::Build::new().file("csrc/fmi2_logger.c").warnings(true).compile("testbed_fmi2_logger");
    }
}
