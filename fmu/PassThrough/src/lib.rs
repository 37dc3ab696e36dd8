//! The `PassThrough` shared library: FMI 2.0 and FMI 3.0 exports for
//! [`fmu::passthrough::PassThroughModel`].
#![allow(non_snake_case)]

fmu::fmi2_exports!(fmu::passthrough::PassThroughModel);
fmu::fmi3_exports!(fmu::passthrough::PassThroughModel);
