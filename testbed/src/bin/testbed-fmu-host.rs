//! The host process of one foreign controller FMU (`cosim::unit::host`):
//! the testbed starts it for each trial that runs such an FMU, and only it
//! loads the FMU's binary, so that a crash of the FMU is not the testbed's.

fn main() -> std::process::ExitCode {
    cosim::unit::host::serve(std::env::args().skip(1))
}
