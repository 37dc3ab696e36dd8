//! The 34 functions an FMI 2.0 co-simulation library exports, by name: the
//! list fmpy resolves when it loads an FMU. The packaging test checks that
//! each library exports exactly these.

/// One name per line.
pub const FMI2_CS_FUNCTIONS: &str = include_str!("fmi2_cs_functions.txt");

pub fn functions() -> impl Iterator<Item = &'static str> {
    FMI2_CS_FUNCTIONS.lines().map(str::trim).filter(|l| !l.is_empty())
}

#[cfg(test)]
mod tests {
    #[test]
    fn lists_the_34_co_simulation_functions() {
        let names: Vec<&str> = super::functions().collect();
        assert_eq!(names.len(), 34);
        assert!(names.iter().all(|n| n.starts_with("fmi2")));
        assert!(names.contains(&"fmi2DoStep") && names.contains(&"fmi2GetStringStatus"));
    }
}
