//! How a controller FMU is hosted: in a process of its own (`host`) or in
//! the testbed's. Plain settings, read by the scenario (`[controller]`'s
//! `fmu_host`, `fmu_call_timeout_s`, `fmu_memory_limit_mb`) and the CLI
//! (`--fmu-host`).

use paramtable::{EnumDef, Param, ParamEnum, Range};

/// Where a controller FMU's binary runs.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum FmuHost {
    /// In a host process, unless the FMU is one the testbed built.
    Auto,
    /// In a host process of its own (one per trial).
    Process,
    /// In the testbed's own process: a crash of the FMU is the testbed's.
    InProcess,
}

impl ParamEnum for FmuHost {
    const DEF: &'static EnumDef = &EnumDef {
        name: "FmuHost",
        doc: "Where a controller FMU's binary runs",
        items: &[
            ("auto", 1, "In a host process, unless the testbed built the FMU"),
            ("process", 2, "In a host process of its own, one per trial"),
            ("in_process", 3, "In the testbed's process"),
        ],
    };
    const ALL: &'static [Self] = &[FmuHost::Auto, FmuHost::Process, FmuHost::InProcess];
}

/// How a variant's controller FMU is hosted.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Hosting {
    pub host: FmuHost,
    /// A call the FMU does not return from within this long ends the trial,
    /// and the host is killed.
    pub call_timeout_s: f64,
    /// The host's address space limit (`RLIMIT_AS`): an FMU that allocates
    /// past it fails its allocation there, not the testbed's.
    pub memory_limit_mb: u32,
}

impl Default for Hosting {
    fn default() -> Self {
        Self { host: FmuHost::Auto, call_timeout_s: 10.0, memory_limit_mb: 4096 }
    }
}

impl Hosting {
    /// Whether an FMU that `generation_tool` made runs in a host process.
    pub fn out_of_process(&self, generation_tool: Option<&str>) -> bool {
        match self.host {
            FmuHost::Process => true,
            FmuHost::InProcess => false,
            // The testbed's own FMUs are tested as hard as the testbed.
            FmuHost::Auto => !generation_tool.is_some_and(|t| t.starts_with(OWN_GENERATION_TOOL)),
        }
    }
}

/// How the testbed's own FMUs name their generation tool (`fmu::fmi2`'s
/// modelDescription).
pub const OWN_GENERATION_TOOL: &str = "imu-balance-testbed";

/// `[controller]`: how its FMU is hosted.
pub const HOSTING: &[Param<Hosting>] = &paramtable::rows![Hosting;
    /// Where the FMU's binary runs: `auto` (a host process, unless the
    /// testbed built the FMU), `process` or `in_process`.
    controller.fmu_host: FmuHost [host], "1", Range::Any;
    /// A call to a hosted FMU that does not return within this long ends
    /// the trial; the host is killed.
    controller.fmu_call_timeout_s: f64 [call_timeout_s], "s", Range::PositiveAtMost(86_400.0);
    /// The hosted FMU's address space limit; an allocation past it fails.
    controller.fmu_memory_limit_mb: u32 [memory_limit_mb], "MB", Range::Between(64.0, 1_048_576.0);
];

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn auto_hosts_every_fmu_but_the_testbeds_own() {
        let auto = Hosting::default();
        assert!(auto.out_of_process(Some("PythonFMU 0.6.5")));
        assert!(auto.out_of_process(None));
        assert!(!auto.out_of_process(Some("imu-balance-testbed fmu 0.1.0")));
        let forced = Hosting { host: FmuHost::Process, ..auto };
        assert!(forced.out_of_process(Some("imu-balance-testbed fmu 0.1.0")));
        let inside = Hosting { host: FmuHost::InProcess, ..auto };
        assert!(!inside.out_of_process(None));
        paramtable::check_all(HOSTING, &auto).unwrap();
    }
}
