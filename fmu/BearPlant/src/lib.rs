//! The `BearPlant` shared library: the FMI 2.0 and FMI 3.0 exports for
//! [`fmu::bear_plant::BearPlantModel`]. `testbed fmu build --model bear-plant`
//! packs it.
#![allow(non_snake_case)]

fmu::fmi2_exports!(fmu::bear_plant::BearPlantModel);
fmu::fmi3_exports!(fmu::bear_plant::BearPlantModel);
