//! The `BalanceController` shared library: the FMI 2.0 and FMI 3.0 exports for
//! [`fmu::balance::BalanceControllerModel`]. `testbed fmu build` packs it.
#![allow(non_snake_case)]

fmu::fmi2_exports!(fmu::balance::BalanceControllerModel);
fmu::fmi3_exports!(fmu::balance::BalanceControllerModel);
