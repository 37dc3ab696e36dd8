//! The 75 functions an FMI 3.0 library exports, by name, as
//! `fmi3FunctionTypes.h` declares them: FMI 3.0 §2.5 has every FMU export
//! all of them, and fmpy resolves all 75 when it loads one.

pub const FMI3_FUNCTIONS: &str = include_str!("fmi3_functions.txt");

pub fn functions() -> impl Iterator<Item = &'static str> {
    FMI3_FUNCTIONS.lines().map(str::trim).filter(|l| !l.is_empty())
}
